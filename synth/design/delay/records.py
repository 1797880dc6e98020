"""Chapter-3 design records: a controller at its delays, certified, with its delay margins.

:func:`design_record` builds the one :class:`~synth.records.DesignRecord` of a
chapter-3 design: controller parameters (scalar keys ``k`` / ``a_c, b_c`` for
the thesis's scalar loops, matrices ``k`` (as a matrix), ``Ac, Bc, Cc, Dc``
otherwise), the plant (``a, b`` or ``A, B``) and delays, the certified
abscissa, both delay margins (a delay-free loop's along the input delay:
:data:`ZERO_DELAY_MARGIN`) and the root count in ``Re >= 0``.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ...controllers import ArtificialDelayController, DynamicController, StaticGain, delay_closed_loop
from ...records import DesignRecord
from ...spectrum import unstable_root_count
from ...systems import DelayedFeedbackPlant
from ...verify.certificate import Certificate
from ...verify.delay_bound import DelayMarginBound, delay_margin_bound
from .margins import design_margins

__all__ = ["design_record", "controller_fields", "plant_fields", "ZERO_DELAY_MARGIN"]

#: What the delay margin of a delay-free loop scales (``info["margin_direction"]``, the report's phrase).
ZERO_DELAY_MARGIN = ("the loop has no delay: its margin is the largest input delay tau_a (tau_s = 0) with the "
                     "loop stable for every tau_a in [0, margin), gains fixed -- the direction max-delay-margin "
                     "uses; for a static or dynamic LTI controller only the total tau_a + tau_s matters, so it is "
                     "the total loop-delay margin")


def plant_fields(plant: DelayedFeedbackPlant) -> dict:
    """``a, b`` for a scalar plant, else ``A, B``; plus ``tau_a, tau_s``."""
    out: dict[str, Any] = {"tau_a": plant.tau_a, "tau_s": plant.tau_s}
    if plant.n == 1 and plant.m == 1:
        out.update(a=float(plant.A[0, 0]), b=float(plant.B[0, 0]))
    else:
        out.update(A=plant.A.tolist(), B=plant.B.tolist())
    return out


def _scalar_thesis_structure(c) -> bool:
    """A first-order controller with the thesis's ``u = xc`` (``Cc = 1``, ``Dc = 0``) on a scalar loop."""
    if c.Ac.shape != (1, 1) or c.Bc.shape != (1, 1):
        return False
    if isinstance(c, DynamicController):
        return bool(c.Cc.shape == (1, 1) and c.Cc[0, 0] == 1.0 and c.Dc.shape == (1, 1) and c.Dc[0, 0] == 0.0)
    return bool(c.Cc.shape == (1, 1) and c.Cc[0, 0] == 1.0)


def controller_fields(controller) -> dict:
    """JSON-ready controller parameters (see the module docstring) and ``tau_c``, ``order``.

    Examples
    --------
    >>> controller_fields(ArtificialDelayController.scalar(-7.0, -14.0, 0.3))
    {'order': 1, 'a_c': -7.0, 'b_c': -14.0, 'tau_c': 0.3}
    >>> controller_fields(StaticGain([[-1.0, 2.0]]))
    {'order': 0, 'k': [[-1.0, 2.0]], 'tau_c': 0.0}
    """
    if isinstance(controller, StaticGain):
        K = controller.K
        return {"order": 0, "k": float(K[0, 0]) if K.shape == (1, 1) else K.tolist(), "tau_c": 0.0}
    out: dict[str, Any] = {"order": int(controller.Ac.shape[0])}
    if _scalar_thesis_structure(controller):
        out.update(a_c=float(controller.Ac[0, 0]), b_c=float(controller.Bc[0, 0]))
    else:
        out.update(Ac=controller.Ac.tolist(), Bc=controller.Bc.tolist(), Cc=controller.Cc.tolist())
        if isinstance(controller, DynamicController):
            out["Dc"] = controller.Dc.tolist()
    out["tau_c"] = controller.tau_c if isinstance(controller, ArtificialDelayController) else 0.0
    return out


