"""The tuned contact in a user's own model (issue 12): heads on torsos, mesh heads, the exact
force-law reference in each engine, the user-loop helpers and the exported PyBullet snippet.

Targets: at each calibrated height, F/(k x^1.5) at the force peak within 2 % of 1 and peak
acceleration, pulse width and compression within 2 % of the exact force-law contact in the
same model; the force-law reference within 0.1 % of the closed form on a free head."""
from __future__ import annotations

import json
import math
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hertz_head_drop.compare import check_model as cm
from hertz_head_drop.engines.hertz import peaks_gravity

from tests.helpers import require
from tests.user_models import HEAD_MASS_KG, HEAD_RADIUS_M, head_on_torso_mjcf, mesh_head_mjcf

mujoco = require("mujoco")
pybullet_data = require("pybullet_data")
HUMANOID_MJCF = Path(pybullet_data.getDataPath()) / "mjcf" / "humanoid.xml"
K_9MO = 949000.0                 # the 9-month law's k, N/m^1.5 (scenes.registry)
HEIGHTS = (0.15, 0.3)
DT = 1e-4
G = 9.81
TORSOS = {"free": (0.0, "ball"), "ball_2kg": (2.0, "ball"), "ball_6kg": (6.0, "ball"), "weld_6kg": (6.0, "weld")}
GRADED3 = ("peak_accel_g", "pulse_width_ms", "max_compression_mm")


@pytest.fixture(scope="module")
def mujoco_params(tmp_path_factory):
    from hertz_head_drop.engines.mujoco.export import export
    rec = export("9mo", DT, list(HEIGHTS), tmp_path_factory.mktemp("exp_mj"))
    return Path(rec["files"]["json"])


def _model(tmp_path, name):
    if name == "humanoid":
        return HUMANOID_MJCF, {"geom": "head"}
    tk, j = TORSOS[name]
    return head_on_torso_mjcf(tmp_path / f"{name}.xml", tk, j), {"body": "head"}


# --- MuJoCo -------------------------------------------------------------------------------
def test_effective_mass_is_what_the_contact_sees(tmp_path):
    from hertz_head_drop.engines.mujoco.hertz_contact import deepest_point, effective_mass
    for name, want in (("free", HEAD_MASS_KG), ("ball_2kg", HEAD_MASS_KG + 2), ("weld_6kg", HEAD_MASS_KG + 6)):
        m = mujoco.MjModel.from_xml_path(str(_model(tmp_path, name)[0]))
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        hb = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "head")
        _, p, _ = deepest_point(m, d, [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "head_g")], 0)
        # head-down chain: the torso is straight above the head, so it all stands behind the contact
        assert effective_mass(m, d, hb, p) == pytest.approx(want, rel=1e-9)
    # a point off the centre line of a free sphere: rotation lowers the effective mass
    m = mujoco.MjModel.from_xml_path(str(_model(tmp_path, "free")[0]))
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    off = d.xpos[1] + np.array([0.05, 0, -0.05])
    assert effective_mass(m, d, 1, off) < HEAD_MASS_KG


def test_mujoco_force_law_reference_matches_the_closed_form(tmp_path):
    """The exact-force contact (native pair excluded, k x^1.5 through qfrc_applied) on a free head."""
    from hertz_head_drop.engines import backend
    from hertz_head_drop.engines.metrics import metrics
    b = backend("mujoco")
    head = b.isolate(_model(tmp_path, "free")[0], body="head")
    wm = b.prepare_whole(head, DT, G, reference=True)
    for h in HEIGHTS:
        tr, eff = b.simulate_whole(wm, h, G, 0.1, hertz_k=K_9MO)
        mt = metrics(tr)
        hp = peaks_gravity(HEAD_MASS_KG, K_9MO, math.sqrt(2 * G * h), G)
        assert mt["peak_accel_g"] == pytest.approx(hp.peak_accel_mps2 / G, rel=1e-3)
        assert mt["max_compression_mm"] == pytest.approx(hp.max_compression_m * 1e3, rel=1e-3)
        assert mt["pulse_width_ms"] == pytest.approx(hp.pulse_width_s * 1e3, rel=1e-3)
        assert eff["contact"].startswith("exact force law") and eff["momentum_mass_kg"] == pytest.approx(
            HEAD_MASS_KG, rel=1e-3)


