"""Synthesis objectives beyond the thesis's (issue 10).

* :func:`maximize_delay_margin` -- ``"max-delay-margin"``: a controller stable
  for every loop delay in ``[0, tau_bar]``, maximising ``tau_bar`` with a
  required decay rate (:mod:`.delay_margin`).
"""

from .delay_margin import DelayMarginDesign as DelayMarginDesign
from .delay_margin import maximize_delay_margin as maximize_delay_margin

__all__ = ["DelayMarginDesign", "maximize_delay_margin"]
