"""Independent oracles for the PyBullet and OpenSim user-model patches (issue 27, item 2).

* PyBullet ``pybullet_stiffness``: the mass rule K' = K (m'/m)^0.2 against the test's own closed
  form of the energy-equivalent linear spring of a Hertz contact, K = m v0^2 / d^2 with
  d = (5 m v0^2 / (4 k))^(2/5) (so K ~ (m v0^2)^0.2 k^0.8); ``apply_pybullet``'s URDF re-read, and
  read back by PyBullet.
* OpenSim ``isolate_opensim`` / ``apply_opensim`` on an ``.osim`` the test builds with the OpenSim
  API, re-read from the XML and re-derived (Simbody's HuntCrossley stiffness s = 2^1.5 E_c,
  E_c = 3 k / (4 sqrt(R))), and Simbody's own force on the written model at a set penetration
  and rate: F = k x^1.5 (1 + 1.5 c xdot).
"""
from __future__ import annotations

import json
import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from tests.helpers import require

G = 9.81


# --- PyBullet user model ----------------------------------------------------------------------
def energy_equivalent_K(m, k, v0):
    """The linear spring storing the Hertz contact's energy at its compression: K d^2 = m v0^2."""
    d = (5 * m * v0 * v0 / (4 * k)) ** 0.4
    return m * v0 * v0 / d ** 2


PB_PARAMS = {"mass_kg": 2.1594, "timestep_s": 1e-4,
             "engine_parameters": {"contactStiffness": 81234.5, "contactDamping": 12.5, "lateralFriction": 0.7},
             "stiffness_law": {"c": 60123.0, "p": 0.41}}
DAMPED = dict(PB_PARAMS, damping_law={"c": 7.5, "p": 0.62})      # a damped export also has C = cC v0^pC
K_RULE = "K = c v0^p (c=60123, p=0.41) x (m'/m)^0.2"


def _ratios(m_new, m0=2.1594):
    """(K'/K, C'/C) for a head of m_new: the energy-equivalent spring at the two masses (any k, v0),
    and the damper keeping the damping ratio C / (2 sqrt(K m)) with it: C'/C = sqrt(K'/K m'/m)."""
    rK = energy_equivalent_K(m_new, 9.49e5, 2.4) / energy_equivalent_K(m0, 9.49e5, 2.4)
    return rK, math.sqrt(rK * m_new / m0)


@pytest.mark.parametrize("m_new", [0.534, 2.1594, 6.0])
def test_pybullet_stiffness_follows_the_hertz_mass_rule(m_new):
    from hertz_head_drop.engines.pybullet.user_model import pybullet_stiffness
    K0 = PB_PARAMS["engine_parameters"]["contactStiffness"]
    rK, rC = _ratios(m_new)
    K, C, rule = pybullet_stiffness(PB_PARAMS, m_new)
    assert K == pytest.approx(K0 * rK, rel=1e-12) and C == pytest.approx(12.5 * rC, rel=1e-12)
    assert rule == "K (m'/m)^0.2, C (m'/m)^0.6"
    v0 = 3.1
    K, C, rule = pybullet_stiffness(PB_PARAMS, m_new, v0)
    assert K == pytest.approx(60123.0 * v0 ** 0.41 * rK, rel=1e-12) and C == pytest.approx(12.5 * rC, rel=1e-12)
    assert rule == K_RULE + ", C (m'/m)^0.6"
    no_law = {k: v for k, v in PB_PARAMS.items() if k != "stiffness_law"}
    assert pybullet_stiffness(no_law, m_new, v0)[0] == pytest.approx(K0 * rK, rel=1e-12)
    # damped: the damping law at that speed, rescaled as the constant C is
    K, C, rule = pybullet_stiffness(DAMPED, m_new, v0)
    assert K == pytest.approx(60123.0 * v0 ** 0.41 * rK, rel=1e-12) and C == pytest.approx(7.5 * v0 ** 0.62 * rC,
                                                                                           rel=1e-12)
    assert rule == K_RULE + ", C = cC v0^pC (cC=7.5, pC=0.62) x (m'/m)^0.6"
    assert pybullet_stiffness(DAMPED, m_new)[1] == pytest.approx(12.5 * rC, rel=1e-12)   # no speed: the file's C