@pytest.mark.parametrize("name", list(TORSOS) + ["humanoid"])
def test_apply_holds_the_law_in_the_whole_model(tmp_path, mujoco_params, name):
    """The patched MJCF alone (re-calibrated at the impact's effective mass, diagexact) holds
    F = k x^1.5 in the whole model; as found (MuJoCo's default contact) it fails the same grading."""
    path, sel = _model(tmp_path, name)
    out = tmp_path / "out"
    rec = cm.check(path, "9mo", whole_model=True, apply=str(mujoco_params), out=out, heights_m=HEIGHTS, **sel)
    rows = pd.read_csv(out / "check.csv")
    w = rows[(rows.stage == "whole_model") & rows.metric.isin(GRADED3)]
    assert len(w) == 3 * len(HEIGHTS)
    assert (w.departure_pct.abs() <= 2.0).all(), w[["height_m", "metric", "model", "hertz", "departure_pct"]]
    for r in rec["whole_model"]["per_height"]:
        assert abs(r["force_law_ratio_at_peak"] - 1) <= 0.02, r["force_law_ratio_at_peak"]
        assert r["max_head_contacts"] == 1
    assert rec["verdict_stages"] == ["applied", "whole_model"] and rec["passed"]
    a = rec["applied_whole"]
    xml = Path(a["file"]).read_text()
    assert 'diagexact="enable"' in xml and "hertz_head_drop_m_eff_kg" in xml
    # the mass it was built for is the effective mass the whole model's head contact sees
    assert a["effective_mass_kg"] == pytest.approx(rec["whole_model"]["per_height"][0]["mass_at_peak_force_kg"],
                                                   rel=0.05)
    if name != "free":
        assert a["effective_mass_kg"] > 1.5 * rec["head_mass_kg"]
    if name not in ("ball_6kg", "humanoid"):
        return
    # the grading can fail: the model as found, same stage, same reference
    rec0 = cm.check(path, "9mo", whole_model=True, out=tmp_path / "as_found", heights_m=HEIGHTS, **sel)
    rows0 = pd.read_csv(tmp_path / "as_found" / "check.csv")
    w0 = rows0[(rows0.stage == "whole_model") & rows0.metric.isin(GRADED3)]
    worst = w0.assign(dev=w0.departure_pct.abs().fillna(np.inf)).groupby("height_m").dev.max()
    assert not rec0["passed"] and (worst > 10).all(), worst


def _user_loop(path, h, solref=None, solimp=None, m_cal=None, reference=False):
    """A user's own stepping loop on a head-down model (head body 'head', geom 'head_g')."""
    from hertz_head_drop.engines.mujoco.hertz_contact import (HertzForce, MassScaledContact, _jac_point,
                                                              deepest_point, exclude_head_floor)
    spec = mujoco.MjSpec.from_file(str(path))
    spec.option.timestep = DT
    if reference:
        exclude_head_floor(spec, "head")
    m = spec.compile()
    hb = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "head")
    hg = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "head_g")
    hg_list = [hg]
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    d.qpos[2] -= d.geom_xpos[hg][2] - HEAD_RADIUS_M - 1e-3            # lowest head point 1 mm above the floor
    d.qvel[2] = -math.sqrt(2 * G * h - 2 * G * 1e-3)                  # touches down at sqrt(2 g h)
    if reference:
        law = HertzForce(m, hb, hg_list, 0, K_9MO)
    elif solref is not None:
        m.geom_priority[hg], m.geom_condim[hg] = 1, 1
        law = MassScaledContact(m, hb, hg_list, 0, solref, solimp, m_cal)
    X, F, VZ = [], [], []
    f6 = np.zeros(6)
    for _ in range(int(0.08 / DT)):
        (law.apply if reference else law.update)(d)
        mujoco.mj_forward(m, d)
        X.append(-deepest_point(m, d, hg_list, 0)[0])
        VZ.append(float(_jac_point(m, d, hb, d.xipos[hb])[2] @ d.qvel))     # the head's centre
        mujoco.mj_step(m, d)
        if reference:
            F.append(law.force_N)
        else:
            f = 0.0
            for c in range(d.ncon):
                mujoco.mj_contactForce(m, d, c, f6)
                f += f6[0]
            F.append(f)
        if len(X) > 20 and X[-1] < 0 and max(F) > 0 and VZ[-1] > 0:
            break
    X, F, VZ = map(np.asarray, (X, F, VZ))
    return X, F, VZ


