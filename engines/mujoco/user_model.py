"""MuJoCo side of check_model: isolate a user's head, drop it, patch it, drop the whole model.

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
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hertz_head_drop.engines.head_geometry import Shape, lowest_point, mat_to_quat, quat_to_mat, tilt_deg
from hertz_head_drop.engines.user_model import CheckError, IsolatedHead, _list, _one_line, rotation_onto
from hertz_head_drop.engines.user_model import MASS_RATIO_WARN
from hertz_head_drop.engines.base import GAP_M, STEPS_AFTER_REBOUND, EngineError, Trajectory

# ---------------------------------------------------------------------------------------
# MuJoCo
# ---------------------------------------------------------------------------------------
def _mj():
    import mujoco
    return mujoco


def load_mujoco_spec(path: Path, package_roots=None):
    """Parse and compile a model file with MuJoCo; one-line CheckError on failure. A URDF with
    ``package://`` paths is read with them resolved (:func:`engines.user_model.resolve_packages`)."""
    from hertz_head_drop.engines.user_model import check_model_file, read_urdf_resolved
    mujoco = _mj()
    path = check_model_file(path, "MuJoCo")
    try:
        if path.suffix.lower() == ".urdf":
            spec = mujoco.MjSpec.from_string(read_urdf_resolved(path, package_roots))
        else:
            spec = mujoco.MjSpec.from_file(str(path))
    except CheckError:
        raise
    except Exception as e:
        raise CheckError(f"check_model: MuJoCo could not parse {path.name}: {_one_line(e)}"
                         + _dialect_hint(path, e)) from None
    try:
        model = spec.compile()
    except Exception as e:
        raise CheckError(f"check_model: {path.name} failed to compile in MuJoCo: {_one_line(e)}"
                         + _dialect_hint(path, e)) from None
    return spec, model


def _dialect_hint(path: Path, err) -> str:
    """PyBullet's MJCF reader accepts things MuJoCo's does not (pybullet_data's
    humanoid_symmetric.xml names a material it never defines): say so."""
    if path.suffix.lower() != ".xml":
        return ""
    msg = str(err)
    if "not found" in msg and ("material" in msg or "class" in msg or "mesh" in msg):
        return ("; this looks like PyBullet-dialect MJCF (PyBullet's loadMJCF ignores undefined references, "
                "MuJoCo does not): define the missing asset, or convert the model to URDF and use --engine pybullet")
    return ""


_MJ_KIND = {"sphere": "sphere", "capsule": "capsule", "cylinder": "cylinder", "ellipsoid": "ellipsoid",
            "box": "box", "mesh": "mesh"}


def _mj_geom_record(model, gid: int) -> dict:
    mujoco = _mj()
    t = mujoco.mjtGeom(int(model.geom_type[gid])).name.replace("mjGEOM_", "").lower()
    nm = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, gid)
    rec = {"id": gid, "name": nm or f"geom{gid}", "named": bool(nm), "body": int(model.geom_bodyid[gid]),
           "type": t, "size": model.geom_size[gid].tolist(), "pos": model.geom_pos[gid].tolist(),
           "quat": model.geom_quat[gid].tolist(), "friction": model.geom_friction[gid].tolist(),
           "solref": model.geom_solref[gid].tolist(), "solimp": model.geom_solimp[gid].tolist(),
           "solmix": float(model.geom_solmix[gid]), "condim": int(model.geom_condim[gid]),
           "priority": int(model.geom_priority[gid]), "margin": float(model.geom_margin[gid]),
           "gap": float(model.geom_gap[gid]), "contype": int(model.geom_contype[gid]),
           "conaffinity": int(model.geom_conaffinity[gid])}
    if t == "mesh":
        mid = int(model.geom_dataid[gid])
        va, nv = int(model.mesh_vertadr[mid]), int(model.mesh_vertnum[mid])
        fa, nf = int(model.mesh_faceadr[mid]), int(model.mesh_facenum[mid])
        rec["vertices"] = model.mesh_vert[va:va + nv].copy()
        rec["faces"] = model.mesh_face[fa:fa + nf].copy()
    return rec


def _shape_from_mj(rec: dict) -> Shape:
    t, sz = rec["type"], rec["size"]
    if t not in _MJ_KIND:
        raise CheckError(f"check_model: geom {rec['name']!r} is a {t}; heads must be sphere, capsule, cylinder, "
                         "ellipsoid, box or mesh geoms")
    kw: dict[str, Any] = {}
    if t == "sphere":
        kw["radius_m"] = sz[0]
    elif t in ("capsule", "cylinder"):
        kw.update(radius_m=sz[0], half_length_m=sz[1])
    elif t == "ellipsoid":
        kw["semi_axes_m"] = tuple(sz)
    elif t == "box":
        kw["half_extents_m"] = tuple(sz)
    elif t == "mesh":
        kw["vertices_m"] = rec["vertices"]
    return Shape(kind=t, pos_m=np.asarray(rec["pos"]), rot=quat_to_mat(rec["quat"]), name=rec["name"], **kw)


def _names(model, objtype, prefix: str = "") -> list[str]:
    """Names for an error message; unnamed objects as the report names them (``geom9``)."""
    mujoco = _mj()
    n = {mujoco.mjtObj.mjOBJ_BODY: model.nbody, mujoco.mjtObj.mjOBJ_GEOM: model.ngeom}[objtype]
    return [mujoco.mj_id2name(model, objtype, i) or (f"{prefix}{i}" if prefix else "") for i in range(n)]




def _mj_options(model) -> dict:
    mujoco = _mj()
    o = model.opt
    return {"timestep": float(o.timestep), "integrator": mujoco.mjtIntegrator(int(o.integrator)).name,
            "solver": mujoco.mjtSolver(int(o.solver)).name, "cone": mujoco.mjtCone(int(o.cone)).name,
            "iterations": int(o.iterations), "tolerance": float(o.tolerance), "impratio": float(o.impratio),
            "noslip_iterations": int(o.noslip_iterations), "enableflags": int(o.enableflags)}


def _find(model, objtype, name: str, prefix: str) -> int:
    """Id of the named object, or of the unnamed one the report calls ``<prefix><id>``."""
    mujoco = _mj()
    i = mujoco.mj_name2id(model, objtype, name)
    n = {mujoco.mjtObj.mjOBJ_BODY: model.nbody, mujoco.mjtObj.mjOBJ_GEOM: model.ngeom}[objtype]
    m = re.fullmatch(prefix + r"(\d+)", name)
    if i < 0 and m and int(m.group(1)) < n and not mujoco.mj_id2name(model, objtype, int(m.group(1))):
        i = int(m.group(1))
    return i


