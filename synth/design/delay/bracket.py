"""The bracket search behind :func:`~.maxdelay.max_known_delay`.

Phase 1 finds a stable lower end (halving towards ``t_min``, then scanning
upwards); phase 2 grows ``t`` until a solve fails; phase 3 shrinks the
bracket by safeguarded regula falsi on ``f(t) = min_p alpha(p; t)`` (continuous
in ``t``) with warm starts from the last stable controller.  Optionally the
search continues above a closed window for further windows.  The design at
the final ``t`` is certified.

With ``SearchSettings.probe_scans`` the points of the upward scans (phase 1
above ``t_start``, and the scan for further windows) are *probes*: one local
run from the warm start (for Nelder-Mead: no restarts from seeds, a polish only
of a point already below zero).  Only a probe's yes/no enters the search (its
failures lie below the window it finds, or above a closed one), and every
bracket point keeps the full multistart.  Measured on the Fig. 3.14 sweep (14
points): the failing scan points were 190 of 352 solves and two thirds of the
CPU time, restarts and polish 63 % of their evaluations; each of the three
scan points that opened a window reached the target in the first run.

With ``SearchSettings.give_up`` the solves of phase 1 and of the scan for
further windows run with Nelder-Mead's ``give_up`` (:func:`give_up_options`): a
run that has stalled well above zero is abandoned and the solve counts as
failed.  Every solve abandons the restarts (seeds, random starts) that stall
above the best value so far: they would not be kept.  There only the failure is needed -- the warm start moves only on a
success, a failure below the lower end found is discarded, and a failed probe
bounds nothing -- except for the lowest failure above the lower end (the
bracket's upper end, whose value the secant step uses, and ``t_fail``): a
given-up solve whose value is asked for is redone in full from the same warm
start and seed (:meth:`BracketSearch.exact`), so that value is the one the full
solve gives.  Measured on the Fig. 3.14 sweep (14 points and their warm
retries, serial, on a loaded 2-core machine): failed phase-1 and scan solves
were 77 of its 108 CPU seconds; with ``give_up`` the sweep took 78 s (failed
probes 49 -> 15 s; most remaining phase-1 failures end below the polish level,
where no run is given up) and every record is identical but for the iteration
counts (as for Figs. 3.10 and 3.11, where no phase-1 solve fails and the
restarts given up save 1-3 % of the iterations).

Every solve also stops its restarts early (Nelder-Mead's ``patience``,
:data:`RESTART_PATIENCE`): after a seed or random restart that ran its course
and ended no better than the best value so far, the later ones are not tried.
Measured on the chapter-3 sweeps before the rule (every restart of every
solve recorded): no restart after such an idle one ever reached a negative
abscissa (one after an *abandoned* one did, in ex3_4's Fig. 3.10 sweep, hence an
abandoned run breaks the sequence), and the restarts skipped were 31 %, 21 %
and 27 % of the objective evaluations of ex3_6, ex3_5 and ex3_4.  It is a
heuristic, not a proof: the failures' values move by what the skipped restarts
would have improved, so the secant steps and the printed points may move in
their last digits (``synth reproduce --only ex3_4 ex3_5 ex3_5_swap ex3_6
mimo_input_delay --workers 1``: two Fig. 3.14 points, 0.447199 -> 0.44719 and
0.649954 -> 0.649953, every other printed value identical; 19 s less CPU of 103).
"""

from __future__ import annotations

import dataclasses
import time
from typing import Callable

import numpy as np

from ...controllers import ArtificialDelayController
from .loops import DelayRay, certify_design, closed_loop_at, search_abscissa
from .search_types import MaxDelayResult, MaxDelayStatus, SearchSettings
from .methods import HybridOptions, NelderMeadOptions, optimize
from .methods.registry import resolve_options

__all__ = ["BracketSearch", "give_up_options"]

#: Nelder-Mead's ``give_up`` level in phase 1 and the scans: this far above its polish level
GIVE_UP_MARGIN = 0.02
#: Nelder-Mead's ``patience`` in every solve of the search: the restarts stop after this many in a row
#: that ran their course and ended no better than the best so far (module docstring)
RESTART_PATIENCE = 1


