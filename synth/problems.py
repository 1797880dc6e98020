"""TOML problem files: schema, loading, and errors that name the file and field.

A problem file holds one thesis example (or a user's copy of one): the
plant, the delays, the synthesis options and -- under ``[thesis]``, used only
for comparison -- the thesis's printed controllers and published figures.
See ``docs/architecture.md`` for the format.
"""

from __future__ import annotations

import importlib
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from types import MappingProxyType
from typing import Any, Mapping

from .errors import ProblemFileError
from .systems import DelayedFeedbackPlant, UncertainPlant

__all__ = ["Problem", "load_problem", "runner_for"]

_RUNNERS = {"uncertain": "synth.design.uncertain.runner", "delay": "synth.design.delay.runner"}
_TOP = {"name", "title", "kind", "plant", "synthesis", "delays", "thesis"}


def runner_for(kind: str):
    """The runner module of a problem kind (``"uncertain"`` or ``"delay"``)."""
    try:
        return importlib.import_module(_RUNNERS[kind])
    except KeyError:
        raise ProblemFileError(f"kind must be one of {sorted(_RUNNERS)}; got {kind!r}") from None


@dataclass(frozen=True)
class Problem:
    """A validated problem.

    Attributes
    ----------
    name, title, kind : str
    plant : UncertainPlant or DelayedFeedbackPlant
        For ``kind="delay"`` the plant carries ``tau_a`` and ``tau_s``.
    tau_c : float
        Artificial controller delay (``kind="delay"``; 0 otherwise).
    synthesis : Mapping
        Options validated against the runner's ``OPTIONS``, defaults filled in.
    thesis : Mapping
        The thesis's values, for comparison only.
    path : Path or None
    """

    name: str
    title: str
    kind: str
    plant: Any
    tau_c: float = 0.0
    synthesis: Mapping[str, Any] = field(default_factory=dict)
    thesis: Mapping[str, Any] = field(default_factory=dict)
    path: Path | None = None


def _where(path, key):
    return f"{path}: field {key!r}" if path else f"field {key!r}"


def _check_keys(path, table: str, data: Mapping, allowed: set, required: set = frozenset()) -> None:
    unknown = set(data) - allowed
    if unknown:
        raise ProblemFileError(
            f"{path}: unknown field(s) {sorted(unknown)} in [{table}]; expected some of {sorted(allowed)}"
        )
    missing = set(required) - set(data)
    if missing:
        raise ProblemFileError(f"{path}: missing field(s) {sorted(missing)} in [{table}]")


def _options(path, kind: str, given: Mapping) -> dict:
    spec = runner_for(kind).OPTIONS
    _check_keys(path, "synthesis", given, set(spec))
    out = {}
    for key, (typ, default, _help) in spec.items():
        val = given.get(key, default)
        if key in given:
            ok = isinstance(val, typ) and not (typ in (int, float) and isinstance(val, bool))
            if typ is float and isinstance(val, int) and not isinstance(val, bool):
                val, ok = float(val), True
            if not ok:
                tname = getattr(typ, "__name__", str(typ))
                raise ProblemFileError(
                    f"{_where(path, 'synthesis.' + key)} must be of type {tname}; got {val!r}"
                )
        out[key] = val
    return out


def problem_from_dict(data: Mapping, path: Path | None = None) -> Problem:
    """Validate a parsed problem table and build a :class:`Problem`."""
    where = path or "<problem>"
    _check_keys(where, "top level", data, _TOP, {"name", "kind", "plant"})
    kind = data["kind"]
    if kind not in _RUNNERS:
        raise ProblemFileError(f"{_where(where, 'kind')} must be one of {sorted(_RUNNERS)}; got {kind!r}")
    plant_t = data["plant"]
    if not isinstance(plant_t, Mapping):
        raise ProblemFileError(f"{_where(where, 'plant')} must be a table")
    try:
        if kind == "uncertain":
            _check_keys(where, "plant", plant_t, {"A", "B", "dA", "dB"}, {"A", "B"})
            if "delays" in data:
                raise ProblemFileError(f"{where}: [delays] is only allowed for kind = 'delay'")
            plant = UncertainPlant(**{k: plant_t[k] for k in plant_t})
            tau_c = 0.0
        else:
            if "a" in plant_t or "b" in plant_t:
                _check_keys(where, "plant", plant_t, {"a", "b"}, {"a", "b"})
                A, B = [[plant_t["a"]]], [[plant_t["b"]]]
            else:
                _check_keys(where, "plant", plant_t, {"A", "B"}, {"A", "B"})
                A, B = plant_t["A"], plant_t["B"]
            delays = data.get("delays", {})
            _check_keys(where, "delays", delays, {"tau_a", "tau_s", "tau_c"})
            plant = DelayedFeedbackPlant(A, B, delays.get("tau_a", 0.0), delays.get("tau_s", 0.0))
            from ._validate import as_delay

            tau_c = as_delay("tau_c", delays.get("tau_c", 0.0))
    except ProblemFileError:
        raise
    except ValueError as exc:
        raise ProblemFileError(f"{where}: {exc}") from None
    synthesis = _options(where, kind, data.get("synthesis", {}))
    thesis = data.get("thesis", {})
    if not isinstance(thesis, Mapping):
        raise ProblemFileError(f"{_where(where, 'thesis')} must be a table")
    return Problem(
        name=str(data["name"]),
        title=str(data.get("title", data["name"])),
        kind=kind,
        plant=plant,
        tau_c=tau_c,
        synthesis=MappingProxyType(synthesis),
        thesis=MappingProxyType(dict(thesis)),
        path=path,
    )


def load_problem(path: str | Path) -> Problem:
    """Load and validate a TOML problem file.

    Raises
    ------
    ProblemFileError
        Missing file, malformed TOML, unknown or missing field, bad value;
        the message names the file and the field.
    """
    path = Path(path)
    try:
        text = path.read_text()
    except FileNotFoundError:
        raise ProblemFileError(f"{path}: no such problem file") from None
    except OSError as exc:
        raise ProblemFileError(f"{path}: cannot read ({exc.strerror})") from None
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as exc:
        raise ProblemFileError(f"{path}: malformed TOML ({exc})") from None
    return problem_from_dict(data, path)
