"""Problem files: schema checks that name the file and the field."""

from __future__ import annotations

import numpy as np
import pytest
from numpy.testing import assert_allclose

import synth
from synth.errors import ProblemFileError
from synth.problems import load_problem, load_problems, problem_from_dict, with_options



def _uncertain(**over):
    d = {"name": "x", "kind": "uncertain",
         "plant": {"A": [[1.0, -1.0], [1.0, 2.0]], "B": [[-1.0], [-2.0]], "dB": [[1.0], [0.0]]}}
    d.update(over)
    return d


def test_load_valid_uncertain(fake_runner, write_problem):
    p = load_problem(write_problem("ex_ok"))
    assert (p.name, p.kind, p.title) == ("ex_ok", "uncertain", "Fake uncertain example")
    assert_allclose(p.plant.dB, [[1.0], [0.0]], rtol=0, atol=0)
    assert dict(p.synthesis) == {"method": "fake", "starts": 2, "tol": 1e-8}  # defaults filled in
    assert p.thesis["r_max"] == 1.0


def test_load_valid_delay(fake_runner, write_problem):
    p = load_problem(write_problem("ex_d", kind="delay"))
    assert isinstance(p.plant, synth.DelayedFeedbackPlant)
    assert_allclose([p.plant.tau_a, p.plant.tau_s, p.tau_c], [0.2, 0.2, 0.0], rtol=0, atol=0)


def test_synthesis_int_promoted_to_float(fake_runner):
    p = problem_from_dict(_uncertain(synthesis={"tol": 1}))
    assert p.synthesis["tol"] == 1.0 and isinstance(p.synthesis["tol"], float)


UNCERTAIN_TOML = """\
name = "{name}"
title = "Fake uncertain example"
kind = "uncertain"

[plant]
A = [[1.0, -1.0], [1.0, 2.0]]
B = [[-1.0], [-2.0]]
dB = [[1.0], [0.0]]

[synthesis]
method = "fake"

[thesis]
r_max = 1.0
"""


def test_local_text_matches_fixture(texts):
    assert texts.uncertain == UNCERTAIN_TOML


_BAD_FILES = [
    ("name = \n", r"bad\.toml: malformed TOML"),
    (UNCERTAIN_TOML.replace("dB =", "dBB ="), r"unknown field\(s\) \['dBB'\] in \[plant\]"),
    (UNCERTAIN_TOML.replace("title =", "titel ="), r"unknown field\(s\) \['titel'\] in \[top level\]"),
    (UNCERTAIN_TOML.replace('method = "fake"', 'methd = "fake"'), r"unknown field\(s\) \['methd'\] in \[synthesis\]"),
    (UNCERTAIN_TOML.replace('method = "fake"', "method = 3"), r"field 'synthesis\.method' must be of type str"),
    (UNCERTAIN_TOML.replace('method = "fake"', 'method = "nope"'), r"synthesis\.method' must be one of"),
    (UNCERTAIN_TOML.replace("[[1.0, -1.0], [1.0, 2.0]]", "[[1.0, -1.0], [1.0, 2.0, 3.0]]"),
     r"plant\.A row 2 has 3 entries; expected 2"),
    (UNCERTAIN_TOML.replace("[[1.0, -1.0], [1.0, 2.0]]", "[[1.0, -1.0], [1.0, \"x\"]]"),
     r"plant\.A\[2,2\] must be a number"),
    (UNCERTAIN_TOML.replace("[[-1.0], [-2.0]]", "[[-1.0], [-2.0], [0.0]]"),
     r"matrix plant\.B has the wrong number of rows; expected 2 instead of 3"),
    (UNCERTAIN_TOML.replace("[[-1.0], [-2.0]]", "[-1.0, -2.0]"), r"plant\.B' must be a matrix given as a list of rows"),
    (UNCERTAIN_TOML.replace('name = "{name}"', 'name = "other"'), r"field 'name' must equal the file name stem 'bad'"),
    (UNCERTAIN_TOML.replace('kind = "uncertain"', 'kind = "chapter2"'), r"field 'kind' must be one of"),
    (UNCERTAIN_TOML.replace('title = "Fake uncertain example"', "title = 3"), r"field 'title' must be a string"),
    ('thesis = "x"\n' + UNCERTAIN_TOML.replace("[thesis]\nr_max = 1.0", ""), r"field 'thesis' must be a table"),
    (UNCERTAIN_TOML.replace("dB = [[1.0], [0.0]]", ""), r"needs a non-zero dA or dB"),
    (UNCERTAIN_TOML + "\n[delays]\ntau_a = 1.0\n", r"\[delays\] is only allowed for kind = 'delay'"),
    (UNCERTAIN_TOML + "\n[[thesis.designs]]\nfamily = \"pid\"\n", r"thesis\.designs\[1\]\.family must be one of"),
]


@pytest.mark.parametrize("text, match", _BAD_FILES, ids=[f"bad{i}" for i in range(len(_BAD_FILES))])
def test_rejected_files_name_file_and_field(fake_runner, write_problem, text, match):
    path = write_problem("bad", text=text.replace("{name}", "bad"))
    with pytest.raises(ProblemFileError, match=match) as info:
        load_problem(path)
    assert str(path) in str(info.value)


