"""Independent oracles for the PyBullet and OpenSim user-model and export code (issue 27, item 2).

* PyBullet ``pybullet_stiffness``: the mass rule K' = K (m'/m)^0.2 against the test's own closed
  form of the energy-equivalent linear spring of a Hertz contact, K = m v0^2 / d^2 with
  d = (5 m v0^2 / (4 k))^(2/5) (so K ~ (m v0^2)^0.2 k^0.8); ``apply_pybullet``'s URDF re-read.
* OpenSim ``isolate_opensim`` / ``apply_opensim`` on an ``.osim`` the test builds with the OpenSim
  API, re-read from the XML, and the export's derived fields re-derived from its primary ones:
  Simbody's HuntCrossley stiffness s = 2^1.5 E_c, E_c = 3 k / (4 sqrt(R)), alpha = 1.5 c, and the
  c per height from the test's own Hunt-Crossley ODE (:func:`hc_e`, :func:`own_alpha`).
* The damped PyBullet export (``export_damped``): alpha per speed and the constant alpha (the
  median height's) from the test's ODE and from Hunt-Crossley's closed form 1.5 (1 - e) / v0, the
  constant contact K, C from the JSON's own speed laws at the median impact speed.
"""
from __future__ import annotations

import json
import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from hertz_head_drop.scenes import EngineSettings, registry
from tests.helpers import require

G = 9.81
DT = 1e-4


# --- PyBullet user model ----------------------------------------------------------------------
def energy_equivalent_K(m, k, v0):
    """The linear spring storing the Hertz contact's energy at its compression: K d^2 = m v0^2."""
    d = (5 * m * v0 * v0 / (4 * k)) ** 0.4
    return m * v0 * v0 / d ** 2


PB_PARAMS = {"mass_kg": 2.1594, "timestep_s": 1e-4,
             "engine_parameters": {"contactStiffness": 81234.5, "contactDamping": 12.5, "lateralFriction": 0.7},
             "stiffness_law": {"c": 60123.0, "p": 0.41}}


@pytest.mark.parametrize("m_new", [0.534, 2.1594, 6.0])
def test_pybullet_stiffness_follows_the_hertz_mass_rule(m_new):
    from hertz_head_drop.engines.pybullet.user_model import pybullet_stiffness
    m0, K0 = PB_PARAMS["mass_kg"], PB_PARAMS["engine_parameters"]["contactStiffness"]
    # the rule's exponent: the energy-equivalent spring at two masses (any k, v0), a closed form of its own
    ratio = energy_equivalent_K(m_new, 9.49e5, 2.4) / energy_equivalent_K(m0, 9.49e5, 2.4)
    K, C, rule = pybullet_stiffness(PB_PARAMS, m_new)
    assert K == pytest.approx(K0 * ratio, rel=1e-12) and C == 12.5 and rule == "K (m'/m)^0.2"
    v0 = 3.1
    K, C, rule = pybullet_stiffness(PB_PARAMS, m_new, v0)
    assert K == pytest.approx(60123.0 * v0 ** 0.41 * ratio, rel=1e-12) and C == 12.5
    assert rule == "K = c v0^p (c=60123, p=0.41) x (m'/m)^0.2"
    no_law = {k: v for k, v in PB_PARAMS.items() if k != "stiffness_law"}
    assert pybullet_stiffness(no_law, m_new, v0)[0] == pytest.approx(K0 * ratio, rel=1e-12)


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
    f = (1.3 / 2.1594) ** 0.2
    K = 81234.5 * f
    link = next(l for l in ET.parse(out).getroot().iter("link") if l.get("name") == "head")
    (c,) = link.findall("contact")                 # the old block replaced, not kept beside it
    assert float(c.find("stiffness").get("value")) == pytest.approx(K, rel=1e-15) == rec["contactStiffness"]
    assert float(c.find("damping").get("value")) == 12.5 == rec["contactDamping"]
    assert float(c.find("lateral_friction").get("value")) == 0.7 == rec["lateralFriction"]
    assert f"contact stiffness {K:.6g} N/m (K (m'/m)^0.2, exported 81234.5 N/m for 2.1594 kg, m' = 1.3 kg)" \
        in out.read_text()
    for h, row in zip([0.15, 0.6], rec["changeDynamics_per_height"]):
        v0 = math.sqrt(2 * G * h)
        assert row["v0_mps"] == pytest.approx(v0, rel=1e-15)
        assert row["changeDynamics"] == {"linkIndex": 0, "contactStiffness": pytest.approx(60123.0 * v0 ** 0.41 * f,
                                                                                           rel=1e-12),
                                         "contactDamping": 12.5}
    # a relative mesh path made absolute, so the patched file loads from anywhere
    (mesh,) = ET.parse(out).getroot().iter("mesh")
    assert mesh.get("filename") == str((tmp_path / "meshes" / "t.obj").resolve())
    # PyBullet itself reads the patched link's contact as written
    again = isolate_pybullet(out, body="head")
    assert again.contact["contactStiffness"] == pytest.approx(K, rel=1e-6)
    assert again.contact["contactDamping"] == pytest.approx(12.5, rel=1e-6)
    assert (rec["link"], rec["file"], rec["rule"]) == ("head", str(out), "K (m'/m)^0.2")
    assert (rec["exported_contactStiffness"], rec["exported_mass_kg"], rec["exported_timestep_s"]) == (81234.5, 2.1594,
                                                                                                     1e-4)
    assert all(r["rule"] == "K = c v0^p (c=60123, p=0.41) x (m'/m)^0.2" for r in rec["changeDynamics_per_height"])
    # a JSON without lateralFriction: 0.5
    no_fr = json.loads(json.dumps(PB_PARAMS))
    del no_fr["engine_parameters"]["lateralFriction"]
    assert apply_pybullet(head, no_fr, tmp_path / "b.urdf", [0.3])["lateralFriction"] == 0.5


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


