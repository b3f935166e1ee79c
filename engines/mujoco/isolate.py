"""MuJoCo side of check_model: isolate a user's head and drop it on its own.

Protocol (as dummy heads are certified: the head removed and dropped on its own): a fresh
``MjSpec`` with a plane (MuJoCo default contact, priority 0) and a free body holding
copies of the head geoms with their own solref/solimp/condim/priority/friction/margin,
the model's own solver options; start 1 mm above the plane at ``sqrt(v0^2 - 2 g gap)``;
the normal force is the sum of ``mj_contactForce`` over the head-plane contacts, paired
with the state it was computed from (as in ``engines.mujoco.drop``). Compression ``x`` is
the vertical displacement of the body below its touchdown height (the lowest point level
with the plane); the maximum tilt during the drop is recorded.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from hertz_head_drop.engines.base import GAP_M, STEPS_AFTER_REBOUND, EngineError, Trajectory
from hertz_head_drop.engines.head_geometry import mat_to_quat, quat_to_mat, tilt_deg
from hertz_head_drop.engines.metrics import _crossing
from hertz_head_drop.engines.mujoco.equivalent_sphere import EQUIV_SPHERE
from hertz_head_drop.engines.mujoco.model_file import (_add_geom_copy, _add_pair, _collides, _find, _floor_pairs,
                                                       _fused_urdf_children, _mj, _mj_geom_record, _mj_options,
                                                       _names, _shape_from_mj, _urdf_link_fused_into_world,
                                                       load_mujoco_spec)
from hertz_head_drop.engines.user_model import MASS_RATIO_WARN, CheckError, IsolatedHead, _list, _one_line


def _has_equiv_sphere(model, g: int) -> bool:
    mujoco = _mj()
    s = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, EQUIV_SPHERE)
    return s >= 0 and int(model.geom_bodyid[s]) == int(model.geom_bodyid[g])


def _select_body(path: Path, model, body: str) -> tuple[int, list[int]]:
    """(body id, its colliding geoms) of ``--body``; one-line CheckError when there is none."""
    mujoco = _mj()
    bid = _find(model, mujoco.mjtObj.mjOBJ_BODY, body, "body")
    if bid <= 0:
        if _urdf_link_fused_into_world(path, model, body):
            raise CheckError(f"check_model: link {body!r} of {path.name} was fused into the world by MuJoCo's "
                             "URDF reader (a root link with no floating joint, or fixed to one); name a link "
                             "below a moving joint, or use engine=pybullet")
        raise CheckError(f"check_model: no body {body!r} in {path.name}; bodies: "
                         f"{_list(_names(model, mujoco.mjtObj.mjOBJ_BODY, 'body')[1:])}")
    gids = [g for g in range(model.ngeom) if int(model.geom_bodyid[g]) == bid]
    coll = [g for g in gids if _collides(model, g)]
    if not coll:
        raise CheckError(f"check_model: body {body!r} in {path.name} has no collision geometry ({len(gids)} geoms, "
                         "none with contype/conaffinity != 0 or in a <pair> with a world geom); name the body or "
                         "geom that collides")
    return bid, coll


def _select_geom(path: Path, model, geom: str) -> tuple[int, list[int]]:
    """(its body's id, [the geom]) of ``--geom``; one-line CheckError when it does not collide."""
    mujoco = _mj()
    gid = _find(model, mujoco.mjtObj.mjOBJ_GEOM, geom, "geom")
    if gid < 0:
        raise CheckError(f"check_model: no geom {geom!r} in {path.name}; geoms: "
                         f"{_list(_names(model, mujoco.mjtObj.mjOBJ_GEOM, 'geom'))}")
    if not _collides(model, gid) and not _has_equiv_sphere(model, gid):
        raise CheckError(f"check_model: geom {geom!r} in {path.name} has no collision geometry "
                         "(contype = conaffinity = 0 and no <pair> with a world geom); name a colliding geom")
    return int(model.geom_bodyid[gid]), [gid]


def _pair_notes(model, records: list[dict]) -> list[str]:
    """Keep each head geom's own ``<pair>`` with the floor in its record (it governs the drop)."""
    notes = []
    for r in records:
        pairs = _floor_pairs(model, r["id"])
        if pairs:
            r["pair"] = pairs[0]
            pr = pairs[0]
            notes.append(f"geom {r['name']!r} collides with the floor through <pair> {pr['name']!r} (with "
                         f"{pr['partner']!r}); the pair's own parameters govern and are used in the drop: solref "
                         f"{pr['solref']}, solimp {pr['solimp']}, condim {pr['condim']}, margin {pr['margin']:g}")
    return notes


def _body_mass(path: Path, model, bid: int, body: str, notes: list[str]):
    """(mass kg, principal inertia, COM, axes, where the mass came from) of ``--body``: its own."""
    m0 = float(model.body_mass[bid])
    inertia, ipos, iquat = model.body_inertia[bid].copy(), model.body_ipos[bid].copy(), model.body_iquat[bid].copy()
    fused = _fused_urdf_children(path, model, body)
    src = (f"body_mass of body {body!r} (its own mass, children excluded"
           + (f"; MuJoCo fused its fixed-joint child link(s) {', '.join(fused)} into it, so their mass is "
              "included" if fused else "") + ")")
    if fused:
        notes.append(f"MuJoCo's URDF reader fused the fixed-joint child link(s) {', '.join(fused)} into body "
                     f"{body!r}: its mass {m0:.4g} kg includes them (PyBullet keeps them as separate links)")
    return m0, inertia, ipos, iquat, src


def _geom_mass(spec, mass_rec: dict, geom: str, bname: str, body_mass: float, warn: bool, notes: list[str]):
    """(mass kg, principal inertia, COM, axes, where the mass came from) of ``--geom`` alone; an
    implausible density mass (MASS_RATIO_WARN from its body's) is noted when ``warn``."""
    m0, inertia, ipos, iquat, how = _geom_own_inertia(spec, mass_rec)
    if how.startswith("density") and abs(math.log(max(m0, 1e-12) / max(body_mass, 1e-12))) > math.log(MASS_RATIO_WARN) \
            and body_mass > 0 and warn:
        notes.append(f"implausible head mass: geom {geom!r} gets {m0:.4g} kg from {how}, while its body "
                     f"{bname!r} has {body_mass:.4g} kg (its <inertial>); pass mass_kg={body_mass:.4g} or "
                     f"body={bname}")
    return m0, inertia, ipos, iquat, f"geom {geom!r} alone ({how})"


def _given_mass(spec, records: list[dict], mass_kg: float, own: tuple, notes: list[str]):
    """``--mass``: the head's inertia scaled to it (a massless head: its shape's at uniform density)."""
    m0, inertia, ipos, iquat, _ = own
    if not (mass_kg > 0 and math.isfinite(mass_kg)):
        raise CheckError(f"check_model: mass_kg={mass_kg!r} must be a finite number > 0 (kg)")
    if m0 > 1e-12:
        inertia = inertia * (mass_kg / m0)
    else:   # no mass of its own: the shape's inertia at uniform density, scaled to --mass
        m_geo, inertia, ipos, iquat = _geom_own_inertia(spec, records[0], shapes=records)[:4]
        inertia = inertia * mass_kg / m_geo
    notes.append(f"mass {mass_kg:g} kg from mass_kg=... (model gives {m0:.6g} kg); inertia scaled to it")
    return float(mass_kg), inertia, ipos, iquat, "--mass"


def _head_contact(records: list[dict]) -> dict:
    """The head's own contact parameters (its first geom's, or its ``<pair>``'s when it has one)."""
    if records[0].get("pair"):
        contact = {k: records[0]["pair"][k] for k in ("solref", "solimp", "condim", "margin", "friction")}
        contact["pair"] = records[0]["pair"]["name"]
        return contact
    return {k: records[0][k] for k in ("solref", "solimp", "condim", "priority", "margin", "friction")}


def isolate_mujoco(path, body: str | None = None, geom: str | None = None, mass_kg: float | None = None,
                   package_roots=None) -> IsolatedHead:
    """Find the head (body or geom) in an MJCF/URDF loaded by MuJoCo and isolate it. Unnamed
    bodies and geoms are selected by the names the report gives them (``body7``, ``geom9``);
    a geom that collides only through a ``<pair>`` with a world geom is a colliding head geom
    (the pair's parameters are kept for the drop)."""
    mujoco = _mj()
    path = Path(path)
    spec, model = load_mujoco_spec(path, package_roots)
    data = mujoco.MjData(model)
    mujoco.mj_kinematics(model, data)
    if (body is None) == (geom is None):
        raise CheckError("check_model: give exactly one of body=NAME or geom=NAME")
    selector, name = ("body", body) if body is not None else ("geom", geom)
    bid, coll = _select_body(path, model, body) if body is not None else _select_geom(path, model, geom)
    mass_rec = _mj_geom_record(model, coll[0])
    sph = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, EQUIV_SPHERE)
    if sph >= 0 and int(model.geom_bodyid[sph]) == bid and selector == "geom":
        coll = [sph]     # a model patched by --apply: the equivalent sphere carries the head's contact
    records = [_mj_geom_record(model, g) for g in coll]
    notes = _pair_notes(model, records)
    shapes = [_shape_from_mj(r) for r in records]
    drop_rot = quat_to_mat(data.xquat[bid])
    bname = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, bid) or f"body{bid}"
    body_mass = float(model.body_mass[bid])
    own = (_body_mass(path, model, bid, body, notes) if selector == "body"
           else _geom_mass(spec, mass_rec, geom, bname, body_mass, mass_kg is None, notes))
    m0, inertia, ipos, iquat, src = own if mass_kg is None else _given_mass(spec, records, mass_kg, own, notes)
    if not m0 > 1e-9:
        raise CheckError(f"check_model: the {selector} {name!r} has no mass of its own in {path.name} (mass 0, as "
                         f"collision geoms often are); give mass_kg=KG (its body {bname!r} has {body_mass:.4g} kg)")
    return IsolatedHead("mujoco", path, selector, name, float(m0), src, np.asarray(inertia, float), np.asarray(ipos, float),
                        np.asarray(iquat, float), shapes, drop_rot, _head_contact(records), _mj_options(model), records,
                        notes, body_name=bname, body_mass_kg=body_mass)


