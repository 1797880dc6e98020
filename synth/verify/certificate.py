"""The certification stage's result types: a status tier and the figures that prove it.

Every flag that synth reports (``verified``, ``certified``, ``success``) is a
*reading* of a :class:`Certificate`, never a literal.  The tiers follow
CVXPY's ``OPTIMAL`` / ``OPTIMAL_INACCURATE``:

* :attr:`Status.CERTIFIED` -- an independent count or bound proves the value;
* :attr:`Status.INACCURATE` -- the value was computed, but the certificate
  could not be completed (the message says why);
* :attr:`Status.FAILED` -- no trustworthy value was computed.

A certificate carries its proof as plain numbers (``figures``: root counts,
residual bounds, degrees, the certified region), so a reader can check it
without rerunning anything.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field
from typing import Any, Mapping

from .._json import to_jsonable
from ..errors import InvalidValueError

__all__ = ["Status", "Certificate"]


class Status(enum.Enum):
    """Tier of a certificate; ``.message`` says what it means and what to try."""

    CERTIFIED = "certified"
    INACCURATE = "inaccurate"
    FAILED = "failed"

    @property
    def message(self) -> str:
        return _MESSAGES[self]


_MESSAGES = {
    Status.CERTIFIED: "an independent count or bound proves the value",
    Status.INACCURATE: (
        "the value was computed but its certificate could not be completed; "
        "see the certificate message (try a larger degree, sample budget or decay margin)"
    ),
    Status.FAILED: "no trustworthy value could be computed; see the certificate message",
}


@dataclass(frozen=True)
class Certificate:
    """Outcome of one certification (``synth.verify.certify_*``).

    Attributes
    ----------
    kind : str
        What was certified: ``"delay-loop"``, ``"uncertain-interval"``,
        ``"delay-margin"``, ``"stability-windows"``, ...
    status : Status
    value : float or None
        The certified (or, for ``INACCURATE``, computed) number: a spectral
        abscissa, a bound, a margin.  ``None`` when ``FAILED``.  ``inf`` is
        allowed (an unbounded interval end).
    message : str
        What was proven, or why the proof is incomplete.
    figures : mapping
        The proof as JSON-ready numbers (counts, residuals, degrees, region).

    Examples
    --------
    >>> c = Certificate("delay-loop", Status.CERTIFIED, -0.5, "0 roots in Re >= -0.49", {"count": 0})
    >>> c.certified, c.to_json()["status"]
    (True, 'certified')
    >>> Certificate.from_json(c.to_json()) == c
    True
    """

    kind: str
    status: Status
    value: float | None
    message: str
    figures: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if not isinstance(self.status, Status):
            raise InvalidValueError(f"Certificate.status must be a synth.verify.Status; got {self.status!r}")
        if not isinstance(self.kind, str) or not self.kind:
            raise InvalidValueError(f"Certificate.kind must be a non-empty string; got {self.kind!r}")
        if self.value is not None:
            v = float(self.value)
            if math.isnan(v):
                raise InvalidValueError("Certificate.value must not be NaN (use None with status FAILED)")
            object.__setattr__(self, "value", v)
        object.__setattr__(self, "figures", dict(self.figures))

    @property
    def certified(self) -> bool:
        """True only for :attr:`Status.CERTIFIED`."""
        return self.status is Status.CERTIFIED

    def to_json(self) -> dict:
        """Plain JSON: ``{"kind", "status", "value", "value_infinite", "message", "figures"}``.

        An infinite value is written as ``null`` with ``value_infinite`` set to
        ``+1`` or ``-1`` (``0`` for a finite or missing value).
        """
        v = self.value
        inf = 0 if v is None or math.isfinite(v) else (1 if v > 0 else -1)
        return {
            "kind": self.kind,
            "status": self.status.value,
            "value": None if inf else v,
            "value_infinite": inf,
            "message": self.message,
            "figures": to_jsonable(self.figures),
        }

    @classmethod
    def from_json(cls, data: Mapping[str, Any]) -> "Certificate":
        """Inverse of :meth:`to_json`."""
        inf = int(data.get("value_infinite", 0) or 0)
        value = math.copysign(math.inf, inf) if inf else data.get("value")
        return cls(str(data["kind"]), Status(data["status"]), value, str(data.get("message", "")),
                   dict(data.get("figures", {})))
