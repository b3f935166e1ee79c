"""What the calibrations return besides the numbers the claims tests measure: every field of
the records that run_all, the exports and the report print (parameters by the engine's own
names, criterion, mode, counts, messages), the documented defaults, and the timestep search
re-checked by the test's own MuJoCo loop."""
from __future__ import annotations

import json
import math
import time

import numpy as np
import pytest

from tests.helpers import require
from tests.test_claims_engines import DT, _errors, _scene, hertz_ode, mj_drop, mjcf_model

require("mujoco")
require("pybullet")

from hertz_head_drop.engines.mujoco.fit import calibrate  # noqa: E402
from hertz_head_drop.engines.mujoco.timestep_search import max_timestep_within  # noqa: E402
from hertz_head_drop.engines.pybullet import fit as pf  # noqa: E402
from hertz_head_drop.engines.pybullet import restitution as pr  # noqa: E402
from hertz_head_drop.engines.pybullet import scheduled as ps  # noqa: E402
from hertz_head_drop.engines.pybullet import speed_law as psl  # noqa: E402
from hertz_head_drop.engines.pybullet.drop import pybullet_version  # noqa: E402

ERR = ("peak_accel_err_pct", "pulse_width_err_pct", "max_compression_err_pct", "curve_rms_pct")


def test_pybullet_scheduled_record_with_its_defaults():
    t0 = time.perf_counter()
    cal = ps.scheduled("neonate")                          # defaults: 0.15/0.30/2.0 m, dt 1e-4, "hertz", 2.5 %
    elapsed = time.perf_counter() - t0
    assert cal.params == {"contactStiffness": None, "contactDamping": 0.0, "lateralFriction": 0.5, "schedule": "hertz"}
    assert (cal.criterion, cal.mode, cal.subject) == ("schedule", "scheduled", "neonate")
    assert cal.timestep_s == 1e-4 and cal.heights_m == [0.15, 0.3, 2.0]
    assert cal.simulations == cal.evaluations == 3 and 0 < cal.wall_s <= elapsed
    assert cal.converged and cal.message == "every peak/pulse/compression error within 2.5 %"
    assert [r["height_m"] for r in cal.achieved] == [0.15, 0.3, 2.0]
    assert all(set(r) == {"height_m", *ERR} for r in cal.achieved)
    assert len(cal.extra["details"]) == 3 and cal.extra["pybullet_version"] == pybullet_version()
    assert cal.to_dict()["params"]["schedule"] == "hertz"


def test_pybullet_scheduled_with_a_callable_that_misses():
    def plain_sqrt(x_m, u_mps, dt_s):       # K = k sqrt(x): the literal schedule, 1.2-3 % low
        return 177905.2 * math.sqrt(max(x_m, 1e-7))
    cal = ps.scheduled("neonate", (0.3,), DT, plain_sqrt, tol_pct=0.5)
    assert cal.params["schedule"] == "plain_sqrt"
    assert not cal.converged and cal.message == "some peak/pulse/compression error exceeds 0.5 %"
    assert abs(cal.achieved[0]["peak_accel_err_pct"]) > 0.5


def test_pybullet_restitution_record():
    cal = pr.damping_for_restitution("aprica", 0.376, DT, 0.75)
    K, C = cal.params["contactStiffness"], cal.params["contactDamping"]
    assert set(cal.params) == {"contactStiffness", "contactDamping", "lateralFriction"} and cal.params["lateralFriction"] == 0.5
    assert (cal.criterion, cal.mode, cal.subject, cal.heights_m) == ("restitution", "restitution", "aprica", [0.376])
    assert cal.converged and cal.message == "bracketed Brent root on the rebound velocity ratio"
    ex = cal.extra
    assert ex["target_restitution"] == 0.75 and abs(ex["achieved_restitution"] - 0.75) < 1e-3
    m = 0.85
    zeta = -math.log(0.75) / math.sqrt(math.pi ** 2 + math.log(0.75) ** 2)   # damped linear oscillator
    assert ex["closed_form_guess_C"] == pytest.approx(2 * zeta * math.sqrt(K * m) - K * DT, rel=1e-12)
    assert ex["stiffness_criterion"] == "curve_lsq" and C > 0
    for k in ("peak_accel_err_pct", "pulse_width_err_pct", "max_compression_err_pct"):
        assert ex["damping_effect_pct"][k] == pytest.approx(cal.achieved[0][k] - ex["undamped"][k], abs=1e-12)
    assert ex["undamped"]["rebound_velocity_ratio"] > 0.75
    assert cal.evaluations >= 3 and cal.simulations > cal.evaluations   # + the K fit's own simulations
    given = pr.damping_for_restitution("aprica", 0.376, DT, 0.75, contact_stiffness=K)
    assert given.extra["stiffness_criterion"] == "given" and given.params["contactDamping"] == pytest.approx(C, rel=1e-4)