def test_apply_pybullet_writes_the_rule_into_the_urdf(tmp_path):
    require("pybullet")
    from hertz_head_drop.engines.pybullet.user_model import apply_pybullet, isolate_pybullet
    src = tmp_path / "kid.urdf"
    src.write_text('<robot name="kid"><link name="torso"><inertial><mass value="4"/><inertia ixx="0.01" iyy="0.01" '
                   'izz="0.01" ixy="0" ixz="0" iyz="0"/></inertial><collision><geometry><box size="0.1 0.1 0.2"/>'
                   '</geometry></collision></link><link name="head"><contact><stiffness value="5"/><damping value="1"/>'
                   '</contact><inertial><mass value="1.3"/><inertia ixx="0.003" iyy="0.003" izz="0.003" ixy="0" '
                   'ixz="0" iyz="0"/></inertial><collision><geometry><sphere radius="0.07"/></geometry></collision>'
                   '</link><joint name="neck" type="revolute"><parent link="torso"/><child link="head"/>'
                   '<origin xyz="0 0 0.2"/><axis xyz="0 1 0"/><limit lower="-1" upper="1" effort="1" velocity="1"/>'
                   '</joint></robot>')
    (tmp_path / "meshes").mkdir()
    (tmp_path / "meshes" / "t.obj").write_text("v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 2 3\nf 1 2 4\nf 1 3 4\n"
                                               "f 2 3 4\n")
    src.write_text(src.read_text().replace('<link name="torso">', '<link name="torso"><visual><geometry><mesh '
                                           'filename="meshes/t.obj"/></geometry></visual>'))
    head = isolate_pybullet(src, body="head")
    assert head.mass_kg == 1.3 and head.contact["contactStiffness"] == 5.0
    out = tmp_path / "kid_patched.urdf"
    rec = apply_pybullet(head, PB_PARAMS, out, [0.15, 0.6])
    f, fC = _ratios(1.3)
    K, C = 81234.5 * f, 12.5 * fC
    link = next(l for l in ET.parse(out).getroot().iter("link") if l.get("name") == "head")
    (c,) = link.findall("contact")                 # the old block replaced, not kept beside it
    assert float(c.find("stiffness").get("value")) == pytest.approx(K, rel=1e-15) == rec["contactStiffness"]
    assert float(c.find("damping").get("value")) == pytest.approx(C, rel=1e-15) == rec["contactDamping"]
    assert float(c.find("lateral_friction").get("value")) == 0.7 == rec["lateralFriction"]
    assert (f"contact stiffness {K:.6g} N/m (K (m'/m)^0.2, C (m'/m)^0.6, exported 81234.5 N/m for 2.1594 kg, "
            f"m' = 1.3 kg), damping {C:g}") in out.read_text()
    for h, row in zip([0.15, 0.6], rec["changeDynamics_per_height"]):
        v0 = math.sqrt(2 * G * h)
        assert row["v0_mps"] == pytest.approx(v0, rel=1e-15)
        assert row["changeDynamics"] == {"linkIndex": 0, "contactStiffness": pytest.approx(60123.0 * v0 ** 0.41 * f,
                                                                                           rel=1e-12),
                                         "contactDamping": pytest.approx(C, rel=1e-12)}
    # a relative mesh path made absolute, so the patched file loads from anywhere
    (mesh,) = ET.parse(out).getroot().iter("mesh")
    assert mesh.get("filename") == str((tmp_path / "meshes" / "t.obj").resolve())
    # PyBullet itself reads the patched link's contact as written
    again = isolate_pybullet(out, body="head")
    assert again.contact["contactStiffness"] == pytest.approx(K, rel=1e-6)
    assert again.contact["contactDamping"] == pytest.approx(C, rel=1e-6)
    assert (rec["link"], rec["file"], rec["rule"]) == ("head", str(out), "K (m'/m)^0.2, C (m'/m)^0.6")
    assert (rec["exported_contactStiffness"], rec["exported_mass_kg"], rec["exported_timestep_s"]) == (81234.5, 2.1594,
                                                                                                     1e-4)
    assert all(r["rule"] == K_RULE + ", C (m'/m)^0.6" for r in rec["changeDynamics_per_height"])
    # a JSON without lateralFriction: 0.5
    no_fr = json.loads(json.dumps(PB_PARAMS))
    del no_fr["engine_parameters"]["lateralFriction"]
    assert apply_pybullet(head, no_fr, tmp_path / "b.urdf", [0.3])["lateralFriction"] == 0.5


@pytest.fixture(scope="module")
def damped_9mo_export(tmp_path_factory):
    """A damped (e = 0.75, alpha per impact speed) 9-month PyBullet export at 0.15, 0.3 and 2 m."""
    require("pybullet")
    from hertz_head_drop.engines.pybullet.export import export
    rec = export("9mo", 1e-4, (0.15, 0.3, 2.0), tmp_path_factory.mktemp("pb_damped"), restitution=0.75)
    return json.loads(Path(rec["files"]["json"]).read_text())


def _sphere_urdf(path: Path, mass: float) -> Path:
    path.write_text(f'<robot name="r"><link name="head"><inertial><mass value="{mass!r}"/><inertia ixx="0.005" '
                    'iyy="0.005" izz="0.005" ixy="0" ixz="0" iyz="0"/></inertial><collision><geometry><sphere '
                    'radius="0.07794"/></geometry></collision></link></robot>')
    return path


