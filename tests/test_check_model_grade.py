"""check_model's grading (``Checker._grade``) on hand-built trajectories whose departures from
Hertz are known by construction: a contact force scaled by 1.10 (+10 % peak, +26.9 % HIC, same
pulse), a head that turned, a second strike, a rigid contact, a head that never rebounds. Every
row, note and fit field the report prints is checked against the construction, the closed-form
Hertz peaks, the infant corridor read from data/ by the test, or text written here."""
from __future__ import annotations

import math

import numpy as np
import pandas as pd
import pytest

from tests.helpers import require

require("mujoco")

from tests.test_claims_check_model import _test_corridor  # noqa: E402  (its infant-corridor reader)

from hertz_head_drop.compare import check_model as cm  # noqa: E402
from hertz_head_drop.compare import check_stages  # noqa: E402  (the module Checker looks the corridor up in)
from hertz_head_drop.engines.base import Trajectory  # noqa: E402
from hertz_head_drop.engines.hertz import HertzEngine, history_gravity, peaks_gravity  # noqa: E402
from hertz_head_drop.scenes import G_MPS2  # noqa: E402
from hertz_head_drop.flags import for_command_line  # noqa: E402

SUBJECT, H, DT = "9mo", 0.3, 1e-4
MASS = 0.9        # kg: a user's head mass, not the subject's


def _corridor(quantity):
    """The infant corridor of the subject (registry name P14M) at H, with or without its SD."""
    return _test_corridor("P14M", H, quantity, require_sd=False)


def _checker(tol=5.0, hic_tol=10.0):
    return cm.Checker("mujoco", SUBJECT, "aluminium", [H], DT, tol, hic_tol)


def _scene():
    return cm.reference_scene(SUBJECT, "aluminium", H, MASS, DT)


def _engine_like(scale=1.0, tail_ms=4.0, info=None):
    """The exact gravity history sampled every DT from 1 ms before touchdown to tail_ms after
    separation (free flight outside), with the contact force scaled by ``scale``."""
    sc = _scene()
    m, k, v0 = sc.mass_kg, sc.stiffness_N_per_m1p5, sc.v0_mps
    tau = float(peaks_gravity(m, k, v0, 9.81).pulse_width_s)
    t = np.round(np.arange(-1e-3, tau + tail_ms * 1e-3, DT), 12)
    x, v, a = history_gravity(m, k, v0, 9.81, t)
    a = a * scale
    return Trajectory(t_s=t, x_m=x, v_mps=v, a_mps2=a, force_N=a * m, mass_kg=m, engine="synthetic",
                      scene=sc.name, contact_gravity=True, info=dict({"v0_mps": v0}, **(info or {})))


def _grade(tr, checker=None, stage="isolated_head"):
    sc = _scene()
    ref = HertzEngine(contact_gravity=True).simulate(sc)
    rows, traces, fits, notes = [], {}, [], []
    m, mh = (checker or _checker())._grade(stage, H, sc, tr, ref, rows, traces, fits, notes)
    return pd.DataFrame(rows).set_index("metric"), fits, notes, traces, m, mh, ref


