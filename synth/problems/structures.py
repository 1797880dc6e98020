"""The controller structure a delay problem's ``[synthesis]`` options declare, and its parameter count.

:func:`structure_of` builds the :class:`synth.structure.Structure` from
``family`` (alias ``structure``), ``order``, ``biproper`` and ``fixed``;
:func:`start_gains_size` counts its free parameters for ``synthesis.start_gains``.
"""

from __future__ import annotations

from types import SimpleNamespace
from typing import Mapping

import numpy as np

from ..structure import Structure

__all__ = ["structure_of", "start_gains_size"]


def structure_of(opts: Mapping) -> "Structure":
    """The :class:`synth.structure.Structure` the ``[synthesis]`` options of a delay problem declare.

    ``family`` (or its alias ``structure``), ``order`` (dynamic only; the
    artificial-delay controller has ``n_c = m``), ``biproper`` and ``fixed``.

    Examples
    --------
    >>> structure_of({"family": "dynamic", "order": 2, "biproper": False, "fixed": {}}).order
    2
    """
    family = opts["family"]
    return Structure(family, order=opts.get("order", 1) if family == "dynamic" else None,
                     biproper=opts.get("biproper", True), fixed=opts.get("fixed", {}) or {})


def _sizes(n: int, m: int, p: int):
    return SimpleNamespace(n=n, m=m, p=p, B=np.zeros((n, m)), C=np.eye(p, n))


def start_gains_size(family: str, n: int, m: int, order: int = 1, biproper: bool = True,
                     objective: str = "max-known-delay", *, p: int | None = None, fixed: Mapping | None = None) -> int:
    """Entries of ``synthesis.start_gains``: the free parameters of the structure on an ``(n, m, p)`` plant.

    The structure (:class:`synth.structure.Structure`) frees every entry by
    default: ``static``: ``K`` (``m x p``); ``artificial-delay``: ``Ac``
    (``m x m``) and ``Bc`` (``m x p``); ``dynamic`` of order ``q``: ``Ac``,
    ``Bc``, ``Cc`` and (``biproper``) ``Dc``; entries of ``fixed`` (not NaN)
    are not counted.  ``p`` defaults to ``n`` (state feedback).

    Examples
    --------
    >>> start_gains_size("static", 1, 1), start_gains_size("artificial-delay", 1, 1)
    (1, 2)
    >>> start_gains_size("dynamic", 3, 2, order=2)  # Ac 4 + Bc 6 + Cc 4 + Dc 6
    20
    >>> start_gains_size("dynamic", 1, 1, fixed={"Cc": [[1.0]], "Dc": [[0.0]]})  # the thesis's (3.6): a_c, b_c
    2
    """
    opts = {"family": family, "order": order, "biproper": biproper, "fixed": fixed or {}}
    return int(sum(structure_of(opts).mask(_sizes(n, m, n if p is None else p))))
