"""Mutation-found gaps in compare/protocols.py and calibration/protocols.py (issue 27 item 1): every
field of grade_pulse's rule records on hand-built pulses whose measures are known in closed form
(a half-sine's peak, its time above a level T (1 - 2 asin(L/A)/pi), a ringing bump of known size, an
off-axis channel of known magnitude), the sampling notes and errors word for word. The limits are
the CFR's, written here by hand."""
from __future__ import annotations

import math

import numpy as np
import pytest

from hertz_head_drop.calibration import protocols as CP
from hertz_head_drop.compare import protocols as P

DT = 1e-5            # 100 kHz, above 10 x CFC 1000: no sampling note
N_T = 160            # the pulse lasts N_T samples (1.6 ms); the peak falls on sample 80


def _half_sine(amp_g, n=600, bump_frac=None):
    t = np.arange(n) * DT
    T = N_T * DT
    a = np.where(np.arange(n) < N_T, amp_g * np.sin(np.pi * t / T), 0.0)
    a[N_T:] = 0.0
    if bump_frac:                                     # a later half-sine bump, 40 samples, from sample 300
        j = np.arange(300, 340)
        a[j] = bump_frac * amp_g * np.sin(np.pi * (j - 300) / 40)
    return t, a


def test_hybrid2_every_rule_record_on_a_half_sine():
    p = CP.get("hybrid2_50m")
    t, a = _half_sine(235.0)
    off = -8.0 * np.sin(np.pi * t / (N_T * DT)) * (np.arange(len(t)) < N_T)     # peak magnitude 8 g, negative
    g = P.grade_pulse(p, t, a, 0.254, offaxis_g=off, filtered=True)
    dur_ms = N_T * DT * (1 - 2 * math.asin(100 / 235) / math.pi) * 1e3           # 1.1514 ms
    r = {x["rule"]: x for x in g["rules"]}
    assert list(r) == ["peak_resultant", "unimodal", "time_at_or_above_100g", "lateral_component"]
    assert r["peak_resultant"] == {"rule": "peak_resultant", "measured": 235.0, "unit": "g",
                                   "limit": "210-260 g (49 CFR 572.6: 210-260 g)", "pass": True, "note": ""}
    assert r["unimodal"] == {"rule": "unimodal", "measured": 0.0, "unit": "% of peak (2nd mode prominence)",
                             "limit": "one mode (no 2nd local max with prominence >= 10 % of peak)", "pass": True,
                             "note": "1 mode(s)"}
    d = r["time_at_or_above_100g"]
    assert (d["unit"], d["limit"], d["pass"], d["note"]) == ("ms", "0.9-1.5 ms", True, "")
    # linear interpolation of each crossing errs by about dt^2/8 |a''/a'| = 1.2e-5 ms here
    assert d["measured"] == pytest.approx(dur_ms, abs=5e-5)
    assert r["lateral_component"] == {"rule": "lateral_component", "measured": 8.0, "unit": "g", "limit": "<= 10 g",
                                      "pass": True, "note": ""}
    assert (g["protocol"], g["height_m"], g["cfc"], g["peak_resultant_g"], g["passed"], g["not_graded"], g["notes"]) \
        == ("hybrid2_50m", 0.254, 1000.0, 235.0, True, [], [])
    assert g["sample_rate_hz"] == pytest.approx(1e5, rel=1e-9)


def test_hybrid2_duration_outside_and_offaxis_not_measured():
    p = CP.get("hybrid2_50m")
    t, a = _half_sine(150.0)             # below the corridor; above 100 g for 1.6 (1 - 2 asin(2/3)/pi) = 0.808 ms
    g = P.grade_pulse(p, t, a, 0.254, filtered=True)
    r = {x["rule"]: x for x in g["rules"]}
    assert r["peak_resultant"]["pass"] is False
    assert r["time_at_or_above_100g"]["pass"] is False
    assert r["time_at_or_above_100g"]["measured"] == pytest.approx(1.6 * (1 - 2 * math.asin(2 / 3) / math.pi), abs=5e-5)
    off = r["lateral_component"]
    assert math.isnan(off["measured"]) and off["pass"] is None and off["limit"] == "<= 10 g"
    assert off["note"] == ("not measured: the isolated head falls straight down without rotation and the drop "
                           "records the normal contact force only, so this limit is not graded")
    assert g["not_graded"] == ["lateral_component"] and g["passed"] is False


