"""``bench.md`` from ``bench.json``: tables with defined columns, spreads, per-peer tables, performance profiles.

Every table has only columns that are defined for all its rows: the rows of
a piece are grouped by the keys they carry (one table per group), columns
empty in a group are dropped, and derived bookkeeping columns
(``median_s``, ``min_s``, ``repeats``, the issue-12 ``ratio_*`` / ``goal_*``
summary rows) are replaced by what they summarize:

* a wall-clock column ``time [s] min / median / max`` computed from the raw
  ``times`` samples (the spread, not only the median);
* one side-by-side table per peer (tdcpy for controller design, tdscontrol
  for the spectral abscissa) in which times are compared **only where both
  tools reached the goal**; otherwise the table says who failed;
* for the design back-ends, Dolan--Moré performance profiles
  (:func:`performance_profile`) of the time and of the objective reached,
  drawn next to ``bench.md`` as ``bench_profiles.png`` (:func:`profile_figure`).

``python -m synth.bench.render reports/bench.json --out reports`` re-renders
from an existing ``bench.json`` without rerunning the benchmarks.
"""

from __future__ import annotations

import json
import math
import statistics
from pathlib import Path
from typing import Any, Iterable, Mapping

__all__ = ["spread", "group_tables", "peer_design_table", "peer_spectrum_table", "profile_problems",
           "performance_profile", "profile_figure", "render_markdown", "render_file", "GOAL_RTOL",
           "PROFILE_FIGURE", "ITERATION_UNITS"]

#: a back-end *solved* a design problem when its final loop is certified and its abscissa is within this
#: relative distance of the best certified abscissa any tool reached on the problem
GOAL_RTOL = 1e-3
#: file name of the performance-profile figure written next to bench.md
PROFILE_FIGURE = "bench_profiles.png"
_HIDDEN = {"times", "median_s", "min_s", "repeats"}

#: what one ``iterations`` count is, per back-end (one definition for the report, the figures and here)
ITERATION_UNITS = {
    "cpp": "accepted gain updates of Algorithm 3.1 (stabilize mode stops at the first iterate in the left "
           "half-plane, as the thesis counts)",
    "nelder-mead": "simplex iterations (accepted updates of the best vertex); bench.json files written before this "
                   "definition (rows without `iteration_unit`) count objective evaluations instead",
    "bfgs": "BFGS iterations (one line search each) plus gradient-sampling iterations",
    "casadi": "outer trust-region iterations, one NLP solve each, per start",
    "hybrid": "the iterations of the back-end it dispatched to (Nelder-Mead or BFGS)",
    "LMI (chapter 2)": "conic-solver iterations summed over the bisection's SDP solves (`solves` counts the solves)",
}


def _fmt(x: Any, digits: int = 4) -> str:
    if x is None:
        return "—"
    if isinstance(x, bool):
        return str(x)
    if isinstance(x, float):
        return f"{x:.{digits}g}"
    if isinstance(x, list):
        return f"[{len(x)} values]" if len(x) > 4 else "[" + ", ".join(_fmt(v) for v in x) + "]"
    if isinstance(x, dict):
        return ", ".join(f"{k}: {_fmt(v)}" for k, v in x.items())
    return str(x).replace("|", "\\|")


def spread(row: Mapping) -> str:
    """``min / median / max`` of a row's raw ``times`` (seconds); the median alone when only it was kept.

    Examples
    --------
    >>> spread({"times": [0.3, 0.1, 0.2]}), spread({"median_s": 0.5}), spread({})
    ('0.1 / 0.2 / 0.3', '0.5 (median only)', '—')
    """
    t = row.get("times")
    if isinstance(t, (list, tuple)) and t and all(isinstance(v, (int, float)) for v in t):
        return f"{min(t):.4g} / {statistics.median(t):.4g} / {max(t):.4g}"
    if row.get("median_s") is not None:
        return f"{row['median_s']:.4g} (median only)"
    return "—"


