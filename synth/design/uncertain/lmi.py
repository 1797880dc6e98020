"""Quadratic-stability baseline: one Lyapunov matrix for the whole interval.

For ``r in [-R, R]`` the closed loop ``A(r) + B(r) K`` is affine in ``r``, so
one Lyapunov matrix certifies the interval iff it certifies the two vertices
``A_i = A +- R dA``, ``B_i = B +- R dB``.  With ``Q = P^{-1}``, ``Y = K Q``
(the standard change of variables) the conditions are the LMIs::

    Q >= I,   Q <= q_max I,
    A_i Q + Q A_i^T + B_i Y + Y^T B_i^T <= -I        (i = 1, 2)

(homogeneous, so ``I`` normalizes strictness; ``q_max`` keeps ``Q`` bounded
and makes the test slightly conservative).  ``R`` is maximized by bisection;
``K = Y Q^{-1}``.  Every feasible answer is re-checked from scratch: the
eigenvalues of ``Q`` and of the vertex Lyapunov matrices with the recovered
``K``, and the Lemma 2.1 interval of ``K`` (which must contain ``[-R, R]``).
By Khargonekar, Petersen & Zhou (1990) dynamic feedback cannot enlarge the
quadratically stabilizable interval, so this baseline has order 0.

Status tiers (:class:`synth.verify.certificate.Status`): a solve is
``CERTIFIED`` when the recovered ``(Q, K)`` pass the eigenvalue re-check (that
re-check, not the solver's word, is the proof of feasibility); ``FAILED`` when
the solver cleanly reports infeasibility; ``INACCURATE`` when it reports an
inaccurate solution, warns ("Solution may be inaccurate"), errs, or its
answer fails the re-check.  CVXPY's warnings are captured (never printed) and
kept in the result.  The bisection's ``R`` is always re-checked; its upper end
``R_upper`` is only as good as the solves above ``R``, so the bound's status
is ``INACCURATE`` when any of them was.
"""

from __future__ import annotations

import time
import warnings
from dataclasses import dataclass

import numpy as np

from ..._validate import as_scalar
from ...controllers import StaticGain
from ...errors import InvalidValueError
from ...problems.options import LMI_SOLVERS
from ...verify.certificate import Status
from .common import verified_bound

__all__ = ["QuadraticResult", "LMICheck", "lmi_feasible", "quadratic_bound", "SOLVERS"]

SOLVERS = LMI_SOLVERS   # declared with the [synthesis] option lmi_solver


@dataclass(frozen=True)
class LMICheck:
    """One feasibility solve at half-width ``R``.

    Attributes
    ----------
    R : float
    solver_status : str
        CVXPY status (or ``"solver_error"``).
    status : Status
        ``CERTIFIED`` (re-check passed), ``FAILED`` (solver: infeasible) or
        ``INACCURATE`` (inaccurate/warned/erred solve, or re-check failed).
    warnings : tuple of str
        Warnings captured during the solve.
    K, Q : ndarray or None
    min_eig_Q : float
        Smallest eigenvalue of ``Q`` (re-check, must be ``> 0``).
    max_eig_lyap : float
        Largest eigenvalue over the vertices of ``(A_i + B_i K) Q + Q (A_i + B_i K)^T``
        (re-check, must be ``< 0``).
    iterations : int
    seconds : float
    """

    R: float
    solver_status: str
    status: Status
    warnings: tuple
    K: np.ndarray | None
    Q: np.ndarray | None
    min_eig_Q: float
    max_eig_lyap: float
    iterations: int
    seconds: float

    @property
    def certified(self) -> bool:
        """The LMIs are feasible at ``R``, proven by the eigenvalue re-check."""
        return self.status is Status.CERTIFIED


def _vertices(plant, R):
    return [plant.at(-R), plant.at(R)]


