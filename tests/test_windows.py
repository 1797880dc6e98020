"""stability_windows against analytic crossings (scalar; second order with stability switches) and scans."""

import numpy as np
import pytest
from numpy.testing import assert_allclose

import synth.verify.windows as win_mod
from synth import DelaySystem, rightmost_roots
from synth.errors import DimensionError, InvalidValueError
from synth.verify import Status
from synth.verify.windows import stability_windows


def abscissa(system):
    return rightmost_roots(system, count=2, certify=False).abscissa


def windows_from_crossings(n0, crossings, s_max):
    """Bookkeeping written out for the oracle: crossings = [(s, +-1)], pair moves by 2."""
    edges, cnt, out = [0.0], n0, []
    lo = 0.0
    for s, d in sorted(crossings) + [(s_max, 0)]:
        if cnt == 0 and s > lo:
            out.append((lo, s))
        cnt += 2 * d
        lo = s
    return out


@pytest.mark.parametrize("a, b, tau", [(0.5, -2.0, 1.0), (-1.0, -3.0, 0.5), (2.0, -2.1, 1.0)])
def test_scalar_window_is_the_analytic_margin(a, b, tau):
    """x' = a x + b x(t - s tau), a + b < 0 < |b| - |a|: stable exactly for s tau < arccos(-a/b)/sqrt(b^2-a^2)."""
    w = stability_windows(DelaySystem([[a]], [([[b]], tau)]), 10.0)
    t0 = np.arccos(-a / b) / np.sqrt(b * b - a * a)
    assert w.certificate.status is Status.CERTIFIED, w.certificate.message
    assert len(w.windows) == 1
    assert_allclose(w.windows[0], (0.0, t0 / tau), rtol=1e-10)
    assert all(c.direction == 1 for c in w.crossings)   # scalar: every crossing destabilizes


def test_scalar_always_stable_and_never_stable():
    assert stability_windows(DelaySystem([[-2.0]], [([[1.0]], 1.0)]), 5.0).windows == ((0.0, 5.0),)
    never = stability_windows(DelaySystem([[1.0]], [([[0.5]], 1.0)]), 5.0)
    assert never.windows == () and never.certificate.certified


def second_order(a, b, c):
    """x'' + a x' + b x + c x(t - s) = 0 in state space."""
    return DelaySystem([[0.0, 1.0], [-b, -a]], [([[0.0, 0.0], [-c, 0.0]], 1.0)])


def analytic_crossings(a, b, c, s_max):
    """lam = j w: w^4 + (a^2 - 2b) w^2 + b^2 - c^2 = 0, cos(w s) = (w^2 - b)/c, sin(w s) = a w / c.

    Direction (Cooke & van den Driessche 1986): crossings at the larger root w+ destabilize,
    at w- stabilize.
    """
    disc = (a * a - 2 * b) ** 2 - 4 * (b * b - c * c)
    roots = [(-(a * a - 2 * b) + sg * np.sqrt(disc)) / 2 for sg in (1, -1)] if disc >= 0 else []
    out = []
    for sg, w2 in zip((1, -1), roots):
        if w2 <= 0:
            continue
        w = np.sqrt(w2)
        th = np.arctan2(a * w / c, (w2 - b) / c) % (2 * np.pi)
        k = 0
        while (th + 2 * np.pi * k) / w <= s_max:
            out.append(((th + 2 * np.pi * k) / w, sg))
            k += 1
    return out


@pytest.mark.parametrize("a, b, c", [(-0.1, 4.0, -0.5), (-0.05, 4.0, 0.5), (-0.2, 2.0, 0.9), (0.3, 1.0, 0.8)])
def test_second_order_switches_against_analytic_formula(a, b, c):
    s_max = 12.0
    sys_ = second_order(a, b, c)
    n0 = int(np.sum(np.roots([1.0, a, b + c]).real > 0))
    want = windows_from_crossings(n0, analytic_crossings(a, b, c, s_max), s_max)
    w = stability_windows(sys_, s_max)
    assert w.certificate.certified, w.certificate.message
    assert len(w.windows) == len(want)
    assert_allclose(np.ravel(w.windows), np.ravel(want), rtol=1e-9, atol=1e-12)
    # brute force at the midpoints: stable inside every window, unstable between them
    for lo, hi in w.windows:
        assert abscissa(sys_.with_delays_scaled(0.5 * (lo + hi))) < 0
    for (_, hi), (lo, _) in zip(w.windows[:-1], w.windows[1:]):
        assert abscissa(sys_.with_delays_scaled(0.5 * (hi + lo))) > 0


def test_windows_away_from_zero_and_several_per_ray():
    w = stability_windows(second_order(-0.05, 4.0, -0.5), 12.0)
    assert w.counts[0] == 2 and w.windows[0][0] > 0      # unstable without delay
    assert len(w.windows) >= 3