def _floor_pairs(model, gid: int) -> list[dict]:
    """Explicit ``<pair>`` contacts of geom ``gid`` with a world geom (the model's floor): their
    own solref/solimp/condim/friction/margin/gap override the geoms' (MuJoCo, pair element)."""
    mujoco = _mj()
    out = []
    for k in range(model.npair):
        g1, g2 = int(model.pair_geom1[k]), int(model.pair_geom2[k])
        if gid not in (g1, g2):
            continue
        other = g2 if g1 == gid else g1
        if int(model.geom_bodyid[other]) != 0:
            continue
        out.append({"index": k, "name": mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_PAIR, k) or f"pair{k}",
                    "partner": mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, other) or f"geom{other}",
                    "solref": model.pair_solref[k].tolist(), "solreffriction": model.pair_solreffriction[k].tolist(),
                    "solimp": model.pair_solimp[k].tolist(), "condim": int(model.pair_dim[k]),
                    "friction": model.pair_friction[k].tolist(), "margin": float(model.pair_margin[k]),
                    "gap": float(model.pair_gap[k])})
    return out


def _has_equiv_sphere(model, g: int) -> bool:
    mujoco = _mj()
    s = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, EQUIV_SPHERE)
    return s >= 0 and int(model.geom_bodyid[s]) == int(model.geom_bodyid[g])


def _collides(model, g: int) -> bool:
    return bool(model.geom_contype[g] or model.geom_conaffinity[g]) or bool(_floor_pairs(model, g))


def _fused_urdf_children(path: Path, model, link: str) -> list[str]:
    """URDF links joined to ``link`` through fixed joints (transitively) that MuJoCo's URDF
    reader fused into it (they are no body of the compiled model); their mass is in its body_mass."""
    import xml.etree.ElementTree as ET
    if path.suffix.lower() != ".urdf":
        return []
    try:
        root = ET.fromstring(path.read_bytes().replace(b"\0", b""))
    except ET.ParseError:
        return []
    mujoco = _mj()
    kids: dict[str, list[str]] = {}
    for j in root.iter("joint"):
        par, ch = j.find("parent"), j.find("child")
        if j.get("type") == "fixed" and par is not None and ch is not None:
            kids.setdefault(par.get("link"), []).append(ch.get("link"))
    out, todo = [], list(kids.get(link, []))
    while todo:
        c = todo.pop()
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, c) < 0:
            out.append(c)
            todo += kids.get(c, [])
    return out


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
        raise CheckError("check_model: give exactly one of --body NAME or --geom NAME")
    if body is not None:
        bid = _find(model, mujoco.mjtObj.mjOBJ_BODY, body, "body")
        if bid <= 0:
            if _urdf_link_fused_into_world(path, model, body):
                raise CheckError(f"check_model: link {body!r} of {path.name} was fused into the world by MuJoCo's "
                                 "URDF reader (a root link with no floating joint, or fixed to one); name a link "
                                 "below a moving joint, or use --engine pybullet")
            raise CheckError(f"check_model: no body {body!r} in {path.name}; bodies: "
                             f"{_list(_names(model, mujoco.mjtObj.mjOBJ_BODY, 'body')[1:])}")
        gids = [g for g in range(model.ngeom) if int(model.geom_bodyid[g]) == bid]
        coll = [g for g in gids if _collides(model, g)]
        if not coll:
            raise CheckError(f"check_model: body {body!r} in {path.name} has no collision geometry ({len(gids)} geoms, "
                             "none with contype/conaffinity != 0 or in a <pair> with a world geom); name the body or "
                             "geom that collides")
        name, selector = body, "body"
    else:
        gid = _find(model, mujoco.mjtObj.mjOBJ_GEOM, geom, "geom")
        if gid < 0:
            raise CheckError(f"check_model: no geom {geom!r} in {path.name}; geoms: "
                             f"{_list(_names(model, mujoco.mjtObj.mjOBJ_GEOM, 'geom'))}")
        if not _collides(model, gid) and not _has_equiv_sphere(model, gid):
            raise CheckError(f"check_model: geom {geom!r} in {path.name} has no collision geometry "
                             "(contype = conaffinity = 0 and no <pair> with a world geom); name a colliding geom")
        bid = int(model.geom_bodyid[gid])
        coll, name, selector = [gid], geom, "geom"
    mass_rec = _mj_geom_record(model, coll[0])
    sph = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, EQUIV_SPHERE)
    if sph >= 0 and int(model.geom_bodyid[sph]) == bid and selector == "geom":
        coll = [sph]     # a model patched by --apply: the equivalent sphere carries the head's contact
    records = [_mj_geom_record(model, g) for g in coll]
    notes: list[str] = []
    for r in records:
        pairs = _floor_pairs(model, r["id"])
        if pairs:
            r["pair"] = pairs[0]
            pr = pairs[0]
            notes.append(f"geom {r['name']!r} collides with the floor through <pair> {pr['name']!r} (with "
                         f"{pr['partner']!r}); the pair's own parameters govern and are used in the drop: solref "
                         f"{pr['solref']}, solimp {pr['solimp']}, condim {pr['condim']}, margin {pr['margin']:g}")
    shapes = [_shape_from_mj(r) for r in records]
    drop_rot = quat_to_mat(data.xquat[bid])
    bname = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, bid) or f"body{bid}"
    body_mass = float(model.body_mass[bid])
    if selector == "body":
        m0 = body_mass
        inertia, ipos, iquat = model.body_inertia[bid].copy(), model.body_ipos[bid].copy(), model.body_iquat[bid].copy()
        fused = _fused_urdf_children(path, model, body)
        src = (f"body_mass of body {body!r} (its own mass, children excluded"
               + (f"; MuJoCo fused its fixed-joint child link(s) {', '.join(fused)} into it, so their mass is "
                  "included" if fused else "") + ")")
        if fused:
            notes.append(f"MuJoCo's URDF reader fused the fixed-joint child link(s) {', '.join(fused)} into body "
                         f"{body!r}: its mass {m0:.4g} kg includes them (PyBullet keeps them as separate links)")
    else:
        m0, inertia, ipos, iquat, how = _geom_own_inertia(spec, mass_rec)
        src = f"geom {geom!r} alone ({how})"
        if how.startswith("density") and abs(math.log(max(m0, 1e-12) / max(body_mass, 1e-12))) > math.log(MASS_RATIO_WARN) \
                and body_mass > 0 and mass_kg is None:
            notes.append(f"implausible head mass: geom {geom!r} gets {m0:.4g} kg from {how}, while its body "
                         f"{bname!r} has {body_mass:.4g} kg (its <inertial>); pass --mass {body_mass:.4g} or "
                         f"--body {bname}")
    if mass_kg is not None:
        if not (mass_kg > 0 and math.isfinite(mass_kg)):
            raise CheckError(f"check_model: --mass {mass_kg!r} must be a finite number > 0 (kg)")
        if m0 > 1e-12:
            inertia = inertia * (mass_kg / m0)
        else:   # no mass of its own: the shape's inertia at uniform density, scaled to --mass
            m_geo, inertia, ipos, iquat = _geom_own_inertia(spec, records[0], shapes=records)[:4]
            inertia = inertia * mass_kg / m_geo
        notes.append(f"mass {mass_kg:g} kg from --mass (model gives {m0:.6g} kg); inertia scaled to it")
        m0, src = float(mass_kg), "--mass"
    if not m0 > 1e-9:
        raise CheckError(f"check_model: the {selector} {name!r} has no mass of its own in {path.name} (mass 0, as "
                         f"collision geoms often are); give --mass KG (its body {bname!r} has {body_mass:.4g} kg)")
    contact = {k: records[0][k] for k in ("solref", "solimp", "condim", "priority", "margin", "friction")}
    if records[0].get("pair"):
        contact = {k: records[0]["pair"][k] for k in ("solref", "solimp", "condim", "margin", "friction")}
        contact["pair"] = records[0]["pair"]["name"]
    return IsolatedHead("mujoco", path, selector, name, float(m0), src, np.asarray(inertia, float), np.asarray(ipos, float),
                        np.asarray(iquat, float), shapes, drop_rot, contact, _mj_options(model), records, notes,
                        body_name=bname, body_mass_kg=body_mass)


