"""Declarations of every ``[synthesis]`` option: one typed :class:`Option` per key.

These declarations are the single source of the option schema: the loader
(:mod:`synth.problems.loader`) validates problem files against them, and
:func:`options_table` renders them (for ``synth options [KIND]``).  Nothing
here imports :mod:`synth.design`; the runners read the validated values from
``problem.synthesis`` (every key present, defaults filled in).

Objectives
----------
``objective`` says what a problem asks for; every objective is declared once in
:mod:`synth.objectives` (criterion, search, certificate, outcome met / not met /
marginal): ``"max-uncertainty"`` for ``kind = "uncertain"``; ``"stabilize"``,
``"min-abscissa"``, ``"max-known-delay"`` (default), ``"max-delay-margin"``, ``"max-uncertainty"``
and ``"max-robust-region"`` for ``kind = "delay"``; ``"min-hinf"`` for ``kind = "hinf"``
(:mod:`synth.problems._hinf_options`).  ``kind = "dde"`` has none: ``synth analyze``.

Examples
--------
>>> opt = OPTIONS["delay"]["t_start"]
>>> opt.type.__name__, opt.default, opt.minimum
('float', 0.1, 0.0)
>>> [o.name for o in options_table("uncertain")][:3]
['objective', 'orders', 'starts']
>>> check_value(OPTIONS["delay"]["ray"], [0.0, 0.0, 0.0])
'must not be all zero'
"""

from __future__ import annotations

import copy
import math
from dataclasses import dataclass
from typing import Any, Callable, Mapping

from ..errors import ProblemFileError
from ._hinf_options import HINF_METHOD_NAMES, HINF_OBJECTIVES, declare_hinf_options
from ._pq_options import declare_pq_options
from .structures import start_gains_size, structure_of

__all__ = ["Option", "OPTIONS", "KINDS", "options_table", "check_value", "cross_checks", "start_gains_size",
           "LMI_SOLVERS", "DELAY_METHODS", "DELAY_FAMILIES", "DELAY_SWEEPS", "UNCERTAIN_OBJECTIVES",
           "DELAY_OBJECTIVES", "MARGIN_SEARCHES", "validate_options", "structure_of", "HINF_OBJECTIVES",
           "HINF_METHOD_NAMES"]

#: CVXPY solvers of the chapter-2 quadratic-stability LMIs.
LMI_SOLVERS = ("CLARABEL", "SCS")
#: Back-ends of the chapter-3 design and maximal-delay search (``synth.design.delay``).
DELAY_METHODS = ("hybrid", "nelder-mead", "casadi", "bfgs", "cpp")
#: Chapter-3 controller structures.
DELAY_FAMILIES = ("static", "dynamic", "artificial-delay")
#: Chapter-3 sweeps (``""``: none).
DELAY_SWEEPS = ("", "fig3_10", "fig3_11", "fig3_11_swap", "fig3_14")
UNCERTAIN_OBJECTIVES = ("max-uncertainty",)
DELAY_OBJECTIVES = ("stabilize", "min-abscissa", "max-known-delay", "max-delay-margin", "max-uncertainty",
                    "max-robust-region")
MARGIN_DECAY = 0.01  # default decay of max-delay-margin (= synth.design.objectives.DEFAULT_DECAY)
#: Searches of the max-delay-margin objective (``synth.design.objectives``).
MARGIN_SEARCHES = ("multistart", "nelder-mead", "powell", "differential-evolution")


