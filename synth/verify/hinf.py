"""Certified H-infinity norm of a stable retarded delay system.

For ``G(s) = C(s) M(s)^{-1} B(s) + D`` with ``M(s) = s I - A0 - sum_k A_k
e^{-s tau_k}``, ``B(s) = B + sum_i B_i e^{-s h_i}``, ``C(s) = C + sum_i C_i
e^{-s g_i}`` (a :class:`synth.DelaySystem` with inputs and outputs),
:func:`hinf_norm` returns ``||G||_inf = sup_w sigma_max(G(j w))`` between a
lower bound (a sampled value: the norm is at least any sample) and an upper
bound that holds *between* the samples:

* **Stability first.** The norm is finite only for a stable system; stability
  is proven by the argument-principle counts of
  :func:`synth.verify.certify_delay_loop`.  An unstable or unproven system gets
  a ``FAILED`` result and no number.
* **Lipschitz bound on an interval.**  With ``r = ||M(jw)^{-1}||`` and
  ``|w' - w| <= h``: ``||M(jw') - M(jw)|| <= h L``, ``L = 1 + sum_k tau_k
  ||A_k||``; if ``delta = h L r < 1`` then ``||M(jw')^{-1}|| <= r / (1 -
  delta)`` (Neumann series), and the three-term split of ``G(jw') - G(jw)``
  gives ``sigma_max(G(jw')) <= sigma_max(G(jw)) + h LC r' b' + c r r' h L b'
  + c r h LB`` (``c = ||C(jw)||``, ``b' = ||B(jw)|| + h LB``, ``r' = r/(1 -
  delta)``, ``LB = sum_i h_i ||B_i||``, ``LC = sum_i g_i ||C_i||``).  Each
  interval ``[a, b]`` takes the bound from its nearer endpoint (``h = (b -
  a)/2``); intervals are bisected until every bound is at most ``lower (1 +
  rtol)``.  This is the derivative-bound alternative to the level-set method
  of Michiels & Gumussoy (SIAM J. Matrix Anal. Appl. 31, 2010) that TDS-CONTROL's
  ``tds_hinfnorm`` uses; the bound needs no eigenvalue solve to be trusted.
* **High frequencies.**  For ``|w| >= W > alpha = ||A0|| + sum_k ||A_k||``:
  ``||M(jw)^{-1}|| <= 1 / (|w| - alpha)``, so ``sigma_max(G(jw)) <= ||D|| +
  ||C||_sum ||B||_sum / (W - alpha)``.  ``W`` is chosen so that this tail is
  at most the target; since ``G(jw) -> D`` (``D`` is not delayed), ``||D||``
  is also a lower bound (reached as ``w -> inf``: ``frequency = inf``).
  Delayed feedthrough is not covered (``DelaySystem`` has none).
* Floating point: ``r`` is computed as ``1 / (s_min - 16 n eps s_max)`` and the
  sampled ``sigma_max(G)`` is inflated by the solve's error bound ``16 n eps
  c b r^2 s_max`` before it enters the upper bound.

Only ``w >= 0`` is scanned: the matrices are real, so ``G(-jw) = conj(G(jw))``.
"""

from __future__ import annotations

import heapq
import math
from dataclasses import dataclass

import numpy as np
from scipy.optimize import minimize_scalar

from ..errors import InvalidValueError
from ..systems import DelaySystem
from .certificate import Certificate, Status
from .certify import certify_delay_loop

__all__ = ["HinfNormResult", "hinf_norm", "sigma_max_samples"]

_EPS = np.finfo(float).eps
_CHUNK = 2048


