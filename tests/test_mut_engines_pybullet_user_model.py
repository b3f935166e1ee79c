"""Mutation-found gaps in engines/pybullet/user_model.py (issue 27 item 1): capsule, cylinder and box
heads (the suite's PyBullet heads are spheres). Oracle: the URDF's own numbers, scipy's Rotation for
the URDF rpy (extrinsic x-y-z), and the drop's contact starting at touchdown (the simulation starts
with the head's lowest point on the plane, so a wrongly sized shape shows as a late first force)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tests.helpers import pybullet_sphere_steps, require

require("pybullet")

from hertz_head_drop.engines.pybullet.user_model import apply_pybullet, isolate_pybullet, simulate_pybullet  # noqa: E402
from hertz_head_drop.engines.user_model import CheckError  # noqa: E402

RPY, XYZ = (0.3, 0.2, 0.1), (0.01, -0.02, 0.03)


def _urdf(tmp_path, geometry: str, rpy=RPY, xyz=XYZ):
    p = tmp_path / "head.urdf"
    p.write_text(f"""<?xml version="1.0"?><robot name="kid"><link name="head">
<contact><lateral_friction value="0.5"/><stiffness value="300000.0"/><damping value="10.0"/></contact>
<inertial><origin xyz="0 0 0"/><mass value="1.5"/><inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/></inertial>
<collision><origin xyz="{' '.join(map(str, xyz))}" rpy="{' '.join(map(str, rpy))}"/><geometry>{geometry}</geometry></collision>
</link></robot>""")
    return p


@pytest.mark.parametrize("geometry, kind, dims", [
    ('<capsule radius="0.05" length="0.12"/>', "capsule", {"radius_m": 0.05, "half_length_m": 0.06}),
    ('<box size="0.1 0.12 0.14"/>', "box", {"half_extents_m": (0.05, 0.06, 0.07)})])
def test_the_shape_its_size_pose_and_rotation(tmp_path, geometry, kind, dims):
    head = isolate_pybullet(_urdf(tmp_path, geometry), body="head")
    (s,) = head.shapes
    assert s.kind == kind
    for k, v in dims.items():
        assert getattr(s, k) == pytest.approx(v, rel=1e-6)
    np.testing.assert_allclose(s.pos_m, XYZ, atol=1e-9)
    np.testing.assert_allclose(s.rot, Rotation.from_euler("xyz", RPY).as_matrix(), atol=1e-6)


@pytest.mark.parametrize("geometry", ['<capsule radius="0.05" length="0.12"/>'])
def test_a_lying_head_meets_the_plane_at_once(tmp_path, geometry):
    """Axis horizontal (rpy 0 pi/2 0): the drop starts at touchdown, so the contact force is there in
    the first steps and the head is pushed back up well before it could fall a radius."""
    head = isolate_pybullet(_urdf(tmp_path, geometry, rpy=(0.0, np.pi / 2, 0.0), xyz=(0, 0, 0)), body="head")
    tr = simulate_pybullet(head, 0.1, 1e-4, 9.81, 0.02)
    first = int(np.argmax(tr.a_mps2 > 0))
    assert tr.a_mps2.max() > 0 and first <= 3
    assert tr.x_m.max() < 0.01            # a 4-5 cm radius: the compression stays well below it
    assert tr.info["pybullet_version"] and tr.info["start"] == "touchdown: lowest point on the plane, vz = -v0"


def test_a_urdf_cylinder_loads_as_a_mesh_and_is_refused(tmp_path):
    """PyBullet's URDF loader turns a <cylinder> into a convex mesh (without URDF_USE_IMPLICIT_CYLINDER),
    as it does in the user's own simulation, so the head is refused as a mesh, in one line naming
    the type and saying that a URDF cylinder is one."""
    with pytest.raises(CheckError) as ei:
        isolate_pybullet(_urdf(tmp_path, '<cylinder radius="0.04" length="0.1"/>'), body="head")
    msg = str(ei.value)
    assert "\n" not in msg and "PyBullet type 5 (mesh" in msg
    assert "also loads a URDF <cylinder> as a mesh" in msg and "sphere, box or capsule here" in msg
    assert "engine=mujoco" in msg


# the isolated drop against the tests' own PyBullet loop (contactSlop 0, restitution 0, the same start)
URDF = """<?xml version="1.0"?><robot name="kid"><link name="head">
<contact><lateral_friction value="0.5"/><stiffness value="300000.0"/><damping value="0.0"/></contact>
<inertial><origin xyz="0 0 0"/><mass value="1.5"/><inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/></inertial>
<collision><geometry><sphere radius="0.06"/></geometry></collision></link></robot>"""


def test_the_isolated_drop_is_the_tests_own_pybullet_loop(tmp_path):
    p = tmp_path / "h.urdf"
    p.write_text(URDF)
    head = isolate_pybullet(p, body="head")
    tr = simulate_pybullet(head, 0.3, 1e-4, 9.81, 0.05)
    t, x, a = pybullet_sphere_steps(1.5, 0.06, math.sqrt(2 * 9.81 * 0.3), 1e-4, K=300000.0)
    assert tr.x_m.max() == pytest.approx(x.max(), rel=1e-12)
    assert tr.a_mps2.max() == pytest.approx(a.max(), rel=1e-12)
    assert tr.info["rebounded"] and tr.x_m[-1] < 0          # the trajectory runs past the separation
    n = int(np.argmax(x < 0)) if (x[1:] < 0).any() else len(x)
    assert tr.x_m[:n] == pytest.approx(x[:n], abs=1e-12)
    # it stops STEPS_AFTER_REBOUND steps after the first step (past the first) above the plane moving up
    from hertz_head_drop.engines.base import STEPS_AFTER_REBOUND
    left = next(i for i in range(2, len(tr.x_m)) if tr.x_m[i] < 0 and tr.v_mps[i] < 0)
    assert len(tr.x_m) - 1 == left + STEPS_AFTER_REBOUND
    assert tr.t_s[-1] - tr.t_s[left] == pytest.approx(STEPS_AFTER_REBOUND * 1e-4, rel=1e-9)


def test_the_isolated_drop_runs_in_its_own_client_beside_the_users(tmp_path):
    """A user with a PyBullet client already open (client 0): the isolated drop builds and steps its
    head in its own client, and gives the same trajectory as without the user's client."""
    import pybullet as pb
    p = tmp_path / "h.urdf"
    p.write_text(URDF)
    head = isolate_pybullet(p, body="head")
    alone = simulate_pybullet(head, 0.3, 1e-4, 9.81, 0.02)
    theirs = pb.connect(pb.DIRECT)
    try:
        pb.createMultiBody(0, pb.createCollisionShape(pb.GEOM_PLANE, physicsClientId=theirs), physicsClientId=theirs)
        bodies = pb.getNumBodies(physicsClientId=theirs)
        beside = simulate_pybullet(head, 0.3, 1e-4, 9.81, 0.02)
        assert pb.getNumBodies(physicsClientId=theirs) == bodies       # nothing added to the user's world
    finally:
        pb.disconnect(theirs)
    np.testing.assert_array_equal(beside.x_m, alone.x_m)
    np.testing.assert_array_equal(beside.a_mps2, alone.a_mps2)


