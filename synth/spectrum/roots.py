"""Rightmost characteristic roots and the spectral abscissa of delay systems."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..systems import DelaySystem
from .collocation import generator_matrix
from .newton import refine_root

__all__ = ["RootsResult", "rightmost_roots", "spectral_abscissa"]


@dataclass(frozen=True)
class RootsResult:
    """Rightmost characteristic roots of a delay system.

    Attributes
    ----------
    system : DelaySystem
    roots : ndarray of complex
        Sorted by decreasing real part; conjugate pairs both listed.
    residuals : ndarray of float
        Relative smallest singular value of ``Delta(root)``.
    degree : int
        Collocation degree ``N`` used.
    converged : bool
        All returned roots Newton-converged.
    certified : bool
        No root in the region of interest can have been missed.
    message : str
    """

    system: DelaySystem
    roots: np.ndarray
    residuals: np.ndarray
    degree: int
    converged: bool
    certified: bool
    message: str

    @property
    def abscissa(self) -> float:
        return float(self.roots[0].real) if self.roots.size else -np.inf


def _default_degree(system: DelaySystem) -> int:
    return 20


def rightmost_roots(system: DelaySystem, count: int = 6, *, degree: int | None = None) -> RootsResult:
    """The ``count`` rightmost characteristic roots of ``system``.

    Examples
    --------
    Scalar ``x' = -x(t - 1)``: rightmost pair from Lambert W,
    ``lam = W0(-1)`` = -0.3181 +- 1.3372j.

    >>> r = rightmost_roots(DelaySystem([[0.0]], [([[-1.0]], 1.0)]), count=2)
    >>> np.round(r.roots, 4)
    array([-0.3181+1.3372j, -0.3181-1.3372j])
    """
    N = degree or _default_degree(system)
    ev = np.linalg.eigvals(generator_matrix(system, N))
    ev = ev[np.argsort(-ev.real)]
    cand = ev[: max(2 * count, count + 4)]
    out, res, ok = [], [], True
    for z in cand:
        lam, _, r, conv = refine_root(system, z)
        if abs(lam.imag) < 1e-12 * max(1.0, abs(lam)):
            lam = complex(lam.real, 0.0)
        out.append(lam)
        res.append(r)
        ok &= conv
    out = np.array(out)
    res = np.array(res)
    # deduplicate
    keep = []
    for i, z in enumerate(out):
        if all(abs(z - out[j]) > 1e-8 * max(1.0, abs(z)) for j in keep):
            keep.append(i)
    out, res = out[keep], res[keep]
    order = np.lexsort((-out.imag, -out.real))
    out, res = out[order][:count], res[order][:count]
    return RootsResult(system, out, res, N, bool(ok), False, "basic collocation, degree not verified")


def spectral_abscissa(system: DelaySystem) -> float:
    """Largest real part of the characteristic roots."""
    return rightmost_roots(system, count=1).abscissa