def _urdf_root_link(path: Path) -> str:
    """The URDF link that is no joint's child (its root)."""
    import xml.etree.ElementTree as ET
    try:
        root = ET.fromstring(Path(path).read_bytes().replace(b"\0", b""))
    except ET.ParseError:
        return "?"
    children = {c.get("link") for j in root.iter("joint") for c in j.findall("child")}
    return next((l.get("name") for l in root.iter("link") if l.get("name") not in children), "?")


def _urdf_link_fused_into_world(path: Path, model, link: str) -> bool:
    """A URDF link that is no body of the compiled model: the root link (MuJoCo adds no floating
    joint to a URDF) and anything fixed to it become part of the world."""
    import xml.etree.ElementTree as ET
    if path.suffix.lower() != ".urdf":
        return False
    try:
        root = ET.fromstring(path.read_bytes().replace(b"\0", b""))
    except ET.ParseError:
        return False
    return any(l.get("name") == link for l in root.iter("link"))


def _add_geom_copy(body, rec: dict, spec, with_mass: bool = False, density: float | None = None):
    mujoco = _mj()
    g = body.add_geom()
    g.name = rec["name"]
    g.type = getattr(mujoco.mjtGeom, f"mjGEOM_{rec['type'].upper()}")
    g.size = list(rec["size"])
    g.pos = list(rec["pos"])
    g.quat = list(rec["quat"])
    if rec["type"] == "mesh":
        mname = f"mesh_{rec['name']}"
        if spec.mesh(mname) is None:
            spec.add_mesh(name=mname, uservert=np.asarray(rec["vertices"]).ravel().tolist(),
                          userface=np.asarray(rec["faces"]).ravel().tolist())
        g.meshname = mname
    for k in ("friction", "solref", "solimp"):
        setattr(g, k, list(rec[k]))
    for k in ("solmix", "condim", "priority", "margin", "gap", "contype", "conaffinity"):
        setattr(g, k, rec[k])
    if density is not None:
        g.density = density
    elif with_mass:
        if rec.get("mass") is not None and math.isfinite(rec["mass"]):
            g.mass = rec["mass"]
        elif rec.get("density") is not None:
            g.density = rec["density"]
    return g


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


def _add_pair(spec, geom1: str, geom2: str, pr: dict):
    """A ``<pair>`` between two named geoms with the parameters of the record ``pr``."""
    p = spec.add_pair()
    p.geomname1, p.geomname2 = geom1, geom2
    p.condim = int(pr["condim"])
    for k in ("solref", "solreffriction", "solimp", "friction"):
        setattr(p, k, list(pr[k]))
    p.margin, p.gap = float(pr["margin"]), float(pr["gap"])
    return p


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
    t_c = t[i1 - 1] + (t[i1] - t[i1 - 1]) * (0 - x[i1 - 1]) / (x[i1] - x[i1 - 1]) if i1 > 0 else t[0]
    info = {"engine": "mujoco", "mujoco_version": mujoco.__version__, "timestep_s": timestep_s, "gap_m": gap_m,
            "v0_mps": v0, "z_touch_m": z_touch, "max_tilt_deg": float(tilt.max()), "tilt_deg": tilt.copy(), "rebounded": left_at is not None,
            "options": dict(head.options), "head_contact": dict(head.contact), "max_head_contacts": max_con,
            "force": "sum of mj_contactForce normal over head-plane contacts (vertical component)"}
    return Trajectory(t_s=t - t_c, x_m=x, v_mps=-vz, a_mps2=F / head.mass_kg, force_N=F, mass_kg=head.mass_kg,
                      engine="mujoco", scene=scene_name or f"{head.name}_{height_m:g}m", contact_gravity=True, info=info)


def isolated_effective_mass(head: IsolatedHead) -> float:
    """Effective mass (kg) of the isolated head's contact with the plane at touchdown (its
    reference-pose orientation, lowest point on the plane): ``1/(n^T J M^-1 J^T n)``; the
    head's mass when the lowest point is straight below its centre of mass."""
    from hertz_head_drop.engines.mujoco.hertz_contact import deepest_point, effective_mass
    mujoco = _mj()
    model, _ = build_mujoco_drop(head, 1e-4, 9.81, gap_m=0.0)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    _, p, _ = deepest_point(model, data, range(1, model.ngeom), 0)
    if uses_equivalent_sphere(head):   # --apply strikes the equivalent sphere: its contact point
        p = data.xpos[1] + data.xmat[1].reshape(3, 3) @ equivalent_contact_point(head, head.drop_rot)
    return effective_mass(model, data, 1, p)