def test_a_patched_file_that_is_not_xml_is_named(tmp_path):
    p = tmp_path / "h.urdf"
    p.write_text(URDF)
    head = isolate_pybullet(p, body="head")
    p.write_text("<robot")                                 # the file changed after it was isolated
    with pytest.raises(CheckError) as e:
        apply_pybullet(head, {"engine_parameters": {"contactStiffness": 1.0e5, "contactDamping": 0.0},
                              "mass_kg": 1.5, "speed_law": None}, tmp_path / "out.urdf", [0.3])
    assert str(e.value).startswith("check_model: could not parse h.urdf as XML: ")
    import xml.etree.ElementTree as ET
    with pytest.raises(ET.ParseError) as pe:                 # the parser's own words follow, on one line
        ET.fromstring(b"<robot")
    assert str(e.value) == f"check_model: could not parse h.urdf as XML: {pe.value}"


# ---- survivors of the 2026-12-18 re-run (1/10 sample at today's code) -------------------------------
PARAMS = {"engine_parameters": {"contactStiffness": 1.0e5, "contactDamping": 0.0}, "mass_kg": 1.5}


def test_a_box_head_meets_the_plane_at_once(tmp_path):
    """A box head (axis-aligned, 10 x 12 x 14 cm): the drop starts with its lowest face on the plane, so
    the force is there in the first steps (a box rebuilt with no extent would fall 7 cm first)."""
    head = isolate_pybullet(_urdf(tmp_path, '<box size="0.1 0.12 0.14"/>', rpy=(0, 0, 0), xyz=(0, 0, 0)), body="head")
    tr = simulate_pybullet(head, 0.1, 1e-4, 9.81, 0.02)
    assert int(np.argmax(tr.a_mps2 > 0)) <= 3 and tr.x_m.max() < 0.01
    assert tr.info["z_touch_m"] == pytest.approx(0.07, rel=1e-9)


