"""Chapter 3: feedback-delay systems -- maximal tolerable delay, margins, sweeps, runner.

* :mod:`.maxdelay` -- largest delay at which a controller *structure* stabilizes
  (notion i: known delay, structure fixed, gains free);
* :mod:`.margins` -- delay margins of a *fixed* design (notion ii);
* :mod:`.sweeps` -- the thesis's Figs. 3.10, 3.11, 3.14 as certified points;
* :mod:`.runner` -- ``OPTIONS`` and ``run(problem)`` for ``problems/ex3_*.toml``;
* :mod:`.methods` -- stabilization back-ends (CasADi, BFGS, pole placement).

Submodules load on first use (``from synth.design.delay.maxdelay import ...``).
"""
