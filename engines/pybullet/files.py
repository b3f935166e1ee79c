"""The files a PyBullet export writes, as text: the head URDF (:func:`.head_urdf.urdf_text`, the
engine's own template) and the ``changeDynamics`` snippet (its constants from the export record,
then fixed helper functions: the set-up, the per-step Hertz stiffness, the penetration of a link). :mod:`.export` fills them in.
"""
from __future__ import annotations

from typing import Any

from hertz_head_drop.engines.export_text import achieved_line
from hertz_head_drop.engines.pybullet.drop import PLANE_STIFFNESS
from hertz_head_drop.engines.pybullet.head_urdf import urdf_text  # noqa: F401  (the export's URDF: the engine's template)
from hertz_head_drop.io import provenance_line

# the snippet's functions after its constants (the plane's stiffness is the only value in them)
SNIPPET_FUNCTIONS = \
'''def contact_stiffness_for_speed(v0_mps):
    """contactStiffness for a known impact speed (falls back to CONTACT_STIFFNESS)."""
    if STIFFNESS_LAW is None:
        return CONTACT_STIFFNESS
    c, p_ = STIFFNESS_LAW
    return c * v0_mps ** p_


def setup(client=None, use_urdf=False):
    cid = p.connect(p.DIRECT) if client is None else client
    p.setGravity(0, 0, -9.81, physicsClientId=cid)
    p.setPhysicsEngineParameter(fixedTimeStep=TIMESTEP_S, numSubSteps=0, contactSlop=0.0, physicsClientId=cid)
    plane = p.createMultiBody(0, p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid), physicsClientId=cid)
    # the plane's stiffness combines in series and its damping adds: make it rigid and undamped
    p.changeDynamics(plane, -1, contactStiffness=%(plane_stiffness)r, contactDamping=0.0, lateralFriction=1.0,
                     physicsClientId=cid)
    if use_urdf:
        head = p.loadURDF(URDF, [0, 0, RADIUS_M], flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=cid)
    else:
        shape = p.createCollisionShape(p.GEOM_SPHERE, radius=RADIUS_M, physicsClientId=cid)
        head = p.createMultiBody(MASS_KG, shape, basePosition=[0, 0, RADIUS_M], physicsClientId=cid)
    p.changeDynamics(head, -1, contactStiffness=CONTACT_STIFFNESS, contactDamping=CONTACT_DAMPING,
                     lateralFriction=LATERAL_FRICTION, linearDamping=0.0, angularDamping=0.0,
                     restitution=0.0, physicsClientId=cid)
    return cid, plane, head


def hertz_stiffness(x, u, a=0.0, dt=TIMESTEP_S, k=HERTZ_K, floor=1e-7):
    """Optional scheduled stiffness (call changeDynamics with it before every step) for the
    head's penetration x (m), its rate u = dx/dt (m/s) and its rate's change over the last
    step a (m/s^2, measured: no head mass, so it holds for a head on a neck or torso):
    the backward-Euler force K x_(n+1) then equals k x_n^1.5 (Hertz) at any height."""
    xp = x + u * dt + a * dt * dt
    if x <= floor or xp <= floor:
        return k * math.sqrt(max(x, xp, floor))
    return k * math.sqrt(x) * min(x / xp, 4.0)


def penetration(body, link, plane, client):
    """(x, u): the head link's penetration into the plane (m, > 0 in contact) and its rate (m/s)."""
    pts = p.getClosestPoints(body, plane, 0.05, linkIndexA=link, physicsClientId=client)
    if not pts:
        return 0.0, 0.0
    c = min(pts, key=lambda q: q[8])
    if link == -1:
        com = p.getBasePositionAndOrientation(body, physicsClientId=client)[0]
        v, w = p.getBaseVelocity(body, physicsClientId=client)
    else:
        st = p.getLinkState(body, link, computeLinkVelocity=1, physicsClientId=client)
        com, v, w = st[0], st[6], st[7]
    r = [c[5][i] - com[i] for i in range(3)]
    vz = v[2] + w[0] * r[1] - w[1] * r[0]     # z of v + w x r
    return max(-c[8], 0.0), -vz
''' % {"plane_stiffness": PLANE_STIFFNESS}


