"""Chapter 2: dynamic controllers (CasADi) -- every bound re-verified independently."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from synth import DynamicController, UncertainPlant, uncertain_closed_loop
from synth.design.uncertain.checks import rounding_sensitivity, simulate_growth, simulation_check
from synth.design.uncertain.dynamic import affine_closed_loop, design_dynamic, embed
from synth.errors import InvalidValueError
from synth.verify import tolerable_bound

EX21 = UncertainPlant(A=[[1, -1], [1, 2]], B=[[-1], [-2]], dB=[[1], [0]])
C225 = DynamicController(Ac=[[-2.3592]], Bc=[[-122.5501, 12.06766]], Cc=[[0.8173]], Dc=[[-40.8416, 51.1517]])


def test_affine_closed_loop_matches_builder():
    rng = np.random.default_rng(5)
    E0, E, F0, F = affine_closed_loop(EX21, 2)
    tpl = embed(C225, 2)
    p = rng.standard_normal(tpl.parameters.size)
    M0, M1 = uncertain_closed_loop(EX21, tpl.with_parameters(p))
    assert_allclose(E0 + np.tensordot(p, E, 1), M0, rtol=0, atol=1e-12)
    assert_allclose(F0 + np.tensordot(p, F, 1), M1, rtol=0, atol=1e-12)


def test_embed_keeps_the_bound():
    b1 = tolerable_bound(*uncertain_closed_loop(EX21, C225))
    b3 = tolerable_bound(*uncertain_closed_loop(EX21, embed(C225, 3)))
    assert_allclose(b3, b1, rtol=1e-9)
    with pytest.raises(InvalidValueError, match="order must be >="):
        embed(embed(C225, 2), 1)


def test_scalar_plant_cannot_beat_uncontrollable_point():
    # x' = x + (1 + r) u: at r = -1 the unstable mode is uncontrollable, so no controller tolerates |r| >= 1
    p = UncertainPlant(A=[[1.0]], B=[[1.0]], dB=[[1.0]])
    res = design_dynamic(p, 1, starts=1, max_rounds=4, p_max=100.0, ladder=(), r_cap=5.0)
    assert res.success and 0.9 <= res.symmetric_bound <= 1.0 + 1e-9
    assert_allclose((res.r_min, res.r_max), tolerable_bound(*uncertain_closed_loop(p, res.controller)), rtol=1e-12)


def test_thesis_controller_as_start_never_gets_worse():
    res = design_dynamic(EX21, 1, starts=0, initial=[C225], p_max=150.0, ladder=(), max_rounds=4)
    assert res.success and res.symmetric_bound >= 1.1709
    chk = simulation_check(EX21, res.controller, (res.r_min, res.r_max))
    assert chk["passed"]


@pytest.mark.slow
def test_order1_example21_beats_thesis_and_is_verified():
    res = design_dynamic(EX21, 1, starts=2, seed=0, p_max=1000.0, ladder=(10.0, 100.0))
    assert res.success
    r_min, r_max = tolerable_bound(*uncertain_closed_loop(EX21, res.controller))
    assert min(-r_min, r_max) > 1.7           # thesis: 1.1709
    assert np.max(np.abs(res.controller.parameters)) <= 1000.0 + 1e-9
    assert simulation_check(EX21, res.controller, (r_min, r_max))["passed"]
    # brute-force scan: stable strictly inside, unstable just outside
    M0, M1 = uncertain_closed_loop(EX21, res.controller)
    inside = np.linspace(r_min, r_max, 401)[1:-1]
    assert all(np.max(np.linalg.eigvals(M0 + r * M1).real) < 0 for r in inside)


def test_simulation_growth_oracle():
    assert simulate_growth(np.array([[-0.01]]))["decays"]
    assert not simulate_growth(np.array([[0.01]]))["decays"]
    A = np.array([[0.0, 1.0], [-1.0, -0.001]])        # lightly damped oscillator
    assert simulate_growth(A)["decays"]


def test_rounding_check_thesis_221_is_robust_to_rounding():
    out = rounding_sensitivity(EX21, C225, decimals=4, samples=50, seed=0)
    assert out["stabilizing"] == 50
    assert out["r_max_range"][0] > 1.2654 and out["r_max_range"][1] < 1.2657


def test_dynamic_bad_input():
    with pytest.raises(InvalidValueError, match="order must be an integer >= 1"):
        design_dynamic(EX21, 0)
    with pytest.raises(InvalidValueError, match="mode must be"):
        design_dynamic(EX21, 1, mode="both")
    with pytest.raises(InvalidValueError, match="p_max must be positive"):
        design_dynamic(EX21, 1, p_max=0.0)
    with pytest.raises(InvalidValueError, match="needs starts >= 1"):
        design_dynamic(EX21, 1, starts=0)
    with pytest.raises(InvalidValueError, match="delta must be in"):
        simulation_check(EX21, C225, (-1.0, 1.0), delta=1.5)
    with pytest.raises(InvalidValueError, match="decimals must be"):
        rounding_sensitivity(EX21, C225, decimals=-1)


def test_asymmetric_mode_scalar_plant():
    # x' = x + (1 + r) u: every r > -1 is stabilizable by one controller, r = -1 never
    p = UncertainPlant(A=[[1.0]], B=[[1.0]], dB=[[1.0]])
    res = design_dynamic(p, 1, starts=1, mode="asymmetric", max_rounds=4, p_max=100.0, ladder=(), r_cap=5.0)
    assert res.success and res.mode == "asymmetric"
    assert res.r_max >= 5.0 and -1.0 - 1e-9 <= res.r_min < -0.5


def test_results_do_not_depend_on_executor():
    from synth.design.uncertain.static import best_static_bound
    from synth.executors import ProcessExecutor, SerialExecutor

    p = UncertainPlant(A=[[1.0]], B=[[1.0]], dB=[[1.0]])
    a = design_dynamic(p, 1, starts=2, max_rounds=2, p_max=50.0, ladder=(), r_cap=5.0, executor=SerialExecutor())
    with ProcessExecutor(2) as ex:
        b = design_dynamic(p, 1, starts=2, max_rounds=2, p_max=50.0, ladder=(), r_cap=5.0, executor=ex)
        s2 = best_static_bound(EX21, starts=2, maxfev=100, executor=ex)
    assert_allclose(a.controller.parameters, b.controller.parameters, rtol=0, atol=0)
    s1 = best_static_bound(EX21, starts=2, maxfev=100)
    assert_allclose(s1.K, s2.K, rtol=0, atol=0)


def test_order1_coefficient_search_is_consistent():
    from synth.design.uncertain.order1 import controller_from_theta, order1_search

    p = UncertainPlant(A=[[1, -1], [1, 2]], B=[[-1], [-2]], dB=[[1], [0]])
    res = order1_search(p, starts=3, seed=0, coef_bound=100.0, n_points=21, maxiter=200)
    assert res.success
    assert_allclose((res.r_min, res.r_max), tolerable_bound(*uncertain_closed_loop(p, res.controller)), rtol=1e-12)
    c = controller_from_theta([0.5, 1.0, -2.0, 3.0, 4.0], 2)
    assert c.Cc.tolist() == [[1.0]] and c.Bc.tolist() == [[3.5, 3.0]]


def test_result_never_below_a_seed_or_floor_outside_the_box():
    # x' = x + (1 + r) u, static u = k x: stable iff (1 + r) k < -1, so k = -1000 tolerates r > -0.999
    # (symmetric bound 0.999); with entries bounded by p_max = 10 the NLP stays near 0.9, below that seed.
    from synth import StaticGain

    p = UncertainPlant(A=[[1.0]], B=[[1.0]], dB=[[1.0]])
    k = StaticGain([[-1000.0]])
    seed_bound = -tolerable_bound(*uncertain_closed_loop(p, k))[0]
    assert_allclose(seed_bound, 0.999, rtol=1e-9)
    boxed = design_dynamic(p, 1, starts=1, max_rounds=3, p_max=10.0, ladder=(), r_cap=5.0)
    assert boxed.symmetric_bound < seed_bound - 1e-3  # the NLP alone ends below the seed
    for kw in ({"initial": [k]}, {"floor": [k]}):
        res = design_dynamic(p, 1, starts=1, max_rounds=3, p_max=10.0, ladder=(), r_cap=5.0, **kw)
        assert res.symmetric_bound >= seed_bound * (1 - 1e-9), kw
        assert_allclose((res.r_min, res.r_max), tolerable_bound(*uncertain_closed_loop(p, res.controller)), rtol=1e-12)
        assert res.message.startswith("ok (no start improved")
    res2 = design_dynamic(p, 2, starts=0, max_rounds=2, p_max=10.0, ladder=(), r_cap=5.0, initial=[res.controller])
    assert res2.symmetric_bound >= seed_bound * (1 - 1e-9)  # order 2 from an order-1 seed beyond the box


def test_unc_ab_3x2_dynamic_not_below_the_lmi_static_gain():
    # the LMI (quadratic) gain tolerates more than the boxed static search; order 1 contains it
    from pathlib import Path

    from synth.design.uncertain.runner import run
    from synth.problems import load_problem

    res = run(load_problem(Path(__file__).resolve().parents[1] / "problems" / "unc_ab_3x2.toml"))
    by_role = {d.info["role"]: d for d in res.designs if d.info.get("role") in ("quadratic", "dynamic", "best-static")}
    dyn, quad = by_role["dynamic"], by_role["quadratic"]
    assert dyn.certificate.certified and quad.certificate.certified
    assert dyn.values["symmetric_bound"] >= quad.values["symmetric_bound"] * (1 - 1e-9)
    assert dyn.values["symmetric_bound"] >= by_role["best-static"].values["symmetric_bound"] * (1 - 1e-9)
