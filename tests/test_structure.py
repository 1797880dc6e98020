"""synth.structure.Structure: every entry free by default, fixed entries, the decoupled static embedding."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

from synth import DelayedFeedbackPlant, StaticGain
from synth.controllers import delay_closed_loop
from synth.errors import DimensionError, InvalidValueError
from synth.problems import problem_from_dict
from synth.problems.options import structure_of
from synth.structure import Structure

RNG = np.random.default_rng(3)
PLANT = DelayedFeedbackPlant(RNG.standard_normal((3, 3)), RNG.standard_normal((3, 2)), 0.3, 0.1,
                             C=RNG.standard_normal((2, 3)))  # n = 3, m = 2, p = 2


def test_every_entry_is_free_by_default_and_input_two_is_used():
    s = Structure("dynamic", order=1)
    c = s.start(PLANT)
    assert all(s.mask(PLANT)) and len(s.mask(PLANT)) == c.parameters.size == 1 + 2 + 2 + 4
    # the defect of issue 17: Cc = [[1], [0]], Dc = 0 fixed left input 2 unused; now both rows are free
    names = [nm for nm, f in zip(c.parameter_names, s.mask(PLANT)) if f]
    assert "Cc[1,0]" in names and "Dc[1,1]" in names


def test_strictly_proper_and_fixed_values():
    s = Structure("dynamic", order=2, biproper=False)
    c = s.start(PLANT)
    assert not np.any(c.Dc)
    free = dict(zip(c.parameter_names, s.mask(PLANT)))
    assert not any(f for nm, f in free.items() if nm.startswith("Dc["))
    assert all(f for nm, f in free.items() if not nm.startswith("Dc["))
    t = Structure("dynamic", order=1, fixed={"Cc": [[2.0], [np.nan]]})
    c = t.start(PLANT, gains=np.arange(8.0))
    assert c.Cc[0, 0] == 2.0 and c.Cc[1, 0] == 3.0  # Cc[1,0] is free: the 4th free gain (after Ac, Bc)
    assert sum(t.mask(PLANT)) == 8


def test_structure_errors_name_the_field():
    with pytest.raises(InvalidValueError, match="structure must be one of"):
        Structure("pid")
    with pytest.raises(InvalidValueError, match="has no matrix 'Dc'"):
        Structure("static", fixed={"Dc": [[0.0]]})
    with pytest.raises(DimensionError, match=r"fixed Cc has shape \(1, 1\).*needs \(2, 1\)"):
        Structure("dynamic", fixed={"Cc": [[1.0]]}).mask(PLANT)
    with pytest.raises(InvalidValueError, match="start_gains must have 9 entries"):
        Structure("dynamic").start(PLANT, gains=[1.0])
    with pytest.raises(InvalidValueError, match="fixed Dc values must be 0"):
        Structure("dynamic", biproper=False, fixed={"Dc": [[1.0, 0.0], [0.0, 0.0]]}).mask(PLANT)


def test_decoupled_embedding_has_the_static_spectrum_plus_eig_Ac():
    plant = DelayedFeedbackPlant(PLANT.A, PLANT.B, C=PLANT.C)  # no delay: eigenvalues are the oracle
    K = RNG.standard_normal((2, 2))
    static = np.linalg.eigvals(plant.A + plant.B @ K @ plant.C)
    c = Structure("dynamic", order=2).embed_static(plant, K, float(static.real.max()))
    assert np.array_equal(c.Dc, K) and not np.any(c.Bc)
    got = np.sort_complex(np.linalg.eigvals(delay_closed_loop(plant, c).A0))
    want = np.sort_complex(np.concatenate([static, np.linalg.eigvals(c.Ac)]))
    assert_allclose(got, want, atol=1e-10)
    assert np.linalg.eigvals(c.Ac).real.max() < static.real.max()
    # a structure that cannot hold the static gain gives None
    assert Structure("dynamic", biproper=False).embed_static(plant, K, -1.0) is None
    assert Structure("static").embed_static(plant, K, -1.0) is None


def test_problem_file_structure_and_fixed_table():
    data = {"name": "x", "kind": "delay", "plant": {"a": 2.0, "b": 1.0},
            "synthesis": {"structure": "dynamic", "fixed": {"Cc": [[1.0]], "Dc": [[0.0]]}, "start_gains": [-1, -1]}}
    pr = problem_from_dict(data)
    s = structure_of(pr.synthesis)
    assert pr.synthesis["family"] == "dynamic"
    assert s.describe(pr.plant) == ("dynamic, order 1, strictly proper: Ac (1x1), Bc (1x1) free, Cc = [[1.0]] fixed, "
                                    "Dc = 0 fixed (2 of 4 parameters)")
    from synth.errors import ProblemFileError

    with pytest.raises(ProblemFileError, match="'synthesis.structure' is 'dynamic' but 'synthesis.family' is 'static'"):
        problem_from_dict({**data, "synthesis": {**data["synthesis"], "family": "static"}})
    with pytest.raises(ProblemFileError, match="synthesis.fixed' entry 'Cc' must hold finite numbers"):
        problem_from_dict({**data, "synthesis": {"structure": "dynamic", "fixed": {"Cc": [["one"]]}}})
    with pytest.raises(ProblemFileError, match="synthesis.start_gains' must have 2 entries"):
        problem_from_dict({**data, "synthesis": {**data["synthesis"], "start_gains": [1.0]}})


def test_static_output_feedback_start_uses_C():
    s = Structure("static")
    assert_allclose(s.start(PLANT).K, -(PLANT.B.T @ PLANT.C.T))
    sf = DelayedFeedbackPlant(PLANT.A, PLANT.B)
    assert_allclose(s.start(sf).K, -PLANT.B.T)  # state feedback: the old default -B^T
    assert isinstance(s.start(sf), StaticGain)
