"""The supremum of the symmetric tolerable interval over *all* LTI controllers (rank-one uncertainty).

Plant ``x' = (A + r dA) x + (B + r dB) u`` with the full state measured and a
rank-one direction ``[dA dB] = e [f^T g^T]``.  For any controller ``u = K(s) x``
the closed-loop characteristic polynomial is ``p(s) + r q(s)`` with ``p`` the
nominal one and::

    T(s) = q(s) / p(s) = -(f^T + g^T K)(sI - A - B K)^(-1) e  = -trace((sI - M0)^(-1) M1)

(``M0 + r M1`` the closed loop, :func:`synth.controllers.uncertain_closed_loop`).
Robust stability on ``(-R, R)`` holds iff the loop is nominally stable and
``1 + r T(s) != 0`` on the closed right half-plane for ``|r| < R``, i.e. iff
``R T`` maps it (with infinity, where ``T = 0``) into the slit plane
``C \\ ((-inf, -1] u [1, inf))``.  ``phi(z) = 2 z / (1 + z^2)`` maps the unit
disk onto that slit plane, with inverse ``psi(w) = w / (1 + sqrt(1 - w^2))``
(principal root, ``|psi| < 1``), so ``G = psi(R T)`` must be a Schur function.

**Which values of T no controller can change.**  With Youla's parametrisation
for state feedback (any stabilizing ``F``), ``T = T11 + T12 Q T21`` with ``Q``
stable, ``T21 = (sI - A - L)^(-1) e`` (no zeros: the full state is measured)
and ``T12 = (f^T + g^T F)(sI - A - BF)^(-1) B + g^T``, whose zeros in the
closed right half-plane are the *invariant zeros* of the system matrix
``[[sI - A, -B], [f^T, g^T]]`` there (invariant under state feedback).  At a
zero ``s0`` of order ``k`` the Taylor coefficients ``T(s0), ..., T^(k-1)(s0)/(k-1)!``
equal those of ``T11``, the loop closed by *any* stabilizing static gain.  Cases:

* ``m = 1``, ``dA = 0``: every eigenvalue ``lambda`` of ``A`` in the region is a
  zero, and ``T(lambda) = (w^T dB) / (w^T B)`` (``w`` the left eigenvector);
* ``m = 1``, ``dA != 0``: the zeros of ``f^T (sI - A)^(-1) B + g`` (with the
  modes that ``f`` does not see); an unstable pole of ``A`` is *not* an
  interpolation point in general (``x' = (a + r) x + u`` tolerates every ``R``);
* ``m >= 2``: a zero needs the whole row ``T12`` to vanish, which generic data do
  not allow (for ``dA = 0``: only eigenvalues whose ``w^T B`` is parallel to
  ``g^T``), so ``T(lambda)`` is in general *not* fixed and the supremum is
  often infinite.

The supremum is the largest ``R`` for which the (confluent, for repeated zeros)
Pick matrix of the data ``G``'s Taylor coefficients at the points is positive
semidefinite (Nevanlinna-Pick / Caratheodory-Fejer; Tannenbaum 1980,
Khargonekar & Tannenbaum 1985, Doyle-Francis-Tannenbaum *Feedback Control
Theory* ch. 11).  The feasible ``R`` form an interval (the slit plane is
star-shaped about 0), so bisection proves the value: the Pick matrix is
positive definite at ``R_lo`` and indefinite at ``R_hi`` (or ``R_hi t`` lies on
a slit), each beyond the eigenvalue rounding bound ``n eps ||P||``.  At the
supremum the Pick matrix is singular and the extremal ``G`` is a Blaschke
product, which reaches ``+-i`` on the imaginary axis where ``phi`` has its
poles: the optimal ``T`` has imaginary-axis poles and the supremum is
approached by controllers, not attained.  The constraint ``T(inf) = 0`` is a
boundary value inside the disk and does not change the supremum.

A decay rate ``sigma`` is the same problem on ``Re s >= -sigma``: zeros with
``Re s0 > -sigma`` are points and the Pick denominators are ``s_i + conj(s_j) + 2 sigma``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from math import comb

import numpy as np
import scipy.linalg as sla

from .._validate import as_scalar
from ..errors import InvalidValueError
from ..systems import UncertainPlant
from .certificate import Certificate, Status

__all__ = ["ToleranceSupremum", "tolerable_supremum", "interpolation_data", "pick_matrix", "psi_series"]

#: ``[dA dB]`` is rank one when its second singular value is below this times the first.
RANK_TOL = 1e-10
#: Zeros closer than this (relative to ``1 + |z|``) are one point of higher order
#: (a Jordan block of order ``k`` splits them by about ``eps^(1/k)``).
CLUSTER_TOL = 1e-5
#: A zero with ``|Re z + sigma| <= AXIS_TOL (1 + |z|)`` lies on the boundary: not covered.
AXIS_TOL = 1e-9


def _series_mul(a, b):
    k = len(a)
    return np.array([sum(a[i] * b[j - i] for i in range(j + 1)) for j in range(k)], dtype=complex)


def _series_sqrt(a):
    b = np.zeros(len(a), dtype=complex)
    b[0] = np.sqrt(a[0])
    for j in range(1, len(a)):
        b[j] = (a[j] - sum(b[i] * b[j - i] for i in range(1, j))) / (2 * b[0])
    return b


def _series_div(a, b):
    c = np.zeros(len(a), dtype=complex)
    for j in range(len(a)):
        c[j] = (a[j] - sum(c[i] * b[j - i] for i in range(j))) / b[0]
    return c


def psi_series(t) -> np.ndarray:
    """Taylor coefficients of ``psi(u) = u / (1 + sqrt(1 - u^2))`` composed with the series ``u = t``.

    ``psi`` is the inverse of ``phi(z) = 2z / (1 + z^2)`` with ``|psi| < 1`` off
    the slits ``|u| >= 1`` of the real axis (principal square root).

    Examples
    --------
    >>> z = complex(psi_series([0.5 + 0.5j])[0])
    >>> bool(abs(z) < 1), round(abs(2 * z / (1 + z * z) - (0.5 + 0.5j)), 12)
    (True, 0.0)
    """
    u = np.asarray(t, dtype=complex)
    one = np.zeros(len(u), dtype=complex)
    one[0] = 1.0
    root = _series_sqrt(one - _series_mul(u, u))
    return _series_div(u, one + root)


@dataclass(frozen=True)
class InterpolationData:
    """The points of the region where ``T`` is fixed, and its fixed Taylor coefficients there.

    Attributes
    ----------
    points : tuple of complex
        Invariant zeros ``s0`` of ``[[sI - A, -B], [f^T, g^T]]`` with ``Re s0 > -decay``.
    orders : tuple of int
        Their multiplicities (number of fixed Taylor coefficients).
    taylor : tuple of ndarray
        ``T(s0 + x) = sum_k taylor[i][k] x^k + O(x^order)``.
    reason : str or None
        Why the problem is not covered (then the other fields may be empty).
    """

    points: tuple
    orders: tuple
    taylor: tuple
    reason: str | None = None


def _rank_one(plant: UncertainPlant):
    D = np.hstack([plant.dA, plant.dB])
    U, S, Vt = np.linalg.svd(D)
    if len(S) > 1 and S[1] > RANK_TOL * S[0]:
        return None, f"[dA dB] has rank > 1 (singular values {S[0]:.6g}, {S[1]:.6g}): not a rank-one uncertainty"
    n = plant.n
    return (U[:, 0] * S[0], Vt[0, :n], Vt[0, n:]), None


def _stabilizing_gain(A, B, decay):
    """``F`` with every eigenvalue of ``A + B F`` left of ``-decay`` (LQR on ``A`` shifted by ``decay + h``).

    Any such ``F`` gives the same fixed values of ``T``; the shifts ``h = 1, 0.1, 1e-3`` are tried in turn
    (an uncontrollable stable mode near ``-decay`` needs a small one).
    """
    n, m = B.shape
    for h in (1.0, 0.1, 1e-3):
        try:
            X = sla.solve_continuous_are(A + (decay + h) * np.eye(n), B, np.eye(n), np.eye(m))
        except (np.linalg.LinAlgError, ValueError):
            continue
        F = -B.T @ X
        if np.all(np.isfinite(F)) and np.max(np.linalg.eigvals(A + B @ F).real) < -decay:
            return F
    return None


def _invariant_zeros(A, B, f, g):
    n, m = B.shape
    Phi = np.block([[A, B], [-f[None, :], -g[None, :]]])
    E = np.zeros((n + 1, n + m))
    E[:n, :n] = np.eye(n)
    P = lambda s: s * E - Phi  # noqa: E731
    if m == 1:
        z = sla.eigvals(Phi, E)
        return z[np.isfinite(z)]
    # wide pencil: a zero makes P(s) lose row rank, hence P(s) W singular for every W
    rng = np.random.default_rng(0)
    cand = []
    W = rng.standard_normal((n + m, n + 1))
    z = sla.eigvals(Phi @ W, E @ W)
    for s in z[np.isfinite(z)]:
        sv = np.linalg.svd(P(s), compute_uv=False)
        if sv[-1] <= 1e-8 * sv[0]:
            cand.append(s)
    return np.array(cand, dtype=complex)


def _cluster(z):
    groups: list[list[complex]] = []
    for s in sorted(z, key=lambda s: (s.real, s.imag)):
        for grp in groups:
            c = np.mean(grp)
            if abs(s - c) <= CLUSTER_TOL * (1 + abs(c)):
                grp.append(s)
                break
        else:
            groups.append([s])
    return [(complex(np.mean(g)), len(g)) for g in groups]


def interpolation_data(plant: UncertainPlant, decay: float = 0.0) -> InterpolationData:
    """Points and fixed Taylor coefficients of ``T`` on ``Re s > -decay`` (see the module docstring).

    Examples
    --------
    Example 2.1: the unstable eigenvalues ``1.5 +- 0.866j`` of ``A``, with
    ``T = (w^T dB) / (w^T B)`` there:

    >>> p = UncertainPlant(A=[[1, -1], [1, 2]], B=[[-1], [-2]], dB=[[1], [0]])
    >>> d = interpolation_data(p)
    >>> [round(complex(s).real, 6) for s in d.points], d.orders, [round(complex(t[0]).real, 6) for t in d.taylor]
    ([1.5, 1.5], (1, 1), [-0.285714, -0.285714])
    """
    decay = as_scalar("decay", decay, nonnegative=True)
    fac, why = _rank_one(plant)
    if fac is None:
        return InterpolationData((), (), (), why)
    e, f, g = fac
    A, B = plant.A, plant.B
    F = _stabilizing_gain(A, B, decay)
    if F is None:
        return InterpolationData((), (), (), f"(A, B) is not stabilizable with decay rate {decay:g}")
    z = _invariant_zeros(A, B, f, g)
    on_axis = [s for s in z if abs(s.real + decay) <= AXIS_TOL * (1 + abs(s))]
    if on_axis:
        return InterpolationData((), (), (), f"invariant zero {complex(on_axis[0]):.6g} on the boundary "
                                 f"Re s = {-decay:g} (boundary interpolation is not covered)")
    pts = _cluster([s for s in z if s.real > -decay])
    if plant.m > 1 and any(k > 1 for _, k in pts):
        return InterpolationData((), (), (), "repeated invariant zero with m >= 2 (the order of a zero of a "
                                 "row transfer function is not covered)")
    M0, M1 = A + B @ F, (e[:, None] * (f + F.T @ g)[None, :])
    taylor = []
    for s0, k in pts:
        Rinv = np.linalg.inv(s0 * np.eye(plant.n) - M0)
        coeffs, Rk = [], Rinv.copy()
        for j in range(k):  # (sI - M0)^-1 = sum_j (-1)^j x^j (s0 I - M0)^-(j+1)
            coeffs.append(-((-1) ** j) * np.trace(Rk @ M1))
            Rk = Rk @ Rinv
        taylor.append(np.array(coeffs, dtype=complex))
    return InterpolationData(tuple(s for s, _ in pts), tuple(k for _, k in pts), tuple(taylor))


def pick_matrix(points, orders, coefficients, decay: float = 0.0) -> np.ndarray:
    """Confluent Pick matrix of Schur-function data on ``Re s > -decay``.

    Entry ``((a, i), (b, j))`` is the coefficient of ``x^i conj(y)^j`` in
    ``(1 - G(s_a + x) conj(G(s_b + y))) / (s_a + x + conj(s_b + y) + 2 decay)``
    where ``coefficients[a]`` are ``G``'s Taylor coefficients at ``s_a``.  A Schur
    function with those data exists iff the matrix is positive semidefinite.

    Examples
    --------
    One point: ``(1 - |g|^2) / (2 Re s)``.

    >>> float(pick_matrix([1.0], [1], [[0.5]])[0, 0].real)
    0.375
    """
    idx = [(a, i) for a, k in enumerate(orders) for i in range(k)]
    P = np.zeros((len(idx), len(idx)), dtype=complex)
    for u, (a, i) in enumerate(idx):
        for v, (b, j) in enumerate(idx):
            c = points[a] + np.conj(points[b]) + 2 * decay
            tot = 0.0
            for p in range(i + 1):
                for q in range(j + 1):
                    num = (1.0 if p == q == 0 else 0.0) - coefficients[a][p] * np.conj(coefficients[b][q])
                    d1, d2 = i - p, j - q
                    tot += num * (-1) ** (d1 + d2) * comb(d1 + d2, d1) / c ** (d1 + d2 + 1)
            P[u, v] = tot
    return 0.5 * (P + P.conj().T)


@dataclass(frozen=True)
class ToleranceSupremum:
    """Supremum of ``R`` over all LTI controllers tolerating ``|r| < R`` (:func:`tolerable_supremum`).

    Attributes
    ----------
    value : float
        The supremum (``inf``: unbounded; ``nan`` when not covered, see ``reason``).
    attained : bool
        False: no controller reaches it (the optimal ``T`` has imaginary-axis poles).
    decay : float
        Required decay rate (eigenvalues ``<= -decay``).
    data : InterpolationData
    certificate : Certificate or None
        Kind ``"tolerable-supremum"``; figures: the bracket ``[R_lo, R_hi]``,
        the smallest Pick eigenvalue at each end, the rounding bound.
    reason : str or None
        Why the plant is not covered (``value`` is then ``nan``).
    """

    value: float
    attained: bool
    decay: float
    data: InterpolationData
    certificate: Certificate | None
    reason: str | None = None

    def to_json(self) -> dict:
        """JSON-ready summary (``value`` ``None`` when infinite or not covered)."""
        v = self.value
        return {"value": v if math.isfinite(v) else None, "infinite": bool(v == math.inf),
                "attained": self.attained, "decay": self.decay, "reason": self.reason,
                "points": [[complex(s).real, complex(s).imag] for s in self.data.points],
                "orders": list(self.data.orders),
                "taylor": [[[complex(c).real, complex(c).imag] for c in t] for t in self.data.taylor],
                "certificate": None if self.certificate is None else self.certificate.to_json()}


def _test(data, R, decay):
    """``(min_eig, err)`` of the Pick matrix at ``R``; ``(-inf, 0)`` when ``R t`` lies on a slit."""
    coeffs = []
    for t in data.taylor:
        w0 = R * t[0]
        if abs(w0.imag) <= 1e-14 * (1 + abs(w0)) and abs(w0.real) >= 1.0:
            return -math.inf, 0.0
        coeffs.append(psi_series(R * t))
    P = pick_matrix(data.points, data.orders, coeffs, decay)
    lam = np.linalg.eigvalsh(P)
    err = P.shape[0] * np.finfo(float).eps * max(1.0, float(np.max(np.abs(lam))))
    return float(lam[0]), err


def tolerable_supremum(plant: UncertainPlant, decay: float = 0.0, *, rtol: float = 1e-10,
                       r_cap: float = 1e12) -> ToleranceSupremum:
    """Supremum over all LTI state-feedback controllers of ``R`` with ``|r| < R`` tolerated.

    Parameters
    ----------
    plant : UncertainPlant
        ``[dA dB]`` must be rank one (else ``reason`` says so and ``value`` is nan).
    decay : float
        Required decay rate ``sigma >= 0``: every closed-loop eigenvalue ``<= -sigma``.
    rtol : float
        Relative width of the proven bracket ``[R_lo, R_hi]``.
    r_cap : float
        Largest ``R`` tried; positive definite there means ``value = inf``.

    Returns
    -------
    ToleranceSupremum
        ``value = R_lo`` of the bracket, certified when the Pick matrix is
        positive definite at ``R_lo`` and indefinite at ``R_hi`` beyond rounding.

    Examples
    --------
    First order ``x' = x + (2 + r) u``: ``sup R = |b / db| = 2``, not attained.

    >>> s = tolerable_supremum(UncertainPlant(A=[[1.0]], B=[[2.0]], dB=[[1.0]]))
    >>> round(s.value, 8), s.attained, s.certificate.status.value
    (2.0, False, 'certified')

    Example 2.1: ``2 sqrt(2) - 1``.

    >>> p = UncertainPlant(A=[[1, -1], [1, 2]], B=[[-1], [-2]], dB=[[1], [0]])
    >>> round(tolerable_supremum(p).value, 8), round(2 * 2 ** 0.5 - 1, 8)
    (1.82842712, 1.82842712)
    """
    if not isinstance(plant, UncertainPlant):
        raise InvalidValueError(f"plant must be a synth.UncertainPlant; got {type(plant).__name__}")
    decay = as_scalar("decay", decay, nonnegative=True)
    rtol = as_scalar("rtol", rtol, positive=True)
    r_cap = as_scalar("r_cap", r_cap, positive=True)
    data = interpolation_data(plant, decay)
    if data.reason is not None:
        return ToleranceSupremum(math.nan, False, decay, data, None, data.reason)
    if not data.points:
        cert = Certificate("tolerable-supremum", Status.CERTIFIED, math.inf,
                           "no invariant zero in the region: no value of T is fixed", {"points": 0})
        return ToleranceSupremum(math.inf, False, decay, data, cert)
    lo, hi = 0.0, 1.0
    while True:
        lam, err = _test(data, hi, decay)
        if lam <= err:
            break
        lo = hi
        if hi >= r_cap:
            cert = Certificate("tolerable-supremum", Status.CERTIFIED, math.inf,
                               f"Pick matrix positive definite up to R = {r_cap:g}",
                               {"R_lo": lo, "min_eig_lo": lam, "eig_error": err})
            return ToleranceSupremum(math.inf, False, decay, data, cert)
        hi *= 2.0
    for _ in range(400):  # the bracket halves each step (400 steps also end a collapse to 0)
        if hi - lo <= rtol * hi:
            break
        mid = 0.5 * (lo + hi)
        lam, err = _test(data, mid, decay)
        if lam > err:
            lo = mid
        else:
            hi = mid
    lam_lo, err_lo = _test(data, lo, decay) if lo > 0 else (math.inf, 0.0)
    lam_hi, err_hi = _test(data, hi, decay)
    proven = lo > 0 and lam_lo > err_lo and lam_hi < -err_hi
    figures = {"R_lo": lo, "R_hi": hi, "min_eig_lo": lam_lo, "min_eig_hi": lam_hi,
               "eig_error_lo": err_lo, "eig_error_hi": err_hi, "points": len(data.points),
               "pick_size": int(sum(data.orders)), "decay": decay}
    if proven:
        msg = (f"Pick matrix positive definite at R = {lo:.12g} and indefinite (or R t on a slit) at "
               f"R = {hi:.12g}, beyond the eigenvalue rounding bound")
        status = Status.CERTIFIED
    else:
        msg = "bisection ended inside the eigenvalue rounding bound: the bracket is not proven"
        status = Status.INACCURATE
    cert = Certificate("tolerable-supremum", status, lo, msg, figures)
    return ToleranceSupremum(lo, False, decay, data, cert)
