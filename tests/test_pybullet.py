"""PyBullet engine, calibration and export against the exact Hertz law (gravity kept)."""
from __future__ import annotations

import json

import numpy as np
import pytest

from tests.helpers import require

require("pybullet")

from hertz_head_drop.engines.pybullet import fit as pf  # noqa: E402
from hertz_head_drop.engines.pybullet import restitution as pr  # noqa: E402
from hertz_head_drop.engines.pybullet import scheduled as ps  # noqa: E402
from hertz_head_drop.engines.pybullet import speed_law as psl  # noqa: E402
from hertz_head_drop.engines.pybullet.export import export  # noqa: E402
from hertz_head_drop.engines import get_engine  # noqa: E402
from hertz_head_drop.engines.base import EngineError, TimestepTooCoarseError  # noqa: E402
from hertz_head_drop.engines.pybullet.drop import PybulletEngine  # noqa: E402
from hertz_head_drop.scenes import registry  # noqa: E402
from hertz_head_drop.scenes.scene import EngineSettings  # noqa: E402

DT = 1e-4


def _scene(subject="neonate", h=0.30, dt=DT, **opts):
    return registry.drop(subject, "aluminium", h, settings=EngineSettings(timestep_s=dt, options=opts))


@pytest.fixture(scope="module")
def engine():
    e = PybulletEngine()
    yield e
    e.close()


@pytest.fixture(scope="module")
def lsq_neonate():
    return pf.calibrate("neonate", [0.30], DT, "curve_lsq")


@pytest.fixture(scope="module")
def exported(tmp_path_factory, lsq_neonate):
    out = tmp_path_factory.mktemp("pybullet_export")
    return out, export(subject="neonate", timestep_s=DT, heights_m=[0.30], out_dir=out)


def test_registry_builds_pybullet():
    e = get_engine("pybullet", contact_stiffness=2e4)
    try:
        assert e.name == "pybullet"
        tr = e.simulate(_scene())
        assert tr.engine == "pybullet" and tr.contact_gravity
        assert tr.info["pybullet_version"] and tr.info["contactStiffness"] == 2e4
        assert abs(tr.v_mps[0] - _scene().v0_mps) < 1e-12 and tr.x_m[0] == 0.0 and tr.t_s[0] == 0.0
    finally:
        e.close()


@pytest.mark.parametrize("K,C", [(2e4, 0.0), (5e4, 0.0), (5e4, 8.0)])
def test_force_is_backward_euler_linear_spring_damper(engine, K, C):
    engine.contact_stiffness, engine.contact_damping, engine.schedule = K, C, None
    tr = engine.simulate(_scene())
    F, x, u = tr.force_N, tr.x_m, tr.v_mps
    law = K * x + C * u
    sel = (x > 0) & (law > 0)      # unilateral: while K x + C u > 0
    err = np.max(np.abs(F[sel] - law[sel])) / F.max()
    assert sel.sum() > 50
    assert err < 1e-9, f"F = K x + C u violated by {err:.3g} of peak (K={K}, C={C})"
    assert np.all(F >= 0)


def test_options_from_scene_settings(engine):
    engine.contact_stiffness, engine.contact_damping, engine.schedule = None, 0.0, None
    tr = engine.simulate(_scene(contactStiffness=3e4, contactDamping=2.0))
    assert tr.info["contactStiffness"] == 3e4 and tr.info["contactDamping"] == 2.0


def test_lsq_fit_within_8pct_rms_at_fine_timestep():
    cal = pf.calibrate("neonate", [0.30], 1e-5, "curve_lsq")
    rms = cal.achieved[0]["curve_rms_pct"]
    assert cal.converged, cal.message
    assert rms < 8.0, f"LSQ linear fit RMS {rms:.3f} % of peak at dt 1e-5 (K={cal.contact_stiffness:.5g})"
    # and the known peak/pulse trade-off of a linear spring
    assert -14 < cal.achieved[0]["peak_accel_err_pct"] < -9, cal.achieved
    assert -6 < cal.achieved[0]["pulse_width_err_pct"] < -2, cal.achieved


@pytest.mark.xfail(strict=True, reason="known miss: at dt 1e-4 the implicit scheme's numerical damping "
                                        "(~K dt) adds ~0.4-0.9 pp to the linear law's 7.8 % floor")
def test_lsq_fit_within_8pct_rms_at_user_timestep(lsq_neonate):
    rms = lsq_neonate.achieved[0]["curve_rms_pct"]
    assert rms < 8.0, f"LSQ linear fit RMS {rms:.3f} % at dt 1e-4 (K={lsq_neonate.contact_stiffness:.5g})"


def test_lsq_fit_is_close_to_8pct_at_user_timestep(lsq_neonate):
    rms = lsq_neonate.achieved[0]["curve_rms_pct"]
    assert lsq_neonate.converged and rms < 9.0, f"RMS {rms:.3f} %"


@pytest.mark.parametrize("subject", ["neonate", "aprica", "P15F"])
def test_scheduled_mode_within_0p1pct(subject):
    """Claim ~0.05 % (engines/pybullet/drop.py); measured 0.002-0.046 %. 0.1 %: a predictor that
    loses its dt^2 term gives 0.15 % (test_claims_engines re-measures this independently)."""
    cal = ps.scheduled(subject, (0.15, 0.30, 2.0), DT, "hertz")
    for r in cal.achieved:
        for k in ("peak_accel_err_pct", "pulse_width_err_pct", "max_compression_err_pct"):
            assert abs(r[k]) <= 0.1, f"{subject} h={r['height_m']} {k} = {r[k]:.3f} %"
    assert cal.converged