def lmi_feasible(plant, R: float, *, solver: str = "CLARABEL", q_max: float = 1e6) -> LMICheck:
    """Solve the quadratic-stabilizability LMIs at half-width ``R``.

    Parameters
    ----------
    plant : UncertainPlant
    R : float
        Half-width of the interval, ``R >= 0``.
    solver : {"CLARABEL", "SCS"}
    q_max : float
        Upper bound on ``Q``.

    Examples
    --------
    >>> from synth import UncertainPlant
    >>> p = UncertainPlant(A=[[1.0]], B=[[1.0]], dB=[[1.0]])   # b = 1 + r
    >>> lmi_feasible(p, 0.5).certified, lmi_feasible(p, 1.0).certified
    (True, False)
    """
    import cvxpy as cp

    R = as_scalar("R", R, nonnegative=True)
    if solver not in SOLVERS:
        raise InvalidValueError(f"solver must be one of {SOLVERS}; got {solver!r}")
    q_max = as_scalar("q_max", q_max, positive=True)
    n, m = plant.n, plant.m
    Q = cp.Variable((n, n), symmetric=True)
    Y = cp.Variable((m, n))
    eye = np.eye(n)
    cons = [Q >> eye, Q << q_max * eye]
    for Ai, Bi in _vertices(plant, R):
        L = Ai @ Q + Q @ Ai.T + Bi @ Y + Y.T @ Bi.T
        cons.append(0.5 * (L + L.T) << -eye)
    prob = cp.Problem(cp.Minimize(0), cons)
    t0 = time.perf_counter()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            prob.solve(solver=solver)
            status = str(prob.status)
        except cp.SolverError as exc:
            status = "solver_error"
            warnings.warn(f"solver error: {exc}", RuntimeWarning)
    said = tuple(dict.fromkeys(str(w.message) for w in caught))
    seconds = time.perf_counter() - t0
    iters = 0
    try:
        iters = int(prob.solver_stats.num_iters or 0)
    except (AttributeError, TypeError):
        pass
    if status not in ("optimal", "optimal_inaccurate") or Q.value is None:
        tier = Status.FAILED if status == "infeasible" and not said else Status.INACCURATE
        return LMICheck(R, status, tier, said, None, None, float("nan"), float("nan"), iters, seconds)
    Qv = 0.5 * (Q.value + Q.value.T)
    K = np.linalg.solve(Qv, Y.value.T).T          # K = Y Q^{-1}
    min_q = float(np.min(np.linalg.eigvalsh(Qv)))
    worst = -np.inf
    for Ai, Bi in _vertices(plant, R):
        Acl = Ai + Bi @ K
        worst = max(worst, float(np.max(np.linalg.eigvalsh(Acl @ Qv + Qv @ Acl.T))))
    ok = min_q > 0 and worst < 0
    return LMICheck(R, status, Status.CERTIFIED if ok else Status.INACCURATE, said, K, Qv, min_q, worst,
                    iters, seconds)


@dataclass(frozen=True)
class QuadraticResult:
    """Largest quadratically stabilizable half-width.

    Attributes
    ----------
    status : Status
        ``CERTIFIED``: ``R`` re-checked and every solve above it cleanly
        infeasible; ``INACCURATE``: ``R`` re-checked but some solve was
        inaccurate, so ``R_upper`` is not proven; ``FAILED``: no ``R > 0``
        certified.
    R : float
        Largest certified half-width (``0`` if none).
    R_upper : float
        Smallest half-width found infeasible (bisection bracket).
    K : ndarray or None
        Gain recovered at ``R``.
    r_min, r_max : float
        Lemma 2.1 interval of ``K`` (contains ``[-R, R]`` when successful).
    check : LMICheck or None
        The certified solve at ``R``.
    solver : str
    solves, iterations : int
        Number of LMI solves; solver iterations summed over them.
    seconds : float
    message : str
    warnings : tuple of str
        Every distinct warning captured from the solver.
    """

    status: Status
    R: float
    R_upper: float
    K: np.ndarray | None
    r_min: float
    r_max: float
    check: LMICheck | None
    solver: str
    solves: int
    iterations: int
    seconds: float
    message: str
    warnings: tuple = ()

    @property
    def success(self) -> bool:
        """Some ``R > 0`` is certified (status ``CERTIFIED`` or ``INACCURATE``)."""
        return self.status is not Status.FAILED


