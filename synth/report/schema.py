"""The JSON Schema of results.json, generated from the record declarations.

The design-record part comes from :data:`synth.records.CONTROLLER_KEYS` and
:data:`synth.records.VALUE_KEYS` with the JSON type of each key declared
once in :data:`KEY_TYPES` (a key without a type is an error, so a new record
key cannot slip past the schema).  ``results.schema.json`` beside this
module is this function's output; ``python -m synth.report.schema`` rewrites
it and ``tests/test_report_schema.py`` checks that it is current.

Examples
--------
>>> s = build_schema()
>>> sorted(s["$defs"]["design"]["properties"])[:4]
['A', 'Ac', 'B', 'Bc']
>>> s["$defs"]["design"]["properties"]["verified"]
{'type': 'boolean', 'description': 'derived: certificate.status == "certified"'}
"""

from __future__ import annotations

import json
from pathlib import Path

from ..records import CONTROLLER_KEYS, VALUE_KEYS
from .compare import STATUSES

__all__ = ["KEY_TYPES", "build_schema", "SCHEMA_PATH", "write_schema"]

SCHEMA_PATH = Path(__file__).with_name("results.schema.json")

_NUM = {"type": ["number", "null"]}
_MAT = {"$ref": "#/$defs/matrix"}
_NUM_OR_MAT = {"anyOf": [{"type": "number"}, {"$ref": "#/$defs/matrix"}]}
_DELAY = {"type": "number", "minimum": 0}

#: JSON type of every record key (controller keys, then measured values; values may be infinite)
KEY_TYPES = {
    "order": {"type": "integer", "minimum": 0},
    **{k: _MAT for k in ("Ac", "Bc", "Cc", "Dc", "A", "B")},
    **{k: _NUM_OR_MAT for k in ("k", "a_c", "b_c", "a", "b")},
    **{k: _DELAY for k in ("tau_a", "tau_s", "tau_c")},
    **{k: _NUM for k in ("r_min", "r_max", "symmetric_bound", "spectral_abscissa", "delay_margin",
                         "delay_margin_scaled", "tau_total", "tau_max", "quadratic_R", "hinf_norm",
                         "hinf_norm_start", "robust_R", "tau_bar")},
    "rhp_roots": {"type": ["integer", "null"], "minimum": 0,
                  "description": "count of characteristic roots with Re >= 0 (null: not resolved)"},
}

_INF_FLAG = {"enum": [-1, 1], "description": "the value is infinite (the key itself is null)"}

_CERT = {
    "type": "object", "required": ["kind", "status", "value", "message", "figures"],
    "properties": {"kind": {"type": "string"}, "status": {"enum": ["certified", "inaccurate", "failed"]},
                   "value": _NUM, "value_infinite": {"enum": [-1, 0, 1]}, "message": {"type": "string"},
                   "figures": {"type": "object"}},
    "additionalProperties": False,
}


def _design() -> dict:
    keys = sorted(CONTROLLER_KEYS | VALUE_KEYS)
    missing = [k for k in keys if k not in KEY_TYPES]
    if missing:
        raise KeyError(f"synth.report.schema.KEY_TYPES has no JSON type for record key(s) {missing}")
    props = {k: KEY_TYPES[k] for k in keys}
    props.update({f"{k}_infinite": _INF_FLAG for k in sorted(VALUE_KEYS)})
    props.update({
        "family": {"type": "string", "minLength": 1}, "source": {"enum": ["thesis", "synth"]},
        "verified": {"type": "boolean", "description": 'derived: certificate.status == "certified"'},
        "certificate": {"anyOf": [{"$ref": "#/$defs/certificate"}, {"type": "null"}]},
        "role": {"type": "string"},
        "certified_digits": {
            "type": "object", "description": "synth.report.digits: per rounded value key, the decimal quantum it "
            "is stored at, its rounding direction (down: a lower bound, up: an upper bound) and the basis "
            "(certificate bracket | printed digits | marginal | LMI bisection); 'design' notes a design whose "
            "digits are not reproducible",
            "additionalProperties": {"anyOf": [{"type": "string"}, {
                "type": "object", "required": ["quantum", "direction", "basis"],
                "properties": {"quantum": {"type": "number", "exclusiveMinimum": 0},
                               "direction": {"enum": ["down", "up"]}, "basis": {"type": "string"}},
                "additionalProperties": False}]}},
    })
    return {"description": "One DesignRecord.to_json(): controller keys, measured values (infinite -> null plus "
                           "<key>_infinite), verified (derived) and the certificate; other keys are record info.",
            "type": "object", "required": ["family", "source", "verified", "certificate"], "properties": props,
            "additionalProperties": True}


def build_schema() -> dict:
    """The complete results.json schema (draft 2020-12)."""
    comparison = {
        "type": "object", "required": ["ref", "item", "thesis", "synth", "status", "evidence", "marginal"],
        "properties": {"ref": {"type": "string"}, "item": {"type": "string"}, "thesis": {"type": "string"},
                       "synth": {"type": "string"}, "status": {"enum": list(STATUSES)},
                       "evidence": {"type": "string"}, "marginal": {"type": "boolean"},
                       "thesis_value": _NUM, "synth_value": _NUM, "thesis_value_infinite": _INF_FLAG,
                       "synth_value_infinite": _INF_FLAG,
                       "erratum": {"type": "string", "description": "the thesis error in one line; rows sharing "
                                                                     "it are one erratum"}},
        "additionalProperties": False,
    }
    example = {
        "type": "object", "required": ["title", "kind", "designs", "sweeps", "facts", "comparisons"],
        "properties": {
            "title": {"type": "string"}, "kind": {"enum": ["uncertain", "delay", "dde", "hinf", None]},
            "designs": {"type": "array", "items": {"$ref": "#/$defs/design"}},
            "sweeps": {"type": "object", "additionalProperties": {"type": "array", "items": {"$ref": "#/$defs/design"}}},
            "facts": {"type": "object", "description": "named analysis results that are not designs"},
            "comparisons": {"type": "array", "items": {"$ref": "#/$defs/comparison"},
                            "description": "rows of synth.report.compare (empty without a [thesis] table)"},
        },
        "additionalProperties": False,
    }
    return {
        "$schema": "https://json-schema.org/draft/2020-12/schema",
        "$id": "https://example.invalid/synth/results.schema.json",
        "title": "synth results.json",
        "description": "Certified results of `synth reproduce`, one entry per problem file; results only (timings "
                       "and machine data are in timings.json). GENERATED by synth.report.schema: do not edit.",
        "type": "object", "required": ["version", "command", "git_commit", "examples"],
        "properties": {
            "version": {"type": "string"}, "command": {"type": "string"},
            "git_commit": {"type": ["string", "null"],
                           "description": "last commit that changed the inputs (synth/, problems/, pyproject.toml); "
                                          "'+dirty' when they had uncommitted changes"},
            "examples": {"type": "object", "additionalProperties": {"$ref": "#/$defs/example"}},
            "crashed": {"type": "object", "additionalProperties": {"type": "string"}},
        },
        "additionalProperties": False,
        "$defs": {"matrix": {"type": "array", "items": {"type": "array", "items": {"type": "number"}}},
                  "certificate": _CERT, "design": _design(), "comparison": comparison, "example": example},
    }


def write_schema(path: Path = SCHEMA_PATH) -> Path:
    """Write :func:`build_schema` to ``path``."""
    path.write_text(json.dumps(build_schema(), indent=1, ensure_ascii=False) + "\n")
    return path


if __name__ == "__main__":  # pragma: no cover
    print(write_schema())
