"""Chapter-3 runner: ``problems/ex3_*.toml`` -> certified :class:`~synth.design.base.ExampleResult`.

For one problem it

1. verifies every ``[[thesis.designs]]`` entry (fresh collocation at its delays,
   both delay margins) -- printed gains under each reading the file lists;
2. optionally designs a controller of the chosen ``family`` at the file's
   ``[delays]`` (minimum spectral abscissa);
3. optionally searches the **maximal tolerable delay** (notion i: known delay,
   structure fixed, gains free) along a ray -- :mod:`.maxdelay`;
4. reports the **delay margin** (notion ii: gains fixed, delay varies) of every
   design -- :mod:`.margins`;
5. runs the example's sweep through the executor -- :mod:`.sweeps`;
6. compares stabilization back-ends at the file's delays;
7. builds the thesis-vs-synth comparison rows.

``OPTIONS`` declares the ``[synthesis]`` keys (name -> (type, default, help)).
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from ...controllers import ArtificialDelayController, DynamicController, StaticGain
from ...errors import InvalidValueError
from ..base import ExampleResult
from .maxdelay import METHODS, DelayRay, closed_loop_at, max_tolerable_delay, minimize_abscissa, verified_abscissa
from .sweeps import FAMILIES, design_record, fig3_10_items, fig3_11_items, fig3_14_items, run_sweep

__all__ = ["OPTIONS", "SWEEPS", "run", "thesis_controller"]

SWEEPS = ("", "fig3_10", "fig3_11", "fig3_14")

OPTIONS: dict[str, tuple[type, Any, str]] = {
    "family": (str, "artificial-delay", "controller structure synthesized: static | dynamic | artificial-delay"),
    "method": (str, "nelder-mead", "back-end of the design and maximal-delay search: " + " | ".join(METHODS)),
    "design_at_delays": (bool, True, "minimize the spectral abscissa at the file's [delays]"),
    "max_delay": (bool, True, "search the maximal tolerable delay (notion i) along `ray`"),
    "ray": (list, [1.0, 1.0, 1.0], "direction (d_a, d_s, d_c) of the search; delays with d = 0 keep their [delays] value"),
    "tol": (float, 1e-4, "final bracket width of the maximal-delay search"),
    "t_start": (float, 0.1, "first ray parameter tried by the maximal-delay search"),
    "t_upper": (float, 3.0, "largest ray parameter searched"),
    "robust_decay": (float, 0.0, "if > 0: repeat the maximal-delay search requiring abscissa < -robust_decay"),
    "start_gains": (list, [-1.0, -1.0], "starting gains [a_c, b_c] (static: [k]); thesis Appendix C starts at K = [-1, -1]"),
    "compare_methods": (list, [], "back-ends compared at the file's [delays], e.g. ['nelder-mead', 'casadi', 'bfgs', 'cpp']"),
    "sweep": (str, "", "sweep of this example: fig3_10 | fig3_11 | fig3_14 | '' (none)"),
    "sweep_values": (list, [], "swept values: a (fig3_10), tau_a (fig3_11) or tau_c (fig3_14)"),
    "sweep_tol": (float, 1e-3, "bracket width of each sweep point"),
    "sweep_tau_s": (float, 0.25, "fixed tau_s of fig3_14"),
    "lmi_baseline": (bool, False, "static family: also run the Lyapunov-Krasovskii LMI baseline (lmi_max_delay)"),
    "s_max": (float, 4.0, "largest delay-scale factor examined by the delay margins"),
    "seed": (int, 0, "seed of every random restart"),
}

#: allowed values, checked by synth.problems when a file is loaded (so the error names the file)
CHOICES = {"family": FAMILIES, "method": METHODS, "sweep": SWEEPS}

_NOTION_I = "maximal tolerable delay: stabilizable at a known delay, structure fixed, gains re-tuned (notion i)"
_NOTION_II = "delay margin: gains fixed, stable for every loop delay in [0, margin] (notion ii)"


def _check(problem, opts) -> None:
    plant = problem.plant
    if plant.n != 1 or plant.m != 1:
        raise InvalidValueError(f"{problem.name}: chapter-3 runner needs a scalar plant (a, b); got n={plant.n}, m={plant.m}")
    if opts["family"] not in FAMILIES:
        raise InvalidValueError(f"synthesis.family must be one of {FAMILIES}; got {opts['family']!r}")
    if opts["method"] not in METHODS:
        raise InvalidValueError(f"synthesis.method must be one of {METHODS}; got {opts['method']!r}")
    if opts["sweep"] not in SWEEPS:
        raise InvalidValueError(f"synthesis.sweep must be one of {SWEEPS}; got {opts['sweep']!r}")
    bad = [m for m in opts["compare_methods"] if m not in METHODS]
    if bad:
        raise InvalidValueError(f"synthesis.compare_methods has unknown method(s) {bad}; expected some of {METHODS}")
    if not (np.isfinite(opts["robust_decay"]) and opts["robust_decay"] >= 0):
        raise InvalidValueError(f"synthesis.robust_decay must be >= 0; got {opts['robust_decay']!r}")
    for key in ("tol", "t_start", "t_upper", "sweep_tol", "s_max"):
        if not (np.isfinite(opts[key]) and opts[key] > 0):
            raise InvalidValueError(f"synthesis.{key} must be a positive number; got {opts[key]!r}")
    ng = 1 if opts["family"] == "static" else 2
    if len(opts["start_gains"]) != ng:
        raise InvalidValueError(f"synthesis.start_gains must have {ng} entries for family {opts['family']!r}; "
                                f"got {opts['start_gains']!r}")
    DelayRay(direction=tuple(opts["ray"]))


def thesis_controller(d: dict):
    """Controller of a ``[[thesis.designs]]`` entry (``k`` or ``a_c``, ``b_c``, ``tau_c``)."""
    fam = d.get("family")
    if fam == "static":
        return StaticGain([[float(d["k"])]])
    if fam == "dynamic":
        return DynamicController([[float(d["a_c"])]], [[float(d["b_c"])]], [[1.0]], [[0.0]])
    if fam == "artificial-delay":
        return ArtificialDelayController.scalar(float(d["a_c"]), float(d["b_c"]), float(d.get("tau_c", 0.0)))
    raise InvalidValueError(f"thesis design family must be one of {FAMILIES}; got {fam!r}")


def _start(opts):
    g = [float(x) for x in opts["start_gains"]]
    if opts["family"] == "static":
        return StaticGain([[g[0]]])
    if opts["family"] == "dynamic":
        return DynamicController([[g[0]]], [[g[1]]], [[1.0]], [[0.0]])
    return ArtificialDelayController.scalar(g[0], g[1])


def _status_max(thesis_val, t, t_fail, tol) -> str:
    if t_fail + tol >= thesis_val >= t - tol:
        return "reproduced"
    return "beaten" if t > thesis_val else "differs"


def _sweep_items(problem, opts):
    name, vals = opts["sweep"], [float(v) for v in opts["sweep_values"]]
    a, b = float(problem.plant.A[0, 0]), float(problem.plant.B[0, 0])
    kw = {"tol": opts["sweep_tol"], "method": opts["method"], "seed": opts["seed"]}
    if name == "fig3_10":
        return fig3_10_items(vals, b=b, **kw)
    if name == "fig3_11":
        return fig3_11_items(vals, a=a, b=b, **kw)
    return fig3_14_items(vals, tau_s=opts["sweep_tau_s"], a=a, b=b, **kw)


def _compare(plant, c0, delays, method: str, seed: int) -> dict:
    """One back-end minimizing the abscissa at ``delays`` from ``c0``; verified afresh."""
    t0 = time.perf_counter()
    row = {"method": method, "abscissa": None, "iterations": None, "parameters": None, "history": [],
           "rightmost": [], "history_parameters": [], "error": None}
    try:
        if method == "nelder-mead":
            c, _f, it, hist = minimize_abscissa(plant, c0, delays, method=method, seed=seed)
            row.update(history=[float(h) for h in hist])
        else:
            from .methods import stabilize

            c0d = c0.with_tau_c(delays[2]) if isinstance(c0, ArtificialDelayController) else c0
            r = stabilize(plant.with_delays(delays[0], delays[1]), c0d, method=method, mode="minimize", seed=seed)
            c, it = r.controller, r.iterations
            h = r.history
            row.update(history=[float(x) for x in h.abscissa], rightmost=h.rightmost.tolist(),
                       history_parameters=h.parameters.tolist())
        if isinstance(c, ArtificialDelayController):
            c = c.with_tau_c(delays[2])
        row.update(abscissa=verified_abscissa(closed_loop_at(plant, c, delays)), iterations=int(it),
                   parameters=[float(x) for x in c.parameters])
    except Exception as exc:  # a back-end failing is a result, not a crash
        row["error"] = f"{type(exc).__name__}: {exc}"
    row["seconds"] = time.perf_counter() - t0
    return row


def run(problem, *, executor=None, progress: bool = False) -> ExampleResult:
    """Run one chapter-3 problem; every design in the result is certified.

    Parameters
    ----------
    problem : synth.problems.Problem
        ``kind = "delay"``, scalar plant with ``tau_a``, ``tau_s``; ``problem.tau_c``.
    executor : object with ``map(fn, items)``, optional
        Runs the sweep points (serial if None).
    progress : bool
        Print one line per stage.

    Returns
    -------
    ExampleResult

    Raises
    ------
    InvalidValueError
        Non-scalar plant or an invalid option value.
    """
    opts = dict(problem.synthesis)
    for key, (_t, default, _h) in OPTIONS.items():
        opts.setdefault(key, default)
    _check(problem, opts)
    plant = problem.plant
    a = float(plant.A[0, 0])
    delays = (plant.tau_a, plant.tau_s, problem.tau_c)
    thesis = dict(problem.thesis)
    designs, comparisons, artifacts, timings = [], [], {}, {}

    def say(msg):
        if progress:
            print(f"[{problem.name}] {msg}", flush=True)

    # 1. the thesis's printed designs, verified at their own delays
    t0 = time.perf_counter()
    for d in thesis.get("designs", []):
        d = dict(d)
        c = thesis_controller(d)
        p = plant.with_delays(d.get("tau_a", plant.tau_a), d.get("tau_s", plant.tau_s))
        tc = float(d.get("tau_c", 0.0))
        alpha = verified_abscissa(closed_loop_at(p, c, (p.tau_a, p.tau_s, tc)))
        rec = design_record(p, c, family=d["family"], source="thesis", abscissa=alpha, s_max=opts["s_max"],
                            verified=True, stable=bool(alpha < 0), reading=d.get("reading", "as printed"))
        designs.append(rec)
        comparisons.append({
            "item": f"thesis {d['family']} gains ({rec['reading']}) stabilize at tau_a={p.tau_a}, tau_s={p.tau_s}, tau_c={tc}",
            "thesis": "stable", "synth": f"spectral abscissa {alpha:.3e}",
            "status": "reproduced" if alpha < 0 else "differs",
            "evidence": "fresh collocation (degrees 20 and 40) + Newton; det(A0 + sum A_k) = "
                        f"{np.linalg.det(closed_loop_at(p, c, (p.tau_a, p.tau_s, tc)).at_zero_delay()):.4g}"
                        " (< 0 means a real root > 0 at every delay)"})
        if "delay_margin" in d:
            dm = rec["delay_margin"]
            comparisons.append({
                "item": f"delay margin of the thesis {d['family']} design (total loop delay; {_NOTION_II})",
                "thesis": d["delay_margin"], "synth": dm,
                "status": "reproduced" if dm is not None and abs(dm - d["delay_margin"]) <= 1e-4 else "differs",
                "evidence": f"synth.verify margin along the delay ray ({rec.get('margin_method')})"})
    timings["thesis_designs"] = time.perf_counter() - t0
    say(f"verified {len(thesis.get('designs', []))} thesis design(s)")

    # 2. a synth design at the file's delays
    c0 = _start(opts)
    if opts["design_at_delays"] and plant.tau_a + plant.tau_s > 0:
        t0 = time.perf_counter()
        c, _f, it, hist = minimize_abscissa(plant, c0, delays, method=opts["method"], seed=opts["seed"])
        if isinstance(c, ArtificialDelayController):
            c = c.with_tau_c(problem.tau_c)
        alpha = verified_abscissa(closed_loop_at(plant, c, delays))
        timings["design_at_delays"] = time.perf_counter() - t0
        if alpha < 0:
            designs.append(design_record(plant, c, family=opts["family"], source="synth", abscissa=alpha,
                                         s_max=opts["s_max"], verified=True, method=opts["method"],
                                         iterations=it, role="minimum abscissa at the file's delays"))
        comparisons.append({
            "item": f"{opts['family']} structure stabilizable at tau_a={delays[0]}, tau_s={delays[1]}, tau_c={delays[2]}",
            "thesis": "stable" if thesis.get("stable_at_delays", True) else "not claimed",
            "synth": f"min spectral abscissa {alpha:.3e}",
            "status": "reproduced" if alpha < 0 else "differs",
            "evidence": f"{opts['method']} from {opts['start_gains']}, verified by fresh collocation"})
        artifacts["design_history"] = hist
        say(f"design at delays: abscissa {alpha:.3e}")

    # 3. maximal tolerable delay along the ray
    if opts["max_delay"]:
        t0 = time.perf_counter()
        direction = tuple(float(x) for x in opts["ray"])
        base = tuple(0.0 if dd > 0 else dv for dd, dv in zip(direction, delays))
        ray = DelayRay(base, direction)
        r = max_tolerable_delay(plant, c0, ray, t_start=opts["t_start"], t_upper=opts["t_upper"], tol=opts["tol"],
                                method=opts["method"], seed=opts["seed"])
        timings["max_delay"] = r.seconds
        artifacts["max_delay"] = {"evaluations": r.evaluations, "status": r.status.name, "t": r.t,
                                  "t_fail": r.t_fail, "ray": {"base": base, "direction": direction}}
        if r.success:
            pm = plant.with_delays(r.delays[0], r.delays[1])
            designs.append(design_record(pm, r.controller, family=opts["family"], source="synth",
                                         abscissa=r.abscissa, s_max=opts["s_max"], verified=True,
                                         method=opts["method"], iterations=r.iterations, tau_max=r.t,
                                         t_fail=r.t_fail, abscissa_fail=r.abscissa_fail, tol=opts["tol"],
                                         role=_NOTION_I))
        if "max_delay" in thesis:
            tv = float(thesis["max_delay"])
            comparisons.append({
                "item": f"{_NOTION_I}; ray base {base}, direction {direction}",
                "thesis": tv, "synth": r.t if r.success else None,
                "status": _status_max(tv, r.t, r.t_fail, opts["tol"]) if r.success else "differs",
                "evidence": f"certified at t={r.t:.6f} (abscissa {r.abscissa:.2e}); search failed at "
                            f"t={r.t_fail:.6f} (best abscissa {r.abscissa_fail:.2e}); {r.status.value}"})
        if "max_delay_sup" in thesis:
            sv = float(thesis["max_delay_sup"])
            comparisons.append({
                "item": "supremum of stabilizable delays (not attained)", "thesis": sv,
                "synth": r.t if r.success else None,
                "status": "reproduced" if r.success and sv - opts["tol"] - 1e-12 <= r.t < sv else "differs",
                "evidence": f"largest certified t = {r.t:.6f} < {sv}; failure at {r.t_fail:.6f}"})
        say(f"max delay {r.t:.6f} (fail {r.t_fail:.6f}) in {r.seconds:.1f}s")
        if opts["robust_decay"] > 0:
            d = opts["robust_decay"]
            rr = max_tolerable_delay(plant, c0, ray, t_start=opts["t_start"], t_upper=opts["t_upper"],
                                     tol=opts["tol"], method=opts["method"], seed=opts["seed"], certify_tol=d)
            timings["max_delay_robust"] = rr.seconds
            if rr.success:
                pm = plant.with_delays(rr.delays[0], rr.delays[1])
                designs.append(design_record(pm, rr.controller, family=opts["family"], source="synth",
                                             abscissa=rr.abscissa, s_max=opts["s_max"], verified=True,
                                             method=opts["method"], iterations=rr.iterations, tau_max=rr.t,
                                             t_fail=rr.t_fail, tol=opts["tol"], required_decay=d,
                                             role=f"{_NOTION_I}, with abscissa < -{d}"))
            if "max_delay" in thesis:
                tv = float(thesis["max_delay"])
                comparisons.append({
                    "item": f"{_NOTION_I}, requiring abscissa < -{d} (a decay rate, not only stability)",
                    "thesis": tv, "synth": rr.t if rr.success else None,
                    "status": _status_max(tv, rr.t, rr.t_fail, opts["tol"]) if rr.success else "differs",
                    "evidence": f"certified at t={rr.t:.6f} (abscissa {rr.abscissa:.2e}); failed at {rr.t_fail:.6f}; "
                                "the thesis's criterion was abscissa < 0"})
            say(f"max delay with abscissa < -{d}: {rr.t:.6f}")

    # 3b. the LMI (Lyapunov-Krasovskii) baseline for the static gain
    if opts["lmi_baseline"] and opts["family"] == "static":
        t0 = time.perf_counter()
        try:
            from .methods import lmi_max_delay

            lr = lmi_max_delay(a, float(plant.B[0, 0]))
            k_l = float(np.ravel(lr.k)[0])
            alpha = verified_abscissa(closed_loop_at(plant, StaticGain([[k_l]]), (lr.h, 0.0, 0.0)))
            artifacts["lmi"] = {"h": lr.h, "k": k_l, "bound": lr.bound, "abscissa": alpha, "message": lr.message}
            comparisons.append({
                "item": f"LMI (Lyapunov-Krasovskii, {lr.bound}) certified stabilizable delay of the static gain",
                "thesis": 1.0 / a, "synth": lr.h,
                "status": "reproduced" if lr.success and alpha < 0 and 0.99 / a <= lr.h < 1.0 / a else "differs",
                "evidence": f"k = {k_l:.5g}; exact abscissa at h: {alpha:.2e} (fresh collocation); {lr.message}"})
        except Exception as exc:  # the baseline failing is reported, not fatal
            artifacts["lmi"] = {"error": f"{type(exc).__name__}: {exc}"}
        timings["lmi_baseline"] = time.perf_counter() - t0

    # 4. back-ends compared at the file's delays
    rows = [_compare(plant, c0, delays, m, opts["seed"]) for m in opts["compare_methods"]]
    if rows:
        artifacts["methods"] = rows
        say("methods: " + ", ".join(f"{r['method']} {r['abscissa']}" for r in rows))

    # 5. the sweep
    sweeps = {}
    if opts["sweep"]:
        t0 = time.perf_counter()
        pts = run_sweep(_sweep_items(problem, opts), executor)
        sweeps[opts["sweep"]] = pts
        timings["sweep_" + opts["sweep"]] = time.perf_counter() - t0
        for tp in thesis.get("sweep_points", []):
            tp = dict(tp)
            match = [p for p in pts if abs(p["sweep_value"] - tp["value"]) < 1e-9 and p["family"] == tp["family"]]
            if not match:
                continue
            p = match[0]
            comparisons.append({
                "item": f"{opts['sweep']}: {tp['family']} tau_max at {tp.get('variable', 'value')} = {tp['value']} ({_NOTION_I})",
                "thesis": tp["tau_max"], "synth": p["tau_max"] if p["certified"] else None,
                "status": (_status_max(tp["tau_max"], p["tau_max"], p["t_fail"], max(opts["sweep_tol"], tp.get("tol", 0)))
                           if p["certified"] else "differs"),
                "evidence": f"certified {p['tau_max']:.5f} (abscissa {p['spectral_abscissa']}), failed at "
                            f"{p['t_fail']:.5f}; thesis value {tp.get('source', 'stated in text')}"})
        peak = thesis.get("fig3_14_peak_tau_c") if opts["sweep"] == "fig3_14" else None
        cert = [p for p in pts if p["certified"]]
        if peak is not None and cert:
            best = max(cert, key=lambda p: p["tau_max"])
            comparisons.append({
                "item": f"fig3_14: tau_c at which the largest tolerable tau_a peaks ({_NOTION_I})",
                "thesis": float(peak), "synth": best["sweep_value"],
                "status": "reproduced" if abs(best["sweep_value"] - float(peak)) <= 0.05 else "differs",
                "evidence": "certified tau_max per tau_c: " + ", ".join(
                    f"{p['sweep_value']}: {p['tau_max']:.3f}" + (f" ({len(p['windows'])} windows)" if len(p["windows"]) > 1 else "")
                    for p in cert) + "; uncertified: " + (", ".join(str(p["sweep_value"]) for p in pts if not p["certified"]) or "none")})
        say(f"sweep {opts['sweep']}: {len(pts)} points in {timings['sweep_' + opts['sweep']]:.1f}s")

    artifacts["fundamental_limit"] = 2.0 / a if a > 0 else None
    artifacts["notions"] = {"delay_margin": _NOTION_II, "tau_max": _NOTION_I}
    return ExampleResult(name=problem.name, designs=designs, sweeps=sweeps, comparisons=comparisons,
                         artifacts=artifacts, timings=timings, problem=problem)
