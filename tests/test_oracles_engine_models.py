"""Independent oracles for the MuJoCo user-model code (issue 27, item 2).

* Effective mass (``engines.mujoco.effective_mass``) by an impulse test in the engine: the
  test's own model is given a small impulse J along the strike normal at the contact point (a
  force J/dt at the point, i.e. J/dt at the body's COM plus the moment (p - COM) x F, through
  ``xfrc_applied``, for one explicit Euler step, gravity and constraints off) and the point's
  normal velocity change dv is read with ``mj_objectVelocity``; m_eff = J / dv.
* (The isolated head's mass and inertia: tests/test_oracles_engine_inertia.py.)
* The equivalent sphere (``engines.mujoco.equivalent_sphere``) against brute force over a
  sampled surface: the lowest point along the strike normal and the radius of curvature there
  from a least-squares quartic height function through the sampled points nearest it (its
  minimum found by Newton steps, its Hessian there).
"""
from __future__ import annotations

import copy
import math
from pathlib import Path

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tests.helpers import require
from tests.test_oracles_geometry import _surface_samples
from tests.user_models import uv_sphere

mujoco = require("mujoco")

from hertz_head_drop.engines.head_geometry import Shape  # noqa: E402
from hertz_head_drop.engines.mujoco import isolate as iso  # noqa: E402
from hertz_head_drop.engines.mujoco.effective_mass import (isolated_effective_mass, whole_effective_mass,  # noqa: E402
                                                           whole_strike_rot)
from hertz_head_drop.engines.mujoco.equivalent_sphere import (_equivalent_geometry,  # noqa: E402
                                                              equivalent_contact_point)
from hertz_head_drop.engines.mujoco.model_file import load_mujoco_spec  # noqa: E402
from hertz_head_drop.engines.mujoco.whole_model import prepare_whole_model  # noqa: E402
from hertz_head_drop.engines.user_model import IsolatedHead  # noqa: E402

UP = np.array([0.0, 0.0, 1.0])
FIXTURES = Path(__file__).resolve().parent / "fixtures"
J_NS, DT_S = 1e-3, 1e-4
# One explicit step: the impulse acts through the Jacobian at the start pose, dv is read at the
# pose after the step, turned by |omega| dt; the error is first order in J dt (measured 1.6e-7 of
# m_eff at J = 1e-3 N s, dt = 1e-4 s, 1.6e-6 at 1e-2 N s; 1.2e-6 for the chin fixture, whose head
# turns fastest), so 1e-5 bounds it with room.
IMPULSE_REL = 1e-5


def _v(x) -> str:
    return " ".join(repr(float(a)) for a in np.ravel(x))


def _wxyz(rot: Rotation) -> str:
    x, y, z, w = rot.as_quat()
    return _v([w, x, y, z])


def impulse_mass(model, qpos, body: int, p_world, n=UP) -> float:
    """J / dv: the test's impulse J along ``n`` at ``p_world`` (a point of ``body``) in one step."""
    m = copy.deepcopy(model)
    m.opt.timestep, m.opt.integrator = DT_S, mujoco.mjtIntegrator.mjINT_EULER
    m.opt.gravity[:] = 0.0
    m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT)
    d = mujoco.MjData(m)
    d.qpos[:] = qpos
    mujoco.mj_forward(m, d)
    local = d.xmat[body].reshape(3, 3).T @ (np.asarray(p_world) - d.xpos[body])
    F = J_NS / DT_S * np.asarray(n, float)
    d.xfrc_applied[body, :3] = F                                   # at the COM ...
    d.xfrc_applied[body, 3:] = np.cross(np.asarray(p_world) - d.xipos[body], F)   # ... plus its moment
    mujoco.mj_step(m, d)
    d.xfrc_applied[:] = 0.0
    mujoco.mj_forward(m, d)
    v6 = np.zeros(6)
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, body, v6, 0)   # (omega, v at xpos), world
    vp = v6[3:] + np.cross(v6[:3], d.xmat[body].reshape(3, 3) @ local)
    return J_NS / float(np.asarray(n) @ vp)


# --- models written by the test -------------------------------------------------------------
INERTIAL = '<inertial pos="{ipos}" quat="{iq}" mass="{m}" diaginertia="0.004 0.006 0.009"/>'