def _status_text(meta: dict[str, Any]) -> str:
    """What the exported files achieve against Hertz, constant K and speed law."""
    t = meta["meets_target"]
    out = (f"Constant contactStiffness (URDF): {'meets' if t['met'] else 'does NOT meet'} the target "
           f"(worst |error| {t['worst_err_pct']:.2f} % vs Hertz, tolerance {t['tol_pct']:g} %); "
           f"achieved {achieved_line(meta['achieved'])}.")
    if meta.get("achieved_speed_law"):
        ts = meta["meets_target_speed_law"]
        out += (f" Speed law K = c v0^p (contact_stiffness_for_speed): {'meets' if ts['met'] else 'does NOT meet'} "
                f"it (worst {ts['worst_err_pct']:.2f} %); achieved {achieved_line(meta['achieved_speed_law'])}.")
    if not t["met"]:   # the option that holds: the per-step schedule, in the user's own loop
        out += (" What holds in any model and fall: the per-step stiffness schedule, "
                "hertz_head_drop.engines.pybullet.head_contact.PyBulletHeadContact(p, body, link, plane, "
                "subject=...) with hc.step() in place of p.stepSimulation() (F = k x^1.5 per step, no mass in "
                "the formula).")
    return out


def damped_status_text(meta: dict[str, Any]) -> str:
    """What the damped export's URDF achieves against the Hunt–Crossley reference, and what its e rests on."""
    t, r = meta["meets_target"], meta["restitution"]
    es = "; ".join(f"{row['height_m']:g} m: e {row['rebound_velocity_ratio']:.3f} (reference "
                   f"{row['reference_restitution']:.3f})" for row in meta["achieved"])
    return (f"Constant contactStiffness and contactDamping (URDF) against the Hunt-Crossley reference: "
            f"{'meets' if t['met'] else 'does NOT meet'} the target (worst |error| {t['worst_err_pct']:.2f} %, "
            f"tolerance {t['tol_pct']:g} %; worst |restitution error| {t['worst_restitution_err']:.4f}, tolerance "
            f"{t['restitution_tol']:g}). Restitution {es}. Reference: {r['alpha']}. Speed laws: "
            f"{meta['stiffness_law']['law']}; {meta['damping_law']['law']}.")


def snippet_text(meta: dict[str, Any], urdf_name: str) -> str:
    """The ``changeDynamics`` set-up of an export record ``meta`` (its constants, then the
    fixed helper functions :data:`SNIPPET_FUNCTIONS`), for the URDF named ``urdf_name``."""
    ep = meta["engine_parameters"]
    return f'''"""PyBullet head-drop set-up for {meta["subject"]} calibrated to Hertz.

Criterion {meta["criterion"]!r} ({meta["mode"]}), timestep {meta["timestep_s"]!r} s, heights {meta["heights_m"]} m,
PyBullet {meta["engine_version"]}. Start the drop at touchdown (centre at z = R, vz = -v0) or above it.
The calibration holds only at this timestep with numSubSteps 0 and contactSlop 0.
{_status_text(meta) if meta["mode"] != "dissipative" else damped_status_text(meta)}
{provenance_line(meta["provenance"])}
"""
import math
import warnings
from importlib.metadata import version

import pybullet as p

TUNED_WITH_PYBULLET = {meta["engine_version"]!r}
if version("pybullet") != TUNED_WITH_PYBULLET:
    warnings.warn(f"these contact parameters were tuned with PyBullet {{TUNED_WITH_PYBULLET}}, installed is "
                  f"{{version('pybullet')}}: re-check them (python compare/drop.py --engine pybullet --params JSON) "
                  "or re-export")

TIMESTEP_S = {meta["timestep_s"]!r}
MASS_KG = {meta["mass_kg"]!r}
RADIUS_M = {meta["radius_m"]!r}
HERTZ_K = {meta["contact_stiffness_N_per_m1.5"]!r}  # N/m^1.5
CONTACT_STIFFNESS = {ep["contactStiffness"]!r}  # N/m
CONTACT_DAMPING = {ep["contactDamping"]!r}  # N s/m
LATERAL_FRICTION = {ep["lateralFriction"]!r}
URDF = {urdf_name!r}
# K = c v0^p fitted per impact speed ({meta["criterion"]}); None when calibrated at one height
STIFFNESS_LAW = {None if meta.get("stiffness_law") is None else (meta["stiffness_law"]["c"], meta["stiffness_law"]["p"])!r}


''' + SNIPPET_FUNCTIONS
