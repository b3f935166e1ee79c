"""Independent oracles for the isolated head's mass and inertia (``engines.mujoco.isolate``,
issue 27 item 2): textbook solid shapes (sphere 2/5 m r^2, box m (b^2 + c^2) / 3 for half-sizes,
ellipsoid m (b^2 + c^2) / 5, cylinder, capsule with hemispherical caps), the parallel-axis
theorem for several geoms, and MuJoCo's own inertia of the same geom compiled alone from the
test's MJCF (inertia from geoms); the drop model ``build_mujoco_drop`` makes from the head."""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from tests.helpers import require
from tests.test_oracles_engine_models import AXES, OFF, TURN, _head_xml, _lowest_corner_z, _v, _wxyz

mujoco = require("mujoco")

from scipy.spatial.transform import Rotation  # noqa: E402

from hertz_head_drop.engines.head_geometry import quat_to_mat  # noqa: E402
from hertz_head_drop.engines.mujoco import isolate as iso  # noqa: E402
from hertz_head_drop.engines.mujoco.model_file import _mj_geom_record, load_mujoco_spec  # noqa: E402
from hertz_head_drop.engines.user_model import CheckError  # noqa: E402


# --- the isolated head's mass and inertia -----------------------------------------------------
def textbook(kind: str, size, mass=None, density=None):
    """(volume m^3, principal moments kg m^2 in the geom frame) of a uniform solid; mass from
    ``density`` when ``mass`` is None. Capsule: a cylinder of length L = 2h and two hemispheres
    (each 83/320 m r^2 about its own centre of mass, 3r/8 from its face; parallel axes)."""
    if kind == "sphere":
        (r,) = size[:1]
        V = 4 / 3 * math.pi * r ** 3
    elif kind == "box":
        a, b, c = size
        V = 8 * a * b * c
    elif kind == "ellipsoid":
        a, b, c = size
        V = 4 / 3 * math.pi * a * b * c
    elif kind == "cylinder":
        r, h = size[:2]
        V = math.pi * r * r * 2 * h
    else:
        r, h = size[:2]
        V = math.pi * r * r * 2 * h + 4 / 3 * math.pi * r ** 3
    m = density * V if mass is None else mass
    if kind == "sphere":
        return V, np.full(3, 0.4 * m * r * r)
    if kind == "box":
        return V, m / 3 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])
    if kind == "ellipsoid":
        return V, m / 5 * np.array([b * b + c * c, a * a + c * c, a * a + b * b])
    if kind == "cylinder":
        ixx = m * (3 * r * r + 4 * h * h) / 12
        return V, np.array([ixx, ixx, m * r * r / 2])
    L = 2 * h
    mc, ms = m * (math.pi * r * r * L) / V, m * (4 / 3 * math.pi * r ** 3) / V
    ixx = mc * (L * L / 12 + r * r / 4) + ms * (0.4 * r * r + L * L / 4 + 3 * L * r / 8)
    return V, np.array([ixx, ixx, mc * r * r / 2 + ms * 0.4 * r * r])


def _tensor(diag, rot) -> np.ndarray:
    R = np.asarray(rot, float)
    return R @ np.diag(diag) @ R.T


def _head_tensor(head) -> np.ndarray:
    return _tensor(head.inertia_diag, quat_to_mat(head.iquat))


SHAPES = {"sphere": (0.07,), "box": (0.07, 0.05, 0.035), "ellipsoid": (0.075, 0.06, 0.05),
          "cylinder": (0.05, 0.04), "capsule": (0.04, 0.05)}
GPOS, GROT = np.array([0.01, -0.02, 0.015]), Rotation.from_rotvec([0.5, -0.2, 0.8])


def _geom_model(tmp_path, kind, attr, other_mass=0.5) -> Path:
    """A free body with the head geom (``attr``: its mass or density attribute) and another geom."""
    size = _v(SHAPES[kind])
    path = tmp_path / f"{kind}.xml"
    path.write_text(f'<mujoco><worldbody><geom type="plane" size="5 5 .1"/><body name="b" pos="0 0 1"><freejoint/>'
                    f'<geom name="g" type="{kind}" size="{size}" pos="{_v(GPOS)}" quat="{_wxyz(GROT)}" {attr}/>'
                    f'<geom name="other" type="sphere" size="0.03" pos="0 0 0.2" mass="{other_mass}"/>'
                    '</body></worldbody></mujoco>')
    return path


