"""The thesis-comparison part of the chapter-2 runner: what a problem file's ``[thesis]`` table asks for.

The general problem (plant x structure x objective -> outcome) is the
``max-uncertainty`` objective of :mod:`synth.objectives` that :mod:`.runner`
dispatches to (:mod:`.search`); it reads no ``[thesis]`` entry.  What is here
runs only when the table has the entry:

* ``[[thesis.designs]]`` -- :func:`printed_designs`: every printed controller
  re-certified by Lemma 2.1 with a rounding check at its printed decimals
  (role ``thesis-printed``); :func:`dynamic_starts`: the printed dynamic
  controllers, extra starts of the objective's search of their order;
* ``static_limit`` -- :func:`static_at`: the half-width at which the static
  LP of :func:`.facts.analysis_facts` is also decided (the published limit).
"""

from __future__ import annotations

from typing import Any

from ...controllers import DynamicController, uncertain_closed_loop
from ...records import DesignRecord
from ...verify.certificate import Certificate, Status
from .checks import rounding_sensitivity
from .common import spectral_abscissa_matrix
from .records import controller_from_fields, design_record

__all__ = ["thesis_controllers", "printed_designs", "dynamic_starts", "static_at"]


def thesis_controllers(problem) -> list[tuple[dict, Any]]:
    """``(entry, controller)`` for every ``[[thesis.designs]]`` entry (validated when the file was loaded)."""
    return [(dict(d), controller_from_fields(d)) for d in problem.thesis.get("designs", [])]


def dynamic_starts(problem) -> list:
    """The printed dynamic controllers (extra starts of the search of their order); [] without any.

    Examples
    --------
    >>> from synth.problems import problem_from_dict
    >>> d = {"family": "dynamic", "source": "thesis", "order": 1, "Ac": [[-1.0]], "Bc": [[1.0, 0.0]],
    ...      "Cc": [[1.0]], "Dc": [[-2.0, -3.0]]}
    >>> pr = problem_from_dict({"name": "x", "kind": "uncertain", "plant": {"A": [[0, 1], [0, 0]], "B": [[0], [1]],
    ...                         "dB": [[1], [0]]}, "thesis": {"designs": [d]}})
    >>> [c.order for c in dynamic_starts(pr)], static_at(pr)
    ([1], None)
    """
    return [c for _, c in thesis_controllers(problem) if isinstance(c, DynamicController)]


def static_at(problem) -> float | None:
    """The table's ``static_limit`` (a published static bound), or None."""
    return problem.thesis.get("static_limit")


def printed_designs(problem, o) -> list[DesignRecord]:
    """Every ``[[thesis.designs]]`` entry certified (role ``thesis-printed``, with a rounding check); [] if none.

    An entry whose nominal loop is not Hurwitz gets a FAILED certificate that says so.
    """
    plant, out = problem.plant, []
    for entry, ctrl in thesis_controllers(problem):
        info = {"equation": entry.get("equation"),
                "rounding": rounding_sensitivity(plant, ctrl, decimals=o["thesis_decimals"],
                                                 samples=o["rounding_samples"], seed=o["seed"])}
        rec = design_record(plant, ctrl, family=entry["family"], source="thesis", role="thesis-printed",
                            sim_delta=o["sim_delta"], info=info)
        if rec is None:
            alpha = spectral_abscissa_matrix(uncertain_closed_loop(plant, ctrl)[0])
            cert = Certificate("uncertain-interval", Status.FAILED, None,
                               f"nominal closed loop not Hurwitz (spectral abscissa {alpha:.6g})",
                               {"nominal_abscissa": alpha})
            rec = DesignRecord(entry["family"], "thesis", {"order": int(ctrl.order)}, {}, cert,
                               {"role": "thesis-printed", **info})
        out.append(rec)
    return out
