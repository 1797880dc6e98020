"""Independent checks of a chapter-2 design: simulation beside its bound, rounding of printed gains.

* :func:`simulation_check` -- integrates ``x' = (M0 + r M1) x`` exactly (matrix
  exponential) just inside and just outside each finite end of a verified
  interval and reports whether the state decays / grows there.
* :func:`rounding_sensitivity` -- re-verifies a printed controller with every
  coefficient perturbed within half a unit of its last printed digit, to
  tell "the printed digits do not reproduce the claim" from "rounding".
"""

from __future__ import annotations

import math

import numpy as np
import scipy.linalg as sla

from ..._validate import as_scalar
from ...controllers import uncertain_closed_loop
from ...errors import InvalidValueError
from .common import spectral_abscissa_matrix, verified_bound

__all__ = ["simulation_check", "simulate_growth", "rounding_sensitivity"]


def simulate_growth(M: np.ndarray, *, x0=None, t_final: float | None = None, horizon: float = 20.0) -> dict:
    """Exact solution ``x(t) = expm(M t) x0`` at ``t_final / 2`` and ``t_final``.

    ``t_final`` defaults to ``horizon / max(|alpha|, 1e-3)`` (``alpha`` the
    spectral abscissa) capped at ``1e5``, long enough for a slow mode to show.

    Returns
    -------
    dict
        ``t_final``, ``norm_half``, ``norm_final``, ``decays`` (``norm_final < norm_half``).

    Examples
    --------
    >>> simulate_growth(np.array([[-1.0]]), t_final=2.0)["decays"]
    True
    """
    M = np.asarray(M, dtype=float)
    n = M.shape[0]
    x0 = np.ones(n) / math.sqrt(n) if x0 is None else np.asarray(x0, float)
    if t_final is None:
        alpha = spectral_abscissa_matrix(M)
        t_final = min(horizon / max(abs(alpha), 1e-3), 1e5)
    t_final = as_scalar("t_final", t_final, positive=True)
    x_half = sla.expm(M * (t_final / 2)) @ x0
    x_fin = sla.expm(M * (t_final / 2)) @ x_half
    nh, nf = float(np.linalg.norm(x_half)), float(np.linalg.norm(x_fin))
    return {"t_final": float(t_final), "norm_half": nh, "norm_final": nf, "decays": bool(nf < nh)}


def simulation_check(plant, controller, bound, *, delta: float = 0.02) -> dict:
    """Simulate at ``r = e (1 - delta)`` (inside) and ``e (1 + delta)`` (outside) of each finite end ``e``.

    Parameters
    ----------
    plant, controller
        The design (closed loop built by :func:`synth.uncertain_closed_loop`).
    bound : (r_min, r_max)
        Verified interval.
    delta : float
        Relative distance from the end, ``0 < delta < 1``.

    Returns
    -------
    dict
        ``{"passed": bool, "inconclusive": int, "points": [{"r", "inside", "decays", "conclusive"}, ...]}``;
        passed means decay at every inside point and growth at every outside point
        among the conclusive ones (``|alpha| t_final >= 5``: a mode slower than
        ``1e5`` time units cannot be seen and is counted as inconclusive).

    Examples
    --------
    >>> from synth import UncertainPlant, StaticGain
    >>> p = UncertainPlant(A=[[1.0]], B=[[1.0]], dB=[[1.0]])
    >>> simulation_check(p, StaticGain([[-2.0]]), (-0.5, float("inf")))["passed"]   # x' = (-1 - 2r) x
    True
    """
    delta = as_scalar("delta", delta, positive=True)
    if delta >= 1:
        raise InvalidValueError(f"delta must be in (0, 1); got {delta!r}")
    M0, M1 = uncertain_closed_loop(plant, controller)
    points = []
    for end in bound:
        if not math.isfinite(end):
            continue
        for inside, r in ((True, end * (1 - delta)), (False, end * (1 + delta))):
            M = M0 + r * M1
            g = simulate_growth(M)
            alpha = spectral_abscissa_matrix(M)
            points.append({"r": float(r), "inside": inside, "decays": g["decays"], "t_final": g["t_final"],
                           "conclusive": bool(abs(alpha) * g["t_final"] >= 5.0)})
    conclusive = [p for p in points if p["conclusive"]]
    passed = all(p["decays"] == p["inside"] for p in conclusive)
    return {"passed": bool(passed), "inconclusive": len(points) - len(conclusive), "delta": delta,
            "points": points}


def rounding_sensitivity(plant, controller, *, decimals: int = 4, samples: int = 200, seed: int = 0) -> dict:
    """Lemma 2.1 interval of ``controller`` with each entry perturbed by ``U(-h, h)``, ``h = 0.5 10^-decimals``.

    Returns
    -------
    dict
        ``r_min_range``, ``r_max_range`` (min, max over the stabilizing samples),
        ``stabilizing`` (count), ``samples``, ``half_unit``.

    Examples
    --------
    >>> from synth import UncertainPlant, StaticGain
    >>> p = UncertainPlant(A=[[1.0]], B=[[1.0]], dB=[[1.0]])
    >>> out = rounding_sensitivity(p, StaticGain([[-2.0]]), samples=5)
    >>> out["stabilizing"], out["r_max_range"]
    (5, [inf, inf])
    """
    if not isinstance(decimals, int) or decimals < 0:
        raise InvalidValueError(f"decimals must be a non-negative integer; got {decimals!r}")
    if not isinstance(samples, int) or samples < 1:
        raise InvalidValueError(f"samples must be a positive integer; got {samples!r}")
    h = 0.5 * 10.0 ** (-decimals)
    rng = np.random.default_rng(seed)
    p0 = controller.parameters
    lows, highs = [], []
    for _ in range(samples):
        b = verified_bound(plant, controller.with_parameters(p0 + rng.uniform(-h, h, p0.size)))
        if b is not None:
            lows.append(b[0])
            highs.append(b[1])
    rng_of = lambda v: [float(np.min(v)), float(np.max(v))] if v else [float("nan"), float("nan")]
    return {"r_min_range": rng_of(lows), "r_max_range": rng_of(highs), "stabilizing": len(lows),
            "samples": samples, "half_unit": h}