def _summary(X, F, VZ):
    a = np.r_[np.diff(VZ) / DT + G, 0.0]
    ins = X > 0
    i1 = int(np.argmax(ins))
    i2 = i1 + int(np.argmax(~ins[i1:]))
    cross = [(i - 1) + (-X[i - 1]) / (X[i] - X[i - 1]) for i in (i1, i2)]
    ipk = int(np.argmax(F))
    return {"ratio": F[ipk] / (K_9MO * X[ipk] ** 1.5), "peak_accel_g": a.max() / G,
            "pulse_width_ms": (cross[1] - cross[0]) * DT * 1e3, "max_compression_mm": X.max() * 1e3}


@pytest.mark.parametrize("name", ["ball_6kg", "weld_6kg"])
def test_mass_scaled_helper_keeps_the_law_in_a_user_loop(tmp_path, name):
    """Dynamic variant: a free-sphere calibration at the head's own mass, kept on the law by
    MassScaledContact.update(data) before each mj_step."""
    from dataclasses import replace
    from hertz_head_drop.engines.mujoco.fit import calibrate
    from hertz_head_drop.scenes import EngineSettings, registry
    sc = registry.drop("9mo", "aluminium", 0.3, settings=EngineSettings(timestep_s=DT))
    cal = calibrate(sc.with_(head=replace(sc.head, mass_kg=HEAD_MASS_KG)), list(HEIGHTS))
    path = _model(tmp_path, name)[0]
    for h in HEIGHTS:
        ref = _summary(*_user_loop(path, h, reference=True))
        nat = _summary(*_user_loop(path, h, cal.solref, cal.solimp, cal.mass_kg))
        assert abs(nat["ratio"] - 1) <= 0.02, nat
        for q in GRADED3:
            assert nat[q] == pytest.approx(ref[q], rel=0.02), (h, q, nat, ref)


def test_mesh_head_records_its_contact_count(tmp_path, mujoco_params):
    """A mesh head gets several head-plane contacts as given (recorded); --apply collides an
    equivalent sphere (the effective radius at the impact point) in place of the mesh: one
    contact, and the law within the 5 % target of the exact force-law reference."""
    path = mesh_head_mjcf(tmp_path / "mesh.xml", torso_kg=6.0)
    rec = cm.check(path, "9mo", body="head", whole_model=True, out=tmp_path / "g", heights_m=(0.3,))
    (r,) = rec["whole_model"]["per_height"]
    assert r["max_head_contacts"] >= 2 and r["reference_max_head_contacts"] == 1
    assert any("head-plane contacts at once" in n for n in rec["notes"])
    assert rec["force_law_fits"][0]["max_head_contacts"] >= 2
    rec = cm.check(path, "9mo", body="head", whole_model=True, apply=str(mujoco_params), out=tmp_path / "o",
                   heights_m=(0.3,))
    sph = rec["applied_whole"]["equivalent_sphere"]
    assert sph["replaces"] == ["head_g"] and 0.05 < sph["radius_m"] < 0.1
    (r,) = rec["whole_model"]["per_height"]
    assert r["max_head_contacts"] == 1
    assert abs(r["force_law_ratio_at_peak"] - 1) <= 0.05
    rows = pd.read_csv(tmp_path / "o" / "check.csv")
    for stage in ("applied", "whole_model"):
        d = rows[(rows.stage == stage) & rows.metric.isin(GRADED3)]
        assert (d.departure_pct.abs() <= 5.0).all(), (stage, d[["metric", "departure_pct"]])