# --- OpenSim export ----------------------------------------------------------------------------
OS_HEIGHTS = [0.3, 2.0, 0.15]          # unsorted: the median height is not the middle entry


@pytest.fixture(scope="module")
def opensim_exports(tmp_path_factory):
    require("opensim")
    from hertz_head_drop.engines.opensim.export import export
    out = {}
    for label, kw in (("elastic", {}), ("per_speed", {"restitution": 0.75}),
                      ("constant", {"restitution": 0.75, "alpha_mode": "constant"})):
        d = tmp_path_factory.mktemp(f"os_{label}")
        rec = export("9mo", DT, OS_HEIGHTS, d, **kw)
        out[label] = (rec, json.loads(Path(rec["files"]["json"]).read_text()), Path(rec["files"]["osim"]).read_text())
    return out


def hc_e(m, k, v0, alpha, g=G) -> float:
    """Restitution of the test's own Hunt-Crossley ODE m x'' = m g - k x^1.5 (1 + alpha xdot) from
    touchdown at v0 to x = 0 again (DOP853, rtol 1e-11: within 1e-10 of the shared helper's
    ``hunt_crossley_ode``, 100 times faster)."""
    from scipy.integrate import solve_ivp

    def f(t, y):
        return [y[1], g - k * max(y[0], 0.0) ** 1.5 * (1 + alpha * y[1]) / m]

    def out(t, y):
        return y[0] if t > 0 else 1.0
    out.terminal, out.direction = True, -1
    s = solve_ivp(f, (0, 1), [0.0, v0], method="DOP853", events=out, rtol=1e-11, atol=1e-14)
    return -float(s.y_events[0][0][1]) / v0


def own_alpha(scene, e=0.75, v0=None) -> float:
    """alpha (s/m) whose rebound in :func:`hc_e` is ``e`` at ``v0`` (default the scene's): Brent."""
    from scipy import optimize
    m, k, v = scene.mass_kg, scene.stiffness_N_per_m1p5, v0 or scene.v0_mps
    return optimize.brentq(lambda a: hc_e(m, k, v, a, scene.gravity_mps2) - e, 0.0, 15 * (1 - e) / v, xtol=1e-13,
                           rtol=1e-11)