def whole_strike_rot(wm) -> np.ndarray:
    """The head body's world rotation in the whole model's drop pose ``qpos_start``."""
    mujoco = _mj()
    d = mujoco.MjData(wm.model)
    d.qpos[:] = wm.qpos_start
    mujoco.mj_kinematics(wm.model, d)
    return d.xmat[wm.head_body_id].reshape(3, 3).copy()


def whole_effective_mass(wm, head: IsolatedHead | None = None) -> float:
    """Effective mass (kg) of the whole model's head contact at its touchdown pose ``qpos_start``
    (at the equivalent sphere's contact point when ``head`` is given and --apply uses one)."""
    from hertz_head_drop.engines.mujoco.hertz_contact import deepest_point, effective_mass
    mujoco = _mj()
    d = mujoco.MjData(wm.model)
    d.qpos[:] = wm.qpos_start
    mujoco.mj_forward(wm.model, d)
    _, p, g = deepest_point(wm.model, d, wm.head_geoms, wm.floor_id)
    b = int(wm.model.geom_bodyid[g])
    if head is not None and uses_equivalent_sphere(head):
        b = wm.head_body_id
        R = d.xmat[b].reshape(3, 3)
        p = d.xpos[b] + R @ equivalent_contact_point(head, R)
    return effective_mass(wm.model, d, b, p)


def calibrate_for_mass(params: dict, m_eff_kg: float) -> dict:
    """Re-calibrate an exported MuJoCo contact (its subject's k, heights, timestep and settings)
    on a free sphere whose mass is ``m_eff_kg`` (engines.mujoco.fit.calibrate). With
    ``diagexact`` the patched model then sees exactly that mass at the contact, so the law
    holds there without the compression-range drift of the S m/m' rescaling. An exported
    damping D keeps its per-unit-mass value (D' = D m/m_eff)."""
    from dataclasses import replace
    from hertz_head_drop.engines.mujoco.fit import calibrate
    from hertz_head_drop.scenes import EngineSettings, registry
    pp = params.get("parameters", {})
    st = EngineSettings(timestep_s=float(params["timestep_s"]),
                        **{k: pp[k] for k in ("integrator", "solver", "cone", "condim") if k in pp})
    heights = [float(h) for h in params["heights_m"]]
    sc = registry.drop(params["subject"], params.get("surface", "aluminium"), heights[0], settings=st)
    k = float(params.get("contact_stiffness_N_per_m1.5", sc.stiffness_N_per_m1p5))
    sc = sc.with_(head=replace(sc.head, mass_kg=float(m_eff_kg), stiffness_N_per_m1p5=k))
    cal = calibrate(sc, heights if len(heights) > 1 else None)
    D = float(params["solref"][1]) * float(params["mass_kg"]) / float(m_eff_kg)
    return {"solref": [float(cal.solref[0]), D], "solimp": [float(v) for v in cal.solimp],
            "calibrated_mass_kg": float(m_eff_kg), "converged": bool(cal.converged),
            "worst_err_pct": float(cal.worst_err_pct()), "tol_pct": cal.tol_pct, "heights_m": heights,
            "rollouts": cal.rollouts}


EQUIV_SPHERE = "hertz_head_drop_contact_sphere"
EQUIV_KINDS = ("mesh", "box")            # heads that touch a plane at several points
EQUIV_RADIUS_RANGE_M = (0.01, 0.5)       # a fitted radius outside this is not a head's; the subject's is used


def uses_equivalent_sphere(head: IsolatedHead) -> bool:
    """Whether ``--apply`` collides an equivalent sphere in place of the head's geoms."""
    return any(r["type"] in EQUIV_KINDS for r in head.records)


def equivalent_contact_point(head: IsolatedHead, strike_rot) -> np.ndarray:
    """Where (body frame, m) the equivalent sphere touches the plane at ``strike_rot``: the
    point its effective mass must be taken at (not the mesh's own lowest vertex)."""
    r, _, centre, up = _equivalent_geometry(head, strike_rot)
    return centre - r * up


def _equivalent_geometry(head: IsolatedHead, strike_rot) -> tuple[float, str, np.ndarray, np.ndarray]:
    """(radius m, where it came from, centre in the body frame m, body-frame up) of the sphere."""
    from hertz_head_drop.engines.head_geometry import lowest_point_body
    geo = lowest_point(head.shapes, strike_rot)
    r = float(geo["effective_radius_m"])
    lo, hi = EQUIV_RADIUS_RANGE_M
    why = "the effective radius at the impact point"
    p_low = lowest_point_body(head.shapes, strike_rot)
    up = np.asarray(strike_rot, float).T @ np.array([0.0, 0.0, 1.0])
    if math.isfinite(r) and lo <= r <= hi:
        centre = p_low + r * up
    else:
        # A flat face, edge or vertex: no curvature to take, and the point found (a vertex, or the
        # mean of a face's lowest vertices) is not where the face's contact force acts. The
        # stand-in sphere strikes under the centre of mass, at the lowest point's height (a face
        # landing flat pushes through the COM); at a corner off the COM it made an eccentric
        # impact the centred Hertz reference does not model (Menagerie g1 -24 %, op3 +17 % peak).
        com = np.asarray(head.ipos, float)
        r = 0.08
        centre = com + (float((p_low - com) @ up) + r) * up
        why = (f"0.08 m (the effective radius there, {float(geo['effective_radius_m']):.4g} m, is outside "
               f"{lo:g}-{hi:g} m: a flat face, edge or poor mesh fit), placed under the centre of mass at the "
               "lowest point's height")
    return r, why, centre, up


def _equivalent_sphere(head: IsolatedHead, spec, strike_rot) -> dict:
    """Add to the head body a sphere that touches the plane where the head does at the impact
    (head-body rotation ``strike_rot``), with the effective radius there
    (engines.head_geometry: 1/mean curvature), and take the head's mesh/box geoms out of
    collision: one head-plane contact, so the head's law is the contact's (a mesh or box makes
    several contacts, each with the full solref; they couple: excess ~ n/(1+(n-1)d))."""
    r, why, centre, _ = _equivalent_geometry(head, strike_rot)
    first = head.records[0]
    sbody = spec.bodies[int(_body_of(head))]
    g = sbody.add_geom()
    g.name = EQUIV_SPHERE
    g.type = _mj().mjtGeom.mjGEOM_SPHERE
    g.size = [r, 0, 0]
    g.pos = centre.tolist()
    g.mass = 0.0               # the head's mass and inertia stay the mesh's
    g.group = 3
    g.contype, g.conaffinity = first["contype"] or 1, first["conaffinity"] or 1
    g.friction = list(first["friction"])
    for rec in head.records:
        sg = spec.geom(rec["name"]) if rec["named"] else spec.geoms[rec["id"]]
        sg.contype, sg.conaffinity = 0, 0
    return {"geom": g, "radius_m": r, "radius_source": why, "centre_body_m": centre.tolist()}