@dataclass(frozen=True)
class Option:
    """One ``[synthesis]`` key: its type, default, meaning and allowed values.

    Attributes
    ----------
    name : str
    type : type
        ``bool``, ``int``, ``float``, ``str`` or ``list`` (an ``int`` is
        accepted for a ``float``; a ``bool`` never counts as a number).
    default : Any
        Value used when the file does not set the key (satisfies every check).
    help : str
        One-line meaning.
    choices : tuple, optional
        Allowed values (of the value, or of each item of a list).
    items : type, optional
        Type of each list item (``int``, ``float`` or ``str``).
    minimum, maximum : float, optional
        Bounds of the value (of each item of a list).
    exclusive : bool
        Bounds are strict (``>``/``<``) rather than ``>=``/``<=``.
    length : int, optional
        Exact number of items of a list.
    min_length : int
        Least number of items of a list.
    nonzero : bool
        A list must have an item that is not zero.
    """

    name: str
    type: type
    default: Any
    help: str
    choices: tuple | None = None
    items: type | None = None
    minimum: float | None = None
    maximum: float | None = None
    exclusive: bool = False
    length: int | None = None
    min_length: int = 0
    nonzero: bool = False

    @property
    def type_name(self) -> str:
        """``"float"``, ``"list of int"``, ... (for tables and messages)."""
        base = self.type.__name__
        return f"list of {self.items.__name__}" if self.type is list and self.items else base

    @property
    def constraint(self) -> str:
        """The checks in words (``"> 0"``, ``"one of ['a', 'b']"``, ``"3 items, not all zero"``)."""
        parts = []
        if self.choices is not None:
            parts.append(f"one of {list(self.choices)}")
        if self.minimum is not None:
            parts.append(f"{'>' if self.exclusive else '>='} {self.minimum:g}")
        if self.maximum is not None:
            parts.append(f"{'<' if self.exclusive else '<='} {self.maximum:g}")
        if self.length is not None:
            parts.append(f"{self.length} items")
        elif self.min_length:
            parts.append(f"at least {self.min_length} item{'s' if self.min_length > 1 else ''}")
        if self.nonzero:
            parts.append("not all zero")
        return ", ".join(parts)


def _is_number(x: Any) -> bool:
    return isinstance(x, (int, float)) and not isinstance(x, bool)


def _scalar_problem(opt: Option, x: Any, typ: type, what: str = "") -> str | None:
    if typ is float:
        if not _is_number(x) or not math.isfinite(x):
            return f"{what}must be a finite number; got {x!r}"
    elif typ is int:
        if not isinstance(x, int) or isinstance(x, bool):
            return f"{what}must be an integer; got {x!r}"
    elif not isinstance(x, typ):
        return f"{what}must be of type {typ.__name__}; got {x!r}"
    if opt.choices is not None and x not in opt.choices:
        return f"{what}must be one of {sorted(opt.choices)}; got {x!r}"
    lo, hi = opt.minimum, opt.maximum
    if lo is not None and (x <= lo if opt.exclusive else x < lo):
        return f"{what}must be {'>' if opt.exclusive else '>='} {lo:g}; got {x!r}"
    if hi is not None and (x >= hi if opt.exclusive else x > hi):
        return f"{what}must be {'<' if opt.exclusive else '<='} {hi:g}; got {x!r}"
    return None


def check_value(opt: Option, value: Any) -> str | None:
    """What is wrong with ``value`` for ``opt`` (``None``: nothing).

    The words complete "field 'synthesis.NAME' ...".

    Examples
    --------
    >>> check_value(OPTIONS["uncertain"]["orders"], [1, 0])
    'item 2 must be >= 1; got 0'
    >>> check_value(OPTIONS["uncertain"]["starts"], True)
    'must be of type int; got True'
    """
    if opt.type is list:
        if not isinstance(value, list):
            return f"must be a list ([...]); got {value!r}"
        if opt.length is not None and len(value) != opt.length:
            return f"must have {opt.length} items; got {len(value)} ({value!r})"
        if len(value) < opt.min_length:
            return f"must have at least {opt.min_length} item(s); got {value!r}"
        if opt.items is not None:
            for i, x in enumerate(value, start=1):
                bad = _scalar_problem(opt, x, opt.items, f"item {i} ")
                if bad:
                    return bad
        if opt.nonzero and not any(x != 0 for x in value):
            return "must not be all zero"
        return None
    if opt.type is dict:
        return _fixed_problem(value)
    if opt.type in (int, float) and isinstance(value, bool):
        return f"must be of type {opt.type.__name__}; got {value!r}"
    if opt.type is float and _is_number(value):
        value = float(value)
    elif not isinstance(value, opt.type):
        return f"must be of type {opt.type.__name__}; got {value!r}"
    return _scalar_problem(opt, value, opt.type)