def test_a_force_10_pct_high_fails_peak_and_hic_and_passes_pulse_and_compression():
    tr = _engine_like(scale=1.10)
    rows, fits, notes, traces, m, mh, ref = _grade(tr)
    assert list(rows.index) == ["peak_accel_g", "pulse_width_ms", "max_compression_mm", "hic15",
                                "time_to_peak_ms", "peak_force_N"]
    assert (rows.stage == "isolated_head").all() and (rows.height_m == H).all()
    assert rows.unit.to_dict() == {"peak_accel_g": "g", "pulse_width_ms": "ms", "max_compression_mm": "mm",
                                   "hic15": "-", "time_to_peak_ms": "ms", "peak_force_N": "N"}
    sc = _scene()
    p = peaks_gravity(MASS, sc.stiffness_N_per_m1p5, sc.v0_mps, 9.81)
    # the Hertz column is the closed form for the user's mass (sampling: the apex is a sample)
    assert rows.at["peak_accel_g", "hertz"] == pytest.approx(float(p.peak_accel_mps2) / G_MPS2, rel=1e-9)
    assert rows.at["max_compression_mm", "hertz"] == pytest.approx(float(p.max_compression_m) * 1e3, rel=1e-9)
    assert rows.at["pulse_width_ms", "hertz"] == pytest.approx(float(p.pulse_width_s) * 1e3, rel=1e-9)
    # departures by construction: force x 1.10; HIC ~ a^2.5 -> x 1.1^2.5; x(t) and the pulse unchanged.
    # Tolerances: the model trace is sampled at 1e-4 s against the reference's 2001 samples
    assert rows.at["peak_accel_g", "departure_pct"] == pytest.approx(10.0, abs=0.05)
    assert rows.at["peak_force_N", "departure_pct"] == pytest.approx(10.0, abs=0.05)
    assert rows.at["hic15", "departure_pct"] == pytest.approx((1.1 ** 2.5 - 1) * 100, abs=0.1)
    assert abs(rows.at["pulse_width_ms", "departure_pct"]) < 0.01
    assert abs(rows.at["max_compression_mm", "departure_pct"]) < 0.05
    for q in ("peak_accel_g", "pulse_width_ms", "max_compression_mm", "hic15", "time_to_peak_ms", "peak_force_N"):
        assert rows.at[q, "departure_pct"] == pytest.approx((rows.at[q, "model"] / rows.at[q, "hertz"] - 1) * 100,
                                                           rel=1e-12)
    assert rows.tol_pct.loc[["peak_accel_g", "pulse_width_ms", "max_compression_mm", "hic15"]].tolist() == \
        [5.0, 5.0, 5.0, 10.0]
    assert rows.loc[["time_to_peak_ms", "peak_force_N"], "tol_pct"].isna().all()     # reported, not graded
    assert rows.at["peak_accel_g", "pass"] is False and rows.at["hic15", "pass"] is False
    assert rows.at["pulse_width_ms", "pass"] is True and rows.at["max_compression_mm", "pass"] is True
    assert rows.at["time_to_peak_ms", "pass"] is pd.NA and rows.at["peak_force_N", "pass"] is pd.NA
    assert notes == [] and traces[H][0] is tr and traces[H][1] is ref
    assert m["peak_accel_g"] == rows.at["peak_accel_g", "model"] and mh["peak_accel_g"] == rows.at["peak_accel_g", "hertz"]
    # the corridor columns: the all-direction infant test value of data/infant_drop_tests.csv, +-1 SD
    for q in ("peak_accel_g", "pulse_width_ms", "hic15", "max_compression_mm"):
        c = _corridor(q)
        if c is None:
            assert math.isnan(rows.at[q, "test_mean"]) and rows.at[q, "corridor_source"] == ""
            assert rows.at[q, "inside_corridor"] is pd.NA
            continue
        mean, sd, table = c
        assert rows.at[q, "test_mean"] == mean and rows.at[q, "corridor_source"] == f"test ({table})"
        if math.isnan(sd):
            assert math.isnan(rows.at[q, "corridor_low"]) and rows.at[q, "inside_corridor"] is pd.NA
            continue
        assert (rows.at[q, "corridor_low"], rows.at[q, "corridor_high"]) == (mean - sd, mean + sd)
        assert rows.at[q, "inside_corridor"] == (mean - sd <= rows.at[q, "model"] <= mean + sd)
    # the premise: two corridors exist here, and the +10 % peak leaves one of them
    assert not math.isnan(_corridor("peak_accel_g")[1]) and not math.isnan(_corridor("pulse_width_ms")[1])
    assert _corridor("max_compression_mm") is None


def test_the_tolerance_is_two_sided_and_inclusive():
    low = _grade(_engine_like(scale=0.90))[0]
    assert low.at["peak_accel_g", "departure_pct"] == pytest.approx(-10.0, abs=0.05)
    assert low.at["peak_accel_g", "pass"] is False                    # -10 % is 10 % off, not "under 5 %"
    dep = low.at["peak_accel_g", "departure_pct"]
    at_edge = _grade(_engine_like(scale=0.90), _checker(tol=abs(dep), hic_tol=100.0))[0]
    assert at_edge.at["peak_accel_g", "pass"] is True and at_edge.at["hic15", "pass"] is True
    just_inside = _grade(_engine_like(scale=1.03))[0]
    assert just_inside.at["peak_accel_g", "pass"] is True and just_inside.at["hic15", "pass"] is True


def test_fit_record_of_a_clean_strike():
    tr = _engine_like(scale=1.10, info={"max_head_contacts": 1})
    _, fits, *_ = _grade(tr)
    (f,) = fits
    sc = _scene()
    assert f["stage"] == "isolated_head" and f["height_m"] == H
    assert f["max_tilt_deg"] == 0.0 and f["tilt_over_limit"] is False
    assert math.isnan(f["second_strike_ms"]) and f["max_head_contacts"] == 1
    # F = 1.1 k x^1.5 on the loading branch: the least-squares k_eff and the log-log exponent
    assert f["k_eff_N_per_m1p5"] == pytest.approx(1.1 * sc.stiffness_N_per_m1p5, rel=1e-9)
    assert f["exponent"] == pytest.approx(1.5, abs=1e-9)
    # a(t) is 10 % high everywhere in contact: the RMS is 10 % of the RMS of a_ref/peak, about 6.4 %
    ref = HertzEngine(contact_gravity=True).simulate(sc)
    want = 10 * math.sqrt(float(np.mean((ref.a_mps2 / ref.a_mps2.max()) ** 2)))
    assert f["curve_rms_pct"] == pytest.approx(want, rel=1e-3)         # interpolation of the 1e-4 s trace
    assert math.isnan(_grade(_engine_like())[1][0]["max_head_contacts"])    # not reported by the engine: NaN