def _digits(col: str) -> int:
    """Significant digits of a column: a certified bound (``*_R``) or a percentage of one (``*_pct``) needs
    7, since orders and starts differ in the 5th-6th digit (``ch2_multistart``); everything else 4.

    >>> _digits("pipeline_R"), _digits("pipeline_pct"), _digits("cpu_s")
    (7, 7, 4)
    """
    return 7 if col.endswith(("_R", "_pct")) else 4


def _table(cols: list[str], rows: Iterable[list]) -> list[str]:
    out = ["| " + " | ".join(cols) + " |", "|" + "---|" * len(cols)]
    out += ["| " + " | ".join(_fmt(v, _digits(c)) if not isinstance(v, str) else v.replace("|", "\\|")
                              for c, v in zip(cols, r)) + " |"
            for r in rows]
    return out


def group_tables(rows: list[dict], skip: Iterable[str] = ()) -> list[str]:
    """One table per group of rows that carry the same keys; only defined columns; times as a spread."""
    skip = set(skip)
    groups: dict[tuple, list[dict]] = {}
    for r in rows:
        keys = tuple(k for k in r if k not in _HIDDEN and k not in skip and r.get(k) is not None)
        groups.setdefault(tuple(sorted(keys)), []).append(r)
    out: list[str] = []
    for keys, rs in groups.items():
        order: list[str] = []
        for r in rs:
            order += [k for k in r if k in keys and k not in order]
        first = [c for c in ("case", "method", "mode", "n") if c in order]
        cols = first + [c for c in order if c not in first]
        timed = any("times" in r or "median_s" in r for r in rs)
        head = cols + (["time [s] min / median / max"] if timed else [])
        out += _table(head, ([r.get(c) for c in cols] + ([spread(r)] if timed else []) for r in rs)) + [""]
    return out


def _stable(r: Mapping) -> bool:
    a = r.get("abscissa")
    return r.get("certificate") == "certified" and a is not None and a < 0


def peer_design_table(rows: list[dict], peer: str = "tdcpy") -> list[str]:
    """Side by side per problem: the peer against synth's best back-end; times only where both reached the goal.

    The goal is a certified stable closed loop (abscissa < 0 by the independent certificate).
    """
    cases = [r["case"] for r in rows if r.get("method") == peer]
    out = []
    for case in cases:
        p = next(r for r in rows if r.get("case") == case and r.get("method") == peer)
        mine = [r for r in rows if r.get("case") == case and r.get("method") not in (peer,)
                and not str(r.get("method", "")).startswith("summary") and "abscissa" in r]
        best = min((r for r in mine if _stable(r)), key=lambda r: (r["abscissa"], r.get("median_s", math.inf)),
                   default=None)
        if best is None and mine:
            best = min(mine, key=lambda r: r.get("abscissa") if r.get("abscissa") is not None else math.inf)
        ok_p, ok_s = _stable(p), best is not None and _stable(best)
        if best is None:
            note = str(p.get("note", "no synth row"))
            verdict = note if note.startswith("synth") else f"no synth row ({note})"
            ratio = "—"
        elif ok_p and ok_s:
            verdict = "both"
            tp, ts = p.get("median_s"), best.get("median_s")
            ratio = f"{ts / tp:.3g}" if tp and ts else "—"
        else:
            who = [n for n, ok in ((peer, ok_p), ("synth", ok_s)) if not ok]
            verdict, ratio = f"{' and '.join(who)} failed (no certified stable loop)", "not compared"
        out.append([case, p.get("abscissa"), spread(p), "—" if best is None else best.get("method"),
                    None if best is None else best.get("abscissa"), "—" if best is None else spread(best), verdict,
                    ratio])
    if not out:
        return []
    return _table(["problem", f"{peer} abscissa (certified)", f"{peer} time [s] min / median / max",
                   "synth best back-end", "its abscissa", "its time [s] min / median / max",
                   "goal reached (certified stable loop)", "time ratio synth / peer (medians; only if both)"],
                  out) + [""]