def _head_xml(path: Path, geom: str, ipos=(0.0, 0.0, 0.0), body_rot=None, iq=None, mass=2.0, asset="") -> Path:
    """A free head body (explicit inertial; none for ``mass=None``) holding ``geom``, turned by ``body_rot``."""
    q = _wxyz(body_rot) if body_rot is not None else "1 0 0 0"
    inertial = "" if mass is None else INERTIAL.format(ipos=_v(ipos), iq=_wxyz(iq) if iq is not None else "1 0 0 0",
                                                        m=mass)
    path.write_text(f'<mujoco><asset>{asset}</asset><worldbody><geom name="ground" type="plane" size="5 5 .1"/>'
                    f'<body name="head" pos="0 0 1" quat="{q}"><freejoint/>{inertial}{geom}</body>'
                    '</worldbody></mujoco>')
    return path


def _mesh_asset(r=0.078, scale=(1.0, 1.0, 1.0)) -> str:
    return f'<mesh name="hm" vertex="{_v(uv_sphere(r) * np.asarray(scale))}"/>'


def _drop_state(head):
    model, _ = iso.build_mujoco_drop(head, DT_S, 9.81, gap_m=0.0)
    d = mujoco.MjData(model)
    mujoco.mj_forward(model, d)
    return model, d


def _lowest_corner_z(d, g: int, half) -> float:
    corners = np.array([[sx, sy, sz] for sx in (-1, 1) for sy in (-1, 1) for sz in (-1, 1)]) * np.asarray(half)
    return float(np.min((d.geom_xmat[g].reshape(3, 3) @ corners.T).T[:, 2] + d.geom_xpos[g][2]))


def _lowest_vertex(model, d, g: int) -> np.ndarray:
    mid = int(model.geom_dataid[g])
    v = model.mesh_vert[model.mesh_vertadr[mid]:model.mesh_vertadr[mid] + model.mesh_vertnum[mid]]
    w = (d.geom_xmat[g].reshape(3, 3) @ v.T).T + d.geom_xpos[g]
    return w[int(np.argmin(w[:, 2]))]


TURN, AXES = Rotation.from_rotvec([0.3, -0.5, 0.2]), Rotation.from_rotvec([0.4, 0.9, -0.3])
OFF = (0.02, -0.012, 0.015)


def _iso_case(tmp_path, case):
    """(head, the oracle's contact point in the drop model's world frame, the expected regime)."""
    if case == "centred":       # the COM at the sphere's centre: the strike passes through it
        head = iso.isolate_mujoco(_head_xml(tmp_path / "c.xml", '<geom type="sphere" size="0.07" mass="0"/>',
                                            body_rot=TURN, iq=AXES), body="head")
        model, d = _drop_state(head)
        return head, model, d, d.geom_xpos[1] - 0.07 * UP, "m"
    if case == "off_centre":
        head = iso.isolate_mujoco(_head_xml(tmp_path / "o.xml", '<geom type="sphere" size="0.07" pos="0.005 0 0" '
                                            'mass="0"/>', ipos=OFF, body_rot=TURN, iq=AXES), body="head")
        model, d = _drop_state(head)
        return head, model, d, d.geom_xpos[1] - 0.07 * UP, "below"
    if case == "box":           # the equivalent sphere strikes under the COM, at the lowest corner's height
        half = (0.07, 0.05, 0.04)
        head = iso.isolate_mujoco(_head_xml(tmp_path / "b.xml", f'<geom type="box" size="{_v(half)}" mass="0"/>',
                                            ipos=OFF, body_rot=TURN, iq=AXES), body="head")
        model, d = _drop_state(head)
        com = d.xipos[1]
        return head, model, d, np.array([com[0], com[1], _lowest_corner_z(d, 1, half)]), "m"
    if case == "fixture_chin":  # tests/fixtures: the off-centre chin sphere lies lowest and strikes
        head = iso.isolate_mujoco(FIXTURES / "chin_strike.xml", body="head")
        model, d = _drop_state(head)
        chin = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "chin")
        return head, model, d, d.geom_xpos[chin] - 0.02 * UP, "below"
    if case == "fixture_corner_mesh":   # tests/fixtures: a mesh whose lowest corner is off the COM
        head = iso.isolate_mujoco(FIXTURES / "corner_mesh_head.xml", body="head")
        model, d = _drop_state(head)
        com = d.xipos[1]
        return head, model, d, np.array([com[0], com[1], _lowest_vertex(model, d, 1)[2]]), "m"
    # a mesh: the equivalent sphere touches at the mesh's lowest vertex
    head = iso.isolate_mujoco(_head_xml(tmp_path / "m.xml", '<geom type="mesh" mesh="hm" mass="0"/>', ipos=OFF,
                                        body_rot=TURN, iq=AXES, asset=_mesh_asset()), body="head")
    model, d = _drop_state(head)
    return head, model, d, _lowest_vertex(model, d, 1), "below"


