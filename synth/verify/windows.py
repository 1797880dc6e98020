"""Stability windows along a ray of delays: every ``s`` in ``[0, s_max]`` at which the system is stable.

The family is ``x' = A0 x + sum_k A_k x(t - s tau_k)`` (the delays ``tau_k``
of ``system`` give the direction; ``s = 1`` is ``system`` itself).  Stability
changes only where a root crosses the imaginary axis, so every window end is
a crossing ``(s*, omega*)`` with ``det Delta(j omega*; s*) = 0``:

* **one delay** -- the Chen-Gu-Nett pencil (:mod:`.margin`) gives every
  crossing frequency ``omega`` and phase ``theta`` at once; the crossings are
  ``tau = (theta + 2 pi k) / omega``, ``k = 0, 1, ...`` (complete);
* **several delays** -- with ``phi = omega s`` the crossing condition reads
  ``j omega in eig(M(phi))``, ``M(phi) = A0 + sum_k A_k e^{-j phi tau_k}``: the
  eigenvalues of ``M(phi)`` are followed on an adaptive grid of ``phi`` in
  ``(0, omega_max s_max]`` (``omega_max = ||A0|| + sum ||A_k||`` bounds every
  crossing frequency) and each change of sign of ``Re`` of an eigenvalue with
  ``Im > 0`` is refined by Newton on ``Delta(j omega; s) v = 0`` (unknowns
  ``omega, s, v``).  Two crossings of opposite direction inside one grid cell
  can be missed; the interior counts below cross-check the bookkeeping.

Each crossing's direction is the sign of ``Re d lambda / d s = -Re(w^H
dDelta/ds v / w^H dDelta/dlambda v)`` (left/right null vectors).  The number of
roots in ``Re >= 0`` is that of the matrix ``A0 + sum A_k`` at ``s = 0`` and
changes by ``2 * direction`` at each crossing (a conjugate pair); the windows
are the pieces where it is 0.  The certificate counts the roots in ``Re >= 0``
by the argument principle at the midpoint of every piece (up to
``max_counts`` pieces) and compares with the bookkeeping.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from .._validate import as_scalar
from ..errors import DimensionError, InvalidValueError
from ..spectrum import unstable_root_count
from ..systems import DelaySystem
from ._crossing import refine_crossing
from .certificate import Certificate, Status
from .margin import _exact_pairs, _polish

__all__ = ["Crossing", "StabilityWindows", "stability_windows"]

TWO_PI = 2.0 * math.pi


@dataclass(frozen=True)
class Crossing:
    """An imaginary-axis crossing of the ray: ``det Delta(j omega; s) = 0``.

    Attributes
    ----------
    s, omega : float
        Ray scale and crossing frequency (``omega > 0``; the conjugate root crosses at ``-omega``).
    direction : int
        ``+1`` the pair moves into ``Re > 0`` as ``s`` grows, ``-1`` out of it, ``0`` undecided.
    rate : float
        ``Re d lambda / d s`` at the crossing.
    residual : float
        ``sigma_min(Delta(j omega; s)) / (1 + omega + ||A0|| + sum ||A_k||)``.
    """

    s: float
    omega: float
    direction: int
    rate: float
    residual: float


@dataclass(frozen=True)
class StabilityWindows:
    """Result of :func:`stability_windows`.

    Attributes
    ----------
    system : DelaySystem
    s_max : float
    windows : tuple of (s_lo, s_hi)
        Maximal intervals of ``[0, s_max]`` on which the ray is exponentially
        stable (open at crossing ends; ``s_lo = 0`` included when stable at 0;
        ``s_hi = s_max`` when the window reaches the end of the ray).
    crossings : tuple of Crossing
        Sorted by ``s``.
    counts : tuple of int
        Predicted roots in ``Re > 0`` on each piece between crossings (``len(crossings) + 1``).
    method : str
        ``"ode"``, ``"pencil"`` (one delay) or ``"sweep"`` (several delays).
    certificate : Certificate
        ``kind="stability-windows"``, ``value`` = number of windows.
    """

    system: DelaySystem
    s_max: float
    windows: tuple[tuple[float, float], ...]
    crossings: tuple[Crossing, ...]
    counts: tuple[int, ...]
    method: str
    certificate: Certificate

    def to_json(self) -> dict:
        """Plain JSON of the windows, crossings and certificate."""
        return {"s_max": self.s_max, "method": self.method, "windows": [list(w) for w in self.windows],
                "crossings": [{"s": c.s, "omega": c.omega, "direction": c.direction, "rate": c.rate,
                               "residual": c.residual} for c in self.crossings],
                "counts": list(self.counts), "certificate": self.certificate.to_json()}


def _norm_scale(system: DelaySystem) -> float:
    return 1.0 + float(np.linalg.norm(system.A0, 2)) + sum(float(np.linalg.norm(M, 2)) for M in system.matrices)


def _ray_delta(system: DelaySystem):
    """``(Delta, dDelta/dlam, dDelta/ds)`` of ``lam I - A0 - sum A_k e^{-lam s tau_k}``."""
    n = system.n
    eye = np.eye(n, dtype=complex)

    def delta(lam, s):
        D, Dl, Ds = lam * eye - system.A0, eye.copy(), np.zeros((n, n), complex)
        for Ak, tk in zip(system.matrices, system.delays):
            e = np.exp(-lam * s * tk)
            D = D - Ak * e
            Dl = Dl + (s * tk * e) * Ak
            Ds = Ds + (lam * tk * e) * Ak
        return D, Dl, Ds

    return delta


def _direction(system: DelaySystem, omega: float, s: float, scale: float) -> tuple[float, float]:
    """``(Re d lambda / d s, residual)`` at the root ``j omega`` of ``Delta(.; s)``."""
    D, Dl, Ds = _ray_delta(system)(1j * omega, s)
    U, sv, Vh = np.linalg.svd(D)
    v, w = Vh[-1].conj(), U[:, -1]
    den = w.conj() @ Dl @ v
    rate = float((-(w.conj() @ Ds @ v) / den).real) if den != 0 else math.nan
    return rate, float(sv[-1]) / (scale + omega)


def _too_many(s_max: float, found: int, max_crossings: int, s_fit: float | None) -> InvalidValueError:
    fit = f"; s_max <= {s_fit:.6g} fits" if s_fit is not None else ""
    return InvalidValueError(
        f"s_max = {s_max:g} gives {found} imaginary-axis crossings on this ray, more than "
        f"max_crossings = {max_crossings}{fit} (or raise max_crossings: the work grows with the count)")


def _pencil_crossings(system: DelaySystem, s_max: float,
                      max_crossings: int) -> tuple[list[tuple[float, float]], bool]:
    """One delay: all ``(s, omega)`` with ``s <= s_max`` from the Chen-Gu-Nett pencil.

    The crossings of each base pair recur with period ``2 pi / (omega tau_1)``
    in ``s``, so their number is known before they are listed: more than
    ``max_crossings`` raises (before any work that grows with ``s_max``).
    """
    A0, A1, t1 = system.A0, system.matrices[0], system.delays[0]
    pairs = _exact_pairs(A0, A1, unit_tol=1e-5, axis_tol=1e-5)
    base, ok = _polish(A0, A1, pairs, res_tol=1e-8)
    per_pair = [math.floor((s_max * t1 - tau) * w / TWO_PI) + 1 if tau / t1 <= s_max else 0 for tau, w in base]
    if sum(per_pair) > max_crossings:
        # the max_crossings-th crossing in s order bounds the s_max that fits
        s_fit = sorted((tau + TWO_PI * k / w) / t1 for tau, w in base
                       for k in range(max_crossings + 1))[max_crossings]
        e10 = 10.0 ** (math.floor(math.log10(s_fit)) - 5)   # 6 digits, rounded down so that it fits
        raise _too_many(s_max, sum(per_pair), max_crossings, math.floor(np.nextafter(s_fit, 0.0) / e10) * e10)
    out = []
    for tau, w in base:
        k = 0
        while (tau + TWO_PI * k / w) / t1 <= s_max:
            out.append(((tau + TWO_PI * k / w) / t1, w))
            k += 1
    return out, ok


def _sweep_crossings(system: DelaySystem, s_max: float, max_steps: int) -> tuple[list[tuple[float, float]], bool]:
    """Several delays: sign changes of ``Re`` of eigenvalues of ``M(phi)`` with ``Im > 0``, refined by Newton."""
    from scipy.optimize import linear_sum_assignment

    taus = np.array(system.delays)
    w_max = _norm_scale(system)
    phi_max = w_max * s_max
    lip = sum(float(np.linalg.norm(M, 2)) * t for M, t in zip(system.matrices, system.delays)) + 1e-300
    h_max = phi_max / 2000.0
    h_min = phi_max / (20.0 * max_steps)

    def eig(phi):
        return np.linalg.eigvals(system.A0 + sum(M * np.exp(-1j * phi * t) for M, t in zip(system.matrices, taus)))

    brackets = []
    phi, ev = 0.0, eig(0.0)
    steps, ok = 0, True
    while phi < phi_max:
        h = min(h_max, max(h_min, 0.25 * float(np.min(np.abs(ev.real))) / lip))
        nxt = min(phi_max, phi + h)
        ev2 = eig(nxt)
        row, col = linear_sum_assignment(np.abs(ev[:, None] - ev2[None, :]))
        for i, j in zip(row, col):
            a, b = ev[i], ev2[j]
            if (a.real < 0) != (b.real < 0) and max(a.imag, b.imag) > 0:
                t = a.real / (a.real - b.real) if a.real != b.real else 0.5
                phc, wc = phi + t * (nxt - phi), a.imag + t * (b.imag - a.imag)
                if wc > 0:
                    brackets.append((phc, wc))
        phi, ev = nxt, ev2
        steps += 1
        if steps > max_steps:
            ok = False
            break
    delta, scale = _ray_delta(system), _norm_scale(system)
    out = []
    for phc, wc in brackets:
        cp = refine_crossing(delta, wc, phc / wc, scale=scale)
        if cp.converged and cp.residual <= 1e-8 and cp.omega > 0 and 0 < cp.p:
            if cp.p <= s_max:
                out.append((cp.p, cp.omega))
        else:
            ok = False
    return out, ok


def _dedup(raw: list[tuple[float, float]]) -> list[tuple[float, float]]:
    """Drop repeats (same ``s`` to 1e-9, same ``omega`` to 1e-7); sorted by ``s``.

    Only the kept crossings within the ``s`` tolerance are compared (a scan
    back from the end of the sorted list), so the cost is linear in the count
    rather than quadratic.
    """
    out: list[tuple[float, float]] = []
    for s, w in sorted(raw):
        tol_s, dup = 1e-9 * max(1.0, s), False
        for t, o in reversed(out):
            if s - t > tol_s:
                break
            if abs(w - o) <= 1e-7 * max(1.0, w):
                dup = True
                break
        if not dup:
            out.append((s, w))
    return out


def _pieces(n0: int, crossings: list[Crossing], s_max: float):
    """Predicted counts per piece and the windows (pieces with count 0)."""
    edges = [0.0] + [c.s for c in crossings] + [s_max]
    counts = [n0]
    for c in crossings:
        counts.append(counts[-1] + 2 * c.direction)
    windows = []
    for k, cnt in enumerate(counts):
        lo, hi = edges[k], edges[k + 1]
        if cnt == 0 and hi > lo:
            if windows and windows[-1][1] == lo:  # a touch (direction 0 cancelled) joins pieces
                windows[-1] = (windows[-1][0], hi)
            else:
                windows.append((lo, hi))
    return edges, counts, windows


def stability_windows(system: DelaySystem, s_max: float, *, max_steps: int = 200000,
                      max_counts: int = 40, max_points: int = 40000,
                      max_crossings: int = 10000) -> StabilityWindows:
    """Every interval of ``s`` in ``[0, s_max]`` on which ``x' = A0 x + sum_k A_k x(t - s tau_k)`` is stable.

    Solves ``det(j omega I - A0 - sum_k A_k e^{-j omega s tau_k}) = 0`` for all
    crossings ``(s, omega)``, ``0 < s <= s_max`` (module docstring), orders
    them, and adds ``2 * direction`` to the number of roots in ``Re > 0`` of
    ``A0 + sum A_k`` at each.

    Parameters
    ----------
    system : DelaySystem
        Its delays ``tau_k`` give the direction of the ray (``s = 1`` is ``system``).
    s_max : float
        End of the ray, positive and finite.
    max_steps : int
        Phase-sweep budget (several delays).
    max_counts : int
        At most this many pieces are checked by an argument-principle count
        (windows first); more pieces leave the certificate ``INACCURATE``.
    max_points : int
        Sample budget of each count.
    max_crossings : int
        At most this many imaginary-axis crossings are handled (the work grows
        with their number, which grows linearly with ``s_max``); more raise.

    Returns
    -------
    StabilityWindows
        ``certificate`` is ``CERTIFIED`` when every crossing was refined
        (residual ``<= 1e-8``) with a decided direction, the bookkeeping never
        went negative, and the count at the midpoint of every piece equals the
        prediction (so each window holds a root-free count); else
        ``INACCURATE`` with the reasons; ``FAILED`` when ``A0 + sum A_k`` is
        singular (a root at 0 for every ``s``).

    Raises
    ------
    InvalidValueError
        ``system`` not a DelaySystem, bad ``s_max`` or budgets; an ``s_max``
        with more than ``max_crossings`` crossings (the message names the
        largest ``s_max`` that fits, for one delay).
    DimensionError
        A 0x0 system.

    Examples
    --------
    ``x' = 0.5 x - 2 x(t - s)`` is stable at ``s = 0`` (``a + b = -1.5``) and
    until ``s = arccos(0.25) / sqrt(3.75) = 0.6807``:

    >>> w = stability_windows(DelaySystem([[0.5]], [([[-2.0]], 1.0)]), 2.0)
    >>> [tuple(round(x, 4) for x in win) for win in w.windows], w.certificate.status.value
    ([(0.0, 0.6807)], 'certified')

    ``x'' - 0.05 x' + 4 x - 0.5 x(t - s) = 0`` is unstable without delay and
    has stability windows further out:

    >>> osc = DelaySystem([[0.0, 1.0], [-4.0, 0.05]], [([[0.0, 0.0], [0.5, 0.0]], 1.0)])
    >>> [tuple(round(x, 3) for x in win) for win in stability_windows(osc, 8.0).windows]
    [(0.101, 1.382), (3.455, 4.348), (6.809, 7.313)]

    A ray so long that it crosses the axis more than ``max_crossings`` times
    is refused at once, with the ``s_max`` that fits:

    >>> stability_windows(DelaySystem([[0.5]], [([[-2.0]], 1.0)]), 1e12)
    Traceback (most recent call last):
    ...
    synth.errors.InvalidValueError: s_max = 1e+12 gives 308202222031 imaginary-axis crossings on this ray, more than max_crossings = 10000; s_max <= 32446.9 fits (or raise max_crossings: the work grows with the count)
    """
    if not isinstance(system, DelaySystem):
        raise InvalidValueError(f"system must be a synth.DelaySystem; got {type(system).__name__}")
    if system.n == 0:
        raise DimensionError("system.A0 must be at least 1x1; got a 0x0 system")
    s_max = as_scalar("s_max", s_max, positive=True)
    for name, v in (("max_steps", max_steps), ("max_counts", max_counts), ("max_points", max_points),
                    ("max_crossings", max_crossings)):
        if isinstance(v, bool) or int(v) != v or v < 1:
            raise InvalidValueError(f"{name} must be a positive integer; got {v!r}")
    A_sum = system.at_zero_delay()
    ev0 = np.linalg.eigvals(A_sum)
    scale = _norm_scale(system)
    if float(np.min(np.abs(ev0))) <= 1e-12 * scale:
        cert = Certificate("stability-windows", Status.FAILED, None,
                           "A0 + sum A_k is singular: a root sits at s = 0 for every delay (no window)",
                           {"min_abs_eig_zero_delay": float(np.min(np.abs(ev0)))})
        return StabilityWindows(system, s_max, (), (), (), "none", cert)
    n0 = int(np.sum(ev0.real > 0))
    active = [M for M in system.matrices if np.any(M)]
    if not active:
        method, raw, ok = "ode", [], True
    elif len(system.delays) == 1:
        method = "pencil"
        raw, ok = _pencil_crossings(system, s_max, int(max_crossings))
    else:
        method = "sweep"
        raw, ok = _sweep_crossings(system, s_max, int(max_steps))
    if len(raw) > max_crossings:
        raise _too_many(s_max, len(raw), int(max_crossings), None)
    problems = [] if ok else [f"crossing search incomplete ({method}: a Newton refinement failed or budget hit)"]
    crossings = []
    for s, w in _dedup(raw):
        rate, res = _direction(system, w, s, scale)
        d = 0 if not math.isfinite(rate) or abs(rate) <= 1e-9 * (1.0 + w) else int(np.sign(rate))
        crossings.append(Crossing(float(s), float(w), d, rate, res))
        if d == 0:
            problems.append(f"direction undecided at s = {s:.6g} (Re dlam/ds = {rate:.2e})")
        if res > 1e-8:
            problems.append(f"crossing at s = {s:.6g} has residual {res:.2e}")
    edges, counts, windows = _pieces(n0, crossings, s_max)
    if min(counts) < 0:
        problems.append("root bookkeeping went negative: a crossing was missed or mis-directed")
    checked = _check_counts(system, edges, counts, max_counts, max_points, problems)
    figures = {"zero_delay_unstable": n0, "method": method, "crossings": len(crossings),
               "pieces": len(counts), "pieces_counted": checked, "windows": [list(w) for w in windows],
               "window_ends_crossing_omega": [[c.s, c.omega, c.direction] for c in crossings]}
    if problems:
        cert = Certificate("stability-windows", Status.INACCURATE, float(len(windows)), "; ".join(problems), figures)
    else:
        cert = Certificate("stability-windows", Status.CERTIFIED, float(len(windows)),
                           f"{len(windows)} window(s) on [0, {s_max:g}] from {len(crossings)} crossing(s) ({method}); "
                           f"root counts at the midpoint of all {len(counts)} pieces agree", figures)
    return StabilityWindows(system, s_max, tuple(windows), tuple(crossings), tuple(counts), method, cert)


def _check_counts(system, edges, counts, max_counts, max_points, problems) -> int:
    """Argument-principle count at the midpoint of each piece (windows first); appends mismatches."""
    order = sorted(range(len(counts)), key=lambda k: (counts[k] != 0, k))
    checked = 0
    for k in order:
        lo, hi = edges[k], edges[k + 1]
        if hi <= lo:
            continue
        if checked >= max_counts:
            problems.append(f"only {max_counts} of {len(counts)} pieces counted (max_counts)")
            break
        mid = 0.5 * (lo + hi)
        zc = unstable_root_count(system.with_delays_scaled(mid), sigma=0.0, max_points=max_points)
        checked += 1
        if zc.count is None:
            problems.append(f"count at s = {mid:.6g} unresolved ({zc.message})")
        elif zc.count != counts[k]:
            problems.append(f"count at s = {mid:.6g} is {zc.count}, bookkeeping predicts {counts[k]}")
    return checked
