"""Headline claims of the reference and the metrics, each against an independent value:
an ODE, a closed form, or another library (crashmetrics), never the code's own output.

Every tolerance states why it is that size; each is well below the effect of the bug it
guards against (numbers in the comments)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import optimize
from scipy.integrate import solve_ivp

from hertz_head_drop.engines.base import Trajectory
from hertz_head_drop.engines.hertz import (HertzEngine, history, history_gravity, max_compression, peaks,
                                           peaks_gravity)
from hertz_head_drop.engines.metrics import cfc_filter, curve_rms_pct, hic, metrics
from hertz_head_drop.scenes import G_MPS2, registry

CASES = [  # m kg, k N/m^1.5, v0 m/s: Aprica 0.376 m, neonate 0.15 m, a heavy stiff head at 2 m
    (0.85, 1.378e6, math.sqrt(2 * 9.81 * 0.376)),
    (0.534, 0.1779e6, math.sqrt(2 * 9.81 * 0.15)),
    (1.61, 2.15e6, math.sqrt(2 * 9.81 * 2.0)),
]


def _ode_dense(m, k, v0, g, t_end):
    """m x'' = m g - k max(x, 0)^1.5, x(0) = 0, x'(0) = v0: Radau at rtol 1e-13."""
    return solve_ivp(lambda t, y: [y[1], g - k / m * max(y[0], 0.0) ** 1.5], (0, t_end), [0.0, v0],
                     method="Radau", rtol=1e-13, atol=[1e-18, 1e-15], dense_output=True).sol


@pytest.mark.parametrize("g", [0.0, 9.81])
@pytest.mark.parametrize("m,k,v0", CASES)
def test_contact_acceleration_history_matches_the_ode(m, k, v0, g):
    """a(t) of the exact history = g - dv/dt of an independent ODE solution, differentiated
    numerically (central differences), so the x^1.5 law is not restated by the test.

    Tolerance 1e-6 of the peak: the central difference with h = 1e-6 tau errs ~1e-9 and the
    ODE 1e-12; an exponent 1.4 instead of 1.5 in a(t) moves a by ~30 % of the peak."""
    p = peaks_gravity(m, k, v0, g) if g else peaks(m, k, v0)
    tau = float(p.pulse_width_s)
    t = np.linspace(0, tau, 41)[1:-1]
    _, _, a = (history_gravity(m, k, v0, g, t) if g else history(m, k, v0, t))
    sol = _ode_dense(m, k, v0, g, tau * 1.01)
    h = 1e-6 * tau
    a_ode = g - (sol(t + h)[1] - sol(t - h)[1]) / (2 * h)
    a_pk = float(p.peak_accel_mps2)
    assert np.max(np.abs(a - a_ode)) / a_pk < 1e-6, np.max(np.abs(a - a_ode)) / a_pk
    # the peaks: the largest ODE contact acceleration and compression, found by a root of v
    t_pk = optimize.brentq(lambda s: sol(s)[1], 0.3 * tau, 0.7 * tau, xtol=1e-15)
    x_pk = sol(t_pk)[0]
    assert float(p.max_compression_m) == pytest.approx(x_pk, rel=1e-9)
    if not g:
        assert float(max_compression(m, k, v0)) == pytest.approx(x_pk, rel=1e-9)
    assert a_pk == pytest.approx(k / m * x_pk ** 1.5, rel=1e-8)
    assert float(p.time_to_peak_s) == pytest.approx(t_pk, rel=1e-8)
    # pulse width: where the ODE's compression returns to 0
    t_end = optimize.brentq(lambda s: sol(s)[0], 0.6 * tau, 1.01 * tau, xtol=1e-16)
    assert tau == pytest.approx(t_end, rel=1e-8)


def test_engine_trajectory_force_is_mass_times_acceleration():
    tr = HertzEngine(contact_gravity=True).simulate(registry.drop("neonate", "aluminium", 0.3))
    np.testing.assert_allclose(tr.force_N, tr.mass_kg * tr.a_mps2, rtol=1e-15)
    k = tr.info["stiffness_N_per_m1p5"]
    np.testing.assert_allclose(tr.force_N, k * np.clip(tr.x_m, 0, None) ** 1.5, rtol=1e-12, atol=1e-12)


