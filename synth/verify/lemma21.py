"""Lemma 2.1 of the thesis (Fu & Barmish 1988): tolerable uncertainty interval.

For Hurwitz ``M0``, ``M0 + r M1`` is Hurwitz for every ``r`` in
``(r_min, r_max)``.  An eigenvalue of ``M(r) = M0 + r M1`` reaches the
imaginary axis exactly when two eigenvalues satisfy ``mu_i + mu_j = 0``
(a pair ``+-j w`` or an eigenvalue at 0).  Two equivalent tests:

``method="kronecker"`` (the thesis's form)::

    H = -(M0 (+) M0)^{-1} (M1 (+) M1),      (+) the Kronecker sum, size n^2

``method="bialternate"`` (guardian map, Saydy, Tits & Abed 1990)::

    H_c = -(M0 (.) M0)^{-1} (M1 (.) M1),    (.) the bialternate sum, size n(n-1)/2
    H_0 = -M0^{-1} M1                        (real crossings, det M(r) = 0)

``M (.) M`` is ``M (+) M`` restricted to antisymmetric tensors; its eigenvalues
are ``mu_i + mu_j`` for ``i < j``.  In both cases the crossing values are
``r = 1 / lambda`` over the real eigenvalues ``lambda`` of the test matrices:
``r_max = 1 / lambda_max^+`` and ``r_min = 1 / lambda_min^-`` (``+-inf`` where
no eigenvalue of that sign exists).

Numerics.  Test matrices are singular whenever ``M1`` is (a rank-one
uncertainty makes most of their eigenvalues exactly zero); rounding turns
those zeros into ``~1e-11`` and would report spurious crossings at
``|r| ~ 1e10``.  Eigenvalues with ``|lambda| <= zero_tol * rho`` (``rho`` the
largest eigenvalue modulus) are therefore "no crossing", and every remaining
candidate is *validated*: a candidate ``r``, polished by Newton on the guardian
polynomial ``det M(r)`` or ``det(M(r) (.) M(r))`` (a candidate at which
neither Newton run converges is not a root of either, hence no crossing), is
a crossing only if ``M(r)`` has an eigenvalue on the imaginary axis (``|Re mu| <= check_tol (1 +
||M(r)||)``); the first candidate of each sign that passes is the end of the
interval (:func:`first_crossing`: the candidates decide, there is no
bisection on the abscissa).  ``bialternate`` is the
default: the Kronecker form lists every complex-pair crossing twice (a double
eigenvalue of ``H``), carries ``n`` more rounding zeros per zero of ``M1``
(Example 2.3: spurious candidates at ``r ~ -5e10`` and ``-2e12``; the
bialternate form has none), and is slower:
measured single-threaded, 0.43 / 0.36 ms at ``n = 3``, 10 / 1.7 ms at
``n = 12``, 90 / 19 ms at ``n = 20`` (Kronecker / bialternate,
``python -m synth.bench.verify``).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from .._validate import as_matrix, as_scalar
from ..errors import DimensionError, InvalidValueError, NotHurwitzError

__all__ = [
    "ToleranceInterval",
    "tolerable_bound",
    "tolerable_interval",
    "kronecker_sum",
    "bialternate_sum",
    "crossing_candidates",
]

METHODS = ("bialternate", "kronecker")


def kronecker_sum(M: np.ndarray) -> np.ndarray:
    """``M (+) M = M (x) I + I (x) M`` (eigenvalues ``mu_i + mu_j``, all ``i, j``).

    Examples
    --------
    >>> kronecker_sum(np.diag([1.0, 2.0])).diagonal().tolist()
    [2.0, 3.0, 3.0, 4.0]
    """
    M = np.asarray(M, dtype=float)
    n = M.shape[0]
    eye = np.eye(n)
    # entry (i n + a, j n + b) = M[i, j] I[a, b] + I[i, j] M[a, b]: the products and sum of np.kron(M, I) +
    # np.kron(I, M), in one broadcast (bit for bit the same matrix, without kron's overhead)
    K = M[:, None, :, None] * eye[None, :, None, :] + eye[:, None, :, None] * M[None, :, None, :]
    return K.reshape(n * n, n * n)


@functools.lru_cache(maxsize=16)
def _bialternate_plan(n: int):
    """The index arrays of :func:`bialternate_sum` for size ``n`` (they depend on ``n`` only; built once):
    ``(m, first, second)``; each term ``(rows, cols, signs, k, i)`` adds ``signs * M[k, i]`` at
    ``(rows, cols)``."""
    p, q = np.triu_indices(n, k=1)
    m = p.size
    index = -np.ones((n, n), dtype=int)
    index[p, q] = np.arange(m)
    index[q, p] = np.arange(m)
    sign = np.zeros((n, n))
    sign[p, q] = 1.0
    sign[q, p] = -1.0
    # column c = (i, j): M e_i ^ e_j = sum_k M[k, i] e_k ^ e_j ; e_i ^ M e_j = sum_k M[k, j] e_i ^ e_k
    cols = np.repeat(np.arange(m), n)
    I, J, K = np.repeat(p, n), np.repeat(q, n), np.tile(np.arange(n), m)
    f, g = K != J, K != I
    first = (index[K[f], J[f]], cols[f], sign[K[f], J[f]], K[f], I[f])
    second = (index[I[g], K[g]], cols[g], sign[I[g], K[g]], K[g], J[g])
    for a in first + second:
        a.setflags(write=False)
    return m, first, second


def bialternate_sum(M: np.ndarray) -> np.ndarray:
    """Bialternate sum ``M (.) M`` of size ``n(n-1)/2`` (eigenvalues ``mu_i + mu_j``, ``i < j``).

    It is ``M (+) M`` acting on the basis ``e_p ^ e_q`` (``p < q``) of
    antisymmetric tensors: ``(M (+) M)(e_i ^ e_j) = M e_i ^ e_j + e_i ^ M e_j``.

    Examples
    --------
    >>> np.sort(np.linalg.eigvals(bialternate_sum(np.diag([1.0, 2.0, 4.0]))).real).tolist()
    [3.0, 5.0, 6.0]
    """
    M = np.asarray(M, dtype=float)
    m, (r1, c1, s1, k1, i1), (r2, c2, s2, k2, j2) = _bialternate_plan(M.shape[0])
    L = np.zeros((m, m))
    if m == 0:
        return L
    np.add.at(L, (r1, c1), s1 * M[k1, i1])
    np.add.at(L, (r2, c2), s2 * M[k2, j2])
    return L


def _real_inverse_eigs(K0: np.ndarray, K1: np.ndarray, imag_tol: float, zero_tol: float) -> np.ndarray:
    """Real eigenvalues of ``-K0^{-1} K1`` that are not rounding zeros, as ``r = 1 / lambda``."""
    if K0.size == 0:
        return np.zeros(0)
    H = -sla.solve(K0, K1, check_finite=False)
    ev = np.linalg.eigvals(H)
    rho = float(np.max(np.abs(ev)))
    if rho == 0.0:
        return np.zeros(0)
    real = ev[np.abs(ev.imag) <= imag_tol * np.abs(ev)].real
    real = real[np.abs(real) > zero_tol * rho]
    return 1.0 / real


def crossing_candidates(
    M0, M1, *, method: str = "bialternate", imag_tol: float = 1e-6, zero_tol: float = 1e-9
) -> np.ndarray:
    """Sorted candidate values ``r`` at which ``M0 + r M1`` may have an imaginary-axis eigenvalue.

    Candidates are ``1 / lambda`` over the real eigenvalues of the test
    matrices of :func:`tolerable_bound` (not yet validated).

    Examples
    --------
    ``diag(r - 1, -2)``: ``det M(r) = 0`` at ``r = 1``, ``mu_1 + mu_2 = 0`` at ``r = 3``
    (a candidate only: ``M(3)`` is already unstable):

    >>> crossing_candidates(np.diag([-1.0, -2.0]), np.diag([1.0, 0.0])).tolist()
    [1.0, 3.0]
    """
    M0 = np.asarray(M0, dtype=float)
    M1 = np.asarray(M1, dtype=float)
    if method == "kronecker":
        r = _real_inverse_eigs(kronecker_sum(M0), kronecker_sum(M1), imag_tol, zero_tol)
    elif method == "bialternate":
        r = np.concatenate([
            _real_inverse_eigs(bialternate_sum(M0), bialternate_sum(M1), imag_tol, zero_tol),
            _real_inverse_eigs(M0, M1, imag_tol, zero_tol),
        ])
    else:
        raise InvalidValueError(f"method must be one of {METHODS}; got {method!r}")
    return np.sort(r)


def _abscissa(M: np.ndarray) -> float:
    return float(np.max(np.linalg.eigvals(M).real))


def _newton_det(K0: np.ndarray, K1: np.ndarray, r: float, *, maxiter: int = 60) -> tuple[float, bool]:
    """Newton on the polynomial ``det(K0 + r K1) = 0`` from ``r``: ``d log det / dr = tr(K^{-1} K1)``.

    Converged when the last step is below ``1e-9 max(1, |r|)`` (ill-conditioned
    roots jitter at rounding level above ``eps``).
    """
    step = np.inf
    for _ in range(maxiter):
        try:
            t = float(np.trace(np.linalg.solve(K0 + r * K1, K1)).real)
        except np.linalg.LinAlgError:  # exactly singular: r is a root
            return r, True
        if t == 0.0 or not np.isfinite(t):
            return r, False
        step = -1.0 / t
        r += step
        if abs(step) <= 1e-14 * max(1.0, abs(r)):
            break
    return r, bool(np.isfinite(r) and abs(step) <= 1e-9 * max(1.0, abs(r)))


def _guardian_pairs(M0: np.ndarray, M1: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """The guardian polynomials' pencils: ``det M(r)`` (real crossings), ``det(M(r) (.) M(r))`` (pairs)."""
    pairs = [(M0, M1)]
    if M0.shape[0] > 1:
        pairs.append((bialternate_sum(M0), bialternate_sum(M1)))
    return pairs