def _rebound(head, h, contact=None) -> float:
    from hertz_head_drop.engines import backend
    from hertz_head_drop.engines.metrics import metrics
    return metrics(backend("pybullet").simulate_head(head, h, 1e-4, G, 0.05, contact_override=contact))[
        "rebound_velocity_ratio"]


@pytest.mark.parametrize("mass", [1.0, 4.5])
def test_a_damped_export_applied_to_another_mass_keeps_its_restitution(tmp_path, damped_9mo_export, mass):
    """The patched head of another mass, dropped by the engine, rebounds at the export's e: the
    damping ratio is kept (C (m'/m)^0.6). Before: C was kept as exported, e 0.649 at 1 kg and 0.825
    at 4.5 kg (the export's own 2.16 kg head: 0.751). Tolerance: the export's restitution tolerance,
    0.02 (measured within 0.007 at 0.3 m, within 0.002 per height with the speed laws)."""
    from hertz_head_drop.engines.pybullet.user_model import apply_pybullet, isolate_pybullet
    params = damped_9mo_export
    head = isolate_pybullet(_sphere_urdf(tmp_path / "h.urdf", mass), body="head")
    rec = apply_pybullet(head, params, tmp_path / "patched.urdf", [0.15, 0.3, 2.0])
    patched = isolate_pybullet(tmp_path / "patched.urdf", body="head")
    assert patched.mass_kg == mass
    assert _rebound(patched, 0.3) == pytest.approx(0.75, abs=0.02)
    # the per-height calls (both speed laws at each impact speed): e = 0.75 at every height, as the
    # per-speed reference (with the median height's constant C instead: 0.782 at 2 m for 2.16 kg)
    for row in rec["changeDynamics_per_height"]:
        cd = row["changeDynamics"]
        contact = {"contactStiffness": cd["contactStiffness"], "contactDamping": cd["contactDamping"]}
        assert _rebound(head, row["height_m"], contact) == pytest.approx(0.75, abs=0.02), row["height_m"]


# --- OpenSim user model ------------------------------------------------------------------------
SKULL_R, SKULL_AT, NOSE_R = 0.075, (0.01, -0.02, 0.03), 0.02
S0, C0 = 3.0e6, 0.4


def _osim(tmp_path) -> Path:
    """A free head (2.2 kg, principal moments given) with two contact spheres; force 'hc' lists the
    skull and the floor, force 'other' the nose and the floor."""
    osim = require("opensim")
    model = osim.Model()
    model.setName("kid")
    body = osim.Body("head", 2.2, osim.Vec3(0.005, 0, 0), osim.Inertia(0.011, 0.012, 0.013))
    model.addBody(body)
    model.addJoint(osim.FreeJoint("free", model.getGround(), body))
    model.addContactGeometry(osim.ContactSphere(SKULL_R, osim.Vec3(*SKULL_AT), body, "skull"))
    model.addContactGeometry(osim.ContactSphere(NOSE_R, osim.Vec3(0.08, 0, 0), body, "nose"))
    model.addContactGeometry(osim.ContactHalfSpace(osim.Vec3(0), osim.Vec3(0, 0, -math.pi / 2), model.getGround(),
                                                   "floor"))
    for name, geom, s, c in (("hc", "skull", S0, C0), ("other", "nose", 7.0e6, 0.9)):
        hc = osim.HuntCrossleyForce()
        hc.setName(name)
        hc.addGeometry(geom)
        hc.addGeometry("floor")
        hc.setStiffness(s)
        hc.setDissipation(c)
        model.addForce(hc)
    model.finalizeConnections()
    path = tmp_path / "kid.osim"
    model.printToXML(str(path))
    return path


def _simbody_force_N(path: Path, x: float, xdot: float, coord="free_coord_4", y0=SKULL_R - SKULL_AT[1],
                     force="hc") -> float:
    """The vertical force of ``force`` on the body 'head' in the .osim at ``path``, the coordinate
    ``coord`` (a y translation, ground +y up) at ``y0 - x`` (the sphere ``x`` into the floor) and
    moving down at ``xdot``: Simbody's own record values."""
    osim = require("opensim")
    model = osim.Model(str(path))
    state = model.initSystem()
    ty = model.getCoordinateSet().get(coord)
    ty.setValue(state, y0 - x)
    ty.setSpeedValue(state, -xdot)
    model.realizeDynamics(state)
    hc = model.getForceSet().get(force)
    labels, values = hc.getRecordLabels(), hc.getRecordValues(state)
    return next(values.get(i) for i in range(labels.size()) if labels.get(i) == f"{force}.head.force.Y")