# --- PyBullet -----------------------------------------------------------------------------
def _pb_drop(torso_kg, joint, h, mode, k=K_9MO):
    import pybullet as p
    from hertz_head_drop.engines.pybullet.drop import PLANE_STIFFNESS
    from hertz_head_drop.engines.pybullet.hertz_contact import HertzForce, HertzStiffness
    cid = p.connect(p.DIRECT)
    try:
        p.setGravity(0, 0, -G, physicsClientId=cid)
        p.setPhysicsEngineParameter(fixedTimeStep=DT, numSubSteps=0, contactSlop=0.0, physicsClientId=cid)
        plane = p.createMultiBody(0, p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid), physicsClientId=cid)
        p.changeDynamics(plane, -1, contactStiffness=PLANE_STIFFNESS, contactDamping=0.0, physicsClientId=cid)
        hs = p.createCollisionShape(p.GEOM_SPHERE, radius=HEAD_RADIUS_M, physicsClientId=cid)
        if torso_kg == 0:
            b, link = p.createMultiBody(HEAD_MASS_KG, hs, basePosition=[0, 0, HEAD_RADIUS_M], physicsClientId=cid), -1
        else:
            ts = p.createCollisionShape(p.GEOM_BOX, halfExtents=[0.06, 0.08, 0.1], physicsClientId=cid)
            jt = p.JOINT_SPHERICAL if joint == "ball" else p.JOINT_FIXED
            b = p.createMultiBody(torso_kg, ts, basePosition=[0, 0, HEAD_RADIUS_M + 0.2], linkMasses=[HEAD_MASS_KG],
                                  linkCollisionShapeIndices=[hs], linkVisualShapeIndices=[-1],
                                  linkPositions=[[0, 0, -0.2]], linkOrientations=[[0, 0, 0, 1]],
                                  linkInertialFramePositions=[[0, 0, 0]], linkInertialFrameOrientations=[[0, 0, 0, 1]],
                                  linkParentIndices=[0], linkJointTypes=[jt], linkJointAxis=[[0, 0, 1]],
                                  physicsClientId=cid)
            link = 0
            if joint == "ball":   # no joint motor: a free ball joint
                p.setJointMotorControlMultiDof(b, 0, p.POSITION_CONTROL, targetPosition=[0, 0, 0, 1],
                                               force=[0, 0, 0], physicsClientId=cid)
            p.setCollisionFilterPair(b, plane, -1, -1, 0, physicsClientId=cid)
        for li in ((-1, 0) if torso_kg else (-1,)):
            p.changeDynamics(b, li, linearDamping=0, angularDamping=0, physicsClientId=cid)
        p.resetBaseVelocity(b, [0, 0, -math.sqrt(2 * G * h)], [0, 0, 0], physicsClientId=cid)
        law = (HertzForce(p, cid, b, link, plane, k) if mode == "reference"
               else HertzStiffness(p, cid, b, link, plane, k, DT))
        X, V = [0.0], [-math.sqrt(2 * G * h)]
        for _ in range(int(0.08 / DT)):
            law.apply() if mode == "reference" else law.update()
            p.stepSimulation(physicsClientId=cid)
            st = p.getLinkState(b, link, computeLinkVelocity=1, physicsClientId=cid) if link >= 0 else None
            z = st[0][2] if st else p.getBasePositionAndOrientation(b, physicsClientId=cid)[0][2]
            vz = st[6][2] if st else p.getBaseVelocity(b, physicsClientId=cid)[0][2]
            X.append(HEAD_RADIUS_M - z)
            V.append(vz)
            if len(X) > 5 and X[-1] < 0 and vz > 0:
                break
    finally:
        p.disconnect(cid)
    X, V = np.asarray(X), np.asarray(V)
    a = np.diff(V) / DT + G                          # force of step n -> n+1 (backward Euler)
    i2 = 1 + int(np.argmax(X[1:] <= 0))
    t_end = (i2 - 1) + X[i2 - 1] / (X[i2 - 1] - X[i2])
    ipk = int(np.argmax(a)) + 1
    f_pk = a[ipk - 1] * (HEAD_MASS_KG + torso_kg) if joint == "weld" or torso_kg == 0 else math.nan
    return {"peak_accel_g": a.max() / G, "pulse_width_ms": t_end * DT * 1e3, "max_compression_mm": X.max() * 1e3,
            "ratio": f_pk / (k * X[ipk] ** 1.5) if math.isfinite(f_pk) else math.nan}


def test_pybullet_force_law_reference_matches_the_closed_form():
    for h in HEIGHTS:
        r = _pb_drop(0, "free", h, "reference")
        hp = peaks_gravity(HEAD_MASS_KG, K_9MO, math.sqrt(2 * G * h), G)
        assert r["peak_accel_g"] == pytest.approx(hp.peak_accel_mps2 / G, rel=1e-3)
        assert r["max_compression_mm"] == pytest.approx(hp.max_compression_m * 1e3, rel=1e-3)
        assert r["pulse_width_ms"] == pytest.approx(hp.pulse_width_s * 1e3, rel=1e-3)