def first_crossing(M0, M1, cands: np.ndarray, check_tol: float, sign: float,
                   rel_step: float = 1e-3, pencils: list | None = None) -> tuple[float, complex]:
    """The crossing of smallest ``|r|`` among the candidates (one sign of ``r``).

    The candidates decide: by Lemma 2.1 every ``r`` at which ``M(r) = M0 + r
    M1`` has an eigenvalue on the imaginary axis is a root of ``det M(r)`` or
    of ``det(M(r) (.) M(r))``, hence a candidate, so ``M(r)`` stays Hurwitz up
    to the first candidate at which it *has* an axis eigenvalue.  Candidates
    are visited by increasing ``|r|``.  Each is polished by Newton on
    ``det M(r) = 0``, else on ``det(M(r) (.) M(r)) = 0`` (polynomials in
    ``r``: robust where eigenvalues collide; the Kronecker form loses digits
    there, e.g. a candidate 7 % late on a near-double real crossing), keeping
    a polished value of the candidate's sign with ``|r| <= (1 + rel_step)
    |candidate|``; the smallest validated ``|r|`` of the candidate wins.  The
    raw candidate itself is never tested: the axis test is relative to
    ``||M(r)||``, which at a rounding-zero candidate ``|r| ~ 1e8`` admits any
    bounded eigenvalue (Example 2.3's printed loop: ``r = -4.33e8`` passed with
    ``Re mu = -0.0134``), so only a root of a guardian polynomial may win.  The candidate is a crossing when ``M(r)`` has
    an eigenvalue with ``|Re mu| <= check_tol (1 + ||M(r)||_2)`` there -- a
    test on the spectrum at one point, no bisection and no sign test of the
    abscissa.  Other candidates are debris (rounding zeros, ``mu_i = -mu_j``
    off the axis) and are skipped.

    Returns ``(r, mu)`` with ``mu`` the axis eigenvalue (``Im mu >= 0``), or
    ``(sign * inf, nan)`` when no candidate is a crossing.  ``pencils``: ``_guardian_pairs(M0, M1)``
    when the caller has them (both signs of one loop share them).
    """
    M0 = np.asarray(M0, dtype=float)
    M1 = np.asarray(M1, dtype=float)
    cands = np.asarray(cands, dtype=float)
    pencils = _guardian_pairs(M0, M1) if pencils is None else pencils
    for rc in cands[np.argsort(np.abs(cands))]:
        tries = []  # only roots of a guardian polynomial: a raw candidate is never validated by itself
        for K0, K1 in pencils:
            r, conv = _newton_det(K0, K1, float(rc))
            if conv and np.sign(r) == np.sign(rc) and abs(r) <= (1.0 + rel_step) * abs(rc):
                tries.append(r)
        hits = []
        for r in tries:
            M = M0 + r * M1
            ev = np.linalg.eigvals(M)
            mu = ev[np.argmin(np.abs(ev.real))]
            if abs(mu.real) <= check_tol * (1.0 + np.linalg.norm(M, 2)):
                hits.append((abs(r), abs(mu.real), r, mu))
        if hits:
            _, _, r, mu = min(hits)
            return float(r), complex(mu.real, abs(mu.imag))
    return float(np.copysign(np.inf, sign)), complex(np.nan, np.nan)


