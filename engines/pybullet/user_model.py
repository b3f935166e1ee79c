"""PyBullet side of check_model: isolate a user's URDF head link, drop it, patch it.

The link's collision shapes (``getCollisionShapeData``) and dynamics
(``getDynamicsInfo``: mass, local inertia, contactStiffness/Damping) become a new
multibody on a rigid plane; start at touchdown with ``vz = -v0``; acceleration from the
base velocity per step (as in ``engines.pybullet.drop``).
"""
from __future__ import annotations

import math
import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np

from hertz_head_drop.engines.head_geometry import Shape, mat_to_quat, quat_to_mat, tilt_deg
from hertz_head_drop.engines.user_model import CheckError, IsolatedHead, _list, _one_line
from hertz_head_drop.engines.base import STEPS_AFTER_REBOUND, EngineError, Trajectory
from hertz_head_drop.engines.metrics import _crossing

# ---------------------------------------------------------------------------------------
# PyBullet
# ---------------------------------------------------------------------------------------
# no cylinder: PyBullet loads a URDF <cylinder> as a convex mesh (type 5) unless the loader is given
# URDF_USE_IMPLICIT_CYLINDER, which the user's own simulation does not use by default, so type 4 never comes
_PB_KIND = {2: "sphere", 3: "box", 5: "mesh", 7: "capsule"}


class _Client:
    def __init__(self):
        from hertz_head_drop.engines.pybullet.quiet import import_pybullet
        p = import_pybullet()
        self.p = p
        self.cid = p.connect(p.DIRECT)
        if self.cid < 0:
            raise EngineError("pybullet: could not connect a DIRECT client")

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        try:
            self.p.disconnect(self.cid)
        except Exception:
            pass


def _pb_load(cl: _Client, path: Path, package_roots=None) -> list[int]:
    """Load the URDF; one with ``package://`` paths is loaded from a resolved copy in a
    temporary directory (engines.user_model.read_urdf_resolved)."""
    import tempfile
    from hertz_head_drop.engines.user_model import read_urdf_resolved, uses_packages
    p = cl.p
    suffix = path.suffix.lower()
    if suffix != ".urdf":
        raise CheckError(f"check_model: engine=pybullet reads URDF here, not {path.name}; use engine=mujoco "
                         "for MJCF (PyBullet's getCollisionShapeData crashes on compound MJCF bodies)")
    load = path
    with tempfile.TemporaryDirectory() as tmp:
        if uses_packages(path):
            load = Path(tmp) / path.name
            load.write_text(read_urdf_resolved(path, package_roots, for_mujoco=False))
        from hertz_head_drop.engines.pybullet.quiet import silenced
        try:
            with silenced():  # urdfdom / b3Warning lines
                return [p.loadURDF(str(load), flags=p.URDF_USE_INERTIA_FROM_FILE, useFixedBase=False,
                                   physicsClientId=cl.cid)]
        except Exception as e:
            raise CheckError(f"check_model: PyBullet could not load {path.name}: {_one_line(e)} "
                             "(check that it is valid URDF and its meshes exist)") from None


def _shapes(shapes_raw, body: str) -> tuple[list[Shape], list[dict]]:
    """The link's collision shapes (``getCollisionShapeData`` rows) as :class:`Shape` in the
    body frame, and as records to rebuild them; CheckError for a mesh or an unsupported type."""
    shapes: list[Shape] = []
    recs = []
    for k, s in enumerate(shapes_raw):
        gtype, dims, lpos, lorn = s[2], s[3], s[5], s[6]
        if gtype not in _PB_KIND or gtype == 5:
            what = "mesh; PyBullet also loads a URDF <cylinder> as a mesh" if gtype == 5 else "unsupported"
            raise CheckError(f"check_model: link {body!r} has a collision shape of PyBullet type {gtype} "
                             f"({what}); PyBullet heads must be sphere, box or capsule here "
                             "(use engine=mujoco for meshes and cylinders)")
        kind = _PB_KIND[gtype]
        rot = quat_to_mat([lorn[3], lorn[0], lorn[1], lorn[2]])
        kw: dict[str, Any] = {}
        if kind == "sphere":
            kw["radius_m"] = dims[0]
        elif kind == "capsule":
            kw.update(radius_m=dims[1], half_length_m=dims[0] / 2)
        elif kind == "box":
            kw["half_extents_m"] = tuple(d / 2 for d in dims)
        shapes.append(Shape(kind=kind, pos_m=np.asarray(lpos, float), rot=rot, name=f"{body}[{k}]", **kw))
        recs.append({"type": kind, "dims": list(dims), "pos": list(lpos), "orn_xyzw": list(lorn)})
    return shapes, recs

