"""Issue 27 item 3 for MuJoCo: a damped export (``--restitution 0.75``) patched by check_model's
``--apply`` onto a head on a torso and run end to end, isolated and whole model, checked against the
tests' own Hunt-Crossley ODE (tests/helpers.hunt_crossley_ode: m x'' = m g - k x^1.5 (1 + alpha xdot)).

The whole model's contact sees m_eff = head + torso (5.16 kg, not the 2.16 kg the export was made
for), which is where the damping's mass rule shows: keeping the exported damping force
(D' = D m/m_eff) rebounded at 0.825 for e = 0.75, the inverse rescaling (D m_eff/m) at 0.37; the
re-fit at m_eff that engines.mujoco.patch.calibrate_for_mass now does rebounds at 0.746."""
from __future__ import annotations

import math

import pandas as pd
import pytest

from tests.helpers import alpha_for_restitution, hunt_crossley_ode, require
from tests.user_models import HEAD_MASS_KG, head_on_torso_mjcf

require("mujoco")

from hertz_head_drop.compare import check_model as cm  # noqa: E402
from hertz_head_drop.engines.metrics import metrics  # noqa: E402
from hertz_head_drop.engines.mujoco.export import export  # noqa: E402
from hertz_head_drop.engines.mujoco.fit import RESTITUTION_TOL, TOL_DISSIPATIVE_PCT  # noqa: E402
from hertz_head_drop.engines.mujoco.isolate import isolate_mujoco  # noqa: E402
from hertz_head_drop.engines.mujoco.whole_drop import simulate_whole_mujoco  # noqa: E402
from hertz_head_drop.engines.mujoco.whole_model import prepare_whole_model  # noqa: E402
from hertz_head_drop.scenes import registry  # noqa: E402

E, H, G, TORSO_KG = 0.75, 0.3, 9.81, 3.0


@pytest.fixture(scope="module")
def run(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("damped_apply")
    rec = export("9mo", 1e-4, [H], tmp / "export", restitution=E)
    assert rec["restitution"]["target"] == E and rec["solref"][1] < 0       # a damped export
    model = head_on_torso_mjcf(tmp / "torso.xml", torso_kg=TORSO_KG)       # ball neck, head below the torso
    out = tmp / "check"
    check = cm.check(model, "9mo", body="head", heights_m=(H,), out=out, apply=rec["files"]["json"],
                     whole_model=True, restitution=E)
    return check, pd.read_csv(out / "check.csv")


def test_whole_model_patched_with_a_damped_export_rebounds_as_the_ode(run):
    check, _ = run
    s = registry.drop("9mo", "aluminium", H)
    k, v0 = s.stiffness_N_per_m1p5, math.sqrt(2 * G * H)
    per = check["whole_model"]["per_height"][0]
    m_eff = per["m_eff_kg"]
    assert m_eff == pytest.approx(HEAD_MASS_KG + TORSO_KG, rel=1e-9)        # the torso is behind the head
    assert check["applied_whole"]["effective_mass_kg"] == pytest.approx(m_eff, rel=1e-9)
    want = hunt_crossley_ode(m_eff, k, v0, alpha_for_restitution(m_eff, k, v0, E))
    # the patched file check_model wrote, dropped as check_model drops it: the same numbers as its record
    head = isolate_mujoco(check["whole_model"]["model"], body="head")
    tr, _ = simulate_whole_mujoco(prepare_whole_model(head, 1e-4, G), H, G, 0.1)
    got = metrics(tr)
    for q in ("peak_accel_g", "pulse_width_ms", "max_compression_mm"):
        assert got[q] == pytest.approx(per[q], rel=1e-12), q
        # measured -0.3 %, -1.0 %, +0.5 %; the damped calibration's own tolerance is 2 %
        assert abs(got[q] / want[q] - 1) * 100 <= TOL_DISSIPATIVE_PCT, (q, got[q], want[q])
    # measured 0.746 against the ODE's 0.750 (the old D' = D m/m_eff: 0.825; D m_eff/m: 0.37)
    assert abs(got["rebound_velocity_ratio"] - want["e"]) <= RESTITUTION_TOL, got["rebound_velocity_ratio"]


def test_isolated_head_patched_with_a_damped_export_is_graded_against_hunt_crossley(run):
    check, rows = run
    s = registry.drop("9mo", "aluminium", H)
    k, v0 = s.stiffness_N_per_m1p5, math.sqrt(2 * G * H)
    want = hunt_crossley_ode(HEAD_MASS_KG, k, v0, alpha_for_restitution(HEAD_MASS_KG, k, v0, E))
    assert "(1 + alpha xdot)" in check["reference"]["law"] and "restitution 0.75" in check["reference"]["law"]
    applied = rows[rows.stage == "applied"].set_index("metric")
    for q in ("peak_accel_g", "pulse_width_ms", "max_compression_mm"):
        # the Hunt-Crossley column (the helper samples its peaks at 2 us steps: 1.1e-8 measured)
        assert applied.loc[q, "hertz"] == pytest.approx(want[q], rel=1e-7), q
        # measured -0.3 %, -0.9 %, +0.5 % (the elastic re-fit the patch made before, with D kept: -6.3 % peak)
        assert abs(applied.loc[q, "departure_pct"]) <= TOL_DISSIPATIVE_PCT, q
        assert bool(applied.loc[q, "pass"])
    recal = check["applied"]["recalibration"]
    assert recal["restitution"]["target"] == E and recal["converged"]
    assert abs(recal["restitution"]["rebound_velocity_ratio"][0] - E) <= RESTITUTION_TOL


def test_the_whole_model_stage_of_a_damped_check_is_graded_against_the_damped_law(run):
    """The whole-model stage's reference is the Hunt-Crossley law in the same whole model (alpha for
    e at the head's impact, the law's constant), not the elastic one: its graded reference column
    is the tests' ODE at m_eff with that alpha (the whole model here moves as one mass, m_eff =
    head + torso), and the elastic ODE is told apart. Before: graded against the elastic law,
    peak -9.5 % (FAIL) for a patch within 0.3 % of the damped law."""
    check, rows = run
    s = registry.drop("9mo", "aluminium", H)
    k, v0 = s.stiffness_N_per_m1p5, math.sqrt(2 * G * H)
    m_eff = check["whole_model"]["per_height"][0]["m_eff_kg"]
    alpha = alpha_for_restitution(HEAD_MASS_KG, k, v0, E)
    want, elastic = hunt_crossley_ode(m_eff, k, v0, alpha), hunt_crossley_ode(m_eff, k, v0, 0.0)
    whole = rows[rows.stage == "applied_whole_model"].set_index("metric") if (rows.stage == "applied_whole_model").any() \
        else rows[rows.stage.str.contains("whole")].set_index("metric")
    for q in ("peak_accel_g", "max_compression_mm"):
        # the articulated whole model is not exactly one point mass: measured +0.23 % in peak against the
        # m_eff ODE; the elastic law is 10 % (peak) and 11 % (compression) away, so 1 % tells them apart
        assert whole.loc[q, "hertz"] == pytest.approx(want[q], rel=1e-2), (q, whole.loc[q, "hertz"], want[q])
        assert abs(elastic[q] / want[q] - 1) > 5e-2
        assert abs(whole.loc[q, "departure_pct"]) <= TOL_DISSIPATIVE_PCT, q