@dataclass(frozen=True)
class ToleranceInterval:
    """Lemma 2.1 interval with the crossing at each end.

    Attributes
    ----------
    r_min, r_max : float
        ``M0 + r M1`` is Hurwitz exactly on ``(r_min, r_max)``; ``-inf``/``+inf``
        where no crossing exists.
    mu_min, mu_max : complex
        Eigenvalue of ``M(r_min)`` / ``M(r_max)`` on the imaginary axis
        (``0`` for a real crossing, ``j w`` for a pair); ``nan`` at an infinite end.
    method : str
    candidates : tuple of float
        Every real crossing candidate ``1 / lambda`` (before validation).
    """

    r_min: float
    r_max: float
    mu_min: complex
    mu_max: complex
    method: str
    candidates: tuple[float, ...]

    def __iter__(self):
        return iter((self.r_min, self.r_max))


def tolerable_interval(
    M0,
    M1,
    *,
    method: str = "bialternate",
    imag_tol: float = 1e-6,
    zero_tol: float = 1e-9,
    check_tol: float = 1e-7,
) -> ToleranceInterval:
    """:func:`tolerable_bound` with the crossing eigenvalues and the candidates.

    Same parameters, equation and errors as :func:`tolerable_bound`.

    Examples
    --------
    ``[[-1, 1], [-1, -1]] + r I``: the pair ``r - 1 +- j`` crosses at ``r = 1``, ``mu = j``:

    >>> iv = tolerable_interval([[-1, 1], [-1, -1]], np.eye(2))
    >>> round(iv.r_max, 12), complex(round(iv.mu_max.real, 12), round(iv.mu_max.imag, 12)), iv.r_min
    (1.0, 1j, -inf)
    >>> r_min, r_max = iv
    """
    M0 = as_matrix("M0", M0, square=True)
    M1 = as_matrix("M1", M1, square=True)
    if M0.shape != M1.shape:
        raise DimensionError(f"M0 and M1 must have the same shape; got {M0.shape} and {M1.shape}")
    if M0.shape[0] == 0:
        raise DimensionError("M0 and M1 must be at least 1x1; got 0x0 matrices")
    if method not in METHODS:
        raise InvalidValueError(f"method must be one of {METHODS}; got {method!r}")
    for name, val in (("imag_tol", imag_tol), ("zero_tol", zero_tol), ("check_tol", check_tol)):
        as_scalar(name, val, positive=True)
    alpha = _abscissa(M0)
    if alpha >= 0:
        raise NotHurwitzError(f"M0 must be Hurwitz; its spectral abscissa is {alpha:.6g} >= 0")
    cands = crossing_candidates(M0, M1, method=method, imag_tol=imag_tol, zero_tol=zero_tol)
    pencils = _guardian_pairs(M0, M1)  # the guardian pencils of both ends, built once
    r_max, mu_max = first_crossing(M0, M1, cands[cands > 0], check_tol, +1.0, pencils=pencils)
    r_min, mu_min = first_crossing(M0, M1, cands[cands < 0], check_tol, -1.0, pencils=pencils)
    return ToleranceInterval(r_min, r_max, mu_min, mu_max, method, tuple(float(c) for c in cands))


