"""Characteristic roots of delay systems: collocation, Newton, sensitivities."""

from .roots import RootsResult as RootsResult
from .roots import rightmost_roots as rightmost_roots
from .roots import spectral_abscissa as spectral_abscissa

__all__ = ["RootsResult", "rightmost_roots", "spectral_abscissa"]