class _Stop(Exception):
    """Raised inside the search when the step budget is used up."""


def probe_options(method: str, options):
    """The back-end options of a scan probe: ``options`` of ``method`` (resolved), for Nelder-Mead (and
    the hybrid's Nelder-Mead phase) without restarts and seeds, polishing only a point below zero.

    Examples
    --------
    >>> o = probe_options("nelder-mead", None)
    >>> o.restarts, o.use_seeds, o.polish_below, o.maxiter == NelderMeadOptions().maxiter
    (0, False, 0.0, True)
    >>> probe_options("hybrid", None).nelder_mead.restarts, probe_options("bfgs", None) is not None
    (0, True)
    """
    _, opts = resolve_options(method, options)
    if isinstance(opts, NelderMeadOptions):
        return dataclasses.replace(opts, restarts=0, use_seeds=False, polish_below=0.0)
    if isinstance(opts, HybridOptions):
        return dataclasses.replace(opts, nelder_mead=probe_options("nelder-mead", opts.nelder_mead))
    return opts


def give_up_options(method: str, options, lazy: bool = True):
    """``options`` of ``method`` (resolved) with Nelder-Mead's ``seeds_give_up`` and, if ``lazy``, its
    ``give_up`` at ``polish_below +`` :data:`GIVE_UP_MARGIN` (for the hybrid: its Nelder-Mead phase);
    None when ``method`` has no such options.

    Examples
    --------
    >>> give_up_options("nelder-mead", None).give_up, give_up_options("nelder-mead", probe_options("nelder-mead", None)).give_up
    (0.07, 0.02)
    >>> o = give_up_options("nelder-mead", None, lazy=False)
    >>> o.give_up, o.seeds_give_up, give_up_options("bfgs", None) is None
    (None, True, True)
    """
    _, opts = resolve_options(method, options)
    if isinstance(opts, NelderMeadOptions):
        level = max(opts.polish_below, 0.0) + GIVE_UP_MARGIN if lazy else None
        return dataclasses.replace(opts, give_up=level, seeds_give_up=True, patience=RESTART_PATIENCE)
    if isinstance(opts, HybridOptions):
        inner = give_up_options("nelder-mead", opts.nelder_mead, lazy)
        return dataclasses.replace(opts, nelder_mead=inner)
    return None