@pytest.mark.parametrize("label", ["elastic", "per_speed", "constant"])
def test_opensim_export_record_re_derived_from_its_primary_fields(opensim_exports, label):
    from hertz_head_drop.engines.base import GAP_M
    _, doc, text = opensim_exports[label]
    scenes = [registry.drop("9mo", "aluminium", h) for h in OS_HEIGHTS]
    m, R, k = doc["mass_kg"], doc["radius_m"], doc["contact_stiffness_N_per_m1.5"]
    assert (m, R, k) == (scenes[0].mass_kg, scenes[0].head.radius_m, scenes[0].stiffness_N_per_m1p5)
    ep = doc["engine_parameters"]
    assert ep["k_N_per_m1p5"] == k
    assert (ep["static_friction"], ep["dynamic_friction"], ep["viscous_friction"]) == (0.0, 0.0, 0.0)
    assert (doc["engine"], doc["subject"], doc["surface"], doc["mode"]) == ("opensim", scenes[0].head.name, "aluminium",
                                                                        "native_hertz")
    assert doc["heights_m"] == OS_HEIGHTS and doc["timestep_s"] == DT and doc["integrator"]["max_step_s"] == DT
    assert doc["reference"].startswith("Hertz with gravity" if label == "elastic" else "Hunt-Crossley with gravity")
    if label != "elastic":
        assert "restitution 0.75 by exact, engines.hertz.dissipative" in doc["reference"]
    assert doc["contact_modulus_Pa"] == pytest.approx(3 * k / (4 * math.sqrt(R)), rel=1e-15)
    assert ep["stiffness"] == pytest.approx(2 ** 1.5 * doc["contact_modulus_Pa"], rel=1e-15)
    # every error is the engine's metric against the reference's, in percent; the verdict is theirs
    rows = doc["achieved"]
    assert [r["height_m"] for r in rows] == OS_HEIGHTS
    for r in rows:
        for q in ("peak_accel_g", "pulse_width_ms", "max_compression_mm", "time_to_peak_ms"):
            assert r[q.rsplit("_", 1)[0] + "_err_pct"] == pytest.approx((r["opensim"][q] / r["hertz"][q] - 1) * 100,
                                                                        rel=1e-12, abs=1e-12)
    worst = max(abs(v) for r in rows for key, v in r.items() if key.endswith("_err_pct"))
    assert doc["worst_err_pct"] == round(worst, 5) and doc["meets_target"]["worst_err_pct"] == worst
    ok = worst <= 0.1 and all(abs(r.get("restitution_err", 0.0)) <= 0.02 for r in rows)
    assert doc["meets_target"]["met"] == ok and doc["meets_target"]["tol_pct"] == 0.1
    # the .osim file holds k as Simbody's stiffness and the file's c, and starts the first height's drop
    s_file, c_in_file = _force_params(text, "head_floor_contact")
    assert s_file == pytest.approx(ep["stiffness"], rel=1e-15) and c_in_file == ep["dissipation"]
    assert 4 / 3 * s_file / 2 ** 1.5 * math.sqrt(R) == pytest.approx(k, rel=1e-14)
    # and Simbody, on the written file, exerts the law with alpha = 1.5 c
    osim_path = Path(opensim_exports[label][0]["files"]["osim"])
    for x, xdot in ((0.003, 0.0), (0.003, 1.5)):
        got = _simbody_force_N(osim_path, x, xdot, coord="drop_y", y0=R, force="head_floor_contact")
        assert got == pytest.approx(k * x ** 1.5 * (1 + 1.5 * ep["dissipation"] * xdot), rel=1e-12)
    coord = re.search(r'<Coordinate name="drop_y">(.*?)</Coordinate>', text, re.S).group(1)
    assert float(re.search(r"<default_value>(.*?)</default_value>", coord).group(1)) == pytest.approx(R + GAP_M,
                                                                                                   rel=1e-15)
    v_start = float(re.search(r"<default_speed_value>(.*?)</default_speed_value>", coord).group(1))
    assert v_start ** 2 + 2 * G * GAP_M == pytest.approx(2 * G * OS_HEIGHTS[0], rel=1e-12) and v_start < 0
    assert float(re.search(r"<mass>(.*?)</mass>", text).group(1)) == m
    assert text.split("\n")[1].startswith(f"<!-- hertz-head-drop: {scenes[0].head.name} on aluminium, OpenSim "
                                          f"HuntCrossleyForce with the Hertz k = {k:.6g} N/m^1.5")
    assert float(re.search(r"<radius>(.*?)</radius>", text).group(1)) == R
    if label == "elastic":
        assert ep["dissipation"] == 0.0 and doc["restitution"] is None
        return
    rs = doc["restitution"]
    assert (rs["target"], rs["damping_formula"], rs["alpha_mode"]) == (0.75, "exact", label)
    own = [own_alpha(s) / 1.5 for s in scenes]             # c per height from the test's ODE (measured 1e-10)
    if label == "constant":
        v_mid = sorted(scenes, key=lambda s: s.v0_mps)[1]
        c_mid = own[scenes.index(v_mid)]
        assert rs["alpha_height_m"] == v_mid.drop_height_m == 0.3 and rs["alpha_v0_mps"] == v_mid.v0_mps
        assert rs["alpha_s_per_m"] == pytest.approx(1.5 * c_mid, rel=1e-9)
        own = [c_mid] * 3
    for row, want in zip(rs["c_per_height"], own):
        assert row["c"] == pytest.approx(want, rel=1e-9)
    # the file's one c is the median height's (0.3 m): the middle of the sorted c's
    assert rs["dissipation_c_in_file"] == ep["dissipation"] == sorted(r["c"] for r in rs["c_per_height"])[1]
    assert ep["dissipation"] == pytest.approx(own[OS_HEIGHTS.index(0.3)], rel=1e-9)
    assert rs["alpha_in_file_s_per_m"] == 1.5 * ep["dissipation"]
    for r in rows:
        assert r["restitution_err"] == r["rebound_velocity_ratio"] - r["reference_restitution"]
    assert doc["meets_target"]["worst_restitution_err"] == max(abs(r["restitution_err"]) for r in rows)
    assert doc["meets_target"]["restitution_tol"] == 0.02
    # the reference's e: the target at every height (per speed), or the law's e with the file's alpha (constant)
    refs = [r["reference_restitution"] for r in rows]
    if label == "per_speed":
        assert refs == pytest.approx([0.75] * 3, abs=1e-9)
    else:
        want = [hc_e(s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps, rs["alpha_s_per_m"]) for s in scenes]
        assert refs == pytest.approx(want, abs=1e-8)
        assert refs[2] > 0.8 > 0.75 > refs[1]               # e falls with the impact speed