def _mujoco_alone(kind, attr):
    """MuJoCo's inertia of the geom compiled alone in a body (inertia from geoms): (mass, tensor, COM)."""
    m = mujoco.MjModel.from_xml_string(
        f'<mujoco><compiler inertiafromgeom="true"/><worldbody><body><freejoint/><geom type="{kind}" '
        f'size="{_v(SHAPES[kind])}" pos="{_v(GPOS)}" quat="{_wxyz(GROT)}" {attr}/></body></worldbody></mujoco>')
    return float(m.body_mass[1]), _tensor(m.body_inertia[1], quat_to_mat(m.body_iquat[1])), m.body_ipos[1].copy()


@pytest.mark.parametrize("kind", list(SHAPES))
@pytest.mark.parametrize("attr", ['density="1130"', 'mass="1.7"'])
def test_geom_alone_mass_and_inertia_against_textbook_solids_and_mujoco(tmp_path, kind, attr):
    head = iso.isolate_mujoco(_geom_model(tmp_path, kind, attr), geom="g")
    V, diag = textbook(kind, SHAPES[kind], **({"density": 1130.0} if "density" in attr else {"mass": 1.7}))
    m_want = 1130.0 * V if "density" in attr else 1.7
    scale = float(np.max(diag))
    assert head.mass_kg == pytest.approx(m_want, rel=1e-12)
    # MuJoCo's primitive inertias are these closed forms: measured 1e-16 of the largest moment
    np.testing.assert_allclose(_head_tensor(head), _tensor(diag, GROT.as_matrix()), rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(head.ipos, GPOS, rtol=0, atol=1e-15)
    m_mj, I_mj, c_mj = _mujoco_alone(kind, attr)
    assert head.mass_kg == pytest.approx(m_mj, rel=1e-12)
    np.testing.assert_allclose(_head_tensor(head), I_mj, rtol=0, atol=1e-12 * scale)
    np.testing.assert_allclose(head.ipos, c_mj, rtol=0, atol=1e-15)
    want_how = "density 1130 kg/m^3 x its volume" if "density" in attr else "its mass attribute 1.7 kg"
    assert head.mass_source == f"geom 'g' alone ({want_how})"
    assert head.body_mass_kg == pytest.approx(m_want + 0.5, rel=1e-12)


def test_a_massless_geom_gives_mass_0_and_its_shape_at_density_1000(tmp_path):
    path = _geom_model(tmp_path, "box", 'mass="0"')
    spec, model = load_mujoco_spec(path)
    g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "g")
    m0, I, ipos, iquat, how = iso._geom_own_inertia(spec, _mj_geom_record(model, g))
    V, diag = textbook("box", SHAPES["box"], density=1000.0)
    assert m0 == 0.0 and how == "its mass attribute 0 kg"
    np.testing.assert_allclose(_tensor(I, quat_to_mat(iquat)), _tensor(diag, GROT.as_matrix()), rtol=0,
                               atol=1e-12 * diag.max())
    with pytest.raises(CheckError, match="has no mass of its own.*give mass_kg=KG"):
        iso.isolate_mujoco(path, geom="g")
    # --mass scales the shape's inertia to it: the textbook solid of that mass
    head = iso.isolate_mujoco(path, geom="g", mass_kg=2.5)
    assert head.mass_kg == 2.5 and head.mass_source == "--mass"
    np.testing.assert_allclose(_head_tensor(head), _tensor(textbook("box", SHAPES["box"], mass=2.5)[1],
                                                           GROT.as_matrix()), rtol=0, atol=1e-12 * diag.max())
    assert "mass 2.5 kg from mass_kg=... (model gives 0 kg); inertia scaled to it" in head.notes