def isolate_pybullet(path, body: str | None = None, geom: str | None = None, mass_kg: float | None = None,
                     package_roots=None) -> IsolatedHead:
    from hertz_head_drop.engines.user_model import check_model_file
    path = check_model_file(path, "PyBullet")
    if geom is not None or body is None:
        raise CheckError("check_model: engine=pybullet takes body=LINK (the head link); geom=... is MuJoCo only")
    with _Client() as cl:
        p, cid = cl.p, cl.cid
        (b,) = _pb_load(cl, path, package_roots)
        links = {p.getBodyInfo(b, physicsClientId=cid)[0].decode(): -1}
        for j in range(p.getNumJoints(b, physicsClientId=cid)):
            links[p.getJointInfo(b, j, physicsClientId=cid)[12].decode()] = j
        if body not in links:
            raise CheckError(f"check_model: no link {body!r} in {path.name}; links: {_list(list(links))}")
        li = links[body]
        shapes_raw = p.getCollisionShapeData(b, li, physicsClientId=cid)
        dyn = p.getDynamicsInfo(b, li, physicsClientId=cid)
        if li == -1:
            pos, orn = p.getBasePositionAndOrientation(b, physicsClientId=cid)
        else:
            pos, orn = p.getLinkState(b, li, physicsClientId=cid)[:2]   # COM frame in world
    shapes, recs = _shapes(shapes_raw, body)
    if not shapes:
        raise CheckError(f"check_model: link {body!r} in {path.name} has no collision geometry; name the link "
                         "that has a <collision> element")
    m0 = float(dyn[0])
    inertia = np.asarray(dyn[2], float)
    notes = []
    src = f"getDynamicsInfo mass of link {body!r} (URDF <inertial>)"
    if mass_kg is not None:
        if not (mass_kg > 0 and math.isfinite(mass_kg)):
            raise CheckError(f"check_model: mass_kg={mass_kg!r} must be a finite number > 0 (kg)")
        inertia = inertia * (mass_kg / m0) if m0 > 0 else inertia
        notes.append(f"mass {mass_kg:g} kg from mass_kg=... (model gives {m0:.6g} kg)")
        m0, src = float(mass_kg), "--mass"
    if not m0 > 1e-9:
        raise CheckError(f"check_model: link {body!r} has no mass of its own in {path.name}; give mass_kg=KG")
    contact = {"contactStiffness": float(dyn[9]), "contactDamping": float(dyn[8]), "lateralFriction": float(dyn[1]),
               "restitution": float(dyn[5])}
    if contact["contactStiffness"] < 0:
        notes.append("the link sets no contactStiffness: Bullet's default rigid (ERP/CFM) contact governs")
    drop_rot = quat_to_mat([orn[3], orn[0], orn[1], orn[2]])
    return IsolatedHead("pybullet", path, "body", body, m0, src, inertia, np.zeros(3), np.array([1.0, 0, 0, 0]),
                        shapes, drop_rot, contact, {"link_index": li, "package_roots": package_roots}, recs, notes,
                        body_name=body, body_mass_kg=float(dyn[0]))