@pytest.mark.parametrize("name", list(TORSOS))
def test_pybullet_scheduled_helper_holds_on_an_articulated_head(name):
    tk, j = TORSOS[name]
    for h in HEIGHTS:
        ref, nat = _pb_drop(tk, j, h, "reference"), _pb_drop(tk, j, h, "scheduled")
        for q in GRADED3:
            assert nat[q] == pytest.approx(ref[q], rel=0.02), (h, q, nat, ref)
        if math.isfinite(nat["ratio"]):      # rigid head-torso: F = (m_total) a at the force peak
            assert abs(nat["ratio"] - 1) <= 0.02, nat
    # a constant stiffness (the URDF <contact> kind) misses the reference: the comparison can fail
    from hertz_head_drop.engines.pybullet import hertz_contact as hc
    orig = hc.HertzStiffness.stiffness
    try:
        hc.HertzStiffness.stiffness = lambda self, x, u, a: 2e6
        const = _pb_drop(tk, j, 0.3, "scheduled")
    finally:
        hc.HertzStiffness.stiffness = orig
    assert abs(const["peak_accel_g"] / _pb_drop(tk, j, 0.3, "reference")["peak_accel_g"] - 1) > 0.1


def test_exported_pybullet_snippet_runs_as_shipped(tmp_path):
    """The snippet text written by the export, executed in a fresh interpreter: set up, drop
    the head with the mass-free scheduled stiffness, compare with the closed form."""
    from hertz_head_drop.engines.pybullet.files import snippet_text, urdf_text
    from hertz_head_drop.engines.pybullet.drop import pybullet_version
    meta = {"subject": "P14M", "criterion": "curve_lsq", "mode": "single_height", "timestep_s": DT,
            "heights_m": [0.3], "engine_version": pybullet_version(), "mass_kg": HEAD_MASS_KG,
            "radius_m": HEAD_RADIUS_M, "contact_stiffness_N_per_m1.5": K_9MO,
            "engine_parameters": {"contactStiffness": 2.0e6, "contactDamping": 0.0, "lateralFriction": 0.5},
            "stiffness_law": None, "achieved": [{"height_m": 0.3, "peak_accel_err_pct": 0.0,
                                                 "pulse_width_err_pct": 0.0, "max_compression_err_pct": 0.0}],
            "meets_target": {"met": False, "worst_err_pct": 0.0, "tol_pct": 2.0},   # the export's verdict fields
            "provenance": {"date_utc": "test", "versions": {}, "commit": None, "command": "test"}}
    (tmp_path / "head.urdf").write_text(urdf_text("P14M", HEAD_MASS_KG, HEAD_RADIUS_M, 2.0e6, 0.0, 0.5,
                                                  pybullet_version()))
    (tmp_path / "snippet.py").write_text(snippet_text(meta, "head.urdf"))
    driver = textwrap.dedent("""
        import json, math, runpy
        import pybullet as p
        ns = runpy.run_path("snippet.py")
        cid, plane, head = ns["setup"](use_urdf=True)
        v0 = math.sqrt(2 * 9.81 * 0.3)
        p.resetBaseVelocity(head, [0, 0, -v0], [0, 0, 0], physicsClientId=cid)
        u_prev, vz, acc = None, [-v0], []
        for n in range(2000):
            x, u = ns["penetration"](head, -1, plane, cid)
            a = 0.0 if u_prev is None else (u - u_prev) / ns["TIMESTEP_S"]
            u_prev = u
            p.changeDynamics(head, -1, contactStiffness=ns["hertz_stiffness"](x, u, a), contactDamping=0.0,
                             physicsClientId=cid)
            p.stepSimulation(physicsClientId=cid)
            vz.append(p.getBaseVelocity(head, physicsClientId=cid)[0][2])
            acc.append((vz[-1] - vz[-2]) / ns["TIMESTEP_S"] + 9.81)
            if vz[-1] > 0 and x <= 0 and n > 10:
                break
        print(json.dumps({"peak_g": max(acc) / 9.81}))
    """)
    res = subprocess.run([sys.executable, "-c", driver], cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert res.returncode == 0, res.stderr[-2000:]
    out = json.loads(res.stdout.strip().splitlines()[-1])
    hp = peaks_gravity(HEAD_MASS_KG, K_9MO, math.sqrt(2 * G * 0.3), G)
    assert out["peak_g"] == pytest.approx(hp.peak_accel_mps2 / G, rel=0.01)