def test_worst_at_takes_the_largest_magnitude_and_names_it():
    from hertz_head_drop.engines.opensim.export import worst_at
    rows = [{"height_m": 0.15, "peak_accel_err_pct": 0.02, "pulse_width_err_pct": -0.03, "restitution_err": -0.9},
            {"height_m": 2.0, "time_to_peak_err_pct": -0.05, "max_compression_err_pct": 0.04}]
    assert worst_at(rows) == (0.05, "time to peak", 2.0)
    rows[0]["pulse_width_err_pct"] = -0.07
    assert worst_at(rows) == (0.07, "pulse width", 0.15)


def test_dissipation_and_start_notes_say_the_numbers():
    require("opensim")
    from hertz_head_drop.engines.base import GAP_M
    from hertz_head_drop.engines.opensim.export import dissipation_note, start_note
    assert dissipation_note(0.0, None, "exact") == "Dissipation 0: elastic, restitution 1 at every impact speed."
    scenes = [registry.drop("9mo", "aluminium", h) for h in (0.15, 2.0)]
    rows = [{"rebound_velocity_ratio": 0.8123}, {"rebound_velocity_ratio": 0.6012}]
    c = 0.1277
    text = dissipation_note(c, 0.75, "hunt_crossley", 0.3, rows, scenes, alpha="constant alpha = 0.19 s/m")
    assert text == (f"Dissipation c = 0.1277 s/m (alpha = 1.5 c = {1.5 * c:.6g} s/m): the c for restitution 0.75 "
                    "(hunt_crossley) at the median tuned height (0.3 m). Hunt-Crossley with a constant c gives a "
                    "restitution that depends on the impact speed (alpha v0 sets it): this file gives e = 0.812 at "
                    f"0.15 m (v0 {scenes[0].v0_mps:.3g} m/s); 0.601 at 2 m (v0 {scenes[1].v0_mps:.3g} m/s). Graded "
                    "against the Hunt-Crossley reference with constant alpha = 0.19 s/m.")
    assert "0.19155" in text and "(v0 1.72 m/s)" in text and "(v0 6.26 m/s)" in text
    assert dissipation_note(c, 0.75, "exact", rows=rows) == dissipation_note(c, 0.75, "exact")   # rows need scenes
    bare = dissipation_note(c, 0.75, "exact")
    assert bare.endswith("(alpha v0 sets it).") and "median tuned height." in bare
    v_start = math.sqrt(scenes[0].v0_mps ** 2 - 2 * G * GAP_M)
    assert f"default speed -{v_start:.4g} m/s" in start_note(scenes) and "from 0.15 m" in start_note(scenes)
    assert f"{v_start:.4g}" == "1.71" and "R + 1 mm" in start_note(scenes)