# ---------------------------------------------------------------------------------- HIC
def _half_sine(peak_g, width_s, dt_s, pad_s=0.002):
    t = np.arange(-pad_s, width_s + pad_s + dt_s / 2, dt_s)
    a = np.where((t > 0) & (t < width_s), peak_g * np.sin(np.pi * np.clip(t, 0, width_s) / width_s), 0.0)
    return t, a


def _hic_half_sine(peak_g, width_s, window_s):
    """Analytic HIC of a half-sine: the best window is centred (symmetric unimodal pulse);
    over a centred window w the mean is A (2T / (pi w)) sin(pi w / (2T)); maximise over w <= window."""
    def val(w):
        return w * (peak_g * 2 * width_s / (math.pi * w) * math.sin(math.pi * w / (2 * width_s))) ** 2.5
    r = optimize.minimize_scalar(lambda w: -val(w), bounds=(1e-6, min(window_s, width_s)), method="bounded",
                                 options={"xatol": 1e-12})
    return max(val(r.x), val(min(window_s, width_s))), float(r.x)


def test_hic15_of_a_long_half_sine_is_limited_to_15_ms():
    """A 30 ms, 80 g half-sine: the unconstrained best window (~20 ms) exceeds 15 ms, so the
    15 ms limit binds. Analytic: 0.015 (0.9003 A)^2.5.

    Tolerance 1e-5 relative: the trapezoid rule at dt 1e-5 s errs ~1e-7 on this pulse; a
    window one sample (10 us) too long raises HIC by 3.1e-4."""
    t, a = _half_sine(80.0, 0.030, 1e-5)
    want, w_opt = _hic_half_sine(80.0, 0.030, 0.015)
    assert w_opt == pytest.approx(0.015, abs=1e-9)            # the limit binds (the premise of the test)
    assert want == pytest.approx(0.015 * (80 * 2 * 0.03 / (math.pi * 0.015) * math.sin(math.pi / 4)) ** 2.5)
    assert hic(t, a, 0.015) == pytest.approx(want, rel=1e-5)
    from hertz_head_drop.engines.metrics import _hic_loop
    assert _hic_loop(t, a, 0.015) == pytest.approx(want, rel=1e-5)
    # HIC15 is the default of both, and what metrics() reports as "hic15"
    assert hic(t, a) == pytest.approx(want, rel=1e-5) and _hic_loop(t, a) == pytest.approx(want, rel=1e-5)
    x = np.where((t > 0) & (t < 0.030), 1e-3, np.where(t <= 0, -1e-3, -2e-3))
    x[np.isclose(t, 0.0, atol=1e-12)] = 0.0
    m = metrics(Trajectory(t, x, np.zeros_like(t), a * G_MPS2, a * G_MPS2, 1.0, "synthetic", "half-sine", True))
    assert m["hic15"] == pytest.approx(want, rel=1e-5)


def test_hic_of_a_short_half_sine_at_its_free_optimum():
    """10 ms, 100 g half-sine (contact facts: HIC15 = 414.6): analytic optimum, window ~6.7 ms.
    Tolerance 1e-5: dt 1e-6 s puts the discrete window within 1 us of the optimum (a flat
    maximum) and the trapezoid error ~1e-8."""
    t, a = _half_sine(100.0, 0.010, 1e-6)
    want, w_opt = _hic_half_sine(100.0, 0.010, 0.015)
    assert 0.0066 < w_opt < 0.0068 and want == pytest.approx(414.6, abs=0.05)
    assert hic(t, a, 0.015) == pytest.approx(want, rel=1e-5)


def test_hic_agrees_with_crashmetrics():
    """Against an independent implementation (crashmetrics.pedestrian.hic.calculate_hic, MIT) on
    a pulse that is neither symmetric nor smooth: a Hertz pulse with gravity plus a ripple.
    Tolerance 2e-5 (measured -3e-6 at 15 ms, -4.5e-6 at 3 ms): crashmetrics also tries endpoints
    between the samples (a 1 us grid on the interpolated trace), we only the samples (10 us), so
    ours may be a little lower; a window one sample too long changes HIC by ~3e-4."""
    from crashmetrics.pedestrian.hic import calculate_hic as hic_cm   # a test dependency: never skipped
    tr = HertzEngine(contact_gravity=True, n_samples=1201).simulate(registry.drop("9mo", "aluminium", 2.0))
    t = np.round(np.arange(-0.002, tr.t_s[-1] + 0.002, 1e-5), 10)    # 10 us: both windows are whole samples
    a_g = np.interp(t, tr.t_s, tr.a_mps2 / G_MPS2, left=0.0, right=0.0)
    a_g = a_g * (1 + 0.15 * np.sin(2 * np.pi * 900 * t)) * (1 + 3 * np.clip(t, 0, None) / tr.t_s[-1])
    for window_ms in (15.0, 3.0):
        theirs = hic_cm(t, a_g, window_ms=window_ms, resolution_ms=0.001).value
        assert hic(t, a_g, window_ms * 1e-3) == pytest.approx(theirs, rel=2e-5), window_ms