@pytest.mark.parametrize("bump, passed", [(0.05, True), (0.15, False)])
def test_hybrid3_ringing_is_the_largest_value_after_the_main_pulse(bump, passed):
    p = CP.get("hybrid3_50m")
    t, a = _half_sine(250.0, bump_frac=bump)
    g = P.grade_pulse(p, t, a, 0.376, filtered=True)
    r = {x["rule"]: x for x in g["rules"]}
    ring = r["ringing_after_pulse"]
    peak_bump = bump * 250.0 * math.sin(math.pi * 20 / 40)                     # the bump's sample 20 is its top
    assert ring["measured"] == pytest.approx(peak_bump / 250.0 * 100, rel=1e-12)
    assert (ring["unit"], ring["limit"], ring["pass"]) == ("% of peak", "< 10 % of peak", passed)
    win_ms = (t[-1] - t[N_T]) * 1e3                                           # the main pulse ends at sample N_T
    assert ring["note"] == f"over the {win_ms:.3g} ms recorded after the main pulse"
    # the main pulse ends at the first trough below 10 % of the peak: a later bump is ringing, not a 2nd mode
    assert r["unimodal"]["pass"] is True and r["unimodal"]["note"] == "1 mode(s)"


def test_a_second_mode_inside_the_main_pulse():
    p = CP.get("hybrid3_50m")
    t, a = _half_sine(250.0)
    j = np.arange(140, 241)
    a[j] = np.maximum(a[j], 100.0 * np.sin(np.pi * (j - 140) / 100))        # a 100 g mode on the falling edge
    g = P.grade_pulse(p, t, a, 0.376, filtered=True)
    uni = {x["rule"]: x for x in g["rules"]}["unimodal"]
    assert uni["pass"] is False and uni["note"] == "2 mode(s)"
    saddle = a[80:191].min()                  # brute force: the lowest sample between the two tops (> 25 g)
    assert saddle > 25.0
    assert uni["measured"] == pytest.approx((100.0 - saddle) / 250.0 * 100, rel=1e-9)


def test_ringing_not_graded_when_the_record_ends_inside_the_pulse():
    p = CP.get("hybrid3_50m")
    t, a = _half_sine(250.0)
    g = P.grade_pulse(p, t[:120], a[:120], 0.376, filtered=True)
    ring = {x["rule"]: x for x in g["rules"]}["ringing_after_pulse"]
    assert math.isnan(ring["measured"]) and ring["pass"] is None
    assert ring["note"] == "not graded: the record ends before the main pulse does"


def test_sampling_notes_and_errors_word_for_word():
    p = CP.get("hybrid3_50m")
    t = np.arange(200) * 1.5e-4                      # 6666.67 Hz: above 2 x 2.0775 kHz, below 10 kHz
    a = 250.0 * np.clip(np.sin(np.pi * t / 3e-3), 0, None) * (t < 3e-3)
    g = P.grade_pulse(p, t, a, 0.376)
    assert g["notes"] == ["sampled at 6666.67 Hz, below 10 x CFC; the filtered peak is coarse (use a smaller timestep)"]
    t = np.arange(100) * 3e-4                        # 3333.33 Hz: below 4155 Hz
    with pytest.raises(CP.ProtocolError) as e:
        P.grade_pulse(p, t, np.zeros_like(t), 0.376)
    assert str(e.value) == ("sample rate 3333.33 Hz is too low for CFC 1000 (needs > 4155 Hz); "
                            "use a timestep <= 0.0001 s")


