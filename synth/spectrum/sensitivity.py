"""First-order sensitivities of characteristic roots and of the spectral abscissa.

For a simple root ``lam`` of ``det Delta(lam; p) = 0`` with right and left null
vectors ``Delta v = 0``, ``w^H Delta = 0``, differentiating ``Delta(lam(p); p)
v(p) = 0`` and multiplying by ``w^H`` gives

    d lam / d p = - w^H (dDelta/dp)(lam) v / (w^H Delta'(lam) v),

``Delta'(lam) = I + sum_k tau_k A_k exp(-lam tau_k)``.  This is the general
form of the thesis's bordered system (3.20).  For a controller parameter
``p_j`` with derivative system ``J_j`` (:func:`synth.delay_closed_loop_jacobian`),
``dDelta/dp_j(lam) = J_j.char_matrix(lam) - lam I = -(J_j.A0 + sum_k J_j.A_k
e^{-lam tau_k})``; for a delay, ``dDelta/dtau_k = lam A_k exp(-lam tau_k)``.

The spectral abscissa ``alpha(p) = max Re lam(p)`` is differentiable where a
single real root or a single conjugate pair is active; there
``grad alpha = Re d lam/d p`` of the active root.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from ..errors import DimensionError, InvalidValueError
from ..systems import DelaySystem
from .newton import relative_residuals
from .roots import RootsResult, rightmost_roots

__all__ = ["root_sensitivity", "delay_sensitivity", "abscissa_gradient", "AbscissaGradient"]


def _check_root(system: DelaySystem, lam, residual_tol: float) -> complex:
    if not isinstance(system, DelaySystem):
        raise InvalidValueError(f"system must be a DelaySystem; got {type(system).__name__}")
    try:
        lam = complex(lam)
    except (TypeError, ValueError):
        raise InvalidValueError(f"lam must be a complex number; got {lam!r}") from None
    if not (math.isfinite(lam.real) and math.isfinite(lam.imag)):
        raise InvalidValueError(f"lam must be finite; got {lam!r}")
    res = float(relative_residuals(system, np.array([lam]))[0])
    if not res <= residual_tol:
        raise InvalidValueError(
            f"lam={lam} is not a characteristic root: relative residual {res:.3g} > residual_tol={residual_tol:g}"
        )
    return lam


def _null_pair(system: DelaySystem, lam: complex, simple_tol: float) -> tuple[np.ndarray, np.ndarray, complex]:
    """``v, w`` and ``den = w^H Delta'(lam) v``; ``den`` is NaN for a non-simple root."""
    U, s, Vh = np.linalg.svd(system.char_matrix(lam))
    v, w = Vh[-1].conj(), U[:, -1]
    dD = system.char_matrix_derivative(lam)
    den = complex(w.conj() @ dD @ v)
    if abs(den) <= simple_tol * np.linalg.norm(dD, 2) or (s.size > 1 and s[-2] <= simple_tol * s[0]):
        den = complex(np.nan, np.nan)
    return v, w, den


def root_sensitivity(
    system: DelaySystem,
    lam: complex,
    derivatives: Sequence[DelaySystem],
    *,
    residual_tol: float = 1e-8,
    simple_tol: float = 1e-10,
) -> np.ndarray:
    """``d lam / d p_j`` of a simple characteristic root for each derivative system.

    Solves ``d lam/d p_j = -w^H (J_j.char_matrix(lam) - lam I) v / (w^H Delta'(lam) v)``.

    Parameters
    ----------
    system : DelaySystem
    lam : complex
        A characteristic root of ``system`` (e.g. from :func:`rightmost_roots`).
    derivatives : sequence of DelaySystem
        ``J_j`` with ``dDelta/dp_j(lam) = J_j.char_matrix(lam) - lam I``.
    residual_tol : float
        ``lam`` must have relative residual at most this.
    simple_tol : float
        The root counts as non-simple (result NaN) when ``|w^H Delta' v|`` or the
        second smallest singular value of ``Delta(lam)`` falls below this, relatively.

    Returns
    -------
    ndarray of complex, shape (len(derivatives),)
        NaN entries if the root is not simple.

    Raises
    ------
    InvalidValueError
        ``system``/``derivatives`` not DelaySystems, or ``lam`` not a root.
    DimensionError
        A derivative system of another state dimension.

    Examples
    --------
    ``x' = k x(t - 1)`` at ``k = -1``: ``d lam/dk = e^{-lam} / (1 + k e^{-lam})``.

    >>> s = DelaySystem([[0.0]], [([[-1.0]], 1.0)])
    >>> lam = rightmost_roots(s, count=1).roots[0]
    >>> g = root_sensitivity(s, lam, [DelaySystem([[0.0]], [([[1.0]], 1.0)])])
    >>> bool(abs(g[0] - np.exp(-lam) / (1 - np.exp(-lam))) < 1e-12)
    True
    """
    lam = _check_root(system, lam, residual_tol)
    derivatives = list(derivatives)
    for j, Jj in enumerate(derivatives):
        if not isinstance(Jj, DelaySystem):
            raise InvalidValueError(f"derivatives[{j}] must be a DelaySystem; got {type(Jj).__name__}")
        if Jj.n != system.n:
            raise DimensionError(f"derivatives[{j}] has n={Jj.n}; expected n={system.n} like the system")
    v, w, den = _null_pair(system, lam, simple_tol)
    eye = lam * np.eye(system.n)
    out = np.empty(len(derivatives), dtype=complex)
    with np.errstate(invalid="ignore"):
        for j, Jj in enumerate(derivatives):
            out[j] = -(w.conj() @ (Jj.char_matrix(lam) - eye) @ v) / den
    return out


