"""OpenSim side of check_model: a user's ``.osim`` model's head body, dropped and patched.

Isolating: ``--body NAME`` is the head body; its mass and inertia come from the model, its
contact from the ``ContactSphere`` attached to it (``--geom NAME`` picks one when there are
several) and the ``HuntCrossleyForce`` that lists that sphere (its first ContactParameters
set: the 4.6 bindings do not wrap the others). Only spheres: Simbody's Hunt-Crossley force
acts between spheres/half-spaces (meshes use ElasticFoundationForce, a different law).

Dropping: the drop model of .drop with the head's mass, sphere radius and the model's own
stiffness/dissipation, on a vertical slider through the sphere's centre: the sphere's
offset from the body's mass centre is not modelled (no rotation; the report says so).

Patching: every HuntCrossleyForce listing the head's sphere gets the calibrated k as
Simbody stiffness s = 2^1.5 E_c, E_c = 3 k / (4 sqrt(R_sphere)), and the exported
dissipation; the patched model is written with ``printToXML``.
"""
from __future__ import annotations

import math
import re
from pathlib import Path

import numpy as np
import opensim as osim

from hertz_head_drop.engines.base import Trajectory
from hertz_head_drop.engines.head_geometry import Shape
from hertz_head_drop.engines.opensim.drop import STIFFNESS_FACTOR, OpensimEngine, contact_modulus, model_xml
from hertz_head_drop.engines.user_model import CheckError, IsolatedHead, _list, _one_line
from hertz_head_drop.io import write_text


def _load(path: Path):
    if not path.is_file():
        raise CheckError(f"check_model: no such model file {str(path)!r}; give the path to an OpenSim (.osim) model")
    if path.suffix.lower() != ".osim":
        raise CheckError(f"check_model: engine=opensim reads .osim models, not {path.name}; use engine=mujoco "
                         "for MJCF or engine=pybullet for URDF")
    try:
        model = osim.Model(str(path))
        model.finalizeConnections()
        return model
    except Exception as e:
        said = _one_line(e)
        # Simbody's exceptions open with C++ frames: keep the first sentence of the cause
        said = said.split("Error detected by Simbody method ")[-1].split(". ")[0][:200]
        raise CheckError(f"check_model: OpenSim could not load {path.name}: not a valid OpenSim (.osim) model "
                         f"(OpenSim: {said}); save the model from OpenSim or check the file") from None


def _spheres_of(model, body: str) -> list:
    cgs = model.getContactGeometrySet()
    out = []
    for i in range(cgs.getSize()):
        g = cgs.get(i)
        if g.getFrame().findBaseFrame().getName() == body:
            out.append(g)
    return out


def _forces_with(model, path: Path, geom_name: str) -> list:
    """The HuntCrossleyForces whose ContactParameters list ``geom_name``, read from the file's XML
    (ContactParameters is not wrapped in the 4.6 Python bindings)."""
    # regex, not an XML parser: OpenSim's tags (HuntCrossleyForce::ContactParameters) are not valid XML names
    listed = {name for name, body in re.findall(r'<HuntCrossleyForce name="([^"]*)">(.*?)</HuntCrossleyForce>',
                                                path.read_text(errors="replace"), re.S)
              if any(geom_name in g.split() for g in re.findall(r"<geometry>(.*?)</geometry>", body, re.S))}
    fs = model.getForceSet()
    return [osim.HuntCrossleyForce.safeDownCast(fs.get(i)) for i in range(fs.getSize())
            if fs.get(i).getConcreteClassName() == "HuntCrossleyForce" and fs.get(i).getName() in listed]