def exact_limit(bound: DelayMarginBound | None, controller=None) -> float | None:
    """The supremum of the delay margin over all finite-dimensional LTI controllers where ``bound`` is exact.

    ``bound.value`` when the bound applies, is tight (``1/(s - a)``: ``2/a``) and finite; ``None``
    otherwise -- a plant with several poles, state delays or several inputs, an open-loop stable
    plant, or an artificial-delay ``controller`` (infinite-dimensional: the supremum is not proved for it).

    Examples
    --------
    >>> from synth.systems import DelayedFeedbackPlant
    >>> exact_limit(delay_margin_bound(DelayedFeedbackPlant.scalar(0.5, 1.0)))
    4.0
    >>> p = DelayedFeedbackPlant([[0.5]], [[1.0]], state_delays=[([[0.1]], 1.0)])
    >>> exact_limit(delay_margin_bound(p)) is None          # not rational: no bound
    True
    >>> exact_limit(delay_margin_bound(DelayedFeedbackPlant.scalar(0.5, 1.0)),
    ...             ArtificialDelayController(-1.0, -1.0, 0.1)) is None
    True
    """
    if bound is None or isinstance(controller, ArtificialDelayController):
        return None
    ok = bound.applies and bound.tight and bound.value is not None and np.isfinite(bound.value)
    return float(bound.value) if ok else None


def design_record(plant: DelayedFeedbackPlant, controller, *, family: str, source: str,
                  certificate: Certificate | None, s_max: float = 4.0, tau_max: float | None = None,
                  **info) -> DesignRecord:
    """The :class:`~synth.records.DesignRecord` of one design at ``plant``'s delays.

    ``values``: ``spectral_abscissa`` (the certificate's value), ``tau_total``,
    ``delay_margin`` (artificial delay held) and ``delay_margin_scaled`` (scaled
    with the loop delays) as total loop delays (``None`` = no loss of
    stability found up to ``s_max``; a delay-free loop's along the input delay,
    :data:`ZERO_DELAY_MARGIN`, with ``s_max`` the largest input delay examined),
    ``rhp_roots`` (argument-principle count in ``Re >= 0``, ``None`` when
    unresolved) and ``tau_max`` when given.
    ``info`` holds the rest (``role``, ``method``, ``margin_method``, ...).
    """
    ctrl = controller_fields(controller)
    tc = ctrl["tau_c"]
    fields = {**plant_fields(plant), **ctrl, "tau_c": tc}
    values: dict[str, Any] = {"spectral_abscissa": None if certificate is None else certificate.value,
                              "tau_total": plant.tau_a + plant.tau_s}
    if tau_max is not None:
        values["tau_max"] = tau_max
    if plant.tau_a + plant.tau_s > 0:
        m = design_margins(plant, controller, s_max=s_max)
    else:  # a delay-free loop: its margin along the input-delay direction, as max-delay-margin's
        m = design_margins(plant.with_delays(1.0, 0.0), controller, s_max=s_max)
        info["margin_direction"] = ZERO_DELAY_MARGIN
    values.update(delay_margin=m.delay_margin, delay_margin_scaled=m.delay_margin_scaled)
    info["margin_method"] = m.held.method
    values["rhp_roots"] = unstable_root_count(delay_closed_loop(plant, controller)).count
    if not plant.state_feedback:  # output feedback: the measurement matrix the controller saw
        info.setdefault("C", plant.C.tolist())
    info.setdefault("fundamental_limit", exact_limit(delay_margin_bound(plant), controller))
    return DesignRecord(family, source, controller=fields, values=values, certificate=certificate,
                        info={k: (np.asarray(v).tolist() if isinstance(v, np.ndarray) else v) for k, v in info.items()})
