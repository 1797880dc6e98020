"""Chapter-2 design records: controller <-> JSON fields, and the certified :class:`~synth.records.DesignRecord`.

* :func:`controller_fields` / :func:`controller_from_fields` -- the one
  mapping between a controller and its results.json / ``[[thesis.designs]]``
  fields (``order``; ``Dc`` = K for static gains; ``Ac, Bc, Cc, Dc``);
* :func:`certify_design` -- Lemma 2.1 interval of a closed loop and its
  certificate from :func:`synth.verify.certify.certify_interval`;
* :func:`design_record` -- both, plus the simulation check, as a record.
"""

from __future__ import annotations

from dataclasses import replace
from typing import Any, Mapping

import numpy as np

from ...controllers import DynamicController, StaticGain, uncertain_closed_loop
from ...records import DesignRecord
from ...verify.certificate import Certificate, Status
from ...verify.certify import certify_interval
from ...verify.lemma21 import tolerable_interval
from .checks import simulation_check
from .common import jsonable_end, symmetric, verified_bound

__all__ = ["controller_fields", "controller_from_fields", "certify_design", "decay_interval", "design_record",
           "downgrade", "DECAY", "decay_fields"]

#: the decay rate of the decay-rate interval (the report's ``MARGINAL_DECAY``; the report's status policy
#: reads it, the design stage only measures it)
DECAY = 1e-2


def controller_fields(controller) -> dict:
    """JSON fields of a chapter-2 controller: ``order`` and ``Dc`` (static) or ``Ac, Bc, Cc, Dc``.

    Examples
    --------
    >>> controller_fields(StaticGain([[1.0, 2.0]]))
    {'order': 0, 'Dc': [[1.0, 2.0]]}
    >>> controller_from_fields(controller_fields(StaticGain([[1.0, 2.0]]))).K.tolist()
    [[1.0, 2.0]]
    """
    if isinstance(controller, StaticGain):
        return {"order": 0, "Dc": controller.K.tolist()}
    return {"order": int(controller.order), **{k: getattr(controller, k).tolist() for k in ("Ac", "Bc", "Cc", "Dc")}}


def controller_from_fields(d: Mapping[str, Any]):
    """Inverse of :func:`controller_fields` (a static gain when there is no ``Ac`` or ``order`` is 0)."""
    if "Ac" not in d or d.get("order") == 0:
        return StaticGain(d["Dc"])
    return DynamicController(Ac=d["Ac"], Bc=d["Bc"], Cc=d["Cc"], Dc=d["Dc"])


def certify_design(plant, controller) -> tuple[tuple[float, float], Certificate] | None:
    """Lemma 2.1 interval of the closed loop with its certificate; ``None`` if ``M0`` is not Hurwitz.

    Examples
    --------
    >>> from synth import UncertainPlant
    >>> (lo, hi), cert = certify_design(UncertainPlant(A=[[1.0]], B=[[1.0]], dB=[[1.0]]), StaticGain([[-2.0]]))
    >>> lo, hi, cert.status.value
    (-0.5, inf, 'certified')
    """
    bound = verified_bound(plant, controller)
    if bound is None:
        return None
    M0, M1 = uncertain_closed_loop(plant, controller)
    return bound, certify_interval(M0, M1, bound[0], bound[1])


def decay_interval(plant, controller, decay: float) -> dict:
    """Lemma 2.1 interval with every eigenvalue ``<= -decay``: of ``M0 + decay I + r M1``, certified.

    Returns ``{"decay", "r_min", "r_max", "symmetric_bound", "certificate"}`` (``symmetric_bound`` 0
    and no certificate when the nominal loop itself is not that fast).

    Examples
    --------
    >>> from synth import UncertainPlant
    >>> p = UncertainPlant(A=[[1.0]], B=[[1.0]], dB=[[1.0]])
    >>> d = decay_interval(p, StaticGain([[-2.0]]), 0.5)   # x' = (-1 - 2 r) x <= -0.5 x for r >= -0.25
    >>> d["r_min"], d["r_max"], d["certificate"]["status"]
    (-0.25, None, 'certified')
    """
    M0, M1 = uncertain_closed_loop(plant, controller)
    shifted = M0 + decay * np.eye(len(M0))
    out = {"decay": float(decay), "r_min": None, "r_max": None, "symmetric_bound": 0.0, "certificate": None}
    if np.max(np.linalg.eigvals(shifted).real) >= 0:
        return out
    iv = tolerable_interval(shifted, M1)
    cert = certify_interval(shifted, M1, iv.r_min, iv.r_max)
    out.update(r_min=jsonable_end(iv.r_min), r_max=jsonable_end(iv.r_max),
               symmetric_bound=jsonable_end(symmetric((iv.r_min, iv.r_max))), certificate=cert.to_json())
    return out