def test_a_non_uniform_record_is_resampled_on_its_median_step():
    p = CP.get("hybrid2_50m")
    t, a = _half_sine(235.0)
    keep = np.ones(len(t), bool)
    keep[[10, 200, 450]] = False                     # three samples dropped: the steps are no longer uniform
    g = P.grade_pulse(p, t[keep], a[keep], 0.254, filtered=True)
    assert g["sample_rate_hz"] == pytest.approx(1e5, rel=1e-9)
    assert g["peak_resultant_g"] == 235.0


# -- calibration/protocols.py -------------------------------------------------------------------
G = 9.81


def _peak_g(m, k, h):
    """Exact elastic peak (g) with gravity: the energy balance's root d, then a = k d^1.5 / m."""
    v0 = math.sqrt(2 * G * h)
    d = _brent(lambda d: 0.4 * k / m * d ** 2.5 - G * d - 0.5 * v0 ** 2, 1e-12, 100.0)
    return k / m * d ** 1.5 / G


def _brent(f, lo, hi):
    from scipy import optimize
    return optimize.brentq(f, lo, hi, xtol=1e-15, rtol=1e-14, maxiter=500)


def _k_for(m, peak, h):
    return math.exp(_brent(lambda lk: _peak_g(m, math.exp(lk), h) - peak, math.log(1e2), math.log(1e9)))


def _time_above_ms(m, k, h, level_g):
    """The test's own ODE of m x'' = m g - k x^1.5 with events where k x^1.5 / m crosses level g."""
    from scipy.integrate import solve_ivp
    up = lambda t, y: k / m * max(y[0], 0) ** 1.5 - level_g * G  # noqa: E731
    top = lambda t, y: y[1]  # noqa: E731
    top.terminal, top.direction = True, -1
    s = solve_ivp(lambda t, y: [y[1], G - k / m * max(y[0], 0) ** 1.5], (0, 1), [0.0, math.sqrt(2 * G * h)],
                  events=[up, top], rtol=1e-12, atol=1e-15, method="DOP853")
    if not len(s.t_events[0]):
        return 0.0
    return 2 * (s.t_events[1][0] - s.t_events[0][0]) * 1e3      # the elastic pulse is symmetric about its peak


def test_protocol_names_are_normalised_and_an_unknown_one_is_refused():
    assert CP.get(" Hybrid2-50M ").name == "hybrid2_50m"
    with pytest.raises(CP.ProtocolError) as e:
        CP.get("nope")
    assert str(e.value) == ("unknown protocol='nope'; valid: hybrid3_50m, hybrid2_50m, q3s_frontal, q3s_lateral, "
                            "loyd_infant (or protocol=list)")


def test_the_table_is_read_as_the_cfr_states_it():
    p = CP.get("hybrid2_50m")          # 49 CFR 572.6: 10 in drop, 210-260 g, > 100 g for 0.9-1.5 ms, lateral <= 10 g
    assert (p.heights_m, p.height_tol_m, p.peak_low_g, p.peak_high_g, p.unimodal, p.ringing_max_frac) == \
        ((0.254,), None, 210.0, 260.0, True, None)
    assert (p.duration_level_g, p.duration_min_ms, p.duration_max_ms, p.offaxis_axis, p.offaxis_max_g, p.cfc) == \
        (100.0, 0.9, 1.5, "lateral", 10.0, 1000.0)
    q = CP.get("q3s_frontal")          # 49 CFR 572.212(b): 376.0 +- 1.0 mm
    assert (q.heights_m, q.height_tol_m, q.ringing_max_frac) == ((0.376,), 0.001, 0.1)
    assert CP.get("loyd_infant").uses_subject_corridor and not p.uses_subject_corridor
    assert CP.get("loyd_infant").heights_m == (0.15, 0.3) and CP.get("loyd_infant").unimodal is False
    assert p.corridor(0.254) == (210.0, 260.0, "49 CFR 572.6: 210-260 g")


