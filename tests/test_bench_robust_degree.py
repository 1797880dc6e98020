"""bench.robust's trade-off curve searches at the report's sampling degree (one degree for both)."""

from __future__ import annotations

import sys

from synth.bench import robust as bench_robust
from synth.report.robust import SAMPLER_DEGREE


def test_the_bench_curve_uses_the_reports_degree(monkeypatch):
    import synth.design.robust_region as D
    import synth.verify.robust_region  # noqa: F401  (the module, not the re-exported function)
    from synth.verify.certificate import Certificate, Status

    V = sys.modules["synth.verify.robust_region"]
    seen = {}

    def fake_curve(plant, ctrl, tbs, **kw):
        seen.update(kw)
        return [D.RobustRegionDesign(ctrl, 0.5, t, 0.05, None, Status.CERTIFIED, -0.1, 1, 0.0, "fake")
                for t in tbs]

    monkeypatch.setattr(D, "robust_tradeoff", fake_curve)
    monkeypatch.setattr(V, "certify_robust_region",
                        lambda *a, **k: Certificate("robust-region", Status.CERTIFIED, 0.1, "fake", {"cells": 1}))
    rows = bench_robust.run(repeats=1)
    (curve,) = [r for r in rows if r["method"] == "robust_tradeoff"]
    assert seen["degree"] == SAMPLER_DEGREE == curve["degree"]