def peer_spectrum_table(rows: list[dict]) -> list[str]:
    """synth's spectral abscissa against tdscontrol, side by side: both errors, both times, the ratio."""
    peers = [r for r in rows if r.get("peer")]
    if not peers:
        return []
    out = []
    for r in peers:
        for key in sorted(k for k in r if k.startswith("tds ") and k.endswith(" median_s")):
            setting = key[len("tds "):-len(" median_s")]
            err_s, err_p = r.get("rel_err"), r.get(f"tds {setting} rel_err")
            both = err_s is not None and err_p is not None and err_s < 1e-6 and err_p < 1e-6
            ratio = r.get(f"ratio synth/tds {setting}")
            out.append([r.get("case"), r.get("n"), r.get("delays"), err_s, spread(r), setting, err_p,
                        f"{r[key]:.4g} (median only)", f"{ratio:.3g}" if both and ratio is not None else
                        "not compared (an error above 1e-6)"])
    return _table(["case", "n", "delays", "synth rel. error", "synth time [s] min / median / max",
                   "tdscontrol setting", "tdscontrol rel. error", "tdscontrol time [s]",
                   "ratio synth / tdscontrol (both accurate)"], out) + [
        "", "tdscontrol's times are medians only: bench.json kept no samples for the peer (its spread needs a "
            "new bench run with a runner that records them).", ""]


def ratio_by_n(rows: list[dict]) -> list[str]:
    """Per ``n``: how many systems, and the min / median / max of synth's CPU time over the peer's (``ratio``).

    The issue-21 bar is median and max at most 1.0 for every n.

    Examples
    --------
    >>> ratio_by_n([{"n": 2, "ratio": 0.5}, {"n": 2, "ratio": 1.5}, {"n": 1, "ratio": 0.25}])[2:]
    ['| 1 | 1 | 0.25 | 0.25 | 0.25 |', '| 2 | 2 | 0.5 | 1 | 1.5 |', '']
    """
    by: dict[int, list[float]] = {}
    for r in rows:
        if r.get("ratio") is not None and r.get("n") is not None:
            by.setdefault(int(r["n"]), []).append(float(r["ratio"]))
    body = [[n, len(v), min(v), statistics.median(v), max(v)] for n, v in sorted(by.items())]
    return _table(["n", "systems", "min", "median", "max"], body) + [""]


def profile_problems(rows: list[dict]) -> tuple[list[str], list[str], dict, dict]:
    """``(problems, solvers, time, gap)`` of the design benchmark for :func:`performance_profile`.

    ``time[p][s]`` is the median wall time when solver ``s`` *solved* problem ``p`` (certified, abscissa
    within :data:`GOAL_RTOL` of the best certified abscissa on ``p``), else ``inf``; ``gap[p][s]`` is
    ``(abscissa - best) / max(1, |best|)`` when certified, else ``inf``.
    """
    solvers = sorted({r["method"] for r in rows if r.get("method") and not r["method"].startswith("summary")
                      and r.get("median_s") is not None and "abscissa" in r})
    problems = [c for c in dict.fromkeys(r["case"] for r in rows)
                if sum(1 for r in rows if r["case"] == c and r.get("method") in solvers) >= 2]
    time, gap = {}, {}
    for p in problems:
        got = {r["method"]: r for r in rows if r["case"] == p and r.get("method") in solvers}
        cert = {s: r["abscissa"] for s, r in got.items() if r.get("certificate") == "certified"
                and r.get("abscissa") is not None}
        best = min(cert.values()) if cert else None
        time[p], gap[p] = {}, {}
        for s in solvers:
            if best is None or s not in cert:
                time[p][s] = gap[p][s] = math.inf
                continue
            g = (cert[s] - best) / max(1.0, abs(best))
            gap[p][s] = g
            time[p][s] = float(got[s]["median_s"]) if g <= GOAL_RTOL else math.inf
    return problems, solvers, time, gap