def test_an_age_group_corridor_needs_a_subject():
    with pytest.raises(CP.ProtocolError) as e:
        CP.get("loyd_infant").corridor(0.3)
    assert str(e.value) == ("protocol=loyd_infant: the corridor is an age group's (test mean +- 1 SD); "
                            "give subject=... (neonate, 5mo, 9mo, 11mo)")


@pytest.mark.parametrize("level_g", [50.0, 100.0, 150.0, 400.0])
def test_time_at_or_above_a_level_against_the_ode(level_g):
    m, k, h = 4.54, 2.0e7, 0.254
    want = _time_above_ms(m, k, h, level_g)
    assert CP.hertz_time_at_or_above_ms(m, k, h, level_g) == pytest.approx(want, rel=1e-8, abs=1e-12)
    if level_g == 400.0:
        assert want == 0.0 and _peak_g(m, k, h) < 400.0


def test_the_peak_and_its_k_against_the_energy_balance():
    assert CP.hertz_peak_g(4.54, 2.0e7, 0.254) == pytest.approx(_peak_g(4.54, 2.0e7, 0.254), rel=1e-10)
    assert CP.k_for_peak(4.54, 235.0, 0.254) == pytest.approx(_k_for(4.54, 235.0, 0.254), rel=1e-9)


def test_duration_rule_reach_rows():
    p = CP.get("hybrid2_50m")
    (row,) = CP.duration_rule_reach(p, 4.54)
    assert (row["height_m"], row["corridor_low_g"], row["corridor_high_g"]) == (0.254, 210.0, 260.0)
    for end, peak in (("low", 210.0), ("high", 260.0)):
        want = _time_above_ms(4.54, _k_for(4.54, peak, 0.254), 0.254, 100.0)
        assert row[f"duration_at_{end}_ms"] == pytest.approx(want, rel=1e-7)
    assert row["duration_min_ms"] <= min(row["duration_at_low_ms"], row["duration_at_high_ms"])
    assert row["duration_max_ms"] >= max(row["duration_at_low_ms"], row["duration_at_high_ms"])
    assert row["reachable"] is bool(row["duration_max_ms"] >= 0.9 and row["duration_min_ms"] <= 1.5)
    assert CP.duration_rule_reach(CP.get("hybrid3_50m")) is None


def test_corridor_middle_k_is_the_geometric_mean_of_each_heights_middle():
    p = CP.get("loyd_infant")
    k, rows = CP.corridor_middle_k(p, 0.534, "neonate")
    mids = []
    for r in rows:
        lo, hi = r["corridor_low_g"], r["corridor_high_g"]
        mids.append(_k_for(0.534, 0.5 * (lo + hi), r["height_m"]))
        assert r["k_low_N_per_m1p5"] == pytest.approx(_k_for(0.534, lo, r["height_m"]), rel=1e-9)
        assert r["k_high_N_per_m1p5"] == pytest.approx(_k_for(0.534, hi, r["height_m"]), rel=1e-9)
        assert r["k_mid_N_per_m1p5"] == pytest.approx(mids[-1], rel=1e-9)
    assert [r["height_m"] for r in rows] == [0.15, 0.3]
    assert k == pytest.approx(math.sqrt(mids[0] * mids[1]), rel=1e-9)
    with pytest.raises(CP.ProtocolError) as e:
        CP.corridor_middle_k(p, -1.0, "neonate")
    assert str(e.value) == "mass_kg=-1.0: give the head's mass in kg (> 0), e.g. mass_kg=4.54"