@pytest.mark.parametrize("key", ["tilt_deg", "max_tilt_deg"])
def test_a_head_that_turned_more_than_10_deg_is_noted(key):
    tr = _engine_like()
    t_sep = tr.t_s[np.flatnonzero(tr.force_N > 0)[-1]]
    # a turn to 12.5 deg during the impact (held on the first sample after it), then a tumble to
    # 40 deg (not graded)
    tilt = np.where(tr.t_s <= t_sep + 1.5 * DT, 12.5 * np.clip(tr.t_s / t_sep, 0, 1), 40.0)
    info = {"tilt_deg": tilt} if key == "tilt_deg" else {"max_tilt_deg": 12.5}
    tr = _engine_like(info=info)
    _, fits, notes, *_ = _grade(tr, stage="whole_model")
    turned = fits[0]["max_tilt_deg"]
    assert turned == pytest.approx(12.5, rel=1e-12)
    assert fits[0]["tilt_over_limit"] is True
    assert notes[0].endswith("(the pose is the tool's head-leading one: scenarios=... grades a fall of your own)")
    assert [for_command_line(n) for n in notes] == [f"whole_model 0.3 m: the head turned {turned:.1f} deg during the graded impact (limit 10 deg): "
                     "the contact point moved and the compression (its centre's drop) is partly rotation; the "
                     "impact is not a centred Hertz strike (the pose is the tool's head-leading one: --scenario "
                     "grades a fall of your own)"]   # (issue 23: no --impact-site advice for the tool's own pose)
    iso = _grade(_engine_like(info=info))[2]
    assert iso[0].endswith("(choose an impact_site=... under the centre of mass)")
    assert for_command_line(iso[0]).endswith("(choose an --impact-site under the centre of mass)")
    ok = _grade(_engine_like(info={"max_tilt_deg": 10.0}))
    assert ok[2] == [] and ok[1][0]["tilt_over_limit"] is False and ok[1][0]["max_tilt_deg"] == 10.0


def test_a_second_strike_is_cut_off_and_noted():
    tr = _engine_like(tail_ms=6.0)
    t = tr.t_s
    tau = float(peaks_gravity(MASS, _scene().stiffness_N_per_m1p5, _scene().v0_mps, 9.81).pulse_width_s)
    bump = (t > tau + 3e-3) & (t < tau + 4e-3)
    F = tr.force_N + np.where(bump, 0.2 * tr.force_N.max(), 0.0)
    tr2 = Trajectory(t, tr.x_m, tr.v_mps, F / MASS, F, MASS, "synthetic", tr.scene, True, info=dict(tr.info))
    rows, fits, notes, *_ = _grade(tr2)
    k2 = int(np.argmax(bump))
    assert fits[0]["second_strike_ms"] == pytest.approx(t[k2] * 1e3, rel=1e-12)
    assert len(notes) == 1 and notes[0].startswith(f"isolated_head 0.3 m: second strike at {t[k2] * 1e3:.1f} ms")
    assert "not graded" in notes[0]
    clean = _grade(_engine_like(tail_ms=6.0))[0]
    pd.testing.assert_series_equal(rows.model, clean.model)          # the first impact alone is graded


def test_a_rigid_contact_is_noted_with_v0_over_dt():
    sc = _scene()
    t = np.round(np.arange(-1e-3, 5e-3, DT), 12)
    x = np.where(t < 0, sc.v0_mps * t, np.where(t <= 2 * DT, 1e-5, -sc.v0_mps * (t - 2 * DT)))
    x[np.isclose(t, 0.0, atol=1e-12)] = 0.0
    F = np.where((t > 0) & (t <= 2 * DT), MASS * sc.v0_mps / DT, 0.0)
    v = np.where(t < DT, sc.v0_mps, -sc.v0_mps)
    tr = Trajectory(t, x, v, F / MASS, F, MASS, "synthetic", sc.name, True, info={"v0_mps": sc.v0_mps})
    _, _, notes, *_ = _grade(tr)
    pk = MASS * sc.v0_mps / DT / MASS / G_MPS2
    assert notes[0].endswith("(e.g. apply=... an exported calibration)")
    assert [for_command_line(n) for n in notes] == [f"isolated_head 0.3 m: the contact is rigid: the head stopped within 2 step(s) of 0.0001 s, "
                     f"so its peak ({pk:.4g} g; v0/dt = {sc.v0_mps / DT / G_MPS2:.4g} g) is set by the timestep, not "
                     "by the head, and is no measure of it; give the head a compliant contact (e.g. --apply an "
                     "exported calibration)"]