def _fixed_problem(value: Any) -> str | None:
    """A table ``{matrix name: list of rows}`` of numbers or ``nan`` (nan = the entry stays free)."""
    if not isinstance(value, Mapping):
        return f"must be a table of matrices, e.g. [synthesis.fixed] Cc = [[1.0]]; got {value!r}"
    for key, rows in value.items():
        if not isinstance(rows, list) or not rows or not all(isinstance(r, list) and r for r in rows):
            return f"entry {key!r} must be a matrix given as a list of rows (nan = free entry); got {rows!r}"
        if len({len(r) for r in rows}) != 1:
            return f"entry {key!r} has rows of different lengths: {rows!r}"
        for r in rows:
            for x in r:
                if not _is_number(x) or math.isinf(x):
                    return f"entry {key!r} must hold finite numbers or nan (free); got {x!r}"
    return None


def _o(name, typ, default, help, **kw) -> tuple[str, Option]:
    return name, Option(name, typ, default, help, **kw)


_POSITIVE = {"minimum": 0.0, "exclusive": True}
_UNCERTAIN = dict([
    _o("objective", str, "max-uncertainty", "what is maximized: the Lemma 2.1 tolerable interval (max-uncertainty)",
       choices=UNCERTAIN_OBJECTIVES),
    _o("orders", list, [1, 2, 3], "dynamic controller orders", items=int, minimum=1, min_length=1),
    _o("starts", int, 1, "random starts of the lowest dynamic order (thesis controllers are extra starts)",
       minimum=0),
    _o("starts_higher", int, 1, "random starts of each higher order (the lower-order best is always a start)",
       minimum=0),
    _o("seed", int, 0, "seed of every random start", minimum=0),
    _o("symmetric", bool, True, "maximize |r| < R (true) or the interval length R- + R+ (false)"),
    _o("lmi_solver", str, "CLARABEL", "CVXPY solver of the quadratic-stability LMIs: CLARABEL or SCS",
       choices=LMI_SOLVERS),
    _o("init_scale", float, 2.0, "spread of the random dynamic starts, p ~ init_scale N(0, 1)", **_POSITIVE),
    _o("p_max", float, 1000.0, "bound on every dynamic-controller entry", **_POSITIVE),
    _o("ladder", list, [10.0, 100.0], "smaller entry bounds solved first (continuation)", items=float,
       **_POSITIVE),
    _o("r_cap", float, 100.0, "largest half-width sought", **_POSITIVE),
    _o("max_rounds", int, 8, "cutting-point NLP rounds per start and bound", minimum=1),
    _o("static_starts", int, 4, "random starts of the best-static search", minimum=1),
    _o("static_maxfev", int, 500, "evaluations per local method per static start", minimum=1),
    _o("k_max", float, 1e4, "bound on static gain entries", **_POSITIVE),
    _o("sim_delta", float, 0.02, "relative distance of the simulation checks from each end",
       minimum=0.0, maximum=1.0, exclusive=True),
    _o("thesis_decimals", int, 4, "printed decimals of the thesis's controllers (rounding check)", minimum=0),
    _o("rounding_samples", int, 200, "samples of the rounding check", minimum=1),
    _o("time_budget", float, 0.0, "seconds after which further dynamic orders are skipped (0: none)",
       minimum=0.0),
    _o("polish_maxfev", int, 0, "Nelder-Mead evaluations per round of the p + r q polish of each dynamic "
       "design (single input; 0: off)", minimum=0), *declare_pq_options(_o),  # synth/problems/_pq_options.py
])