# ---------------------------------------------------------------------------------- CFC
def _gain(cfc, f_hz, fs_hz):
    """|H| of SAE J211 Appendix C run forward and backward: the bilinear 2-pole Butterworth
    with pre-warped wa = tan(pi 2.0775 CFC T) gives |H1|^2 = 1 / (1 + (tan(pi f T) / wa)^4),
    and the two passes multiply to |H1|^2."""
    T = 1 / fs_hz
    return 1.0 / (1.0 + (math.tan(math.pi * f_hz * T) / math.tan(math.pi * 2.0775 * cfc * T)) ** 4)


def _measured_gain(f_hz, fs_hz, cfc=None):
    """(gain, phase) of cfc_filter on a sine, fitted away from the ends; cfc None: its default class."""
    n = int(round(0.2 * fs_hz))
    t = np.arange(n) / fs_hz
    sine = np.sin(2 * np.pi * f_hz * t)
    y = cfc_filter(sine, fs_hz) if cfc is None else cfc_filter(sine, fs_hz, cfc)
    mid = slice(n // 4, 3 * n // 4)                        # far from the ends' transients
    basis = np.stack([np.sin(2 * np.pi * f_hz * t[mid]), np.cos(2 * np.pi * f_hz * t[mid])], axis=1)
    c, *_ = np.linalg.lstsq(basis, y[mid], rcond=None)
    return float(np.hypot(*c)), float(math.atan2(c[1], c[0]))


@pytest.mark.parametrize("cfc,f_hz,fs_hz", [(1000, 1000, 1e5), (1000, 300, 1e5), (1000, 1700, 1e5),
                                             (1000, 2500, 2e4), (600, 600, 1e4), (180, 100, 1e4)])
def test_cfc_gain_is_the_j211_response(cfc, f_hz, fs_hz):
    """Tolerance 1e-4 on |H| (0.001 dB): the fitted steady-state amplitude is exact to ~1e-9.
    At CFC 1000 the gain is -0.454 dB at 1000 Hz; a coefficient 2.5 instead of 2.0775 gives
    -0.22 dB (a 2.7 % change in |H|). Zero phase: the two passes cancel it."""
    g, phase = _measured_gain(f_hz, fs_hz, cfc)
    assert g == pytest.approx(_gain(cfc, f_hz, fs_hz), abs=1e-4)
    assert abs(phase) < 1e-4
    if (cfc, f_hz) == (1000, 1000):
        assert 20 * math.log10(g) == pytest.approx(-0.454, abs=0.002)   # contact facts: -0.45 dB


def test_cfc_filter_agrees_with_crashmetrics():
    """crashmetrics.signals.cfc_filter implements the same J211 recursion independently (its own
    end padding). On a Hertz pulse with 4 kHz noise, zero before and after the contact, the two
    agree to float rounding away from the record's ends (measured 2e-15 of the peak; tolerance
    1e-9 of the peak: a different coefficient or pole count moves the output by >1e-3)."""
    import crashmetrics.signals as cm
    tr = HertzEngine(contact_gravity=True, n_samples=801).simulate(registry.drop("neonate", "aluminium", 0.3))
    dt = tr.t_s[1] - tr.t_s[0]
    n_pad = 800
    t = np.concatenate([tr.t_s[0] + dt * np.arange(-n_pad, 0), tr.t_s, tr.t_s[-1] + dt * np.arange(1, n_pad + 1)])
    a = np.concatenate([np.zeros(n_pad), tr.a_mps2 / G_MPS2, np.zeros(n_pad)])
    a = a + 2.0 * np.sin(2 * np.pi * 4000 * t) * (a > 0)
    ours = cfc_filter(a, 1 / dt, 1000)
    theirs = cm.cfc_filter(t, a, 1000)
    inner = slice(n_pad // 2, -n_pad // 2)
    assert np.max(np.abs(ours[inner] - theirs[inner])) < 1e-9 * a.max()


# ---------------------------------------------------------------------------------- metrics
def _asymmetric_pulse(dt=1e-5):
    """A synthetic contact from t = 1 ms to 11 ms (x = 0 at those samples) whose a(t) rises
    linearly to 120 g at 3 ms after contact then falls linearly to 0 at the end: time to peak
    2 ms (measured from the end it would be 8 ms), 10-90 % rise over 1.6 ms -> jerk 60 g/ms."""
    t = np.round(np.arange(0, 0.013 + dt / 2, dt), 12)
    s = t - 0.001
    T, tp, A = 0.010, 0.002, 120.0
    inside = (s > 0) & (s < T)
    x = np.where(inside, 0.004 * np.sin(np.pi * np.clip(s, 0, T) / T) * (1 - 0.3 * s / T), -1e-4)
    x[np.isclose(s, 0.0) | np.isclose(s, T)] = 0.0
    # analytic dx/dt, so that the rebound ratio is 0.7 exactly at the crossings
    sc = np.clip(s, 0, T)
    v = 0.004 * ((np.pi / T) * np.cos(np.pi * sc / T) * (1 - 0.3 * sc / T) - 0.3 / T * np.sin(np.pi * sc / T))
    a_g = np.where(inside, np.where(s <= tp, A * s / tp, A * (T - s) / (T - tp)), 0.0)
    m = 0.6
    return Trajectory(t, x, v, a_g * G_MPS2, a_g * G_MPS2 * m, m, "synthetic", "asym", True)


def test_metrics_of_an_asymmetric_pulse_against_its_construction():
    """Every metric of a pulse built by hand, with values known by construction. Tolerances
    are the sampling (dt = 10 us) or float rounding."""
    m = metrics(_asymmetric_pulse())
    assert m["pulse_width_ms"] == pytest.approx(10.0, abs=1e-9)
    assert m["time_to_peak_ms"] == pytest.approx(2.0, abs=1e-9)
    assert m["peak_accel_g"] == pytest.approx(120.0, rel=1e-12)
    assert m["peak_force_N"] == pytest.approx(120.0 * G_MPS2 * 0.6, rel=1e-12)
    assert m["loading_jerk_g_per_ms"] == pytest.approx(60.0, rel=1e-9)
    assert m["rebound_velocity_ratio"] == pytest.approx(0.7, rel=1e-9)
    s = np.linspace(0, 0.01, 200001)
    assert m["max_compression_mm"] == pytest.approx(
        np.max(4.0 * np.sin(np.pi * s / 0.01) * (1 - 0.3 * s / 0.01)), abs=1e-6)
    # HIC of a triangle: the best window [t1, t2] straddles the apex; check against a fine brute force
    # over the analytic integral (independent of the sampled trace)
    def tri_int(u):  # integral of the triangle from contact start to u (s), g s
        u = np.clip(u, 0, 0.01)
        return np.where(u <= 0.002, 120 * u ** 2 / (2 * 0.002),
                        120 * 0.002 / 2 + 120 * ((u - 0.002) - ((u - 0.002) ** 2) / (2 * 0.008)))
    u = np.linspace(0, 0.01, 2001)
    U1, U2 = np.meshgrid(u, u, indexing="ij")
    w = U2 - U1
    ok = (w > 0) & (w <= 0.015)
    val = np.where(ok, w * (np.where(ok, tri_int(U2) - tri_int(U1), 0) / np.where(ok, w, 1)) ** 2.5, 0)
    assert m["hic15"] == pytest.approx(float(val.max()), rel=1e-5)


def test_curve_rms_against_known_differences():
    """curve_rms_pct on traces with a known difference: a constant offset c over the contact gives
    exactly c / peak; a 10 % scale of a half-sine gives 10 % x RMS(sin) = 7.071 %; a copy shifted
    in time (contact starting 3 ms later) is aligned and gives 0."""
    t = np.linspace(0, 0.01, 2001)
    x = 0.005 * np.sin(np.pi * t / 0.01)
    x[0] = x[-1] = 0.0
    t = np.concatenate([[-1e-4], t, [0.0101]])
    x = np.concatenate([[-1e-5], x, [-1e-5]])
    a = np.where(x > 0, 100.0 * np.sin(np.pi * np.clip(t, 0, 0.01) / 0.01), 0.0)
    z = np.zeros_like(t)

    def tr(tt, aa):
        return Trajectory(tt, x, z, aa, aa, 1.0, "t", "s", True)
    ref = tr(t, a)
    inside = (t >= 0) & (t <= 0.01)
    assert curve_rms_pct(tr(t, a + np.where(inside, 2.5, 0.0)), ref) == pytest.approx(2.5, rel=1e-9)
    assert curve_rms_pct(tr(t, 1.1 * a), ref) == pytest.approx(10 / math.sqrt(2), rel=1e-3)
    assert curve_rms_pct(tr(t + 0.003, a), ref) == pytest.approx(0.0, abs=1e-9)


def test_history_outside_contact_is_free_flight():
    """Before touchdown and after separation the closed-form history is free flight at +-v0 with
    no contact force (Eq. 1 has no gravity); with gravity, x = v0 t + g t^2 / 2 before contact."""
    m, k, v0 = CASES[0]
    tau = float(peaks(m, k, v0).pulse_width_s)
    t = np.array([-2e-3, -1e-4, tau + 1e-4, tau + 3e-3])
    x, v, a = history(m, k, v0, t)
    np.testing.assert_allclose(x, [v0 * t[0], v0 * t[1], -v0 * 1e-4, -v0 * 3e-3], rtol=1e-12)
    np.testing.assert_allclose(v, [v0, v0, -v0, -v0], rtol=1e-15)
    assert np.all(a == 0.0)
    taug = float(peaks_gravity(m, k, v0, 9.81).pulse_width_s)
    tg = np.array([-2e-3, taug + 2e-3])
    xg, vg, ag = history_gravity(m, k, v0, 9.81, tg)
    np.testing.assert_allclose(xg, [v0 * tg[0] + 4.905 * tg[0] ** 2, -v0 * 2e-3 + 4.905 * 4e-6], rtol=1e-9)
    np.testing.assert_allclose(vg, [v0 + 9.81 * tg[0], -v0 + 9.81 * 2e-3], rtol=1e-12)
    assert np.all(ag == 0.0)


def test_peaks_record_which_law_they_solve():
    m, k, v0 = CASES[1]
    assert peaks(m, k, v0).contact_gravity is False
    assert peaks_gravity(m, k, v0, 9.81).contact_gravity is True


def test_hic_ignores_negative_acceleration():
    """HIC uses the resultant; a negative (rebound-ringing) sample is clipped to 0 before
    integrating, in both implementations: a half-sine followed by a negative lobe has the HIC of
    the half-sine alone."""
    from hertz_head_drop.engines.metrics import _hic_loop
    t, a = _half_sine(100.0, 0.010, 1e-5, pad_s=0.004)
    a_neg = a - np.where((t > 0.0105) & (t < 0.0135), 80.0 * np.sin(np.pi * (t - 0.0105) / 0.003), 0.0)
    want = hic(t, a, 0.015)
    assert hic(t, a_neg, 0.015) == pytest.approx(want, rel=1e-12)
    assert _hic_loop(t, a_neg, 0.015) == pytest.approx(want, rel=1e-12)


def test_jerk_on_a_rising_edge_with_a_dip_and_on_a_sub_g_pulse():
    """A rising edge that is not monotonic (a 5 g dip at 1.0-1.1 ms) takes the first samples at or
    above 10 % and 90 % of the peak: with the apex at 2.01 ms those are 0.21 ms and 1.81 ms
    (10 us samples), so the jerk is 0.8 x 120 g / 1.6 ms = 60 g/ms. A 0.5 g pulse keeps its jerk."""
    dt = 1e-5
    t = np.round(np.arange(0, 0.013 + dt / 2, dt), 12)
    s = np.round(t - 0.001, 12)
    T, tp, A = 0.010, 0.00201, 120.0
    inside = (s > 0) & (s < T)
    x = np.where(inside, 0.004 * np.sin(np.pi * np.clip(s, 0, T) / T), -1e-4)
    x[(s == 0.0) | (s == T)] = 0.0
    a_g = np.where(inside, np.where(s <= tp, A * s / tp, A * (T - s) / (T - tp)), 0.0)
    a_g = a_g - np.where((s >= 0.001) & (s <= 0.0011), 5.0, 0.0)
    z = np.zeros_like(t)
    m = metrics(Trajectory(t, x, z, a_g * G_MPS2, a_g * G_MPS2, 1.0, "synthetic", "dip", True))
    assert m["peak_accel_g"] == pytest.approx(120.0, rel=1e-9)
    assert m["loading_jerk_g_per_ms"] == pytest.approx(0.8 * 120.0 / 1.6, rel=1e-6)
    small = metrics(Trajectory(t, x, z, a_g * G_MPS2 / 240, a_g * G_MPS2 / 240, 1.0, "synthetic", "dip", True))
    assert small["loading_jerk_g_per_ms"] == pytest.approx(0.25, rel=1e-6)


def test_hic_clips_negative_samples_inside_the_window():
    """A negative dip inside the best window counts as 0 g (HIC uses the resultant), in both
    implementations: the same HIC as the trace with the dip set to 0 beforehand."""
    from hertz_head_drop.engines.metrics import _hic_loop
    t, a = _half_sine(100.0, 0.010, 1e-5)
    dip = a - np.where((t > 0.0049) & (t < 0.0051), 150.0, 0.0)
    assert dip.min() < 0
    want = hic(t, np.clip(dip, 0, None), 0.015)
    assert want < hic(t, a, 0.015)
    assert hic(t, dip, 0.015) == pytest.approx(want, rel=1e-12)
    assert _hic_loop(t, dip, 0.015) == pytest.approx(want, rel=1e-12)


def test_hic_of_edge_cases_against_closed_forms():
    """No pulse: 0. A 0.8 g half-sine (every sample below 1 g): the closed form. A 5 ms, 50 g
    rectangle (shorter than the window): the best window spans exactly its nonzero samples, so
    HIC = (t_last - t_first) 50^2.5 (adding a zero sample lowers the mean)."""
    t = np.linspace(0, 0.02, 2001)
    assert hic(t, np.zeros_like(t)) == 0.0 and hic(t, -np.ones_like(t)) == 0.0
    ts, a = _half_sine(0.8, 0.010, 1e-6)
    assert hic(ts, a, 0.015) == pytest.approx(_hic_half_sine(0.8, 0.010, 0.015)[0], rel=1e-5)
    rect = np.where((t > 0.005) & (t < 0.010), 50.0, 0.0)
    nz = t[rect > 0]
    assert hic(t, rect, 0.015) == pytest.approx((nz[-1] - nz[0]) * 50 ** 2.5, rel=1e-9)


def test_hertz_engine_names_flags_and_gravity():
    s = registry.drop("neonate", "aluminium", 0.3)
    assert HertzEngine().name == "hertz" and HertzEngine(contact_gravity=False).name == "hertz_eq1"
    tr = HertzEngine(contact_gravity=False).simulate(s)
    assert tr.engine == "hertz_eq1" and tr.contact_gravity is False and tr.scene == s.name
    ex = tr.info["exact"]
    p = peaks(s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps)
    assert ex == {"max_compression_m": float(p.max_compression_m), "peak_force_N": float(p.peak_force_N),
                  "peak_accel_mps2": float(p.peak_accel_mps2), "pulse_width_s": float(p.pulse_width_s),
                  "time_to_peak_s": float(p.time_to_peak_s)}
    low_g = s.with_(gravity_mps2=3.0)       # the scene's own gravity, not the 9.81 default
    pg = HertzEngine().peaks(low_g)
    assert float(pg.peak_accel_mps2) == pytest.approx(
        float(peaks_gravity(s.mass_kg, s.stiffness_N_per_m1p5, low_g.v0_mps, 3.0).peak_accel_mps2), rel=1e-12)
    assert float(pg.peak_accel_mps2) != pytest.approx(
        float(peaks_gravity(s.mass_kg, s.stiffness_N_per_m1p5, low_g.v0_mps, 9.81).peak_accel_mps2), rel=1e-4)
    assert HertzEngine().simulate(s).contact_gravity is True