def delay_sensitivity(
    system: DelaySystem, lam: complex, *, residual_tol: float = 1e-8, simple_tol: float = 1e-10
) -> np.ndarray:
    """``d lam / d tau_k`` for each delay of ``system`` (order of ``system.delays``).

    Solves ``d lam/d tau_k = -w^H (lam A_k e^{-lam tau_k}) v / (w^H Delta'(lam) v)``.

    Examples
    --------
    ``x' = b x(t - tau)``: ``d lam/d tau = -lam b e^{-lam tau} / (1 + tau b e^{-lam tau}) = -lam^2/(1 + tau lam)``.

    >>> s = DelaySystem([[0.0]], [([[-1.0]], 1.0)])
    >>> lam = rightmost_roots(s, count=1).roots[0]
    >>> bool(abs(delay_sensitivity(s, lam)[0] + lam**2 / (1 + lam)) < 1e-12)
    True
    """
    lam = _check_root(system, lam, residual_tol)
    v, w, den = _null_pair(system, lam, simple_tol)
    with np.errstate(invalid="ignore"):
        return np.array(
            [-(w.conj() @ (lam * np.exp(-lam * t) * A) @ v) / den for A, t in zip(system.matrices, system.delays)],
            dtype=complex,
        )


@dataclass(frozen=True)
class AbscissaGradient:
    """Spectral abscissa and its gradient with respect to parameters.

    Attributes
    ----------
    abscissa : float
        ``alpha = max Re lam``.
    gradient : ndarray of float
        ``Re d lam/d p`` of the first active root (upper one of a pair); the
        gradient of ``alpha`` when :attr:`smooth`, else one element of its
        (Clarke) subdifferential's generating set.
    active_roots : ndarray of complex
        Roots with ``Re lam >= alpha - active_tol (1 + |alpha|)``.
    sensitivities : ndarray of complex, shape (len(active_roots), p)
        ``d lam/d p`` of each active root.
    smooth : bool
        Exactly one real root or one conjugate pair is active and it is simple.
    roots : RootsResult
        The root computation it is based on.
    message : str
    """

    abscissa: float
    gradient: np.ndarray
    active_roots: np.ndarray
    sensitivities: np.ndarray
    smooth: bool
    roots: RootsResult
    message: str

    @property
    def success(self) -> bool:
        """Roots converged and the gradient is finite."""
        return bool(self.roots.converged and np.all(np.isfinite(self.gradient)))


def abscissa_gradient(
    system: DelaySystem,
    derivatives: Sequence[DelaySystem],
    *,
    count: int = 6,
    active_tol: float = 1e-6,
    certify: bool = False,
    **options,
) -> AbscissaGradient:
    """Spectral abscissa of ``system`` and its gradient w.r.t. the parameters ``p_j``.

    ``grad alpha = Re d lam*/d p`` with ``lam*`` the active root (see
    :func:`root_sensitivity`); ``smooth`` says whether this is a true gradient.

    Parameters
    ----------
    system : DelaySystem
    derivatives : sequence of DelaySystem
        As in :func:`root_sensitivity`.
    count : int
        Roots computed by :func:`rightmost_roots` (enough to see every active one).
    active_tol : float
        Roots within ``active_tol (1 + |alpha|)`` of ``alpha`` are active.
    certify : bool
        Passed to :func:`rightmost_roots` (default False: the fast path).
    **options
        Further keyword options of :func:`rightmost_roots`.

    Examples
    --------
    ``x' = k x(t - 1)``, ``k = -1``: one active conjugate pair, smooth.

    >>> s = DelaySystem([[0.0]], [([[-1.0]], 1.0)])
    >>> g = abscissa_gradient(s, [DelaySystem([[0.0]], [([[1.0]], 1.0)])])
    >>> g.smooth, round(g.abscissa, 6), np.round(g.gradient, 6)
    (True, -0.318132, array([-0.69737]))
    """
    if not (isinstance(active_tol, (int, float)) and math.isfinite(active_tol) and active_tol >= 0):
        raise InvalidValueError(f"active_tol must be a finite number >= 0; got {active_tol!r}")
    derivatives = list(derivatives)
    rr = rightmost_roots(system, count=count, certify=certify, **options)
    alpha = rr.abscissa
    act = rr.roots[rr.roots.real >= alpha - active_tol * (1.0 + abs(alpha))]
    sens = np.full((act.size, len(derivatives)), np.nan + 0j)
    notes = []
    for i, lam in enumerate(act):
        try:
            sens[i] = root_sensitivity(system, lam, derivatives)
        except InvalidValueError as exc:  # unconverged root: residual too large
            notes.append(str(exc))
    upper = act[act.imag >= 0]
    pair = act.size == 2 and upper.size == 1 and upper[0].imag > 0 and act[1] == upper[0].conj()
    single = act.size == 1 and act[0].imag == 0
    smooth = bool((pair or single) and np.all(np.isfinite(sens)))
    grad = sens[0].real if act.size else np.full(len(derivatives), np.nan)
    if act.size == 0:
        notes.append("no roots")
    msg = f"{act.size} active root(s), {'smooth' if smooth else 'nonsmooth'}; {rr.message}"
    if notes:
        msg += "; " + "; ".join(notes)
    return AbscissaGradient(float(alpha), np.asarray(grad, float), act, sens, smooth, rr, msg)
