"""MuJoCo side of check_model: a user's model file and the parts of it the check reads.

Parse and compile (a URDF with its ``package://`` paths resolved), geom records and the
:class:`engines.head_geometry.Shape` each becomes, objects found by name or by the names the
report gives unnamed ones (``body7``, ``geom9``), explicit ``<pair>`` contacts with a world
geom, the URDF links MuJoCo's reader fuses, and the spec edits the drops share (a geom's
copy, a pair, a plane with MuJoCo's built-in defaults). Lengths m, masses kg.
"""
from __future__ import annotations

import math
import re
from pathlib import Path
from typing import Any

import numpy as np

from hertz_head_drop.engines.head_geometry import Shape, quat_to_mat
from hertz_head_drop.engines.user_model import CheckError, _one_line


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
                "MuJoCo does not): define the missing asset, or convert the model to URDF and use engine=pybullet")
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


def _add_pair(spec, geom1: str, geom2: str, pr: dict):
    """A ``<pair>`` between two named geoms with the parameters of the record ``pr``."""
    p = spec.add_pair()
    p.geomname1, p.geomname2 = geom1, geom2
    p.condim = int(pr["condim"])
    for k in ("solref", "solreffriction", "solimp", "friction"):
        setattr(p, k, list(pr[k]))
    p.margin, p.gap = float(pr["margin"]), float(pr["gap"])
    return p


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