def _build_head(cl: _Client, head: IsolatedHead, contact: dict, timestep_s: float, g: float,
                z_touch: float, v0: float) -> tuple[int, list[float]]:
    """The scene in client ``cl``: rigid plane, the head's shapes as one multibody with its mass,
    inertia and contact, at touchdown (lowest point on the plane) moving down at v0; returns the
    body and its start orientation (xyzw)."""
    from hertz_head_drop.engines.pybullet.drop import PLANE_STIFFNESS
    p, cid = cl.p, cl.cid
    p.setGravity(0, 0, -g, physicsClientId=cid)
    p.setPhysicsEngineParameter(fixedTimeStep=float(timestep_s), numSubSteps=0, contactSlop=0.0, physicsClientId=cid)
    plane = p.createMultiBody(0, p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid), physicsClientId=cid)
    p.changeDynamics(plane, -1, contactStiffness=PLANE_STIFFNESS, contactDamping=0.0, lateralFriction=1.0,
                     restitution=0.0, physicsClientId=cid)
    types, kw = [], {"radii": [], "lengths": [], "halfExtents": [], "collisionFramePositions": [],
                     "collisionFrameOrientations": []}
    for r in head.records:
        t = {"sphere": p.GEOM_SPHERE, "box": p.GEOM_BOX, "capsule": p.GEOM_CAPSULE}[r["type"]]
        types.append(t)
        d = r["dims"]
        kw["radii"].append(d[0] if r["type"] == "sphere" else (d[1] if r["type"] == "capsule" else 0.0))
        kw["lengths"].append(d[0] if r["type"] == "capsule" else 0.0)
        kw["halfExtents"].append([v / 2 for v in d] if r["type"] == "box" else [0, 0, 0])
        kw["collisionFramePositions"].append(r["pos"])
        kw["collisionFrameOrientations"].append(r["orn_xyzw"])
    shape = p.createCollisionShapeArray(types, physicsClientId=cid, **kw)
    q = mat_to_quat(head.drop_rot)
    orn = [q[1], q[2], q[3], q[0]]
    hb = p.createMultiBody(baseMass=head.mass_kg, baseCollisionShapeIndex=shape, basePosition=[0, 0, z_touch],
                           baseOrientation=orn, physicsClientId=cid)
    dyn_kw = {"localInertiaDiagonal": np.maximum(head.inertia_diag, 1e-12).tolist(), "linearDamping": 0.0,
              "angularDamping": 0.0, "lateralFriction": contact["lateralFriction"],
              "restitution": max(contact.get("restitution", 0.0), 0.0)}
    if contact["contactStiffness"] > 0:
        dyn_kw.update(contactStiffness=contact["contactStiffness"], contactDamping=max(contact["contactDamping"], 0.0))
    p.changeDynamics(hb, -1, physicsClientId=cid, **dyn_kw)
    p.resetBasePositionAndOrientation(hb, [0, 0, z_touch], orn, physicsClientId=cid)
    p.resetBaseVelocity(hb, [0, 0, -v0], [0, 0, 0], physicsClientId=cid)
    return hb, orn


def _rollout_head(cl: _Client, hb: int, orn, n_max: int, z_touch: float, v0: float, what: str):
    """Step the head: (z, vz, tilt in degrees, left_at) per step, stopped STEPS_AFTER_REBOUND steps
    after it left the plane (``left_at`` None: no rebound)."""
    p, cid = cl.p, cl.cid
    z, vz, tilt = np.empty(n_max + 1), np.empty(n_max + 1), np.zeros(n_max + 1)
    z[0], vz[0] = z_touch, -v0
    n_used, left_at = n_max, None
    for n in range(n_max):
        p.stepSimulation(physicsClientId=cid)
        pos, o = p.getBasePositionAndOrientation(hb, physicsClientId=cid)
        z[n + 1] = pos[2]
        vz[n + 1] = p.getBaseVelocity(hb, physicsClientId=cid)[0][2]
        tilt[n + 1] = tilt_deg([o[3], o[0], o[1], o[2]], [orn[3], orn[0], orn[1], orn[2]])
        if not (math.isfinite(z[n + 1]) and math.isfinite(vz[n + 1])):
            raise EngineError(f"pybullet: non-finite state dropping {what}")
        if left_at is None and n > 0 and z_touch - z[n + 1] < 0 and vz[n + 1] > 0:
            left_at = n + 1
        if left_at is not None and n + 1 >= left_at + STEPS_AFTER_REBOUND:
            n_used = n + 1
            break
    return z[:n_used + 1], vz[:n_used + 1], tilt[:n_used + 1], left_at