def _body_of(head: IsolatedHead) -> int:
    return int(head.records[0]["body"])


def apply_mujoco(head: IsolatedHead, params: dict, out_path: Path, m_eff_kg: float | None = None,
                 impact: str = "isolated head", strike_rot=None) -> dict:
    """Patch the exported MuJoCo contact into the head geoms of the user's model and write it.

    The contact is re-calibrated on a free sphere of mass ``m_eff_kg`` (the effective mass the
    head contact sees at the impact configuration, :func:`isolated_effective_mass` or
    :func:`whole_effective_mass`; default the head's mass) and ``<flag diagexact="enable"/>``
    is set, so that MuJoCo's force ``m_eff d (K d x + B xdot + g)`` uses that exact mass
    (contact-facts: F/(k x^1.5) 0.996-1.011 on free and articulated heads). The patched file
    states the mass in a comment and in ``<custom><numeric name="hertz_head_drop_m_eff_kg">``.
    Head geoms also get condim, a priority above every other geom, margin/gap 0, and the
    model the tuned timestep."""
    mujoco = _mj()
    spec, model = load_mujoco_spec(head.model_path)
    m_cal = float(params["mass_kg"])  # load_params checked it
    m_eff = float(head.mass_kg if m_eff_kg is None else m_eff_kg)
    recal = calibrate_for_mass(params, m_eff)
    solref, solimp = recal["solref"], recal["solimp"]
    condim = int(params.get("parameters", {}).get("condim", 1))
    priority = int(max(model.geom_priority.max(initial=0), 0)) + 1
    names = [r["name"] for r in head.records]
    sphere = None
    if uses_equivalent_sphere(head):
        sphere = _equivalent_sphere(head, spec, head.drop_rot if strike_rot is None else strike_rot)
        names = [EQUIV_SPHERE]
    for rec in ([] if sphere else head.records):
        # unnamed geom: the n-th geom of the spec (the compiler keeps the spec's order)
        g = spec.geom(rec["name"]) if rec["named"] else spec.geoms[rec["id"]]
        g.solref, g.solimp, g.condim, g.priority, g.margin, g.gap = solref, solimp, condim, priority, 0.0, 0.0
    if sphere:
        g = sphere["geom"]
        g.solref, g.solimp, g.condim, g.priority, g.margin, g.gap = solref, solimp, condim, priority, 0.0, 0.0
    pairs = []
    for pr in spec.pairs:   # an explicit <pair> overrides its geoms' parameters: patch it too
        if pr.geomname1 in names or pr.geomname2 in names:
            pr.solref, pr.solimp, pr.condim, pr.margin, pr.gap = solref, solimp, condim, 0.0, 0.0
            pairs.append(pr.name or f"{pr.geomname1}-{pr.geomname2}")
    spec.option.enableflags |= int(mujoco.mjtEnableBit.mjENBL_DIAGEXACT)
    for nm, val in (("hertz_head_drop_m_eff_kg", m_eff), ("hertz_head_drop_k_N_per_m1p5",
                                                          float(params["contact_stiffness_N_per_m1.5"]))):
        old = spec.numeric(nm) if hasattr(spec, "numeric") else None
        if old is not None:
            spec.delete(old)
        spec.add_numeric(name=nm, data=[val], size=1)
    # the exported contact holds only at the timestep it was tuned at: the patched model gets it
    dt_model, dt_tuned = float(spec.option.timestep), params.get("timestep_s")
    if dt_tuned is not None and not math.isclose(dt_model, float(dt_tuned), rel_tol=1e-9):
        spec.option.timestep = float(dt_tuned)
    base = head.model_path.resolve().parent
    for attr in ("meshdir", "texturedir"):
        cur = getattr(spec, attr) or ""
        setattr(spec, attr, str((base / cur).resolve()) + os.sep)
    from hertz_head_drop.io import write_text
    try:
        xml = spec.to_xml()
    except Exception as e:
        raise CheckError(f"check_model: could not write the patched model: {_one_line(e)}") from None
    comment = (f"<!-- patched by compare/check_model.py for the {impact} impact: the head contact sees an "
               f"effective mass of {m_eff:.6g} kg there; geoms {', '.join(names)} get solref {solref}, solimp "
               f"{solimp} (re-calibrated on a free sphere of {m_eff:.6g} kg; exported {params['solref']} for "
               f"{m_cal:g} kg), condim {condim}, priority {priority}, margin 0, gap 0; flag diagexact enabled (a "
               f"global option: every contact uses its exact effective mass); option timestep {dt_model:g} -> "
               f"{float(spec.option.timestep):g} s (the contact holds only at the tuned timestep). For another "
               "effective mass or a changing one, use engines.mujoco.hertz_contact.MassScaledContact -->\n")
    if sphere:
        comment = comment.replace(" -->\n", f"; the head's {', '.join(r['name'] for r in head.records)} stop "
                                  f"colliding and a sphere {EQUIV_SPHERE} of radius {sphere['radius_m']:.5g} m "
                                  f"({sphere['radius_source']}) at {[round(v, 6) for v in sphere['centre_body_m']]} in "
                                  "the head body carries the contact: one head-plane contact, the head's own law -->\n")
    if pairs:
        comment = comment.replace(" -->\n", f"; <pair> {', '.join(pairs)} patched the same (a pair's own "
                                  "parameters override its geoms') -->\n")
    write_text(out_path, comment + xml)
    return {"file": str(out_path), "impact": impact, "geoms": names, "pairs": pairs,
            "equivalent_sphere": ({k: v for k, v in sphere.items() if k != "geom"} | {"replaces": [r["name"] for r in head.records]}
                                  if sphere else None), "solref": solref, "solimp": solimp,
            "condim": condim, "priority": priority, "margin": 0.0, "gap": 0.0, "diagexact": True,
            "effective_mass_kg": m_eff, "head_mass_kg": head.mass_kg, "exported_solref": list(params["solref"]),
            "exported_mass_kg": m_cal, "mass_rule": "re-calibrated on a free sphere of the effective mass, diagexact",
            "recalibration": recal,
            "exported_timestep_s": params.get("timestep_s"), "model_timestep_s": dt_model,
            "patched_timestep_s": float(spec.option.timestep)}


