"""Mutation-found gaps in calibration/paper_model.py (issue 27 item 1): the pulse-width inversion
against the test's own ODE (with and without gravity), the modulus inversion through Eq. 2 written
here, the age interpolation by hand between the paper's groups and its messages, and the range
estimate's rows (pulse widths against the test's own ODE, band order, the E_mean row's k)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from hertz_head_drop.calibration import paper_model as pm
from hertz_head_drop.scenes import registry

G = 9.81


def _pulse_s(m, k, v0, g):
    top = lambda t, y: y[1]  # noqa: E731
    top.terminal, top.direction = True, -1
    s = solve_ivp(lambda t, y: [y[1], g - k / m * max(y[0], 0) ** 1.5], (0, 1), [0.0, v0], events=[top],
                  rtol=1e-12, atol=1e-15, method="DOP853")
    return 2 * s.t_events[0][0]          # the elastic pulse is symmetric about its maximum compression


@pytest.mark.parametrize("gravity", [False, True])
def test_stiffness_from_pulse_reproduces_the_pulse(gravity):
    m, tau, h = 1.2, 0.0125, 0.3
    k = pm.stiffness_from_pulse(tau, m, h, contact_gravity=gravity)
    assert _pulse_s(m, k, math.sqrt(2 * G * h), G if gravity else 0.0) == pytest.approx(tau, rel=1e-9)
    assert pm.v_free_fall(h) == pytest.approx(math.sqrt(2 * G * h), rel=1e-15)


def test_modulus_from_stiffness_inverts_eq_2():
    k, R, nu = 2.4e5, 0.06, 0.45
    E = pm.modulus_from_stiffness(k, R, nu, "aluminium")
    al = registry.surface("aluminium")
    e_star = 1 / ((1 - nu ** 2) / E + (1 - al.poisson ** 2) / al.modulus_Pa)        # Eq. 2a
    assert 4 / 3 * e_star * math.sqrt(R) == pytest.approx(k, rel=1e-12)          # Eq. 2


def test_properties_at_age_interpolate_linearly_between_the_groups():
    ages = [v[0] for v in pm.PAPER_GROUPS.values()]
    ks = [v[1] for v in pm.PAPER_GROUPS.values()]
    es = [v[2] for v in pm.PAPER_GROUPS.values()]
    mid = 0.5 * (ages[1] + ages[2])
    k, e = pm.properties_at_age(mid, source="paper")
    assert float(k) == pytest.approx(0.5 * (ks[1] + ks[2]), rel=1e-15) and float(e) == pytest.approx(0.5 * (es[1] + es[2]))
    k0, _ = pm.properties_at_age(0.0, source="ours")
    assert float(k0) == pytest.approx(registry.drop("neonate").stiffness_N_per_m1p5, rel=1e-15)
    assert float(pm.properties_at_age(0.0, source="paper")[0]) == ks[0] and float(pm.properties_at_age(11)[1]) == es[-1]
    for bad in (-0.1, 11.5, float("nan")):
        with pytest.raises(ValueError, match="age_months must be within 0-11"):
            pm.properties_at_age(bad)
    with pytest.raises(ValueError, match="source = 'x'; valid: 'ours', 'paper'"):
        pm.properties_at_age(3, source="x")


@pytest.mark.parametrize("gravity", [False, True])
def test_range_estimate_rows_against_the_ode(gravity):
    rows = pm.range_estimate("9mo", contact_gravity=gravity)
    assert [r["band"] for r in rows[::2]] == ["E_low (pulse mean + SD)", "E_mean", "E_high (pulse mean - SD)"]
    head = registry.subject("9mo")
    for r in rows:
        v0 = math.sqrt(2 * G * r["height_m"])
        assert r["pulse_width_ms"] == pytest.approx(
            1e3 * _pulse_s(head.mass_kg, r["stiffness_N_per_m1.5"], v0, G if gravity else 0.0), rel=1e-8)
    ks = [r["stiffness_N_per_m1.5"] for r in rows[::2]]
    assert ks[0] < ks[1] < ks[2]                       # a shorter pulse is the stiffer head
    assert rows[2]["stiffness_N_per_m1.5"] == pytest.approx(registry.drop("9mo").stiffness_N_per_m1p5, rel=1e-12)
    with pytest.raises(ValueError, match="has no infant group"):
        pm.range_estimate("aprica")


# ---- survivors of an unseen 1/10 sample (offset 5) of 2026-12-18 ----------------------------------
def test_the_model_building_table_rows_against_the_papers_values():
    """Every group x reading, each row its reading's description, the paper's stated k and E
    (Results 2, written in PAPER_GROUPS) and the residuals recomputed here from the row's own k and E."""
    rows = pm.model_building_table()
    assert len(rows) == len(pm.PAPER_GROUPS) * len(pm.READINGS)
    for r in rows:
        _, k_p, e_p = pm.PAPER_GROUPS[r["group"]]
        assert r["description"] == pm.READINGS[r["reading"]][0]
        assert (r["paper_stiffness_N_per_m1p5"], r["paper_modulus_Pa"]) == (k_p, e_p)
        assert r["modulus_residual_pct"] == pytest.approx((r["modulus_Pa"] / e_p - 1) * 100, rel=1e-12)
        assert r["stiffness_residual_pct"] == pytest.approx((r["stiffness_N_per_m1p5"] / k_p - 1) * 100, rel=1e-12)


def test_an_unknown_reading_is_named_with_the_valid_ones():
    with pytest.raises(ValueError) as e:
        pm.build_group("9mo", "bogus")
    assert str(e.value) == f"unknown reading 'bogus'; valid: {', '.join(pm.READINGS)}"


def test_range_estimate_rows_carry_their_bands_pulse_width():
    rows = pm.range_estimate("9mo")
    tau, sd = pm.GROUP_PULSE_30CM_S["9mo"], pm.GROUP_PULSE_30CM_SD_S["9mo"]
    want = {"E_low (pulse mean + SD)": tau + sd, "E_mean": tau, "E_high (pulse mean - SD)": tau - sd}
    assert {r["band"] for r in rows} == set(want) and len(rows) == 6
    for r in rows:
        assert set(r) == {"subject", "group", "band", "pulse_width_30cm_ms", "modulus_Pa", "stiffness_N_per_m1.5",
                          "height_m", "peak_accel_g", "pulse_width_ms"}
        assert r["pulse_width_30cm_ms"] == pytest.approx(want[r["band"]] * 1e3, rel=1e-15)