@pytest.mark.parametrize("criterion", pf.CRITERIA)
def test_one_d_calibration_budget(criterion):
    cal = pf.calibrate("aprica", [0.376], DT, criterion)
    assert cal.simulations <= 25, f"{criterion}: {cal.simulations} simulations"
    assert cal.converged, cal.message
    if criterion != "curve_lsq":
        key = pf._ERR_OF[criterion]
        assert abs(cal.achieved[0][key]) < 0.1, cal.achieved


def test_nonconverged_fit_is_flagged():
    cal = pf.calibrate("aprica", [0.376], DT, "curve_lsq", max_evaluations=3)
    assert not cal.converged and cal.simulations <= 3


def test_exported_urdf_reproduces_calibration(exported):
    out, meta = exported
    for key in ("engine", "subject", "mass_kg", "radius_m", "contact_stiffness_N_per_m1.5", "timestep_s",
                "heights_m", "engine_version", "criterion", "mode", "achieved"):
        assert key in meta
    on_disk = json.loads((out / "neonate_pybullet.json").read_text())
    assert on_disk["engine_parameters"]["contactStiffness"] == meta["engine_parameters"]["contactStiffness"]
    urdf = (out / "neonate_pybullet_head.urdf").read_text()
    assert "<damping value=" in urdf and "<stiffness value=" in urdf and "<lateral_friction" in urdf
    compile((out / "neonate_pybullet_snippet.py").read_text(), "snippet", "exec")
    eng = PybulletEngine(urdf_path=out / "neonate_pybullet_head.urdf")
    try:
        s = _scene()
        r = pf.errors_vs_hertz(eng.simulate(s), s)
        a = meta["achieved"][0]
        assert eng.simulate(s).info["contactDamping"] == 0.0
    finally:
        eng.close()
    for k in ("peak_accel_err_pct", "pulse_width_err_pct", "max_compression_err_pct"):
        ratio = (1 + r[k] / 100) / (1 + a[k] / 100)      # re-simulated metric / calibrated metric
        assert abs(ratio - 1) < 1e-3, f"{k}: URDF re-simulation {r[k]:.4f} % vs calibrated {a[k]:.4f} %"


def test_timestep_1_240_refused(engine):
    engine.contact_stiffness, engine.schedule = 2e4, None
    with pytest.raises(TimestepTooCoarseError) as ei:
        engine.simulate(_scene(dt=1 / 240))
    msg = str(ei.value)
    assert "timestep 0.00417 s gives only 4.0 steps over" in msg and "ms" in msg and "timestep_s <= 0.00084 s" in msg


def test_tiny_stiffness_tunnels(engine):
    engine.contact_stiffness, engine.contact_damping, engine.schedule = 1.0, 0.0, None
    with pytest.raises(EngineError, match="tunnel"):
        engine.simulate(_scene())


def test_engine_reuses_one_client(engine):
    engine.contact_stiffness, engine.contact_damping, engine.schedule = 2e4, 0.0, None
    a = engine.simulate(_scene(h=0.15))
    b = engine.simulate(_scene(h=2.0))
    c = engine.simulate(_scene(h=0.15))
    assert a.info["client_id"] == b.info["client_id"] == engine.client_id
    np.testing.assert_array_equal(a.a_mps2, c.a_mps2)   # reset is complete: identical reruns


def test_speed_law_and_tradeoff():
    law = psl.stiffness_law("neonate", (0.15, 0.30, 2.0), DT)
    assert law["converged"] and 0.3 < law["p"] < 0.5, law["law"]
    assert law["max_law_deviation_pct"] < 2.0
    df = pf.tradeoff("neonate", 0.30, DT)
    assert list(df.criterion) == list(pf.CRITERIA)
    k = dict(zip(df.criterion, df.contactStiffness))
    assert k["peak_accel"] > k["curve_lsq"] > k["max_compression"]


def test_restitution_damping():
    cal = pr.damping_for_restitution("aprica", 0.376, DT, 0.75)
    assert cal.converged and abs(cal.extra["achieved_restitution"] - 0.75) < 1e-3
    assert cal.params["contactDamping"] > 0
    assert cal.extra["damping_effect_pct"]["peak_accel_err_pct"] < 0


def test_no_rebound_raises(engine):
    # heavy damping: the head stops and rests on the spring, never separating
    engine.contact_stiffness, engine.contact_damping, engine.schedule = 2e4, 2e3, None
    try:
        with pytest.raises(EngineError, match="no rebound"):
            engine.simulate(_scene())
    finally:
        engine.contact_damping = 0.0


def test_exported_snippet_and_urdf_name_their_pybullet_version(exported):
    import warnings
    out, meta = exported
    assert f"PyBullet {meta['engine_version']}" in (out / "neonate_pybullet_head.urdf").read_text()
    code = (out / "neonate_pybullet_snippet.py").read_text()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        exec(compile(code, "snippet", "exec"), {"__name__": "snippet"})  # same version: silent
    other = code.replace(f"TUNED_WITH_PYBULLET = {meta['engine_version']!r}", "TUNED_WITH_PYBULLET = '3.0.0'")
    assert other != code
    with pytest.warns(UserWarning, match="tuned with PyBullet 3.0.0"):
        exec(compile(other, "snippet", "exec"), {"__name__": "snippet"})
