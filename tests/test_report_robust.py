"""The robust-region report section: numbers in the verdict come from the certified designs."""

from __future__ import annotations

from pathlib import Path

import pytest

import synth
from synth.bench.robust import EX21_STATIC, ex21_plant
from synth.report.robust import certified_R, robust_section


def test_certified_R_of_printed_static_gain_is_certified_and_tight():
    p = ex21_plant()
    R = certified_R(p, EX21_STATIC, 0.05, decay=0.05, tol=0.02)
    assert R > 0
    assert synth.certify_robust_region(p, EX21_STATIC, R, 0.05, decay=0.05).certified
    assert not synth.certify_robust_region(p, EX21_STATIC, R + 0.04, 0.05, decay=0.05).certified


@pytest.mark.slow
def test_section_figure_and_verdict(tmp_path: Path):
    sec = robust_section(tmp_path, tau_bars=(0.05, 0.1), dynamic=False, printed=True, tol=0.05)
    assert Path(sec["figure"]).is_file()
    d = sec["static"][1]
    assert d["status"] == "certified"
    assert f"static tolerates |r| < {d['R']:.3g}" in sec["verdict"]
    assert sec["verdict"] in sec["markdown"]