def decay_fields(plant, controller, decay: float = DECAY) -> dict:
    """Nominal abscissa and the interval of ``r`` with abscissa ``<= -decay`` (from :func:`decay_interval`).

    ``abscissa_r0`` is the spectral abscissa of the closed loop at ``r = 0``;
    ``decay_interval`` is Lemma 2.1 applied to ``M0 + decay I`` (``M(r) + decay I``
    Hurwitz iff every eigenvalue of ``M(r)`` has real part ``< -decay``), ends
    ``None`` where infinite, or ``None`` when the nominal loop has no such decay.

    Examples
    --------
    >>> from synth import UncertainPlant
    >>> p = UncertainPlant(A=[[1.0]], B=[[1.0]], dB=[[1.0]])   # x' = (1 - 2 (1 + r)) x = (-1 - 2 r) x
    >>> d = decay_fields(p, StaticGain([[-2.0]]), decay=0.5)
    >>> d["abscissa_r0"], d["decay_interval"]
    (-1.0, [-0.25, None])
    """
    M0, _ = uncertain_closed_loop(plant, controller)
    a0 = float(np.max(np.linalg.eigvals(M0).real))
    out = {"abscissa_r0": a0, "decay": float(decay), "decay_interval": None}
    d = decay_interval(plant, controller, decay)
    if d["certificate"] is not None:
        out["decay_interval"] = [d["r_min"], d["r_max"]]
    return out


def downgrade(cert: Certificate, why: str) -> Certificate:
    """``cert`` as ``INACCURATE`` with ``why`` appended (a certificate is never upgraded)."""
    if cert.status is Status.FAILED:
        return cert
    return replace(cert, status=Status.INACCURATE, message=f"{cert.message}; {why}")


def design_record(plant, controller, *, family: str, source: str, role: str, sim_delta: float = 0.02,
                  certified=None, info: Mapping[str, Any] | None = None,
                  values: Mapping[str, Any] | None = None) -> DesignRecord | None:
    """Certified record of one design, or ``None`` if its nominal loop is not Hurwitz.

    Parameters
    ----------
    plant, controller
        The design.
    family, source, role : str
        ``family`` in ``static | quadratic | dynamic``; ``source`` ``synth`` or
        ``thesis``; ``role`` (``info["role"]``) in ``thesis-printed |
        best-static | quadratic | dynamic``.
    sim_delta : float
        Relative distance of the simulation checks from each finite end.
    certified : (bound, Certificate), optional
        The result of :func:`certify_design` if already computed.
    info, values : mapping, optional
        Extra descriptive fields / measured values.

    Examples
    --------
    >>> from synth import UncertainPlant
    >>> p = UncertainPlant(A=[[1.0]], B=[[1.0]], dB=[[1.0]])
    >>> rec = design_record(p, StaticGain([[-2.0]]), family="static", source="synth", role="best-static")
    >>> d = rec.to_json()
    >>> d["r_min"], d["r_max"], d["verified"], d["role"], d["certificate"]["kind"]
    (-0.5, None, True, 'best-static', 'uncertain-interval')
    """
    got = certified if certified is not None else certify_design(plant, controller)
    if got is None:
        return None
    bound, cert = got
    sim = simulation_check(plant, controller, bound, delta=sim_delta)
    vals = {"r_min": jsonable_end(bound[0]), "r_max": jsonable_end(bound[1]),
            "symmetric_bound": jsonable_end(symmetric(bound)), **(values or {})}
    extra = {"role": role, "max_abs_entry": float(np.max(np.abs(controller.parameters))), "simulation": sim,
             **decay_fields(plant, controller), **(info or {})}
    return DesignRecord(family, source, controller=controller_fields(controller), values=vals,
                        certificate=cert, info=extra)