def performance_profile(measure: Mapping[str, Mapping[str, float]], taus: Iterable[float], *,
                        ratio: bool = True) -> dict[str, list[float]]:
    """Dolan--Moré profile: for each solver, the fraction of problems with performance within ``tau``.

    With ``ratio=True`` (times), ``r_ps = t_ps / min_s t_ps`` and ``rho_s(tau) = |{p : r_ps <= tau}| / |P|``;
    with ``ratio=False`` (objective gaps already relative to the best), ``rho_s(tau) = |{p : gap_ps <= tau}| / |P|``.
    A failure is ``inf``: it never counts as solved.

    Examples
    --------
    >>> t = {"p1": {"a": 1.0, "b": 2.0}, "p2": {"a": math.inf, "b": 3.0}}
    >>> performance_profile(t, [1.0, 2.0])
    {'a': [0.5, 0.5], 'b': [0.5, 1.0]}
    """
    taus = list(taus)
    solvers = sorted({s for m in measure.values() for s in m})
    out = {s: [] for s in solvers}
    for tau in taus:
        for s in solvers:
            hit = 0
            for p, m in measure.items():
                v = m.get(s, math.inf)
                if ratio:
                    best = min(m.values())
                    ok = math.isfinite(v) and math.isfinite(best) and v / best <= tau * (1 + 1e-12)
                else:
                    ok = math.isfinite(v) and v <= tau
                hit += ok
            out[s].append(hit / len(measure) if measure else 0.0)
    return out


def profile_figure(rows: list[dict], outdir: str | Path) -> tuple[str | None, dict]:
    """Draw the time and objective profiles of the design back-ends; return the file name and the data."""
    problems, solvers, time, gap = profile_problems(rows)
    if len(problems) < 2 or len(solvers) < 2:
        return None, {}
    import numpy as np

    from ..report.plotting import pyplot, save

    tau_t = list(np.logspace(0, 3, 200))
    tau_g = [0.0] + list(np.logspace(-12, 1, 200))
    data = {"problems": problems, "solvers": solvers, "tau_time": tau_t, "time": performance_profile(time, tau_t),
            "tau_gap": tau_g, "gap": performance_profile(gap, tau_g, ratio=False)}
    plt = pyplot()
    fig, (a1, a2) = plt.subplots(1, 2, figsize=(11, 4))
    for i, s in enumerate(solvers):
        ls = ("-", "--", "-.", ":")[i % 4]
        a1.step(tau_t, data["time"][s], where="post", ls=ls, label=s)
        a2.step([max(t, 1e-13) for t in tau_g], data["gap"][s], where="post", ls=ls, label=s)
    a1.set_xscale("log")
    a2.set_xscale("log")
    a1.set_xlabel("τ (time within a factor τ of the fastest solver that solved the problem)")
    a2.set_xlabel("τ (abscissa within τ·max(1, |best|) of the best certified abscissa)")
    for a in (a1, a2):
        a.set_ylabel(f"fraction of the {len(problems)} problems")
        a.set_ylim(0, 1.02)
        a.grid(alpha=0.3)
        a.legend(fontsize=7)
    a1.set_title(f"time profile (solved: certified and within {GOAL_RTOL:g} of the best abscissa; a failure "
                 f"never counts)", fontsize=8)
    a2.set_title("objective profile (uncertified = failure)", fontsize=8)
    fig.tight_layout()
    return save(fig, plt, Path(outdir), PROFILE_FIGURE), data


def _header(doc: Mapping, command: str) -> list[str]:
    m = doc.get("machine", {})
    pk = ", ".join(f"{k} {v}" for k, v in m.get("packages", {}).items() if v)
    blas = m.get("blas", {})
    from ..report.rows_delay import ITERATION

    return [
        "# synth benchmarks",
        "",
        f"- command: `{command}`; repeats: {doc.get('repeats')}{' (quick)' if doc.get('quick') else ''}; times "
        "are shown as min / median / max over the repeats",
        f"- machine: {m.get('cpu')}, {m.get('cores')} cores ({m.get('usable_cores')} usable), "
        f"Python {m.get('python')}, {m.get('platform')}",
        f"- BLAS: {blas.get('library')}; threads: "
        + ", ".join(f"{k}={blas.get(k)}" for k in ("OMP_NUM_THREADS", "OPENBLAS_NUM_THREADS", "MKL_NUM_THREADS")),
        f"- packages: {pk}",
        "- the machine is shared (2 cores, several jobs): absolute times are noisy; compare rows measured side by "
        "side in one run",
        "",
        f"**Definitions.** *Iteration* (as in the report and its figures): {ITERATION}; in minimize mode the count "
        "runs to convergence instead. Per back-end: "
        + " ".join(f"`{k}`: {v}." for k, v in ITERATION_UNITS.items())
        + " A *peer* comparison times two tools only where both reached the goal (a certified stable loop, or an "
          "abscissa accurate to 1e-6); otherwise the row says who failed.",
        "",
    ]


