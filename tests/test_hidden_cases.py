"""Issue 17's "Done when" on plants of this file only (none of the repository's examples).

* every registered objective of ``kind = "delay"`` runs from a problem file (``synth solve``) and from
  the API on a plant with n = 3, m = 2, p = 2 < n and zero delay;
* a MIMO plant with input and sensor delays (oracle: a time-domain simulation written here);
* a delay-free plant with dynamic output feedback whose optimum is known in closed form: the
  double integrator with y = x1 and a first-order controller with ``Ac = -3``, ``Cc = 1`` fixed,
  whose closed loop ``s^3 + 3 s^2 - Dc s - (3 Dc + Bc)`` has root sum -3, so its abscissa is >= -1,
  reached by the triple root ``(s + 1)^3`` (``Dc = -3``, ``Bc = 8``);
* an objective that cannot be met (the same loop asked for a decay 1.1 > 1) exits 2 with "not met";
* a biproper max-known-delay run;
* an empty search is "not met" and says why;
* the file's ``max_gain`` bounds every search and the outcome says when it was active;
* a delay-free design gets a delay margin along the input delay (oracle: the SISO crossing condition
  ``|L(jw)| = 1``, ``tau = arg(L(jw)) / w`` on a fine frequency grid);
* the chapter-2 runner is a dispatcher: the objective from the registry, then only the ``[thesis]``
  stages the table asks for.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import synth
from synth import cli
from synth.objectives import MARGINAL, MET, NOT_MET, get
from synth.problems import problem_from_dict
from synth.problems.options import structure_of

# n = 3, m = 2, p = 2: open-loop eigenvalues 0.93 and -0.07 +- 0.77j (unstable)
A3 = [[0.0, 1.0, 0.0], [-1.0, 0.5, 1.0], [0.5, 0.0, 0.3]]
B3 = [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]
C3 = [[1.0, 0.0, 0.0], [0.0, 0.0, 1.0]]
DB3 = [[0.0, 0.0], [2.0, 0.0], [0.0, 0.0]]

_OBJECTIVES = [
    ("stabilize", {"decay": 0.2}, False),
    ("min-abscissa", {}, False),
    ("max-known-delay", {"ray": [1.0, 0.0, 0.0], "t_start": 0.1, "tol": 0.05, "design_at_delays": False}, False),
    pytest.param("max-delay-margin", {"decay": 0.05, "max_evals": 100, "restarts": 0}, False, marks=pytest.mark.slow),
    pytest.param("max-uncertainty", {}, True, marks=pytest.mark.slow),  # ~8 s: 400 Lemma 2.1 evaluations
    ("max-robust-region", {"tau_bar": 0.05, "decay": 0.05}, True),
]


def _toml_value(v) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, str):
        return f'"{v}"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    return repr(float(v)) if isinstance(v, float) else repr(v)


def _write(tmp_path, name: str, plant: dict, synthesis: dict, delays: dict | None = None, fixed: dict | None = None):
    lines = [f'name = "{name}"', f'title = "{name}"', 'kind = "delay"', "", "[plant]"]
    lines += [f"{k} = {_toml_value(v)}" for k, v in plant.items()]
    if delays:
        lines += ["", "[delays]"] + [f"{k} = {_toml_value(v)}" for k, v in delays.items()]
    lines += ["", "[synthesis]"] + [f"{k} = {_toml_value(v)}" for k, v in synthesis.items()]
    if fixed:
        lines += ["", "[synthesis.fixed]"] + [f"{k} = {_toml_value(v)}" for k, v in fixed.items()]
    path = tmp_path / f"{name}.toml"
    path.write_text("\n".join(lines) + "\n")
    return path


def _cli(path, capsys):
    code = cli.main(["solve", str(path), "--no-progress"])
    out, err = capsys.readouterr()
    return code, out, err


def _cli_json(path, capsys):
    """``(exit code, the --json document)`` of ``synth solve``: one run gives the outcome and the designs."""
    import json

    code = cli.main(["solve", str(path), "--no-progress", "--json"])
    return code, json.loads(capsys.readouterr().out)


def _abscissa_of_loop(A, B, C, rec) -> float:
    """Eigenvalues of the delay-free closed loop, built here from the record's controller fields."""
    A, B, C = (np.asarray(M, dtype=float) for M in (A, B, C))
    c = rec.controller
    if "k" in c:
        return float(np.linalg.eigvals(A + B @ np.atleast_2d(c["k"]) @ C).real.max())
    Ac, Bc, Cc, Dc = (np.atleast_2d(np.asarray(c[k], dtype=float)) for k in ("Ac", "Bc", "Cc", "Dc"))
    M = np.block([[A + B @ Dc @ C, B @ Cc], [Bc @ C, Ac]])
    return float(np.linalg.eigvals(M).real.max())