_DELAY = dict([
    _o("objective", str, "max-known-delay",
       "what is asked: stabilize (abscissa <= -decay at the file's [delays]) | min-abscissa (at the file's [delays]) "
       "| max-known-delay (largest delay along `ray` "
       "at which the structure is stabilizable) | max-delay-margin (controller stable for every delay in "
       "[0, margin])", choices=DELAY_OBJECTIVES),
    _o("family", str, "artificial-delay", "controller structure synthesized: static | dynamic | artificial-delay",
       choices=DELAY_FAMILIES),
    _o("structure", str, "", "the same as `family` (either name may be used; '' = take `family`)",
       choices=("",) + DELAY_FAMILIES),
    _o("fixed", dict, {}, "fixed controller entries by matrix: [synthesis.fixed] Cc = [[1.0]], Dc = [[0.0]] "
       "(nan = that entry stays free); {} = every entry free"),
    _o("method", str, "hybrid", "back-end of the design and maximal-delay search: " + " | ".join(DELAY_METHODS),
       choices=DELAY_METHODS),
    _o("design_at_delays", bool, True, "minimize the spectral abscissa at the file's [delays]"),
    _o("max_delay", bool, True, "search the maximal tolerable delay (notion i) along `ray`"),
    _o("ray", list, [1.0, 1.0, 1.0],
       "direction (d_a, d_s, d_c) of the search; delays with d = 0 keep their [delays] value",
       items=float, minimum=0.0, length=3, nonzero=True),
    _o("tol", float, 1e-4, "final bracket width of the maximal-delay search", **_POSITIVE),
    _o("t_start", float, 0.1, "first ray parameter tried by the maximal-delay search", **_POSITIVE),
    _o("t_upper", float, 3.0, "largest ray parameter searched", **_POSITIVE),
    _o("robust_decay", float, 0.0, "if > 0: repeat the maximal-delay search requiring abscissa < -robust_decay",
       minimum=0.0),
    _o("order", int, 1, "order of the dynamic controller (artificial-delay: the number of inputs m)", minimum=1),
    _o("biproper", bool, True, "dynamic family: Dc is free (biproper, default) or fixed at 0 (false: strictly proper)"),
    _o("start_gains", list, [],
       "starting free parameters (order of controller.parameter_names); [] = the structure's default "
       "(scalar: K = [-1, -1] as in thesis Appendix C)", items=float),
    _o("compare_methods", list, [],
       "back-ends compared at the file's [delays], e.g. ['nelder-mead', 'casadi', 'bfgs', 'cpp']",
       items=str, choices=DELAY_METHODS),
    _o("sweep", str, "", "sweep of this example: fig3_10 | fig3_11 | fig3_11_swap | fig3_14 | '' (none)", choices=DELAY_SWEEPS),
    _o("sweep_values", list, [], "swept values: a (fig3_10), tau_a (fig3_11), tau_s (fig3_11_swap) or tau_c (fig3_14)", items=float),
    _o("sweep_tol", float, 1e-3, "bracket width of each sweep point", **_POSITIVE),
    _o("sweep_tau_s", float, 0.25, "fixed tau_s of fig3_14", minimum=0.0),
    _o("lmi_baseline", bool, False, "Lyapunov-Krasovskii LMI baseline (lmi_max_delay), scalar x' = a x + b u(t - h)"),
    _o("s_max", float, 4.0, "largest delay-scale factor examined by the delay margins", **_POSITIVE),
    _o("simulate", bool, True, "simulate the main design (figure data in artifacts['simulation'])"),
    _o("decay", float, 0.0, "stabilize: met iff the certified abscissa <= -decay; max-delay-margin (default "
       f"{MARGIN_DECAY}): abscissa <= -decay for every loop delay in [0, (1 - margin_frac) margin]", minimum=0.0),
    _o("margin_frac", float, 0.1, "max-delay-margin: the decay is not required on the last margin_frac of "
       "[0, margin]", minimum=0.0, maximum=1.0, exclusive=True),
    _o("max_gain", float, 20.0, "bound on |every controller parameter|: given, of every objective's search (else max-delay-margin's)", **_POSITIVE),
    _o("margin_search", str, "multistart", "max-delay-margin: search of the margin objective: "
       + " | ".join(MARGIN_SEARCHES), choices=MARGIN_SEARCHES),
    _o("max_evals", int, 400, "max-delay-margin: merit evaluations per local search", minimum=1),
    _o("restarts", int, 1, "max-delay-margin: random restarts of the search", minimum=0),
    _o("seed", int, 0, "seed of every random restart", minimum=0),
    _o("tau_bar", float, 0.1, "max-robust-region: every total loop delay in [0, tau_bar] is required", minimum=0.0),
    _o("robust_R_max", float, 2.0, "max-robust-region: upper end of the bisection on R", **_POSITIVE),
])

