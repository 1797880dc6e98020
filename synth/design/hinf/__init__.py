"""Fixed-order H-infinity design of delay systems (``min-hinf``): :func:`minimize_hinf`.

* :mod:`.objective` -- inner (uncertified) norm estimate and its gradient from the singular vectors;
* :mod:`.nonsmooth` -- BFGS + gradient sampling (HANSO/HIFOO) for any ``f -> (value, gradient)``;
* :mod:`.minimize` -- :func:`minimize_hinf` and :class:`HinfDesign` (the norm certified by
  :func:`synth.hinf_norm`); :data:`HINF_METHODS` the back-ends;
* :mod:`.runner` -- the ``kind = "hinf"`` problem runner.
"""

from .minimize import HINF_METHODS as HINF_METHODS
from .minimize import HinfDesign as HinfDesign
from .minimize import HinfDesignStatus as HinfDesignStatus
from .minimize import minimize_hinf as minimize_hinf
from .nonsmooth import NonsmoothOptions as NonsmoothOptions

__all__ = ["HINF_METHODS", "HinfDesign", "HinfDesignStatus", "minimize_hinf", "NonsmoothOptions"]