def test_the_record_of_an_isolated_drop(tmp_path):
    """The trajectory names its engine and scene (the given name, or head_height), its info has the
    documented keys, and the tilt series is one value per time."""
    p = tmp_path / "h.urdf"
    p.write_text(URDF)
    head = isolate_pybullet(p, body="head")
    tr = simulate_pybullet(head, 0.3, 1e-4, 9.81, 0.02)
    assert (tr.engine, tr.scene, tr.contact_gravity) == ("pybullet", "head_0.3m", True)
    assert simulate_pybullet(head, 0.3, 1e-4, 9.81, 0.02, scene_name="mine").scene == "mine"
    assert set(tr.info) == {"engine", "pybullet_version", "timestep_s", "v0_mps", "z_touch_m", "max_tilt_deg",
                            "tilt_deg", "rebounded", "head_contact", "start", "force"}
    assert tr.info["engine"] == "pybullet" and tr.info["v0_mps"] == pytest.approx(math.sqrt(2 * 9.81 * 0.3), rel=1e-12)
    assert tr.info["force"] == "m (dvz/dt + g) from the base velocity per step"
    assert len(tr.info["tilt_deg"]) == len(tr.t_s) == len(tr.x_m)


def test_a_sphere_dropped_on_a_turned_site_does_not_tilt(tmp_path):
    """A sphere head turned so that a forehead-left-crown direction points down (about an axis in the
    horizontal plane, the quaternion's x and y unequal and both far from 0): a vertical impact through
    its centre of mass turns nothing, so the tilt from the start orientation stays ~0."""
    from hertz_head_drop.engines.user_model import turn_to_site
    p = tmp_path / "h.urdf"
    p.write_text(URDF)
    head = turn_to_site(isolate_pybullet(p, body="head"), "1,0.7,0.4")
    from hertz_head_drop.engines.head_geometry import mat_to_quat
    w, x, y, z = mat_to_quat(head.drop_rot)
    assert min(abs(x), abs(y)) > 0.3 and abs(abs(x) - abs(y)) > 0.1
    tr = simulate_pybullet(head, 0.3, 1e-4, 9.81, 0.02)
    assert tr.info["max_tilt_deg"] < 1e-3 and tr.x_m.max() > 0


def test_a_non_finite_state_is_refused_even_on_the_last_step(tmp_path, monkeypatch):
    """PyBullet returning a NaN velocity (an exploding contact) on the drop's last step: one
    EngineError naming the drop, not a trajectory holding NaN."""
    import pybullet as pb
    from hertz_head_drop.engines.base import EngineError
    p = tmp_path / "h.urdf"
    p.write_text(URDF)
    head = isolate_pybullet(p, body="head")
    n_max = 50
    real, calls = pb.getBaseVelocity, []

    def velocity(*a, **kw):
        calls.append(1)
        lin, ang = real(*a, **kw)
        return ((lin[0], lin[1], math.nan), ang) if len(calls) == n_max else (lin, ang)
    monkeypatch.setattr(pb, "getBaseVelocity", velocity)
    with pytest.raises(EngineError, match=r"^pybullet: non-finite state dropping 'head' from 0\.3 m$"):
        simulate_pybullet(head, 0.3, 1e-4, 9.81, n_max * 1e-4)