def _geom_own_inertia(spec, rec: dict, shapes=None):
    """(mass kg, principal inertia, COM, axes, how) of a geom alone, or of ``shapes`` (records)
    together at uniform density. The shape's inertia is computed at unit-free density 1000
    (a tiny compiled spec) and scaled to the geom's own mass: its ``mass`` attribute when
    set, else density x volume (MuJoCo's rule). A geom with mass 0 (``mass="0"`` or
    ``density="0"``, as collision classes often have) gives mass 0 and the shape's inertia
    at density 1000, for ``--mass`` to scale."""
    mujoco = _mj()
    tiny = mujoco.MjSpec()
    b = tiny.worldbody.add_body(name="head")
    b.add_freejoint()
    for r in (shapes or [rec]):
        _add_geom_copy(b, r, tiny, density=1000.0)
    try:
        m = tiny.compile()
    except Exception as e:
        raise CheckError(f"check_model: could not compute the head's inertia from its shape: {_one_line(e)}") from None
    m_geo, I, ipos, iquat = float(m.body_mass[1]), m.body_inertia[1].copy(), m.body_ipos[1].copy(), m.body_iquat[1].copy()
    if shapes is not None:
        return m_geo, I, ipos, iquat, "uniform density 1000 kg/m^3"
    sg = spec.geom(rec["name"]) if rec["named"] else spec.geoms[rec["id"]]
    mass_attr = float(sg.mass) if sg is not None else math.nan
    if math.isfinite(mass_attr):
        own, how = mass_attr, f"its mass attribute {mass_attr:g} kg"
    else:
        dens = float(sg.density) if sg is not None else 1000.0
        own, how = dens * m_geo / 1000.0, f"density {dens:g} kg/m^3 x its volume"
    if own <= 0:
        return 0.0, I, ipos, iquat, how
    return own, I * own / m_geo, ipos, iquat, how


