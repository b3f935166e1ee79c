"""Issue 27, item 3: the damped path tested like the elastic one, through the commands a user runs:
``export --restitution`` then ``check-model --apply EXPORT --restitution``, for the engines whose
patch is not MuJoCo's (OpenSim's HuntCrossleyForce, PyBullet's contactStiffness/contactDamping).

Oracles, none taken from the code under test:
* the graded reference column equals the tests' own ODE (``tests/helpers.hunt_crossley_ode``) with
  alpha solved for e = 0.75 on that ODE (``helpers.alpha_for_restitution``);
* the patched model's own rebound, measured by dropping the patched file again through the engine
  (isolate + simulate_head), equals the export's recorded restitution at that height;
* a stage's PASS is exactly |departure| <= its tolerance.
"""
from __future__ import annotations

import json
import math

import pandas as pd
import pytest

from hertz_head_drop import cli, engines
from hertz_head_drop.engines.metrics import metrics
from hertz_head_drop.scenes import registry
from tests.helpers import alpha_for_restitution, hunt_crossley_ode, require

E, H, G = 0.75, 0.3, 9.81


@pytest.fixture(scope="module")
def ode_9mo():
    s = registry.drop("9mo", "aluminium", H)
    m, k, v0 = s.mass_kg, s.stiffness_N_per_m1p5, math.sqrt(2 * G * H)
    return s, hunt_crossley_ode(m, k, v0, alpha_for_restitution(m, k, v0, E)), hunt_crossley_ode(m, k, v0, 0.0)


def _export_and_check(engine: str, tmp_path, capsys):
    exp = tmp_path / "exp"
    rc_export = cli.main(["export", "--engine", engine, "--subject", "9mo", "--heights", str(H),
                          "--restitution", str(E), "--out", str(exp)])
    (rec_path,) = exp.glob("*.json")
    rec = json.loads(rec_path.read_text())
    # a calibration that did not converge is written and exits 1 (PyBullet's linear spring-damper: 16 %)
    assert rc_export == (0 if rec["converged"] else 1)
    model = next(p for k, p in rec["files"].items() if k in ("osim", "urdf"))
    out = tmp_path / "ck"
    rc = cli.main(["check-model", model, "--engine", engine, "--body", "head", "--subject", "9mo",
                   "--heights", str(H), "--restitution", str(E), "--apply", str(rec_path), "--out", str(out)])
    capsys.readouterr()
    return rc, rec, pd.read_csv(out / "check.csv"), json.loads((out / "check.json").read_text())


def _rebound(engine: str, patched: str) -> float:
    b = engines.backend(engine)
    head = b.isolate(patched, body="head")
    return metrics(b.simulate_head(head, H, 1e-4, G, 0.05))["rebound_velocity_ratio"]


@pytest.mark.parametrize("engine", ["opensim", "pybullet"])
def test_a_damped_export_applied_to_a_model_is_graded_against_the_damped_law(engine, tmp_path, capsys, ode_9mo):
    require(engine)
    _, want, elastic = ode_9mo
    rc, rec, rows, doc = _export_and_check(engine, tmp_path, capsys)
    applied = rows[rows.stage == "applied"]
    assert len(applied) >= 3
    for q in ("peak_accel_g", "pulse_width_ms", "max_compression_mm"):
        r = applied[applied.metric == q].iloc[0]
        assert r.hertz == pytest.approx(want[q], rel=1e-6), q            # the damped law, not Hertz
        assert abs(elastic[q] / want[q] - 1) > 2e-3                       # which the elastic one is not
        assert bool(r["pass"]) == (abs(r.departure_pct) <= r.tol_pct)
    assert "Hunt-Crossley" in doc["reference"]["law"] and "0.75" in doc["reference"]["law"]
    # the patched file's own rebound is the export's recorded one at this height
    (ach,) = [a for a in rec["achieved"] if a["height_m"] == pytest.approx(H)]
    e_patched = _rebound(engine, doc["applied"]["file"])
    assert e_patched == pytest.approx(ach["rebound_velocity_ratio"], abs=2e-3)
    assert rc == (0 if doc["passed"] else 1)


def test_opensim_damped_patch_holds_the_law_and_the_restitution(tmp_path, capsys, ode_9mo):
    """OpenSim's force is Hunt-Crossley itself: the patched model meets the damped law to 0.1 %
    and rebounds at e = 0.75 within 0.005 at the height its dissipation was exported for."""
    require("opensim")
    _, want, _ = ode_9mo
    _, rec, rows, doc = _export_and_check("opensim", tmp_path, capsys)
    applied = rows[rows.stage == "applied"]
    for q in ("peak_accel_g", "pulse_width_ms", "max_compression_mm"):
        r = applied[applied.metric == q].iloc[0]
        assert r.model == pytest.approx(want[q], rel=1e-3), q
    e_patched = _rebound("opensim", doc["applied"]["file"])
    assert e_patched == pytest.approx(E, abs=5e-3)
