"""Chapter 3: the max-known-delay gain-bound fallback runs only where a smaller box can help.

Oracle: Ex. 3.5's search ends at a marginal design (abscissa ~ -5e-7, gains ~13) whose
certificate is inaccurate because of the abscissa, not the gains: a smaller gain box cannot
change that, so one search, one record, and the skipped bounds with the reason.
"""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np

from synth.design.delay import stages
from synth.design.delay.structure import start_controller
from synth.problems import OPTIONS, load_problem

ROOT = Path(__file__).resolve().parents[1]


def _ex3_5():
    pr = load_problem(ROOT / "problems" / "ex3_5.toml")
    opts = {name: o.default for name, o in OPTIONS["delay"].items()} | dict(pr.synthesis)
    c0 = start_controller(pr.plant, opts["family"], order=opts["order"], biproper=opts["biproper"],
                          gains=opts["start_gains"] or None)
    return pr, opts, c0


def test_marginal_design_is_searched_and_recorded_once(monkeypatch):
    pr, opts, c0 = _ex3_5()
    calls = []
    real = stages.max_tolerable_delay

    def counted(*a, **kw):
        calls.append(kw["max_gain"])
        return real(*a, **kw)

    monkeypatch.setattr(stages, "max_tolerable_delay", counted)
    recs, art = stages.max_known_delay(pr, opts, c0)
    assert calls == [stages.GAIN_FALLBACK[0]]
    assert len(recs) == 1 and len(art["searches"]) == 1
    rec = recs[0]
    # honestly uncertified: the certificate says why (marginal), the record is not verified
    assert not rec.verified and rec.certificate.status.value == "inaccurate" and "marginal" in rec.certificate.message
    assert abs(rec.values["spectral_abscissa"]) < 1e-5
    assert [s["gain_bound"] for s in art["fallback_skipped"]] == list(stages.GAIN_FALLBACK[1:])
    assert all("within this bound" in s["reason"] for s in art["fallback_skipped"])


def test_repeated_search_with_identical_design_adds_no_record(monkeypatch):
    # a fake search that always ends at the same uncertified design with a gain beyond every
    # fallback bound: each bound is tried, but the identical design is recorded once
    pr, opts, c0 = _ex3_5()
    r0 = stages.max_tolerable_delay(pr.plant, c0, stages._ray(opts, (pr.plant.tau_a, pr.plant.tau_s, pr.tau_c)),
                                    t_start=opts["t_start"], tol=1e-2, method=opts["method"])
    big = r0.controller.with_parameters(np.array([-5e3, -1e4]))
    fake = dataclasses.replace(r0, controller=big, status=type(r0.status).not_certified)
    monkeypatch.setattr(stages, "max_tolerable_delay", lambda *a, **kw: fake)
    recs, art = stages.max_known_delay(pr, opts, c0)
    assert [s["gain_bound"] for s in art["searches"]] == list(stages.GAIN_FALLBACK)
    assert len(recs) == 1 and recs[0].info["gain_bound"] == stages.GAIN_FALLBACK[0]
    assert [s.get("identical_to") for s in art["searches"]] == [None] + [stages.GAIN_FALLBACK[0]] * 2
    assert "fallback_skipped" not in art
