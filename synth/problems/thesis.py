"""Declarations of the ``[thesis]`` table: the thesis's printed controllers and published figures.

``[thesis]`` is used only for comparison (by :mod:`synth.report`); a problem
file without it produces results and figures only.  Every key is declared
here with its type and meaning, per problem kind; an unknown key is an error
that names the file and the field, as everywhere else.

Examples
--------
>>> sorted(THESIS["uncertain"])[:3]
['algorithm21_applies', 'designs', 'dynamic_test_points']
>>> THESIS_DESIGN["delay"]["k"].help
'static gain k (u = k x(t - tau_s))'
"""

from __future__ import annotations

from typing import Any, Mapping

from ..controllers import DynamicController, StaticGain
from ..errors import ProblemFileError
from .options import DELAY_FAMILIES, Option, check_value

__all__ = ["THESIS", "THESIS_DESIGN", "THESIS_SWEEP_POINT", "UNCERTAIN_FAMILIES", "check_thesis"]

UNCERTAIN_FAMILIES = ("static", "quadratic", "dynamic")
_NONNEG = {"minimum": 0.0}


def _k(name, typ, help, **kw) -> tuple[str, Option]:
    return name, Option(name, typ, None, help, **kw)


_DESIGNS = _k("designs", list, "[[thesis.designs]]: the thesis's printed controllers (see THESIS_DESIGN)")
_REF = _k("ref", str, "where the example is in the thesis, e.g. 'Ex. 2.1' (prefix of the report's 'where' column)")

THESIS: dict[str, dict[str, Option]] = {
    "uncertain": dict([
        _REF,
        _k("equation", str, "equation number of the plant in the thesis, e.g. '(2.16)'"),
        _k("static_limit", float, "the thesis's static-feedback limit: stabilizable by u = K x only for |r| < it",
           **_NONNEG),
        _k("algorithm21_applies", bool, "the thesis says Algorithm 2.1 (the method of contradiction) applies"),
        _k("static_test_points", list, "values of r simulated in the thesis's static-gain figure; the text calls "
                                       "every one stable except the last", items=float),
        _k("dynamic_test_points", list, "values of r simulated with the printed controller; the text calls every "
                                        "one stable", items=float),
        _k("figures", list, "the thesis's figures of this example, e.g. ['Fig. 2.1']", items=str),
        _DESIGNS,
    ]),
    "delay": dict([
        _REF,
        _k("max_delay", float, "largest tolerable delay (ray parameter) stated by the thesis", **_NONNEG),
        _k("max_delay_decimals", int, "decimals printed with max_delay (0.3480: 4; TOML drops trailing zeros)",
           minimum=0),
        _k("max_delay_sup", float, "supremum of the stabilizable delays (not attained), e.g. 1/a for static",
           **_NONNEG),
        _k("tau_total", float, "total loop delay stated by the thesis", **_NONNEG),
        _k("tau_total_text", float, "total loop delay as stated in the text (when text and caption differ)",
           **_NONNEG),
        _k("tau_total_caption", float, "total loop delay as stated in a figure caption", **_NONNEG),
        _k("fig3_14_peak_tau_c", float, "tau_c at which the largest tolerable tau_a of Fig. 3.14 peaks",
           **_NONNEG),
        _k("enhancement_pct", float, "stated enhancement of the total tolerable delay over the static 1/a, in % "
                                     "('nearly 40 % enhancement'; matched to its last significant digit)", **_NONNEG),
        _k("cpp_iterations", int, "iterations of Algorithm 3.1 (continuous pole placement) stated by the text "
                                  "at the file's [delays] ('near about 64 iterations')", minimum=1),
        _k("ratio_to_static", float, "stated ratio of the total tolerable delay to the static supremum 1/a "
                                     "('almost twice')", **_NONNEG),
        _DESIGNS,
        _k("sweep_points", list, "[[thesis.sweep_points]]: values read off the thesis's sweep figures "
                                 "(see THESIS_SWEEP_POINT)"),
    ]),
}

THESIS_DESIGN: dict[str, dict[str, Option]] = {
    "uncertain": dict([
        _k("family", str, "controller family (required)", choices=UNCERTAIN_FAMILIES),
        _k("source", str, "always 'thesis'", choices=("thesis",)),
        _k("order", int, "controller order (0 for static)", minimum=0),
        _k("equation", str, "equation number of the printed controller, e.g. '(2.25)'"),
        _k("Ac", list, "controller matrix Ac (order x order), list of rows (dynamic)", items=list),
        _k("Bc", list, "controller matrix Bc (order x n), list of rows (dynamic)", items=list),
        _k("Cc", list, "controller matrix Cc (m x order), list of rows (dynamic)", items=list),
        _k("Dc", list, "feed-through / static gain Dc = K (m x n), list of rows (required)", items=list),
        _k("r_min", float, "lower end of the tolerable interval printed by the thesis", maximum=0.0),
        _k("r_max", float, "upper end of the tolerable interval printed by the thesis", **_NONNEG),
        _k("symmetric_bound", float, "min(-r_min, r_max) printed by the thesis", **_NONNEG),
    ]),
    "delay": dict([
        _k("family", str, "controller family (required)", choices=DELAY_FAMILIES),
        _k("source", str, "always 'thesis'", choices=("thesis",)),
        _k("a", float, "plant pole a of x' = a x + b u (as printed with the design)"),
        _k("b", float, "plant gain b"),
        _k("k", float, "static gain k (u = k x(t - tau_s))"),
        _k("a_c", float, "controller pole a_c (dynamic, artificial-delay)"),
        _k("b_c", float, "controller gain b_c (dynamic, artificial-delay)"),
        _k("tau_a", float, "actuator delay of the printed design", **_NONNEG),
        _k("tau_s", float, "sensor delay of the printed design", **_NONNEG),
        _k("tau_c", float, "artificial controller delay of the printed design", **_NONNEG),
        _k("delay_margin", float, "delay margin (total loop delay) stated by the thesis", **_NONNEG),
        _k("reading", str, "how the printed numbers are read (e.g. 'swapped: a_c = ..., b_c = ...')"),
    ]),
}

