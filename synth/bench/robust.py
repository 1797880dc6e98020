"""Benchmark (and API-level problem cases) of the robust region in ``(r, t)``.

:data:`CASES` are the issue-19 problems, kept at API level (no problem-file kind
runs ``max-robust-region`` yet): each is ``name -> (plant, controller, R, tau_bar)``.

* ``scalar`` -- ``1/(s - 1)`` with gain ``1 + r``, input delay, ``u = -3 x``
  (closed form: ``g = 3 (1 + r) > 1``, ``t < arccos(1/g)/sqrt(g^2 - 1)``);
* ``ex2_1_static`` -- the thesis's Ex 2.1 plant (``A = [[1, -1], [1, 2]]``,
  ``B = [[-1], [-2]]``, ``dB = [[1], [0]]``) with an input delay and the printed
  static gain ``K = [-4/7, 23/7]``;
* ``ex2_1_dynamic`` -- the same plant with the printed order-1 controller (2.25);
* ``mimo`` -- the 3-state, 2-input plant of ``problems/mimo_input_delay.toml``
  with an uncertain input gain ``dB = 0.2 B`` and a static gain.

:func:`run` times :func:`synth.verify.certify_robust_region` on each case and
one trade-off curve :func:`synth.design.robust_region.robust_tradeoff`, whose search samples the
abscissa at the report's collocation degree :data:`synth.report.robust.SAMPLER_DEGREE` (6: on the
report's boxes the sampled worst abscissa of degree 6 agrees with degrees 10 and 20 to 1.2e-8; the
certificates do not use it).
``python -m synth bench --only robust --out DIR``.  Benchmarks measure; tests check.
"""

from __future__ import annotations

import time

import numpy as np

from ..api import delayed_plant
from ..controllers import DynamicController, StaticGain

__all__ = ["CASES", "run", "ex21_plant", "EX21_STATIC", "EX21_DYNAMIC"]


def ex21_plant(tau_a: float = 1.0):
    """Example 2.1's plant with an input delay (direction: input delay only)."""
    return delayed_plant([[1, -1], [1, 2]], [[-1], [-2]], dB=[[1], [0]], tau_a=tau_a)


#: the thesis's printed Ex 2.1 controllers (static Remark 2.1 gain and the dynamic (2.25))
EX21_STATIC = StaticGain([[-4 / 7, 23 / 7]])
EX21_DYNAMIC = DynamicController(Ac=[[-2.3592]], Bc=[[-122.5501, 12.0676]], Cc=[[0.8173]],
                                 Dc=[[-40.8416, 51.1517]])

_B_MIMO = np.array([[1.0, 0.0], [0.0, 0.0], [0.0, 1.0]])

CASES = {
    "scalar": (delayed_plant(1.0, 1.0, dB=[[1.0]], tau_a=0.2), StaticGain([[-3.0]]), 0.3, 0.25),
    "ex2_1_static": (ex21_plant(), EX21_STATIC, 0.3, 0.15),
    "ex2_1_dynamic": (ex21_plant(), EX21_DYNAMIC, 0.3, 0.015),
    "mimo": (delayed_plant([[0.5, 1.0, 0.0], [0.0, -1.0, 1.0], [1.0, 0.0, 0.2]], _B_MIMO, dB=0.2 * _B_MIMO,
                           tau_a=0.2), StaticGain([[-2.0, -1.0, 0.0], [-1.0, 0.0, -2.0]]), 0.5, 0.2),
}


def run(repeats: int = 3, quick: bool = False) -> list[dict]:
    """Time the certificate on every case and one trade-off curve.

    Examples
    --------
    >>> rows = run(repeats=1, quick=True)
    >>> rows[0]["case"], rows[0]["status"]
    ('scalar', 'certified')
    """
    from ..design.robust_region import robust_tradeoff
    from ..report.robust import SAMPLER_DEGREE
    from ..verify.robust_region import certify_robust_region

    rows = []
    names = ["scalar"] if quick else list(CASES)
    for name in names:
        plant, ctrl, R, tb = CASES[name]
        times, cpu, cert = [], [], None
        for _ in range(repeats):
            t0, c0 = time.perf_counter(), time.process_time()
            cert = certify_robust_region(plant, ctrl, R, tb)
            times.append(time.perf_counter() - t0)
            cpu.append(time.process_time() - c0)
        rows.append({"case": name, "method": "certify_robust_region", "R": R, "tau_bar": tb,
                     "status": cert.status.value, "cells": cert.figures.get("cells"),
                     "W": cert.figures.get("W"), "cpu_s": min(cpu), "times": times})
    if not quick:
        plant, ctrl, _, _ = CASES["ex2_1_static"]
        tbs = [0.05, 0.1, 0.2]
        t0, c0 = time.perf_counter(), time.process_time()
        curve = robust_tradeoff(plant, ctrl, tbs, decay=0.05, tol=0.02, size_max=2.0, degree=SAMPLER_DEGREE)
        rows.append({"case": "ex2_1_static", "method": "robust_tradeoff", "tau_bars": tbs, "degree": SAMPLER_DEGREE,
                     "R": [d.R for d in curve], "status": [d.status.value for d in curve],
                     "evaluations": sum(d.evaluations for d in curve), "cpu_s": time.process_time() - c0,
                     "times": [time.perf_counter() - t0]})
    return rows
