"""Issue 25, damping: scheduled and damped PyBullet offer alpha per impact speed (the default) or
one constant alpha, and every output that shows e says which produced it.

A constant Hunt-Crossley alpha predicts a restitution that falls with the impact speed. Oracles:
the dissipative reference (``engines.hertz.dissipative.restitution_of``) and the tests' own ODE
(``tests.helpers.hunt_crossley_ode``), each with the alpha the engine reports, at 0.15, 0.3, 2 m.
On the code before this change ``tune(..., alpha_mode=...)`` and ``export(..., alpha_mode=...)``
did not exist (TypeError), and the damped PyBullet export ended in ``KeyError: 'meets_target'``
after writing only its URDF.
"""
from __future__ import annotations

import ast
import json

import pytest

from tests.helpers import hunt_crossley_ode, require

require("pybullet")

from hertz_head_drop import engines  # noqa: E402
from hertz_head_drop.engines.hertz.dissipative import exact_alpha, restitution_of  # noqa: E402
from hertz_head_drop.engines.pybullet.export import export  # noqa: E402
from hertz_head_drop.scenes import EngineSettings, SceneError, registry  # noqa: E402

DT = 1e-4
HEIGHTS = (0.15, 0.3, 2.0)


def _scenes(subject="9mo"):
    return [registry.drop(subject, "aluminium", h, settings=EngineSettings(timestep_s=DT)) for h in HEIGHTS]


@pytest.fixture(scope="module")
def constant_scheduled():
    scenes = _scenes()
    eng, params = engines.backend("pybullet").tune("pybullet_scheduled", scenes, DT, restitution=0.75,
                                                   alpha_mode="constant")
    return scenes, eng, params


def test_constant_alpha_scheduled_e_varies_with_impact_speed_as_hunt_crossley_predicts(constant_scheduled):
    scenes, eng, params = constant_scheduled
    s_mid = scenes[1]                      # the median tuned height, 0.3 m
    alpha = exact_alpha(s_mid.mass_kg, s_mid.stiffness_N_per_m1p5, s_mid.v0_mps, 0.75, s_mid.gravity_mps2)
    rec = params["restitution"]
    assert rec["alpha_mode"] == "constant" and rec["alpha_height_m"] == 0.3
    assert rec["alpha_s_per_m"] == pytest.approx(alpha, rel=1e-12)
    es = []
    for s, row in zip(scenes, params["achieved"]):
        assert eng.alpha(s) == pytest.approx(alpha, rel=1e-12)          # one alpha at every height
        m, k, v0 = s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps
        ref_e = restitution_of(m, k, v0, alpha, s.gravity_mps2)
        ode_e = hunt_crossley_ode(m, k, v0, alpha, s.gravity_mps2)["e"]
        assert ref_e == pytest.approx(ode_e, abs=1e-6)
        assert row["reference_restitution"] == pytest.approx(ode_e, abs=1e-6)
        # the engine's own e (measured: within 4.5e-4 of the law's)
        assert row["rebound_velocity_ratio"] == pytest.approx(ode_e, abs=1e-3), s.drop_height_m
        es.append(row["rebound_velocity_ratio"])
    assert es[0] > 0.80 and abs(es[1] - 0.75) < 1e-3 and es[2] < 0.55          # 0.806, 0.750, 0.539
    assert params["worst_restitution_err"] <= 1e-3 and params["converged"]


def test_constant_alpha_says_so(constant_scheduled):
    _, _, params = constant_scheduled
    said = params["restitution"]["alpha"]
    assert said.startswith("constant alpha = 0.19") and "s/m" in said and "e depends on impact speed" in said


def test_per_speed_alpha_is_the_default_and_says_e_is_the_target_by_construction():
    scenes = _scenes()
    eng, params = engines.backend("pybullet").tune("pybullet_scheduled", scenes, DT, restitution=0.75)
    rec = params["restitution"]
    assert rec["alpha_mode"] == "per_speed" and "alpha_s_per_m" not in rec
    assert rec["alpha"] == "alpha re-derived per impact speed: e = 0.75 is the target by construction at every height"
    alphas = [eng.alpha(s) for s in scenes]
    for s, a, row in zip(scenes, alphas, params["achieved"]):
        assert a == pytest.approx(exact_alpha(s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps, 0.75, s.gravity_mps2),
                                  rel=1e-12)
        assert hunt_crossley_ode(s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps, a)["e"] == pytest.approx(0.75, abs=1e-6)
        assert row["rebound_velocity_ratio"] == pytest.approx(0.75, abs=1e-3)
    assert alphas[0] > alphas[1] > alphas[2]       # re-derived: alpha falls with the impact speed