def test_pybullet_restitution_budget_exhausted_is_not_converged():
    cal = pr.damping_for_restitution("aprica", 0.376, DT, 0.75, contact_stiffness=1.2e5, max_evaluations=2)
    assert not cal.converged and cal.message == "evaluation budget of 2 exhausted" and cal.evaluations <= 2


@pytest.fixture(scope="module")
def mj_cal():
    return calibrate(_scene("neonate", 0.3))


def test_mujoco_calibration_record(mj_cal):
    cal = mj_cal
    assert cal.params() == {"solref": list(cal.solref), "solimp": list(cal.solimp), "condim": 1, "cone": "elliptic",
                            "integrator": "implicitfast", "solver": "Newton", "timestep": 1e-4, "priority": 1}
    p2 = cal.params_for_mass(2 * cal.mass_kg)       # S' = S m / m' (negative solref is per unit mass)
    assert p2["solref"] == [cal.solref[0] / 2, cal.solref[1] / 2] and p2["mass_kg"] == 2 * cal.mass_kg
    d = json.loads(cal.to_json())
    assert d["solref"] == list(cal.solref) and d["solimp"] == list(cal.solimp)
    assert d["start_solref"] == list(cal.start_solref) and d["start_solimp"] == list(cal.start_solimp)
    assert d["mode"] == "single_height" and d["heights_m"] == [0.3] and d["subject"] == "neonate"
    assert cal.worst_err_pct() == max(abs(a[k]) for a in cal.achieved for k in ERR[:3])


def test_mujoco_timestep_search_rechecked_by_the_test(mj_cal):
    """max_timestep_within: at the returned timestep the test's own MuJoCo loop is within 1 % of
    Hertz in peak acceleration; at the next grid step it is not (or the grid ended)."""
    grid = [5e-5, 1e-4, 2e-4, 4e-4, 8e-4]
    r = max_timestep_within(mj_cal, grid=grid)
    assert r["tol_pct"] == 1.0 and r["heights_m"] == [0.3] and r["calibrated_at_s"] == 1e-4
    assert [g["timestep_s"] for g in r["grid"]] == grid
    s = _scene("neonate", 0.3)
    want = hertz_ode(s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps)

    def peak_err(dt):
        got = mj_drop(mjcf_model(s.mass_kg, s.head.radius_m, mj_cal.solref, mj_cal.solimp, dt), s.head.radius_m,
                      s.mass_kg, 0.3)
        return abs(_errors(got, want)["peak_accel_g"])
    best = r["max_timestep_s"]
    assert best is not None and peak_err(best) <= 1.0
    i = grid.index(best)
    assert r["limited_by_grid"] == (i == len(grid) - 1)
    if i + 1 < len(grid):
        assert peak_err(grid[i + 1]) > 1.0
    for row in r["grid"][: i + 1]:
        assert row["worst_peak_accel_err_pct"] <= 1.0
    assert r["max_timestep_all_metrics_s"] is None or r["max_timestep_all_metrics_s"] <= best
    default = max_timestep_within(mj_cal)
    assert len(default["grid"]) == 24 and default["grid"][0]["timestep_s"] == pytest.approx(1e-5)
    assert default["grid"][-1]["timestep_s"] == pytest.approx(2e-3)


def test_mujoco_converged_means_within_the_tolerance():
    """least_squares may stop successfully (status > 0) at a point that misses the tolerance: that
    is not 'converged'. And a budget too small to finish returns the best point, status 0."""
    s = _scene("neonate", 0.3)
    strict = calibrate(s, tol_pct=0.01)                 # measured 0.06 % at best: out of reach
    assert strict.optimizer_status > 0 and not strict.converged
    assert strict.message.endswith(f"worst |err| {strict.worst_err_pct():.3f} % vs tolerance 0.01 %")
    short = calibrate(s, max_rollouts=3)
    assert short.optimizer_status == 0 and not short.converged and short.rollouts <= 3
    assert "rollout budget 3 exhausted; best point so far returned" in short.message


def test_pybullet_speed_law_deviation_recomputed_from_its_fits():
    law = psl.stiffness_law("neonate", (0.15, 0.30, 2.0), DT)
    v = np.array([f["v0_mps"] for f in law["fits"]])
    K = np.array([f["contactStiffness"] for f in law["fits"]])
    p, logc = np.polyfit(np.log(v), np.log(K), 1)          # K = c v0^p, least squares in log-log
    assert law["p"] == pytest.approx(p, rel=1e-12) and law["c"] == pytest.approx(math.exp(logc), rel=1e-12)
    assert law["max_law_deviation_pct"] == pytest.approx(100 * np.max(np.abs(np.exp(logc) * v ** p / K - 1)), rel=1e-9)
    assert law["simulations"] == sum(f["simulations"] for f in law["fits"]) and law["converged"]
    assert psl.stiffness_for_speed(law, 2.0) == pytest.approx(law["c"] * 2.0 ** law["p"], rel=1e-12)
