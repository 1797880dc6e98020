"""Chapter 2: problem files, the runner contract, the report section."""

import dataclasses
import json
from pathlib import Path

import jsonschema
import pytest

from synth.design.uncertain import runner
from synth.errors import InvalidValueError, ProblemFileError
from synth.problems import load_problem, problem_from_dict

ROOT = Path(__file__).resolve().parents[1]
SCHEMA = json.loads((ROOT / "synth" / "report" / "results.schema.json").read_text())
DESIGN = jsonschema.Draft202012Validator({"$ref": "#/$defs/ch2_design", "$defs": SCHEMA["$defs"]})
COMPARISON = jsonschema.Draft202012Validator({"$ref": "#/$defs/comparison", "$defs": SCHEMA["$defs"]})


@pytest.mark.parametrize("name, n, thesis_eq", [("ex2_1", 2, "(2.25)"), ("ex2_2", 2, "(2.29)"), ("ex2_3", 3, "(2.32)")])
def test_problem_files_load(name, n, thesis_eq):
    pr = load_problem(ROOT / "problems" / f"{name}.toml")
    assert pr.kind == "uncertain" and pr.plant.n == n and pr.name == name
    assert set(pr.synthesis) == set(runner.OPTIONS)
    (entry, ctrl), = runner.thesis_controllers(pr)
    assert entry["equation"] == thesis_eq and ctrl.order == 1


def test_unknown_synthesis_key_is_rejected(tmp_path):
    text = (ROOT / "problems" / "ex2_1.toml").read_text().replace("seed = 0", "seeed = 0")
    path = tmp_path / "ex2_1.toml"
    path.write_text(text)
    with pytest.raises(ProblemFileError, match="unknown field"):
        load_problem(path)


def _quick(name, **over):
    pr = load_problem(ROOT / "problems" / f"{name}.toml")
    opts = dict(pr.synthesis, orders=[1], starts=0, starts_higher=0, p_max=100.0, ladder=[], max_rounds=3,
                static_starts=1, static_maxfev=200, rounding_samples=20)
    opts.update(over)
    return dataclasses.replace(pr, synthesis=opts)


def test_runner_contract_and_report(tmp_path):
    res = runner.run(_quick("ex2_1"))
    assert res.name == "ex2_1" and res.problem is not None
    json.dumps(res.designs, allow_nan=False)
    json.dumps(res.comparisons, allow_nan=False)
    for d in res.designs:
        DESIGN.validate(d)
        assert d["verified"] is True
    for c in res.comparisons:
        COMPARISON.validate(c)
    fams = {(d["family"], d["source"]) for d in res.designs}
    assert {("static", "synth"), ("quadratic", "synth"), ("dynamic", "thesis"), ("dynamic", "synth")} <= fams
    thesis = next(d for d in res.designs if d["source"] == "thesis")
    assert abs(thesis["r_min"] - (-1.1709)) < 1e-4 and abs(thesis["r_max"] - 1.2655) < 1e-4
    dyn = next(d for d in res.designs if d["family"] == "dynamic" and d["source"] == "synth")
    assert dyn["symmetric_bound"] >= 1.1709          # the thesis controller is one of the starts
    assert "total" in res.timings
    from synth.report.ch2 import render

    md, figs = render(res, tmp_path)
    assert "Thesis claim vs synth" in md and len(figs) == 2
    assert all((tmp_path / f).stat().st_size < 400_000 for f in figs)


def test_runner_bad_options():
    with pytest.raises(InvalidValueError, match="synthesis.orders"):
        runner.run(_quick("ex2_1", orders=[0]))
    with pytest.raises(InvalidValueError, match="synthesis.lmi_solver"):
        runner.run(_quick("ex2_1", lmi_solver="CVXOPT"))
    pr = _quick("ex2_1")
    with pytest.raises(InvalidValueError, match="problem.kind must be 'uncertain'"):
        runner.run(dataclasses.replace(pr, kind="delay"))