def quadratic_bound(plant, *, solver: str = "CLARABEL", rtol: float = 1e-4, r_start: float = 0.5,
                    r_cap: float = 1e3, q_max: float = 1e6, max_solves: int = 60) -> QuadraticResult:
    """Maximize ``R`` such that one Lyapunov matrix certifies all ``|r| <= R`` (bisection).

    Parameters
    ----------
    plant : UncertainPlant
    solver : {"CLARABEL", "SCS"}
    rtol : float
        Relative width of the final bisection bracket.
    r_start : float
        First trial half-width (doubled while feasible, up to ``r_cap``).
    r_cap : float
        Largest half-width tried.
    q_max : float
        Bound on ``Q`` (see :func:`lmi_feasible`).
    max_solves : int
        Budget of LMI solves.

    Returns
    -------
    QuadraticResult
        ``success=False`` if no half-width could be certified (solver failure
        or infeasible at ``r_start`` and below).

    Examples
    --------
    ``x' = x + (1 + r) u``: quadratically stabilizable exactly for ``|r| < 1``.

    >>> from synth import UncertainPlant
    >>> res = quadratic_bound(UncertainPlant(A=[[1.0]], B=[[1.0]], dB=[[1.0]]), rtol=1e-3)
    >>> res.status.value, abs(res.R - 1.0) < 2e-3, res.r_max >= res.R
    ('certified', True, True)
    """
    rtol = as_scalar("rtol", rtol, positive=True)
    r_start = as_scalar("r_start", r_start, positive=True)
    r_cap = as_scalar("r_cap", r_cap, positive=True)
    t0 = time.perf_counter()
    solves = iters = 0
    best: LMICheck | None = None
    lo, hi = 0.0, None
    checks: list[LMICheck] = []

    def attempt(R):
        nonlocal solves, iters, best, lo
        chk = lmi_feasible(plant, R, solver=solver, q_max=q_max)
        checks.append(chk)
        solves += 1
        iters += chk.iterations
        if chk.certified:
            b = verified_bound(plant, StaticGain(chk.K))
            if b is not None and -b[0] >= R * (1 - 1e-9) and b[1] >= R * (1 - 1e-9):
                best, lo = chk, R
                return True
        return False

    R = r_start
    while solves < max_solves:
        if attempt(R):
            if R >= r_cap:
                break
            R = min(2 * R, r_cap)
        else:
            hi = R
            break
    if hi is None:
        hi = float("inf") if lo >= r_cap else R
    while hi - lo > rtol * max(hi, 1e-12) and solves < max_solves and np.isfinite(hi):
        mid = 0.5 * (lo + hi)
        if attempt(mid):
            pass
        else:
            hi = mid
    seconds = time.perf_counter() - t0
    said = tuple(dict.fromkeys(w for c in checks for w in c.warnings))
    if best is None:
        return QuadraticResult(Status.FAILED, 0.0, float(hi), None, float("nan"), float("nan"), None,
                               solver, solves, iters, seconds,
                               "no half-width certified (infeasible or solver failure)", said)
    b = verified_bound(plant, StaticGain(best.K))
    unclean = [c.R for c in checks if c.R > lo and c.status is not Status.FAILED]
    if unclean:
        msg = (f"R = {lo:.6g} re-checked; {len(unclean)} solve(s) above it were not cleanly infeasible "
               f"(at R = {', '.join(f'{r:.6g}' for r in unclean[:3])}), so R_upper = {hi:.6g} is not proven")
        return QuadraticResult(Status.INACCURATE, float(lo), float(hi), best.K, float(b[0]), float(b[1]), best,
                               solver, solves, iters, seconds, msg, said)
    return QuadraticResult(Status.CERTIFIED, float(lo), float(hi), best.K, float(b[0]), float(b[1]), best,
                           solver, solves, iters, seconds,
                           f"R = {lo:.6g} re-checked; " + (f"infeasible at R_upper = {hi:.6g}" if np.isfinite(hi)
                                                            else "feasible up to r_cap"), said)