def build_mujoco_drop(head: IsolatedHead, timestep_s: float, gravity_mps2: float, gap_m: float = GAP_M):
    """The isolated-head drop as a compiled model; returns (model, z_touch of the body origin)."""
    mujoco = _mj()
    spec = mujoco.MjSpec()
    spec.modelname = f"check_{head.name}"
    o = head.options
    spec.option.timestep = float(timestep_s)
    spec.option.gravity = [0.0, 0.0, -gravity_mps2]
    spec.option.integrator = getattr(mujoco.mjtIntegrator, o.get("integrator", "mjINT_IMPLICITFAST"))
    spec.option.solver = getattr(mujoco.mjtSolver, o.get("solver", "mjSOL_NEWTON"))
    spec.option.cone = getattr(mujoco.mjtCone, o.get("cone", "mjCONE_ELLIPTIC"))
    for k in ("iterations", "tolerance", "impratio", "noslip_iterations", "enableflags"):
        if k in o:
            setattr(spec.option, k, o[k])
    spec.worldbody.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[5, 5, 0.1])
    z_touch = -head.geometry()["z_lowest_m"]
    body = spec.worldbody.add_body(name="head", pos=[0, 0, z_touch + gap_m], quat=mat_to_quat(head.drop_rot).tolist())
    body.add_freejoint(name="free")
    body.explicitinertial = True
    body.mass = head.mass_kg
    body.ipos = head.ipos.tolist()
    body.iquat = head.iquat.tolist()
    body.inertia = np.maximum(head.inertia_diag, 1e-12).tolist()
    for rec in head.records:
        g = _add_geom_copy(body, rec, spec)
        if rec.get("pair"):   # the model's own <pair> with its floor, re-made with the drop's plane
            _add_pair(spec, g.name, "floor", rec["pair"])
    try:
        return spec.compile(), z_touch
    except Exception as e:
        raise CheckError(f"check_model: the isolated head does not compile in MuJoCo: {_one_line(e)}") from None


