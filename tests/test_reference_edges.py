"""Edges of the Hertz reference and the metrics that the headline claims do not reach: the
gravity root at low and high impact speed, the energy integral along the gravity history,
input errors word for word, and HIC / jerk / contact-interval corner cases. Each expected value
is computed here independently: a polished polynomial root, the energy balance, a brute-force
loop written in the test, or a hand-built pulse."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hertz_head_drop.engines.base import Trajectory
from hertz_head_drop.engines.hertz import HertzEngine, history_gravity, max_compression, peaks, peaks_gravity
from hertz_head_drop.engines.metrics import contact_interval, hic, metrics
from hertz_head_drop.scenes import G_MPS2, registry

# (m kg, k N/m^1.5, v0 m/s, g m/s^2): a 1 cm drop (gravity ~ the impact term), the neonate
# at 0.15 m, a stiff head at 5 m, and the neonate under Mars gravity
GRAVITY_CASES = [(0.534, 0.1779e6, 0.3, 9.81), (0.534, 0.1779e6, math.sqrt(2 * 9.81 * 0.15), 9.81),
                 (1.61, 2.15e6, 9.9, 9.81), (0.534, 0.1779e6, 1.2, 3.71)]


def _root_by_newton(km, v0, g):
    """d of (2/5) km d^2.5 - g d - v0^2/2 = 0, as d = u^2 with u the positive real root of the
    quintic 0.4 km u^5 - g u^2 - v0^2/2 (numpy's companion-matrix roots), polished by Newton
    steps on the quintic: an algorithm independent of the code's bracketed Brent root."""
    r = np.roots([0.4 * km, 0.0, 0.0, -g, 0.0, -0.5 * v0 ** 2])
    u = max(float(z.real) for z in r if abs(z.imag) < 1e-9 * abs(z) and z.real > 0)
    for _ in range(4):
        u -= (0.4 * km * u ** 5 - g * u ** 2 - 0.5 * v0 ** 2) / (2.0 * km * u ** 4 - 2 * g * u)
    return u * u


@pytest.mark.parametrize("m,k,v0,g", GRAVITY_CASES)
def test_gravity_max_compression_is_the_energy_balance_root(m, k, v0, g):
    """To 1e-14 relative: both are double-precision roots of a simple root (the code asks Brent
    for 4 eps); a bracket that misses the root raises, and Brent's default absolute xtol
    (2e-12 m) alone would allow ~1e-9 of a 2-10 mm compression."""
    d = float(peaks_gravity(m, k, v0, g).max_compression_m)
    assert d == pytest.approx(_root_by_newton(k / m, v0, g), rel=1e-14, abs=0)


def test_gravity_is_9_81_by_default_and_the_peaks_broadcast():
    m, k, v0, _ = GRAVITY_CASES[1]
    assert float(peaks_gravity(m, k, v0).max_compression_m) == pytest.approx(_root_by_newton(k / m, v0, 9.81), rel=1e-14)
    v = np.array([[0.5, 1.0, 2.0]])
    ms = np.array([[0.4], [0.8]])                     # (2, 1) x (1, 3) -> (2, 3)
    p = peaks_gravity(ms, k, v)
    assert p.max_compression_m.shape == (2, 3) and p.contact_gravity is True
    for i in range(2):
        for j in range(3):
            d = _root_by_newton(k / ms[i, 0], v[0, j], 9.81)
            assert p.max_compression_m[i, j] == pytest.approx(d, rel=1e-14)
            assert p.peak_force_N[i, j] == pytest.approx(k * d ** 1.5, rel=1e-13)
            assert p.peak_accel_mps2[i, j] == pytest.approx(k * d ** 1.5 / ms[i, 0], rel=1e-13)
    assert np.all(p.pulse_width_s == 2 * p.time_to_peak_s)   # the unloading half mirrors the loading half


@pytest.mark.parametrize("m,k,v0,g", GRAVITY_CASES)
def test_gravity_history_keeps_the_energy_integral(m, k, v0, g):
    """Along the whole contact, v^2 = v0^2 + 2 g x - (4/5) (k/m) x^2.5 (energy conservation of
    m x'' = m g - k x^1.5). Tolerance 1e-10 of v0^2: DOP853 at rtol 1e-12 holds it to ~1e-12; an
    integration tolerance loosened to 1 m/s on v breaks it by orders of magnitude more."""
    p = peaks_gravity(m, k, v0, g)
    t = np.linspace(0.0, float(p.pulse_width_s), 401)
    x, v, a = history_gravity(m, k, v0, g, t)
    resid = v ** 2 - v0 ** 2 - 2 * g * x + 0.8 * (k / m) * np.clip(x, 0, None) ** 2.5
    assert np.max(np.abs(resid)) / v0 ** 2 < 1e-10, np.max(np.abs(resid)) / v0 ** 2
    assert x[200] == pytest.approx(float(p.max_compression_m), rel=1e-10)    # apex at the mid sample
    assert v[0] == pytest.approx(v0, rel=1e-15) and v[-1] == pytest.approx(-v0, rel=1e-9)


@pytest.mark.parametrize("call,name,bad", [
    (lambda: peaks(-1.0, 1e5, 1.0), "mass_kg", "[-1.0]"),
    (lambda: peaks_gravity(1.0, 0.0, 1.0), "stiffness_N_per_m1p5", "[0.0]"),
    (lambda: max_compression(1.0, 1e5, np.nan), "v0_mps", "[nan]"),
    (lambda: peaks(np.array([1.0, -2.0, 3.0, -4.0, np.inf, -6.0]), 1e5, 1.0), "mass_kg", "[-2.0, -4.0, inf]"),
    (lambda: history_gravity(1.0, 1e5, -1.0, 9.81, [0.0]), "v0_mps", "[-1.0]"),
])
def test_bad_hertz_inputs_are_named_with_their_values(call, name, bad):
    """The message names the argument and shows (up to three of) the offending values."""
    with pytest.raises(ValueError) as e:
        call()
    assert str(e.value) == f"hertz: {name} must be finite and > 0, got {bad}"


def test_engine_info_holds_the_gravity_peaks():
    s = registry.drop("neonate", "aluminium", 0.3)
    tr = HertzEngine().simulate(s)
    d = _root_by_newton(s.stiffness_N_per_m1p5 / s.mass_kg, s.v0_mps, 9.81)
    ex = tr.info["exact"]
    assert set(ex) == {"max_compression_m", "peak_force_N", "peak_accel_mps2", "pulse_width_s", "time_to_peak_s"}
    assert ex["max_compression_m"] == pytest.approx(d, rel=1e-14)
    assert ex["peak_force_N"] == pytest.approx(s.stiffness_N_per_m1p5 * d ** 1.5, rel=1e-13)
    assert ex["pulse_width_s"] == pytest.approx(2 * ex["time_to_peak_s"], rel=1e-15) and tr.t_s[-1] == ex["pulse_width_s"]
    assert tr.info["stiffness_N_per_m1p5"] == s.stiffness_N_per_m1p5 and tr.info["v0_mps"] == s.v0_mps
    assert len(tr.t_s) == 2001 and len(HertzEngine(n_samples=100).simulate(s).t_s) == 101   # odd: the apex is a sample


# ------------------------------------------------------------------------------------- metrics
def _brute_hic(t, a, window):
    """Every sample pair (i < j, t_j - t_i <= window), trapezoid integral: the definition."""
    a = np.clip(a, 0, None)
    best = 0.0
    for i in range(len(t) - 1):
        integral = 0.0
        for j in range(i + 1, len(t)):
            if t[j] - t[i] > window * (1 + 1e-12):
                break
            integral += 0.5 * (a[j] + a[j - 1]) * (t[j] - t[j - 1])
            best = max(best, (t[j] - t[i]) * (integral / (t[j] - t[i])) ** 2.5)
    return best


def test_hic_of_two_samples_and_of_one():
    """Two samples 1 ms apart, 0 and 100 g: the only window is the pair, mean 50 g, so
    HIC = 1e-3 x 50^2.5. One sample: no window, HIC 0."""
    assert hic(np.array([0.0, 1e-3]), np.array([0.0, 100.0])) == pytest.approx(1e-3 * 50 ** 2.5, rel=1e-12)
    assert hic(np.array([0.0, 1e-3]), np.array([100.0, 0.0])) == pytest.approx(1e-3 * 50 ** 2.5, rel=1e-12)
    assert hic(np.array([0.5]), np.array([80.0])) == 0.0
    from hertz_head_drop.engines.metrics import _hic_loop      # the brute-force check of hic holds it too
    assert _hic_loop(np.array([0.0, 1e-3]), np.array([0.0, 100.0])) == pytest.approx(1e-3 * 50 ** 2.5, rel=1e-12)


def test_hic_when_the_best_window_ends_on_an_isolated_last_spike():
    """A 30 g plateau, a gap, then one 400 g sample as the last nonzero one: the best 15 ms
    window reaches the spike, so a search that stops short of the last nonzero sample (or of the
    last start index) gives less. Against the test's own brute force over every pair."""
    t = np.round(np.arange(0, 0.030 + 1e-9, 2.5e-4), 12)
    a = np.where((t >= 0.004) & (t <= 0.010), 30.0, 0.0)
    a[t == 0.0125] = 400.0
    want = _brute_hic(t, a, 0.015)
    assert want > _brute_hic(t[t < 0.0125], a[t < 0.0125], 0.015) * 1.5     # the spike matters
    assert hic(t, a, 0.015) == pytest.approx(want, rel=1e-12)
    spike_at_end = np.zeros(9)
    spike_at_end[-1] = 200.0
    ts = np.arange(9) * 1e-3
    assert hic(ts, spike_at_end) == pytest.approx(_brute_hic(ts, spike_at_end, 0.015), rel=1e-12)


def _tri(t_ms, x_mm, a_g):
    t = np.asarray(t_ms, float) * 1e-3
    z = np.zeros_like(t)
    a = np.asarray(a_g, float) * G_MPS2
    return Trajectory(t, np.asarray(x_mm, float) * 1e-3, z, a, a, 1.0, "synthetic", "tri", True)


def test_jerk_of_a_coarse_monotonic_edge_is_interpolated():
    """Rising edge sampled at 0, 1, 2, 3 ms with 0, 40, 80, 100 g (peak 100 g): 10 % (10 g) is
    crossed at 0.25 ms and 90 % (90 g) at 2.5 ms by linear interpolation, so the jerk is
    80 g / 2.25 ms. Three rising samples (0, 60, 100 g) are enough for a jerk: 10 g at 1/6 ms,
    90 g at 1.75 ms. A flat step (0, 40, 40, 80, 100 g) is interpolated too: 0.25 and 3.5 ms."""
    m = metrics(_tri([-1, 0, 1, 2, 3, 4, 5], [-1, 0, 1, 2, 3, 1, -1], [0, 0, 40, 80, 100, 50, 0]))
    assert m["peak_accel_g"] == 100.0 and m["time_to_peak_ms"] == pytest.approx(3.0, rel=1e-12)
    assert m["loading_jerk_g_per_ms"] == pytest.approx(80.0 / 2.25, rel=1e-12)
    m3 = metrics(_tri([-1, 0, 1, 2, 3, 4], [-1, 0, 1, 2, 1, -1], [0, 0, 60, 100, 50, 0]))
    assert m3["loading_jerk_g_per_ms"] == pytest.approx(80.0 / (1.75 - 1 / 6), rel=1e-12)
    flat = metrics(_tri([-1, 0, 1, 2, 3, 4, 5, 6], [-1, 0, 1, 2, 3, 4, 1, -1], [0, 0, 40, 40, 80, 100, 50, 0]))
    assert flat["loading_jerk_g_per_ms"] == pytest.approx(80.0 / 3.25, rel=1e-12)   # a flat step is still monotonic
    m2 = metrics(_tri([-1, 0, 1, 2, 3], [-1, 0, 1, 1, -1], [0, 0, 100, 50, 0]))
    assert math.isnan(m2["loading_jerk_g_per_ms"])            # two rising samples: no 10-90 % edge


def test_jerk_of_a_coarse_edge_with_a_dip_takes_the_first_samples_at_or_above():
    """Not monotonic (0, 5, 30, 20, 90, 100 g at 0-5 ms): the first sample at or above 10 g is at
    2 ms and the first at or above 90 g (exactly 90) at 4 ms, so the jerk is 80 g / 2 ms."""
    m = metrics(_tri([-1, 0, 1, 2, 3, 4, 5, 6, 7], [-1, 0, 1, 2, 3, 4, 5, 1, -1], [0, 0, 5, 30, 20, 90, 100, 40, 0]))
    assert m["loading_jerk_g_per_ms"] == pytest.approx(40.0, rel=1e-12)


def test_contact_interval_messages_and_a_contact_ending_on_the_last_sample():
    t = np.linspace(0, 1e-2, 11)
    z = np.zeros_like(t)
    never = Trajectory(t, -np.ones_like(t), z, z, z, 1.0, "eng", "scn", True)
    with pytest.raises(ValueError) as e:
        contact_interval(never)
    assert str(e.value) == "eng/scn: the head never touched the surface"
    still = Trajectory(t, np.where(t > 2e-3, 1e-3, -1e-3), z, z, z, 1.0, "eng", "scn", True)
    with pytest.raises(ValueError) as e:
        contact_interval(still)
    assert str(e.value) == ("eng/scn: the head is still in contact at the end of the trajectory; "
                            "simulate longer (EngineSettings.duration_s)")
    # in contact from the first sample, out exactly at the last one: (t[0], t[-1])
    x = np.concatenate([np.full(10, 2e-3), [0.0]])
    assert contact_interval(Trajectory(t, x, z, z, z, 1.0, "e", "s", True)) == (0.0, pytest.approx(1e-2, rel=1e-15))


def test_cfc_filter_defaults_to_class_1000():
    """The documented default class is CFC 1000 (what a head accelerometer channel uses): the
    gain at 1 kHz sampled at 100 kHz is the J211 response of class 1000 (to 1e-4 as in the J211
    test; class 1001 moves it by more)."""
    from tests.test_claims_reference import _gain, _measured_gain
    gain, _ = _measured_gain(1000.0, 1e5)
    assert gain == pytest.approx(_gain(1000, 1000.0, 1e5), abs=1e-4)


def test_metrics_of_a_cfc_filtered_trace_use_crashmetrics_filter_values():
    """metrics(traj, cfc=...) grades the filtered acceleration: its peak and HIC15 are those of the
    trace filtered by crashmetrics' independent J211 filter at the trace's own sample rate (CFC 60
    on a 10 kHz, 15 ms Hertz pulse lowers the peak by over 1 %, so class, rate and the filtered
    signal all matter). Tolerance 1e-6 of the peak: the two filters agree to ~1e-12 away from the ends."""
    import crashmetrics.signals as csig
    from hertz_head_drop.engines.metrics import hic as hic_of
    s = registry.drop("neonate", "aluminium", 0.3)
    tr0 = HertzEngine(contact_gravity=True).simulate(s)
    tau = tr0.t_s[-1]
    dt = 1e-4
    t = np.round(np.arange(-0.02, tau + 0.02, dt), 12)
    x, v, a = history_gravity(s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps, 9.81, t)
    tr = Trajectory(t, x, v, a, a * s.mass_kg, s.mass_kg, "synthetic", s.name, True)
    m = metrics(tr, cfc=60)
    a_f = csig.cfc_filter(t, a / G_MPS2, 60)
    t0, t1 = contact_interval(tr)
    inside = (t >= t0) & (t <= t1)
    peak = float(np.max(a_f[inside]))
    assert m["peak_accel_g"] == pytest.approx(peak, rel=1e-6)
    assert peak < 0.99 * float(np.max(a / G_MPS2))                   # the premise: the filter matters here
    assert m["hic15"] == pytest.approx(hic_of(t, a_f), rel=1e-6)
    assert m["pulse_width_ms"] == pytest.approx(metrics(tr)["pulse_width_ms"], rel=1e-15)   # from x, unfiltered


def test_curve_rms_counts_the_reference_contact_start_sample():
    """Over the reference contact [0, 4] ms (5 samples, the first at touchdown) a difference of
    3, 1, 1, 1, 1 (in units of the 10 m/s^2 peak / 10) gives sqrt(13 / 5) / 10 = 16.12 %."""
    t = np.array([-1.0, 0.0, 1.0, 2.0, 3.0, 4.0, 5.0]) * 1e-3
    x = np.array([-1.0, 0.0, 1.0, 2.0, 1.0, 0.0, -1.0]) * 1e-3
    a = np.array([0.0, 0.0, 5.0, 10.0, 5.0, 0.0, 0.0])
    z = np.zeros_like(t)
    ref = Trajectory(t, x, z, a, a, 1.0, "ref", "s", True)
    other = a + np.array([0.0, 3.0, 1.0, 1.0, 1.0, 1.0, 0.0])
    from hertz_head_drop.engines.metrics import curve_rms_pct
    got = curve_rms_pct(Trajectory(t, x, z, other, other, 1.0, "e", "s", True), ref)
    assert got == pytest.approx(100 * math.sqrt(13 / 5) / 10, rel=1e-12)


def test_a_dissipative_reference_without_gravity_has_none():
    s = registry.drop("neonate", "aluminium", 0.3)
    tr = HertzEngine(contact_gravity=False, restitution=0.75).simulate(s)
    assert tr.contact_gravity is False
    assert HertzEngine(restitution=0.75).simulate(s).contact_gravity is True


def test_hic_of_samples_farther_apart_than_the_window_is_zero():
    """Samples 20 ms apart: no pair fits in 15 ms, so no window and HIC 0, in both implementations."""
    from hertz_head_drop.engines.metrics import _hic_loop
    t, a = np.array([0.0, 0.02, 0.04]), np.array([10.0, 50.0, 10.0])
    assert hic(t, a) == 0.0 and _hic_loop(t, a) == 0.0


def test_metrics_grade_the_first_contact_only():
    """A second, harder contact 3 ms after the first ends (a bounce onto an edge): peak
    acceleration, peak force, time to peak and pulse width are the first contact's (100 g at
    2 ms); HIC, as in the standard, is of the whole record (check_model cuts a second strike off
    before grading)."""
    t = np.round(np.arange(-1, 15.01, 0.5), 6)
    x = np.where((t > 0) & (t < 4), 1.0, -1.0) + np.where((t > 7) & (t < 9), 2.0, 0.0)
    x[(t == 0) | (t == 4)] = 0.0
    a = np.where((t >= 0) & (t <= 4), 100 - 50 * np.abs(t - 2), 0.0) + np.where((t > 7) & (t < 9), 300.0, 0.0)
    m = metrics(_tri(t, x, a))
    assert m["peak_accel_g"] == 100.0 and m["time_to_peak_ms"] == pytest.approx(2.0, rel=1e-12)
    assert m["peak_force_N"] == pytest.approx(100.0 * G_MPS2, rel=1e-12)
    assert m["pulse_width_ms"] == pytest.approx(4.0, rel=1e-12)
    assert m["hic15"] == pytest.approx(hic(t * 1e-3, a), rel=1e-12)