@dataclass(frozen=True)
class HinfNormResult:
    """The H-infinity norm of one system, with its proof.

    Attributes
    ----------
    system : DelaySystem
    value : float or None
        The norm (= ``lower``, the largest evaluated ``sigma_max(G(jw))``);
        ``None`` when the system is not proven stable or the scan failed.
    frequency : float or None
        Where ``value`` is attained (``inf``: approached as ``w -> inf``, where
        ``G -> D``).
    lower, upper : float or None
        Proven bounds ``lower <= ||G||_inf <= upper`` (``upper`` is a bound
        between samples too, and over the tail).
    certificate : Certificate
        ``kind="hinf-norm"``; ``CERTIFIED`` iff stability is proven and
        ``upper - lower <= rtol * lower``; ``INACCURATE`` when the sample
        budget ran out (``upper`` is then still a valid bound); ``FAILED``
        when stability is not proven.
    stability : Certificate
        The :func:`certify_delay_loop` certificate of the state equation.
    """

    system: DelaySystem
    value: float | None
    frequency: float | None
    lower: float | None
    upper: float | None
    certificate: Certificate
    stability: Certificate

    @property
    def status(self) -> Status:
        return self.certificate.status

    @property
    def certified(self) -> bool:
        return self.certificate.certified


class _Evaluator:
    """Batched samples of ``sigma_max(G(jw))`` and the quantities of the interval bound."""

    def __init__(self, system: DelaySystem) -> None:
        self.s = system
        self.n = system.n
        self.count = 0

    def __call__(self, ws: np.ndarray):
        ws = np.asarray(ws, dtype=float)
        out = [self._chunk(ws[i:i + _CHUNK]) for i in range(0, ws.size, _CHUNK)]
        return tuple(np.concatenate([o[k] for o in out]) for k in range(4))

    def _chunk(self, w: np.ndarray):
        s, n = self.s, self.n
        self.count += w.size
        jw = 1j * w[:, None, None]
        M = jw * np.eye(n) - s.A0
        for Ak, tk in zip(s.matrices, s.delays):
            M = M - Ak * np.exp(-jw * tk)
        Bw = np.broadcast_to(s.B.astype(complex), (w.size,) + s.B.shape)
        for Bi, hi in s.B_delayed:
            Bw = Bw + Bi * np.exp(-jw * hi)
        Cw = np.broadcast_to(s.C.astype(complex), (w.size,) + s.C.shape)
        for Ci, gi in s.C_delayed:
            Cw = Cw + Ci * np.exp(-jw * gi)
        svM = np.linalg.svd(M, compute_uv=False)
        smax, smin = svM[:, 0], svM[:, -1]
        guard = 16.0 * n * _EPS * smax
        with np.errstate(divide="ignore"):
            r = np.where(smin > guard, 1.0 / np.maximum(smin - guard, 1e-300), np.inf)
        G = Cw @ np.linalg.solve(M, Bw) + s.D
        g = np.linalg.svd(G, compute_uv=False)[:, 0]
        b = np.linalg.svd(Bw, compute_uv=False)[:, 0]
        c = np.linalg.svd(Cw, compute_uv=False)[:, 0]
        with np.errstate(invalid="ignore", over="ignore"):
            g_up = g * (1.0 + 8.0 * _EPS) + guard * c * b * r * r
        return g, g_up, r, np.stack([b, c], axis=1)


def sigma_max_samples(system: DelaySystem, frequencies) -> np.ndarray:
    """``sigma_max(G(j w))`` at each frequency (no bound, no stability check).

    Examples
    --------
    >>> s = DelaySystem([[-1.0]], B=[[1.0]], C=[[1.0]])
    >>> sigma_max_samples(s, [0.0, 1.0]).round(6).tolist()  # |1/(jw + 1)|
    [1.0, 0.707107]
    """
    if not isinstance(system, DelaySystem) or not system.has_io:
        raise InvalidValueError("system must be a synth.DelaySystem with inputs and outputs (B=, C=)")
    return _Evaluator(system)(np.atleast_1d(np.asarray(frequencies, dtype=float)))[0]