# ---------------------------------------------------------------------------------------
# MuJoCo: the whole model dropped with the head leading
# ---------------------------------------------------------------------------------------
WHOLE_MODEL_FLOOR = "check_whole_model_floor"




@dataclass
class WholeModel:
    """The user's full MuJoCo model, ready to drop with the head leading."""

    model: Any
    head_body_id: int
    head_body: str
    root_body: str
    root_id: int
    head_geoms: list[int]
    floor_id: int
    qpos_start: np.ndarray          # head-leading pose, lowest head point at z = gap
    free_dof: int                   # qvel address of the root free joint
    head_point_local: np.ndarray    # the measured point (head COM) in the head body frame
    head_mass_kg: float             # the isolated head's mass (IsolatedHead.mass_kg)
    head_body_mass_kg: float        # mass of the body owning the head geoms
    total_mass_kg: float            # the whole model (root subtree)
    rotation_deg: float
    gap_m: float
    notes: list[str] = field(default_factory=list)


def prepare_whole_model(head: IsolatedHead, timestep_s: float, gravity_mps2: float, gap_m: float = GAP_M,
                        reference: bool = False) -> WholeModel:
    """Load the user's whole model with MjSpec, free its root body (a free joint is added if
    it has none), turn it rigidly (minimal rotation about its COM in the reference pose qpos0)
    so that the direction from the whole model's COM to the head's COM points straight down,
    and place it with the head's lowest point ``gap_m`` above a plane like the isolated drop's.
    World geoms and other top-level bodies stop colliding; actuators are disabled.
    ``reference=True``: the native contact between the head body and the world is excluded,
    for the exact force-law reference (:class:`engines.mujoco.hertz_contact.HertzForce`)."""
    mujoco = _mj()
    if head.engine != "mujoco":
        raise CheckError("check_model: --whole-model is MuJoCo only; use --engine mujoco with an MJCF model")
    spec, model = load_mujoco_spec(head.model_path)
    notes: list[str] = []
    gids = [int(r["id"]) for r in head.records]
    bid = int(model.geom_bodyid[gids[0]])
    if bid == 0:
        raise CheckError("check_model: --whole-model: the head geoms belong to the world body; nothing can fall")
    root = bid
    while int(model.body_parentid[root]) != 0:
        root = int(model.body_parentid[root])
    sroot = spec.bodies[root]
    root_name = sroot.name or f"body{root}"
    bname = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, bid) or f"body{bid}"
    head_names = []
    for k, r in enumerate(head.records):   # name the head geoms so they can be found after recompiling
        sg = spec.geom(r["name"]) if r["named"] else spec.geoms[r["id"]]
        if not r["named"]:
            sg.name = f"check_head_geom{k}"
        head_names.append(sg.name)
    for i, sg in enumerate(spec.geoms):   # the other unnamed geoms by their index in the user's model (a floor
        if not sg.name:                   # added to the world below would shift every later index by one)
            sg.name = f"geom#{i}"
    jtypes = [int(model.jnt_type[j]) for j in range(model.njnt) if int(model.jnt_bodyid[j]) == root]
    if jtypes and jtypes != [int(mujoco.mjtJoint.mjJNT_FREE)] and head.model_path.suffix.lower() == ".urdf":
        fused = _urdf_root_link(head.model_path)
        raise CheckError(f"check_model: --whole-model: MuJoCo's URDF reader fused the URDF root link {fused!r} into the "
                         f"world (a URDF root has no floating joint), so body {root_name!r} hangs from the world by its "
                         f"joint and the model cannot fall as a whole; join {fused!r} to a dummy root link by a joint of "
                         "type floating, or convert the model to MJCF with a <freejoint/> in its root body")
    if jtypes and jtypes != [int(mujoco.mjtJoint.mjJNT_FREE)]:
        raise CheckError(f"check_model: --whole-model: the root body {root_name!r} has its own non-free joints "
                         f"({len(jtypes)}); it needs a free joint or none (one is then added)")
    if not jtypes:
        sroot.add_freejoint(name="check_whole_model_free")
        notes.append(f"whole_model: the root body {root_name!r} had no free joint; one was added")
    # everything that is not the head's own tree stops colliding (the plane below is the only floor)
    off = [g for g in spec.worldbody.geoms if g.contype or g.conaffinity]
    for g in off:
        g.contype, g.conaffinity = 0, 0
    if off:
        notes.append("whole_model: the model's own world geoms stop colliding ("
                     + ", ".join(g.name or "unnamed" for g in off) + "); the drop uses its own plane")
    others = [b for i, b in enumerate(spec.bodies) if i > 0 and model.body_parentid[i] == 0 and i != root]
    for b in others:
        for g in b.find_all(mujoco.mjtObj.mjOBJ_GEOM):
            g.contype, g.conaffinity = 0, 0
    if others:
        notes.append("whole_model: other top-level bodies kept but not colliding: "
                     + ", ".join(b.name or "unnamed" for b in others))
    off_names = {g.name for g in spec.worldbody.geoms if g.name}   # pairs count even with contype 0
    remake = []
    for p in list(spec.pairs):
        if p.geomname1 in off_names or p.geomname2 in off_names:
            own = p.geomname2 if p.geomname1 in off_names else p.geomname1
            if own in head_names:   # the head's own pair with the model's floor: re-made with the drop's plane
                remake.append((own, {"condim": p.condim, "solref": list(p.solref), "solimp": list(p.solimp),
                                     "solreffriction": list(p.solreffriction), "friction": list(p.friction),
                                     "margin": p.margin, "gap": p.gap}))
            spec.delete(p)
    if not reference:   # (an <exclude> does not stop an explicit pair: the reference gets none)
        for own, pr in remake:
            _add_pair(spec, own, WHOLE_MODEL_FLOOR, pr)
    if remake:
        notes.append("whole_model: the head's <pair> with the model's floor re-made with the drop's plane ("
                     + ", ".join(o for o, _ in remake) + ")" + (" (left out of the force-law reference)"
                                                                 if reference else ""))
    add_default_plane(spec, WHOLE_MODEL_FLOOR)   # MuJoCo's built-in geom defaults, as the isolated drop's plane
    spec.option.timestep = float(timestep_s)
    spec.option.gravity = [0.0, 0.0, -gravity_mps2]
    if reference:
        from hertz_head_drop.engines.mujoco.hertz_contact import exclude_head_floor
        exclude_head_floor(spec, spec.bodies[bid].name or _name_body(spec.bodies[bid], bid))
    if model.nu:
        spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_ACTUATION)
        notes.append(f"whole_model: {model.nu} actuator(s) passive (actuation disabled: no motor force, no servo bias)")
    try:
        m = spec.compile()
    except Exception as e:
        raise CheckError(f"check_model: --whole-model: the freed model does not compile: {_one_line(e)}") from None
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    jfree = next(j for j in range(m.njnt) if int(m.jnt_bodyid[j]) == root)
    qa, va = int(m.jnt_qposadr[jfree]), int(m.jnt_dofadr[jfree])
    lim = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint{j}" for j in range(m.njnt)
           if m.jnt_limited[j] and m.jnt_type[j] in (2, 3)
           and not (m.jnt_range[j, 0] <= m.qpos0[m.jnt_qposadr[j]] <= m.jnt_range[j, 1])]
    if lim:
        notes.append("whole_model: joint(s) outside their range in the reference pose qpos0 (their limits act from "
                     "the start): " + ", ".join(lim))
    com = d.subtree_com[root].copy()
    Rh0 = d.xmat[bid].reshape(3, 3).copy()
    c_head = d.xpos[bid] + Rh0 @ head.ipos
    dvec = c_head - com
    if head.site:   # --impact-site: that point of the head strikes, the body turned to bring it down
        R = rotation_onto(Rh0 @ np.asarray(head.site["direction_head_frame"], float), np.array([0.0, 0.0, -1.0]))
        notes.append(f"whole_model: turned so that the impact site ({head.site['site']}) strikes, not head-leading "
                     "along the line from the centre of mass")
    elif np.linalg.norm(dvec) < 1e-9:
        # the head's centre is the whole model's (a free head): no head-leading direction, keep the pose
        R = np.eye(3)
        notes.append("whole_model: the head's centre is the whole model's centre of mass; dropped in its "
                     "reference pose")
    else:
        R = rotation_onto(dvec, np.array([0.0, 0.0, -1.0]))
    rot_deg = math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(R) - 1) / 2))))
    z_low = lowest_point(head.shapes, R @ Rh0)["z_lowest_m"]
    p_h = com + R @ (d.xpos[bid] - com)
    shift = np.array([-com[0], -com[1], gap_m - (p_h[2] + z_low)])
    qpos = m.qpos0.copy()
    qpos[qa:qa + 3] = com + R @ (d.xpos[root] - com) + shift
    qpos[qa + 3:qa + 7] = mat_to_quat(R @ d.xmat[root].reshape(3, 3))
    floor_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, WHOLE_MODEL_FLOOR)
    gids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, n) for n in head_names]
    return WholeModel(m, bid, bname, root_name, root, gids, floor_id, qpos, va, np.asarray(head.ipos, float).copy(),
                      head.mass_kg, float(m.body_mass[bid]), float(m.body_subtreemass[root]), rot_deg, gap_m, notes)


