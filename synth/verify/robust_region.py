"""Robust to uncertainty and delay at once: certified boxes and regions in ``(r, t)``.

The closed loop ``x' = (P0 + r Q0) x + sum_k (P_k + r Q_k) x(t - t tau_k)``
(:class:`~synth.verify.robust_family.AffineDelayFamily`) is a retarded delay
system whose roots move continuously with ``(r, t)``, and roots with ``Re s >=
-sigma`` stay bounded (``|s| <= W``).  So the number of roots in ``Re s >=
-sigma`` is constant on a connected box of ``(r, t)`` as long as no root lies
on the line ``Re s = -sigma`` (the D-subdivision argument: Neimark 1949;
Hale & Verduyn Lunel, *Introduction to Functional Differential Equations*,
1993, for the continuity of the roots).  :func:`certify_robust_region`
therefore proves "every root has ``Re < -sigma`` for every ``r in [-R, R]``
and every ``t in [0, tau_bar]``" by

1. the certified abscissa at one interior point (:func:`certify_delay_loop`),
2. the absence of roots of ``det Delta(-sigma + j w; r, t)`` on the whole box
   ``[0, W] x [-R, R] x [0, tau_bar]`` -- a branch and bound on
   ``sigma_min(Delta)`` with Lipschitz bounds (:mod:`._region_bnb`), no grid.

:func:`robust_region` draws the region itself: for each ``r`` of a grid,
every stability window in ``t`` (:func:`synth.stability_windows`, certified
per ``r``), windows away from ``t = 0`` included.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from .._validate import as_scalar
from ..errors import InvalidValueError
from ._region_bnb import exclude_roots
from .certificate import Certificate, Status
from .certify import abscissa_text, certify_delay_loop
from .robust_family import AffineDelayFamily, family_from
from .windows import stability_windows

__all__ = ["certify_robust_region", "certify_family_box", "robust_region", "RobustRegion", "sub_box_certificate"]

KIND = "robust-region"


def _as_family(plant: Any, controller: Any) -> AffineDelayFamily:
    if isinstance(plant, AffineDelayFamily):
        if controller is not None:
            raise InvalidValueError("controller must be None when plant is already an AffineDelayFamily")
        return plant
    return family_from(plant, controller)


def _neg(decay: float) -> str:
    return f"{-decay:g}" if decay else "0"


def _check_int(name: str, v: Any, lo: int) -> int:
    if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
        raise InvalidValueError(f"{name} must be an integer >= {lo}; got {v!r}")
    return int(v)


def _point(fam: AffineDelayFamily, r: float, t: float, decay: float) -> Certificate:
    return certify_delay_loop(fam.at(r, t), decay=decay)


def certify_family_box(family: AffineDelayFamily, r_range: tuple[float, float], t_range: tuple[float, float], *,
                       decay: float = 0.0, max_cells: int = 400000, corners: bool = True) -> Certificate:
    """Certify that every root has ``Re < -decay`` for every ``(r, t)`` in a box.

    The lower-level form of :func:`certify_robust_region` (same proof, same
    certificate) on a general box ``[r_lo, r_hi] x [t_lo, t_hi]`` of an
    :class:`~synth.verify.robust_family.AffineDelayFamily`; e.g. a stability
    window in ``t`` that does not contain ``t = 0``.

    ``corners=False`` skips the first look at the four corners (a quick FAILED where a corner is
    certified unstable; the proof itself is the interior point and the branch and bound), for a caller
    whose own samples have just found the corners stable (:func:`synth.maximize_robust_region`'s search
    grid holds them): a box with an unstable corner is then not certified either, since the roots
    cross ``Re s = -decay`` inside it, and the branch and bound cannot clear that crossing.

    Examples
    --------
    ``x' = x - 3 (1 + r) x(t - t)`` is stable for ``t`` below
    ``arccos(1/g)/sqrt(g^2 - 1)`` at the largest gain ``g = 3 (1 + r)``:

    >>> fam = AffineDelayFamily([[1.0]], [[0.0]], [([[-3.0]], [[-3.0]], 1.0)])
    >>> g = 3.3; tc = float(np.arccos(1 / g) / np.sqrt(g * g - 1))
    >>> certify_family_box(fam, (-0.1, 0.1), (0.0, 0.98 * tc)).status.value
    'certified'
    >>> certify_family_box(fam, (-0.1, 0.1), (0.0, 1.02 * tc)).status.value
    'failed'
    """
    if not isinstance(family, AffineDelayFamily):
        raise InvalidValueError(f"family must be an AffineDelayFamily; got {type(family).__name__}")
    try:
        r_lo, r_hi = (as_scalar("r_range", v) for v in r_range)
        t_lo, t_hi = (as_scalar("t_range", v, nonnegative=True) for v in t_range)
    except (TypeError, ValueError) as exc:
        if isinstance(exc, InvalidValueError):
            raise
        raise InvalidValueError("r_range and t_range must be pairs (lo, hi) of finite numbers") from None
    if r_hi < r_lo:
        raise InvalidValueError(f"r_range must have lo <= hi; got ({r_lo!r}, {r_hi!r})")
    if t_hi < t_lo:
        raise InvalidValueError(f"t_range must have lo <= hi; got ({t_lo!r}, {t_hi!r})")
    decay = as_scalar("decay", decay, nonnegative=True)
    max_cells = _check_int("max_cells", max_cells, 1000)
    box = {"r": [r_lo, r_hi], "t": [t_lo, t_hi]}
    figures: dict = {"box": box, "decay": decay, "ray_taus": list(family.taus), "n": family.n,
                     "method": "branch-and-bound on sigma_min(Delta(-decay + j w; r, t)), Lipschitz bounds"}
    # 1. corners first (the likeliest unstable points; cheap), then the interior point
    corner_points = [(r, t) for r in (r_lo, r_hi) for t in (t_lo, t_hi)] if corners else []
    corner_abscissa = []
    for r, t in corner_points:
        c = _point(family, r, t, decay)
        corner_abscissa.append([r, t, c.value, c.figures.get("stable")])
        if c.certified and c.figures.get("stable") is False:
            figures.update(corners=corner_abscissa, counterexample={"r": r, "t": t, "abscissa": c.value})
            return Certificate(KIND, Status.FAILED, None,
                               f"not robustly stable: at r = {r:.6g}, t = {t:.6g} the certified abscissa "
                               f"{c.value:.6g} is >= -decay = {_neg(decay)}", figures)
    figures["corners"] = corner_abscissa
    rc, tc = 0.5 * (r_lo + r_hi), 0.5 * (t_lo + t_hi)
    inner = _point(family, rc, tc, decay)
    figures["interior"] = {"r": rc, "t": tc, "abscissa": inner.value, "status": inner.status.value,
                           "stable": inner.figures.get("stable")}
    if inner.figures.get("stable") is False and inner.certified:
        figures["counterexample"] = {"r": rc, "t": tc, "abscissa": inner.value}
        return Certificate(KIND, Status.FAILED, None,
                           f"not robustly stable: the interior point r = {rc:.6g}, t = {tc:.6g} has certified "
                           f"abscissa {inner.value:.6g} >= -decay", figures)
    if inner.figures.get("stable") is not True:
        return Certificate(KIND, Status.INACCURATE, None,
                           f"stability at the interior point (r = {rc:.6g}, t = {tc:.6g}) is not proven: "
                           f"{inner.message}", figures)
    # 2. no root on Re s = -decay anywhere in the box
    res = exclude_roots(family, r_lo, r_hi, t_lo, t_hi, decay, max_cells)
    figures.update(cells=res.cells, max_cells=max_cells, W=res.W, depth=res.depth, similarity_residual=res.eta,
                   similarity_cond=res.cond, slabs=res.slabs,
                   min_margin=None if not math.isfinite(res.min_margin) else res.min_margin)
    if res.excluded:
        return Certificate(KIND, Status.CERTIFIED, float(min(-r_lo, r_hi)),
                           f"every root has Re < {_neg(decay)} on r in [{r_lo:.6g}, {r_hi:.6g}], t in "
                           f"[{t_lo:.6g}, {t_hi:.6g}]: stable at (r, t) = ({rc:.4g}, {tc:.4g}) (abscissa "
                           f"{abscissa_text(inner, 4)}) and no root on Re s = {_neg(decay)}, |Im s| <= {res.W:.4g} "
                           f"({res.cells} cells)", figures)
    # not proven: look for a certified unstable point where the search got stuck
    suspects = list(res.worst)
    if res.near_root is not None:
        w, r, t, sm = res.near_root
        figures["near_root"] = {"omega": w, "r": r, "t": t, "sigma_min": sm}
        dr, dt = 1e-3 * (r_hi - r_lo), 1e-3 * (t_hi - t_lo)
        near = [(min(r_hi, max(r_lo, r + a * dr)), min(t_hi, max(t_lo, t + b * dt)))
                for a, b in ((0, 1), (0, -1), (1, 0), (-1, 0))]
        suspects = [(r, t)] + near + suspects
    for r, t in suspects[:9]:
        c = _point(family, r, t, decay)
        if c.certified and c.figures.get("stable") is False:
            figures["counterexample"] = {"r": r, "t": t, "abscissa": c.value}
            return Certificate(KIND, Status.FAILED, None,
                               f"not robustly stable: at r = {r:.6g}, t = {t:.6g} the certified abscissa "
                               f"{c.value:.6g} is >= -decay = {_neg(decay)}", figures)
    why = ("a root lies on (or within rounding of) the line Re s = -decay inside the box"
           if res.near_root is not None else f"the cell budget max_cells = {max_cells} was hit")
    return Certificate(KIND, Status.INACCURATE, float(min(-r_lo, r_hi)),
                       f"not proven: {why} (the box may touch the stability boundary); "
                       f"shrink the box or raise max_cells", figures)


def sub_box_certificate(certificate: Certificate | None, r_range: tuple[float, float],
                        t_range: tuple[float, float], decay: float = 0.0) -> Certificate | None:
    """The certificate of a box inside a CERTIFIED box of the same loop (no new computation), or ``None``.

    A CERTIFIED ``robust-region`` certificate proves ``Re s < -decay0`` for every root at every
    ``(r, t)`` of its box ``figures["box"]``; so the claim holds on every sub-box, with every
    ``decay <= decay0``.  Returns a CERTIFIED certificate of ``r_range x t_range`` that cites the
    containing box (``figures["contained_in"]``: its box, decay and message), or ``None`` when
    ``certificate`` is not a CERTIFIED ``robust-region`` certificate, the box is not inside its box,
    or ``decay`` exceeds its decay.  The caller answers for the loop being the same family (e.g.
    :func:`synth.design.robust_region.maximize_robust_region` checks the controller).

    Examples
    --------
    >>> fam = AffineDelayFamily([[1.0]], [[0.0]], [([[-3.0]], [[-3.0]], 1.0)])
    >>> c = certify_family_box(fam, (-0.1, 0.1), (0.0, 0.3))
    >>> sub_box_certificate(c, (-0.05, 0.1), (0.0, 0.2)).status.value
    'certified'
    >>> sub_box_certificate(c, (-0.05, 0.1), (0.0, 0.31)) is None  # t beyond the certified box
    True
    """
    if certificate is None or certificate.kind != KIND or not certificate.certified:
        return None
    box, decay0 = certificate.figures.get("box") or {}, certificate.figures.get("decay")
    try:
        (R0, R1), (T0, T1) = box["r"], box["t"]
        (r_lo, r_hi), (t_lo, t_hi) = (float(v) for v in r_range), (float(v) for v in t_range)
    except (KeyError, TypeError, ValueError):
        return None
    decay = float(decay)
    if decay0 is None or not (decay <= decay0 and R0 <= r_lo <= r_hi <= R1 and T0 <= t_lo <= t_hi <= T1):
        return None
    figures = {"box": {"r": [r_lo, r_hi], "t": [t_lo, t_hi]}, "decay": decay,
               "ray_taus": certificate.figures.get("ray_taus"), "n": certificate.figures.get("n"),
               "method": "contained in a certified box of the same loop (every root has Re < -decay there)",
               "contained_in": {"box": {"r": [R0, R1], "t": [T0, T1]}, "decay": decay0,
                                "message": certificate.message}}
    return Certificate(KIND, Status.CERTIFIED, float(min(-r_lo, r_hi)),
                       f"every root has Re < {_neg(decay)} on r in [{r_lo:.6g}, {r_hi:.6g}], t in "
                       f"[{t_lo:.6g}, {t_hi:.6g}]: the box lies in the certified box r in [{R0:.6g}, {R1:.6g}], "
                       f"t in [{T0:.6g}, {T1:.6g}] (decay {decay0:g})", figures)


def certify_robust_region(plant: Any, controller: Any, R: float, tau_bar: float, *, decay: float = 0.0,
                          max_cells: int = 400000) -> Certificate:
    """Certify exponential stability for every ``r in [-R, R]`` and every loop delay ``t in [0, tau_bar]``.

    Parameters
    ----------
    plant : object with ``.at(r) -> DelayedFeedbackPlant``, or an AffineDelayFamily
        The uncertain delayed plant (its delays give the delay direction, see
        :mod:`synth.verify.robust_family`); with a family, ``controller`` is None.
    controller : StaticGain or DynamicController or None
    R : float
        Half-width of the uncertainty interval, ``>= 0``.
    tau_bar : float
        Largest loop delay, ``>= 0``.
    decay : float
        Required decay rate: every root must satisfy ``Re < -decay``.
    max_cells : int
        Budget of the branch and bound.

    Returns
    -------
    Certificate
        ``kind="robust-region"``, ``value = R``.  ``CERTIFIED`` iff the proof
        of the module docstring went through; ``FAILED`` when a point of the
        box has a certified abscissa ``>= -decay`` (``figures["counterexample"]``);
        ``INACCURATE`` when neither (budget hit, the box touches the boundary,
        the interior point unproven).  ``figures``: ``box``, ``corners``
        (``[r, t, abscissa, stable]``), ``interior``, ``cells``, ``W``
        (frequency bound), ``depth``, ``min_margin`` (smallest slack of a
        cleared cell), ``decay``.

    Raises
    ------
    InvalidValueError
        Negative or non-finite ``R``, ``tau_bar``, ``decay``; a bad budget; a plant without ``.at``.

    Examples
    --------
    The plant ``1/(s - 1)`` with gain ``1 + r`` and the static gain ``K = -3``:

    >>> from synth import StaticGain, UncertainPlant
    >>> from synth.verify.robust_family import UncertainDelayedPlant
    >>> p = UncertainDelayedPlant(UncertainPlant([[1.0]], [[1.0]], dB=[[1.0]]), tau_a=0.1)
    >>> c = certify_robust_region(p, StaticGain([[-3.0]]), 0.2, 0.3)
    >>> c.status.value, c.figures["cells"] > 0
    ('certified', True)
    """
    fam = _as_family(plant, controller)
    R = as_scalar("R", R, nonnegative=True)
    tau_bar = as_scalar("tau_bar", tau_bar, nonnegative=True)
    return certify_family_box(fam, (-R, R), (0.0, tau_bar), decay=decay, max_cells=max_cells)


@dataclass(frozen=True)
class RobustRegion:
    """Result of :func:`robust_region`: the stability region in the ``(r, t)`` plane.

    Attributes
    ----------
    r : tuple of float
        The grid of ``r``.
    windows : tuple of tuple of (t_lo, t_hi)
        For each ``r``, every stability window in ``t`` on ``[0, t_max]``.
    certificates : tuple of Certificate
        For each ``r``, the ``stability-windows`` certificate of :func:`synth.stability_windows`.
    t_max : float
    tau_bar : tuple of float
        For each ``r``, the end of the window that starts at ``t = 0`` (0 when unstable without delay).
    """

    r: tuple[float, ...]
    windows: tuple[tuple[tuple[float, float], ...], ...]
    certificates: tuple[Certificate, ...]
    t_max: float
    tau_bar: tuple[float, ...]

    @property
    def certified(self) -> bool:
        """Every per-``r`` certificate is CERTIFIED."""
        return all(c.certified for c in self.certificates)

    def points(self, certified_only: bool = True) -> list[tuple[float, float, float]]:
        """``(r, t_lo, t_hi)`` for every window (of certified rows only, by default)."""
        return [(r, lo, hi) for r, ws, c in zip(self.r, self.windows, self.certificates)
                if c.certified or not certified_only for lo, hi in ws]

    def to_json(self) -> dict:
        return {"r": list(self.r), "t_max": self.t_max, "tau_bar": list(self.tau_bar),
                "windows": [[list(w) for w in ws] for ws in self.windows],
                "certificates": [c.to_json() for c in self.certificates]}


def robust_region(plant: Any, controller: Any = None, *, r_range: tuple[float, float] = (-1.0, 1.0),
                  n_r: int = 41, t_max: float = 2.0) -> RobustRegion:
    """Every stability window in the loop delay ``t`` for each ``r`` of a grid.

    For each ``r`` of ``n_r`` equally spaced points of ``r_range``,
    :func:`synth.stability_windows` of the loop at ``r`` along its ray
    (``t in [0, t_max]``): all crossings, their directions and a root-free
    count in each window, so the region may hold several windows per ``r``
    and windows that do not contain ``t = 0`` (loops stabilized by delay).
    A box of the region is proven by :func:`certify_robust_region` or
    :func:`certify_family_box`; the grid only draws it.

    Examples
    --------
    >>> fam = AffineDelayFamily([[1.0]], [[0.0]], [([[-3.0]], [[-3.0]], 1.0)])
    >>> reg = robust_region(fam, r_range=(-0.5, 0.5), n_r=3, t_max=2.0)
    >>> [round(x, 4) for x in reg.tau_bar], reg.certified
    ([0.7523, 0.4352, 0.3069], True)
    """
    fam = _as_family(plant, controller)
    try:
        r_lo, r_hi = (as_scalar("r_range", v) for v in r_range)
    except TypeError:
        raise InvalidValueError("r_range must be a pair (lo, hi)") from None
    if r_hi < r_lo:
        raise InvalidValueError(f"r_range must have lo <= hi; got ({r_lo!r}, {r_hi!r})")
    n_r = _check_int("n_r", n_r, 1)
    t_max = as_scalar("t_max", t_max, positive=True)
    rs = np.linspace(r_lo, r_hi, n_r) if n_r > 1 else np.array([0.5 * (r_lo + r_hi)])
    wins, certs, bars = [], [], []
    for r in rs:
        sw = stability_windows(fam.ray(float(r)), t_max)
        wins.append(tuple((float(a), float(b)) for a, b in sw.windows))
        certs.append(sw.certificate)
        bars.append(next((b for a, b in sw.windows if a == 0.0), 0.0))
    return RobustRegion(tuple(float(r) for r in rs), tuple(wins), tuple(certs), t_max, tuple(float(b) for b in bars))
