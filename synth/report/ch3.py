"""Chapter-3 report section: ``render(result, outdir) -> (markdown, figures)``.

Per example: the thesis-vs-synth table (only with a ``[thesis]`` table), the
results of each objective the runner ran (``min-abscissa``,
``max-known-delay``, ``max-delay-margin``, ``lmi``), the certified designs
with both notions of tolerable delay labelled apart, the back-ends compared
at the file's delays, and the figures of :mod:`.ch3_figures` (drawn from the
runner's cached artifacts; nothing is recomputed here).  Wall-clock seconds
are not shown: they go to ``timings.json``, so that the report is a
function of the inputs.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from . import ch3_figures as F
from .claims import compare
from .outcomes import outcome_lines
from .compare import MARGINAL_DECAY
from .fmt import section_rows  # the claims live on the front page
from .fmt import num, table as _table
from ..verify.delay_bound import bound_source

__all__ = ["render", "objective_lines"]

_DM = "delay margin (gains fixed, every loop delay in [0, margin]; notion ii)"
_TM = "maximal tolerable delay (known delay, gains re-tuned; notion i)"


def _fmt(x: Any) -> str:
    if isinstance(x, list):
        return "[" + ", ".join(_fmt(v) for v in x) + "]"
    return num(x, 4)


def _gains(c: dict) -> str:
    if "k" in c:
        return f"K = {_fmt(c['k'])}"
    if "a_c" in c:
        return f"a_c = {_fmt(c['a_c'])}, b_c = {_fmt(c['b_c'])}"
    return ", ".join(f"{k} = {_fmt(c[k])}" for k in ("Ac", "Bc", "Cc", "Dc") if k in c)


def _total(rec) -> float:
    return float(rec.controller.get("tau_a", 0.0)) + float(rec.controller.get("tau_s", 0.0))


def _cert(rec) -> str:
    return rec.certificate.status.value if rec.certificate is not None else "none"


def _by(result, role):
    return [d for d in result.designs if d.info.get("role") == role]


def _min_abscissa(result) -> list[str]:
    out = []
    for d in _by(result, "min-abscissa") + _by(result, "stabilize"):
        if d.info.get("comparison"):
            continue
        a = d.values.get("spectral_abscissa")
        marg = " -- marginal: a decay rate near zero" if a is not None and abs(a) < MARGINAL_DECAY else ""
        out.append(f"- **{d.info.get('role')}** ({d.info.get('method')}): {d.family} controller at τa = "
                   f"{num(d.controller.get('tau_a'))}, τs = {num(d.controller.get('tau_s'))}, τc = "
                   f"{num(d.controller.get('tau_c'))}: certified spectral abscissa {num(a, 4)} ({_cert(d)}){marg}; "
                   f"{_gains(d.controller)}.")
    return out


def _max_known(result) -> list[str]:
    out = []
    for d in _by(result, "max-known-delay"):
        dec = d.info.get("required_decay") or 0.0
        crit = f"abscissa ≤ -{num(dec)}" if dec else "abscissa < 0"
        fb = (f"; largest gains needed the fallback gain bound {num(d.info.get('gain_bound'), 3)}"
              if d.info.get("gain_fallback") else "")
        dm = d.values.get("delay_margin")
        if dm is not None and dm < _total(d) * (1 - 1e-6):
            fb += (f". Its delay margin is {num(dm, 4)} < {num(_total(d), 4)}: stable at its design delay but not "
                   f"at every smaller one (a stability window away from zero delay)")
        out.append(f"- **max-known-delay** ({crit}, gain bound {num(d.info.get('gain_bound'), 3)}): the search ends "
                   f"at ray parameter t = {num(d.values.get('tau_max'))} (total loop delay τa + τs = "
                   f"{num(_total(d))}) and failed at {num(d.info.get('t_fail'))}; the design there has abscissa "
                   f"{num(d.values.get('spectral_abscissa'), 3)}, certificate **{_cert(d)}**; "
                   f"{_gains(d.controller)}{fb}.")
    return out


def _bound_phrase(b, pct) -> str:
    if not b.get("applies"):
        return f"; no bound over all LTI controllers applies ({b.get('reason')})"
    if b.get("value") == "inf":
        return "; the plant is open-loop stable (no finite bound)"
    head = f" = {pct:.1f} % of" if pct is not None else "; "
    why = bound_source(b)
    return f"{head} the {b.get('label')} {num(b.get('value'))} ({why}; synth.verify.delay_bound)"


def _max_margin(result) -> list[str]:
    out = []
    sup = (result.facts.get("static_supremum") or {}).get("supremum_total_delay")
    for d in _by(result, "max-delay-margin"):
        m, lim = d.values.get("delay_margin"), d.info.get("fundamental_limit")
        pct = f" = {100 * m / lim:.1f} % of the supremum 2/a = {num(lim)} over all LTI controllers" \
            if m and lim else ""
        b = d.info.get("delay_margin_bound")
        if b and not lim:  # the bound of synth.verify.delay_bound (several poles, or why none applies)
            pct = _bound_phrase(b, d.info.get("percent_of_bound"))
        st = f"; static feedback cannot exceed 1/a = {num(sup)}" if sup else ""
        out.append(f"- **max-delay-margin** ({d.info.get('method')}, parameters bounded by "
                   f"{num(d.info.get('max_gain'))}): certified delay margin {num(m, 5)} ({_cert(d)}){pct}{st}. "
                   f"Required decay: abscissa ≤ -{num(d.info.get('required_decay'))} for every loop delay in "
                   f"[0, {num((1 - (d.info.get('margin_frac') or 0)) * (m or 0), 4)}], reached "
                   f"{num(d.info.get('decay_achieved'), 4)}; the search started at margin "
                   f"{num(d.info.get('start_margin'), 4)}; {_gains(d.controller)}.")
    return out


def _lmi(result) -> list[str]:
    out = []
    fact = result.facts.get("lmi_delay") or {}
    for d in _by(result, "lmi"):
        out.append(f"- **LMI baseline** ({d.info.get('method')}): a static gain certified at delay "
                   f"{num(d.values.get('tau_max'))} (abscissa {num(d.values.get('spectral_abscissa'), 3)}, "
                   f"{_cert(d)}); the exact static supremum is {num(fact.get('exact_limit'))}."
                   + (f" The design (gain, delay, abscissa, margin) is {d.info['certified_digits']['design']}."
                      if "design" in d.info.get("certified_digits", {}) else ""))
    return out


def objective_lines(result) -> list[str]:
    """One line per objective result of the runner (no comparison: synth's numbers and certificates)."""
    return _min_abscissa(result) + _max_known(result) + _max_margin(result) + _lmi(result)


def _margin(v) -> Any:
    """A delay margin cell: 0 means the loop is unstable already at zero loop delay."""
    return "0 (unstable at zero loop delay)" if v == 0 else v


def _design_rows(result) -> list:
    """One row per design; the back-ends' runs from the same start are the back-end table's rows, not here."""
    rows = []
    for d in result.designs:
        if d.info.get("comparison"):
            continue
        v = d.values
        rows.append([d.source, d.family, d.info.get("reading", d.info.get("role", "")), _gains(d.controller),
                     d.controller.get("tau_a"), d.controller.get("tau_s"), d.controller.get("tau_c"),
                     v.get("spectral_abscissa"), _margin(v.get("delay_margin")), _margin(v.get("delay_margin_scaled")),
                     _cert(d)])
    return rows


def _zero_delay_note(result) -> list[str]:
    """What a delay-free design's margin scales (the records' ``info["margin_direction"]``), once."""
    notes = sorted({d.info["margin_direction"] for d in result.designs if d.info.get("margin_direction")})
    return [f"Margins of the delay-free designs: {n}." for n in notes] + ([""] if notes else [])


def _backend_rows(result) -> list:
    hist = result.artifacts.get("histories") or {}
    return [[k, h.get("method"), h.get("iterations"), h.get("status"), h.get("certified_abscissa"),
             (h.get("certificate") or {}).get("status")] for k, h in sorted(hist.items()) if k != "design"]


def _sweep_table(pts) -> str:
    return _table(["value", "family", "certificate", "τ_max", "failed at", "gains", "abscissa", "margin (τc held)",
                   "margin (τc scaled)"],
                  [[p.info.get("sweep_value"), p.family, _cert(p), p.values.get("tau_max"), p.info.get("t_fail"),
                    _gains(p.controller), p.values.get("spectral_abscissa"), _margin(p.values.get("delay_margin")),
                    _margin(p.values.get("delay_margin_scaled"))]
                   for p in sorted(pts, key=lambda p: (p.family, p.info.get("sweep_value", 0)))])


def _figures(result, outdir: Path) -> tuple[list[str], list[str]]:
    figs, md = [], []
    for fn in (F.roots_figure, F.history_figure, F.search_figure, F.simulation_figure, F.margin_figure):
        f, text = fn(result, outdir)
        if f:
            figs.append(f)
            md += [f"![{f}]({f})", ""]
        if text:
            md += [text, ""]
    for name, pts in result.sweeps.items():
        f = F.sweep_figure(result, name, pts, outdir)
        figs.append(f)
        md += [f"![{f}]({f})", "", _sweep_table(pts), ""]
        if name == "fig3_11_swap":
            md += ["Each point must equal the ex3_5 fig3_11 point at the same value (the closed loop depends on "
                   "τa + τs and τc only): the point-by-point rows 'τc = τa symmetry' are built across examples "
                   "from results.json and listed in the summary table.", ""]
    return figs, md


def render(result, outdir: Path) -> tuple[str, list[str]]:
    """Markdown section and figure files (relative to ``outdir``) of one chapter-3 example.

    Parameters
    ----------
    result : ExampleResult
        From :func:`synth.design.delay.runner.run` (records, facts, cached artifacts).
    outdir : pathlib.Path
        Figures are written here (created if missing).

    Returns
    -------
    markdown : str
    figures : list of str
        File names relative to ``outdir``.
    """
    outdir = Path(outdir)
    outdir.mkdir(parents=True, exist_ok=True)
    problem = result.problem
    title = getattr(problem, "title", result.name) if problem else result.name
    md = [f"### {result.name}: {title}", "",
          f"Two notions, never compared with each other: **τ_max** = {_TM}; **margin** = {_DM}, "
          "reported as a total loop delay τa + τs with the artificial delay τc *held* at its design value "
          "and *scaled* with the loop delays.", ""]
    delays = {"tau_a": getattr(problem.plant, "tau_a", 0.0), "tau_s": getattr(problem.plant, "tau_s", 0.0),
              "tau_c": getattr(problem, "tau_c", 0.0)} if problem else {}
    rows = compare("delay", getattr(problem, "thesis", None), result.designs, result.sweeps, result.facts, delays)
    md += section_rows(rows)
    md += outcome_lines(result)
    lines = objective_lines(result)
    if lines:
        md += ["**Results by objective** (certified numbers; the certificate of each design is in the table "
               "below)", ""] + lines + [""]
    if result.designs:
        md += ["**Designs** (certificate: argument-principle root counts of the closed loop)", "",
               _table(["source", "family", "reading / role", "gains", "τa", "τs", "τc", "abscissa",
                       "margin (τc held)", "margin (τc scaled)", "certificate"], _design_rows(result)), ""]
        md += _zero_delay_note(result)
    backends = _backend_rows(result)
    if backends:
        from .rows_delay import ITERATION

        md += [f"**Back-ends at the file's delays** (same start; minimize mode: counts run to convergence, "
               f"stabilize mode: to the first iterate in the left half-plane; {ITERATION}; wall-clock seconds are "
               f"in `timings.json`)", "",
               _table(["back-end", "method", "iterations", "stop", "certified abscissa", "certificate"], backends),
               ""]
    figs, fig_md = _figures(result, outdir)
    return "\n".join(md + fig_md), figs
