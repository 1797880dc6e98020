"""Characteristic roots of delay systems: collocation, Newton, certificate, sensitivities.

``x' = A0 x(t) + sum_k A_k x(t - tau_k)``, roots of
``det(lam I - A0 - sum_k A_k exp(-lam tau_k)) = 0``.  Independent of
:mod:`synth.design` (it is part of the verification side).
"""

from .certificate import ZeroCount as ZeroCount
from .certificate import unstable_root_count as unstable_root_count
from .roots import RootsResult as RootsResult
from .roots import rightmost_roots as rightmost_roots
from .roots import spectral_abscissa as spectral_abscissa
from .sensitivity import AbscissaGradient as AbscissaGradient
from .sensitivity import abscissa_gradient as abscissa_gradient
from .sensitivity import delay_sensitivity as delay_sensitivity
from .sensitivity import root_sensitivity as root_sensitivity

__all__ = [
    "RootsResult",
    "rightmost_roots",
    "spectral_abscissa",
    "AbscissaGradient",
    "abscissa_gradient",
    "delay_sensitivity",
    "root_sensitivity",
    "ZeroCount",
    "unstable_root_count",
]