TWO_LINKS = """<?xml version="1.0"?><robot name="kid">
<material name="head"><color rgba="1 0 0 1"/></material>
<link name="torso"><inertial><mass value="3.0"/><inertia ixx="0.02" ixy="0" ixz="0" iyy="0.02" iyz="0" izz="0.02"/></inertial>
<collision><geometry><mesh filename="meshes/torso.obj"/></geometry></collision></link>
<joint name="head" type="fixed"><parent link="torso"/><child link="head"/><origin xyz="0 0 0.3"/></joint>
<link name="head"><inertial><mass value="1.5"/><inertia ixx="0.004" ixy="0" ixz="0" iyy="0.004" iyz="0" izz="0.004"/></inertial>
<collision><geometry><sphere radius="0.06"/></geometry></collision></link></robot>"""
OBJ = "v 0 0 0\nv 0.1 0 0\nv 0 0.1 0\nv 0 0 0.1\nf 1 3 2\nf 1 2 4\nf 1 4 3\nf 2 3 4\n"


def _canonical(el):
    return (el.tag, tuple(sorted(el.attrib.items())), (el.text or "").strip(), [_canonical(c) for c in el])


def test_the_patched_urdf_is_the_users_with_the_contact_and_absolute_mesh_paths(tmp_path):
    """The head link 'head' comes after a material and a joint of the same name and below a torso with
    a relative mesh: the patch puts the contact block in that link only, makes the mesh path
    absolute (the file is written elsewhere), and changes nothing else; the record's linkIndex is
    the link's PyBullet index."""
    import xml.etree.ElementTree as ET
    src = tmp_path / "model"
    (src / "meshes").mkdir(parents=True)
    (src / "meshes" / "torso.obj").write_text(OBJ)
    (src / "kid.urdf").write_text(TWO_LINKS)
    head = isolate_pybullet(src / "kid.urdf", body="head")
    out = tmp_path / "report" / "kid_patched.urdf"
    out.parent.mkdir()
    rec = apply_pybullet(head, PARAMS, out, [0.3])
    assert [r["changeDynamics"]["linkIndex"] for r in rec["changeDynamics_per_height"]] == [0]
    patched, orig = ET.parse(out).getroot(), ET.fromstring(TWO_LINKS)
    links = {l.get("name"): l for l in patched.iter("link")}
    (c,) = links["head"].findall("contact")
    assert {e.tag: float(e.get("value")) for e in c} == pytest.approx(
        {"lateral_friction": 0.5, "stiffness": 1.0e5, "damping": 0.0}, rel=1e-12)
    assert not links["torso"].findall("contact") and not patched.find("joint").findall("contact")
    (mesh,) = patched.iter("mesh")
    assert mesh.get("filename") == str((src / "meshes" / "torso.obj").resolve())
    links["head"].remove(c)
    mesh.set("filename", "meshes/torso.obj")
    assert _canonical(patched) == _canonical(orig)
    import pybullet as pb
    cid = pb.connect(pb.DIRECT)
    try:                                          # and it loads, from the report directory
        assert pb.loadURDF(str(out), physicsClientId=cid) >= 0
    finally:
        pb.disconnect(cid)


def test_a_head_that_is_the_base_link_is_patched_at_link_index_minus_one(tmp_path):
    p = tmp_path / "h.urdf"
    p.write_text(URDF)
    rec = apply_pybullet(isolate_pybullet(p, body="head"), PARAMS, tmp_path / "out.urdf", [0.15, 2.0])
    assert [r["changeDynamics"]["linkIndex"] for r in rec["changeDynamics_per_height"]] == [-1, -1]
    assert set(rec) == {"file", "link", "contactStiffness", "contactDamping", "lateralFriction", "rule",
                        "exported_contactStiffness", "exported_mass_kg", "exported_timestep_s",
                        "changeDynamics_per_height"}
    assert (rec["link"], rec["lateralFriction"], rec["file"]) == ("head", 0.5, str(tmp_path / "out.urdf"))
    assert (rec["exported_contactStiffness"], rec["exported_mass_kg"], rec["exported_timestep_s"]) == (1.0e5, 1.5, None)


# ---- survivors of an unseen 1/10 sample (offset 5) of 2026-12-18 ----------------------------------
@pytest.mark.parametrize("geometry, rpy, xyz, z_low", [
    ('<capsule radius="0.05" length="0.12"/>', (0, 0, 0), (0, 0, 0), 0.11),     # upright: half length + radius
    ('<sphere radius="0.06"/>', (0, 0, 0), (0.01, -0.02, 0.03), 0.03)])          # a frame offset 3 cm up
