"""One MuJoCo drop scene (issue 24, rule 3): the simulation (engines.mujoco.drop.build_spec) and the
exported stand-alone drop scene (engines.mujoco.export.scene_xml) come from one template
(engines.mujoco.scene_mjcf.drop_mjcf); the exported file reloads and reproduces the simulated drop."""
from __future__ import annotations

import numpy as np
import pytest

from tests.helpers import assert_same_drop, require

require("mujoco")

import mujoco  # noqa: E402

from hertz_head_drop.engines.mujoco.drop import MujocoEngine, build_spec, default_params  # noqa: E402
from hertz_head_drop.engines.mujoco.export import scene_xml, simulate_mjcf  # noqa: E402
from hertz_head_drop.engines.mujoco.fit import MujocoCalibration  # noqa: E402
from hertz_head_drop.engines.mujoco.timestep_search import scene_for  # noqa: E402
from hertz_head_drop.scenes import registry  # noqa: E402
from hertz_head_drop.scenes.scene import SceneError  # noqa: E402

HEIGHTS = [0.15, 0.3, 1.0]


def _cal(integrator="implicitfast", solver="Newton", cone="elliptic", subject="9mo") -> MujocoCalibration:
    """A calibration record by hand (the closed-form start map's contact; no fit needed here)."""
    sc = registry.drop(subject, "aluminium", HEIGHTS[-1])
    solref, solimp = default_params(sc)
    return MujocoCalibration(subject=subject, solref=tuple(solref), solimp=tuple(solimp), mass_kg=sc.mass_kg,
                             radius_m=sc.head.radius_m, stiffness_N_per_m1p5=sc.stiffness_N_per_m1p5,
                             timestep_s=1e-4, integrator=integrator, solver=solver, cone=cone, condim=1,
                             heights_m=list(HEIGHTS), mode="multi_height", rollouts=0, simulations=0, wall_s=0.0,
                             converged=True, achieved=[], tol_pct=2.0)


@pytest.mark.parametrize("settings", [("implicitfast", "Newton", "elliptic"), ("euler", "cg", "pyramidal"),
                                      ("RK4", "PGS", "elliptic")])
def test_exported_scene_reproduces_the_simulated_drop(tmp_path, settings):
    """Every keyframe of the exported file, rolled out, is the engine's own drop of that scene: the
    same model, and the start speeds differ only in the last bit (the keyframe's sqrt(2 g h - 2 g gap)
    against the engine's sqrt(v0^2 - 2 g gap)): arrays within 1e-12 of their range (measured 4e-15
    relative), peak, pulse and compression within 1e-9 relative. Lower-case settings (``euler``,
    ``cg``) were written as is before, which MuJoCo's XML reader refuses."""
    cal = _cal(*settings)
    path = tmp_path / "drop.xml"
    path.write_text(scene_xml(cal, 9.81))
    eng = MujocoEngine(solref=cal.solref, solimp=cal.solimp)
    for h in HEIGHTS:
        got = simulate_mjcf(path, cal, h)
        want = eng.simulate(scene_for(cal, h))
        assert_same_drop(got, want, f"{h} m")
        assert got.force_N.max() > 0 and got.x_m.max() > 0


def test_the_simulated_head_has_its_centre_of_mass_at_the_sphere_centre():
    """MjSpec left body.ipos unset (NaN) and MuJoCo 4's compiler put the COM R + gap above the sphere
    centre (0.079 m for 9mo): the scene now says where it is, as the exported file always did."""
    sc = registry.drop("9mo", "aluminium", 0.3)
    model = build_spec(sc, *default_params(sc)).compile()
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    head = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "head")
    np.testing.assert_array_equal(model.body_ipos[head], [0.0, 0.0, 0.0])
    assert data.xipos[head][2] == data.xpos[head][2] == pytest.approx(sc.head.radius_m + 1e-3, abs=1e-15)
    m, R = sc.mass_kg, sc.head.radius_m
    np.testing.assert_allclose(model.body_inertia[head], [0.4 * m * R * R] * 3, rtol=1e-15)
    assert model.body_mass[head] == m


def test_one_template_gives_the_same_model():
    """The engine's model and the exported file's compile to the same physics arrays."""
    cal = _cal()
    sc = scene_for(cal, 0.3)
    a = build_spec(sc, cal.solref, cal.solimp).compile()
    b = mujoco.MjModel.from_xml_string(scene_xml(cal, sc.gravity_mps2))
    for k in ("body_mass", "body_inertia", "body_ipos", "body_pos", "geom_size", "geom_solref", "geom_solimp",
              "geom_priority", "geom_condim", "geom_margin", "site_size", "dof_M0", "body_invweight0"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k), err_msg=k)
    for k in ("timestep", "gravity", "integrator", "solver", "cone"):
        assert np.all(getattr(a.opt, k) == getattr(b.opt, k)), k
    assert b.nkey == len(cal.heights_m) and a.nkey == 0


def test_unknown_setting_is_named():
    sc = registry.drop("9mo", "aluminium", 0.3).with_settings(integrator="leapfrog")
    with pytest.raises(SceneError, match="EngineSettings.integrator = 'leapfrog' is not a MuJoCo integrator; "
                                         "valid: euler, rk4, implicit, implicitfast"):
        build_spec(sc, *default_params(sc))
