"""Independent verifiers and the certification stage: Lemma 2.1, delay margins, windows, simulation.

Nothing here imports :mod:`synth.design`; :mod:`synth.spectrum` is used by the
ray margin only.
"""

from .analyze import DelayAnalysis as DelayAnalysis
from .analyze import analyze_delay_system as analyze_delay_system
from .analyze import certify_delay_margin as certify_delay_margin
from .certificate import Certificate as Certificate
from .certificate import Status as Status
from .certify import certify_delay_loop as certify_delay_loop
from .certify import certify_interval as certify_interval
from .hinf import HinfNormResult as HinfNormResult
from .hinf import hinf_norm as hinf_norm
from .lemma21 import ToleranceInterval as ToleranceInterval
from .lemma21 import tolerable_bound as tolerable_bound
from .lemma21 import tolerable_interval as tolerable_interval
from .margin import DelayMarginResult as DelayMarginResult
from .margin import delay_margin as delay_margin
from .ray import ray_delay_margin as ray_delay_margin
from .simulate import SimulationResult as SimulationResult
from .supremum import ToleranceSupremum as ToleranceSupremum
from .supremum import tolerable_supremum as tolerable_supremum
from .simulate import simulate as simulate
from .robust_family import AffineDelayFamily as AffineDelayFamily
from .robust_family import family_from as family_from
from .robust_region import RobustRegion as RobustRegion
from .robust_region import certify_family_box as certify_family_box
from .robust_region import certify_robust_region as certify_robust_region
from .robust_region import robust_region as robust_region
from .windows import Crossing as Crossing
from .windows import StabilityWindows as StabilityWindows
from .windows import stability_windows as stability_windows

__all__ = [
    "AffineDelayFamily",
    "RobustRegion",
    "certify_family_box",
    "certify_robust_region",
    "family_from",
    "robust_region",
    "Crossing",
    "HinfNormResult",
    "hinf_norm",
    "DelayAnalysis",
    "StabilityWindows",
    "analyze_delay_system",
    "certify_delay_margin",
    "stability_windows",
    "Certificate",
    "Status",
    "certify_delay_loop",
    "certify_interval",
    "DelayMarginResult",
    "SimulationResult",
    "ToleranceInterval",
    "delay_margin",
    "ray_delay_margin",
    "simulate",
    "ToleranceSupremum",
    "tolerable_bound",
    "tolerable_supremum",
    "tolerable_interval",
]