@pytest.mark.parametrize("case", ["centred", "off_centre", "box", "mesh", "fixture_chin", "fixture_corner_mesh"])
def test_isolated_effective_mass_by_an_impulse_in_the_engine(tmp_path, case):
    head, model, d, p, regime = _iso_case(tmp_path, case)
    got = isolated_effective_mass(head)
    assert impulse_mass(model, d.qpos, 1, p) == pytest.approx(got, rel=IMPULSE_REL)
    if regime == "m":           # a strike straight below the COM: no rotation, m_eff = m
        assert got == pytest.approx(head.mass_kg, rel=1e-12)
    else:                       # off the COM: the head turns about the contact (measured 0.879, 0.893, 0.330 m)
        assert got < 0.95 * head.mass_kg


NECK = ('<body name="torso" pos="0 0 1"><freejoint/><geom type="box" size="0.06 0.08 0.1" pos="{tp}" mass="3"/>'
        '<body name="head" pos="0 0 -0.2">{joint}<inertial pos="{ipos}" mass="2" diaginertia="0.004 0.006 0.009"/>'
        '{geom}</body></body>')


def _whole(tmp_path, name, geom, tp=(0, 0, 0), joint='<joint type="ball"/>', ipos=(0, 0, 0), asset=""):
    path = tmp_path / f"{name}.xml"
    path.write_text(f'<mujoco><asset>{asset}</asset><worldbody><geom name="ground" type="plane" size="5 5 .1"/>'
                    + NECK.format(tp=_v(tp), joint=joint, ipos=_v(ipos), geom=geom) + '</worldbody></mujoco>')
    head = iso.isolate_mujoco(path, body="head")
    wm = prepare_whole_model(head, DT_S, 9.81)
    d = mujoco.MjData(wm.model)
    d.qpos[:] = wm.qpos_start
    mujoco.mj_forward(wm.model, d)
    return head, wm, d


SPHERE_G = '<geom name="hg" type="sphere" size="0.07" mass="0"/>'


def test_whole_effective_mass_by_an_impulse_straight_and_bent_chains(tmp_path):
    # a straight chain (torso above the head, ball neck at the head's centre): the whole 5 kg moves
    head, wm, d = _whole(tmp_path, "straight", SPHERE_G)
    hb, g = wm.head_body_id, wm.head_geoms[0]
    got = whole_effective_mass(wm)
    assert impulse_mass(wm.model, wm.qpos_start, hb, d.geom_xpos[g] - 0.07 * UP) == pytest.approx(got, rel=IMPULSE_REL)
    assert got == pytest.approx(5.0, rel=1e-9)
    # bent: the torso's mass off to the side of a hinge neck, the head's COM off its sphere's centre
    head, wm, d = _whole(tmp_path, "bent", SPHERE_G, tp=(0.15, 0.05, 0.05), joint='<joint type="hinge" axis="0 1 0"/>',
                         ipos=(0.05, 0.02, 0.0))
    hb, g = wm.head_body_id, wm.head_geoms[0]
    got = whole_effective_mass(wm)
    assert impulse_mass(wm.model, wm.qpos_start, hb, d.geom_xpos[g] - 0.07 * UP) == pytest.approx(got, rel=IMPULSE_REL)
    assert got < 0.9 * 5.0 and wm.rotation_deg > 5   # clearly below the whole mass (measured 3.81 kg)
    # whole_strike_rot is the head body's world rotation in that pose
    np.testing.assert_allclose(whole_strike_rot(wm), d.xmat[hb].reshape(3, 3), rtol=0, atol=1e-15)


