"""PyBulletHeadContact (issue 23): the per-step schedule and the applied law keep F = k x^1.5 on a
free head and on a head with a torso fixed to it, against the tests' own ODE."""
from __future__ import annotations

import math

import numpy as np
import pytest

from tests.helpers import hunt_crossley_ode, require

p = require("pybullet")

from hertz_head_drop.engines.pybullet.head_contact import PyBulletHeadContact  # noqa: E402

M, R, K, G = 1.6106, 0.0741, 2.15e6, 9.81


def _drop(torso_kg, mode, dt=1e-5, h=0.3):
    cid = p.connect(p.DIRECT)
    try:
        p.setGravity(0, 0, -G, physicsClientId=cid)
        plane = p.createMultiBody(0, p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid), physicsClientId=cid)
        p.changeDynamics(plane, -1, contactStiffness=1e12, contactDamping=0, physicsClientId=cid)
        kw = {}
        if torso_kg:   # a torso fixed above the head, not touching the floor
            box = p.createCollisionShape(p.GEOM_BOX, halfExtents=[.08, .06, .1], physicsClientId=cid)
            kw = dict(linkMasses=[torso_kg], linkCollisionShapeIndices=[box], linkVisualShapeIndices=[-1],
                      linkPositions=[[0, 0, 0.25]], linkOrientations=[[0, 0, 0, 1]],
                      linkInertialFramePositions=[[0, 0, 0]], linkInertialFrameOrientations=[[0, 0, 0, 1]],
                      linkParentIndices=[0], linkJointTypes=[p.JOINT_FIXED], linkJointAxis=[[0, 0, 1]])
        body = p.createMultiBody(M, p.createCollisionShape(p.GEOM_SPHERE, radius=R, physicsClientId=cid), -1,
                                 [0, 0, R + 1e-6], physicsClientId=cid, **kw)
        p.changeDynamics(body, -1, linearDamping=0, angularDamping=0, physicsClientId=cid)
        p.resetBaseVelocity(body, [0, 0, -math.sqrt(2 * G * h)], [0, 0, 0], physicsClientId=cid)
        hc = PyBulletHeadContact(p, body, -1, plane, k_N_per_m1p5=K, timestep_s=dt, mode=mode, physicsClientId=cid)
        F, x = [], []
        for _ in range(int(0.02 / dt)):
            hc.step()
            F.append(hc.force())
            x.append(R - p.getBasePositionAndOrientation(body, physicsClientId=cid)[0][2])
        return np.array(F), np.array(x)
    finally:
        p.disconnect(cid)


@pytest.mark.parametrize("mode", ["scheduled", "applied"])
@pytest.mark.parametrize("torso_kg", [None, 4.0])
def test_head_contact_follows_hertz_of_the_whole_mass(torso_kg, mode):
    F, x = _drop(torso_kg, mode)
    i = int(F.argmax())
    assert F[i] / (K * x[i] ** 1.5) == pytest.approx(1.0, abs=1e-4)
    ref = hunt_crossley_ode(M + (torso_kg or 0.0), K, math.sqrt(2 * G * 0.3), g=G)
    assert F.max() == pytest.approx(ref["peak_force_N"], rel=5e-4)
    assert x.max() * 1e3 == pytest.approx(ref["max_compression_mm"], rel=5e-4)


def test_the_law_comes_from_the_age_group_and_a_bad_mode_is_refused():
    from hertz_head_drop.engines.law import law_stiffness
    cid = p.connect(p.DIRECT)
    try:
        plane = p.createMultiBody(0, p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid), physicsClientId=cid)
        body = p.createMultiBody(M, p.createCollisionShape(p.GEOM_SPHERE, radius=R, physicsClientId=cid),
                                 physicsClientId=cid)
        hc = PyBulletHeadContact(p, body, -1, plane, subject="11mo", physicsClientId=cid)
        assert hc.k == law_stiffness("11mo") == pytest.approx(2.15e6)
        with pytest.raises(ValueError, match="mode 'linear'"):
            PyBulletHeadContact(p, body, -1, plane, mode="linear", physicsClientId=cid)
    finally:
        p.disconnect(cid)


def test_an_export_that_misses_its_target_names_the_schedule_that_holds():
    from hertz_head_drop.engines.pybullet.files import _status_text
    meta = {"meets_target": {"met": False, "worst_err_pct": 26.7, "tol_pct": 2.0},
            "achieved": [{"height_m": 0.3, "metric": "peak_accel_g", "err_pct": -26.7}]}
    text = _status_text(meta)
    assert "does NOT meet" in text and "PyBulletHeadContact" in text
    meta["meets_target"]["met"] = True
    assert "PyBulletHeadContact" not in _status_text(meta)
