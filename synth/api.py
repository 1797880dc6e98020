"""Programmatic entry points: solve a problem, build plants from arrays or StateSpace.

* :func:`solve` -- problem (object or TOML path) -> certified
  :class:`~synth.design.base.ExampleResult`, dispatched by ``problem.kind``
  to ``synth/design/<chapter>/runner.py`` (``kind = "dde"``: :func:`analyze`).
* :func:`analyze` -- a ``kind = "dde"`` problem (a bare delay system) ->
  :func:`synth.verify.analyze_delay_system` packed as an ``ExampleResult``
  (no designs; the fact ``analysis``).
* :func:`uncertain_plant` -- ``x' = (A + r dA) x + (B + r dB) u`` from NumPy
  arrays or a python-control ``StateSpace``.
* :func:`delayed_plant` -- ``x' = A x + sum_k A_k x(t - h_k) + B u(t - tau_a)``
  measured as ``y = C x(t - tau_s)`` (optionally uncertain), likewise.

Examples
--------
A plant, a static gain placing the poles at -1, -2, and the Lemma 2.1
interval of ``b1 = -1 + r`` (thesis Example 2.1), checked by eigenvalues
just inside and just outside it:

>>> import numpy as np, synth
>>> from synth.api import uncertain_plant
>>> p = uncertain_plant([[1, -1], [1, 2]], [[-1], [-2]], dB=[[1], [0]])
>>> M0, M1 = synth.uncertain_closed_loop(p, synth.StaticGain([[-4 / 7, 23 / 7]]))
>>> r_min, r_max = synth.tolerable_bound(M0, M1)
>>> round(r_min, 4), round(r_max, 4)
(-5.25, 0.4516)
>>> abscissa = lambda r: np.linalg.eigvals(M0 + r * M1).real.max()
>>> bool(abscissa(0.999 * r_max) < 0 < abscissa(1.001 * r_max))
True
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np

from . import problems as _problems
from .errors import InvalidValueError, ProblemFileError
from .systems import DelayedFeedbackPlant, UncertainPlant, as_state_space

__all__ = ["solve", "analyze", "uncertain_plant", "delayed_plant", "result_failed", "uncertified_designs",
           "uncertified_points"]


def _as_problem(problem_or_path: Any):
    if isinstance(problem_or_path, _problems.Problem):
        return problem_or_path
    if isinstance(problem_or_path, (str, Path)):
        return _problems.load_problem(problem_or_path)
    raise InvalidValueError(
        f"problem must be a synth.Problem or the path of a TOML problem file; got {type(problem_or_path).__name__}"
    )


def solve(problem_or_path: Any, *, method: str | None = None, executor: Any = None, progress: bool = False,
          sweep: bool = True):
    """Synthesize and verify the controllers of one problem.

    Runs ``runner.run(problem, executor=executor, progress=progress)`` of the
    problem's chapter; every design of the result has passed the
    independent verifier.

    Parameters
    ----------
    problem_or_path : Problem or str or Path
        A :class:`~synth.problems.Problem` or a TOML problem file.
    method : str, optional
        Overrides ``synthesis.method``; only where the runner declares that option.
    executor : optional
        An executor from :mod:`synth.executors` (default: serial).
    progress : bool
        Show progress bars.
    sweep : bool
        Run the problem's sweep stage (default).  With False, a runner that has
        one (``runner.sweep_plan``) skips it, for a caller that runs the sweep
        points itself and attaches them with ``ExampleResult.with_sweep``.

    Returns
    -------
    ExampleResult

    Raises
    ------
    ProblemFileError
        Invalid file, or ``method`` given but not declared (or not allowed) by the runner.
    InvalidValueError
        ``problem_or_path`` is neither a problem nor a path.

    Examples
    --------
    >>> solve(42)
    Traceback (most recent call last):
    ...
    synth.errors.InvalidValueError: problem must be a synth.Problem or the path of a TOML problem file; got int
    """
    problem = _as_problem(problem_or_path)
    if problem.kind == "dde":
        if method is not None:
            raise ProblemFileError(f"{problem.path or problem.name}: kind 'dde' is an analysis; "
                                             f"it has no synthesis.method to override")
        return analyze(problem, progress=progress)
    if method is not None:
        problem = _problems.with_options(problem, method=method)
    runner = _problems.runner_for(problem.kind)
    if not sweep and hasattr(runner, "sweep_plan"):
        return runner.run(problem, executor=executor, progress=progress, sweep=False)
    return runner.run(problem, executor=executor, progress=progress)


def analyze(problem_or_path: Any, *, progress: bool = False):
    """Analyse the delay system of a ``kind = "dde"`` problem: roots, abscissa, margin, windows.

    Runs :func:`synth.verify.analyze_delay_system` with the problem's
    ``synthesis.s_max`` and ``synthesis.count``.

    Returns
    -------
    ExampleResult
        No designs; ``facts["analysis"]`` is the analysis as JSON (three
        certificates: abscissa, delay margin along the ray, stability
        windows); ``artifacts["analysis"]`` the :class:`~synth.verify.DelayAnalysis`.

    Raises
    ------
    ProblemFileError
        The problem is not of kind ``"dde"``.

    Examples
    --------
    >>> from synth.problems import problem_from_dict
    >>> p = problem_from_dict({"name": "d", "kind": "dde", "system": {"A0": [[2.0]],
    ...                        "delays": [{"tau": 0.3, "A": [[-2.1]]}]}})
    >>> a = analyze(p).facts["analysis"]
    >>> a["abscissa"]["status"], round(a["delay_margin"]["value"] * 0.3, 4), a["stability_windows"]["windows"][0][0]
    ('certified', 0.4839, 0.0)
    """
    import time

    from .design.base import ExampleResult
    from .verify import analyze_delay_system

    problem = _as_problem(problem_or_path)
    system = problem.system  # raises for other kinds
    t0 = time.perf_counter()
    res = analyze_delay_system(system, s_max=problem.synthesis["s_max"], count=problem.synthesis["count"])
    seconds = time.perf_counter() - t0
    if progress:
        print(f"[{problem.name}] analysis: {len(res.windows.windows)} stability window(s) ({seconds:.1f} s)",
              flush=True)
    return ExampleResult(name=problem.name, designs=[], facts={"analysis": res.to_json()},
                         artifacts={"analysis": res}, timings={"analysis": seconds}, problem=problem)


def result_failed(result: Any) -> bool:
    """Whether an ExampleResult reports a failure.

    A result failed when it holds no design from synth, or when one of its
    objectives (the synth records of one ``info["role"]``) has no verified
    design (certificate missing or not ``CERTIFIED``).  An uncertified record
    beside a certified one of the same role -- e.g. the larger-gain search of
    the gain-bound fallback, or the bare-stability maximal delay next to the
    certified one with a required decay -- is a finding, counted by
    :func:`uncertified_designs`; so are sweep points (:func:`uncertified_points`).

    Examples
    --------
    >>> from synth.design.base import ExampleResult
    >>> from synth.records import DesignRecord
    >>> result_failed(ExampleResult("x", designs=[DesignRecord("static", "thesis")]))
    True
    """
    if getattr(result.problem, "kind", None) == "dde":  # an analysis: failed unless every certificate decided
        from .report.front import analysis_ok

        return not analysis_ok(result.facts["analysis"])
    roles: dict = {}
    for d in result.designs:
        if d.source == "synth":
            roles.setdefault(d.info.get("role"), []).append(d.verified)
    return not roles or not all(any(v) for v in roles.values())


def uncertified_designs(result: Any) -> int:
    """Synth designs kept without a ``CERTIFIED`` certificate (findings beside a certified design of their role)."""
    return sum(1 for d in result.designs if d.source == "synth" and not d.verified)


def uncertified_points(result: Any) -> dict[str, int]:
    """``{sweep: number of points not verified}`` (only sweeps that have some)."""
    out = {}
    for name, pts in result.sweeps.items():
        k = sum(1 for p in pts if not p.verified)
        if k:
            out[name] = k
    return out


def uncertain_plant(sys_or_A: Any, B: Any = None, dA: Any = None, dB: Any = None) -> UncertainPlant:
    """``x' = (A + r dA) x + (B + r dB) u`` from arrays or a ``StateSpace``.

    Parameters
    ----------
    sys_or_A : StateSpace or (n, n) array_like
        A python-control ``StateSpace`` (its ``A``, ``B``; ``C``, ``D`` are
        ignored: state feedback) or the matrix ``A``.
    B : (n, m) array_like
        Required with an array ``A``; must be omitted with a ``StateSpace``.
    dA, dB : array_like, optional
        Directions of the uncertainty (at least one non-zero).

    Raises
    ------
    DimensionError, InvalidValueError
        Shapes or values that do not fit.

    Examples
    --------
    >>> p = uncertain_plant([[0, 1], [0, 0]], [[0], [1]], dA=[[0, 0], [1, 0]])
    >>> p.n, p.m
    (2, 1)
    """
    A, B = _pair(sys_or_A, B)
    return UncertainPlant(A=A, B=B, dA=dA, dB=dB)


def delayed_plant(sys_or_A: Any, B: Any = None, *, C: Any = None, tau_a: float = 0.0, tau_s: float = 0.0,
                  dA: Any = None, dB: Any = None, state_delays: Any = ()) -> DelayedFeedbackPlant:
    """``x' = A x + sum_k A_k x(t - h_k) + B u(t - tau_a)``, measured as ``y = C x(t - tau_s)``.

    Parameters
    ----------
    sys_or_A : StateSpace or (n, n) array_like or float
        A python-control ``StateSpace`` (its ``A``, ``B`` and ``C``; ``D`` must
        be zero), the matrix ``A`` or the scalar ``a``.
    B : array_like or float
        Required with an array/scalar ``A``; omitted with a ``StateSpace``.
    C : (p, n) array_like, optional
        Measurement matrix (default: a ``StateSpace``'s ``C``, else ``I``:
        state feedback).
    tau_a, tau_s : float
        Actuation and sensing delays, finite and ``>= 0`` (0: none).
    dA, dB : array_like, optional
        Directions of an affine uncertainty ``(A + r dA, B + r dB)``.
    state_delays : sequence of (A_k, h_k), optional
        Delayed state terms.

    Raises
    ------
    DimensionError, InvalidValueError
        Shapes or values that do not fit (the message names the matrix).

    Examples
    --------
    The thesis's scalar plant ``a = 2, b = 1`` with a static gain ``k = -2.1``
    and ``tau = tau_a + tau_s = 0.4``; the rightmost root equals the Lambert W
    value ``a + W0(b k tau e^{-a tau}) / tau``:

    >>> import numpy as np, synth
    >>> from scipy.special import lambertw
    >>> p = delayed_plant(2.0, 1.0, tau_a=0.2, tau_s=0.2)
    >>> loop = synth.delay_closed_loop(p, synth.StaticGain([[-2.1]]))
    >>> lam = 2.0 + lambertw(-2.1 * 0.4 * np.exp(-0.8)) / 0.4
    >>> bool(abs(synth.spectral_abscissa(loop) - lam.real) < 1e-8), bool(lam.real < 0)
    (True, True)

    Output feedback: a double integrator measuring its position only
    (``p = 1 < n = 2``):

    >>> delayed_plant([[0, 1], [0, 0]], [[0], [1]], C=[[1, 0]]).p
    1
    """
    if not hasattr(sys_or_A, "A") and B is not None and np.ndim(sys_or_A) == 0 and np.ndim(B) == 0:
        sys_or_A, B = [[sys_or_A]], [[B]]  # the thesis's scalar plant a, b
    if C is None and hasattr(sys_or_A, "A") and hasattr(sys_or_A, "C"):
        D = np.asarray(getattr(sys_or_A, "D", 0.0), dtype=float)
        if D.size and np.any(D):
            raise InvalidValueError("the StateSpace plant must be strictly proper (D = 0) for delayed_plant")
        C = sys_or_A.C
    A, B = _pair(sys_or_A, B)
    return DelayedFeedbackPlant(A, B, tau_a, tau_s, C=C, dA=dA, dB=dB, state_delays=state_delays)


def _pair(sys_or_A: Any, B: Any):
    if hasattr(sys_or_A, "A") and hasattr(sys_or_A, "B"):
        if B is not None:
            raise InvalidValueError("B must be omitted when the plant is given as a StateSpace object")
        return as_state_space(sys_or_A)
    if B is None:
        raise InvalidValueError("B is required when the plant is given as a matrix A")
    return as_state_space((sys_or_A, B))