@pytest.mark.parametrize("kind", ["ellipsoid", "capsule"])
def test_given_mass_scales_the_geoms_own_inertia(tmp_path, kind):
    head = iso.isolate_mujoco(_geom_model(tmp_path, kind, 'density="1130"'), geom="g", mass_kg=3.1)
    m0 = 1130.0 * textbook(kind, SHAPES[kind], density=1.0)[0]
    assert head.mass_kg == 3.1 and f"mass 3.1 kg from mass_kg=... (model gives {m0:.6g} kg); inertia scaled to it" \
        in head.notes
    diag = textbook(kind, SHAPES[kind], mass=3.1)[1]
    np.testing.assert_allclose(_head_tensor(head), _tensor(diag, GROT.as_matrix()), rtol=0, atol=1e-12 * diag.max())
    with pytest.raises(CheckError, match=r"mass_kg=-1\.0 must be a finite number > 0 \(kg\)"):
        iso.isolate_mujoco(_geom_model(tmp_path, kind, 'density="1130"'), geom="g", mass_kg=-1.0)
    for bad in ("nan", "inf"):
        with pytest.raises(CheckError, match=f"mass_kg={bad} must be"):
            iso.isolate_mujoco(_geom_model(tmp_path, kind, 'density="1130"'), geom="g", mass_kg=float(bad))


def test_a_massless_body_with_mass_given_takes_its_shapes_together_at_uniform_density(tmp_path):
    """Two massless geoms on a welded child body: the union at one density, scaled to --mass
    (the textbook solids combined about their joint COM by the parallel-axis theorem)."""
    rs, half, ps, pb = 0.06, (0.03, 0.05, 0.02), np.array([0.0, 0.0, -0.01]), np.array([0.05, 0.02, 0.04])
    path = tmp_path / "massless.xml"
    path.write_text(f'<mujoco><worldbody><geom type="plane" size="5 5 .1"/><body name="torso" pos="0 0 1"><freejoint/>'
                    '<geom type="box" size="0.1 0.1 0.1" mass="4"/><body name="head" pos="0 0 -0.25">'
                    f'<geom name="s" type="sphere" size="{rs}" pos="{_v(ps)}" mass="0"/>'
                    f'<geom name="bx" type="box" size="{_v(half)}" pos="{_v(pb)}" mass="0"/></body></body>'
                    '</worldbody></mujoco>')
    head = iso.isolate_mujoco(path, body="head", mass_kg=2.0)
    Vs, Vb = textbook("sphere", (rs,), density=1.0)[0], textbook("box", half, density=1.0)[0]
    ms, mb = 2.0 * Vs / (Vs + Vb), 2.0 * Vb / (Vs + Vb)
    com = (ms * ps + mb * pb) / 2.0

    def shifted(kind, size, m, p):
        r = p - com
        return np.diag(textbook(kind, size, mass=m)[1]) + m * (r @ r * np.eye(3) - np.outer(r, r))
    want = shifted("sphere", (rs,), ms, ps) + shifted("box", half, mb, pb)
    assert head.mass_kg == 2.0
    np.testing.assert_allclose(head.ipos, com, rtol=0, atol=1e-15)
    np.testing.assert_allclose(_head_tensor(head), want, rtol=0, atol=1e-12 * np.abs(want).max())


def test_body_mass_is_the_bodys_own_and_a_fused_urdf_child_is_said(tmp_path):
    path = _head_xml(tmp_path / "body.xml", '<geom type="sphere" size="0.07" mass="0"/>', ipos=OFF, iq=AXES, mass=2.3)
    head = iso.isolate_mujoco(path, body="head")
    assert head.mass_kg == 2.3 and head.inertia_diag.tolist() == pytest.approx([0.004, 0.006, 0.009], rel=1e-12)
    np.testing.assert_allclose(head.ipos, OFF, rtol=0, atol=1e-15)
    np.testing.assert_allclose(_head_tensor(head), _tensor([0.004, 0.006, 0.009], AXES.as_matrix()), rtol=0,
                               atol=1e-15)
    assert head.mass_source == "body_mass of body 'head' (its own mass, children excluded)"
    urdf = tmp_path / "fused.urdf"
    link = '<link name="{n}"><inertial><mass value="{m}"/><inertia ixx="1e-3" iyy="1e-3" izz="1e-3" ixy="0" ' \
           'ixz="0" iyz="0"/></inertial>{c}</link>'
    col = '<collision><geometry><sphere radius="0.07"/></geometry></collision>'
    urdf.write_text('<robot name="r">' + link.format(n="base", m=4.0, c="") + link.format(n="head", m=2.0, c=col)
                    + link.format(n="visor", m=0.25, c="")
                    + '<joint name="neck" type="revolute"><parent link="base"/><child link="head"/><axis xyz="0 1 0"/>'
                    '<limit lower="-1" upper="1" effort="1" velocity="1"/></joint>'
                    '<joint name="v" type="fixed"><parent link="head"/><child link="visor"/>'
                    '<origin xyz="0.05 0 0"/></joint></robot>')
    head = iso.isolate_mujoco(urdf, body="head")
    assert head.mass_kg == pytest.approx(2.25, rel=1e-12)           # the fused child's 0.25 kg included
    assert "fused its fixed-joint child link(s) visor into it, so their mass is included" in head.mass_source
    assert any("fused the fixed-joint child link(s) visor into body 'head': its mass 2.25 kg" in n for n in head.notes)