def simulate_mujoco(head: IsolatedHead, height_m: float, timestep_s: float, gravity_mps2: float,
                    duration_s: float, gap_m: float = GAP_M, scene_name: str = "") -> Trajectory:
    mujoco = _mj()
    model, z_touch = build_mujoco_drop(head, timestep_s, gravity_mps2, gap_m)
    data = mujoco.MjData(model)
    v0 = math.sqrt(2 * gravity_mps2 * height_m)
    v2 = v0 * v0 - 2 * gravity_mps2 * gap_m
    if v2 <= 0:
        raise CheckError(f"check_model: drop height {height_m} m is below the start gap {gap_m} m")
    data.qvel[2] = -math.sqrt(v2)
    mujoco.mj_forward(model, data)
    q0 = data.qpos[3:7].copy()
    head_geoms = set(range(1, model.ngeom))
    t_gap = (math.sqrt(v2 + 2 * gravity_mps2 * gap_m) - math.sqrt(v2)) / gravity_mps2
    n_max = int(math.ceil((t_gap + duration_s) / timestep_s)) + 1
    t, z, vz, F, tilt = (np.empty(n_max) for _ in range(5))
    f6 = np.zeros(6)
    n_used, left_at = n_max, None
    max_con = 0
    for i in range(n_max):
        t[i], z[i], vz[i] = data.time, data.qpos[2], data.qvel[2]
        tilt[i] = tilt_deg(data.qpos[3:7], q0)
        mujoco.mj_step(model, data)
        f = 0.0
        nc = 0
        for c in range(data.ncon):
            con = data.contact[c]
            if (con.geom1 == 0 and con.geom2 in head_geoms) or (con.geom2 == 0 and con.geom1 in head_geoms):
                mujoco.mj_contactForce(model, data, c, f6)
                f += abs(f6[0]) * abs(con.frame[2])
                nc += 1
        max_con = max(max_con, nc)
        F[i] = f
        if not (np.all(np.isfinite(data.qpos)) and np.all(np.isfinite(data.qvel))):
            raise EngineError(f"mujoco: the drop of {head.name!r} from {height_m} m went non-finite at t={data.time:.4g} s")
        pen = z_touch - z[i]
        if left_at is None and i > 0 and pen < 0 and vz[i] > 0 and F[:i + 1].max() > 0:
            left_at = i
        if left_at is not None and i >= left_at + STEPS_AFTER_REBOUND:
            n_used = i + 1
            break
    t, z, vz, F, tilt = t[:n_used], z[:n_used], vz[:n_used], F[:n_used], tilt[:n_used]
    x = z_touch - z
    inside = x > 0
    if not inside.any():
        raise EngineError(f"mujoco: the head {head.name!r} never reached the plane")
    i1 = int(np.argmax(inside))
    t_c = _crossing(t, x, i1 - 1, i1) if i1 > 0 else t[0]
    info = {"engine": "mujoco", "mujoco_version": mujoco.__version__, "timestep_s": timestep_s, "gap_m": gap_m,
            "v0_mps": v0, "z_touch_m": z_touch, "max_tilt_deg": float(tilt.max()), "tilt_deg": tilt.copy(), "rebounded": left_at is not None,
            "options": dict(head.options), "head_contact": dict(head.contact), "max_head_contacts": max_con,
            "force": "sum of mj_contactForce normal over head-plane contacts (vertical component)"}
    return Trajectory(t_s=t - t_c, x_m=x, v_mps=-vz, a_mps2=F / head.mass_kg, force_N=F, mass_kg=head.mass_kg,
                      engine="mujoco", scene=scene_name or f"{head.name}_{height_m:g}m", contact_gravity=True, info=info)