# -- compare/protocols.py: the duration rule's edges, the verdict word, the Hertz reference -----
def _duration(a_g, level=100.0):
    """grade_pulse's time at or above the hybrid II level (100 g) of samples a_g at DT."""
    p = CP.get("hybrid2_50m")
    t = np.arange(len(a_g)) * DT
    g = P.grade_pulse(p, t, np.asarray(a_g, float), 0.254, filtered=True)
    return {x["rule"]: x for x in g["rules"]}["time_at_or_above_100g"]["measured"]


def test_duration_edges_by_hand():
    ms = DT * 1e3
    assert _duration([0, 50, 90, 50, 0, 0]) == 0.0                          # the peak is below the level
    assert _duration([0, 50, 100, 100, 100, 50, 0, 0]) == pytest.approx(2 * ms, rel=1e-12)   # a plateau at it
    # a shoulder at the level: the stretch starts at its first sample (>=), 100 -> 200 -> 100 back
    assert _duration([0, 100, 100, 200, 300, 200, 100, 0, 0]) == pytest.approx(5 * ms, rel=1e-12)
    assert _duration([0, 60, 140, 220, 150, 70, 0, 0]) == pytest.approx(
        (4 + 50 / 80) * ms - (1 + 40 / 80) * ms, rel=1e-12)               # both crossings interpolated: 3.125 dt
    assert _duration([200, 150, 50, 0, 0]) == pytest.approx((1 + 50 / 100) * ms, rel=1e-12)   # starts above
    assert _duration([0, 0, 50, 150, 200]) == pytest.approx((4 - (2 + 50 / 100)) * ms, rel=1e-12)  # ends above


def test_the_verdict_word():
    rec = {"passed": True, "not_graded": []}
    assert P.verdict_word(rec) == "PASS" and P.verdict_word(rec, passed=False) == "FAIL"
    rec = {"passed": False, "not_graded": ["lateral_component", "ringing_after_pulse"]}
    assert P.verdict_word(rec) == "FAIL on the graded rules; not graded: lateral_component, ringing_after_pulse"
    assert P.verdict_word(rec, passed=True).startswith("PASS on the graded rules")


def test_hertz_reference_records_against_the_energy_balance():
    p = CP.get("hybrid3_50m")
    ref = P.hertz_reference(p, 4.54, radius_m=0.1)
    (row,) = ref["per_height"]
    lo, hi = 225.0, 275.0
    for w, exact in (("low", lo), ("mid", 250.0), ("high", hi)):
        assert row[f"cfc_peak_change_at_k_{w}_pct"] == pytest.approx(
            (row[f"filtered_peak_at_k_{w}_g"] / exact - 1) * 100, rel=1e-6, abs=1e-9)
        assert row[f"E_star_{w}_Pa"] == pytest.approx(0.75 * row[f"k_{w}_N_per_m1p5"] / math.sqrt(0.1), rel=1e-12)
    k_mid = _k_for(4.54, 250.0, 0.376)
    assert row["k_mid_N_per_m1p5"] == pytest.approx(k_mid, rel=1e-9)
    # pulse width = twice the time to the maximum compression, by the test's own ODE
    from scipy.integrate import solve_ivp
    top = lambda t, y: y[1]  # noqa: E731
    top.terminal, top.direction = True, -1
    s = solve_ivp(lambda t, y: [y[1], G - k_mid / 4.54 * max(y[0], 0) ** 1.5], (0, 1), [0.0, math.sqrt(2 * G * 0.376)],
                  events=[top], rtol=1e-12, atol=1e-15, method="DOP853")
    assert row["pulse_width_mid_ms"] == pytest.approx(2e3 * s.t_events[0][0], rel=1e-8)
    assert (ref["radius_m"], ref["mass_kg"], ref["protocol"], ref["cfc"]) == (0.1, 4.54, "hybrid3_50m", 1000.0)
    assert ref["law"] == "m x'' = m g - k x^1.5 (elastic, gravity during contact; engines.hertz)"
    assert ref["k_mid_rule"] == "the k of the corridor's middle"
    assert ref["E_star_mid_Pa"] == pytest.approx(0.75 * ref["k_mid_N_per_m1p5"] / math.sqrt(0.1), rel=1e-12)
    two = P.hertz_reference(CP.get("loyd_infant"), 0.534, subject="neonate")
    assert two["k_mid_rule"] == "geometric mean over the heights of each height's corridor-middle k"
    assert "E_star_mid_Pa" not in two and two["radius_m"] is None