# -- every objective, from a problem file and from the API, n = 3, m = 2, p = 2, no delay ------------------------


@pytest.mark.parametrize("objective, extra, uncertain", _OBJECTIVES)
def test_every_objective_from_a_file_and_from_the_api(objective, extra, uncertain, tmp_path, capsys):
    plant = {"A": A3, "B": B3, "C": C3, **({"dB": DB3} if uncertain else {})}
    synthesis = {"objective": objective, "structure": "static", "simulate": False, **extra}
    path = _write(tmp_path, "g3", plant, synthesis)
    code, out, _ = _cli(path, capsys)
    assert code in (0, 2) and f"outcome: {objective} " in out
    assert "structure: static: K (2x2) free (4 of 4 parameters)" in out
    pr = problem_from_dict({"name": "g3", "kind": "delay", "plant": plant, "synthesis": synthesis})
    assert (pr.plant.n, pr.plant.m, pr.plant.p, pr.plant.tau_a, pr.plant.tau_s) == (3, 2, 2, 0.0, 0.0)
    run = get(objective).run(pr, dict(pr.synthesis), structure_of(pr.synthesis))  # the API (synth.solve: the CLI)
    assert run.outcome.value in (MET, MARGINAL), run.outcome.reason  # marginal: max-uncertainty's cap R = 100
    assert code == (0 if run.outcome.value == MET else 2) and f"outcome: {objective} {run.outcome.value}" in out
    rec = run.records[0]
    K = rec.info["output_feedback"]["K"] if objective == "max-uncertainty" else rec.controller["k"]
    assert rec.verified and np.shape(K) == (2, 2)
    if objective in ("stabilize", "min-abscissa"):  # no delay: the loop's eigenvalues are the oracle
        assert math.isclose(_abscissa_of_loop(A3, B3, C3, rec), rec.values["spectral_abscissa"], abs_tol=1e-8)
    if objective == "max-uncertainty":  # Lemma 2.1 interval: stable just inside, unstable just outside (eigenvalues)
        A, B, dB, Kx = (np.asarray(M) for M in (A3, B3, DB3, np.asarray(K) @ np.asarray(C3)))
        for end, sign in ((rec.values["r_max"], 1.0), (rec.values["r_min"], 1.0)):
            if end is not None:
                assert np.linalg.eigvals(A + (B + 0.999 * end * dB) @ Kx).real.max() < 0
                assert np.linalg.eigvals(A + (B + 1.001 * end * dB) @ Kx).real.max() > 0
        assert rec.values["r_max"] is not None or rec.values["r_min"] is not None


# -- a MIMO plant with input and sensor delays -----------------------------------------------------------------


