"""Mutation-found gaps in engines/hertz/fast.py (issue 27 item 1): the near-zero-speed fallback at a
gravity other than the reference's default 9.81 and with an HIC window other than 15 ms. Oracle: the
test's own scipy ODE of m x'' = m g - k x^1.5 (events at 10 %, 90 % and the peak) and a brute-force
HIC over every pair of a densely sampled ODE pulse."""
from __future__ import annotations

import numpy as np
import pytest

from tests.helpers import hertz_pulse_ode

from hertz_head_drop.engines.hertz.fast import hertz_metrics

G0 = 9.81   # the g unit of the metrics


def _pulse(m, k, v0, g, n=2):
    """The ODE's contact pulse (tests/helpers.hertz_pulse_ode): peak time, 10 %/90 % rise times and
    a(t) (g) on n samples over the pulse."""
    return hertz_pulse_ode(m, k, v0, g, n)


def _hic_brute(t, a_g, window_s):
    """max over every sample pair (t1 < t2, t2 - t1 <= window) of (t2 - t1) (mean a)^2.5 (trapezoid)."""
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (a_g[1:] + a_g[:-1]) * np.diff(t))])
    best = 0.0
    for i in range(len(t) - 1):
        j = np.arange(i + 1, len(t))
        j = j[t[j] - t[i] <= window_s + 1e-15]
        dt = t[j] - t[i]
        best = max(best, float(np.max(dt * (np.maximum(cum[j] - cum[i], 0) / dt) ** 2.5)))
    return best


@pytest.mark.parametrize("g", [0.5, 3.71, 24.8])   # not the reference's default 9.81; 0.5 < 1 m/s^2
@pytest.mark.parametrize("window_s", [0.015, 0.036])
def test_fallback_at_another_gravity_and_window_against_the_ode(g, window_s):
    m, k = 0.6, 3.0e5
    v0 = 0.2 * np.sqrt(g * (m * g / k) ** (2 / 3))      # a tiny impact speed: 1 - 2.5 g/A < 0.05
    ode = _pulse(m, k, v0, g)
    assert 1 - 2.5 * g / ode["A"] < 0.05, "the case must take the per-case fallback"
    assert 2 * ode["tpk"] > 0.015, "the pulse must be longer than the 15 ms window, so the window matters"
    fast = {q: float(v) for q, v in hertz_metrics(m, k, v0, g, window_s=window_s).items()}
    assert fast["peak_accel_g"] == pytest.approx(ode["A"] / G0, rel=1e-9)
    assert fast["time_to_peak_ms"] == pytest.approx(ode["tpk"] * 1e3, rel=1e-9)
    assert fast["max_compression_mm"] == pytest.approx(ode["d"] * 1e3, rel=1e-9)
    rise_ms = (ode["t90"] - ode["t10"]) * 1e3
    assert fast["loading_jerk_g_per_ms"] == pytest.approx(0.8 * ode["A"] / G0 / rise_ms, rel=1e-5)
    # the oracle's grid puts 1200 steps in the window, so its pairs span the window exactly; the code's
    # 4001 samples over the pulse do not, and its window falls short by up to one step (tau/4000):
    # measured (g, window): 8.4e-5 (0.5, 15 ms), 2.0e-4 (3.71, 15 ms), 1.1e-5 (24.8, 15 ms), <= 2.7e-6 at
    # 36 ms; the tolerance is twice the worst. Taking the default 15 ms window for 36 ms moves HIC by 9 %.
    n = int(round(2 * ode["tpk"] / (window_s / 1200))) + 1
    fine = _pulse(m, k, v0, g, n)
    assert fast["hic15"] == pytest.approx(_hic_brute(fine["t"], fine["a_g"], window_s), rel=4e-4)


@pytest.mark.parametrize("arg, name", [(0, "mass_kg"), (1, "stiffness_N_per_m1p5"), (2, "v0_mps")])
def test_each_bad_input_is_named_with_its_first_three_values(arg, name):
    """The message names the input and lists its first three bad values (0 is bad: > 0 is required),
    words and values written here (mutation survivors of the 2026-12-18 timeout re-run)."""
    args = [np.full(5, 1.0), np.full(5, 1e5), np.full(5, 2.0)]
    args[arg] = np.array([1.0, 0.0, -2.0, np.inf, -3.0])
    with pytest.raises(ValueError) as e:
        hertz_metrics(*args, 9.81)
    assert str(e.value) == f"hertz fast: {name} must be finite and > 0, got [0.0, -2.0, inf]; fix the input"


def test_a_bad_gravity_lists_its_first_three_bad_values():
    """g >= 0 is allowed (0 is Eq. 1); negative and non-finite values are listed, three at most."""
    g = np.array([0.0, 0.5, -1.0, np.nan, -2.0, -3.0])
    with pytest.raises(ValueError) as e:
        hertz_metrics(1.0, 1e5, 2.0, g)
    assert str(e.value) == "hertz fast: gravity_mps2 must be finite and >= 0, got [-1.0, nan, -2.0]"
    assert np.all(np.isfinite(hertz_metrics(1.0, 1e5, 2.0, np.array([0.0, 0.5]))["hic15"]))


def test_scene_metrics_keeps_gravity_during_contact_by_default():
    """scene_metrics(scene) is the gravity-kept drop (its documented default): the peak of the
    tests' own ODE with the scene's g, which differs from the g = 0 one by more than the tolerance."""
    from hertz_head_drop.engines.hertz.fast import scene_metrics
    from hertz_head_drop.scenes import registry
    s = registry.drop("neonate", "hard_foam", 0.3)
    with_g, no_g = (hertz_pulse_ode(s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps, g, 2)["A"] / G0
                    for g in (s.gravity_mps2, 0.0))
    got = scene_metrics(s)
    assert got == scene_metrics(s, contact_gravity=True)
    assert got["peak_accel_g"] == pytest.approx(with_g, rel=1e-10)
    assert abs(with_g / no_g - 1) > 1e-4
