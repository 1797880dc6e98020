"""``synth reproduce --only robust``: the robust section (synth.report.robust) run alone or beside examples.

The section itself is replaced by a stub that records its calls (the real one costs ~10 s of CPU and
is tested in tests/test_report_robust.py); what is tested is which runs call it.
"""

from __future__ import annotations

import pytest

from synth import cli
from synth.report import robust as robust_mod
from synth.report.results import read_results


def run(argv, capsys):
    code = cli.main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return code, out, err


@pytest.fixture
def section_calls(monkeypatch):
    calls = []

    def fake(report_dir, problems_dir="problems"):
        calls.append((str(report_dir), str(problems_dir)))
        path = robust_mod.Path(report_dir) / "sections" / "robust.md"
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text("## Robust to uncertainty and delay at once\n")
        return {"path": str(path), "verdicts": ["fake verdict"]}

    monkeypatch.setattr(robust_mod, "write_robust_section", fake)
    return calls


def test_only_robust_runs_the_section_alone(fake_runner, fake_renderers, write_problem, tmp_path, capsys,
                                            section_calls):
    pdir = write_problem("ex_a").parent
    (pdir / "robust").mkdir()
    out = tmp_path / "reports"
    code, _, err = run(["reproduce", "--problems", pdir, "--out", out, "--workers", "1"], capsys)
    assert code == 0, err
    assert len(section_calls) == 1  # a full run computes the section
    doc = read_results(out / "results.json")
    code, _, err = run(["reproduce", "--problems", pdir, "--out", out, "--workers", "1", "--only", "robust"], capsys)
    assert code == 0, err
    assert len(section_calls) == 2 and "robust section:" in err and "fake verdict" in err
    assert "ex_a:" not in err  # no example ran ...
    doc2 = read_results(out / "results.json")
    assert doc2["examples"] == doc["examples"]  # ... and the others' results are kept
    assert "[robust](sections/robust.md)" in (out / "README.md").read_text()
    # --only with an example: the example runs; the section only when named
    code, _, err = run(["reproduce", "--problems", pdir, "--out", out, "--workers", "1", "--only", "ex_a"], capsys)
    assert code == 0, err
    assert len(section_calls) == 2 and "ex_a: ok" in err
    code, _, err = run(["reproduce", "--problems", pdir, "--out", out, "--workers", "1", "--only", "ex_a", "robust"],
                       capsys)
    assert code == 0, err
    assert len(section_calls) == 3 and "ex_a: ok" in err


def test_only_robust_without_the_directory_is_an_error(fake_runner, fake_renderers, write_problem, tmp_path, capsys,
                                                      section_calls):
    pdir = write_problem("ex_a").parent
    code, _, err = run(["reproduce", "--problems", pdir, "--out", tmp_path / "r", "--only", "robust"], capsys)
    assert code == 1 and "--only robust: no directory" in err and not section_calls
    # a full run of a directory without robust files skips the section silently (as before)
    code, _, err = run(["reproduce", "--problems", pdir, "--out", tmp_path / "r", "--workers", "1"], capsys)
    assert code == 0, err
    assert not section_calls


def test_a_problem_file_named_robust_wins(fake_runner, fake_renderers, write_problem, tmp_path, capsys, section_calls):
    pdir = write_problem("robust").parent
    (pdir / "robust").mkdir()
    code, _, err = run(["reproduce", "--problems", pdir, "--out", tmp_path / "r", "--workers", "1",
                        "--only", "robust"], capsys)
    assert code == 0, err
    assert "robust: ok" in err and not section_calls


def _fake_in_worker(report_dir, problems_dir="problems"):
    """A section stub that says which process ran it."""
    import os

    path = robust_mod.Path(report_dir) / "sections" / "robust.md"
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(f"## Robust to uncertainty and delay at once\n\npid {os.getpid()}\n")
    return {"path": str(path), "verdicts": [f"fake verdict from {os.getpid()}"], "tradeoffs": []}


def test_a_parallel_run_computes_the_section_in_its_pool(fake_runner, fake_renderers, write_problem, tmp_path, capsys,
                                                         monkeypatch):
    """--workers 2: the section is a pool job (beside the examples' jobs, so its wall time overlaps theirs);
    its wall and CPU seconds go to timings.json["sections"]; the report links it."""
    import json
    import os

    monkeypatch.setattr(robust_mod, "write_robust_section", _fake_in_worker)
    pdir = write_problem("ex_a").parent
    write_problem("ex_b", kind="delay")
    (pdir / "robust").mkdir()
    out = tmp_path / "reports"
    code, _, err = run(["reproduce", "--problems", pdir, "--out", out, "--workers", "2"], capsys)
    assert code == 0, err
    pid = int((out / "sections" / "robust.md").read_text().split("pid ")[1])
    assert pid != os.getpid() and f"fake verdict from {pid}" in err  # ran in a worker, reported here
    t = json.loads((out / "timings.json").read_text())
    assert set(t["sections"]) == {"robust"} and t["sections"]["robust"]["wall"] >= 0
    assert t["sections"]["robust"]["cpu"] >= 0
    assert 0 < t["run"]["cpu_main"] <= t["run"]["cpu"]  # this process's share (the report), within the total
    assert "[robust](sections/robust.md)" in (out / "README.md").read_text()
    # --only robust with the pool: the section alone, the other results and the section's timing kept
    (out / "sections" / "robust.md").unlink()
    code, _, err = run(["reproduce", "--problems", pdir, "--out", out, "--workers", "2", "--only", "robust"], capsys)
    assert code == 0, err
    assert (out / "sections" / "robust.md").exists() and "ex_a:" not in err
    assert set(read_results(out / "results.json")["examples"]) == {"ex_a", "ex_b"}
    code, _, err = run(["reproduce", "--problems", pdir, "--out", out, "--workers", "2", "--only", "ex_a"], capsys)
    assert code == 0, err
    assert "robust section" not in err and "robust" in json.loads((out / "timings.json").read_text())["sections"]


def test_a_crashing_section_leaves_the_examples_alone(fake_runner, fake_renderers, write_problem, tmp_path, capsys,
                                                     monkeypatch):
    def boom(report_dir, problems_dir="problems"):
        raise RuntimeError("section exploded")

    monkeypatch.setattr(robust_mod, "write_robust_section", boom)
    pdir = write_problem("ex_a").parent
    (pdir / "robust").mkdir()
    for workers in ("1", "2"):
        out = tmp_path / f"r{workers}"
        code, _, err = run(["reproduce", "--problems", pdir, "--out", out, "--workers", workers], capsys)
        assert code == 0, err
        assert "robust section: CRASHED after" in err and "section exploded" in err
        assert set(read_results(out / "results.json")["examples"]) == {"ex_a"}
