"""Fresh random battery: does a default call ever return a wrong abscissa silently?

``python -m synth.bench.spectrum_battery [count] [first_seed]`` draws ``count``
(default 1000) random retarded systems, ``n = 1..12`` and ``1..3`` delays in
three families (scaled normal; entries ``U(-3, 3)`` with delays 0.05..3, the
sparse regime for ``n >= 8``; near-marginal), calls the default
``spectral_abscissa`` and checks every value returned *without* an
:class:`~synth.errors.UncertifiedWarning` against an independent oracle: a
fine-sampled argument principle on the full boundary (``numpy.linalg.det``,
plain bisection to phase steps <= pi/8; no code shared with
:mod:`synth.spectrum`) that must find no root in ``Re > alpha + eps`` and
one in ``Re > alpha - eps``, ``eps = 1e-6 (1 + |alpha|)``.  As a ``synth
bench`` piece it runs a small battery (``quick``: 12 systems, else 60).
"""

from __future__ import annotations

import math
import sys
import time
import warnings

import numpy as np

from ..errors import UncertifiedWarning
from ..spectrum import spectral_abscissa
from ..systems import DelaySystem

__all__ = ["run", "battery", "battery_system", "roots_right_of"]


def battery_system(seed: int) -> DelaySystem:
    """Seeded system of the battery (``n = 1 + seed % 12``, ``1 + (seed // 12) % 3`` delays)."""
    rng = np.random.default_rng(10_000 + seed)
    n, K, family = 1 + seed % 12, 1 + (seed // 12) % 3, (seed // 36) % 3
    if family == 0:
        A0 = rng.standard_normal((n, n)) / np.sqrt(n) - rng.uniform(0, 2) * np.eye(n)
        terms = [(rng.standard_normal((n, n)) / np.sqrt(n * K), float(rng.uniform(0.1, 1.5))) for _ in range(K)]
    elif family == 1:
        A0 = rng.uniform(-3, 3, (n, n))
        terms = [(rng.uniform(-3, 3, (n, n)), float(np.exp(rng.uniform(np.log(0.05), np.log(3.0)))))
                 for _ in range(K)]
    else:
        A0 = rng.standard_normal((n, n)) - 2.0 * np.eye(n)
        terms = [(rng.standard_normal((n, n)) * 1.5 / np.sqrt(K), float(rng.uniform(0.2, 1.0))) for _ in range(K)]
    return DelaySystem(A0, terms)


def _det(system: DelaySystem, z: np.ndarray) -> np.ndarray:
    D = z[:, None, None] * np.eye(system.n) - system.A0
    for A, t in zip(system.matrices, system.delays):
        D = D - np.exp(-z * t)[:, None, None] * A
    return np.linalg.det(D)


def roots_right_of(system: DelaySystem, x: float, budget: int = 400_000) -> int | None:
    """Roots with ``Re > x`` by a fine-sampled full-contour argument principle (None: unresolved)."""
    R = float(np.linalg.norm(system.A0, 2)) + sum(
        float(np.linalg.norm(A, 2)) * math.exp(-x * t) for A, t in zip(system.matrices, system.delays))
    X, Y = max(x, R) + 1.0, R + 1.0
    c = [x - 1j * Y, X - 1j * Y, X + 1j * Y, x + 1j * Y, x - 1j * Y]
    h = min(0.05, 0.1 / max(system.delays, default=1.0))
    z = np.concatenate([np.linspace(a, b, max(16, int(abs(b - a) / h)), endpoint=False) for a, b in zip(c, c[1:])]
                       + [np.array([c[0]])])
    f = _det(system, z)
    while True:
        bad = np.flatnonzero(np.abs(np.angle(f[1:] / f[:-1])) > np.pi / 8)
        if bad.size == 0:
            return int(round(np.sum(np.angle(f[1:] / f[:-1])) / (2 * np.pi)))
        if z.size + bad.size > budget or np.min(np.abs(z[bad + 1] - z[bad])) < 1e-12 * (1 + abs(x)):
            return None
        mid = 0.5 * (z[bad] + z[bad + 1])
        z, f = np.insert(z, bad + 1, mid), np.insert(f, bad + 1, _det(system, mid))


def battery(count: int = 1000, first: int = 0) -> dict:
    """Check ``count`` systems; returns the tallies (``wrong_silent`` must be 0)."""
    tally = {"systems": 0, "ok": 0, "warned": 0, "wrong_silent": 0, "oracle_unresolved": 0, "seconds": 0.0,
             "wrong_seeds": [], "max_call_s": 0.0}
    t_all = time.perf_counter()
    for seed in range(first, first + count):
        s = battery_system(seed)
        t0 = time.perf_counter()
        with warnings.catch_warnings(record=True) as w:
            warnings.simplefilter("always", UncertifiedWarning)
            alpha = spectral_abscissa(s)
        tally["max_call_s"] = max(tally["max_call_s"], time.perf_counter() - t0)
        tally["systems"] += 1
        if any(issubclass(x.category, UncertifiedWarning) for x in w):
            tally["warned"] += 1
            continue
        eps = 1e-6 * (1.0 + abs(alpha))
        above, below = roots_right_of(s, alpha + eps), roots_right_of(s, alpha - eps)
        if above is None or below is None:
            tally["oracle_unresolved"] += 1
        elif above == 0 and below >= 1:
            tally["ok"] += 1
        else:
            tally["wrong_silent"] += 1
            tally["wrong_seeds"].append(seed)
    tally["seconds"] = time.perf_counter() - t_all
    return tally


def run(repeats: int = 1, quick: bool = False) -> list[dict]:
    """``synth bench`` piece: one row with the tallies of a small fresh battery.

    Examples
    --------
    >>> run(quick=True)[0]["wrong_silent"]
    0
    """
    t = battery(12 if quick else 60, first=5000)
    return [{"case": f"random battery n=1..12, 1-3 delays ({t['systems']} systems)", "method": "spectral_abscissa",
             **{k: v for k, v in t.items() if k != "wrong_seeds"}}]


if __name__ == "__main__":  # pragma: no cover
    args = [int(a) for a in sys.argv[1:]]
    print(battery(*args))