def _bound(h, g_up, r, bc, L, LB, LC):
    """Upper bound of sigma_max(G) within distance h of a sample (module docstring)."""
    b, c = bc[..., 0], bc[..., 1]
    with np.errstate(invalid="ignore", over="ignore", divide="ignore"):
        delta = h * L * r
        rp = np.where(delta < 1.0, r / np.maximum(1.0 - delta, 1e-300), np.inf)
        bp = b + h * LB
        out = g_up + h * LC * rp * bp + c * r * rp * h * L * bp + c * r * h * LB
    return np.where(np.isfinite(out), out, np.inf)


def _validate(system, rtol, max_evaluations, grid):
    if not isinstance(system, DelaySystem):
        raise InvalidValueError(f"system must be a synth.DelaySystem; got {type(system).__name__}")
    if not system.has_io:
        raise InvalidValueError("system has no inputs and outputs: build it with DelaySystem(..., B=, C=, D=)")
    if isinstance(rtol, bool) or not isinstance(rtol, (int, float)) or not (0.0 < rtol < 1.0):
        raise InvalidValueError(f"rtol must be a number in (0, 1); got {rtol!r}")
    for name, v, lo in (("max_evaluations", max_evaluations, 100), ("grid", grid, 8)):
        if isinstance(v, bool) or not isinstance(v, (int, np.integer)) or v < lo:
            raise InvalidValueError(f"{name} must be an integer >= {lo}; got {v!r}")


def _norm2(M) -> float:
    return float(np.linalg.norm(M, 2)) if np.size(M) else 0.0