def test_whole_effective_mass_at_the_equivalent_spheres_contact(tmp_path):
    half = (0.07, 0.05, 0.04)
    box = f'<geom name="hg" type="box" size="{_v(half)}" quat="{_wxyz(AXES)}" mass="0"/>'
    head, wm, d = _whole(tmp_path, "box", box, tp=(0.12, 0.0, 0.03), joint='<joint type="hinge" axis="0 1 0"/>',
                         ipos=OFF)
    hb, g = wm.head_body_id, wm.head_geoms[0]
    com = d.xipos[hb]
    p = np.array([com[0], com[1], _lowest_corner_z(d, g, half)])     # under the head's COM, lowest corner's height
    got = whole_effective_mass(wm, head)
    assert impulse_mass(wm.model, wm.qpos_start, hb, p) == pytest.approx(got, rel=IMPULSE_REL)
    assert got != pytest.approx(whole_effective_mass(wm), rel=1e-3)   # the corner itself gives another mass
    # a mesh head: the lowest vertex in the strike pose
    mesh = '<geom name="hg" type="mesh" mesh="hm" mass="0"/>'
    head, wm, d = _whole(tmp_path, "mesh", mesh, tp=(0.12, 0.0, 0.03), joint='<joint type="hinge" axis="0 1 0"/>',
                         ipos=OFF, asset=_mesh_asset(scale=(1.0, 0.8, 0.9)))
    hb, g = wm.head_body_id, wm.head_geoms[0]
    got = whole_effective_mass(wm, head)
    assert impulse_mass(wm.model, wm.qpos_start, hb, _lowest_vertex(wm.model, d, g)) == pytest.approx(
        got, rel=IMPULSE_REL)