def isolate_opensim(path, body: str | None = None, geom: str | None = None, mass_kg: float | None = None) -> IsolatedHead:
    path = Path(path)
    model = _load(path)
    if body is None:
        raise CheckError("check_model: engine=opensim takes body=NAME (the head body), optionally geom=SPHERE")
    bodies = [model.getBodySet().get(i).getName() for i in range(model.getBodySet().getSize())]
    if body not in bodies:
        raise CheckError(f"check_model: no body {body!r} in {path.name}; bodies: {_list(bodies)}")
    geoms = _spheres_of(model, body)
    if geom is not None:
        geoms = [g for g in geoms if g.getName() == geom]
        if not geoms:
            raise CheckError(f"check_model: no contact geometry {geom!r} on body {body!r} in {path.name}")
    spheres = [g for g in geoms if g.getConcreteClassName() == "ContactSphere"]
    if not spheres:
        kinds = ", ".join(sorted({g.getConcreteClassName() for g in geoms})) or "none"
        raise CheckError(f"check_model: body {body!r} in {path.name} has no ContactSphere (contact geometry: {kinds}); "
                         "the Hunt-Crossley check needs a sphere (geom=NAME picks one)")
    sphere = osim.ContactSphere.safeDownCast(spheres[0])
    forces = _forces_with(model, path, sphere.getName())
    if not forces:
        raise CheckError(f"check_model: no HuntCrossleyForce lists {sphere.getName()!r} in {path.name}; "
                         "the head has no contact to check")
    b = model.getBodySet().get(body)
    m0, src = b.getMass(), "body mass in the model"
    if mass_kg is not None:
        if not (mass_kg > 0 and math.isfinite(mass_kg)):
            raise CheckError(f"check_model: mass_kg={mass_kg!r} must be a finite number > 0 (kg)")
        m0, src = float(mass_kg), "--mass"
    elif not (m0 > 0):
        raise CheckError(f"check_model: body {body!r} has no mass in {path.name}; give mass_kg=KG")
    inertia = b.getInertia().getMoments()
    hc = forces[0]
    R = sphere.getRadius()
    loc = sphere.get_location()
    shape = Shape(kind="sphere", pos_m=np.array([loc.get(i) for i in range(3)]), rot=np.eye(3), radius_m=R,
                  name=sphere.getName())
    contact = {"force": hc.getName(), "stiffness": hc.getStiffness(), "dissipation": hc.getDissipation(),
               "contact_modulus_Pa": hc.getStiffness() / STIFFNESS_FACTOR}
    notes = ["OpenSim: the head is dropped on a vertical slider through its contact sphere's centre with the body's "
             "mass; an offset of the sphere from the mass centre is not modelled (no rotation)."]
    if len(spheres) > 1:
        notes.append(f"body {body!r} has {len(spheres)} contact spheres; only {sphere.getName()!r} is checked "
                     "(geom=NAME picks another)")
    return IsolatedHead("opensim", path, "body", body, float(m0), src, np.array([inertia.get(i) for i in range(3)]),
                        np.zeros(3), np.array([1.0, 0, 0, 0]), [shape], np.eye(3), contact,
                        {}, [{"name": sphere.getName(), "force": hc.getName()}], notes)


def simulate_opensim(head: IsolatedHead, height_m: float, timestep_s: float, gravity_mps2: float,
                     duration_s: float) -> Trajectory:
    """The isolated head dropped with its own contact (the model's stiffness and dissipation)."""
    from hertz_head_drop.scenes import DropScene, EngineSettings, Head, Surface
    R = head.shapes[0].radius_m
    E_c = head.contact["contact_modulus_Pa"]
    k = 4.0 / 3.0 * E_c * math.sqrt(R)
    scene = DropScene(f"{head.name}_{height_m:g}m", Head(head.name, head.mass_kg, R, 1e6, 0.3, stiffness_N_per_m1p5=k),
                      Surface("plane", 1e12, 0.3), height_m=height_m, gravity_mps2=gravity_mps2,
                      settings=EngineSettings(timestep_s=timestep_s, duration_s=duration_s))
    tr = OpensimEngine(dissipation_c_s_per_m=head.contact["dissipation"]).simulate(scene)
    tr.info.update(max_tilt_deg=0.0, head_contact=dict(head.contact))
    return tr


def apply_opensim(head: IsolatedHead, params: dict, out_path: Path) -> dict:
    """Write the model with the calibrated k on every HuntCrossleyForce listing the head sphere."""
    model = _load(Path(head.model_path))
    R = head.shapes[0].radius_m
    k = float(params["engine_parameters"]["k_N_per_m1p5"])
    s = STIFFNESS_FACTOR * contact_modulus(k, R)
    c = float(params["engine_parameters"].get("dissipation", 0.0))
    names = []
    for hc in _forces_with(model, Path(head.model_path), head.records[0]["name"]):
        hc.setStiffness(s)
        hc.setDissipation(c)
        names.append(hc.getName())
    write_text(out_path, model_xml(model))
    return {"file": str(out_path), "forces": names, "stiffness": s, "dissipation": c,
            "contact_stiffness_N_per_m1.5": k, "sphere_radius_m": R,
            "rule": "s = 2^1.5 E_c, E_c = 3 k / (4 sqrt(R_sphere)) on the force's ContactParameters"}