def hinf_norm(system: DelaySystem, *, rtol: float = 1e-3, max_evaluations: int = 200_000,
              grid: int = 200) -> HinfNormResult:
    """Certified H-infinity norm ``sup_w sigma_max(G(j w))`` of a stable retarded delay system.

    Parameters
    ----------
    system : DelaySystem
        With inputs and outputs: ``G(s) = C(s) (sI - A0 - sum_k A_k
        e^{-s tau_k})^{-1} B(s) + D`` (see :class:`synth.DelaySystem`).
    rtol : float
        Relative gap ``(upper - lower) / lower`` to certify (default 1e-3).
    max_evaluations : int
        Budget of frequency samples for the bisection (default 200 000).
    grid : int
        Logarithmic start grid (default 200 points, plus 0 and the imaginary
        parts of the rightmost roots).

    Returns
    -------
    HinfNormResult
        ``value = lower`` and ``upper`` with the certificate; the
        certificate's figures: ``L`` (Lipschitz constant of ``M(jw)``),
        ``LB``, ``LC``, ``alpha`` (``sum ||A_k||``), ``W`` and ``tail_bound``
        (the bound on ``|w| >= W``), ``intervals`` (checked), ``evaluations``,
        ``max_interval_bound``, ``rtol``, ``abscissa``.

    Raises
    ------
    InvalidValueError
        ``system`` is not a DelaySystem with inputs and outputs; bad ``rtol``,
        ``max_evaluations`` or ``grid``.

    Examples
    --------
    ``1 / (s + 2 + e^{-s})``: ``|G(0)| = 1/3``, but the peak is near ``w = 1.98``:

    >>> s = DelaySystem([[-2.0]], [([[-1.0]], 1.0)], B=[[1.0]], C=[[1.0]])
    >>> r = hinf_norm(s)
    >>> r.status.value, round(r.value, 4), round(r.frequency, 2), r.upper <= r.value * (1 + 1e-3)
    ('certified', 0.5202, 1.98, True)
    >>> hinf_norm(DelaySystem([[1.0]], B=[[1.0]], C=[[1.0]])).value is None  # unstable
    True
    """
    _validate(system, rtol, max_evaluations, grid)
    stab = certify_delay_loop(system.state_system())

    def failed(msg, figures=None):
        cert = Certificate("hinf-norm", Status.FAILED, None, msg, {"abscissa": stab.value, **(figures or {})})
        return HinfNormResult(system, None, None, None, None, cert, stab)

    if stab.figures.get("stable") is not True:
        if stab.figures.get("stable") is False:
            return failed(f"the system is unstable (spectral abscissa {stab.value:.6g} >= 0): "
                          "the H-infinity norm is infinite")
        return failed(f"stability could not be proven ({stab.message}); no norm is reported")

    s = system
    alpha = _norm2(s.A0) + sum(_norm2(M) for M in s.matrices)
    L = 1.0 + sum(t * _norm2(M) for M, t in zip(s.matrices, s.delays))
    LB = sum(h * _norm2(M) for M, h in s.B_delayed)
    LC = sum(g * _norm2(M) for M, g in s.C_delayed)
    bsum = _norm2(s.B) + sum(_norm2(M) for M, _ in s.B_delayed)
    csum = _norm2(s.C) + sum(_norm2(M) for M, _ in s.C_delayed)
    dnorm = _norm2(s.D)
    figures = {"abscissa": stab.value, "alpha": alpha, "L": L, "LB": LB, "LC": LC, "norm_D": dnorm, "rtol": rtol}
    if bsum * csum == 0.0:  # G == D
        cert = Certificate("hinf-norm", Status.CERTIFIED, dnorm, "G(s) = D: the norm is sigma_max(D)",
                           {**figures, "intervals": 0, "evaluations": 0})
        return HinfNormResult(system, dnorm, 0.0, dnorm, dnorm, cert, stab)

    ev = _Evaluator(s)
    W0 = 2.0 * alpha + 1.0
    roots = [abs(float(im)) for _, im in stab.figures.get("roots", [])]
    ws = np.unique(np.concatenate([[0.0], np.logspace(math.log10(W0) - 6, math.log10(W0), grid), roots]))
    g, g_up, r, bc = ev(ws)
    if not np.all(np.isfinite(g)):
        return failed("sigma_max(G(jw)) is not finite on the start grid (a root on the imaginary axis?)", figures)

    # lower bound: best sample, refined locally, or ||D|| approached as w -> inf
    def refine(ws, g):
        best_w, best_g = float(ws[np.argmax(g)]), float(np.max(g))
        for i in np.argsort(g)[::-1][:5]:
            lo, hi = float(ws[max(i - 1, 0)]), float(ws[min(i + 1, ws.size - 1)])
            if hi <= lo:
                continue
            res = minimize_scalar(lambda w: -float(ev(np.array([w]))[0][0]), bounds=(lo, hi), method="bounded",
                                  options={"xatol": 1e-12 * (1.0 + hi)})
            if -res.fun > best_g:
                best_w, best_g = float(res.x), float(-res.fun)
        return best_w, best_g

    peak_w, lower = refine(ws, g)
    if dnorm > lower:
        peak_w, lower = math.inf, dnorm
    target = lower * (1.0 + rtol)
    if not target > dnorm:  # G vanishes on the grid: no relative certificate is possible
        return failed(f"sigma_max(G(jw)) = {lower:.3g} on the whole start grid: no relative bound can be certified",
                      figures)
    W = alpha + csum * bsum / (target - dnorm) * (1.0 + 1e-9) + 1e-12
    tail = dnorm + csum * bsum / (W - alpha)
    if W > ws[-1]:
        extra = np.logspace(math.log10(ws[-1]), math.log10(W), 64)[1:]
        eg, egu, er, ebc = ev(extra)
        ws, g, g_up, r, bc = (np.concatenate(p) for p in ((ws, extra), (g, eg), (g_up, egu), (r, er), (bc, ebc)))
    keep = ws <= W
    ws, g, g_up, r, bc = ws[keep], g[keep], g_up[keep], r[keep], bc[keep]
    if ws[-1] < W:
        ew = np.array([W])
        eg, egu, er, ebc = ev(ew)
        ws, g, g_up, r, bc = (np.concatenate(p) for p in ((ws, ew), (g, eg), (g_up, egu), (r, er), (bc, ebc)))
    if float(np.max(g)) > lower:
        peak_w, lower = float(ws[np.argmax(g)]), float(np.max(g))
        target = lower * (1.0 + rtol)

    # intervals between consecutive samples: (a, b, data at a, data at b)
    pts = [(float(ws[i]), float(g[i]), float(g_up[i]), float(r[i]), bc[i]) for i in range(ws.size)]
    todo = list(zip(pts[:-1], pts[1:]))
    done_max = -math.inf
    intervals = 0
    exhausted = False
    while todo:
        a_pts = np.array([p[0][0] for p in todo])
        b_pts = np.array([p[1][0] for p in todo])
        h = 0.5 * (b_pts - a_pts)
        ba = _bound(h, np.array([p[0][2] for p in todo]), np.array([p[0][3] for p in todo]),
                    np.array([p[0][4] for p in todo]), L, LB, LC)
        bb = _bound(h, np.array([p[1][2] for p in todo]), np.array([p[1][3] for p in todo]),
                    np.array([p[1][4] for p in todo]), L, LB, LC)
        ub = np.maximum(ba, bb)
        ok = ub <= target
        intervals += int(np.count_nonzero(ok))
        if np.any(ok):
            done_max = max(done_max, float(np.max(ub[ok])))
        bad = [todo[i] for i in np.flatnonzero(~ok)]
        if not bad:
            todo = []
            break
        mids = np.array([0.5 * (p[0][0] + p[1][0]) for p in bad])
        widths = np.array([p[1][0] - p[0][0] for p in bad])
        if ev.count + mids.size > max_evaluations or np.any(widths <= 1e-14 * (1.0 + mids)):
            exhausted = True
            done_max = max(done_max, float(np.max(ub[~ok])))
            intervals += len(bad)
            break
        mg, mgu, mr, mbc = ev(mids)
        if float(np.max(mg)) > lower:
            peak_w, lower = float(mids[np.argmax(mg)]), float(np.max(mg))
            target = lower * (1.0 + rtol)
        todo = []
        for k, (pa, pb) in enumerate(bad):
            pm = (float(mids[k]), float(mg[k]), float(mgu[k]), float(mr[k]), mbc[k])
            todo.append((pa, pm))
            todo.append((pm, pb))

    if math.isfinite(peak_w):  # final polish of the peak (only raises the lower bound)
        h0 = max(1e-9 * (1.0 + peak_w), 1e-6 * W)
        res = minimize_scalar(lambda w: -float(ev(np.array([w]))[0][0]), method="bounded",
                              bounds=(max(peak_w - h0, 0.0), peak_w + h0), options={"xatol": 1e-13 * (1.0 + peak_w)})
        if -res.fun > lower:
            peak_w, lower = float(res.x), float(-res.fun)
    upper = max(done_max, tail)
    figures.update(W=W, tail_bound=tail, intervals=intervals, evaluations=ev.count, max_interval_bound=done_max,
                   lower=lower, upper=upper, frequency=peak_w)
    gap = (upper - lower) / lower if lower > 0 else (0.0 if upper <= 0 else math.inf)
    if exhausted or not math.isfinite(upper) or gap > rtol:
        why = (f"the sample budget ({max_evaluations}) ran out" if exhausted else f"gap {gap:.3g} > rtol {rtol:g}")
        cert = Certificate("hinf-norm", Status.INACCURATE, lower,
                           f"||G||_inf in [{lower:.10g}, {upper:.10g}] not certified to rtol {rtol:g}: {why}", figures)
    else:
        cert = Certificate("hinf-norm", Status.CERTIFIED, lower,
                           f"||G||_inf in [{lower:.10g}, {upper:.10g}] (stable by root counts; {intervals} frequency "
                           f"intervals on [0, {W:.4g}] bounded by L = {L:.4g}; tail bound {tail:.6g} beyond)", figures)
    return HinfNormResult(system, lower, peak_w, lower, upper, cert, stab)
