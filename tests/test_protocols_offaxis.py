"""The protocols' off-axis limit (issue 25): the lateral / X component of an isolated head struck
at a site off its axis, in the head frame, graded against data/protocols.csv's limit; not
graded, and said why, where the drop has no struck site or no recorded head orientation.

Oracle: a hand-built trajectory whose head-frame lateral component is known. A head whose
direction d (head frame) points straight down has the world vertical along -d in its own frame,
so a normal contact acceleration a reads -d_y a on the head's y (lateral) axis; the rotation that
puts d down is built here with scipy's ``Rotation.align_vectors`` (not the suite's own).
"""
import math
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from hertz_head_drop.compare import protocols as P
from hertz_head_drop.engines.base import Trajectory
from hertz_head_drop.engines.metrics import cfc_filter
from hertz_head_drop.scenes import G_MPS2
from tests.helpers import require

DT = 1e-5


def _head(d):
    """A head struck at head-frame direction ``d``: its world rotation puts d straight down."""
    d = np.asarray(d, float) / np.linalg.norm(d)
    rot, _ = Rotation.align_vectors([[0.0, 0.0, -1.0]], [d])
    return SimpleNamespace(site={"site": "direction", "direction_head_frame": d.tolist()}, drop_rot=rot.as_matrix(),
                           body_name="head", name="head"), d


def _drop(peak_g=250.0, width_s=3e-3, tilt_deg=0.0):
    """A half-sine contact acceleration of ``peak_g`` with 5 ms of free flight either side."""
    t = np.arange(-5e-3, width_s + 5e-3, DT)
    a_g = np.where((t >= 0) & (t <= width_s), peak_g * np.sin(np.pi * np.clip(t, 0, width_s) / width_s), 0.0)
    return Trajectory(t_s=t, x_m=np.zeros_like(t), v_mps=np.zeros_like(t), a_mps2=a_g * G_MPS2,
                      force_N=a_g * G_MPS2 * 4.54, mass_kg=4.54, engine="test", scene="x", contact_gravity=True,
                      info={"tilt_deg": np.full(len(t), tilt_deg)})


@pytest.mark.parametrize("d_y, passed", [(0.3, False), (0.03, True), (-0.3, False)])
def test_lateral_component_of_a_hand_built_off_axis_strike(d_y, passed):
    p = P.get("hybrid3_50m")
    head, d = _head([1.0, d_y, 0.0])
    tr = _drop()
    off, bound, note = P.offaxis_channel(p, head, tr)
    a_g = tr.a_mps2 / G_MPS2
    np.testing.assert_allclose(off, -d[1] * a_g, rtol=0, atol=1e-12 * a_g.max())
    assert bound == 0.0 and "lateral" in note
    g = P.grade_pulse(p, tr.t_s, a_g, 0.376, offaxis_g=off, offaxis_bound_g=bound, offaxis_note=note)
    rule = {r["rule"]: r for r in g["rules"]}["lateral_component"]
    # the filter is linear: the filtered lateral peak is |d_y| x the filtered resultant's peak
    assert rule["measured"] == pytest.approx(abs(d[1]) * g["peak_resultant_g"], rel=1e-9)
    assert rule["pass"] is passed and "lateral_component" not in g["not_graded"]