def test_a_head_that_stays_on_the_plane_fails_its_pulse_and_is_noted():
    tr = _engine_like()
    stuck_x = np.where(tr.t_s > 0, np.maximum(tr.x_m, 1e-4), tr.x_m)
    stuck = Trajectory(tr.t_s, stuck_x, tr.v_mps, tr.a_mps2, tr.force_N, MASS, "synthetic", tr.scene, True,
                       info=dict(tr.info))
    rows, fits, notes, *_ = _grade(stuck)
    assert math.isnan(rows.at["pulse_width_ms", "model"]) and rows.at["pulse_width_ms", "pass"] is False
    assert rows.at["peak_accel_g", "pass"] is True             # the force itself is Hertz's
    assert math.isnan(fits[0]["curve_rms_pct"])
    assert len(notes) == 1 and notes[0].startswith(
        f"isolated_head 0.3 m: the head did not rebound within the {tr.t_s[-1] * 1e3:.0f} ms simulated")


def test_the_corridor_is_inclusive_at_both_ends(monkeypatch):
    """mean +- 1 SD, both ends inside (as engine_runs.in_corridor): a corridor whose lower end is
    the model's peak exactly, then one whose upper end is."""
    tr = _engine_like(scale=1.10)
    peak = _grade(tr)[0].at["peak_accel_g", "model"]
    for mean in (peak + 5.0, peak - 5.0):
        monkeypatch.setattr(check_stages, "_corridor", lambda *a, mean=mean: {"peak_accel_g": (mean, 5.0, "test (Table X)")})
        rows = _grade(tr)[0]
        assert rows.at["peak_accel_g", "model"] in (rows.at["peak_accel_g", "corridor_low"],
                                                    rows.at["peak_accel_g", "corridor_high"])
        assert rows.at["peak_accel_g", "inside_corridor"] is True
        assert rows.at["peak_accel_g", "corridor_source"] == "test (Table X)"


def test_a_head_resting_after_its_impact_is_not_a_second_strike():
    """Issue 23: the head lying on the floor at about 1 g after its pulse was called a second strike."""
    tr = _engine_like(tail_ms=6.0)
    t = tr.t_s
    tau = float(peaks_gravity(MASS, _scene().stiffness_N_per_m1p5, _scene().v0_mps, 9.81).pulse_width_s)
    rest = t > tau + 3e-3
    F = tr.force_N + np.where(rest, 1.0 * MASS * 9.81, 0.0)        # its own weight: 1 g
    tr2 = Trajectory(t, tr.x_m, tr.v_mps, F / MASS, F, MASS, "synthetic", tr.scene, True, info=dict(tr.info))
    rows, fits, notes, *_ = _grade(tr2)
    assert len(notes) == 1 and "came to rest" in notes[0] and "second strike" not in notes[0].split("(")[0]
    assert math.isnan(fits[0]["second_strike_ms"])
    clean = _grade(_engine_like(tail_ms=6.0))[0]
    pd.testing.assert_series_equal(rows.model, clean.model)          # the first impact alone is graded


def test_a_head_held_down_without_turning_is_not_said_to_have_rotated():
    """Issue 23: "(it rotated)" was printed at 0 deg of tilt (a body behind the head held it down)."""
    tr = _engine_like(tail_ms=6.0)
    t = tr.t_s
    tau = float(peaks_gravity(MASS, _scene().stiffness_N_per_m1p5, _scene().v0_mps, 9.81).pulse_width_s)
    rest = t > tau + 3e-3
    F = tr.force_N + np.where(rest, MASS * 9.81, 0.0)
    x = np.where(t > tau * 0.9, np.maximum(tr.x_m, 1e-4), tr.x_m)     # never back above the touchdown height
    for tilt, says in ((0.0, "so not by rotation"), (5.0, "it rotated")):
        info = dict(tr.info, tilt_deg=np.full(len(t), tilt))
        tr2 = Trajectory(t, x, tr.v_mps, F / MASS, F, MASS, "synthetic", tr.scene, True, info=info)
        note = cm.first_impact(tr2)[1]
        assert says in note, note
        assert ("partly rotation" in note) == (tilt > cm.ROTATED_DEG)