_DDE = dict([
    _o("s_max", float, 4.0, "end of the ray: the delays tau_k are scaled by s in [0, s_max]", **_POSITIVE),
    _o("count", int, 6, "rightmost roots printed (and counted by the abscissa certificate)", minimum=1),
])

_HINF = declare_hinf_options(_o)  # kind = "hinf": synth/problems/_hinf_options.py

#: ``OPTIONS[kind][name] -> Option``, ``kind`` in ``"uncertain"``, ``"delay"``, ``"dde"`` (analysis only), ``"hinf"``.
OPTIONS: dict[str, dict[str, Option]] = {"uncertain": _UNCERTAIN, "delay": _DELAY, "dde": _DDE, "hinf": _HINF}
KINDS = tuple(OPTIONS)


def options_table(kind: str) -> list[Option]:
    """The declared options of a problem kind, in declaration order.

    Raises
    ------
    ProblemFileError
        Unknown kind.

    Examples
    --------
    >>> for o in options_table("delay")[:2]:
    ...     print(o.name, o.type_name, repr(o.default), o.constraint)
    objective str 'max-known-delay' one of ['stabilize', 'min-abscissa', 'max-known-delay', 'max-delay-margin', 'max-uncertainty', 'max-robust-region']
    family str 'artificial-delay' one of ['static', 'dynamic', 'artificial-delay']
    """
    if kind not in OPTIONS:
        raise ProblemFileError(f"kind must be one of {sorted(OPTIONS)}; got {kind!r}")
    return list(OPTIONS[kind].values())


def _delay_relations(opts: dict, n: int, m: int, given=frozenset(), p: int | None = None) -> list[tuple[str, str]]:
    out = []
    p = n if p is None else p
    try:
        size = start_gains_size(opts["family"], n, m, opts.get("order", 1), opts.get("biproper", True),
                                opts.get("objective", "max-known-delay"), p=p, fixed=opts.get("fixed"))
    except ValueError as exc:
        return [("fixed", f"does not fit the {opts['family']} structure: {exc}")]
    # [] means the structure's default start; a given list must match the free parameters
    if opts["start_gains"] and len(opts["start_gains"]) != size:
        out.append(("start_gains", f"must have {size} entr{'y' if size == 1 else 'ies'} for family "
                                   f"{opts['family']!r} on a plant with n={n}, m={m}{'' if p == n else f', p={p}'} "
                                   f"(one per free parameter); got {opts['start_gains']!r}"))
    if opts["t_start"] > opts["t_upper"]:
        out.append(("t_start", f"must not exceed synthesis.t_upper = {opts['t_upper']!r}; got {opts['t_start']!r}"))
    if opts["sweep"] and not opts["sweep_values"]:
        out.append(("sweep_values", f"must list the swept values when synthesis.sweep = {opts['sweep']!r}"))
    if opts["sweep"] in ("fig3_11", "fig3_11_swap", "fig3_14") and any(v < 0 for v in opts["sweep_values"]):
        out.append(("sweep_values", f"are delays for sweep {opts['sweep']!r} and must be >= 0; "
                                    f"got {opts['sweep_values']!r}"))
    if opts.get("objective") == "max-delay-margin" and opts["family"] == "artificial-delay":
        out.append(("family", "the max-delay-margin objective takes family 'static' or 'dynamic'"))
    if opts["sweep"] and (n, m) != (1, 1):
        out.append(("sweep", f"the thesis sweeps need a scalar plant (a, b); got n={n}, m={m}"))
    return out


def _uncertain_relations(opts: dict, n: int, m: int, given=frozenset()) -> list[tuple[str, str]]:
    return []   # every chapter-2 option is checked on its own (ladder entries >= p_max are skipped by design)