def render_markdown(doc: Mapping, *, command: str = "synth bench", outdir: str | Path | None = None) -> str:
    """The whole ``bench.md`` of a ``bench.json`` document (and the profile figure into ``outdir``)."""
    lines = _header(doc, command)
    secs = doc.get("seconds", {})
    for name, rows in doc.get("pieces", {}).items():
        lines += [f"## {name}", "", f"({secs.get(name, 0.0):.1f} s wall clock)", ""]
        if not rows:
            lines += ["No rows.", ""]
            continue
        if name == "ch3_peers":
            lines += ["**synth against tdcpy** (same problem, same start; every final loop certified by "
                      "`certify_delay_loop`):", ""] + peer_design_table(rows)
            fig = None
            if outdir is not None:
                fig, _ = profile_figure(rows, outdir)
            if fig:
                lines += [f"**Performance profiles of the back-ends** (Dolan--Moré; {len(profile_problems(rows)[0])} "
                          f"problems; a problem counts as solved only with a certified loop within {GOAL_RTOL:g} "
                          f"of the best abscissa):", "", f"![performance profiles]({fig})", ""]
            lines += ["**Every run** (one table per row shape):", ""]
            lines += group_tables([r for r in rows if not str(r.get("method", "")).startswith("summary")])
            continue
        if name == "spectrum":
            lines += ["**synth against tdscontrol** (same systems):", ""] + peer_spectrum_table(rows)
            lines += ["**Every run** (one table per row shape; the peer columns are in the table above):", ""]
            lines += group_tables(rows, skip=[k for r in rows for k in r if k.startswith(("tds ", "ratio "))]
                                  + ["peer", "load", "floor_median_s"])
            continue
        if name == "spectrum_one_delay":
            lines += ["**CPU time of synth over tdscontrol per call, per n** (`ratio`: below 1 synth is faster):",
                      ""] + ratio_by_n(rows) + ["**Every system:**", ""]
        lines += group_tables(rows)
    if doc.get("errors"):
        lines += ["## Failed pieces", ""] + [f"- `{n}`: {e}" for n, e in doc["errors"].items()] + [""]
    if not doc.get("pieces") and not doc.get("errors"):
        lines += ["No benchmark pieces found in synth/bench/.", ""]
    return "\n".join(lines)


def render_file(path: str | Path, outdir: str | Path | None = None) -> Path:
    """Re-render ``bench.md`` (and the profile figure) from an existing ``bench.json``."""
    path = Path(path)
    doc = json.loads(path.read_text())
    outdir = Path(outdir) if outdir is not None else path.parent
    outdir.mkdir(parents=True, exist_ok=True)
    md = outdir / "bench.md"
    md.write_text(render_markdown(doc, command=doc.get("command", "synth bench"), outdir=outdir))
    return md


def _main(argv: list[str] | None = None) -> int:
    import argparse

    ap = argparse.ArgumentParser(prog="python -m synth.bench.render", description=__doc__.splitlines()[0])
    ap.add_argument("bench_json")
    ap.add_argument("--out", default=None, help="directory of bench.md and the figure (default: beside the json)")
    a = ap.parse_args(argv)
    print(render_file(a.bench_json, a.out))
    return 0


if __name__ == "__main__":
    raise SystemExit(_main())