def test_the_force_element_file_repeats_the_osim_force(opensim_exports):
    rec, doc, text = opensim_exports["per_speed"]
    xml = Path(rec["files"]["force_xml"]).read_text()
    assert xml.count("<HuntCrossleyForce name=") == 1
    assert _force_params(xml, "head_floor_contact") == _force_params(text, "head_floor_contact")
    assert f"k = {doc['contact_stiffness_N_per_m1.5']:.6g} N/m^1.5 for a {doc['radius_m']:g} m sphere" in xml


# --- PyBullet damped export --------------------------------------------------------------------
PB_HEIGHTS = (0.15, 0.6, 0.3)          # unsorted: the median speed is the last entry's


def _pb_scenes():
    return [registry.drop("neonate", "aluminium", h, settings=EngineSettings(timestep_s=DT)) for h in PB_HEIGHTS]


@pytest.mark.parametrize("formula", ["exact", "hunt_crossley"])
def test_damped_alpha_modes_against_the_tests_ode_and_the_closed_form(formula):
    require("pybullet")
    from hertz_head_drop.engines.pybullet.export_damped import _alpha
    scenes = _pb_scenes()
    assert _alpha(scenes, 0.75, formula, "per-speed") == {
        "alpha_mode": "per_speed",
        "alpha": "alpha re-derived per impact speed: e = 0.75 is the target by construction at every height"}
    got = _alpha(scenes, 0.75, formula, "constant")
    mid = scenes[2]                                        # 0.3 m: the median impact speed
    want = 1.5 * (1 - 0.75) / mid.v0_mps if formula == "hunt_crossley" else own_alpha(mid)
    assert got["alpha_s_per_m"] == pytest.approx(want, rel=1e-12 if formula == "hunt_crossley" else 1e-9)
    assert (got["alpha_mode"], got["alpha_height_m"], got["alpha_v0_mps"]) == ("constant", 0.3, mid.v0_mps)
    assert got["alpha"] == (f"constant alpha = {got['alpha_s_per_m']:.6g} s/m (e = 0.75 at 0.3 m): e depends on "
                            "impact speed, as Hunt-Crossley predicts")


@pytest.fixture(scope="module")
def damped_exports(tmp_path_factory):
    require("pybullet")
    from hertz_head_drop.engines.pybullet.export import export
    out = {}
    for mode in ("per_speed", "constant"):
        d = tmp_path_factory.mktemp(f"pbd_{mode}")
        rec = export("neonate", DT, PB_HEIGHTS, d, restitution=0.75, alpha_mode=mode)
        out[mode] = json.loads(Path(rec["files"]["json"]).read_text()), Path(rec["files"]["urdf"])
    return out


