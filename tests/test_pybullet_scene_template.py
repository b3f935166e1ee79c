"""One PyBullet head (issue 24, rule 3): the engine's simulated head (engines.pybullet.drop.PybulletEngine)
is loaded from the URDF text the export writes (engines.pybullet.head_urdf.urdf_text); the exported file,
loaded in PyBullet, reproduces the engine's drop and has the engine's body."""
from __future__ import annotations

import json

import numpy as np
import pytest

from tests.helpers import assert_same_drop, require

require("pybullet")

from hertz_head_drop.engines.pybullet.drop import PybulletEngine  # noqa: E402
from hertz_head_drop.engines.pybullet.export import export  # noqa: E402
from hertz_head_drop.engines.pybullet.head_urdf import urdf_text  # noqa: E402
from hertz_head_drop.engines.pybullet.quiet import import_pybullet  # noqa: E402
from hertz_head_drop.scenes import registry  # noqa: E402

HEIGHTS = [0.15, 0.3, 1.0]


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    """A real export (one height, a short fit: the numbers need not be good, only shared)."""
    out = tmp_path_factory.mktemp("pb_export")
    meta = export("9mo", 1e-4, [0.3], out, max_evaluations=4)
    return meta, out / "P14M_pybullet_head.urdf"


def _engine_for(meta) -> PybulletEngine:
    ep = meta["engine_parameters"]
    return PybulletEngine(contact_stiffness=ep["contactStiffness"], contact_damping=ep["contactDamping"],
                          lateral_friction=ep["lateralFriction"])


def test_exported_urdf_reproduces_the_simulated_drop(exported):
    """The written URDF, loaded in PyBullet, gives the engine's own drop at every height: arrays equal to
    round-off (measured bit-identical), peak, pulse, compression and force within 1e-9 relative."""
    meta, urdf = exported
    eng, from_file = _engine_for(meta), PybulletEngine(urdf_path=urdf)
    try:
        for h in HEIGHTS:
            sc = registry.drop("9mo", "aluminium", h)
            want, got = eng.simulate(sc), from_file.simulate(sc)
            assert_same_drop(got, want, f"{h} m")
            assert got.info["contactStiffness"] == want.info["contactStiffness"] == meta["engine_parameters"]["contactStiffness"]
    finally:
        eng.close()
        from_file.close()


def _body(p, cid, b) -> dict:
    d = p.getDynamicsInfo(b, -1, physicsClientId=cid)
    (shape,) = p.getCollisionShapeData(b, -1, physicsClientId=cid)
    return {"mass": d[0], "lateralFriction": d[1], "inertia": d[2], "restitution": d[5], "rolling": d[6],
            "spinning": d[7], "contactDamping": d[8], "contactStiffness": d[9], "shape": shape[2],
            "radius": shape[3][0], "shape_pos": shape[5]}


def test_engine_body_is_the_urdf_body(exported):
    """The engine's head after a drop and the exported URDF's head, loaded on their own, have the same
    mass, inertia, radius and contact; both equal the independent numbers (m, 2/5 m R^2, R, the record's
    K, C and friction)."""
    meta, urdf = exported
    sc = registry.drop("9mo", "aluminium", 0.3)
    eng = _engine_for(meta)
    try:
        eng.simulate(sc)
        p, cid = eng._p, eng.client_id
        got = _body(p, cid, p.getBodyUniqueId(1, physicsClientId=cid))
    finally:
        eng.close()
    p = import_pybullet()
    cid = p.connect(p.DIRECT)
    try:
        b = p.loadURDF(str(urdf), flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=cid)
        want = _body(p, cid, b)
    finally:
        p.disconnect(cid)
    assert got == want
    m, R, ep = sc.mass_kg, sc.head.radius_m, meta["engine_parameters"]
    assert got["mass"] == m and got["radius"] == R and got["shape"] == p.GEOM_SPHERE
    np.testing.assert_allclose(got["inertia"], [2 / 5 * m * R * R] * 3, rtol=1e-15)
    assert (got["contactStiffness"], got["contactDamping"], got["lateralFriction"]) == \
        (ep["contactStiffness"], ep["contactDamping"], ep["lateralFriction"])
    assert json.loads((urdf.parent / "P14M_pybullet.json").read_text())["mass_kg"] == m


class _Spy:
    """The engine's pybullet module, recording the URDF texts it loads and the bodies it creates."""

    def __init__(self, p):
        self._p, self.urdfs, self.multibodies = p, [], 0

    def __getattr__(self, name):
        return getattr(self._p, name)

    def loadURDF(self, path, *a, **kw):
        with open(path) as f:
            self.urdfs.append(f.read())
        return self._p.loadURDF(path, *a, **kw)

    def createMultiBody(self, *a, **kw):
        self.multibodies += 1
        return self._p.createMultiBody(*a, **kw)


@pytest.mark.parametrize("kw", [{"contact_stiffness": 3e5}, {"contact_stiffness": 2e5, "contact_damping": 4.0,
                                                              "lateral_friction": 0.7},
                                {"schedule": "hertz"}, {"contact_stiffness": 3e5, "restitution": 0.5}])
def test_engine_head_is_loaded_from_urdf_text(kw):
    """The engine's head is the export's template: it loads exactly ``urdf_text`` of the scene's mass and
    radius with the contact it starts with (created by hand before: one builder for the simulation, another
    for the export); the only multibody created by hand is the plane."""
    sc = registry.drop("9mo", "aluminium", 0.3)
    eng = PybulletEngine(**kw)
    try:
        eng.client_id
        spy = eng._p = _Spy(eng._p)
        tr = eng.simulate(sc)
    finally:
        eng.close()
    K0 = tr.info["contactStiffness"] if "schedule" not in kw else float(tr.info["contactStiffness_history"][0])
    want = urdf_text(sc.head.name, sc.mass_kg, sc.head.radius_m, K0, kw.get("contact_damping", 0.0),
                     kw.get("lateral_friction", 0.5))
    assert spy.urdfs == [want]
    assert spy.multibodies == 1


def test_a_head_name_that_is_not_a_word_still_simulates():
    """The template names the robot after the head; a custom head called ``a<b & c"`` would make the URDF
    invalid XML, so the engine writes it with ``_``s (no number depends on the name)."""
    import dataclasses
    import xml.etree.ElementTree as ET
    sc = registry.drop("9mo", "aluminium", 0.3)
    odd = dataclasses.replace(sc, head=dataclasses.replace(sc.head, name='a<b & c"'))
    eng = PybulletEngine(contact_stiffness=3e5)
    try:
        assert ET.fromstring(eng.head_urdf(odd, 3e5, 0.0)).get("name") == "a_b___c__head"
        np.testing.assert_array_equal(eng.simulate(odd).x_m, eng.simulate(sc).x_m)
    finally:
        eng.close()


def test_load_head_takes_one_source():
    from hertz_head_drop.engines.pybullet.head_urdf import load_head
    with pytest.raises(ValueError, match="exactly one of urdf="):
        load_head(None, 0, 0.08)
