"""Chapter-2 fixed-order designs from many starts: the best certified value found, and the pipeline's share of it.

Issue 18's target for the runner's fixed-order designs is "within 0.1 % of a
certified fixed-order optimum found from many starts".  This piece finds that
reference value per example (Ex 2.1-2.3) and order (1-3) by a search much
larger than the runner's:

* the runner itself (:func:`synth.design.uncertain.runner.run` on the problem
  file) gives the pipeline's certified design of each order;
* then, for each of ``seeds`` seeds, order by order, basin hopping in
  ``p + r q`` space (:func:`synth.design.uncertain.fixed_order.design_fixed_order`
  with ``hops``; :mod:`synth.design.uncertain.pq_hop`) from ``starts`` random
  closed-loop pole sets, the padded best design of the order below, and the
  pipeline's design of this order;
* the best certified design of each order (Lemma 2.1 on the realized
  controller within the problem's ``p_max``,
  :func:`synth.design.uncertain.records.certify_design`) is the reference.

Columns: ``best_R`` (the reference), ``pipeline_R``, ``pipeline_pct``
(``100 pipeline_R / best_R``), ``best_source`` (which search found it),
``best_decay_R`` (the reference controller's *own* interval with every
eigenvalue ``<= -1e-3``: 0 when a nominal pole lies right of ``-1e-3``, as
near-marginal designs' often do; no decay-aware design is run here),
``max_abs_entry``, ``cpu_s`` (CPU seconds of the multistart
search of that order, ``time.process_time``, all seeds), ``pipeline_cpu_s``
(the runner's CPU for the whole example).  Not run by ``synth reproduce``:
``python -m synth bench --only ch2_multistart``.
"""

from __future__ import annotations

import time
from pathlib import Path

__all__ = ["run", "EXAMPLES"]

EXAMPLES = ("ex2_1", "ex2_2", "ex2_3")
_ROOT = Path(__file__).resolve().parents[2] / "problems"


def _certified(plant, ctrl):
    from ..design.uncertain.records import certify_design

    if ctrl is None:
        return 0.0
    got = certify_design(plant, ctrl)
    if not got or got[1].status.value != "certified":
        return 0.0
    return float(min(-got[0][0], got[0][1]))


def run(repeats: int = 1, *, quick: bool = False, examples=EXAMPLES, orders=(1, 2, 3), seeds: int = 2,
        starts: int = 32, hops: int = 3, population: int = 64, iterations: int = 200,
        restarts: int = 12) -> list[dict]:
    """One row per example and order (``repeats`` is unused: one run).  ``quick``: Ex 2.1 orders 1-2, one seed.

    Examples
    --------
    >>> rows = run(quick=True, starts=4, hops=1, population=4, iterations=20, restarts=1)  # doctest: +SKIP
    """
    import numpy as np

    from ..controllers import DynamicController
    from ..design.uncertain.dynamic import embed
    from ..design.uncertain.fixed_order import design_fixed_order
    from ..design.uncertain.records import controller_from_fields, decay_interval
    from ..design.uncertain.runner import run as run_example
    from ..errors import InvalidValueError
    from ..executors import blas_threads
    from ..problems import load_problem

    if quick:
        examples, orders, seeds = ("ex2_1",), (1, 2), 1
    rows = []
    with blas_threads(1):
        for name in examples:
            pr = load_problem(_ROOT / f"{name}.toml")
            plant, p_max = pr.plant, float(pr.synthesis.get("p_max", 1000.0))
            t0 = time.process_time()
            res = run_example(pr)
            pipe_cpu = time.process_time() - t0
            pipe = {}
            for rec in res.designs:
                if rec.info.get("role") == "dynamic" and rec.source == "synth" and rec.verified:
                    pipe[int(rec.controller["order"])] = (rec.values["symmetric_bound"],
                                                          controller_from_fields(rec.controller))
            static = [rec for rec in res.designs if rec.info.get("role") == "best-static" and rec.verified]
            best_low = {s: (controller_from_fields(static[0].controller) if static else None) for s in range(seeds)}
            overall_low = None
            for order in orders:
                p_val, p_ctrl = pipe.get(order, (0.0, None))
                cands = [(p_val, p_ctrl, "pipeline")]
                if isinstance(overall_low, DynamicController):      # order n contains order n - 1 (padded)
                    pad = embed(overall_low, order)
                    cands.append((_certified(plant, pad), pad, "the best design of the order below, padded"))
                t0 = time.process_time()
                for s in range(seeds):
                    # seed 0 continues from the best design of the order below (any search), the others their own chain
                    low = (overall_low or best_low[s]) if s == 0 else best_low[s]
                    try:
                        fo = design_fixed_order(plant, order, p_max=p_max, starts=starts, seed=100 + s, lower=low,
                                                initial=[p_ctrl] if isinstance(p_ctrl, DynamicController) else [],
                                                hops=hops, population=population, iterations=iterations,
                                                max_restarts=restarts, keep=1)
                    except InvalidValueError:
                        continue
                    if fo.controller is not None:
                        cands.append((_certified(plant, fo.controller), fo.controller,
                                      f"basin hopping, seed {100 + s}"))
                        best_low[s] = fo.controller
                cpu = time.process_time() - t0
                best = max(cands, key=lambda c: c[0])
                overall_low = best[1] if best[1] is not None else overall_low
                dec = decay_interval(plant, best[1], 1e-3)["symmetric_bound"] if best[1] is not None else None
                rows.append({"case": f"{name} order {order}", "example": name, "order": order,
                             "best_R": best[0], "best_source": best[2], "pipeline_R": p_val,
                             "pipeline_pct": 100.0 * p_val / best[0] if best[0] > 0 else None,
                             "best_decay_R": dec, "p_max": p_max,
                             "max_abs_entry": None if best[1] is None else float(np.max(np.abs(best[1].parameters))),
                             "cpu_s": cpu, "pipeline_cpu_s": pipe_cpu, "seeds": seeds, "starts": starts,
                             "hops": hops})
    return rows


if __name__ == "__main__":  # pragma: no cover
    for r in run():
        print(r)