def test_two_delays_sweep_against_scan():
    """x'' + a x' + b x + c x(t - s) + d x(t - 2 s) = 0: phase sweep vs an abscissa scan."""
    sys_ = DelaySystem([[0.0, 1.0], [-4.0, 0.1]], [([[0.0, 0.0], [0.5, 0.0]], 1.0), ([[0.0, 0.0], [0.1, 0.0]], 2.0)])
    s_max = 6.0
    w = stability_windows(sys_, s_max)
    assert w.method == "sweep" and w.certificate.certified, w.certificate.message
    grid = np.linspace(0.0, s_max, 241)[1:]
    stable = np.array([abscissa(sys_.with_delays_scaled(s)) < 0 for s in grid])
    inside = np.array([any(lo < s < hi for lo, hi in w.windows) for s in grid])
    near_end = np.array([min(abs(s - c.s) for c in w.crossings) < 0.03 for s in grid])
    assert np.array_equal(stable[~near_end], inside[~near_end])
    assert len(w.windows) >= 2 and w.windows[0][0] > 0
    for c in w.crossings:   # every end is a root on the axis
        lam = 1j * c.omega
        D = sys_.with_delays_scaled(c.s).char_matrix(lam)
        assert np.linalg.svd(D, compute_uv=False)[-1] < 1e-9


def test_flipped_direction_is_caught(monkeypatch):
    """Mutation: a sign error in the root sensitivity must not give a certified answer."""
    real = win_mod._direction
    monkeypatch.setattr(win_mod, "_direction", lambda *a: (-real(*a)[0], real(*a)[1]))
    w = stability_windows(second_order(-0.1, 4.0, -0.5), 12.0)
    assert not w.certificate.certified


def test_singular_and_bad_inputs():
    w = stability_windows(DelaySystem([[-1.0]], [([[1.0]], 1.0)]), 3.0)   # a + b = 0: root at 0
    assert w.windows == () and w.certificate.status is Status.FAILED
    ode = stability_windows(DelaySystem([[-1.0]]), 3.0)
    assert ode.windows == ((0.0, 3.0),) and ode.method == "ode"
    with pytest.raises(InvalidValueError, match="s_max"):
        stability_windows(DelaySystem([[-1.0]]), 0.0)
    with pytest.raises(DimensionError, match="A0 must have at least one row"):  # rejected when built
        stability_windows(DelaySystem(np.zeros((0, 0))), 1.0)
    with pytest.raises(InvalidValueError, match="DelaySystem"):
        stability_windows(np.eye(1), 1.0)


class _Deadline:
    """Turn a run that would not end into a failure (SIGALRM; issue 21: s_max = 1e12 never returned)."""

    def __init__(self, seconds):
        self.seconds = seconds

    def __enter__(self):
        import signal

        def _fire(signum, frame):
            raise TimeoutError(f"still running after {self.seconds} s")

        self._old = signal.signal(signal.SIGALRM, _fire)
        signal.setitimer(signal.ITIMER_REAL, self.seconds)

    def __exit__(self, *exc):
        import signal

        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, self._old)
        return False


def test_huge_s_max_is_refused_at_once_with_the_s_max_that_fits():
    """x' = 0.5 x - 2 x(t - s): crossings at s = (t0 + 2 pi k)/w, w = sqrt(3.75), t0 = arccos(0.25)/w."""
    sys_ = DelaySystem([[0.5]], [([[-2.0]], 1.0)])
    w0 = np.sqrt(3.75)
    t0 = np.arccos(0.25) / w0
    for s_max in (1e12, 1e5):
        with _Deadline(5.0), pytest.raises(InvalidValueError, match=r"s_max = .* more than max_crossings = 10000"):
            stability_windows(sys_, s_max)
    # with a small cap, the s_max the message names fits exactly: the cap-th crossing is its last
    with _Deadline(5.0), pytest.raises(InvalidValueError, match=r"gives 51 .* max_crossings = 50; s_max <= ") as e:
        stability_windows(sys_, t0 + 50 * 2 * np.pi / w0 + 0.01, max_crossings=50)
    s_fit = float(str(e.value).split("s_max <= ")[1].split(" ")[0])
    ok = stability_windows(sys_, s_fit, max_crossings=50)
    assert len(ok.crossings) == 50
    assert_allclose(ok.crossings[-1].s, t0 + 49 * 2 * np.pi / w0, rtol=1e-10)


def test_long_ray_lists_every_analytic_crossing_without_quadratic_cost():
    """s_max = 3000: the analytic count floor((s_max - t0) w / 2 pi) + 1 crossings, each at its closed form."""
    sys_ = DelaySystem([[0.5]], [([[-2.0]], 1.0)])
    w0 = np.sqrt(3.75)
    t0 = np.arccos(0.25) / w0
    s_max = 3000.0
    with _Deadline(4.0):   # the quadratic de-duplication took ~0.6 s here, ~6 s at s_max = 1e4
        w = stability_windows(sys_, s_max)
    n = int(np.floor((s_max - t0) * w0 / (2 * np.pi))) + 1
    assert len(w.crossings) == n
    assert_allclose([c.s for c in w.crossings], t0 + 2 * np.pi * np.arange(n) / w0, rtol=1e-9)
    assert w.windows[0] == (0.0, w.crossings[0].s)