@pytest.mark.parametrize("mode", ["per_speed", "constant"])
def test_damped_pybullet_record_re_derived_from_its_primary_fields(damped_exports, mode):
    doc, urdf = damped_exports[mode]
    scenes = _pb_scenes()
    m, R = doc["mass_kg"], doc["radius_m"]
    assert (m, R, doc["contact_stiffness_N_per_m1.5"]) == (scenes[0].mass_kg, scenes[0].head.radius_m,
                                                            scenes[0].stiffness_N_per_m1p5)
    v = [math.sqrt(2 * G * h) for h in PB_HEIGHTS]
    assert doc["impact_speeds_mps"] == pytest.approx(v, rel=1e-15) and doc["heights_m"] == list(PB_HEIGHTS)
    assert doc["timestep_s"] == DT and doc["mode"] == "dissipative" and doc["surface"] == "aluminium"
    assert doc["physics_engine_parameters"]["fixedTimeStep"] == DT
    assert doc["physics_engine_parameters"]["gravity"] == [0.0, 0.0, -G]
    assert doc["engine_parameters"]["lateralFriction"] == 0.5 and doc["restitution"]["target"] == 0.75
    assert [f["v0_mps"] for f in doc["fits"]] == pytest.approx(v, rel=1e-15)
    # the speed laws: least squares in log-log through the per-height fits, and their stated deviation
    x = np.log(v)
    for law, key in ((doc["stiffness_law"], "contactStiffness"), (doc["damping_law"], "contactDamping")):
        y = np.log([f[key] for f in doc["fits"]])
        p = float(np.sum((x - x.mean()) * (y - y.mean())) / np.sum((x - x.mean()) ** 2))
        assert law["p"] == pytest.approx(p, rel=1e-9, abs=1e-12)
        assert math.log(law["c"]) == pytest.approx(y.mean() - p * x.mean(), rel=1e-9, abs=1e-12)
        dev = max(abs(law["c"] * vi ** law["p"] / f[key] - 1) for vi, f in zip(v, doc["fits"])) * 100
        assert law["max_law_deviation_pct"] == pytest.approx(dev, rel=1e-9)
    # the file's one contact: both laws at the median impact speed (the 0.3 m drop's)
    v_mid = sorted(v)[1]
    ep = doc["engine_parameters"]
    assert ep["contactStiffness"] == pytest.approx(doc["stiffness_law"]["c"] * v_mid ** doc["stiffness_law"]["p"],
                                                   rel=1e-12)
    assert ep["contactDamping"] == pytest.approx(doc["damping_law"]["c"] * v_mid ** doc["damping_law"]["p"], rel=1e-12)
    link = ET.parse(urdf).getroot().find("link")
    assert float(link.find("contact/stiffness").get("value")) == ep["contactStiffness"]
    assert float(link.find("contact/damping").get("value")) == ep["contactDamping"]
    assert float(link.find("inertial/mass").get("value")) == m
    assert float(link.find("inertial/inertia").get("ixx")) == pytest.approx(0.4 * m * R * R, rel=1e-15)
    # alpha per height: re-derived per speed from the test's ODE, or the constant (median height's) alpha
    rs = doc["restitution"]
    if mode == "per_speed":
        want_alpha = [own_alpha(s) for s in scenes]
        assert want_alpha[0] > want_alpha[2] > want_alpha[1]          # alpha falls with the impact speed
    else:
        want_alpha = [own_alpha(scenes[2])] * 3
        assert rs["alpha_s_per_m"] == pytest.approx(want_alpha[0], rel=1e-9) and rs["alpha_height_m"] == 0.3
    assert rs["damping_alpha_s_per_m"] == pytest.approx(want_alpha, rel=1e-9)
    refs = [hc_e(s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps, a) for s, a in zip(scenes, want_alpha)]
    assert rs["reference"] == pytest.approx(refs, abs=1e-8)
    if mode == "per_speed":
        assert refs == pytest.approx([0.75] * 3, abs=1e-9)
    rows = doc["achieved"]
    assert [r["height_m"] for r in rows] == list(PB_HEIGHTS)
    assert rs["reference"] == [r["reference_restitution"] for r in rows]
    assert rs["achieved"] == [r["rebound_velocity_ratio"] for r in rows]
    for r in rows:
        assert r["restitution_err"] == pytest.approx(r["rebound_velocity_ratio"] - r["reference_restitution"],
                                                     rel=1e-12, abs=1e-15)
    worst = max(abs(r[k]) for r in rows for k in ("peak_accel_err_pct", "pulse_width_err_pct",
                                                   "max_compression_err_pct"))
    worst_e = max(abs(r["restitution_err"]) for r in rows)
    assert doc["worst_err_pct"] == worst and doc["worst_restitution_err"] == worst_e
    met = worst <= 2.0 and worst_e <= 0.02
    assert doc["meets_target"] == {"met": met, "tol_pct": 2.0, "worst_err_pct": worst, "restitution_tol": 0.02,
                                   "worst_restitution_err": worst_e}
    assert doc["converged"] == met == rs["converged"]
