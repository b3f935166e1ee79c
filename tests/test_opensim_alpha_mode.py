"""Issue 25, damping: OpenSim's damped tune and export offer alpha per impact speed (the default)
or one constant alpha, and every output that shows e says which produced it.

Simbody's HuntCrossleyForce is F = k x^1.5 (1 + 1.5 c xdot): one c in a model is one constant
alpha = 1.5 c, and Hunt-Crossley then predicts a restitution falling with the impact speed.
Oracles: the dissipative reference (``engines.hertz.dissipative.restitution_of``) and the tests'
own ODE (``tests.helpers.hunt_crossley_ode``) with the engine's alpha, at 0.15, 0.3 and 2 m.
Before this change ``tune`` had no ``alpha_mode`` (TypeError), ``export`` swallowed it (``**_``)
and re-derived alpha per speed for its reference, and neither output said which alpha it used.
"""
from __future__ import annotations

import json
import re

import pytest

from tests.helpers import hunt_crossley_ode, require

require("opensim")

from hertz_head_drop import engines  # noqa: E402
from hertz_head_drop.engines.hertz.dissipative import exact_alpha, restitution_of  # noqa: E402
from hertz_head_drop.engines.opensim.drop import OpensimEngine  # noqa: E402
from hertz_head_drop.engines.opensim.export import export  # noqa: E402
from hertz_head_drop.scenes import EngineSettings, SceneError, registry  # noqa: E402

DT = 1e-4
HEIGHTS = (0.15, 0.3, 2.0)


def _scenes():
    return [registry.drop("9mo", "aluminium", h, settings=EngineSettings(timestep_s=DT)) for h in HEIGHTS]


def _alpha_at(s, e=0.75):
    return exact_alpha(s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps, e, s.gravity_mps2)


@pytest.fixture(scope="module")
def constant():
    scenes = _scenes()
    eng, params = engines.backend("opensim").tune("opensim", scenes, DT, restitution=0.75, alpha_mode="constant")
    return scenes, eng, params


def test_constant_alpha_opensim_e_varies_with_impact_speed_as_hunt_crossley_predicts(constant):
    scenes, eng, params = constant
    alpha = _alpha_at(scenes[1])                     # the median tuned height, 0.3 m
    rec = params["restitution"]
    assert rec["alpha_mode"] == "constant" and rec["alpha_height_m"] == 0.3
    assert rec["alpha_s_per_m"] == pytest.approx(alpha, rel=1e-12)
    es = []
    for s, row in zip(scenes, params["achieved"]):
        k = s.stiffness_N_per_m1p5
        assert 1.5 * eng.dissipation_c(s, k) == pytest.approx(alpha, rel=1e-12)     # one c at every height
        ref_e = restitution_of(s.mass_kg, k, s.v0_mps, alpha, s.gravity_mps2)
        ode_e = hunt_crossley_ode(s.mass_kg, k, s.v0_mps, alpha, s.gravity_mps2)["e"]
        assert ref_e == pytest.approx(ode_e, abs=1e-6)
        assert row["reference_restitution"] == pytest.approx(ode_e, abs=1e-6)
        assert row["rebound_velocity_ratio"] == pytest.approx(ode_e, abs=1e-4), s.drop_height_m
        es.append(row["rebound_velocity_ratio"])
    assert es[0] > 0.80 and es[1] == pytest.approx(0.75, abs=1e-4) and es[2] < 0.55      # 0.806, 0.750, 0.539
    assert params["converged"]
    said = rec["alpha"]
    assert said.startswith("constant alpha = 0.19") and "s/m" in said and "e depends on impact speed" in said


def test_per_speed_alpha_is_the_default_and_says_e_is_the_target_by_construction():
    scenes = _scenes()
    eng, params = engines.backend("opensim").tune("opensim", scenes, DT, restitution=0.75)
    rec = params["restitution"]
    assert rec["alpha_mode"] == "per_speed" and "alpha_s_per_m" not in rec
    assert rec["alpha"] == "alpha re-derived per impact speed: e = 0.75 is the target by construction at every height"
    for s, row in zip(scenes, params["achieved"]):
        a = 1.5 * eng.dissipation_c(s, s.stiffness_N_per_m1p5)
        assert a == pytest.approx(_alpha_at(s), rel=1e-12)
        assert hunt_crossley_ode(s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps, a)["e"] == pytest.approx(0.75, abs=1e-6)
        assert row["rebound_velocity_ratio"] == pytest.approx(0.75, abs=1e-4)


def test_elastic_tune_has_no_restitution_record():
    _, params = engines.backend("opensim").tune("opensim", _scenes()[:1], DT)
    assert "restitution" not in params


def test_constant_mode_without_its_speed_is_one_line():
    with pytest.raises(SceneError, match="alpha mode 'constant' needs the impact speed.*alpha_v0_mps"):
        OpensimEngine(restitution=0.75, alpha_mode="constant")
    with pytest.raises(SceneError, match="alpha mode 'often' is unknown"):
        OpensimEngine(restitution=0.75, alpha_mode="often")


def _comment(path) -> str:
    return next(c for c in re.findall(r"<!--(.*?)-->", path.read_text(), re.S) if "hertz-head-drop" in c)


@pytest.mark.parametrize("mode", ["per_speed", "constant"])
def test_export_says_which_alpha_graded_e(tmp_path, mode):
    rec = export("9mo", DT, HEIGHTS, tmp_path, restitution=0.75, alpha_mode=mode)
    on_disk = json.loads((tmp_path / "opensim_P14M.json").read_text())
    r = on_disk["restitution"]
    assert r["alpha_mode"] == mode
    alpha_file = r["alpha_in_file_s_per_m"]
    assert alpha_file == pytest.approx(_alpha_at(_scenes()[1]), rel=1e-12)       # both modes: the 0.3 m alpha
    for name in ("opensim_P14M_drop.osim", "opensim_P14M_force.xml"):
        text = " ".join(_comment(tmp_path / name).split())
        assert f"Graded against the Hunt-Crossley reference with {r['alpha']}" in text
        assert "the median tuned height (0.3 m)" in text
    scenes = _scenes()
    refs = [a["reference_restitution"] for a in rec["achieved"]]
    files_e = [a["rebound_velocity_ratio"] for a in rec["achieved"]]
    for s, e in zip(scenes, files_e):               # the file's own e: the constant-alpha law at every height
        assert e == pytest.approx(hunt_crossley_ode(s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps, alpha_file)["e"],
                                  abs=1e-4)
    if mode == "constant":       # graded against the file's own law: it meets the target
        assert "constant alpha = " in r["alpha"] and refs == pytest.approx(files_e, abs=1e-4)
        assert rec["meets_target"]["met"] and [c["c"] for c in r["c_per_height"]] == [alpha_file / 1.5] * 3
    else:                        # graded against e = 0.75 at every height: the one-c file cannot meet it
        assert "by construction" in r["alpha"] and refs == pytest.approx([0.75] * 3, abs=1e-9)
        assert not rec["meets_target"]["met"]