class BracketSearch:
    """State of one maximal-delay search (evaluations, best stable point, first failure)."""

    def __init__(self, plant, controller0, ray: DelayRay, s: SearchSettings,
                 progress: Callable[[dict], None] | None = None) -> None:
        self.plant, self.ray, self.s, self.progress = plant, ray, s, progress
        self.warm = controller0
        self.evals: list[dict] = []
        self.iterations = 0
        self.best: dict | None = None
        self.fail = (np.inf, np.nan)
        self.fail_index = -1
        #: evaluation index -> (delays, start controller, options, seed) of a given-up solve
        self.redo: dict[int, tuple] = {}
        #: given-up solves that the full solve then found stable (the give-up heuristic was wrong)
        self.give_up_misses = 0
        self.t0 = time.perf_counter()

    # -- one point -------------------------------------------------------------------------
    def _solve(self, delays, c0, options, seed):
        return optimize(self.plant.with_delays(delays[0], delays[1]), c0, method=self.s.method,
                        target=-self.s.early_stop, options=options, max_gain=self.s.max_gain,
                        free=self.s.free, seed=seed)

    def attempt(self, t: float, probe: bool = False, lazy: bool = False) -> bool:
        """Minimize at ``ray(t)`` from the warm start; True when the fast check finds it stable.

        ``probe`` (a scan point, with ``probe_scans``): the back-end runs with :func:`probe_options`.
        ``lazy`` (phase 1 and the window scan, with ``give_up``): the back-end may give up
        (:func:`give_up_options`); the failure's value is then left open (``abscissa`` None) until
        :meth:`exact` asks for it.
        """
        if len(self.evals) >= self.s.max_steps:
            raise _Stop
        delays = self.ray.at(t)
        c0 = self.warm.with_tau_c(delays[2]) if isinstance(self.warm, ArtificialDelayController) else self.warm
        options = probe_options(self.s.method, self.s.options) if probe and self.s.probe_scans else self.s.options
        seed = self.s.seed + len(self.evals)
        quick = give_up_options(self.s.method, options, lazy) if self.s.give_up else None
        out = self._solve(delays, c0, options if quick is None else quick, seed)
        self.iterations += out.iterations
        if out.gave_up:
            alpha, ok = None, False
            self.redo[len(self.evals)] = (delays, c0, options, seed)
        else:
            alpha = float(search_abscissa(closed_loop_at(self.plant, out.controller, delays)))
            ok = bool(alpha < -self.s.certify_tol)
        ev = {"t": t, "abscissa": alpha, "stable": ok, "iterations": int(out.iterations)}
        if out.gave_up:
            ev["given_up"] = True
        self.evals.append(ev)
        if self.progress is not None:
            self.progress(ev)
        if ok:
            if self.best is None or t > self.best["t"]:
                self.best = {"t": t, "controller": out.controller, "delays": delays}
            self.warm = out.controller
        elif t < self.fail[0]:
            self.fail = (t, alpha)
            self.fail_index = len(self.evals) - 1
        return ok

    def exact(self, i: int) -> float:
        """The abscissa of evaluation ``i``; a given-up solve is first redone in full (same warm start,
        options and seed as the original attempt, so the value the search would have had without
        ``give_up``).  Its iterations replace the given-up run's in :attr:`iterations`."""
        ev = self.evals[i]
        if i in self.redo:
            delays, c0, options, seed = self.redo.pop(i)
            out = self._solve(delays, c0, give_up_options(self.s.method, options, lazy=False) or options, seed)
            alpha = float(search_abscissa(closed_loop_at(self.plant, out.controller, delays)))
            if alpha < -self.s.certify_tol:
                self.give_up_misses += 1
            self.iterations += int(out.iterations) - ev["iterations"]
            ev.update(abscissa=alpha, iterations=int(out.iterations))
            if i == self.fail_index:
                self.fail = (self.fail[0], alpha)
        return ev["abscissa"]

    def above(self, t0: float) -> list[float]:
        """Scan points above ``t0``: geometric (``grow``) or linear (``scan_step``)."""
        s, out = self.s, []
        t = t0 + s.scan_step if s.scan_step else t0 * s.grow
        while t <= s.t_upper:
            out.append(t)
            t = t + s.scan_step if s.scan_step else t * s.grow
        return out

    # -- phases ----------------------------------------------------------------------------
    def lower_end(self) -> float | None:
        """Phase 1: a stable ``t``, halving towards ``t_min`` then (``scan_up``) scanning upwards."""
        s = self.s
        candidates, t = [s.t_start], s.t_start
        while t - s.t_min >= 2 * s.tol:
            t = 0.5 * (t + s.t_min)
            candidates.append(t)
        probes = len(candidates)
        if s.scan_up:
            candidates += self.above(s.t_start)
        for i, t in enumerate(candidates):
            if self.attempt(t, probe=i >= probes, lazy=True):
                return t
        return None

    def grow(self, lo: float, hi: float) -> tuple[float, float] | None:
        """Phase 2: grow ``lo`` until a failure; None when ``t_upper`` is still stable."""
        s = self.s
        while not np.isfinite(hi):
            if lo >= s.t_upper:
                return None
            t = min(lo * s.grow, s.t_upper) if lo > 0 else s.t_start
            if self.attempt(t):
                lo = t
            else:
                hi = t
        return lo, hi

    def _trial(self, lo, hi, f_of, last) -> float:
        """Secant root nudged by tol/3 towards the end that moved least recently, kept inside."""
        s, w = self.s, hi - lo
        f_lo, f_hi = f_of.get(lo, np.nan), f_of.get(hi, np.nan)
        if s.secant and np.isfinite(f_lo) and np.isfinite(f_hi) and f_hi > 0 > f_lo:
            est = lo + w * (-f_lo) / (f_hi - f_lo) + (s.tol / 3 if last == "lo" else -s.tol / 3)
            return min(max(est, lo + s.tol / 4), hi - s.tol / 4)
        return 0.5 * (lo + hi)

    def shrink(self, lo: float, hi: float) -> tuple[float, float]:
        """Phase 3: safeguarded regula falsi until ``hi - lo <= tol`` (bisect after a poor step)."""
        s = self.s
        for i, ev in enumerate(self.evals):
            if ev["t"] in (lo, hi) and ev["abscissa"] is None:
                self.exact(i)  # the secant step reads the values at the bracket's ends
        f_of = {ev["t"]: ev["abscissa"] for ev in self.evals}
        last = "lo"
        while hi - lo > s.tol:
            w = hi - lo
            mid = self._trial(lo, hi, f_of, last)
            ok = self.attempt(mid)
            f_of[mid] = self.evals[-1]["abscissa"]
            lo, hi, last = (mid, hi, "lo") if ok else (lo, mid, "hi")
            if s.secant and hi - lo > 0.5 * w and hi - lo > s.tol:
                mid = 0.5 * (lo + hi)
                ok = self.attempt(mid)
                f_of[mid] = self.evals[-1]["abscissa"]
                lo, hi = (mid, hi) if ok else (lo, mid)
        return lo, hi

    def next_window(self, hi: float) -> float | None:
        """A stable ``t`` above the failure ``hi`` (``windows_scan``), or None."""
        for t in self.above(hi):
            if self.attempt(t, probe=True, lazy=True):
                return t
        return None

    # -- driver ----------------------------------------------------------------------------
    def run(self) -> MaxDelayResult:
        windows: list[tuple] = []
        try:
            lo = self.lower_end()
            if lo is None:
                return self.finish(MaxDelayStatus.no_stable_start)
            self.fail = (np.inf, np.nan) if self.fail[0] < lo else self.fail  # failures below lo do not bound it
            hi = self.fail[0] if self.fail[0] > lo else np.inf
            while True:
                first = lo
                grown = self.grow(lo, hi)
                if grown is None:
                    return self.finish(MaxDelayStatus.not_bracketed, windows)
                lo, hi = self.shrink(*grown)
                windows.append((first, lo, hi))
                nxt = self.next_window(hi) if self.s.windows_scan else None
                if nxt is None:
                    break
                lo, hi, self.fail = nxt, np.inf, (np.inf, np.nan)
        except _Stop:
            return self.finish(MaxDelayStatus.max_steps, windows)
        return self.finish(MaxDelayStatus.converged, windows)

    def finish(self, status: MaxDelayStatus, windows=()) -> MaxDelayResult:
        """Certify the best design and assemble the result."""
        if self.fail[1] is None:
            self.exact(self.fail_index)  # t_fail's value (abscissa_fail)
        b = self.best
        cert, c, alpha = None, None, np.nan
        if b is not None:
            c = b["controller"]
            if isinstance(c, ArtificialDelayController):
                c = c.with_tau_c(b["delays"][2])
            cert = certify_design(self.plant, c, b["delays"], decay=self.s.certify_tol)
            alpha = np.nan if cert.value is None else cert.value
            if status is MaxDelayStatus.converged and not (cert.certified and cert.figures.get("stable")):
                status = MaxDelayStatus.not_certified
        t = np.nan if b is None else b["t"]
        delays = (np.nan,) * 3 if b is None else tuple(b["delays"])
        return MaxDelayResult(status, float(t), delays, c, float(alpha), cert, float(self.fail[0]),
                              float(self.fail[1]), self.s.tol, self.evals, self.iterations,
                              time.perf_counter() - self.t0, self.s.method, self.ray, tuple(windows), self.s.max_gain,
                              self.give_up_misses)
