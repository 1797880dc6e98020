"""Chapter 3: maximal tolerable delay, delay margins, sweeps, runner, report.

Oracles: Lambert W / the double-root formula for the scalar static loop,
the closed-form crossing of ``x' = a x + c x(t - tau)``, a brute-force scan of
the gains, and the exact scaling ``tau -> tau / a`` of the equal-delay loop.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from numpy.testing import assert_allclose

import synth
from synth import ArtificialDelayController, DelayedFeedbackPlant, DynamicController, StaticGain
from synth.design.delay.margins import design_margins, ray_margin
from synth.design.delay.loops import DelayRay, closed_loop_at, search_abscissa
from synth.design.delay.maxdelay import max_tolerable_delay, minimize_abscissa
from synth.design.delay.runner import run
from synth.problems.options import OPTIONS
from synth.design.delay.sweeps import SweepItem, fig3_10_items, run_items, run_point
from synth.verify.certify import certify_delay_loop
from synth.errors import InvalidValueError, ProblemFileError
from synth.executors import ProcessExecutor, SerialExecutor
from synth.problems import load_problem, problem_from_dict

ROOT = Path(__file__).resolve().parents[1]
PLANT = DelayedFeedbackPlant.scalar(2.0, 1.0)


def certified_abscissa(system):
    """Abscissa of a CERTIFIED certificate (the test fails if the certificate is not complete)."""
    c = certify_delay_loop(system)
    assert c.certified, c.message
    return c.value


def _ex34(a_c, b_c, tau):
    return closed_loop_at(PLANT, ArtificialDelayController.scalar(a_c, b_c), (tau, tau, tau))


# --- Example 3.4: the thesis's gains and its maximal delay -------------------------------

def test_ex34_thesis_gains_stabilize_at_03565_only_in_swapped_reading():
    # swapped reading a_c = -6.9719, b_c = -13.9439: stable at 0.3565 with a tiny margin
    alpha = certified_abscissa(_ex34(-6.9719, -13.9439, 0.3565))
    assert -1e-3 < alpha < 0
    # ... and unstable at 0.3566 with the same gains
    assert certified_abscissa(_ex34(-6.9719, -13.9439, 0.3566)) > 0
    # the Appendix C.1 reading (b_c = k1 = -6.9719, a_c = k2 = -13.9439) gives
    # det(A0 + sum A_k) = a a_c - b b_c < 0: a real root > 0 for every delay
    for tau in (0.1, 0.3565, 0.5):
        s = _ex34(-13.9439, -6.9719, tau)
        assert np.linalg.det(s.at_zero_delay()) < 0
        assert certified_abscissa(s) > 0


def test_ex34_max_delay_is_03565_to_1e4():
    r = max_tolerable_delay(PLANT, ArtificialDelayController.scalar(-1.0, -1.0), DelayRay(direction=(1, 1, 1)),
                            t_start=0.3, tol=1e-4)
    assert r.success
    assert 0.3565 <= r.t < 0.3566 <= r.t_fail + 1e-9 and r.t_fail - r.t <= 1e-4
    assert r.abscissa < 0
    # certified independently at the returned delay with the returned controller
    assert certified_abscissa(closed_loop_at(PLANT, r.controller, r.delays)) < 0
    assert r.certificate.certified and r.certificate.figures["stable"]
    assert r.controller.tau_c == pytest.approx(r.t, abs=1e-12)


def test_ex34_brute_force_scan_agrees():
    # independent of the optimizer: scan gains near the surface det(A0 + sum A_k) = 0
    # (b_c = 2 a_c (1 - eps)) and on a coarse box; stable designs exist at 0.3560, none at 0.3570
    from synth.spectrum.collocation import generator_matrix

    def best(tau):
        vals = []
        for ac in np.linspace(-9.0, -5.0, 81):
            for eps in np.concatenate([np.logspace(-6, -1, 16), -np.logspace(-6, -2, 6)]):
                M = generator_matrix(_ex34(ac, 2 * ac * (1 - eps), tau), 16)
                vals.append(np.max(np.linalg.eigvals(M).real))
        return min(vals)

    assert best(0.3560) < 0
    assert best(0.3570) > 0


# --- static loop: oracle a - 1/tau and the supremum 1/a -----------------------------------

def test_static_min_abscissa_is_double_root():
    # x' = a x + b k x(t - tau): the best abscissa is the double root a - 1/tau
    for tau in (0.2, 0.4):
        r = minimize_abscissa(PLANT, StaticGain([[-1.0]]), (tau, 0.0, 0.0))
        assert r.certified
        assert_allclose(r.abscissa, 2.0 - 1.0 / tau, rtol=0, atol=1e-6)


@pytest.mark.parametrize("a", [1.0, 2.0])
def test_static_max_delay_is_one_over_a(a):
    plant = DelayedFeedbackPlant.scalar(a, 1.0)
    r = max_tolerable_delay(plant, StaticGain([[-1.0]]), DelayRay(direction=(1, 0, 0)), t_start=0.5 / a, tol=1e-4)
    assert r.success
    assert 1 / a - 1e-4 <= r.t < 1 / a  # supremum, not attained
    assert r.abscissa < 0
    assert r.t_fail >= 1 / a - 1e-12


# --- delay margins ------------------------------------------------------------------------

def test_ex31_delay_margin_matches_fst_and_closed_form():
    a, c = 2.0, -2.1
    exact = math.acos(-a / c) / math.sqrt(c * c - a * a)  # crossing of x' = a x + c x(t - tau)
    m = design_margins(DelayedFeedbackPlant.scalar(a, 1.0, 0.2, 0.2), StaticGain([[c]]), s_max=2.0)
    assert_allclose(m.delay_margin, exact, rtol=0, atol=1e-7)
    assert_allclose(m.delay_margin, 0.4839, rtol=0, atol=5e-5)  # thesis FST value
    assert m.delay_margin_scaled == m.delay_margin


def test_margins_held_vs_scaled_ex34():
    p = DelayedFeedbackPlant.scalar(2.0, 1.0, 0.3565, 0.3565)
    m = design_margins(p, ArtificialDelayController.scalar(-6.9719, -13.9439, 0.3565), s_max=3.0)
    assert m.delay_margin == 0.0  # tau_c held at 0.3565: unstable without loop delays
    assert m.held.abscissa_at_zero > 0
    assert 0.713 <= m.delay_margin_scaled < 1.0  # below the Middleton-Miller limit 2/a
    # scan fallback agrees with the ray verifier
    fam = lambda s: closed_loop_at(p, ArtificialDelayController.scalar(-6.9719, -13.9439), (s * 0.3565,) * 3)
    from synth.design.delay.margins import _scan

    scan = _scan(fam, 3.0, 0.02, 1e-10).s_bar * 0.713
    assert_allclose(scan, m.delay_margin_scaled, rtol=0, atol=1e-8)
    # just below the margin the loop is stable, just above it is not (a slow pair near 0 crosses first)
    for f, sign in ((1 - 1e-6, -1), (1 + 1e-6, 1)):
        assert sign * certified_abscissa(fam(scan / 0.713 * f)) > 0


# --- sweeps -------------------------------------------------------------------------------

def _strip(p):
    return {k: v for k, v in p.to_json().items() if k != "seconds"}


def test_sweep_points_identical_serial_and_processes():
    items = [SweepItem("t", a, "static", a, 1.0, (0, 0, 0), (1, 1, 0), t_start=0.1, tol=1e-2, seed=i)
             for i, a in enumerate((1.0, 2.0))]
    items.append(SweepItem("t", 2.0, "artificial-delay", 2.0, 1.0, (0, 0, 0), (1, 1, 1), t_start=0.2, tol=2e-2))
    serial = run_items(items, SerialExecutor())
    with ProcessExecutor(2) as ex:
        par = run_items(items, ex)
    assert [_strip(p) for p in serial] == [_strip(p) for p in par]
    for p, a in zip(serial[:2], (1.0, 2.0)):
        assert p.verified and 1 / (2 * a) - 2e-2 <= p.values["tau_max"] < 1 / (2 * a)
        assert p.info["role"] == "max-known-delay" and p.info["sweep_value"] == a


@pytest.mark.slow
def test_fig3_10_scaling_law():
    # lambda -> lambda / a, tau -> a tau maps the equal-delay loops onto each other: a tau_max is constant
    pts = [p.to_json() for p in run_items(fig3_10_items([1.0, 2.0, 3.5], tol=1e-3))]
    art = [p for p in pts if p["family"] == "artificial-delay"]
    prod = [p["sweep_value"] * p["tau_max"] for p in art]
    assert all(p["verified"] for p in pts)
    assert_allclose(prod, prod[0], rtol=0, atol=5e-3)
    for p in pts:
        if p["family"] == "static":
            assert 1 / (2 * p["a"]) - 1e-3 <= p["tau_max"] < 1 / (2 * p["a"])


@pytest.mark.slow
def test_fig3_14_second_window_at_large_tau_c():
    # tau_s = 0.25, tau_c = 0.55: stabilizable for tiny tau_a, then not, then again near tau_a = 0.5
    from synth.design.delay.sweeps import fig3_14_items

    p = run_point(fig3_14_items([0.55])[0]).to_json()
    assert p["verified"] and len(p["windows"]) >= 2
    assert p["windows"][0][2] < p["windows"][-1][0] and p["tau_max"] > 0.5


# --- problems, runner, report -------------------------------------------------------------

@pytest.mark.parametrize("name", [f"ex3_{i}" for i in range(1, 7)])
def test_problem_files_load(name):
    pr = load_problem(ROOT / "problems" / f"{name}.toml")
    assert pr.kind == "delay" and pr.name == name
    for d in pr.thesis.get("designs", []):
        assert d["source"] == "thesis" and d["family"] in ("static", "dynamic", "artificial-delay")


def test_options_defaults_have_declared_types():
    for key, opt in OPTIONS["delay"].items():
        assert isinstance(opt.default, opt.type), key
        assert opt.help


def test_runner_ex31_records_match_thesis():
    import dataclasses

    pr = load_problem(ROOT / "problems" / "ex3_1.toml")
    pr = dataclasses.replace(pr, synthesis={**pr.synthesis, "lmi_baseline": False, "simulate": False})  # LMI: ~2 s
    r = run(pr)
    roles = {d.info["role"]: d for d in r.designs}
    assert set(roles) == {"thesis-printed", "min-abscissa", "max-known-delay"}
    assert all(d.verified and d.certificate.figures["stable"] for d in r.designs)
    assert all(d.values["spectral_abscissa"] < 0 for d in r.designs)
    # the thesis's FST margin 0.4839 of bk = -2.1, and the static supremum 1/a = 0.5 approached from below
    assert abs(roles["thesis-printed"].values["delay_margin"] - 0.4839) <= 1e-4
    tmax = roles["max-known-delay"].values["tau_max"]
    assert 0.5 - 1e-4 - 1e-12 <= tmax < 0.5 and roles["max-known-delay"].info["t_fail"] >= 0.5 - 1e-12
    assert r.facts["static_supremum"]["supremum_total_delay"] == 0.5
    # figure data: rightmost roots of every design loop, histories of the run
    assert len(r.artifacts["design_roots"]) == len(r.designs)
    assert r.artifacts["histories"]["design"]["abscissa"][0] > r.artifacts["histories"]["design"]["abscissa"][-1]
    for d in r.designs:
        j = d.to_json()
        assert j["verified"] is True and j["certificate"]["status"] == "certified"


def test_runner_certifies_the_large_gain_designs_of_ex_3_2():
    # Ex 3.2: the thesis's gains ~2.4e4 and the search's gains ~1e5.  Their norm box needs ~5e5 count
    # samples; the quasi-polynomial box of a 2 x 2 loop (QuadBox) needs a few hundred, so all are certified:
    # the printed designs unstable (abscissa 1.80 and 1.9e-4), the search's design stable at gain bound 1e5
    import dataclasses

    pr = load_problem(ROOT / "problems" / "ex3_2.toml")
    pr = dataclasses.replace(pr, synthesis={**pr.synthesis, "simulate": False})
    r = run(pr)
    thesis = [d for d in r.designs if d.info["role"] == "thesis-printed"]
    assert len(thesis) == 2 and all(d.certificate.status.value == "certified" for d in thesis)
    assert all(d.certificate.figures["stable"] is False and d.verified for d in thesis)  # certified: unstable
    md = [d for d in r.designs if d.info["role"] == "max-known-delay"]
    assert len(md) == 1 and md[0].verified and md[0].info["gain_bound"] == 1e5 and not md[0].info["gain_fallback"]


def test_runner_falls_back_to_smaller_gain_boxes_when_a_design_is_uncertifiable(monkeypatch):
    # without the quasi-polynomial box the gain-1e5 design's count exceeds the sample budget -> INACCURATE
    # with the reason; the search is repeated with a smaller gain box until it certifies
    import dataclasses

    import synth.spectrum.degree as degree

    monkeypatch.setattr(degree, "quad_box", lambda system: None)
    pr = load_problem(ROOT / "problems" / "ex3_2.toml")
    pr = dataclasses.replace(pr, synthesis={**pr.synthesis, "simulate": False})
    r = run(pr)
    thesis = [d for d in r.designs if d.info["role"] == "thesis-printed"]
    assert thesis and all(not d.verified and d.certificate.status.value == "inaccurate" for d in thesis)
    assert all("unresolved" in d.certificate.message for d in thesis)
    md = [d for d in r.designs if d.info["role"] == "max-known-delay"]
    assert not md[0].verified and md[0].info["gain_bound"] == 1e5
    assert md[-1].verified and md[-1].info["gain_fallback"] and md[-1].info["gain_bound"] < 1e5
    assert 0.49 < md[-1].values["tau_max"] < md[0].values["tau_max"] < 0.5
    assert [g["status"] for g in r.facts["max_known_delay_gains"]][-1] == "converged"


def _problem(**synthesis):
    return problem_from_dict({"name": "x", "kind": "delay", "plant": {"a": 2.0, "b": 1.0},
                              "delays": {"tau_a": 0.2, "tau_s": 0.2}, "synthesis": synthesis})


@pytest.mark.parametrize("opts, match", [
    ({"family": "pid"}, "synthesis.family"),
    ({"method": "newton"}, "synthesis.method"),
    ({"sweep": "fig9"}, "synthesis.sweep"),
    ({"compare_methods": ["magic"]}, "compare_methods"),
    ({"tol": -1.0}, "synthesis.tol"),
    ({"start_gains": [1.0]}, "start_gains"),
    ({"ray": [-1.0, 0.0, 0.0]}, "synthesis.ray"),
    ({"robust_decay": -0.1}, "synthesis.robust_decay"),
])
def test_runner_rejects_bad_options(opts, match):
    # rejected when the problem is built (choices declared in CHOICES) or when it runs
    with pytest.raises((InvalidValueError, ProblemFileError), match=match):
        run(_problem(**opts))


def test_runner_rejects_scalar_only_options_on_matrix_plant_and_unknown_keys():
    # a thesis sweep on a matrix plant: rejected when the file is loaded, naming the field
    with pytest.raises(ProblemFileError, match=r"synthesis\.sweep.*scalar plant"):
        problem_from_dict({"name": "x", "kind": "delay", "plant": {"A": [[1.0, 0.0], [0.0, 1.0]], "B": [[1.0], [0.0]]},
                           "synthesis": {"sweep": "fig3_10", "sweep_values": [1.0]}})
    with pytest.raises(ProblemFileError, match="unknown field"):
        _problem(bogus=1)
    with pytest.raises(ProblemFileError, match="synthesis.tol"):
        _problem(tol="small")


def test_bad_inputs_raise():
    c = ArtificialDelayController.scalar(-1.0, -1.0)
    ray = DelayRay(direction=(1, 1, 1))
    with pytest.raises(InvalidValueError, match="DelayRay.base"):
        DelayRay(base=(0.0, -1.0, 0.0))
    with pytest.raises(InvalidValueError, match="DelayRay.direction"):
        DelayRay(direction=(0, 0, 0))
    with pytest.raises(InvalidValueError, match="tol"):
        max_tolerable_delay(PLANT, c, ray, t_start=0.1, tol=0.0)
    with pytest.raises(InvalidValueError, match="t_min < t_start"):
        max_tolerable_delay(PLANT, c, ray, t_start=5.0, t_upper=1.0)
    with pytest.raises(InvalidValueError, match="grow"):
        max_tolerable_delay(PLANT, c, ray, t_start=0.1, grow=1.0)
    with pytest.raises(InvalidValueError, match="scan_step"):
        max_tolerable_delay(PLANT, c, ray, t_start=0.1, scan_step=-0.1)
    with pytest.raises(InvalidValueError, match="ray must be a DelayRay"):
        max_tolerable_delay(PLANT, c, (1, 1, 1), t_start=0.1)
    with pytest.raises(InvalidValueError, match="method must be one of"):
        minimize_abscissa(PLANT, c, (0.1, 0.1, 0.1), method="simplex")
    with pytest.raises(InvalidValueError, match="certify_tol"):
        max_tolerable_delay(PLANT, c, ray, t_start=0.1, certify_tol=-1.0)
    with pytest.raises(InvalidValueError, match="SweepItem.family"):
        SweepItem("x", 1.0, "pid", 2.0, 1.0, (0, 0, 0), (1, 1, 1))
    with pytest.raises(InvalidValueError, match="SweepItem.tol"):
        SweepItem("x", 1.0, "static", 2.0, 1.0, (0, 0, 0), (1, 1, 1), tol=0.0)
    with pytest.raises(InvalidValueError, match="tau_a \\+ plant.tau_s must be positive"):
        design_margins(PLANT, StaticGain([[-2.1]]))
    with pytest.raises(InvalidValueError, match="s_max"):
        ray_margin(lambda s: synth.DelaySystem([[2.0]], [([[-2.1]], s)]), s_max=0.0)


def test_failed_search_is_a_result_not_an_error():
    # x' = 2x + u(t - tau) with tau >= 1/a = 0.5 everywhere on the ray: no static gain stabilizes
    r = max_tolerable_delay(PLANT, StaticGain([[-1.0]]), DelayRay(base=(0.6, 0, 0), direction=(1, 0, 0)),
                            t_start=0.1, t_upper=0.3, tol=1e-2, scan_up=False)
    assert not r.success and r.status.name == "no_stable_start"
    assert r.controller is None and math.isnan(r.t) and r.certificate is None


def test_dynamic_structure_free_parameters_only_ac_bc():
    c0 = DynamicController([[-5.0]], [[-10.0]], [[1.0]], [[0.0]])
    # the abscissa keeps falling as a_c -> -inf; both boxes certify (at 1e5 the norm box of the root count
    # needs 263,971 samples; the quasi-polynomial box of the 2 x 2 loop a few hundred)
    r = minimize_abscissa(PLANT, c0, (0.2, 0.0, 0.0), max_gain=1e3)
    assert r.stable and r.success
    r5 = minimize_abscissa(PLANT, c0, (0.2, 0.0, 0.0))
    assert r5.certified and r5.success and r5.abscissa < r.abscissa
    assert np.max(np.abs(r5.controller.parameters)) > 1e3
    assert_allclose(r.controller.parameters[2:], [1.0, 0.0], rtol=0, atol=0)