def add_default_plane(spec, name: str):
    """A plane geom in the world with MuJoCo's built-in geom defaults (not the model's classes)."""
    mujoco = _mj()
    ref = mujoco.MjSpec().worldbody.add_geom()
    fl = spec.worldbody.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[5, 5, 0.1])
    for k in ("contype", "conaffinity", "condim", "priority", "solmix", "margin", "gap"):
        setattr(fl, k, getattr(ref, k))
    for k in ("friction", "solref", "solimp"):
        setattr(fl, k, list(getattr(ref, k)))
    fl.material = ""
    return fl


def _name_body(sbody, bid: int) -> str:
    sbody.name = f"check_whole_model_body{bid}"
    return sbody.name


def simulate_whole_mujoco(wm: WholeModel, height_m: float, gravity_mps2: float, duration_s: float,
                          scene_name: str = "", hertz_k: float | None = None) -> tuple[Trajectory, dict]:
    """Drop the whole model, head leading, so the head touches down at v0 = sqrt(2 g h).

    Measured: the contact force on the head geoms (sum of mj_contactForce normal, vertical
    component, over head-plane contacts), the vertical position and velocity of the head's
    COM point on the body owning the head geoms (``mj_jac`` times qvel), its acceleration
    ``dvz/dt + g`` (what a head accelerometer reads), and any other geom's contact with the
    plane. Returns the head-contact Trajectory (a = measured acceleration, F = contact force,
    x = the head's penetration into the plane, ``-mj_geomDistance`` of its deepest geom) and a
    dict with the effective mass and the most head-plane contacts at once.

    ``hertz_k``: the exact force-law reference: the model must come from
    ``prepare_whole_model(..., reference=True)``; F = k x^1.5 is applied at the head's deepest
    point (:class:`engines.mujoco.hertz_contact.HertzForce`) instead of the native contact."""
    from hertz_head_drop.engines.mujoco.hertz_contact import HertzForce, deepest_point
    mujoco = _mj()
    m, g = wm.model, gravity_mps2
    dt = float(m.opt.timestep)
    d = mujoco.MjData(m)
    d.qpos[:] = wm.qpos_start
    v0 = math.sqrt(2 * g * height_m)
    v2 = v0 * v0 - 2 * g * wm.gap_m
    if v2 <= 0:
        raise CheckError(f"check_model: drop height {height_m} m is below the start gap {wm.gap_m} m")
    d.qvel[:] = 0.0
    d.qvel[wm.free_dof + 2] = -math.sqrt(v2)
    head = set(wm.head_geoms)
    fl = wm.floor_id
    t_gap = (math.sqrt(v2 + 2 * g * wm.gap_m) - math.sqrt(v2)) / g
    n_max = int(math.ceil((t_gap + duration_s) / dt)) + 1
    t, z, vz, F, Fo, tilt, vc = (np.zeros(n_max) for _ in range(7))
    jacp = np.zeros((3, m.nv))
    f6 = np.zeros(6)
    other: dict[str, float] = {}
    other_t: list[float] = []
    n_used, left_at = n_max, None
    z_touch = None
    law = HertzForce(m, wm.head_body_id, wm.head_geoms, fl, hertz_k) if hertz_k is not None else None
    pen = np.zeros(n_max)
    ncon = np.zeros(n_max, int)
    for i in range(n_max):
        if law is not None:
            law.apply(d)
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        p = d.xpos[wm.head_body_id] + d.xmat[wm.head_body_id].reshape(3, 3) @ wm.head_point_local
        mujoco.mj_jac(m, d, jacp, None, p, wm.head_body_id)
        t[i], z[i], vz[i] = d.time, p[2], float(jacp[2] @ d.qvel)
        if z_touch is None:
            z_touch, q0 = z[0] - wm.gap_m, d.xquat[wm.head_body_id].copy()
        tilt[i] = tilt_deg(d.xquat[wm.head_body_id], q0)
        pen[i] = -deepest_point(m, d, wm.head_geoms, fl)[0]
        mujoco.mj_comVel(m, d)
        mujoco.mj_subtreeVel(m, d)
        vc[i] = d.subtree_linvel[wm.root_id, 2]
        mujoco.mj_step(m, d)
        f, fo = 0.0, 0.0
        for c in range(d.ncon):
            con = d.contact[c]
            if fl not in (con.geom1, con.geom2):
                continue
            o = con.geom2 if con.geom1 == fl else con.geom1
            mujoco.mj_contactForce(m, d, c, f6)
            fn = abs(f6[0]) * abs(con.frame[2])
            if o in head:
                f += fn
                ncon[i] += 1
            elif fn > 0:
                fo += fn
                nm = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, o) or f"geom{o}"
                other[nm] = max(other.get(nm, 0.0), fn)
                other_t.append(float(t[i]))
        if law is not None:
            f = law.force_N
            ncon[i] = int(f > 0)
        F[i], Fo[i] = f, fo
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            raise EngineError(f"mujoco: the whole-model drop from {height_m} m went non-finite at t={d.time:.4g} s")
        if left_at is None and i > 0 and not pen[i] > 0 and vz[i] > 0 and F[:i + 1].max() > 0 and F[i] == 0:
            left_at = i
        if left_at is not None and i >= left_at + STEPS_AFTER_REBOUND:
            n_used = i + 1
            break
    t, z, vz, F, Fo, tilt, vc, pen, ncon = (a_[:n_used] for a_ in (t, z, vz, F, Fo, tilt, vc, pen, ncon))
    x = np.where(np.isfinite(pen), pen, -wm.gap_m)
    a = np.zeros_like(t)
    a[:-1] = np.diff(vz) / dt + g         # forward difference: the force at state i changes v_i to v_i+1
    a[-1] = a[-2]
    inside = x > 0
    if not inside.any():
        raise EngineError(f"mujoco: the whole model's head {wm.head_body!r} never reached the plane")
    i1 = int(np.argmax(inside))
    t_c = t[i1 - 1] + (t[i1] - t[i1 - 1]) * (0 - x[i1 - 1]) / (x[i1] - x[i1 - 1]) if i1 > 0 else t[0]
    # the head's force pulse: from its first contact force to the first step without one
    j0 = int(np.argmax(F > 0)) if (F > 0).any() else 0
    after = np.flatnonzero(F[j0:] <= 0)
    j1 = j0 + int(after[0]) if len(after) else len(F) - 1
    separated = bool(len(after))
    impulse = float(np.sum(F[j0:j1]) * dt)
    dv = float(vz[j1] - vz[j0]) + g * (t[j1] - t[j0])     # gravity's share taken out: the accelerometer's change
    m_eff = impulse / dv if dv > 0 else math.nan
    dv_com = float(vc[j1] - vc[j0]) + g * (t[j1] - t[j0])
    # loading phase: from the first contact force to the head's stop (its vertical velocity first >= 0)
    up = np.flatnonzero(vz[j0:] >= 0)
    js = j0 + int(up[0]) if len(up) else j1
    imp_l = float(np.sum(F[j0:js]) * dt)
    dv_l = float(vz[js] - vz[j0]) + g * (t[js] - t[j0])
    m_eff_l = imp_l / dv_l if dv_l > 0 else math.nan
    ipk = int(np.argmax(F))
    m_pk = float(F[ipk] / a[ipk]) if a[ipk] > 0 else math.nan   # F / a at the force peak (instantaneous)
    t_lo, t_hi = t[j0], t[j1]
    during = [tt for tt in other_t if t_lo <= tt <= t_hi]
    eff = {"m_eff_kg": m_eff, "impulse_Ns": impulse, "delta_v_mps": dv, "pulse_start_ms": (t_lo - t_c) * 1e3,
           "pulse_end_ms": (t_hi - t_c) * 1e3, "head_separated": separated,
           "delta_v_com_mps": dv_com, "mass_at_peak_force_kg": m_pk,
           "momentum_mass_kg": impulse / dv_com if dv_com > 0 else math.nan,
           "m_eff_loading_kg": m_eff_l, "impulse_loading_Ns": imp_l, "delta_v_loading_mps": dv_l,
           "head_stop_ms": (t[js] - t_c) * 1e3,
           "other_geom_contact": bool(during), "other_geoms": sorted(other),
           "other_contact_first_ms": (min(other_t) - t_c) * 1e3 if other_t else math.nan,
           "other_force_max_N": float(Fo.max()) if len(Fo) else 0.0,
           "head_mass_kg": wm.head_mass_kg, "head_body_mass_kg": wm.head_body_mass_kg,
           "total_mass_kg": wm.total_mass_kg, "max_head_contacts": int(ncon.max(initial=0)),
           "contact": "exact force law k x^1.5 (reference)" if law is not None else "native (MuJoCo soft contact)"}
    info = {"engine": "mujoco", "mujoco_version": mujoco.__version__, "timestep_s": dt, "gap_m": wm.gap_m,
            "v0_mps": v0, "z_touch_m": float(z_touch), "max_tilt_deg": float(tilt.max()), "tilt_deg": tilt.copy(), "rebounded": left_at is not None,
            "protocol": "whole model, head leading", "measured_body": wm.head_body,
            "force": ("F = k x^1.5 applied through qfrc_applied (exact force-law reference)" if law is not None
                      else "sum of mj_contactForce normal over head-plane contacts (vertical component)"),
            "compression": "the head's penetration, -mj_geomDistance of its deepest geom to the plane",
            "max_head_contacts": int(ncon.max(initial=0)),
            "acceleration": "d(vz)/dt + g of the head's COM point on its body (forward difference of mj_jac qvel)"}
    tr = Trajectory(t_s=t - t_c, x_m=x, v_mps=-vz, a_mps2=a, force_N=F, mass_kg=wm.head_mass_kg, engine="mujoco",
                    scene=scene_name or f"{wm.head_body}_whole_{height_m:g}m", contact_gravity=True, info=info)
    return tr, eff