THESIS_SWEEP_POINT: dict[str, Option] = dict([
    _k("family", str, "controller family of the curve (required)", choices=DELAY_FAMILIES),
    _k("variable", str, "the swept quantity ('a', 'tau_a', 'tau_c')"),
    _k("value", float, "value of the swept quantity (required)"),
    _k("tau_max", float, "largest tolerable delay read off the figure or text (required)", **_NONNEG),
    _k("quantity", str, "what the text calls tau_max: 'tau' (the plotted per-delay value, default) or "
                        "'tau_total' (the text says tau_total; checked against tau_a + tau_s)",
       choices=("tau", "tau_total")),
    _k("decimals", int, "printed decimals of tau_max when they differ from its TOML digits", minimum=0),
    _k("source", str, "where the value comes from (text quote or figure)"),
    _k("same_claim_as", str, "the point states the same claim as the [thesis] key named here (one report row; "
                             "the row stands on this point when that key's own record is not certified)",
       choices=("max_delay",)),
])

_REQUIRED_DESIGN = {
    ("uncertain", "static"): ("Dc",), ("uncertain", "quadratic"): ("Dc",),
    ("uncertain", "dynamic"): ("Ac", "Bc", "Cc", "Dc"),
    ("delay", "static"): ("k",), ("delay", "dynamic"): ("a_c", "b_c"),
    ("delay", "artificial-delay"): ("a_c", "b_c"),
}


def _table(where, label: str, data: Any, spec: Mapping[str, Option], required=()) -> None:
    if not isinstance(data, Mapping):
        raise ProblemFileError(f"{where}: field {label!r} must be a table; got {data!r}")
    unknown = set(data) - set(spec)
    if unknown:
        raise ProblemFileError(f"{where}: unknown field(s) {sorted(unknown)} in [{label}]; "
                               f"expected some of {sorted(spec)}")
    missing = [k for k in required if k not in data]
    if missing:
        raise ProblemFileError(f"{where}: missing field(s) {missing} in [{label}]")
    for key, val in data.items():
        if spec[key].items is list or key in ("designs", "sweep_points"):
            continue   # matrices and nested tables are checked by their owners
        bad = check_value(spec[key], val)
        if bad:
            raise ProblemFileError(f"{where}: field '{label}.{key}' {bad}")


def _controller_dims(where, label: str, d: Mapping, n: int, m: int) -> None:
    """Build the printed chapter-2 controller and check it fits the plant."""
    try:
        if d["family"] == "dynamic":
            c = DynamicController(Ac=d["Ac"], Bc=d["Bc"], Cc=d["Cc"], Dc=d["Dc"])
            if "order" in d and d["order"] != c.order:
                raise ValueError(f"order = {d['order']} but Ac is {c.order} x {c.order}")
            dims = (c.n, c.m)
        else:
            dims = StaticGain(d["Dc"]).K.shape[::-1]
    except (ValueError, TypeError) as exc:
        raise ProblemFileError(f"{where}: {label} is not a valid controller ({exc})") from None
    if dims != (n, m):
        raise ProblemFileError(f"{where}: {label} maps {dims[0]} states to {dims[1]} inputs; "
                               f"the plant has n={n}, m={m}")


def check_thesis(where, kind: str, thesis: Any, n: int, m: int) -> dict:
    """Validate a ``[thesis]`` table of a ``kind`` problem on an ``n``-state, ``m``-input plant.

    Raises
    ------
    ProblemFileError
        Unknown key, wrong type, a design without its family's fields or of
        the wrong dimensions; the message names the file and the field.

    Examples
    --------
    >>> check_thesis("f.toml", "delay", {"max_delay": -1.0}, 1, 1)
    Traceback (most recent call last):
    ...
    synth.errors.ProblemFileError: f.toml: field 'thesis.max_delay' must be >= 0; got -1.0
    """
    _table(where, "thesis", thesis, THESIS[kind])
    for key, spec in (("designs", THESIS_DESIGN[kind]), ("sweep_points", THESIS_SWEEP_POINT)):
        entries = thesis.get(key, [])
        if not isinstance(entries, list) or not all(isinstance(e, Mapping) for e in entries):
            raise ProblemFileError(f"{where}: field 'thesis.{key}' must be an array of tables [[thesis.{key}]]")
        for i, d in enumerate(entries, start=1):
            label = f"thesis.{key}[{i}]"
            fam = d.get("family")
            if fam not in spec["family"].choices:
                raise ProblemFileError(f"{where}: {label}.family must be one of {sorted(spec['family'].choices)}; "
                                       f"got {fam!r}")
            required = _REQUIRED_DESIGN[kind, fam] if key == "designs" else ("value", "tau_max")
            _table(where, label, d, spec, required)
            if key == "designs" and kind == "uncertain":
                _controller_dims(where, label, d, n, m)
            if key == "designs" and kind == "delay" and (n, m) != (1, 1):
                raise ProblemFileError(f"{where}: {label} is a scalar design (k or a_c, b_c); "
                                       f"the plant has n={n}, m={m}")
    return {k: (list(v) if isinstance(v, list) else v) for k, v in thesis.items()}

