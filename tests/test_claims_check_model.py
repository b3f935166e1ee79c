"""check_model grades both ways: a head that is too soft and one that is too stiff FAIL, a
head with the calibrated contact PASSes, in MuJoCo and PyBullet. The Hertz column of the
report is checked against an independent ODE, and the departures against the model column."""
from __future__ import annotations

import math

import pandas as pd
import pytest

from tests.helpers import require
from tests.test_claims_engines import hertz_ode

require("mujoco")
require("pybullet")

from hertz_head_drop.compare import check_model as cm  # noqa: E402
from hertz_head_drop.engines.mujoco.fit import calibrate  # noqa: E402
from hertz_head_drop.scenes import registry  # noqa: E402
from hertz_head_drop.scenes.scene import EngineSettings  # noqa: E402

HEIGHTS = (0.15, 0.3)
SUBJECT = "9mo"


@pytest.fixture(scope="module")
def head():
    s = registry.drop(SUBJECT, "aluminium", 0.3, settings=EngineSettings(timestep_s=1e-4))
    return s, calibrate(s, HEIGHTS)


def _mjcf(path, s, solref, solimp):
    m, R = s.mass_kg, s.head.radius_m
    path.write_text(f"""<mujoco><option timestep="0.0001"/><worldbody><geom name="floor" type="plane" size="1 1 .1"/>
<body name="head" pos="0 0 1"><freejoint/><inertial pos="0 0 0" mass="{m!r}" diaginertia="{0.4 * m * R * R!r} {0.4 * m * R * R!r} {0.4 * m * R * R!r}"/>
<geom name="head" type="sphere" size="{R!r}" condim="1" priority="1" solref="{solref[0]!r} {solref[1]!r}" solimp="{' '.join(map(repr, solimp))}"/>
</body></worldbody></mujoco>""")
    return path


def _urdf(path, s, K):
    m, R = s.mass_kg, s.head.radius_m
    I = 0.4 * m * R * R
    path.write_text(f"""<?xml version="1.0"?><robot name="h"><link name="head">
<contact><lateral_friction value="0.5"/><stiffness value="{K!r}"/><damping value="0.0"/></contact>
<inertial><origin xyz="0 0 0"/><mass value="{m!r}"/><inertia ixx="{I!r}" ixy="0" ixz="0" iyy="{I!r}" iyz="0" izz="{I!r}"/></inertial>
<collision><origin xyz="0 0 0"/><geometry><sphere radius="{R!r}"/></geometry></collision></link></robot>""")
    return path


def _test_corridor(subject, height_m, quantity, require_sd=True):
    """(mean, sd, table) of the all-direction infant test value in data/infant_drop_tests.csv;
    with ``require_sd=False`` also a value printed without an SD (sd NaN)."""
    import csv
    from importlib import resources
    # the installed package's copy (the same file in a checkout, a wheel or a mutation stage)
    with resources.files("hertz_head_drop.data").joinpath("infant_drop_tests.csv").open(newline="") as f:
        for r in csv.DictReader(f):
            if (r["subject"] == subject and r["kind"] == "test" and r["direction"] == "all"
                    and (r["sd"] or not require_sd) and float(r["height_m"]) == height_m and r["quantity"] == quantity):
                return float(r["mean"]), float(r["sd"]) if r["sd"] else math.nan, r["table"]
    return None


def _graded(out, s):
    rows = pd.read_csv(out / "check.csv")
    for _, r in rows.iterrows():   # corridors: the printed test mean +- SD of the subject at that height
        c = _test_corridor(s.head.name, r.height_m, r.metric)
        if c is None:
            assert pd.isna(r.corridor_low) and pd.isna(r.inside_corridor), r
            continue
        mean, sd, table = c
        assert (r.test_mean, r.corridor_low, r.corridor_high) == pytest.approx((mean, mean - sd, mean + sd)), r
        assert table in r.corridor_source
        assert bool(r.inside_corridor) == (mean - sd <= r.model <= mean + sd), r
    ungraded = rows[~rows.metric.isin(cm.GRADED)]
    assert len(ungraded) and ungraded.tol_pct.isna().all() and ungraded["pass"].isna().all()
    g = rows[rows.metric.isin(["peak_accel_g", "pulse_width_ms", "max_compression_mm"])]
    for _, r in g.iterrows():   # the Hertz column is the independent ODE with this head's mass and the group's k
        want = hertz_ode(s.mass_kg, s.stiffness_N_per_m1p5, math.sqrt(2 * 9.81 * r.height_m))[r.metric]
        assert r.hertz == pytest.approx(want, rel=2e-4), r      # sampled Hertz trace (2001 samples) vs ODE
        assert r.departure_pct == pytest.approx((r.model / r.hertz - 1) * 100, abs=1e-6)  # CSV keeps ~10 digits
        assert bool(r["pass"]) == (abs(r.departure_pct) <= r.tol_pct), r
    return rows


