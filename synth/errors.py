"""Exception classes of synth.

Every class subclasses a built-in so that ``except ValueError`` keeps working
for callers that do not know synth's own names.
"""

from __future__ import annotations

__all__ = [
    "SynthError",
    "DimensionError",
    "InvalidValueError",
    "DelayScaleError",
    "NotHurwitzError",
    "ProblemFileError",
    "SolverError",
    "UncertifiedWarning",
]


class SynthError(Exception):
    """Base class of every error raised on purpose by synth."""


class DimensionError(SynthError, ValueError):
    """A matrix has the wrong shape or dimensions do not match."""


class InvalidValueError(SynthError, ValueError):
    """A value is NaN/inf, negative where it must not be, or out of range."""


class DelayScaleError(InvalidValueError):
    """A delay times the matrix norms (``tau_max (||A0|| + sum ||A_k||)``) exceeds the range the root finder handles."""


class NotHurwitzError(SynthError, ValueError):
    """A matrix (or delay system) that must be stable is not."""


class ProblemFileError(SynthError, ValueError):
    """A problem file is missing, malformed, or has unknown/missing fields."""


class SolverError(SynthError, RuntimeError):
    """A numerical back-end failed in a way that cannot be expressed as a result."""


class UncertifiedWarning(UserWarning):
    """A number was returned although its certificate could not be completed.

    Raised as a warning (not an exception) by :func:`synth.spectral_abscissa`
    when, after escalation, the argument-principle count still disagrees with
    the roots found; the message says why.  Turn it into an error with
    ``warnings.simplefilter("error", UncertifiedWarning)``.
    """