def test_the_rebuilt_shape_keeps_its_length_and_frame(tmp_path, geometry, rpy, xyz, z_low):
    """The lowest point below the link origin is the URDF's (capsule: half length + radius; sphere:
    radius - frame z), and the rebuilt head just touches the plane there: the force is there in the
    first steps and grows from ~0 (a shape rebuilt shorter starts in the air, one whose frame
    offset is lost starts 3 cm into the plane, with a first force far above the impact's peak)."""
    head = isolate_pybullet(_urdf(tmp_path, geometry, rpy=rpy, xyz=xyz), body="head")
    tr = simulate_pybullet(head, 0.1, 1e-4, 9.81, 0.02)
    assert tr.info["z_touch_m"] == pytest.approx(z_low, rel=1e-9)
    assert int(np.argmax(tr.a_mps2 > 0)) <= 3 and tr.x_m.max() < 0.01
    assert tr.a_mps2[1] < 0.1 * tr.a_mps2.max()


def test_the_trajectory_starts_at_touchdown_and_its_force_is_m_a(tmp_path):
    p = tmp_path / "h.urdf"
    p.write_text(URDF)
    tr = simulate_pybullet(isolate_pybullet(p, body="head"), 0.3, 1e-4, 9.81, 0.02)
    assert tr.t_s[0] == 0.0 and tr.x_m[0] == 0.0 and np.allclose(np.diff(tr.t_s), 1e-4, rtol=1e-9, atol=0)
    np.testing.assert_allclose(tr.force_N, 1.5 * tr.a_mps2, rtol=1e-15, atol=0)
    assert tr.mass_kg == 1.5


def test_the_heads_own_inertia_turns_it(tmp_path):
    """An off-centre capsule tilts on impact; with its inertia doubled (same mass and shape) it turns
    clearly less (not half: the tilt changes the contact it turns on): the rebuilt head carries the
    URDF's inertia, not a floor or a default."""
    tilts = []
    for inertia in (0.004, 0.008):
        p = _urdf(tmp_path, '<capsule radius="0.05" length="0.12"/>')
        p.write_text(p.read_text().replace('ixx="0.004"', f'ixx="{inertia}"').replace('iyy="0.004"', f'iyy="{inertia}"')
                     .replace('izz="0.004"', f'izz="{inertia}"'))
        tr = simulate_pybullet(isolate_pybullet(p, body="head"), 0.3, 1e-4, 9.81, 0.01)
        tilts.append(tr.info["max_tilt_deg"])
    assert tilts[0] > 0.2 and 0.3 < tilts[1] / tilts[0] < 0.9, tilts


def test_a_plane_shaped_head_is_refused_as_unsupported(tmp_path):
    with pytest.raises(CheckError) as ei:
        isolate_pybullet(_urdf(tmp_path, '<plane normal="0 0 1"/>'), body="head")
    msg = str(ei.value)
    assert "\n" not in msg and "PyBullet type 6 (unsupported)" in msg and "sphere, box or capsule" in msg


@pytest.mark.parametrize("h", [0.15, 2.0])
def test_the_contact_acceleration_is_never_negative(tmp_path, h):
    """The plane only pushes: the trajectory's a is max(dvz/dt + g, 0) while the base is below its
    touchdown height. A turned box settling on a face after its impact gives dvz/dt + g a hair below 0
    at many steps (-1e-13 to -3e-12 m/s^2 with PyBullet 3.2.7), reported as 0."""
    head = isolate_pybullet(_urdf(tmp_path, '<box size="0.1 0.12 0.14"/>'), body="head")
    tr = simulate_pybullet(head, h, 1e-4, 9.81, 0.05)
    raw = np.concatenate([[0.0], np.diff(-tr.v_mps) / 1e-4 + 9.81])
    inside = tr.x_m > 0
    np.testing.assert_allclose(tr.a_mps2[inside], np.maximum(raw[inside], 0.0), rtol=1e-12, atol=0)
    assert tr.a_mps2.min() == 0.0