def _force_params(text: str, name: str) -> tuple[float, float]:
    """(stiffness, dissipation) of the force ``name`` read from the .osim text."""
    body = re.search(r'<HuntCrossleyForce name="%s">(.*?)</HuntCrossleyForce>' % name, text, re.S).group(1)
    return (float(re.search(r"<stiffness>(.*?)</stiffness>", body).group(1)),
            float(re.search(r"<dissipation>(.*?)</dissipation>", body).group(1)))


def test_isolate_opensim_reads_the_mass_sphere_offset_and_force(tmp_path):
    require("opensim")
    from hertz_head_drop.engines.opensim.user_model import isolate_opensim
    path = _osim(tmp_path)
    head = isolate_opensim(path, body="head")
    (s,) = head.shapes
    assert head.mass_kg == 2.2 and head.mass_source == "body mass in the model"
    assert s.kind == "sphere" and s.radius_m == SKULL_R and s.name == "skull"
    np.testing.assert_array_equal(s.pos_m, SKULL_AT)
    assert head.inertia_diag.tolist() == [0.011, 0.012, 0.013]
    assert head.contact == {"force": "hc", "stiffness": S0, "dissipation": C0,
                            "contact_modulus_Pa": pytest.approx(S0 / 2 ** 1.5, rel=1e-15)}
    assert any("2 contact spheres; only 'skull' is checked" in n for n in head.notes)
    assert head.notes[0].startswith("OpenSim: the head is dropped on a vertical slider through its contact sphere's "
                                    "centre with the body's mass")
    nose = isolate_opensim(path, body="head", geom="nose", mass_kg=1.9)
    assert nose.mass_kg == 1.9 and nose.mass_source == "--mass" and nose.shapes[0].radius_m == NOSE_R
    assert nose.contact["force"] == "other" and nose.contact["stiffness"] == 7.0e6
    assert not any("contact spheres" in n for n in nose.notes)
    from hertz_head_drop.engines.user_model import CheckError
    with pytest.raises(CheckError, match="no contact geometry 'chin' on body 'head'"):
        isolate_opensim(path, body="head", geom="chin")
    with pytest.raises(CheckError, match=r"mass_kg=0 must be a finite number > 0 \(kg\)"):
        isolate_opensim(path, body="head", mass_kg=0)
    unlisted = tmp_path / "unlisted.osim"        # the skull listed by no force (a name holding it is another's)
    unlisted.write_text(path.read_text().replace("nose", "bigskull").replace("<geometry>skull floor</geometry>",
                                                                             "<geometry>bigskull floor</geometry>"))
    with pytest.raises(CheckError, match="no HuntCrossleyForce lists 'skull' in unlisted.osim"):
        isolate_opensim(unlisted, body="head")


def test_apply_opensim_writes_simbodys_stiffness_rule(tmp_path):
    require("opensim")
    from hertz_head_drop.engines.opensim.user_model import apply_opensim, isolate_opensim
    head = isolate_opensim(_osim(tmp_path), body="head")
    k, c = 9.49e5, 0.1234
    out = tmp_path / "patched.osim"
    rec = apply_opensim(head, {"engine_parameters": {"k_N_per_m1p5": k, "dissipation": c}}, out)
    text = out.read_text()
    s, diss = _force_params(text, "hc")
    assert s == pytest.approx(2 ** 1.5 * 3 * k / (4 * math.sqrt(SKULL_R)), rel=1e-15) and diss == c
    # Simbody's law on the written file: E_c = s / 2^1.5 on both surfaces, F = 4/3 E_c sqrt(R) x^1.5
    assert 4 / 3 * s / 2 ** 1.5 * math.sqrt(SKULL_R) == pytest.approx(k, rel=1e-15)
    assert _force_params(text, "other") == (7.0e6, 0.9)          # a force not listing the head sphere: untouched
    assert rec["forces"] == ["hc"] and rec["stiffness"] == s and rec["dissipation"] == c
    assert rec["sphere_radius_m"] == SKULL_R and rec["contact_stiffness_N_per_m1.5"] == k
    # Simbody's own force on the written model, the skull 4 mm into the floor at 0.5 m/s: the law
    for x, xdot in ((0.004, 0.0), (0.004, 0.5), (0.0015, 1.2)):
        assert _simbody_force_N(out, x, xdot) == pytest.approx(k * x ** 1.5 * (1 + 1.5 * c * xdot), rel=1e-12)
    # OpenSim reads it back so; an elastic export (no dissipation key) writes 0
    again = isolate_opensim(out, body="head")
    assert again.contact["stiffness"] == pytest.approx(s, rel=1e-15) and again.contact["dissipation"] == c
    apply_opensim(head, {"engine_parameters": {"k_N_per_m1p5": k}}, tmp_path / "elastic.osim")
    assert _force_params((tmp_path / "elastic.osim").read_text(), "hc")[1] == 0.0