@pytest.mark.parametrize("ratio,warned", [(1.6, True), (1 / 1.6, True), (1.4, False), (1 / 1.4, False)])
def test_an_implausible_density_mass_is_warned_and_a_plausible_one_is_not(tmp_path, ratio, warned):
    V = textbook("sphere", (0.07,), density=1.0)[0]
    body_kg = 2.0
    path = tmp_path / "w.xml"
    path.write_text('<mujoco><worldbody><geom type="plane" size="5 5 .1"/><body name="b" pos="0 0 1"><freejoint/>'
                    f'<inertial pos="0 0 0" mass="{body_kg}" diaginertia="0.004 0.004 0.004"/>'
                    f'<geom name="g" type="sphere" size="0.07" density="{ratio * body_kg / V!r}"/></body>'
                    '</worldbody></mujoco>')
    head = iso.isolate_mujoco(path, geom="g")
    assert head.mass_kg == pytest.approx(ratio * body_kg, rel=1e-12)
    notes = [n for n in head.notes if n.startswith("implausible head mass")]
    assert bool(notes) == warned
    if warned:
        assert notes[0] == (f"implausible head mass: geom 'g' gets {ratio * body_kg:.4g} kg from density "
                            f"{ratio * body_kg / V:g} kg/m^3 x its volume, while its body 'b' has 2 kg (its "
                            "<inertial>); pass mass_kg=2 or body=b")
        # mass_kg given: no warning (the mass is the user's)
        assert not [n for n in iso.isolate_mujoco(path, geom="g", mass_kg=1.0).notes if n.startswith("implausible")]


def test_an_unnamed_geom_takes_its_own_density(tmp_path):
    """An unnamed geom (selected as ``geom<id>``, as the report names it) is found in the spec by
    its index: its own density, not its neighbour's."""
    path = tmp_path / "unnamed.xml"
    path.write_text('<mujoco><worldbody><geom type="plane" size="5 5 .1"/><body name="b" pos="0 0 1"><freejoint/>'
                    '<geom type="sphere" size="0.05" pos="0 0 0.2" density="500"/>'
                    '<geom type="ellipsoid" size="0.075 0.06 0.05" density="1130"/>'
                    '<geom type="box" size="0.03 0.03 0.03" pos="0 0 -0.2" density="2000"/></body></worldbody></mujoco>')
    head = iso.isolate_mujoco(path, geom="geom2")
    V, diag = textbook("ellipsoid", (0.075, 0.06, 0.05), density=1130.0)
    assert head.mass_kg == pytest.approx(1130.0 * V, rel=1e-12)
    np.testing.assert_allclose(_head_tensor(head), np.diag(diag), rtol=0, atol=1e-12 * diag.max())


def test_a_geom_on_a_massless_body_is_not_warned(tmp_path):
    """A welded child body with a zero <inertial>: no body mass to compare the geom's with."""
    path = tmp_path / "zero.xml"
    path.write_text('<mujoco><worldbody><geom type="plane" size="5 5 .1"/><body name="t" pos="0 0 1"><freejoint/>'
                    '<geom type="box" size=".1 .1 .1" mass="3"/><body name="h" pos="0 0 -0.3"><inertial pos="0 0 0" '
                    'mass="0" diaginertia="0 0 0"/><geom name="g" type="sphere" size="0.07" density="1000"/></body>'
                    '</body></worldbody></mujoco>')
    head = iso.isolate_mujoco(path, geom="g")
    assert head.body_mass_kg == 0.0
    assert head.mass_kg == pytest.approx(1000 * textbook("sphere", (0.07,), density=1.0)[0], rel=1e-12)
    assert not [n for n in head.notes if n.startswith("implausible")]