def _simulate_growth(A, BKC, tau, *, h=1e-3, T=30.0) -> float:
    """Growth rate of x' = A x + BKC x(t - tau) (history x = 1), by RK4 with the delayed term taken on the
    stored grid (``tau`` a multiple of ``h``): ``log(max |x| on [T - 2, T] / max |x| on [T/2 - 2, T/2]) / (T/2)``."""
    A, BKC = np.asarray(A, dtype=float), np.asarray(BKC, dtype=float)
    d = int(round(tau / h))
    N = int(round(T / h))
    x = np.zeros((N + 1, A.shape[0]))
    x[0] = 1.0

    def past(i):  # x at grid index i - d (constant history before 0)
        return x[max(i - d, 0)]

    for i in range(N):
        xd0, xd1 = past(i), past(i + 1)
        xdm = 0.5 * (xd0 + xd1)
        k1 = A @ x[i] + BKC @ xd0
        k2 = A @ (x[i] + 0.5 * h * k1) + BKC @ xdm
        k3 = A @ (x[i] + 0.5 * h * k2) + BKC @ xdm
        k4 = A @ (x[i] + h * k3) + BKC @ xd1
        x[i + 1] = x[i] + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    nrm = np.linalg.norm(x, axis=1)
    w = int(2.0 / h)
    late, mid = nrm[N - w:].max(), nrm[N // 2 - w:N // 2].max()
    return float(np.log(late / mid) / (T / 2))


def _root_count(M0, M1, tau, sigma, *, samples=200001) -> int:
    """Roots of det(s I - M0 - M1 e^{-s tau}) with Re s > sigma, by the winding number of the determinant
    along the rectangle [sigma, R] x [-R, R], R = |M0| + |M1| + 1 (no root of a retarded loop lies beyond)."""
    n = M0.shape[0]
    R = np.linalg.norm(M0, 2) + np.linalg.norm(M1, 2) + 1.0
    t = np.linspace(0.0, 1.0, samples)
    sides = [sigma + 1j * (-R + 2 * R * t), sigma + (R - sigma) * t + 1j * R,
             R + 1j * (R - 2 * R * t), R - (R - sigma) * t - 1j * R]
    z = np.concatenate(sides)  # clockwise: left side upwards first
    f = np.linalg.det(z[:, None, None] * np.eye(n) - M0 - M1 * np.exp(-z * tau)[:, None, None])
    turns = np.sum(np.diff(np.unwrap(np.angle(f)))) / (2 * np.pi)
    return int(round(-turns))  # the left side runs upwards: the contour is clockwise


def test_mimo_plant_with_input_and_sensor_delays_meets_its_decay(tmp_path, capsys):
    delays = {"tau_a": 0.15, "tau_s": 0.05}
    synthesis = {"objective": "stabilize", "structure": "static", "decay": 0.2, "simulate": False}
    path = _write(tmp_path, "io3", {"A": A3, "B": B3, "C": C3}, synthesis, delays)
    code, doc = _cli_json(path, capsys)
    assert code == 0 and doc["outcomes"][0]["value"] == MET
    rec = doc["designs"][0]
    assert rec["verified"] and rec["spectral_abscissa"] <= -0.2 and (rec["tau_a"], rec["tau_s"]) == (0.15, 0.05)
    assert rec["delay_margin"] > 0.2  # stable at its own loop delay 0.2, so the margin exceeds it
    rate = _simulate_growth(A3, np.asarray(B3) @ np.asarray(rec["k"]) @ np.asarray(C3), 0.2)
    assert rate < -0.2 + 0.02, rate  # the simulated decay matches the certified abscissa (within its oscillation)
    assert abs(rate - rec["spectral_abscissa"]) < 0.05, (rate, rec["spectral_abscissa"])


# -- a delay-free plant, dynamic output feedback, known optimum ------------------------------------------------

DI = {"A": [[0.0, 1.0], [0.0, 0.0]], "B": [[0.0], [1.0]], "C": [[1.0, 0.0]]}
DI_FIXED = {"Ac": [[-3.0]], "Cc": [[1.0]]}


def test_dynamic_output_feedback_reaches_the_known_optimum_minus_1(tmp_path, capsys):
    synthesis = {"objective": "min-abscissa", "structure": "dynamic", "order": 1, "simulate": False}
    res = synth.solve(_write(tmp_path, "di3", DI, synthesis, fixed=DI_FIXED))
    assert res.outcomes[0].value == MET
    rec = res.designs[0]
    assert rec.info["structure"]["free"] == ["Bc[0,0]", "Dc[0,0]"]
    alpha = rec.values["spectral_abscissa"]
    assert rec.verified and rec.controller["Ac"] == [[-3.0]] and rec.controller["Cc"] == [[1.0]]
    assert math.isclose(_abscissa_of_loop(DI["A"], DI["B"], DI["C"], rec), alpha, abs_tol=1e-8)
    assert -1.0 - 1e-9 <= alpha <= -0.99  # the optimum -1 (root sum -3) is a bound, and it is reached


def test_a_decay_beyond_the_known_optimum_cannot_be_met_and_exits_2(tmp_path, capsys):
    synthesis = {"objective": "stabilize", "structure": "dynamic", "order": 1, "decay": 1.1, "simulate": False}
    path = _write(tmp_path, "di4", DI, synthesis, fixed=DI_FIXED)
    code, out, err = _cli(path, capsys)
    assert code == 2 and "outcome: stabilize not met -- certified abscissa" in out
    assert "objective stabilize not met" in err
    alpha = float(out.split("outcome: stabilize not met -- certified abscissa ")[1].split()[0])
    assert -1.0 - 1e-4 <= alpha  # the bound -1 holds for the design it did find (printed to 4 digits)


# -- biproper max-known-delay, empty search -----------------------------------------------------------------

# x1' = x1 + x2, x2' = u, y = x1 (unstable, output feedback, one input)
P2 = {"A": [[1.0, 1.0], [0.0, 0.0]], "B": [[0.0], [1.0]], "C": [[1.0, 0.0]]}


@pytest.mark.slow
def test_biproper_max_known_delay_is_certified_and_its_roots_counted_here(tmp_path, capsys):
    synthesis = {"objective": "max-known-delay", "structure": "dynamic", "order": 1, "biproper": True,
                 "ray": [1.0, 0.0, 0.0], "t_start": 0.05, "tol": 0.02, "design_at_delays": False, "simulate": False}
    path = _write(tmp_path, "bp2", P2, synthesis, {"tau_a": 0.1})
    code, doc = _cli_json(path, capsys)
    assert code == 0 and doc["outcomes"][0]["value"] == MET
    recs = [d for d in doc["designs"] if d["role"] == "max-known-delay" and d["verified"]]
    assert recs, "a biproper run must return a certified design"
    rec = max(recs, key=lambda d: d["tau_max"])
    # static output feedback s^2 - s - k never stabilizes (root sum +1): the dynamic design is the only one
    assert rec["tau_max"] > 0.1 and rec["Dc"] != [[0.0]]
    # the loop at tau_max, built here: z' = Ac z + Bc y, u(t - tau) = Cc z(t - tau) + Dc y(t - tau); its roots
    # counted here by the argument principle: none right of the certified abscissa, some just left of it
    A, B, C = (np.asarray(P2[k]) for k in "ABC")
    Ac, Bc, Cc, Dc = (np.atleast_2d(rec[k]) for k in ("Ac", "Bc", "Cc", "Dc"))
    M0 = np.block([[A, np.zeros((2, 1))], [Bc @ C, Ac]])
    M1 = np.block([[B @ Dc @ C, B @ Cc], [np.zeros((1, 3))]])
    alpha, tau = rec["spectral_abscissa"], rec["tau_max"]
    assert alpha < 0
    assert _root_count(M0, M1, tau, alpha + 2e-4) == 0 and _root_count(M0, M1, tau, 0.0) == 0
    assert _root_count(M0, M1, tau, alpha - 2e-4) >= 1


def test_an_empty_search_is_not_met_and_says_why(tmp_path, capsys):
    # x1' = 0.4 x1 is neither controllable nor affected by u: no controller of any structure stabilizes it
    plant = {"A": [[0.4, 0.0, 0.0], [0.0, 0.0, 1.0], [0.0, -1.0, 0.0]], "B": [[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]]}
    synthesis = {"objective": "max-known-delay", "structure": "static", "ray": [1.0, 0.0, 0.0], "t_start": 0.1,
                 "design_at_delays": False, "simulate": False}
    path = _write(tmp_path, "empty3", plant, synthesis, {"tau_a": 0.1})
    code, out, _ = _cli(path, capsys)
    assert code == 2 and "outcome: max-known-delay not met -- the search found no stabilizing controller" in out


# -- max_gain bounds every search -------------------------------------------------------------------------


@pytest.mark.parametrize("objective", ["stabilize", "min-abscissa"])
def test_max_gain_bounds_the_search_and_the_outcome_says_it_was_active(objective, tmp_path, capsys):
    synthesis = {"objective": objective, "structure": "static", "decay": 5.0, "max_gain": 2.0, "simulate": False}
    path = _write(tmp_path, "cap3", {"A": A3, "B": B3}, synthesis)  # state feedback
    code, out, _ = _cli(path, capsys)
    res = synth.solve(path)
    rec = res.designs[0]
    assert np.max(np.abs(rec.controller["k"])) <= 2.0 + 1e-9  # every gain inside the file's box
    if objective == "stabilize":  # a decay of 5 needs gains beyond 2
        assert code == 2 and "outcome: stabilize not met" in out
        assert "max_gain = 2 is active" in res.outcomes[0].reason
    else:  # min-abscissa is met (abscissa < 0) inside the box; the bound is not mentioned
        assert code == 0 and "max_gain" not in res.outcomes[0].reason


def test_max_gain_not_given_keeps_the_searches_own_boxes(tmp_path):
    synthesis = {"objective": "stabilize", "structure": "static", "decay": 5.0, "simulate": False}
    res = synth.solve(_write(tmp_path, "nocap3", {"A": A3, "B": B3}, synthesis))
    assert res.outcomes[0].value == MET and np.max(np.abs(res.designs[0].controller["k"])) > 2.0


# -- the delay margin of a delay-free design ------------------------------------------------------------------


def _siso_margin_oracle(A, B, C, rec) -> float:
    """Delay margin of the SISO loop 1 - L(s) e^{-s tau} = 0 with L = C(s) P(s) (u = C(s) y): the smallest
    ``tau = (arg L(jw) mod 2 pi) / w`` over the gain crossings ``|L(jw)| = 1`` (grid plus bisection)."""
    A, B, C = (np.asarray(M, dtype=float) for M in (A, B, C))
    c = rec.controller
    Ac, Bc, Cc, Dc = (np.atleast_2d(np.asarray(c[k], dtype=float)) for k in ("Ac", "Bc", "Cc", "Dc"))

    def L(w):
        s = 1j * w
        P = (C @ np.linalg.solve(s * np.eye(A.shape[0]) - A, B))[0, 0]
        K = (Dc + Cc @ np.linalg.solve(s * np.eye(Ac.shape[0]) - Ac, Bc))[0, 0]
        return K * P

    ws = np.logspace(-3, 3, 20001)
    g = np.array([abs(L(w)) - 1.0 for w in ws])
    taus = []
    for i in np.nonzero(np.sign(g[:-1]) != np.sign(g[1:]))[0]:
        lo, hi = ws[i], ws[i + 1]
        for _ in range(60):
            mid = 0.5 * (lo + hi)
            if np.sign(abs(L(mid)) - 1.0) == np.sign(g[i]):
                lo = mid
            else:
                hi = mid
        w = 0.5 * (lo + hi)
        taus.append((np.angle(L(w)) % (2 * np.pi)) / w)  # 1 = L e^{-jw tau}: w tau = arg L (mod 2 pi)
    return min(taus)


def test_a_delay_free_design_gets_its_delay_margin_along_the_input_delay(tmp_path):
    synthesis = {"objective": "stabilize", "structure": "dynamic", "order": 1, "decay": 0.3, "simulate": False}
    res = synth.solve(_write(tmp_path, "dm2", P2, synthesis))
    rec = res.designs[0]
    assert rec.verified and rec.values["tau_total"] == 0.0
    m = rec.values["delay_margin"]
    assert m is not None and m == rec.values["delay_margin_scaled"]
    assert math.isclose(m, _siso_margin_oracle(P2["A"], P2["B"], P2["C"], rec), rel_tol=1e-5)
    assert "input delay" in rec.info["margin_direction"]


# -- the chapter-2 runner is a dispatcher ----------------------------------------------------------------------

# x' = A x + (B + r dB) u: the input vanishes at r = -2, so no controller tolerates |r| >= 2 (sup 2)
_U = {"A": [[0.0, 1.0], [2.0, -1.0]], "B": [[0.0], [1.0]], "dB": [[0.0], [0.5]]}
_U_OPTS = {"orders": [1], "starts": 1, "static_starts": 1, "static_maxfev": 100, "max_rounds": 2, "ladder": [10.0],
           "p_max": 100.0, "rounding_samples": 5}


def test_uncertain_runner_runs_the_objective_and_no_thesis_stage_without_a_table(monkeypatch):
    from synth.design.uncertain import thesis

    monkeypatch.setattr(thesis, "rounding_sensitivity", lambda *a, **k: pytest.fail("a thesis stage ran"))
    res = synth.solve(problem_from_dict({"name": "u2", "kind": "uncertain", "plant": _U, "synthesis": _U_OPTS}))
    assert [d.info["role"] for d in res.designs] == ["best-static", "quadratic", "dynamic"]
    assert all(d.info["objective"] == "max-uncertainty" and d.verified for d in res.designs)
    (out,) = res.outcomes
    assert out.value == MET and "dynamic, order 1" in out.reason
    best = max(d.values["symmetric_bound"] for d in res.designs)
    assert 1.99 < best <= 2.0 + 1e-9  # approaches the supremum 2 (the input vanishes at r = -2), never above
    assert math.isclose(res.facts["supremum"]["all_lti"]["value"], 2.0, rel_tol=1e-6)


def test_uncertain_runner_adds_the_printed_designs_and_passes_them_as_starts(monkeypatch):
    from synth.design.uncertain import search

    seen = {}
    real = search.design_max_uncertainty

    def spy(problem, o, **kw):
        seen.update(kw)
        return real(problem, o, **kw)

    monkeypatch.setattr(search, "design_max_uncertainty", spy)
    printed = {"family": "dynamic", "source": "thesis", "order": 1, "Ac": [[-5.0]], "Bc": [[1.0, 1.0]],
               "Cc": [[1.0]], "Dc": [[-4.0, -3.0]]}
    pr = problem_from_dict({"name": "u3", "kind": "uncertain", "plant": _U, "synthesis": _U_OPTS,
                            "thesis": {"designs": [printed]}})
    res = synth.solve(pr)
    roles = [d.info["role"] for d in res.designs]
    assert roles == ["best-static", "quadratic", "thesis-printed", "dynamic"]
    assert [c.order for c in seen["starts"]] == [1] and seen["starts"][0].Ac.tolist() == [[-5.0]]
    assert res.designs[2].source == "thesis" and "rounding" in res.designs[2].info
    assert "objective" not in res.designs[2].info  # a comparison, not a design of the objective


def test_max_uncertainty_at_the_search_cap_of_a_delay_file_is_marginal():
    from synth.objectives.max_uncertainty import R_CAP
    from synth.records import DesignRecord
    from synth.verify.certificate import Certificate, Status

    def rec(R):
        cert = Certificate("uncertain-interval", Status.CERTIFIED, R, "eigenvalues just inside and outside", {})
        return DesignRecord("static", "synth", {"order": 0}, {"r_min": None, "r_max": R, "symmetric_bound": R},
                            cert, {"role": "best-static"})

    judge = get("max-uncertainty").judge
    assert judge([rec(1.2 * R_CAP)], {}, {}).value == MARGINAL  # a delay-kind file has no r_cap option
    assert judge([rec(0.5 * R_CAP)], {}, {}).value == MET
    assert judge([], {}, {}).value == NOT_MET


@pytest.mark.parametrize("plant, synthesis, delays, words", [
    ({"A": A3, "B": B3, "dB": DB3}, {"objective": "max-uncertainty", "structure": "static"}, {"tau_a": 0.1},
     "delays.tau_a = 0.1"),
    ({"A": A3, "B": B3}, {"objective": "max-uncertainty", "structure": "static"}, None, "[plant] dA or dB"),
    ({"A": A3, "B": B3, "dB": DB3}, {"objective": "max-uncertainty", "structure": "artificial-delay", "order": 2},
     None, "synthesis.structure"),
    ({"A": A3, "B": B3}, {"objective": "stabilize", "max_gain": -1.0}, None, "max_gain"),
])
def test_bad_input_exits_1_naming_the_field(plant, synthesis, delays, words, tmp_path, capsys):
    code, _, err = _cli(_write(tmp_path, "bad3", plant, {**synthesis, "simulate": False}, delays), capsys)
    assert code == 1 and words in err, err


def test_max_gain_bounds_the_robust_region_search(tmp_path, capsys):
    synthesis = {"objective": "max-robust-region", "structure": "static", "tau_bar": 0.05, "decay": 0.05,
                 "max_gain": 0.8, "simulate": False}
    code, doc = _cli_json(_write(tmp_path, "rr3", {"A": A3, "B": B3, "C": C3, "dB": DB3}, synthesis), capsys)
    rec = doc["designs"][0]
    assert np.max(np.abs(rec["k"])) <= 0.8 + 1e-12, rec["k"]
    assert code == (0 if doc["outcomes"][0]["value"] == MET else 2)
    if doc["outcomes"][0]["value"] != MET:
        assert "max_gain = 0.8" in doc["outcomes"][0]["reason"]


def test_start_gains_outside_max_gain_exit_1_naming_the_field(tmp_path, capsys):
    synthesis = {"objective": "stabilize", "structure": "static", "max_gain": 2.0, "start_gains": [3.0, 0.0, 0.0, 0.0],
                 "simulate": False}
    code, _, err = _cli(_write(tmp_path, "sg3", {"A": A3, "B": B3, "C": C3}, synthesis), capsys)
    assert code == 1 and "synthesis.start_gains must lie within max_gain = 2" in err, err
