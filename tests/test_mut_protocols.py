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