def tolerable_bound(
    M0,
    M1,
    *,
    method: str = "bialternate",
    imag_tol: float = 1e-6,
    zero_tol: float = 1e-9,
    check_tol: float = 1e-7,
) -> tuple[float, float]:
    """Largest interval ``(r_min, r_max)`` around 0 on which ``M0 + r M1`` is Hurwitz.

    Solves ``det(M(r) (+) M(r)) = 0`` (Kronecker form) or
    ``det(M(r) (.) M(r)) det M(r) = 0`` (bialternate form) for the real ``r``
    of smallest modulus on each side of 0, ``M(r) = M0 + r M1`` (Lemma 2.1).

    Parameters
    ----------
    M0 : (n, n) array_like
        Hurwitz matrix (nominal closed loop).
    M1 : (n, n) array_like
        Direction of the uncertainty.
    method : {"bialternate", "kronecker"}
        Test matrices (see the module docstring); both give the same interval.
    imag_tol : float
        Eigenvalues ``lambda`` of the test matrix with ``|Im| <= imag_tol |lambda|``
        are real (defective eigenvalues split by ``~sqrt(eps)``).
    zero_tol : float
        Eigenvalues with ``|lambda| <= zero_tol * max|lambda|`` are rounding
        zeros: no crossing.  Crossings with ``|r| > 1 / (zero_tol max|lambda|)``
        are therefore reported as infinite.
    check_tol : float
        A candidate ``r`` (polished by Newton on the guardian polynomials) is a
        crossing when ``M(r)`` has an eigenvalue with ``|Re mu| <= check_tol
        (1 + ||M(r)||_2)``; other candidates are dropped (:func:`first_crossing`).

    Returns
    -------
    (r_min, r_max) : tuple of float
        ``r_min < 0 < r_max``; ``-inf`` / ``+inf`` where no crossing exists.

    Raises
    ------
    DimensionError
        ``M0`` and ``M1`` are not square matrices of the same size, or are 0x0.
    InvalidValueError
        NaN/inf entries, an unknown ``method`` or a non-positive tolerance.
    NotHurwitzError
        ``M0`` is not Hurwitz.

    Examples
    --------
    ``diag(-1, -2) + r diag(1, 0)`` is Hurwitz exactly for ``r < 1``:

    >>> tolerable_bound([[-1, 0], [0, -2]], [[1, 0], [0, 0]])
    (-inf, 1.0)

    A pair crossing: ``[[-1, 1], [-1, -1]] + r I`` has eigenvalues ``r - 1 +- j``:

    >>> r_min, r_max = tolerable_bound([[-1, 1], [-1, -1]], np.eye(2), method="kronecker")
    >>> float(round(r_max, 12)), r_min
    (1.0, -inf)
    """
    iv = tolerable_interval(M0, M1, method=method, imag_tol=imag_tol, zero_tol=zero_tol, check_tol=check_tol)
    return iv.r_min, iv.r_max