def test_an_unknown_alpha_mode_is_one_line_naming_both_modes():
    with pytest.raises(SceneError, match="alpha mode 'fixed' is unknown; use 'constant'.*'per_speed'"):
        engines.backend("pybullet").tune("pybullet_scheduled", _scenes()[:1], DT, restitution=0.75,
                                         alpha_mode="fixed")


@pytest.mark.parametrize("mode", ["per_speed", "constant"])
def test_damped_export_writes_every_file_and_says_which_alpha(tmp_path, mode):
    doc = export("9mo", DT, HEIGHTS, tmp_path, restitution=0.75, alpha_mode=mode)
    files = doc["files"]
    on_disk = json.loads(open(files["json"]).read())
    assert on_disk["restitution"]["alpha_mode"] == mode
    snippet, urdf = open(files["snippet"]).read(), open(files["urdf"]).read()
    ast.parse(snippet)                                   # a valid Python file
    said = doc["restitution"]["alpha"]
    assert said in snippet and said in urdf
    assert ("constant alpha = " in said) == (mode == "constant")
    assert ("by construction" in said) == (mode == "per_speed")
    scenes = _scenes()
    for s, alpha, ref_e in zip(scenes, doc["restitution"]["damping_alpha_s_per_m"], doc["restitution"]["reference"]):
        assert ref_e == pytest.approx(hunt_crossley_ode(s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps, alpha)["e"],
                                      abs=1e-6)
    refs = doc["restitution"]["reference"]
    if mode == "constant":         # the constant-alpha law: e from 0.806 (0.15 m) to 0.539 (2 m)
        assert len(set(doc["restitution"]["damping_alpha_s_per_m"])) == 1
        assert refs[0] > 0.80 and refs[2] < 0.55
    else:
        assert refs == pytest.approx([0.75] * 3, abs=1e-9)
    # the snippet states the reference's e and the URDF's own e at each height
    for row in doc["achieved"]:
        assert f"{row['height_m']:g} m: e {row['rebound_velocity_ratio']:.3f} (reference " \
               f"{row['reference_restitution']:.3f})" in snippet


def test_damped_export_with_the_defaults_writes_its_json_and_snippet(tmp_path):
    """Before: KeyError 'meets_target' (the snippet read the elastic record's fields) after the URDF."""
    doc = export("neonate", DT, (0.3,), tmp_path, restitution=0.75)
    assert set(doc["files"]) == {"urdf", "json", "snippet"}
    for f in doc["files"].values():
        assert open(f).read()
    assert doc["meets_target"]["tol_pct"] == 2.0 and "provenance" in doc
    assert json.loads(open(doc["files"]["json"]).read())["restitution"]["alpha_mode"] == "per_speed"


def test_alpha_mode_names():
    from hertz_head_drop.engines.hertz.alpha_mode import check_alpha_mode
    assert check_alpha_mode("per-speed") == check_alpha_mode("PER_SPEED") == "per_speed"
    assert check_alpha_mode("constant") == "constant"


def test_constant_alpha_linear_fit_is_against_the_constant_alpha_law():
    """The linear (K, C) PyBullet fit in the constant mode: each height's reference is the Hunt-Crossley
    law with the one alpha (e falling with the impact speed, by the tests' own ODE), not the per-speed
    target e = 0.75; the fitted contact is then compared with that law (2026-12-18 core survivors)."""
    scenes = [registry.drop("9mo", "aluminium", h, settings=EngineSettings(timestep_s=DT)) for h in (0.15, 2.0)]
    eng, params = engines.backend("pybullet").tune("pybullet", scenes, DT, restitution=0.75, alpha_mode="constant")
    rec = params["restitution"]
    assert rec["alpha_mode"] == "constant" and rec["alpha_height_m"] == 0.15   # the upper middle alpha of two
    alpha = rec["alpha_s_per_m"]
    for s, row in zip(scenes, params["achieved"]):
        ode_e = hunt_crossley_ode(s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps, alpha, s.gravity_mps2)["e"]
        assert row["reference_restitution"] == pytest.approx(ode_e, abs=1e-6), s.drop_height_m
        assert row["damping_alpha_s_per_m"] == pytest.approx(alpha, rel=1e-12)
    es = [row["reference_restitution"] for row in params["achieved"]]
    assert es[0] == pytest.approx(0.75, abs=1e-6) and es[1] < 0.6            # 2 m with 0.15 m's alpha