def _grade(name, a_g, filtered=True, dt=DT):
    p = CP.get(name)
    t = np.arange(len(a_g)) * dt
    return P.grade_pulse(p, t, np.asarray(a_g, float), p.heights_m[0], filtered=filtered)


def test_no_sampling_note_at_or_above_ten_times_cfc():
    t = np.arange(400) * 8e-5                                      # 12.5 kHz, unfiltered: no note
    a = 250.0 * np.clip(np.sin(np.pi * t / 3e-3), 0, None) * (t < 3e-3)
    assert _grade("hybrid3_50m", a, filtered=False, dt=8e-5)["notes"] == []
    assert _grade("hybrid3_50m", a[::1], filtered=False, dt=1e-4)["notes"] == []     # exactly 10 kHz


def test_a_trough_at_exactly_ten_percent_does_not_end_the_pulse():
    # 25 g = 10 % of 250 g is not below 10 %: the pulse goes on to the 0 at index 6; ringing is then 0
    g = _grade("hybrid3_50m", [0, 100, 250, 25, 30, 20, 0, 0, 0, 0])
    ring = {x["rule"]: x for x in g["rules"]}["ringing_after_pulse"]
    assert ring["measured"] == 0.0
    g = _grade("hybrid3_50m", [0, 100, 250, 24, 30, 20, 0, 0, 0, 0])            # below 10 %: ends there
    ring = {x["rule"]: x for x in g["rules"]}["ringing_after_pulse"]
    assert ring["measured"] == pytest.approx(30 / 250 * 100, rel=1e-12)


def test_a_second_mode_rising_at_the_end_of_the_record_counts():
    g = _grade("hybrid2_50m", [0, 100, 235, 150, 94, 94, 129, 141])     # ends on a 141 g top: prominence 47 g
    uni = {x["rule"]: x for x in g["rules"]}["unimodal"]
    assert uni["note"] == "2 mode(s)" and uni["measured"] == pytest.approx((141 - 94) / 235 * 100, rel=1e-12)
    off = {x["rule"]: x for x in g["rules"]}["lateral_component"]
    assert off["unit"] == "g"


def test_duration_rule_reach_when_reachable_and_with_an_age_group_corridor():
    import dataclasses
    wide = dataclasses.replace(CP.get("hybrid2_50m"), duration_min_ms=0.1, duration_max_ms=5.0)
    (row,) = CP.duration_rule_reach(wide, 4.54)
    assert row["reachable"] is True and 0.1 <= row["duration_max_ms"] and row["duration_min_ms"] <= 5.0
    loyd = dataclasses.replace(CP.get("loyd_infant"), duration_level_g=20.0, duration_min_ms=1.0, duration_max_ms=30.0)
    rows = CP.duration_rule_reach(loyd, 0.534, "neonate")
    for r, h in zip(rows, (0.15, 0.3)):
        lo, hi, _ = CP.infant_corridor("neonate", h)
        assert (r["corridor_low_g"], r["corridor_high_g"]) == (lo, hi)
        want = _time_above_ms(0.534, _k_for(0.534, lo, h), h, 20.0)
        assert r["duration_at_low_ms"] == pytest.approx(want, rel=1e-7)