def test_a_turning_head_is_graded_only_outside_its_uncertainty():
    """A head turned by theta: the error bound is |a| 2 sin(theta/2) (x the filter's L1 gain);
    a component within that bound of the limit is not graded, and the note says so."""
    p = P.get("hybrid3_50m")
    head, d = _head([1.0, 0.055, 0.0])         # 0.055 x 250 g = 13.7 g: 1.3 g under the 15 g limit
    tr = _drop(tilt_deg=1.0)
    off, bound, note = P.offaxis_channel(p, head, tr)
    assert bound == pytest.approx(250.0 * 2 * math.sin(math.radians(0.5)), rel=1e-9)   # 4.36 g
    g = P.grade_pulse(p, tr.t_s, tr.a_mps2 / G_MPS2, 0.376, offaxis_g=off, offaxis_bound_g=bound, offaxis_note=note)
    rule = {r["rule"]: r for r in g["rules"]}["lateral_component"]
    assert rule["pass"] is None and "within" in rule["note"] and "lateral_component" in g["not_graded"]
    tr0 = _drop(tilt_deg=0.0)                  # the same strike without a turn passes
    off0, b0, n0 = P.offaxis_channel(p, head, tr0)
    g0 = P.grade_pulse(p, tr0.t_s, tr0.a_mps2 / G_MPS2, 0.376, offaxis_g=off0, offaxis_bound_g=b0, offaxis_note=n0)
    assert {r["rule"]: r for r in g0["rules"]}["lateral_component"]["pass"] is True


def test_cfc_l1_gain_bounds_the_filtered_error():
    fs = 1 / DT
    gain = P.cfc_gain_l1(fs, 1000)
    assert 1.0 <= gain < 2.0
    rng = np.random.default_rng(3)
    e = rng.uniform(-1, 1, 4000)
    assert np.abs(cfc_filter(e, fs, 1000)).max() <= gain * np.abs(e).max()


def test_not_graded_without_a_site_or_without_a_recorded_turn():
    p = P.get("hybrid3_50m")
    head, _ = _head([1.0, 0.3, 0.0])
    tr = _drop()
    off, _, note = P.offaxis_channel(p, SimpleNamespace(site={}, drop_rot=np.eye(3)), tr)
    assert off is None and note == P.OFFAXIS_NO_SITE and "impact_site=..." in note
    bare = Trajectory(t_s=tr.t_s, x_m=tr.x_m, v_mps=tr.v_mps, a_mps2=tr.a_mps2, force_N=tr.force_N, mass_kg=4.54,
                      engine="opensim", scene="x", contact_gravity=True, info={"max_tilt_deg": 0.0})
    off, _, note = P.offaxis_channel(p, head, bare)
    assert off is None and "no head orientation" in note
    g = P.grade_pulse(p, tr.t_s, tr.a_mps2 / G_MPS2, 0.376, offaxis_note=note)
    assert {r["rule"]: r for r in g["rules"]}["lateral_component"]["note"] == note


def test_check_protocol_struck_off_axis_grades_the_lateral_limit(tmp_path):
    """End to end in MuJoCo: a frictionless sphere head (it does not turn) struck at the forehead
    has no lateral component and passes; struck 16.7 deg to its left it reads sin(16.7 deg) of the
    resultant (~72 g against 15 g) and fails; without --impact-site the rule is not graded."""
    require("mujoco")
    from tests.test_protocols import linear_head
    p = P.get("hybrid3_50m")
    model = linear_head(tmp_path / "m.xml", 4.54, 250, 0.376)
    out = {}
    for site in (None, "forehead", "1,0.3,0"):
        rec, _ = P.check_protocol(p, model, "head", None, "mujoco", 1e-4, impact_site=site)
        out[site] = (rec, {r["rule"]: r for r in rec["per_height"][0]["rules"]})
    assert out[None][1]["lateral_component"]["pass"] is None and out[None][0]["not_graded"] == ["lateral_component"]
    fh = out["forehead"][1]["lateral_component"]
    assert fh["pass"] is True and fh["measured"] < 1e-6 and out["forehead"][0]["not_graded"] == []
    side = out["1,0.3,0"]
    d_y = 0.3 / math.hypot(1.0, 0.3)
    assert side[1]["lateral_component"]["measured"] == pytest.approx(d_y * side[0]["per_height"][0]["peak_resultant_g"],
                                                                     rel=1e-6)
    assert side[1]["lateral_component"]["pass"] is False and not side[0]["passed"]
    assert "struck at" in side[0]["site"]
