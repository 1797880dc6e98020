"""The search's fast path: the sampled worst abscissa without building a system per sample.

The closed loop of :func:`synth.verify.family_from` is affine in the
uncertainty ``r`` *and* in the controller parameters ``p`` (every block of
:func:`synth.delay_closed_loop` is linear in ``K`` or in ``Ac, Bc, Cc, Dc``),
so the family at ``p`` is ``F(0) + sum_j p_j (F(e_j) - F(0))``, computed once.
Along the loop delay ``t`` the collocation matrix of
:func:`synth.spectrum.collocation.generator_matrix` keeps its boundary row
(the interpolation nodes sit at ``tau_k / tau_max``, independent of ``t``)
and scales its lower block by ``1 / t``.  So one evaluation of the sampled
objective is a few small matrix sums and one dense eigenvalue solve per
sample -- the same matrices as :func:`sampled_worst_abscissa` builds through
``DelaySystem`` objects (a test checks the values agree), without the
per-sample validation.  Uncertified: the optimizers' fast path only.
"""

from __future__ import annotations

import math

import numpy as np

from ..spectrum.collocation import _interp_row, _lower_block
from ..verify.robust_family import family_from

__all__ = ["AffineSampler"]

_PENALTY = 1e6


def _stack(fam) -> np.ndarray:
    """``(2 + 2K, N, N)``: ``P0, Q0, P_1, Q_1, ...``."""
    return np.array([fam.P0, fam.Q0] + [M for P, Q in zip(fam.P, fam.Q) for M in (P, Q)])


class AffineSampler:
    """Sampled worst abscissa of ``family_from(plant, controller0.with_parameters(p))`` on a grid of a box.

    Parameters
    ----------
    plant : object with ``.at(r) -> DelayedFeedbackPlant``
    controller0 : StaticGain or DynamicController (structure)
    degree : int
        Collocation degree of each sample.

    Examples
    --------
    >>> import synth
    >>> p = synth.delayed_plant(1.0, 1.0, dB=[[1.0]], tau_a=0.2)
    >>> s = AffineSampler(p, synth.StaticGain([[-2.0]]))
    >>> round(s.worst([-3.0], 0.2, 0.0), 6)  # t = 0: 1 - 3 (1 + r) at r = -0.2
    -1.4
    """

    def __init__(self, plant, controller0, degree: int = 10) -> None:
        p0 = np.asarray(controller0.parameters, dtype=float)
        self.controller0 = controller0
        base = family_from(plant, controller0.with_parameters(np.zeros(p0.size)))
        self.taus = np.array(base.taus, dtype=float)
        self.n = base.n
        S0 = _stack(base)
        cols = []
        for j in range(p0.size):
            e = np.zeros(p0.size)
            e[j] = 1.0
            fam = family_from(plant, controller0.with_parameters(e))
            if fam.taus != base.taus:
                raise ValueError("the loop's delays depend on the controller parameters")
            cols.append(_stack(fam) - S0)
        self.S0 = S0
        self.dS = np.array(cols) if cols else np.zeros((0,) + S0.shape)
        self.N = int(degree)
        if self.taus.size:
            T = float(self.taus.max())
            self.T = T
            self.rows = np.array([_interp_row(self.N, float(tk / T)) for tk in self.taus])  # (K, N+1)
            self.lower = np.array(_lower_block(self.N, self.n)) / T
        # affinity check at the start controller (a different code path: family_from itself)
        ref = _stack(family_from(plant, controller0))
        got = self.stack(p0)
        if not np.allclose(ref, got, rtol=1e-9, atol=1e-9 * (1.0 + np.abs(ref).max())):
            raise ValueError("the closed loop is not affine in the controller parameters")

    def stack(self, p) -> np.ndarray:
        """``P0, Q0, P_k, Q_k`` of the loop at parameters ``p``."""
        return self.S0 + np.tensordot(np.asarray(p, dtype=float), self.dS, axes=(0, 0))

    def abscissa(self, S: np.ndarray, r: float, t: float) -> float:
        """Collocation abscissa of the loop ``S`` (from :meth:`stack`) at ``(r, t)`` (uncertified)."""
        n = self.n
        A0 = S[0] + r * S[1]
        Ak = S[2::2] + r * S[3::2]
        if t <= 0.0 or not self.taus.size:
            M = A0 + Ak.sum(axis=0)
        else:
            M = self.lower * (1.0 / t)
            C = np.einsum("kj,kab->jab", self.rows, Ak)
            C[0] += A0
            M[:n, :] = C.transpose(1, 0, 2).reshape(n, n * (self.N + 1))
        try:
            ev = np.linalg.eigvals(M)
        except np.linalg.LinAlgError:
            return _PENALTY
        return float(ev.real.max()) if np.all(np.isfinite(ev)) else _PENALTY

    def worst(self, p, R: float, tau_bar: float, n_r: int = 3, n_t: int = 3) -> float:
        """``max`` of :meth:`abscissa` over an ``n_r x n_t`` grid of ``[-R, R] x [0, tau_bar]``.

        The same matrices as :meth:`abscissa` builds, each row block once per ``r`` (it does not depend
        on ``t``), and one batched eigenvalue call per matrix size (LAPACK runs on each matrix as it
        would alone: the value is :meth:`abscissa`'s maximum exactly, which a test checks).
        """
        S = self.stack(p)
        if not np.all(np.isfinite(S)):
            return _PENALTY
        rs = np.linspace(-R, R, n_r) if R > 0 else [0.0]
        ts = np.linspace(0.0, tau_bar, n_t) if tau_bar > 0 else [0.0]
        n, delayed = self.n, bool(self.taus.size)
        small, big = [], []
        for r in rs:
            r = float(r)
            A0 = S[0] + r * S[1]
            Ak = S[2::2] + r * S[3::2]
            top = None
            for t in ts:
                t = float(t)
                if t <= 0.0 or not delayed:
                    small.append(A0 + Ak.sum(axis=0))
                    continue
                if top is None:
                    C = np.einsum("kj,kab->jab", self.rows, Ak)
                    C[0] += A0
                    top = C.transpose(1, 0, 2).reshape(n, n * (self.N + 1))
                M = self.lower * (1.0 / t)
                M[:n, :] = top
                big.append(M)
        return max(_batch_max(small), _batch_max(big))


def _batch_max(mats: list) -> float:
    """Largest real part over the eigenvalues of equal-size ``mats`` (``_PENALTY`` for a matrix whose
    eigenvalues fail or are not finite, as :meth:`AffineSampler.abscissa`); ``-inf`` for none."""
    if not mats:
        return -math.inf
    try:
        ev = np.linalg.eigvals(np.array(mats))
    except np.linalg.LinAlgError:  # one matrix failed: each on its own, as abscissa() does
        out = []
        for M in mats:
            try:
                e = np.linalg.eigvals(M)
            except np.linalg.LinAlgError:
                out.append(_PENALTY)
                continue
            out.append(float(e.real.max()) if np.all(np.isfinite(e)) else _PENALTY)
        return max(out)
    ok = np.all(np.isfinite(ev), axis=1)
    vals = np.where(ok, ev.real.max(axis=1) if ev.size else -math.inf, _PENALTY)
    return float(vals.max())
