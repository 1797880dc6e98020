"""The affine collocation matrix of the Nelder-Mead objective equals the one built from each loop."""

from __future__ import annotations

import numpy as np
import pytest

from synth.controllers import delay_closed_loop
from synth.design.delay.methods.affine import AffineGenerator
from synth.design.delay.methods.base import Parameterization
from synth.design.delay.structure import start_controller
from synth.spectrum.collocation import generator_matrix
from synth.systems import DelayedFeedbackPlant

RNG = np.random.default_rng(7)
MIMO = DelayedFeedbackPlant(RNG.standard_normal((3, 3)), RNG.standard_normal((3, 2)), tau_a=0.2, tau_s=0.1)
SCALAR = DelayedFeedbackPlant.scalar(2.0, 1.0, 0.3, 0.25)


@pytest.mark.parametrize("plant, family, kw", [
    (SCALAR, "artificial-delay", {}),
    (SCALAR, "static", {}),
    (MIMO, "static", {}),
    (MIMO, "dynamic", {"order": 1}),
    (MIMO, "dynamic", {"order": 2, "biproper": True}),
])
def test_affine_matrix_equals_built_loop(plant, family, kw):
    par = Parameterization.build(start_controller(plant, family, **kw), None)
    gen = AffineGenerator.build(plant, par, 10)
    assert gen is not None
    for _ in range(3):
        q = 5.0 * RNG.standard_normal(par.q0.size)
        M = generator_matrix(delay_closed_loop(plant, par.controller(q)), 10)
        assert np.abs(gen.matrix(q) - M).max() <= 1e-11 * max(np.abs(M).max(), 1.0)


def test_no_delay_loop_has_no_decomposition():
    plant = DelayedFeedbackPlant.scalar(2.0, 1.0)  # no delays: an ODE, nothing to collocate
    par = Parameterization.build(start_controller(plant, "static"), None)
    assert AffineGenerator.build(plant, par, 10) is None