_RELATIONS: dict[str, Callable[..., list[tuple[str, str]]]] = {
    "uncertain": _uncertain_relations, "delay": _delay_relations, "dde": _uncertain_relations, "hinf": _uncertain_relations,
}
#: options the relations of each kind read (skipped when a kind's declarations lack them)
_RELATION_KEYS = {"uncertain": set(), "dde": set(), "hinf": set(), "delay": {"family", "order", "biproper", "start_gains", "t_start", "t_upper", "sweep",
                                                      "sweep_values"}}


def cross_checks(kind: str, opts: dict, n: int, m: int, given=frozenset(), p: int | None = None) -> list[tuple[str, str]]:
    """Checks that involve several options or the plant: ``[(option, problem), ...]``.

    ``given`` names the options the file set itself (a default is only
    checked where it is meant to fit every plant).

    Examples
    --------
    >>> opts = {k: o.default for k, o in OPTIONS["delay"].items()}
    >>> cross_checks("delay", {**opts, "family": "static", "start_gains": [-1.0, -1.0]}, 1, 1)[0][0]
    'start_gains'
    """
    if not _RELATION_KEYS[kind] <= set(opts):
        return []
    if kind == "delay":
        return _delay_relations(opts, n, m, frozenset(given), p)
    return _RELATIONS[kind](opts, n, m, frozenset(given))


def validate_options(where, kind: str, given: Mapping, n: int, m: int, table: str = "synthesis",
                     p: int | None = None) -> dict:
    """Check ``given`` against :data:`OPTIONS` ``[kind]`` for an ``n``-state, ``m``-input plant.

    Every value check a runner needs happens here -- types, choices, bounds,
    list lengths and the relations of :func:`cross_checks` (``start_gains``
    against the controller's parameter count, ...) -- so the error names the
    file and the field.

    Returns
    -------
    dict
        Every declared key, defaults filled in; ints given for floats become floats.

    Raises
    ------
    ProblemFileError
        ``"{where}: field 'synthesis.KEY' ..."`` or an unknown key.

    Examples
    --------
    >>> validate_options("f.toml", "delay", {"t_start": -0.1}, 1, 1)
    Traceback (most recent call last):
    ...
    synth.errors.ProblemFileError: f.toml: field 'synthesis.t_start' must be > 0; got -0.1
    >>> validate_options("f.toml", "delay", {"ray": [0, 0, 0]}, 1, 1)
    Traceback (most recent call last):
    ...
    synth.errors.ProblemFileError: f.toml: field 'synthesis.ray' must not be all zero
    """
    if kind not in OPTIONS:
        raise ProblemFileError(f"{where}: field 'kind' must be one of {sorted(OPTIONS)}; got {kind!r}")
    spec = OPTIONS[kind]
    if not isinstance(given, Mapping):
        raise ProblemFileError(f"{where}: field {table!r} must be a table ([{table}]); got {given!r}")
    unknown = set(given) - set(spec)
    if unknown:
        raise ProblemFileError(f"{where}: unknown field(s) {sorted(unknown)} in [{table}]; "
                               f"expected some of {sorted(spec)} (see `synth options {kind}`)")
    out = {}
    for key, opt in spec.items():
        if key not in given:
            out[key] = copy.deepcopy(opt.default)
            continue
        bad = check_value(opt, given[key])
        if bad:
            raise ProblemFileError(f"{where}: field '{table}.{key}' {bad}")
        val = given[key]
        if opt.type is float:
            val = float(val)
        elif opt.type is list and opt.items is float:
            val = [float(x) for x in val]
        out[key] = copy.deepcopy(val)
    if kind == "delay" and out.get("objective") == "max-delay-margin" and "decay" not in given:  # its default
        out["decay"] = MARGIN_DECAY
    if out.get("structure"):  # the alias of family
        if "family" in given and given["family"] != out["structure"]:
            raise ProblemFileError(f"{where}: field '{table}.structure' is {out['structure']!r} but "
                                   f"'{table}.family' is {given['family']!r}; give one of them")
        out["family"] = out["structure"]
    if "structure" in out:
        out["structure"] = ""  # resolved into family (so with_options may override family alone)
    for key, bad in cross_checks(kind, out, n, m, given=set(given), p=p):
        raise ProblemFileError(f"{where}: field '{table}.{key}' {bad}")
    return out
