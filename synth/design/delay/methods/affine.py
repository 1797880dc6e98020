"""The collocation matrix of a closed loop as an affine function of the free controller parameters.

Every chapter-3 closed loop (static, dynamic and artificial-delay families)
places the controller parameters as entries of its system matrices, so for
fixed delays the loop's matrices, and hence the collocation matrix of
:func:`~synth.spectrum.collocation.generator_matrix` at a fixed degree, are
affine in the free parameters ``q``::

    M(q) = M(q_ref) + sum_j (q - q_ref)_j G_j,   G_j = M(q_ref + e_j) - M(q_ref).

An optimizer that evaluates the abscissa thousands of times then pays one
``n_p``-term matrix sum and one ``eigvals`` per evaluation instead of
building and validating a controller, a closed loop and its collocation
matrix.  :meth:`AffineGenerator.build` checks the decomposition (same delays
at every build point, and ``M`` at a further point matched to rounding)
and returns None when it does not hold, so callers keep the general path.
This is an inner-loop objective only: final designs are certified on the
loop built from the controller itself.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from ....controllers import delay_closed_loop
from ....errors import SynthError
from ....spectrum.collocation import generator_matrix

__all__ = ["AffineGenerator"]

#: relative mismatch above which the affine decomposition is rejected
AFFINE_TOL = 1e-10


@dataclass(frozen=True)
class AffineGenerator:
    """``M(q) = M0 + sum_j (q - q_ref)_j G[j]`` for one plant, controller structure and degree.

    Examples
    --------
    >>> from synth import ArtificialDelayController, DelayedFeedbackPlant
    >>> from synth.design.delay.methods.base import Parameterization
    >>> p = DelayedFeedbackPlant.scalar(2.0, 1.0, 0.3, 0.25)
    >>> par = Parameterization.build(ArtificialDelayController.scalar(-1.0, -1.0, tau_c=0.34), None)
    >>> gen = AffineGenerator.build(p, par, 12)
    >>> q = np.array([-5.2229, -10.4469])
    >>> M = generator_matrix(delay_closed_loop(p, par.controller(q)), 12)
    >>> bool(np.allclose(gen.matrix(q), M, rtol=0, atol=1e-12 * np.abs(M).max()))
    True
    """

    q_ref: np.ndarray
    M0: np.ndarray
    G: np.ndarray  # (n_p, size, size)
    rows: np.ndarray = field(init=False, repr=False)  # the rows where some G[j] is nonzero
    G_rows: np.ndarray = field(init=False, repr=False)  # G on those rows, (n_p, rows * size)
    M0_f: np.ndarray = field(init=False, repr=False)  # M0 in Fortran order (:meth:`matrix_f`)
    finite: bool = field(init=False, repr=False)  # M0 and G finite: M(q) is finite for every finite q

    def __post_init__(self) -> None:
        rows = np.flatnonzero(np.abs(self.G).sum(axis=(0, 2)) > 0)
        object.__setattr__(self, "rows", rows)
        object.__setattr__(self, "G_rows", np.ascontiguousarray(self.G[:, rows, :]).reshape(self.G.shape[0], -1))
        object.__setattr__(self, "M0_f", np.asfortranarray(self.M0))
        object.__setattr__(self, "finite", bool(np.isfinite(self.M0).all() and np.isfinite(self.G).all()))

    @classmethod
    def build(cls, plant, par, degree: int) -> AffineGenerator | None:
        """The decomposition at ``degree``, or None when the loop is not affine in ``q`` with fixed delays."""
        q0 = np.asarray(par.q0, dtype=float)
        n_p = q0.size
        if n_p == 0:
            return None
        rng = np.random.default_rng(12345)
        q_ref = q0 + 0.37 + 0.1 * rng.standard_normal(n_p)  # generic: no parameter exactly 0
        try:
            loops = [delay_closed_loop(plant, par.controller(q_ref + dq)) for dq in [np.zeros(n_p), *np.eye(n_p)]]
            delays = loops[0].delays
            if any(lp.delays != delays for lp in loops) or not delays:
                return None
            mats = [generator_matrix(lp, degree) for lp in loops]
            q_chk = q_ref + rng.standard_normal(n_p)
            chk_loop = delay_closed_loop(plant, par.controller(q_chk))
            if chk_loop.delays != delays:
                return None
            M_chk = generator_matrix(chk_loop, degree)
        except (SynthError, ValueError):
            return None
        gen = cls(q_ref, mats[0], np.array([m - mats[0] for m in mats[1:]]))
        scale = max(float(np.abs(M_chk).max()), 1.0)
        if float(np.abs(gen.matrix(q_chk) - M_chk).max()) > AFFINE_TOL * scale:
            return None
        return gen

    def matrix(self, q) -> np.ndarray:
        """The collocation matrix at ``q`` (a fresh array).

        Only the boundary rows depend on ``q`` (the differentiation rows are fixed), so only the
        rows where some ``G[j]`` is nonzero are updated, with the product ``tensordot`` forms
        (``dot`` of ``d`` as one row with the stacked rows): bit-identical to ``M0 +
        tensordot(d, G, axes=1)``, in a third of the time at size 26.
        """
        d = np.asarray(q, dtype=float) - self.q_ref
        M = self.M0.copy()
        M[self.rows] += np.dot(d.reshape(1, -1), self.G_rows).reshape(self.rows.size, -1)
        return M

    def matrix_f(self, q) -> np.ndarray:
        """:meth:`matrix` as a fresh Fortran-ordered array (the same numbers, entry by entry), which
        LAPACK can overwrite without the copy its wrappers make of a C-ordered input.

        Examples
        --------
        >>> from synth import StaticGain, DelayedFeedbackPlant
        >>> from synth.design.delay.methods.base import Parameterization
        >>> gen = AffineGenerator.build(DelayedFeedbackPlant.scalar(2.0, 1.0, 0.3), Parameterization.build(
        ...     StaticGain([[-1.0]]), None), 6)
        >>> M = gen.matrix_f([-2.5])
        >>> M.flags.f_contiguous, M.tobytes(order="C") == gen.matrix([-2.5]).tobytes()
        (True, True)
        """
        d = np.asarray(q, dtype=float) - self.q_ref
        M = self.M0_f.copy(order="F")
        M[self.rows] += np.dot(d.reshape(1, -1), self.G_rows).reshape(self.rows.size, -1)
        return M