# --- the equivalent sphere ----------------------------------------------------------------------
def _capsule_surface(r, h, n=400) -> np.ndarray:
    """The capsule's true surface (side and both hemispherical caps), shape frame."""
    th, ph = np.linspace(0, np.pi / 2, n // 2), np.linspace(0, 2 * np.pi, n, endpoint=False)
    T, P = np.meshgrid(th, ph, indexing="ij")
    cap = np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], -1).reshape(-1, 3) * r
    z = np.linspace(-h, h, n // 4)
    Z, P2 = np.meshgrid(z, ph, indexing="ij")
    side = np.stack([r * np.cos(P2), r * np.sin(P2), Z], -1).reshape(-1, 3)
    return np.concatenate([cap + [0, 0, h], cap * [1, 1, -1] - [0, 0, h], side])


def brute_lowest(s: Shape, Rb, samples=None) -> tuple[np.ndarray, float]:
    """(the lowest point in the body frame, R_mean = 2 / (k1 + k2) there): the lowest sampled
    point, then a quartic height function z(x, y) least-squares fitted to the world points within
    4 mm of it horizontally, its minimum found by Newton steps; the fit's Hessian there gives the
    principal curvatures (its gradient is zero there, so they are the surface's)."""
    pts = _surface_samples(s) if samples is None else samples
    pb = (s.rot @ pts.T).T + np.asarray(s.pos_m)
    Rb = np.asarray(Rb, float)
    w = (Rb @ pb.T).T
    i = int(np.argmin(w[:, 2]))
    dx, dy, dz = (w - w[i]).T
    near = (dx * dx + dy * dy < 0.004 ** 2) & (dz < 0.002)          # the lower sheet near the point
    pw = [(a, n - a) for n in range(5) for a in range(n + 1)]         # x^a y^b, total degree <= 4
    c, *_ = np.linalg.lstsq(np.column_stack([dx[near] ** a * dy[near] ** b for a, b in pw]), dz[near], rcond=None)

    def d(x, y, ia, ib):      # the fitted z differentiated ia times in x, ib in y
        out = 0.0
        for (a, b), ck in zip(pw, c):
            if a >= ia and b >= ib:
                out += ck * math.perm(a, ia) * math.perm(b, ib) * x ** (a - ia) * y ** (b - ib)
        return out
    q = np.zeros(2)
    for _ in range(20):
        H = np.array([[d(*q, 2, 0), d(*q, 1, 1)], [d(*q, 1, 1), d(*q, 0, 2)]])
        q = q - np.linalg.solve(H, [d(*q, 1, 0), d(*q, 0, 1)])
    H = np.array([[d(*q, 2, 0), d(*q, 1, 1)], [d(*q, 1, 1), d(*q, 0, 2)]])
    low = w[i] + np.array([q[0], q[1], d(*q, 0, 0)])
    return Rb.T @ low, 2.0 / float(np.trace(H))


def _head(shapes, ipos=(0.0, 0.0, 0.0)) -> IsolatedHead:
    return IsolatedHead("mujoco", None, "body", "h", 2.0, "test", np.array([4e-3, 6e-3, 9e-3]), np.asarray(ipos, float),
                        np.array([1.0, 0, 0, 0]), shapes, np.eye(3), {})


def _fine_ellipsoid_mesh(axes, n_lat=90, n_lon=180) -> np.ndarray:
    return uv_sphere(1.0, n_lat, n_lon) * np.asarray(axes)


EQ_ROT = Rotation.from_rotvec([0.25, -0.15, 0.1])


@pytest.mark.parametrize("seed", [2, 3])   # (seed 1 lays the capsule within 2 deg of flat: the fit window
@pytest.mark.parametrize("kind", ["ellipsoid", "capsule", "mesh"])   # would cross the cap's seam)
def test_equivalent_sphere_contact_point_and_radius_against_brute_force(kind, seed):
    Rs = Rotation.random(random_state=seed).as_matrix()
    Rb = (EQ_ROT * Rotation.from_rotvec([0.1 * seed, 0, 0])).as_matrix()
    pos = np.array([0.01, -0.02, 0.03])
    axes = (0.085, 0.07, 0.06)
    if kind == "ellipsoid":
        s = Shape("ellipsoid", pos, Rs, semi_axes_m=axes)
        want_p, want_r = brute_lowest(s, Rb)
        p_tol, r_tol = 1e-6, 1e-4              # the refined fit: measured 2e-8 m and 5e-6
    elif kind == "capsule":                    # tilted: an end cap strikes, its radius
        s = Shape("capsule", pos, Rs, radius_m=0.04, half_length_m=0.05)
        want_p, want_r = brute_lowest(s, Rb, _capsule_surface(0.04, 0.05))
        assert want_r == pytest.approx(0.04, rel=1e-4)    # the fit on a sampled sphere: measured 8e-6
        p_tol, r_tol = 1e-6, 1e-4                          # measured 4e-10 m
    else:                                       # a fine ellipsoid mesh: its lowest vertex, the analytic curvature
        v = _fine_ellipsoid_mesh(axes)
        s = Shape("mesh", pos, Rs, vertices_m=v)
        w = (Rb @ ((Rs @ v.T).T + pos).T).T
        want_p = (Rs @ v[int(np.argmin(w[:, 2]))]) + pos
        want_r = brute_lowest(Shape("ellipsoid", pos, Rs, semi_axes_m=axes), Rb)[1]
        p_tol, r_tol = 1e-12, 0.02             # a quadric through 40 vertices of a 2-degree mesh: measured 0.6 %
    head = _head([s])
    r, why, centre, up = _equivalent_geometry(head, Rb)
    assert why == "the effective radius at the impact point"
    np.testing.assert_allclose(up, Rb.T @ UP, rtol=0, atol=1e-15)
    assert r == pytest.approx(want_r, rel=r_tol)
    p = equivalent_contact_point(head, Rb)
    np.testing.assert_allclose(p, want_p, rtol=0, atol=p_tol)
    np.testing.assert_allclose(centre, p + r * up, rtol=0, atol=1e-15)
    # the sphere so placed is tangent to the head's lowest level: its lowest world point is the head's
    assert float((Rb @ centre)[2]) - r == pytest.approx(float((Rb @ want_p)[2]), abs=p_tol)


@pytest.mark.parametrize("seed", [3, 4])
def test_a_box_heads_sphere_strikes_under_the_com_at_the_lowest_corners_height(seed):
    Rs = Rotation.random(random_state=seed).as_matrix()
    Rb = EQ_ROT.as_matrix()
    com = np.array([0.015, -0.01, 0.02])
    s = Shape("box", np.array([0.01, 0.0, -0.01]), Rs, half_extents_m=(0.07, 0.05, 0.04))
    head = _head([s], ipos=com)
    corners = (Rs @ (np.array([[a, b, c] for a in (-1, 1) for b in (-1, 1) for c in (-1, 1)]) * s.half_extents_m).T).T \
        + s.pos_m
    z_low = float(np.min((Rb @ corners.T).T[:, 2]))
    up = Rb.T @ UP
    want_p = com + (z_low - float((Rb @ com)[2])) * up        # straight below the COM, at the lowest height
    r, why, centre, _ = _equivalent_geometry(head, Rb)
    assert r == 0.08
    np.testing.assert_allclose(equivalent_contact_point(head, Rb), want_p, rtol=0, atol=1e-12)
    np.testing.assert_allclose(centre, want_p + 0.08 * up, rtol=0, atol=1e-12)
    assert why == ("0.08 m (the effective radius there, 0 m, is outside 0.01-0.5 m: a flat face, edge or poor mesh "
                   "fit), placed under the centre of mass at the lowest point's height")


@pytest.mark.parametrize("r,used", [(0.5, True), (0.5000001, False), (0.01, True), (0.0099999, False)])
def test_the_fitted_radius_is_used_inside_its_range_only(r, used):
    head = _head([Shape("sphere", np.array([0.0, 0.0, 0.0]), np.eye(3), radius_m=r)], ipos=(0.02, 0.0, 0.0))
    Rb = EQ_ROT.as_matrix()
    got_r, why, centre, up = _equivalent_geometry(head, Rb)
    if used:       # the sphere itself: its own radius and centre
        assert got_r == r and why == "the effective radius at the impact point"
        np.testing.assert_allclose(centre, [0.0, 0.0, 0.0], rtol=0, atol=1e-15)
    else:
        assert got_r == 0.08 and f"the effective radius there, {r:.4g} m, is outside" in why
        np.testing.assert_allclose(centre, [0.02, 0, 0] + (float((-r * up - [0.02, 0, 0]) @ up) + 0.08) * up,
                                   rtol=0, atol=1e-15)


def test_the_patched_equivalent_sphere_touches_where_the_mesh_does(tmp_path):
    """``_equivalent_sphere`` on the user's spec: a massless sphere of that radius at that centre,
    the mesh out of collision; compiled, its lowest point in the strike pose is the mesh's."""
    from hertz_head_drop.engines.mujoco.equivalent_sphere import EQUIV_SPHERE, _equivalent_sphere, \
        uses_equivalent_sphere
    path = _head_xml(tmp_path / "m.xml", '<geom name="hg" type="mesh" mesh="hm" mass="2.4" contype="2" '
                     'conaffinity="4" friction="0.3 0.01 0.002"/>', body_rot=TURN, mass=None, asset=_mesh_asset())   # mass from the geoms
    head = iso.isolate_mujoco(path, body="head")
    assert uses_equivalent_sphere(head)
    assert not uses_equivalent_sphere(iso.isolate_mujoco(_head_xml(tmp_path / "s.xml", '<geom type="sphere" '
                                                                   'size="0.07" mass="0"/>'), body="head"))
    spec, model0 = load_mujoco_spec(path)
    rec = _equivalent_sphere(head, spec, head.drop_rot)
    m = spec.compile()
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, EQUIV_SPHERE)
    hg = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "hg")
    r, _, centre, _ = _equivalent_geometry(head, head.drop_rot)
    assert m.geom_size[g][0] == rec["radius_m"] == r
    np.testing.assert_allclose(m.geom_pos[g], centre, rtol=0, atol=1e-15)
    assert rec["centre_body_m"] == centre.tolist() and rec["radius_source"] == "the effective radius at the impact point"
    assert m.geom_friction[g].tolist() == pytest.approx([0.3, 0.01, 0.002], rel=1e-15)
    assert (m.geom_contype[g], m.geom_conaffinity[g], m.geom_contype[hg], m.geom_conaffinity[hg]) == (2, 4, 0, 0)
    assert m.body_mass[1] == model0.body_mass[1] == 2.4 and m.geom_group[g] == 3
    assert d.geom_xpos[g][2] - rec["radius_m"] == pytest.approx(_lowest_vertex(m, d, hg)[2], abs=1e-12)


def test_an_unnamed_mesh_geom_is_taken_out_of_collision_by_its_index(tmp_path):
    """A head mesh geom without a name (many exported models have none): the equivalent sphere is
    added, and that geom (found by its index) is taken out of collision like a named one."""
    from hertz_head_drop.engines.mujoco.equivalent_sphere import EQUIV_SPHERE, _equivalent_sphere
    path = _head_xml(tmp_path / "u.xml", '<geom type="mesh" mesh="hm" mass="2.4"/>', mass=None, asset=_mesh_asset())
    head = iso.isolate_mujoco(path, body="head")
    spec, _ = load_mujoco_spec(path)
    _equivalent_sphere(head, spec, head.drop_rot)
    m = spec.compile()
    g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, EQUIV_SPHERE)
    mesh = [i for i in range(m.ngeom) if m.geom_type[i] == mujoco.mjtGeom.mjGEOM_MESH]
    assert len(mesh) == 1 and (m.geom_contype[mesh[0]], m.geom_conaffinity[mesh[0]]) == (0, 0)
    assert (m.geom_contype[g], m.geom_conaffinity[g]) == (1, 1)
