"""Independent oracles for the certification-protocol grading (issue 27): the off-axis limit
on the magnitude of the component, the corridor's stiffness range as the intersection of the
per-height ranges (each from the test's own energy balance), and the guard for corridor rows
the paper prints without an SD."""
from __future__ import annotations

import csv
import math

import numpy as np
import pytest
from scipy import optimize

from hertz_head_drop.calibration import protocols as CP
from hertz_head_drop.compare import protocols as P
from hertz_head_drop.scenes import registry

G = 9.81


def _peak_g(m, k, h):
    """Peak contact acceleration (g) of m x'' = m g - k x^1.5 from v0 = sqrt(2 g h): the max
    compression d solves (2/5) k d^2.5 = m v0^2/2 + m g d (energy), and a = k d^1.5 / m."""
    v0sq = 2 * G * h
    d = optimize.brentq(lambda d: 0.4 * k * d ** 2.5 - 0.5 * m * v0sq - m * G * d, 1e-12, 10.0, xtol=1e-15, rtol=1e-14)
    return k * d ** 1.5 / m / G


def _k_for(m, a_g, h):
    return math.exp(optimize.brentq(lambda lk: _peak_g(m, math.exp(lk), h) - a_g, 0.0, 30.0, xtol=1e-13, rtol=1e-13))


def _pulse(n=3000, dt=1e-5, width=0.004, amp=1.0):
    t = np.arange(n) * dt
    return t, amp * np.where(t < width, np.sin(np.pi * t / width), 0.0) ** 2


@pytest.mark.parametrize("name", ["hybrid3_50m", "q3s_lateral"])
def test_offaxis_limit_is_on_the_magnitude_of_the_component(name):
    p = P.get(name)
    t, s = _pulse()
    a = 0.5 * (p.peak_low_g + p.peak_high_g) * s
    lim = p.offaxis_max_g
    rule = f"{p.offaxis_axis}_component"
    # a component swinging negative beyond the limit (its signed maximum stays under it) fails
    off = lim * (0.5 * np.roll(s, 400) - 1.6 * s)
    g = P.grade_pulse(p, t, a, p.heights_m[0], offaxis_g=off, filtered=True)
    r = next(x for x in g["rules"] if x["rule"] == rule)
    assert off.max() < lim and r["measured"] == pytest.approx(1.6 * lim, rel=1e-6) and r["pass"] is False
    assert g["passed"] is False
    # the same magnitude under the limit passes (either sign)
    for sign in (1, -1):
        g = P.grade_pulse(p, t, a, p.heights_m[0], offaxis_g=sign * 0.9 * lim * s, filtered=True)
        r = next(x for x in g["rules"] if x["rule"] == rule)
        assert r["measured"] == pytest.approx(0.9 * lim, rel=1e-6) and r["pass"] is True


@pytest.mark.parametrize("subject", ["neonate", "9mo"])
def test_corridor_k_range_is_the_intersection_of_the_per_height_closed_forms(subject):
    p = P.get("loyd_infant")
    m, R = 0.6, 0.055
    ref = P.hertz_reference(p, m, radius_m=R, subject=subject, timestep_s=2e-5)
    want = []
    for h, row in zip(p.heights_m, ref["per_height"]):
        lo, hi, _ = CP.infant_corridor(subject, h)
        k_lo, k_hi, k_mid = _k_for(m, lo, h), _k_for(m, hi, h), _k_for(m, 0.5 * (lo + hi), h)
        # both root finds stop at 1e-12..1e-13 relative; the k's agree to 1e-9
        assert (row["k_low_N_per_m1p5"], row["k_high_N_per_m1p5"], row["k_mid_N_per_m1p5"]) == \
            pytest.approx((k_lo, k_hi, k_mid), rel=1e-9)
        assert row["E_star_low_Pa"] == pytest.approx(k_lo / (4 / 3 * math.sqrt(R)), rel=1e-9)   # paper Eq. 2
        assert row["k_over_m_high_per_s2"] == pytest.approx(k_hi / m, rel=1e-9)
        want.append((k_lo, k_hi, k_mid))
    inter = (max(w[0] for w in want), min(w[1] for w in want))
    union = (min(w[0] for w in want), max(w[1] for w in want))
    assert union != pytest.approx(inter, rel=1e-3)            # the two heights' ranges really differ
    assert (ref["k_low_N_per_m1p5"], ref["k_high_N_per_m1p5"]) == pytest.approx(inter, rel=1e-9)
    assert ref["range_exists"] == (inter[0] <= inter[1])
    assert ref["E_star_high_Pa"] == pytest.approx(inter[1] * 0.75 / math.sqrt(R), rel=1e-9)
    gm = math.exp(np.mean([math.log(w[2]) for w in want]))
    assert ref["k_mid_N_per_m1p5"] == pytest.approx(gm, rel=1e-9)
    k, rows = CP.corridor_middle_k(p, m, subject)
    assert k == pytest.approx(gm, rel=1e-9) and [r["k_low_N_per_m1p5"] for r in rows] == \
        pytest.approx([w[0] for w in want], rel=1e-9)


def _rows_without_sd():
    with open(registry.data_file("infant_drop_tests.csv"), newline="") as f:
        return sorted({(r["subject"], float(r["height_m"])) for r in csv.DictReader(f)
                       if r["kind"] == "test" and r["direction"] == "all" and r["quantity"] == "peak_accel_g"
                       and not r["sd"].strip()})


def test_corridor_rows_without_an_sd_are_refused_in_one_line():
    rows = _rows_without_sd()
    assert len(rows) >= 10        # the paper's individual subjects (Tables 5, 6) carry no SD
    for subj, h in rows:
        with pytest.raises(CP.ProtocolError, match=r"no infant corridor .* prints no SD"):
            CP.infant_corridor(subj, h)
        with pytest.raises(CP.ProtocolError, match="no infant corridor"):
            P.get("loyd_infant").corridor(h, subj)


def test_corridor_with_an_sd_is_mean_plus_minus_one_sd():
    lo, hi, src = CP.infant_corridor("neonate", 0.15)      # Table 5: 39.29 +- 9.62 g (the paper's print)
    assert (lo, hi) == pytest.approx((39.29 - 9.62, 39.29 + 9.62), abs=1e-12)