def simulate_pybullet(head: IsolatedHead, height_m: float, timestep_s: float, gravity_mps2: float,
                      duration_s: float, contact_override: dict | None = None, scene_name: str = "") -> Trajectory:
    """The isolated head dropped from ``height_m`` (starting at touchdown at v0 = sqrt(2 g h)) with its
    own contact (or ``contact_override``'s values): contact acceleration a = dvz/dt + g from the base
    velocity per step, t = 0 at the interpolated first crossing of x = 0."""
    from hertz_head_drop.engines.pybullet.drop import pybullet_version
    contact = dict(head.contact, **(contact_override or {}))
    g = gravity_mps2
    v0 = math.sqrt(2 * g * height_m)
    z_touch = -head.geometry()["z_lowest_m"]
    with _Client() as cl:
        hb, orn = _build_head(cl, head, contact, timestep_s, g, z_touch, v0)
        z, vz, tilt, left_at = _rollout_head(cl, hb, orn, int(math.ceil(duration_s / timestep_s)), z_touch, v0,
                                             f"{head.name!r} from {height_m} m")
        version = pybullet_version()
    t = np.arange(len(z)) * timestep_s
    x = z_touch - z
    a = np.zeros_like(t)
    a[1:] = np.diff(vz) / timestep_s + g
    a[x <= 0] = np.where(np.abs(a[x <= 0]) < 1e-6 * g, 0.0, a[x <= 0])
    a = np.clip(a, 0.0, None)
    inside = x > 0
    i1 = int(np.argmax(inside)) if inside.any() else 0
    t_c = 0.0 if i1 == 0 else _crossing(t, x, i1 - 1, i1)
    info = {"engine": "pybullet", "pybullet_version": version, "timestep_s": timestep_s, "v0_mps": v0,
            "z_touch_m": z_touch, "max_tilt_deg": float(tilt.max()), "tilt_deg": tilt.copy(), "rebounded": left_at is not None,
            "head_contact": contact, "start": "touchdown: lowest point on the plane, vz = -v0",
            "force": "m (dvz/dt + g) from the base velocity per step"}
    return Trajectory(t_s=t - t_c, x_m=x, v_mps=-vz, a_mps2=a, force_N=a * head.mass_kg, mass_kg=head.mass_kg,
                      engine="pybullet", scene=scene_name or f"{head.name}_{height_m:g}m", contact_gravity=True, info=info)


PB_MASS_EXPONENT = 0.2   # linear K fitted to Hertz scales as (m v^2)^0.2 k^0.8 (dimensional analysis)
PB_DAMPING_MASS_EXPONENT = 0.6   # C ~ sqrt(K m) keeps the damping ratio, so the restitution: (m^0.2 m)^0.5