# ---- survivors of a fresh 1/10 sample (offset 1) at today's code, 2026-12-18 -------------------------
def test_time_at_or_above_runs_to_the_end_of_a_record_that_ends_above_the_level():
    """A record that ends while a is still at or above the level: the stretch runs to the last sample
    (no interpolation past it)."""
    t = np.arange(5) * 1e-4
    a = np.array([0.0, 50.0, 100.0, 100.0, 100.0])
    assert P._time_at_or_above(t, a, 60.0, 2) == pytest.approx(4e-4 - (1e-4 + 1e-4 * 10 / 50), rel=1e-12)


def test_a_jittered_time_base_is_resampled_onto_a_uniform_grid_to_its_end():
    """Times 1e-4 s apart with a 5e-9 s jitter (5e-5 of a step: more than the 1e-6 relative the CFC
    recursion tolerates, though below numpy's default absolute 1e-8): resampled, uniformly, over the
    whole record, the last time included."""
    rng = np.random.default_rng(3)
    t = np.arange(200) * 1e-4 + rng.uniform(-5e-9, 5e-9, 200)
    a = np.sin(t * 3e3)
    tu, dt, (au,) = P._uniform(t, a)
    assert dt == pytest.approx(float(np.median(np.diff(t))), rel=0)
    np.testing.assert_allclose(np.diff(tu), dt, rtol=1e-9, atol=0)
    assert tu[0] == t[0] and abs(tu[-1] - t[-1]) <= 0.5 * dt and len(tu) == 200
    np.testing.assert_allclose(au, np.interp(tu, t, a), rtol=0, atol=0)
    tu2, _, (a2,) = P._uniform(np.arange(200) * 1e-4, a)      # already uniform: kept as given
    np.testing.assert_array_equal(a2, a)


def test_another_cfc_class_filters_with_its_own_cutoff():
    """A protocol of CFC 180 (as SAE J211 uses for some channels): the graded peak is the CFC 180
    filtered peak (engines.metrics.cfc_filter at 180), well below the CFC 1000 one of the same pulse."""
    import dataclasses
    from hertz_head_drop.engines.metrics import cfc_filter
    p = dataclasses.replace(CP.get("hybrid2_50m"), cfc=180.0)
    t, a = _half_sine(235.0)
    g = P.grade_pulse(p, t, a, 0.254)
    want = float(np.max(cfc_filter(a, 1 / DT, 180.0)))
    assert g["cfc"] == 180.0 and g["peak_resultant_g"] == pytest.approx(want, rel=1e-12)
    assert want < 0.95 * float(np.max(cfc_filter(a, 1 / DT, 1000.0)))


def test_ringing_just_above_its_limit_fails_and_an_unended_pulse_names_the_limit():
    """Hybrid III's ringing limit is 10 % of the peak: a bump of 10.05 % fails it; a record that ends
    before the main pulse does is not graded, and says the same limit."""
    p = CP.get("hybrid3_50m")
    t, a = _half_sine(250.0, bump_frac=0.1005)
    r = {x["rule"]: x for x in P.grade_pulse(p, t, a, 0.376, filtered=True)["rules"]}["ringing_after_pulse"]
    assert r["measured"] == pytest.approx(10.05, rel=1e-6) and r["limit"] == "< 10 % of peak" and r["pass"] is False
    t, a = _half_sine(250.0, n=100)                   # cut at sample 100, mid-pulse
    r = {x["rule"]: x for x in P.grade_pulse(p, t, a, 0.376, filtered=True)["rules"]}["ringing_after_pulse"]
    assert r["pass"] is None and r["limit"] == "< 10 % of peak" and math.isnan(r["measured"])
    assert r["note"] == "not graded: the record ends before the main pulse does"


@pytest.mark.parametrize("mass", [0.0, -1.0, math.nan, None])
def test_a_bad_reference_mass_is_named(mass):
    with pytest.raises(CP.ProtocolError) as e:
        P.hertz_reference(CP.get("hybrid3_50m"), mass)
    assert str(e.value) == f"mass_kg={mass!r}: give the head's mass in kg (> 0), e.g. mass_kg=4.54"