@pytest.mark.parametrize(
    "delays, match",
    [
        ({"tau_a": -0.1}, r"field 'delays\.tau_a' must be a finite non-negative number; got -0\.1"),
        ({"tau_s": "0.1"}, r"field 'delays\.tau_s' must be a finite non-negative number"),
        ({"tau_c": float("inf")}, r"field 'delays\.tau_c' must be a finite non-negative number"),
        ({"tau_x": 0.1}, r"unknown field\(s\) \['tau_x'\] in \[delays\]"),
    ],
)
def test_rejected_delays(fake_runner, delays, match):
    with pytest.raises(ProblemFileError, match=match):
        problem_from_dict({"name": "d", "kind": "delay", "plant": {"a": 2.0, "b": 1.0}, "delays": delays})


@pytest.mark.parametrize(
    "plant, match",
    [
        ({"a": 2.0}, r"missing field\(s\) \['b'\] in \[plant\]"),
        ({"a": True, "b": 1.0}, r"field 'plant\.a' must be a finite number; got True"),
        ({"a": 2.0, "b": 1.0, "A": [[1.0]]}, r"unknown field\(s\) \['A'\]"),
        ({"A": [[1.0, 0.0]], "B": [[1.0]]}, r"matrix plant\.A must be square"),
    ],
)
def test_rejected_delay_plants(fake_runner, plant, match):
    with pytest.raises(ProblemFileError, match=match):
        problem_from_dict({"name": "d", "kind": "delay", "plant": plant})


def test_rejected_top_level_types(fake_runner):
    with pytest.raises(ProblemFileError, match=r"field 'name' must be a string; got 3"):
        problem_from_dict(_uncertain(name=3))
    with pytest.raises(ProblemFileError, match=r"field 'plant' must be a table"):
        problem_from_dict(_uncertain(plant=[1, 2]))
    with pytest.raises(ProblemFileError, match=r"field 'synthesis' must be a table"):
        problem_from_dict(_uncertain(synthesis="fast"))
    with pytest.raises(ProblemFileError, match=r"missing field\(s\) \['kind'\] in \[top level\]"):
        problem_from_dict({"name": "x", "plant": {}})
    with pytest.raises(ProblemFileError, match=r"a problem must be a table"):
        problem_from_dict([1])


def test_missing_file_and_directory(tmp_path):
    with pytest.raises(ProblemFileError, match=r"no such problem file"):
        load_problem(tmp_path / "nope.toml")
    with pytest.raises(ProblemFileError, match=r"is a directory"):
        load_problem(tmp_path)
    with pytest.raises(ProblemFileError, match=r"no such problems directory"):
        load_problems(tmp_path / "nodir")
    with pytest.raises(ProblemFileError, match=r"no \*\.toml problem files"):
        load_problems(tmp_path)


def test_load_problems_sorted_and_only(fake_runner, write_problem):
    write_problem("b_ex")
    path = write_problem("a_ex", kind="delay")
    assert [p.name for p in load_problems(path.parent)] == ["a_ex", "b_ex"]
    assert [p.name for p in load_problems(path.parent, only=["b_ex"])] == ["b_ex"]
    with pytest.raises(ProblemFileError, match=r"--only: no problem file for \['c_ex'\]"):
        load_problems(path.parent, only=["c_ex"])


def test_with_options(fake_runner):
    p = problem_from_dict(_uncertain())
    q = with_options(p, method="fail")
    assert q.synthesis["method"] == "fail" and p.synthesis["method"] == "fake"
    with pytest.raises(ProblemFileError, match=r"synthesis\.method' must be one of"):
        with_options(p, method="simplex")


def test_with_options_undeclared(fake_runner_no_method):
    p2 = problem_from_dict(_uncertain())
    with pytest.raises(ProblemFileError, match=r"option 'method' is not declared by the 'uncertain' runner"):
        with_options(p2, method="fake")


def test_problem_is_frozen(fake_runner):
    p = problem_from_dict(_uncertain())
    with pytest.raises(AttributeError):
        p.name = "y"
    with pytest.raises(TypeError):
        p.synthesis["method"] = "y"
    assert np.all(p.plant.A == [[1.0, -1.0], [1.0, 2.0]])


def test_choices_in_options_tuple(monkeypatch):
    import types

    import synth.problems

    runner = types.SimpleNamespace(OPTIONS={"method": (str, "a", "help", ("a", "b"))})
    monkeypatch.setattr(synth.problems, "runner_for", lambda kind: runner)
    assert problem_from_dict(_uncertain(synthesis={"method": "b"})).synthesis["method"] == "b"
    with pytest.raises(ProblemFileError, match=r"field 'synthesis\.method' must be one of \['a', 'b'\]; got 'c'"):
        problem_from_dict(_uncertain(synthesis={"method": "c"}))


def test_runner_for_unknown_and_missing(monkeypatch):
    import synth.problems
    from synth.problems import RunnerUnavailableError, runner_for

    with pytest.raises(ProblemFileError, match=r"kind must be one of \['delay', 'uncertain'\]; got 'ch4'"):
        runner_for("ch4")
    monkeypatch.setitem(synth.problems._RUNNERS, "uncertain", "synth.design.no_such_runner")
    with pytest.raises(RunnerUnavailableError, match=r"no runner for kind 'uncertain': module synth\.design\.no_such_runner"):
        runner_for("uncertain")