def test_a_mass_attribute_far_from_the_bodys_is_not_warned(tmp_path):
    head = iso.isolate_mujoco(_geom_model(tmp_path, "sphere", 'mass="9"', other_mass=0.1), geom="g")
    assert head.mass_kg == 9.0 and not [n for n in head.notes if n.startswith("implausible")]


def test_build_mujoco_drop_holds_the_heads_mass_inertia_pose_and_options(tmp_path):
    path = _head_xml(tmp_path / "o.xml", '<geom name="hg" type="box" size="0.07 0.05 0.04" mass="0"/>', ipos=OFF,
                     body_rot=TURN, iq=AXES, mass=2.3)
    text = path.read_text().replace("<mujoco>", '<mujoco><option integrator="RK4" iterations="37" '
                                    'tolerance="1e-9" cone="pyramidal" solver="CG" impratio="3" '
                                    'noslip_iterations="2"><flag override="enable"/></option>')
    path.write_text(text)
    head = iso.isolate_mujoco(path, body="head")
    gap = 0.003
    model, z_touch = iso.build_mujoco_drop(head, 2e-4, 9.5, gap_m=gap)
    d = mujoco.MjData(model)
    mujoco.mj_forward(model, d)
    assert model.opt.timestep == 2e-4 and model.opt.gravity.tolist() == [0.0, 0.0, -9.5]
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4 and model.opt.solver == mujoco.mjtSolver.mjSOL_CG
    assert model.opt.cone == mujoco.mjtCone.mjCONE_PYRAMIDAL
    assert model.opt.iterations == 37 and model.opt.tolerance == 1e-9
    assert model.opt.impratio == 3 and model.opt.noslip_iterations == 2
    assert model.opt.enableflags == int(mujoco.mjtEnableBit.mjENBL_OVERRIDE) != 0
    assert model.body_mass[1] == 2.3
    # the world inertia tensor is the head's, turned by the drop pose
    Rb = TURN.as_matrix()
    np.testing.assert_allclose(d.xmat[1].reshape(3, 3), Rb, rtol=0, atol=1e-12)
    world_I = _tensor(model.body_inertia[1], d.ximat[1].reshape(3, 3))
    np.testing.assert_allclose(world_I, Rb @ _tensor([0.004, 0.006, 0.009], AXES.as_matrix()) @ Rb.T, rtol=0,
                               atol=1e-14)
    np.testing.assert_allclose(d.xipos[1] - d.xpos[1], Rb @ np.asarray(OFF), rtol=0, atol=1e-15)
    np.testing.assert_allclose(quat_to_mat(model.body_iquat[1]) @ np.diag(model.body_inertia[1]) @
                               quat_to_mat(model.body_iquat[1]).T, _head_tensor(head), rtol=0, atol=1e-15)
    # the lowest corner is the gap above the plane (brute force over the corners)
    assert _lowest_corner_z(d, 1, (0.07, 0.05, 0.04)) == pytest.approx(gap, abs=1e-12)
    assert d.xpos[1][2] == pytest.approx(z_touch + gap, abs=1e-15)


def test_build_mujoco_drop_remakes_the_heads_pair_with_its_plane():
    """tests/fixtures/pair_head.xml: the head collides only through a <pair> with the floor;
    the drop keeps that pair (its solref) with the drop's own plane."""
    head = iso.isolate_mujoco(Path(__file__).resolve().parent / "fixtures" / "pair_head.xml", body="head")
    model, _ = iso.build_mujoco_drop(head, 1e-4, 9.81)
    assert model.npair == 1 and model.pair_solref[0].tolist() == [0.004, 1.0] and model.pair_dim[0] == 1
    names = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, int(g)) for g in (model.pair_geom1[0],
                                                                                  model.pair_geom2[0])}
    assert names == {"head_g", "floor"}