def pybullet_stiffness(params: dict, mass_kg: float, v0_mps: float | None = None) -> tuple[float, float, str]:
    """(contactStiffness N/m, contactDamping N s/m, rule) for a head of ``mass_kg`` from an exported
    PyBullet JSON: K' = K (m'/m)^0.2 (the least-squares linear K scales as (m v0^2)^0.2 k^0.8) and
    C' = C (m'/m)^0.6 (a linear spring-damper's restitution is set by its damping ratio
    C / (2 sqrt(K m)), kept with K'); with ``v0_mps`` and the JSON's speed laws K = c v0^p (and, in
    a damped export, C = cC v0^pC), the laws at that speed."""
    ep = params["engine_parameters"]
    ratio = mass_kg / float(params["mass_kg"])
    f, fC = ratio ** PB_MASS_EXPONENT, ratio ** PB_DAMPING_MASS_EXPONENT
    law, dlaw = params.get("stiffness_law"), params.get("damping_law")
    C, c_rule = float(ep["contactDamping"]), "C (m'/m)^0.6"
    if v0_mps is not None and dlaw:
        C = float(dlaw["c"]) * v0_mps ** float(dlaw["p"])
        c_rule = f"C = cC v0^pC (cC={dlaw['c']:.6g}, pC={dlaw['p']:.4g}) x (m'/m)^0.6"
    if v0_mps is not None and law:
        return float(law["c"]) * v0_mps ** float(law["p"]) * f, C * fC, \
            f"K = c v0^p (c={law['c']:.6g}, p={law['p']:.4g}) x (m'/m)^0.2, {c_rule}"
    return float(ep["contactStiffness"]) * f, C * fC, f"K (m'/m)^0.2, {c_rule}"


def apply_pybullet(head: IsolatedHead, params: dict, out_path: Path, heights_m) -> dict:
    """Write a patched URDF with a <contact> block (stiffness/damping) in the head link."""
    from hertz_head_drop.io import write_text
    K, C, rule = pybullet_stiffness(params, head.mass_kg)
    fr = float(params["engine_parameters"].get("lateralFriction", 0.5))
    from hertz_head_drop.engines.user_model import read_urdf_resolved
    # package:// and relative mesh paths made absolute (resolve_packages), so the patched file loads
    # from the report directory
    text_in = read_urdf_resolved(head.model_path, head.options.get("package_roots"), for_mujoco=False)
    try:   # PyBullet tolerates trailing NUL bytes (pybullet_data's humanoid.urdf has one); ElementTree does not
        root = ET.fromstring(text_in.encode())
    except ET.ParseError as e:
        raise CheckError(f"check_model: could not parse {head.model_path.name} as XML: {_one_line(e)}") from None
    link = next((l for l in root.iter("link") if l.get("name") == head.name), None)
    if link is None:
        raise CheckError(f"check_model: link {head.name!r} not found in {head.model_path.name} for patching")
    for c in link.findall("contact"):
        link.remove(c)
    c = ET.Element("contact")
    for tag, v in (("lateral_friction", fr), ("stiffness", K), ("damping", C)):
        ET.SubElement(c, tag, value=repr(float(v)))
    link.insert(0, c)
    text = (f"<?xml version=\"1.0\"?>\n<!-- patched by compare/check_model.py: link {head.name} contact stiffness "
            f"{K:.6g} N/m ({rule}, exported {params['engine_parameters']['contactStiffness']:.6g} N/m for "
            f"{params['mass_kg']:g} kg, m' = {head.mass_kg:.6g} kg), damping {C:g} -->\n"
            + ET.tostring(root, encoding="unicode") + "\n")
    write_text(out_path, text)
    per_height = []
    for h in heights_m:
        v0 = math.sqrt(2 * 9.81 * h)
        Kh, Ch, r = pybullet_stiffness(params, head.mass_kg, v0)
        per_height.append({"height_m": h, "v0_mps": v0, "changeDynamics": {"linkIndex": head.options.get("link_index", -1),
                           "contactStiffness": Kh, "contactDamping": Ch}, "rule": r})
    return {"file": str(out_path), "link": head.name, "contactStiffness": K, "contactDamping": C,
            "lateralFriction": fr, "rule": rule, "exported_contactStiffness": params["engine_parameters"]["contactStiffness"],
            "exported_mass_kg": params["mass_kg"], "exported_timestep_s": params.get("timestep_s"),
            "changeDynamics_per_height": per_height}
