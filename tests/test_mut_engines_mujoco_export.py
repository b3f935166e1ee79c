"""Mutation-found gaps in engines/mujoco/export.py's record (issue 27 item 1): the JSON keys a user
reads and the values they hold, from a hand-made calibration (the numbers written here are the
oracle; the derived fields are re-derived in test_oracles_export_records.py)."""
from __future__ import annotations

import pytest

from tests.helpers import require

require("mujoco")

from hertz_head_drop.engines.mujoco import export as me  # noqa: E402
from hertz_head_drop.engines.mujoco.calibration_record import MujocoCalibration  # noqa: E402
from hertz_head_drop.scenes import registry  # noqa: E402

ROW = {"height_m": 0.3, "peak_accel_err_pct": 0.4, "pulse_width_err_pct": -0.2, "max_compression_err_pct": 0.1,
       "curve_rms_pct": 0.9, "rebound_velocity_ratio": 0.98, "extra": "dropped"}


def _cal(restitution=None):
    return MujocoCalibration(subject="9mo", solref=(-8e4, -50.0), solimp=(0.2, 0.5, 0.1, 0.001, 10.0), mass_kg=1.2,
                             radius_m=0.0675, stiffness_N_per_m1p5=2.0e5, timestep_s=1e-4, integrator="implicitfast",
                             solver="Newton", cone="elliptic", condim=1, heights_m=[0.3], mode="one_height",
                             rollouts=12, simulations=34, wall_s=5.6, converged=True, achieved=[dict(ROW)], tol_pct=1.0,
                             message="done", start_solref=(-7e4, -40.0), start_solimp=(0.1, 0.4, 0.1, 0.001, 8.0),
                             restitution=restitution)


def test_the_records_keys_and_values():
    scene = registry.drop("9mo", "aluminium", 0.3)
    rec = me._record(scene, _cal(), None, {"json": "/x/a.json"}, ["export"])
    assert rec["reference"] == "Hertz with gravity during contact (m x'' = m g - k x^1.5), engines.hertz"
    assert rec["mass_scaling"]["on_a_body"] == me.BODY_NOTE and rec["mass_scaling"]["holds_for_mass_kg"] == 1.2
    assert rec["calibration"] == {"rollouts": 12, "simulations": 34, "wall_s": 5.6, "converged": True, "tol_pct": 1.0,
                                  "message": "done", "start_solref": [-7e4, -40.0],
                                  "start_solimp": [0.1, 0.4, 0.1, 0.001, 8.0]}
    assert rec["achieved"] == [{k: v for k, v in ROW.items() if k != "extra"}]
    assert rec["restitution"] is None and rec["files"] == {"json": "/x/a.json"}
    assert (rec["subject"], rec["surface"], rec["engine"]) == (registry.canonical_subject("9mo"), "aluminium", "mujoco")


def test_a_damped_record_names_its_law_and_drops_the_elastic_rows():
    scene = registry.drop("9mo", "aluminium", 0.3)
    rest = {"target": 0.75, "D": -12.0, "elastic_achieved": [dict(ROW)]}
    rec = me._record(scene, _cal(rest), {"restitution": 0.75}, {}, ["export"])
    assert rec["reference"] == ("Hunt-Crossley with gravity during contact (m x'' = m g - k x^1.5 (1 + alpha xdot)), "
                                "engines.hertz.dissipative")
    assert rec["restitution"] == {"target": 0.75, "D": -12.0}


@pytest.mark.parametrize("worst, met", [(0.5, True), (1.5, False)])
def test_the_verdict_is_the_rows_worst(worst, met):
    scene = registry.drop("9mo", "aluminium", 0.3)
    cal = _cal()
    cal.achieved = [dict(ROW, max_compression_err_pct=-worst)]
    v = me._record(scene, cal, None, {}, ["export"])["meets_target"]
    assert v["met"] is met and v["worst_err_pct"] == worst and v["worst_metric"] == "max_compression_err_pct"


# ---- survivors of an unseen 1/10 sample (offset 5) of 2026-12-18 ----------------------------------
def test_the_record_keeps_the_restitution_error_and_states_the_mass_rule_and_convergence():
    row = dict(ROW, reference_restitution=0.75, restitution_err=0.004)
    cal = _cal()
    cal.achieved = [row]
    rec = me._record(registry.drop("9mo", "aluminium", 0.3), cal, None, {}, ["export"])
    assert rec["achieved"][0]["restitution_err"] == 0.004 and rec["achieved"][0]["reference_restitution"] == 0.75
    assert rec["mass_scaling"]["rule"] == ("solref = (-S, -D) is per unit effective mass: F = m (d/dmax)^2 S x + "
                                           "m (d/dmax) D xdot + m d g, so for mass m' use S' = S m/m', D' = D m/m'")
    assert rec["converged"] is True


@pytest.mark.parametrize("met, word", [(True, "meets its target"), (False, "does NOT meet its target")])
def test_the_status_line_says_whether_the_target_is_met(met, word):
    record = {"meets_target": {"met": met, "worst_err_pct": 1.234, "tol_pct": 1.0}, "achieved": [dict(ROW)]}
    assert me._status(record).startswith(f"{word}: worst |error| 1.23 % vs Hertz (tolerance 1 %); achieved ")


def test_the_scene_file_carries_the_gravity_it_is_given():
    """scene_xml's gravity reaches the stand-alone scene's <option gravity>: a Mars drop stays one."""
    import re
    xml = me.scene_xml(_cal(), gravity_mps2=3.71)
    m = re.search(r'gravity="([^"]+)"', xml)
    assert m and [float(v) for v in m.group(1).split()] == [0.0, 0.0, -3.71]
