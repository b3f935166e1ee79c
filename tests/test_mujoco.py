"""MuJoCo engine, calibration and export against the Hertz reference (gravity during contact)."""
from __future__ import annotations

import json
import math

import numpy as np
import pytest

from tests.helpers import require

mujoco = require("mujoco")

from hertz_head_drop.engines.mujoco.export import export, simulate_mjcf  # noqa: E402
from hertz_head_drop.engines.mujoco.fit import calibrate  # noqa: E402
from hertz_head_drop.engines.mujoco.timestep_search import max_timestep_within  # noqa: E402
from hertz_head_drop.engines.metrics import curve_rms_pct, metrics  # noqa: E402
from hertz_head_drop.engines import get_engine  # noqa: E402
from hertz_head_drop.engines.base import EngineError, TimestepTooCoarseError  # noqa: E402
from hertz_head_drop.engines.hertz import HertzEngine  # noqa: E402
from hertz_head_drop.engines.mujoco.drop import MujocoEngine, contact_force_law  # noqa: E402
from hertz_head_drop.scenes import registry  # noqa: E402
from hertz_head_drop.scenes.scene import EngineSettings, SceneError  # noqa: E402

DT = 1e-4


@pytest.fixture(scope="module")
def scene():
    return registry.drop("neonate", "aluminium", 0.3, settings=EngineSettings(timestep_s=DT))


@pytest.fixture(scope="module")
def cal(scene):
    return calibrate(scene)


@pytest.fixture(scope="module")
def hertz(scene):
    return HertzEngine(contact_gravity=True).simulate(scene)


def test_registry_and_force_law(scene):
    eng = get_engine("mujoco")
    assert eng.name == "mujoco"
    # a non-trivial damped law with a mid-range midpoint, to exercise every term
    solref, solimp = (-40000.0, -20.0), (0.1, 0.6, 0.02, 0.3, 3.0)
    tr = MujocoEngine(solref=solref, solimp=solimp).simulate(scene)
    law = contact_force_law(tr.x_m, tr.v_mps, scene.mass_kg, solref, solimp, scene.gravity_mps2)
    err = np.max(np.abs(law - tr.force_N))
    assert tr.force_N.max() > 100
    assert err < 1e-8 * tr.force_N.max(), f"force deviates from the solref/solimp law by {err:.3g} N"
    np.testing.assert_allclose(tr.a_mps2, tr.force_N / scene.mass_kg)
    assert tr.info["mujoco_version"] == mujoco.__version__
    assert tr.info["solref"] == list(solref)


def test_energy_and_velocity(scene, cal):
    tr = MujocoEngine(solref=cal.solref, solimp=cal.solimp).simulate(scene)
    m = metrics(tr)
    v_in = float(np.interp(0.0, tr.t_s, tr.v_mps))
    assert abs(v_in / scene.v0_mps - 1) < 1e-3, f"touchdown speed {v_in:.5f} vs v0 {scene.v0_mps:.5f}"
    assert abs(m["rebound_velocity_ratio"] - 1) < 5e-3, f"elastic contact rebounds at {m['rebound_velocity_ratio']:.4f}"
    # energy balance at max compression: m v0^2/2 + m g d ~ work of the contact force
    i = int(np.argmax(tr.x_m))
    sel = (tr.x_m > 0) & (np.arange(len(tr.x_m)) <= i)
    work = np.trapezoid(tr.force_N[sel], tr.x_m[sel])
    ke = 0.5 * scene.mass_kg * scene.v0_mps ** 2 + scene.mass_kg * scene.gravity_mps2 * tr.x_m[i]
    assert abs(work / ke - 1) < 0.02, f"contact work {work:.4f} J vs energy {ke:.4f} J"
    assert tr.t_s[0] < 0 and tr.x_m[0] < 0


def test_calibrated_within_one_percent(scene, cal, hertz):
    assert cal.converged, cal.message
    assert cal.rollouts <= 100, f"{cal.rollouts} rollouts"
    tr = MujocoEngine(solref=cal.solref, solimp=cal.solimp).simulate(scene)
    mm, mh = metrics(tr), metrics(hertz)
    for k in ("peak_accel_g", "pulse_width_ms", "max_compression_mm"):
        err = 100 * (mm[k] / mh[k] - 1)
        assert abs(err) < 1.0, f"{k}: mujoco {mm[k]:.4f} vs hertz {mh[k]:.4f} ({err:+.3f} %)"
    rms = curve_rms_pct(tr, hertz)
    assert rms <= 1.0, f"a(t) RMS error {rms:.3f} % of peak"
    # the scene-options path gives the same trajectory
    tr2 = MujocoEngine().simulate(scene.with_settings(options={"solref": cal.solref, "solimp": cal.solimp}))
    assert metrics(tr2)["peak_accel_g"] == mm["peak_accel_g"]


def test_export_roundtrip(tmp_path, cal):
    rec = export(subject="neonate", timestep_s=DT, heights_m=[0.3], out_dir=tmp_path)
    data = json.loads((tmp_path / "mujoco_neonate.json").read_text())
    for k in ("engine", "subject", "mass_kg", "radius_m", "contact_stiffness_N_per_m1.5", "timestep_s",
              "heights_m", "parameters", "engine_version", "mode", "achieved"):
        assert k in data, k
    assert data["mode"] == "single_height" and data["engine_version"] == mujoco.__version__
    mujoco.MjModel.from_xml_path(str(tmp_path / "mujoco_neonate_default.xml"))
    tr = simulate_mjcf(tmp_path / "mujoco_neonate_drop.xml", cal, 0.3)
    got = metrics(tr)
    for k, want in rec["achieved"][0]["mujoco"].items():
        assert abs(got[k] / want - 1) < 1e-3, f"{k}: re-simulated {got[k]:.5f} vs calibrated {want:.5f}"
    assert not list(tmp_path.glob("*.tmp"))


def test_timestep_search(cal):
    r = max_timestep_within(cal, grid=[5e-5, 1e-4, 2e-4])
    assert r["max_timestep_s"] is not None and r["max_timestep_s"] >= 1e-4, r["grid"]


def test_coarse_timestep_raises(scene):
    with pytest.raises(TimestepTooCoarseError, match="pulse width"):
        MujocoEngine().simulate(scene.with_settings(timestep_s=2e-3))


def test_tunnelling_raises(scene):
    soft = scene.with_settings(duration_s=0.2)
    with pytest.raises(EngineError, match="tunnelled"):
        MujocoEngine(solref=(-1e-3, 0.0), solimp=(0.1, 0.5, 0.01, 0.001, 2.0)).simulate(soft)


def test_nan_raises(scene):
    with pytest.raises(EngineError, match="finite"):
        MujocoEngine(solref=(math.nan, 0.0)).simulate(scene)
    # absurdly stiff explicit spring: the step blows up (NaN / MuJoCo's bad-qacc reset)
    with pytest.raises(EngineError, match="non-finite"):
        MujocoEngine(solref=(-1e16, 0.0), solimp=(0.9, 0.95, 0.001, 0.5, 2.0)).simulate(scene)


def test_bad_timestep_raises():
    with pytest.raises(SceneError):
        EngineSettings(timestep_s=0.0)
    with pytest.raises(SceneError):
        EngineSettings(timestep_s=-1e-4)
