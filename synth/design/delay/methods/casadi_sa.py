"""Spectral-abscissa minimization as an epigraph NLP in CasADi / IPOPT.

For a tracked set of rightmost roots ``lam_i = x_i + j y_i`` with null vectors
``v_i = vr_i + j vi_i`` each subproblem solves::

    min_{q, t, x, y, vr, vi}  t
    s.t.  Re/Im [Delta(lam_i; q) v_i] = 0,      Delta(lam; q) = lam I - M_0(q) - sum_k M_k(q) e^{-lam tau_k}
          Re/Im [c_i^H v_i] = (1, 0),           c_i = v_i at the centre (normalisation)
          x_i <= t,
          |q - q_c|_inf <= r (1 + |q_c|_inf)    (trust region)

where ``M_k(q)`` is affine in the free parameters (``synth.delay_closed_loop_jacobian``).
The NLP only sees the tracked roots, so every candidate is re-verified by a
fresh :func:`synth.rightmost_roots`: a step is accepted only if the verified
abscissa decreases, otherwise the region shrinks (trust-region SQP logic; see
METHODS.md "Engineering the CasADi formulation").  Each solve starts from the
roots and null vectors computed at the current centre, so roots that crossed
are picked up automatically; ``track`` roots (conjugates once) are followed,
more than seem active.  Seeded multi-start perturbs the start point.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ....controllers import delay_closed_loop, delay_closed_loop_jacobian
from ....errors import InvalidValueError
from ....spectrum.newton import null_vectors
from .base import MethodOutput, Parameterization, Recorder, Status, is_minimize
from .evaluate import INNER_DEGREE, AbscissaEval, distinct_upper, abscissa_and_gradient

__all__ = ["CasadiOptions", "run_casadi", "AffineFamily"]


@dataclass(frozen=True)
class CasadiOptions:
    """Options of the CasADi / IPOPT back-end.

    Parameters
    ----------
    track : int
        Roots tracked in each NLP (one per conjugate pair).
    radius : float
        Initial trust-region radius, relative to ``1 + |q_c|_inf``.
    min_radius : float
        Stop (converged) when the radius falls below this.
    ftol : float
        Minimize mode: stop (converged) when, after at least one shrink, the
        NLP predicts a decrease ``alpha - t`` below ``ftol (1 + |alpha|)``.
    maxiter : int
        Outer iterations (NLP solves) per start.
    starts : int
        Number of starts: the given controller plus ``starts - 1`` seeded
        perturbations of relative size ``spread``.
    spread : float
    ipopt_max_iter : int
    ipopt_tol : float
    count : int
        Roots computed by each verification.
    degree : int or None
        Collocation degree of the inner (uncertified) root computations;
        None lets :func:`synth.rightmost_roots` choose (slower).
    pair_rtol : float
        Two tracked real roots closer than this (relative) are also tried as
        a conjugate-pair start (see :func:`_split_close_real`).
    separation : float
        Tracked roots ``i, j`` must stay ``separation * |lam_i0 - lam_j0|``
        apart, so that two of them cannot converge onto one root.
    """

    track: int = 4
    radius: float = 0.5
    min_radius: float = 1e-7
    ftol: float = 1e-10
    maxiter: int = 60
    starts: int = 1
    spread: float = 0.5
    ipopt_max_iter: int = 200
    ipopt_tol: float = 1e-10
    count: int = 8
    degree: int | None = INNER_DEGREE
    pair_rtol: float = 0.05
    separation: float = 0.5

    def __post_init__(self) -> None:
        for name in ("track", "maxiter", "starts", "ipopt_max_iter", "count"):
            if int(getattr(self, name)) < 1:
                raise InvalidValueError(f"CasadiOptions.{name} must be a positive integer, got {getattr(self, name)}")
        if not (0 < self.min_radius < self.radius):
            raise InvalidValueError("CasadiOptions needs 0 < min_radius < radius")
        if self.spread < 0 or self.ipopt_tol <= 0:
            raise InvalidValueError("CasadiOptions.spread must be >= 0 and ipopt_tol > 0")


@dataclass(frozen=True)
class AffineFamily:
    """Closed loop ``M_k(q) = C_k + sum_j q_j D_jk`` on delays ``taus`` (``taus[0] = 0``).

    Examples
    --------
    >>> from synth import DelayedFeedbackPlant, StaticGain
    >>> p = DelayedFeedbackPlant.scalar(2.0, 1.0, 0.3, 0.2)
    >>> fam = AffineFamily.build(p, Parameterization.build(StaticGain([[-1.0]]), None))
    >>> fam.taus, fam.C[0].tolist(), fam.D[0][1].tolist()
    ((0.0, 0.5), [[2.0]], [[1.0]])
    """

    taus: tuple[float, ...]
    C: tuple[np.ndarray, ...]
    D: tuple[tuple[np.ndarray, ...], ...]

    @classmethod
    def build(cls, plant, par: Parameterization) -> "AffineFamily":
        base_ctrl = par.controller(np.zeros(int(par.mask.sum())))
        base = delay_closed_loop(plant, base_ctrl)
        derivs = [d for d, f in zip(delay_closed_loop_jacobian(plant, base_ctrl), par.mask) if f]
        taus = sorted({0.0, *base.delays, *(t for d in derivs for t in d.delays)})

        def mats(system):
            out = [np.zeros((system.n, system.n)) for _ in taus]
            out[0] = out[0] + system.A0
            for A, t in system.terms:
                out[taus.index(t)] = out[taus.index(t)] + A
            return tuple(out)

        C = mats(base)
        D = tuple(mats(d) for d in derivs)
        # derivative systems come from a zero plant: d A0 / d q must exclude lam I terms
        return cls(tuple(taus), C, D)


class _Subproblem:
    """IPOPT solver for ``m`` tracked roots (built once, reused with new data)."""

    def __init__(self, fam: AffineFamily, m: int, opts: CasadiOptions) -> None:
        import casadi as ca

        n = fam.C[0].shape[0]
        nq = len(fam.D)
        self.n, self.nq, self.m = n, nq, m
        q = ca.SX.sym("q", nq)
        t = ca.SX.sym("t")
        xs = ca.SX.sym("x", m)
        ys = ca.SX.sym("y", m)
        VR = ca.SX.sym("vr", n, m)
        VI = ca.SX.sym("vi", n, m)
        CR = ca.SX.sym("cr", n, m)
        CI = ca.SX.sym("ci", n, m)
        Ms = []
        for k in range(len(fam.taus)):
            M = ca.DM(fam.C[k])
            for j in range(nq):
                M = M + q[j] * ca.DM(fam.D[j][k])
            Ms.append(M)
        g = []
        for i in range(m):
            x, y, vr, vi = xs[i], ys[i], VR[:, i], VI[:, i]
            re = x * vr - y * vi - ca.mtimes(Ms[0], vr)
            im = x * vi + y * vr - ca.mtimes(Ms[0], vi)
            for k in range(1, len(fam.taus)):
                tau = fam.taus[k]
                E = ca.exp(-x * tau) * ca.cos(y * tau)
                F = -ca.exp(-x * tau) * ca.sin(y * tau)
                re = re - ca.mtimes(Ms[k], E * vr - F * vi)
                im = im - ca.mtimes(Ms[k], E * vi + F * vr)
            cr, ci = CR[:, i], CI[:, i]
            g += [re, im, ca.dot(cr, vr) + ca.dot(ci, vi) - 1.0, ca.dot(cr, vi) - ca.dot(ci, vr), x - t]
        self.pairs = [(i, j) for i in range(m) for j in range(i + 1, m)]
        dmin = ca.SX.sym("dmin", len(self.pairs))
        for k, (i, j) in enumerate(self.pairs):  # tracked roots must not merge onto one root
            g.append((xs[i] - xs[j]) ** 2 + (ys[i] - ys[j]) ** 2 - dmin[k] ** 2)
        w = ca.vertcat(q, t, xs, ys, ca.vec(VR), ca.vec(VI))
        self.nw = int(w.shape[0])
        nlp = {"x": w, "f": t, "g": ca.vertcat(*g), "p": ca.vertcat(ca.vec(CR), ca.vec(CI), dmin)}
        ipopt = {"print_level": 0, "sb": "yes", "max_iter": opts.ipopt_max_iter, "tol": opts.ipopt_tol}
        self.solver = ca.nlpsol("sa", "ipopt", nlp, {"ipopt": ipopt, "print_time": False, "error_on_fail": False, "show_eval_warnings": False})
        lbg, ubg = [], []
        for _ in range(m):
            lbg += [0.0] * (2 * n + 2) + [-np.inf]
            ubg += [0.0] * (2 * n + 2) + [0.0]
        lbg += [0.0] * len(self.pairs)
        ubg += [np.inf] * len(self.pairs)
        self.lbg, self.ubg = np.array(lbg), np.array(ubg)
        self.separation = opts.separation
        self.max_gain = np.inf

    def solve(self, qc: np.ndarray, radius: float, lams: np.ndarray, V: np.ndarray) -> tuple[np.ndarray, bool]:
        n, m, nq = self.n, self.m, self.nq
        w0 = np.concatenate([qc, [lams.real.max()], lams.real, lams.imag, V.real.T.ravel(), V.imag.T.ravel()])
        lbx = np.full(self.nw, -np.inf)
        ubx = np.full(self.nw, np.inf)
        r = radius * (1.0 + np.abs(qc).max())
        lbx[:nq] = np.maximum(qc - r, -self.max_gain)
        ubx[:nq] = np.minimum(qc + r, self.max_gain)
        box = 1.0 + np.abs(lams)  # keep roots near their start (no overflow of exp(-x tau))
        lbx[nq + 1:nq + 1 + m], ubx[nq + 1:nq + 1 + m] = lams.real - box, lams.real + box
        lbx[nq + 1 + m:nq + 1 + 2 * m], ubx[nq + 1 + m:nq + 1 + 2 * m] = lams.imag - box, lams.imag + box
        dmin = [self.separation * abs(lams[i] - lams[j]) for i, j in self.pairs]
        p = np.concatenate([V.real.T.ravel(), V.imag.T.ravel(), dmin])
        sol = self.solver(x0=w0, lbx=lbx, ubx=ubx, lbg=self.lbg, ubg=self.ubg, p=p)
        stats = self.solver.stats()
        ok = bool(stats.get("success", False)) or stats.get("return_status") in (
            "Solve_Succeeded", "Solved_To_Acceptable_Level", "Maximum_Iterations_Exceeded")
        w = np.array(sol["x"]).ravel()
        self.last_t = float(w[nq])
        return w[:nq], ok


def _tracked(ev: AbscissaEval, system, k: int) -> tuple[np.ndarray, np.ndarray]:
    lams = distinct_upper(ev.roots)[:k]
    V = np.array([null_vectors(system, complex(z))[0] for z in lams]).T  # n x m, unit norm
    return lams, V


def _split_close_real(lams: np.ndarray, system, rtol: float) -> tuple[np.ndarray, np.ndarray] | None:
    """Start guess with the closest two real roots replaced by a conjugate pair.

    Two coalescing real roots form a saddle of the NLP (by symmetry no
    first-order force pushes ``y`` off zero); starting them as ``x +- j d``
    lets IPOPT follow the pair into the complex plane.
    """
    real = [i for i, z in enumerate(lams) if z.imag == 0.0]
    best = None
    for a in range(len(real)):
        for b in range(a + 1, len(real)):
            i, j = real[a], real[b]
            gap = abs(lams[i].real - lams[j].real)
            if gap <= rtol * (1.0 + abs(lams[i].real)) and (best is None or gap < best[0]):
                best = (gap, i, j)
    if best is None:
        return None
    gap, i, j = best
    mid = 0.5 * (lams[i].real + lams[j].real)
    d = np.sqrt(gap) + 1e-3 * (1.0 + abs(mid))
    new = lams.copy()
    new[i], new[j] = complex(mid, d), complex(mid, -d)
    V = np.array([null_vectors(system, complex(z))[0] for z in new]).T
    return new, V


def _one_start(plant, par, fam, q0, target, options, rec, cache) -> tuple[np.ndarray, Status, int, AbscissaEval]:
    minimize = is_minimize(target)
    q = q0.copy()
    ev = abscissa_and_gradient(plant, par, q, count=options.count, degree=options.degree, gradient=False)
    rec.add(q, ev)
    if not ev.ok:
        return q, Status.numerical_failure, 0, ev
    radius = options.radius
    it = 0
    status = Status.max_iterations
    for it in range(1, options.maxiter + 1):
        if not minimize and ev.abscissa < float(target):
            return q, Status.target_reached, it - 1, ev
        system = delay_closed_loop(plant, par.controller(q))
        lams, V = _tracked(ev, system, options.track)
        m = lams.size
        if m not in cache:
            cache[m] = _Subproblem(fam, m, options)
            cache[m].max_gain = par.max_gain
        starts = [(lams, V)]
        split = _split_close_real(lams, system, options.pair_rtol)
        if split is not None:
            starts.append(split)
        ev_new = None
        predicted = None
        for lams_s, V_s in starts:
            q_try, ok = cache[m].solve(q, radius, lams_s, V_s)
            if not (ok and np.all(np.isfinite(q_try))):
                continue
            gain = ev.abscissa - cache[m].last_t
            predicted = gain if predicted is None else max(predicted, gain)
            ev_try = abscissa_and_gradient(plant, par, q_try, count=options.count, degree=options.degree, gradient=False)
            if ev_try.ok and (ev_new is None or ev_try.abscissa < ev_new.abscissa):
                q_new, ev_new = q_try, ev_try
        if minimize and predicted is not None and predicted <= options.ftol * (1.0 + abs(ev.abscissa)) and radius < options.radius:
            status = Status.converged  # the model predicts no decrease: first-order stationary
            break
        if ev_new is not None and ev_new.abscissa < ev.abscissa - 1e-12 * max(1.0, abs(ev.abscissa)):
            step = np.abs(q_new - q).max() / (1.0 + np.abs(q).max())
            q, ev = q_new, ev_new
            rec.add(q, ev)
            if step > 0.5 * radius:
                radius = min(2.0 * radius, options.radius * 4)
        else:
            radius *= 0.25
            if radius < options.min_radius:
                status = Status.converged
                break
    return q, status, it, ev


def run_casadi(plant, par: Parameterization, *, target, options: CasadiOptions, rng: np.random.Generator) -> MethodOutput:
    """Trust-region epigraph minimization of the abscissa over tracked roots (multi-start)."""
    fam = AffineFamily.build(plant, par)
    cache: dict[int, _Subproblem] = {}
    q0 = par.q0.astype(float)
    best = None
    total = 0
    rec_best = None
    for s in range(options.starts):
        start = q0 if s == 0 else q0 + options.spread * (1.0 + np.abs(q0)) * rng.normal(size=q0.size)
        start = np.clip(start, -par.max_gain, par.max_gain)
        rec = Recorder(par)
        q, status, it, ev = _one_start(plant, par, fam, start, target, options, rec, cache)
        total += it
        if ev.ok and (best is None or ev.abscissa < best[3].abscissa):
            best, rec_best = (q, status, it, ev), rec
        if status is Status.target_reached:
            break
    if best is None:
        return MethodOutput(q0, Status.numerical_failure, total, rec.history(), "no start gave finite roots")
    q, status, it, ev = best
    return MethodOutput(q, status, total, rec_best.history(), f"{options.starts} start(s), {len(cache)} NLP shape(s)")
