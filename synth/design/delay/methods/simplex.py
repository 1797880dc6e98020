"""Nelder-Mead simplex iteration on Python floats: the iterates of SciPy's, without its per-call overhead.

:func:`nelder_mead` repeats the arithmetic of
``scipy.optimize.minimize(fun, x0, method="Nelder-Mead", callback=cb, options={"xatol", "fatol",
"maxiter", "adaptive"})`` (no bounds, no ``maxfev``, no initial simplex) operation by operation and in
the same order -- the initial simplex (``(1 + 0.05) x_k``, or ``0.00025`` for a zero entry), the
centroid as the running sum of the first ``N`` vertices over ``N``, the reflection ``(1 + rho) xbar -
rho x_N``, expansion, outside and inside contraction, shrink, the convergence test on
``max |x_j - x_0|`` and ``max |f_0 - f_j|``, and the vertex order by ``numpy.argsort`` (called on the
same values, twice after the first simplex as SciPy does, so that ties fall the same way) -- so the
points at which ``fun`` is called, the values passed to ``callback`` and the result are the same to
the last bit (``tests/test_simplex_port.py`` compares them with SciPy's on the collocation
objective and on test functions).  What it drops is the wrapping around each call (a copy of the
point, a scalar check, an ``OptimizeResult`` and a callback wrapper per iteration), which was a fifth
of the CPU time of the chapter-3 searches, whose objective is one small ``dgeev``.

Reference: J. A. Nelder and R. Mead, *A simplex method for function minimization*, Comput. J. 7
(1965) 308-313; the adaptive coefficients of F. Gao and L. Han, Comput. Optim. Appl. 51 (2012)
259-277, as SciPy uses them.
"""

from __future__ import annotations

from typing import Callable

import numpy as np

__all__ = ["nelder_mead", "SimplexResult"]

_NONZDELT = 0.05
_ZDELT = 0.00025


class SimplexResult:
    """``x`` (ndarray), ``fun`` (float), ``success`` (False when ``maxiter`` ended the run), ``nit`` (SciPy's count, from 1)."""

    __slots__ = ("x", "fun", "success", "nit")

    def __init__(self, x, fun, success, nit):
        self.x, self.fun, self.success, self.nit = x, fun, success, nit


def _order(fsim: list) -> list:
    return np.argsort(np.array(fsim, dtype=float)).tolist()


def nelder_mead(fun: Callable[[np.ndarray], float], x0, *, xatol: float = 1e-4, fatol: float = 1e-4,
                maxiter: int | None = None, adaptive: bool = False,
                callback: Callable[[np.ndarray], None] | None = None) -> SimplexResult:
    """Minimize ``fun`` by the Nelder-Mead simplex method, as SciPy's ``minimize(method="Nelder-Mead")``.

    ``fun`` is called with a fresh float array and must return a real number (never NaN: the
    vertex order of a NaN would not be SciPy's); ``callback(x)`` gets a copy of the best vertex
    after every iteration.  Exceptions raised by either propagate.  ``maxiter`` None: ``200 N``.

    Examples
    --------
    >>> from scipy.optimize import minimize
    >>> f = lambda x: float((x[0] - 1) ** 2 + 10 * abs(x[1] + 0.5))
    >>> r = nelder_mead(f, [3.0, 2.0], xatol=1e-9, fatol=1e-11, maxiter=400)
    >>> s = minimize(f, [3.0, 2.0], method="Nelder-Mead", options={"xatol": 1e-9, "fatol": 1e-11, "maxiter": 400})
    >>> r.x.tolist() == s.x.tolist(), r.fun == float(s.fun), r.success == s.success, r.nit == s.nit
    (True, True, True, True)
    """
    x0 = [float(v) for v in np.asarray(x0, dtype=float).ravel()]
    n = len(x0)
    if adaptive:
        dim = float(n)
        rho, chi, psi, sigma = 1, 1 + 2 / dim, 0.75 - 1 / (2 * dim), 1 - 1 / dim
    else:
        rho, chi, psi, sigma = 1, 2, 0.5, 0.5
    maxiter = n * 200 if maxiter is None else maxiter
    c_r, c_e, c_c = 1 + rho, 1 + rho * chi, 1 + psi * rho
    rc, pr, mp = rho * chi, psi * rho, 1 - psi
    arr = np.array

    sim = [x0]
    for k in range(n):
        y = list(x0)
        y[k] = (1 + _NONZDELT) * y[k] if y[k] != 0 else _ZDELT
        sim.append(y)
    fsim = [fun(arr(v)) for v in sim]
    for _ in range(2):  # SciPy sorts the first simplex twice
        ind = _order(fsim)
        sim, fsim = [sim[i] for i in ind], [fsim[i] for i in ind]

    iterations = 1
    while iterations < maxiter:
        s0, f0 = sim[0], fsim[0]
        if (max(abs(a - b) for v in sim[1:] for a, b in zip(v, s0)) <= xatol
                and max(abs(f0 - f) for f in fsim[1:]) <= fatol):
            break
        xbar = list(sim[0])
        for v in sim[1:-1]:
            xbar = [s + a for s, a in zip(xbar, v)]
        xbar = [s / n for s in xbar]
        worst = sim[-1]
        xr = [c_r * b - rho * w for b, w in zip(xbar, worst)]
        fxr = fun(arr(xr))
        if fxr < f0:
            xe = [c_e * b - rc * w for b, w in zip(xbar, worst)]
            fxe = fun(arr(xe))
            sim[-1], fsim[-1] = (xe, fxe) if fxe < fxr else (xr, fxr)
        elif fxr < fsim[-2]:
            sim[-1], fsim[-1] = xr, fxr
        else:
            shrink = False
            if fxr < fsim[-1]:
                xc = [c_c * b - pr * w for b, w in zip(xbar, worst)]
                fxc = fun(arr(xc))
                if fxc <= fxr:
                    sim[-1], fsim[-1] = xc, fxc
                else:
                    shrink = True
            else:
                xcc = [mp * b + psi * w for b, w in zip(xbar, worst)]
                fxcc = fun(arr(xcc))
                if fxcc < fsim[-1]:
                    sim[-1], fsim[-1] = xcc, fxcc
                else:
                    shrink = True
            if shrink:
                for j in range(1, n + 1):
                    sim[j] = [a + sigma * (b - a) for a, b in zip(s0, sim[j])]
                    fsim[j] = fun(arr(sim[j]))
        iterations += 1
        ind = _order(fsim)
        sim, fsim = [sim[i] for i in ind], [fsim[i] for i in ind]
        if callback is not None:
            callback(arr(sim[0]))
    return SimplexResult(arr(sim[0]), float(min(fsim)), iterations < maxiter, iterations)