@pytest.mark.parametrize("scale,sign", [(0.4, -1), (2.5, +1)])
def test_mujoco_too_soft_and_too_stiff_fail(tmp_path, head, scale, sign):
    s, cal = head
    S, D = cal.solref
    rec = cm.check(_mjcf(tmp_path / "h.xml", s, (S * scale, D), cal.solimp), SUBJECT, body="head",
                   heights_m=HEIGHTS, out=tmp_path / "o")
    rows = _graded(tmp_path / "o", s)
    pk = rows[(rows.stage == "as_given") & (rows.metric == "peak_accel_g")].departure_pct
    assert (pk * sign > 5).all(), pk.tolist()      # softer: lower peak; stiffer: higher
    assert not rec["passed"]


def test_mujoco_calibrated_head_passes(tmp_path, head):
    s, cal = head
    rec = cm.check(_mjcf(tmp_path / "h.xml", s, cal.solref, cal.solimp), SUBJECT, body="head",
                   heights_m=HEIGHTS, out=tmp_path / "o")
    _graded(tmp_path / "o", s)
    assert rec["passed"]


@pytest.mark.parametrize("K,sign", [(2e3, -1), (1e6, +1)])
def test_pybullet_too_soft_and_too_stiff_fail(tmp_path, head, K, sign):
    s, _ = head
    rec = cm.check(_urdf(tmp_path / "h.urdf", s, K), SUBJECT, body="head", engine="pybullet",
                   heights_m=HEIGHTS, out=tmp_path / "o")
    rows = _graded(tmp_path / "o", s)
    pk = rows[(rows.stage == "as_given") & (rows.metric == "peak_accel_g")].departure_pct
    assert (pk * sign > 5).all(), pk.tolist()
    assert not rec["passed"]


@pytest.mark.xfail(strict=True, reason="known miss: --apply gives PyBullet a linear contactStiffness, which cannot follow "
                                        "Hertz in peak and pulse at once; measured on this 9-month head (0.15/0.30 m export): "
                                        "peak -10.2 / -15.9 %, compression -14.4 / -8.3 % against the 5 % tolerance")
def test_pybullet_patched_head_passes(tmp_path, head):
    from hertz_head_drop.engines.pybullet.export import export
    s, _ = head
    doc = export(SUBJECT, 1e-4, list(HEIGHTS), tmp_path / "exp")
    rec = cm.check(_urdf(tmp_path / "h.urdf", s, 2e3), SUBJECT, body="head", engine="pybullet",
                   heights_m=HEIGHTS, apply=doc["files"]["json"], out=tmp_path / "o")
    rows = _graded(tmp_path / "o", s)
    assert (rows.stage == "applied").any()
    assert rec["passed"]


def test_mujoco_head_that_never_rebounds_fails(tmp_path, head):
    """A contact so damped that the head stays on the plane: pulse width undefined, which must grade
    FAIL (not PASS, not blank), with a note saying why."""
    s, cal = head
    S, _ = cal.solref
    rec = cm.check(_mjcf(tmp_path / "h.xml", s, (S, S * 0.05), cal.solimp), SUBJECT, body="head",
                   heights_m=(0.15,), out=tmp_path / "o")
    rows = pd.read_csv(tmp_path / "o" / "check.csv")
    pw = rows[(rows.stage == "as_given") & (rows.metric == "pulse_width_ms")].iloc[0]
    assert pd.isna(pw.departure_pct) and not bool(pw["pass"])
    assert not rec["passed"] and any("did not rebound" in n for n in rec["notes"])
