"""Controller structure, declared explicitly: which controller, which entries are free.

A :class:`Structure` names the controller family of a synthesis and the entries
the search may move:

* ``"static"`` -- ``u = K y`` with ``K`` (m x p);
* ``"dynamic"`` of order ``n_c`` -- ``z' = Ac z + Bc y, u = Cc z + Dc y``;
  ``biproper = True`` (the default) lets ``Dc`` move, ``False`` fixes ``Dc = 0``
  (strictly proper);
* ``"artificial-delay"`` -- the thesis's eq. (3.11), ``xc' = Ac xc(t - tau_c) + Bc y``,
  ``u = Cc xc(t - tau_a)``; ``Ac`` and ``Bc`` are the parameters, ``Cc`` is fixed
  (default ``I``; ``n_c`` defaults to ``m``).

By default **every** parameter entry is free.  ``fixed`` maps a matrix name to
its fixed values, NaN marking an entry that stays free (a mask and values in
one): ``{"Cc": [[1.0]], "Dc": [[0.0]]}`` is the thesis's ``u = xc`` of eq. (3.6).

The plant only enters through its sizes ``n, m, p``; :meth:`Structure.start`
gives the default start controller, :meth:`Structure.mask` the free entries in
``controller.parameter_names`` order, :meth:`Structure.embed_static` the
decoupled dynamic start from a static gain (the loop's spectrum is the static
loop's plus ``eig(Ac)``, so a dynamic design that starts there is never worse
than the static one).

Examples
--------
>>> from synth.systems import DelayedFeedbackPlant
>>> p = DelayedFeedbackPlant([[0, 1, 0], [0, 0, 1], [1, 0, 0]], [[0, 0], [1, 0], [0, 1]], C=[[1, 0, 0]])
>>> s = Structure("dynamic", order=1)
>>> s.describe(p)
'dynamic, order 1, biproper: Ac (1x1), Bc (1x1), Cc (2x1), Dc (2x1) free (6 of 6 parameters)'
>>> Structure("dynamic", order=1, biproper=False).describe(p)
'dynamic, order 1, strictly proper: Ac (1x1), Bc (1x1), Cc (2x1) free, Dc = 0 fixed (4 of 6 parameters)'
>>> Structure("dynamic", fixed={"Cc": [[1.0], [float("nan")]]}).mask(p)
(True, True, False, True, True, True)
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from ._validate import as_matrix
from .controllers import ArtificialDelayController, DynamicController, StaticGain
from .errors import DimensionError, InvalidValueError

__all__ = ["Structure", "STRUCTURES"]

#: The controller structures (``Structure.kind``).
STRUCTURES = ("static", "dynamic", "artificial-delay")
_MATRICES = {"static": ("K",), "dynamic": ("Ac", "Bc", "Cc", "Dc"), "artificial-delay": ("Ac", "Bc", "Cc")}


def _as_fixed(value: Any) -> np.ndarray:
    """A matrix whose entries are numbers or NaN (NaN = free)."""
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError):
        raise InvalidValueError(f"fixed values must be a matrix of numbers (NaN = free); got {value!r}") from None
    if arr.ndim == 0:
        arr = arr.reshape(1, 1)
    if arr.ndim != 2:
        raise DimensionError(f"fixed values must be a matrix (list of rows); got {value!r}")
    if np.any(np.isinf(arr)):
        raise InvalidValueError(f"fixed values must be finite (NaN marks a free entry); got {value!r}")
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True)
class Structure:
    """The controller structure of a synthesis (see the module docstring).

    Parameters
    ----------
    kind : str
        ``"static"``, ``"dynamic"`` or ``"artificial-delay"``.
    order : int, optional
        Controller order ``n_c``: dynamic default 1, artificial-delay default
        ``m`` (the plant's inputs); not allowed for static.
    biproper : bool
        Dynamic only: ``Dc`` free (True, default) or fixed at 0.
    fixed : mapping of str to matrix, optional
        Fixed entries by matrix name (NaN = that entry stays free).

    Raises
    ------
    InvalidValueError
        Unknown kind, an order < 1, a fixed matrix the structure does not have.
    """

    kind: str = "static"
    order: int | None = None
    biproper: bool = True
    fixed: Any = ()

    def __post_init__(self) -> None:
        if self.kind not in STRUCTURES:
            raise InvalidValueError(f"structure must be one of {STRUCTURES}; got {self.kind!r}")
        if self.order is not None:
            if isinstance(self.order, bool) or not isinstance(self.order, (int, np.integer)) or self.order < 0:
                raise InvalidValueError(f"structure order must be a non-negative integer; got {self.order!r}")
            if self.kind == "static" and self.order != 0:
                raise InvalidValueError(f"a static structure has order 0; got order {self.order!r}")
            if self.kind != "static" and self.order < 1:
                raise InvalidValueError(f"a {self.kind} structure needs order >= 1; got {self.order!r}")
        if not isinstance(self.biproper, (bool, np.bool_)):
            raise InvalidValueError(f"structure biproper must be true or false; got {self.biproper!r}")
        items = dict(self.fixed) if isinstance(self.fixed, Mapping) else dict(tuple(self.fixed))
        allowed = _MATRICES[self.kind]
        bad = sorted(set(items) - set(allowed))
        if bad:
            raise InvalidValueError(f"structure {self.kind!r} has no matrix {bad[0]!r} to fix; "
                                    f"its matrices are {list(allowed)}")
        object.__setattr__(self, "fixed", tuple(sorted((k, _as_fixed(v)) for k, v in items.items())))
        object.__setattr__(self, "order", None if self.order is None else int(self.order))
        object.__setattr__(self, "biproper", bool(self.biproper))

    # -- sizes -----------------------------------------------------------------------------
    def controller_order(self, plant: Any) -> int:
        """``n_c`` for ``plant`` (0 for static)."""
        if self.kind == "static":
            return 0
        if self.order is not None:
            return self.order
        return plant.m if self.kind == "artificial-delay" else 1

    def shapes(self, plant: Any) -> dict[str, tuple[int, int]]:
        """The matrices of the structure and their shapes on ``plant`` (``n, m, p``)."""
        m, p, q = plant.m, getattr(plant, "p", plant.n), self.controller_order(plant)
        if self.kind == "static":
            return {"K": (m, p)}
        out = {"Ac": (q, q), "Bc": (q, p), "Cc": (m, q)}
        if self.kind == "dynamic":
            out["Dc"] = (m, p)
        return out

    def _fixed_on(self, plant: Any) -> dict[str, np.ndarray]:
        shapes, out = self.shapes(plant), {}
        for name, vals in self.fixed:
            if vals.shape != shapes[name]:
                raise DimensionError(f"fixed {name} has shape {vals.shape}; the {self.kind} structure on this plant "
                                     f"(n={plant.n}, m={plant.m}, p={getattr(plant, 'p', plant.n)}) needs "
                                     f"{shapes[name]}")
            out[name] = vals
        if self.kind == "artificial-delay" and "Cc" in out and np.any(np.isnan(out["Cc"])):
            raise InvalidValueError("the artificial-delay structure's Cc is not a parameter: give every entry")
        if self.kind == "dynamic" and not self.biproper:
            if "Dc" in out and np.any(out["Dc"][~np.isnan(out["Dc"])] != 0):
                raise InvalidValueError("a strictly proper structure (biproper = false) has Dc = 0; "
                                        "fixed Dc values must be 0")
            out["Dc"] = np.zeros(shapes["Dc"])
        return out

    # -- controllers -----------------------------------------------------------------------
    def _raw_start(self, plant: Any):
        """The default start before fixed entries: the structure of the thesis's Appendix C, any size."""
        m, p, q = plant.m, getattr(plant, "p", plant.n), self.controller_order(plant)
        C = getattr(plant, "C", np.eye(plant.n))
        G = -(plant.B.T @ C.T)  # m x p: u = -B^T C^T y (state feedback: -B^T x)
        if self.kind == "static":
            return StaticGain(G)
        k = min(q, m)
        Bc = np.zeros((q, p))
        Bc[:k] = G[:k]
        if self.kind == "dynamic":
            return DynamicController(-np.eye(q), Bc, np.eye(m, q), np.zeros((m, p)))
        return ArtificialDelayController(Ac=-np.eye(q), Bc=Bc, Cc=np.eye(m, q))

    def apply_fixed(self, controller, plant: Any):
        """``controller`` with the fixed entries set (and a fixed artificial-delay ``Cc``)."""
        fixed = self._fixed_on(plant)
        if self.kind == "artificial-delay" and "Cc" in fixed:
            controller = ArtificialDelayController(Ac=controller.Ac, Bc=controller.Bc, tau_c=controller.tau_c,
                                                   Cc=fixed["Cc"])
        p = controller.parameters.copy()
        for name, vals in fixed.items():
            if self.kind == "artificial-delay" and name == "Cc":
                continue
            idx = self._indices(controller, name)
            flat = vals.ravel()
            keep = ~np.isnan(flat)
            p[idx[keep]] = flat[keep]
        return controller.with_parameters(p)

    @staticmethod
    def _indices(controller, name: str) -> np.ndarray:
        return np.array([i for i, nm in enumerate(controller.parameter_names) if nm.startswith(name + "[")])

    def start(self, plant: Any, gains: Any = None):
        """The default start controller, fixed entries applied; ``gains`` sets the free entries.

        Raises
        ------
        InvalidValueError
            ``gains`` without one value per free parameter.

        Examples
        --------
        >>> from synth.systems import DelayedFeedbackPlant
        >>> Structure("static").start(DelayedFeedbackPlant.scalar(2.0, 1.0)).K.tolist()
        [[-1.0]]
        """
        c = self.apply_fixed(self._raw_start(plant), plant)
        if gains is None:
            return c
        mask = np.array(self.mask(plant))
        g = np.asarray(gains, dtype=float).ravel()
        if g.size != int(mask.sum()):
            names = [nm for nm, f in zip(c.parameter_names, mask) if f]
            raise InvalidValueError(f"synthesis.start_gains must have {int(mask.sum())} entries for the "
                                    f"{self.kind} structure (free parameters {names}); got {list(g)!r}")
        p = c.parameters.copy()
        p[mask] = g
        return c.with_parameters(p)

    def mask(self, plant: Any) -> tuple[bool, ...]:
        """Free entries, in ``controller.parameter_names`` order (True = free)."""
        c = self._raw_start(plant)
        free = np.ones(c.parameters.size, dtype=bool)
        for name, vals in self._fixed_on(plant).items():
            if self.kind == "artificial-delay" and name == "Cc":
                continue
            free[self._indices(c, name)] = np.isnan(vals.ravel())
        return tuple(bool(f) for f in free)

    def embed_static(self, plant: Any, K: Any, alpha: float):
        """A dynamic start decoupled from a static gain ``K``; None when the structure cannot hold it.

        ``Dc = K``, ``Bc = 0`` (the controller state is not driven), ``Ac = a I``
        with ``a = min(-1, alpha - 1)`` below the static loop's abscissa
        ``alpha``, ``Cc`` the default start's.  The loop is block triangular,
        so its spectrum is the static loop's plus ``eig(Ac)``: the start's
        abscissa is ``alpha``.  Needs a dynamic structure whose ``Dc`` and
        ``Bc`` are free (fixed entries of ``Ac``, ``Cc`` are kept).

        Examples
        --------
        >>> from synth.systems import DelayedFeedbackPlant
        >>> c = Structure("dynamic").embed_static(DelayedFeedbackPlant.scalar(2.0, 1.0), [[-3.0]], -1.0)
        >>> c.Ac.tolist(), c.Bc.tolist(), c.Dc.tolist()
        ([[-2.0]], [[0.0]], [[-3.0]])
        """
        if self.kind != "dynamic":
            return None
        mask = np.array(self.mask(plant))
        c0 = self.start(plant)
        for name in ("Bc", "Dc"):
            if not mask[self._indices(c0, name)].all():
                return None
        q = self.controller_order(plant)
        a = min(-1.0, float(alpha) - 1.0) if math.isfinite(alpha) else -1.0
        K = as_matrix("K", K, rows=plant.m, cols=getattr(plant, "p", plant.n))
        c = DynamicController(a * np.eye(q), np.zeros((q, K.shape[1])), c0.Cc, K)
        return self.apply_fixed(c, plant)

    # -- description -----------------------------------------------------------------------
    def describe(self, plant: Any) -> str:
        """One line: kind, order, which matrices are free or fixed, and the parameter count."""
        shapes, fixed = self.shapes(plant), self._fixed_on(plant)
        mask = self.mask(plant)
        head = self.kind
        if self.kind == "dynamic":
            strict = "Dc" in fixed and not np.any(np.isnan(fixed["Dc"])) and not np.any(fixed["Dc"])
            head += f", order {self.controller_order(plant)}, {'strictly proper' if strict else 'biproper'}"
        elif self.kind == "artificial-delay":
            head += f", order {self.controller_order(plant)}"
        free, partly, held = [], [], []
        for name, (r, c) in shapes.items():
            dims = f"{name} ({r}x{c})"
            if self.kind == "artificial-delay" and name == "Cc":
                held.append(f"Cc = {fixed['Cc'].tolist() if 'Cc' in fixed else 'I'} fixed")
            elif name not in fixed:
                free.append(dims)
            elif np.all(np.isnan(fixed[name])):
                free.append(dims)
            elif not np.any(np.isnan(fixed[name])):
                vals = fixed[name]
                held.append(f"{name} = 0 fixed" if not np.any(vals) else f"{name} = {vals.tolist()} fixed")
            else:
                partly.append(f"{dims} partly fixed ({int(np.sum(~np.isnan(fixed[name])))} entries)")
        parts = []
        if free:
            parts.append(", ".join(free) + " free")
        parts += partly + held
        return f"{head}: {', '.join(parts)} ({sum(mask)} of {len(mask)} parameters)"

    def to_json(self, plant: Any) -> dict:
        """JSON-ready: ``kind, order, biproper, free, fixed`` (free: parameter names; fixed: name -> value)."""
        c = self.start(plant)
        mask = self.mask(plant)
        out = {"kind": self.kind, "order": self.controller_order(plant),
               "free": [nm for nm, f in zip(c.parameter_names, mask) if f],
               "fixed": {nm: float(v) for nm, v, f in zip(c.parameter_names, c.parameters, mask) if not f},
               "text": self.describe(plant)}
        if self.kind == "dynamic":
            out["biproper"] = self.biproper
        if self.kind == "artificial-delay":
            out["Cc"] = c.Cc.tolist()
        return out
