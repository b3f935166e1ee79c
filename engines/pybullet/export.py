"""Export a PyBullet head calibrated to Hertz: URDF + JSON + a changeDynamics snippet.

``export(subject, timestep_s, heights_m, out_dir, criterion="curve_lsq", **kw)`` fits
contactStiffness (:func:`engines.pybullet.fit.calibrate`) for a registry subject at
the user's timestep and writes, atomically (temp file in ``out_dir`` then ``os.replace``):

* ``<subject>_pybullet_head.urdf`` - one sphere link: mass, solid-sphere inertia,
  collision/visual sphere and a ``<contact>`` block with ``stiffness``, ``damping``
  (always explicit: PyBullet silently uses damping 1.0 when only stiffness is given) and
  ``lateral_friction``;
* ``<subject>_pybullet.json`` - engine, subject, mass/radius, Hertz k, timestep, heights,
  engine parameters by PyBullet names, physics-engine settings the calibration assumes
  (numSubSteps 0, contactSlop 0, plane contact), version, criterion, mode and the errors
  ``achieved`` vs ``HertzEngine(contact_gravity=True)`` - plus the same errors re-measured
  by loading the written URDF (``urdf_check``);
* ``<subject>_pybullet_snippet.py`` - a short set-up using ``p.changeDynamics`` (and an
  optional per-step Hertz stiffness schedule).

Keyword options: ``surface`` ("aluminium"), ``contact_damping`` (fixed C, default 0),
``restitution`` (target coefficient of restitution: K and C are then fitted together to the
Hunt–Crossley reference, alpha by ``damping_formula``, see :func:`_export_dissipative`),
``lateral_friction`` (0.5), ``max_evaluations`` (25), ``force`` (False: refuse to replace
existing files), ``argv`` (the command line recorded in the provenance).

``converged`` is the optimiser's own stop; ``meets_target`` says whether the exported law
holds within :data:`TARGET_TOL_PCT` of Hertz (peak, pulse width, compression, every
height), for the URDF's one constant K and for the speed law K = c v0^p
(``achieved_speed_law``, what ``drop.py --params`` and the report's row run). A linear
spring cannot meet it over 0.15-2 m (the URDF gives -26.5 % peak at 2 m for the neonate).
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Sequence

from hertz_head_drop.engines.pybullet import fit as pf
from hertz_head_drop.engines.pybullet.drop import PLANE_STIFFNESS, PybulletEngine, pybullet_version
from hertz_head_drop.scenes import registry
from hertz_head_drop.io import provenance, provenance_line, write_text
from hertz_head_drop.engines.export_text import (achieved_line, refuse_overwrite, target_verdict,
                                                 xml_comment)
from hertz_head_drop.scenes.scene import DropScene

_ERR = ("peak_accel_err_pct", "pulse_width_err_pct", "max_compression_err_pct", "curve_rms_pct")
# the MuJoCo multi-height tolerance, so that meets_target means the same for both engines
TARGET_TOL_PCT = 2.0


def urdf_text(name: str, mass_kg: float, radius_m: float, stiffness: float, damping: float,
              lateral_friction: float, engine_version: str | None = None, status: str = "") -> str:
    """URDF of a solid-sphere head with an explicit <contact> block (the comment names the
    PyBullet version the contact was tuned with and ``status``: achieved errors, provenance)."""
    tuned = f" with PyBullet {engine_version}" if engine_version else ""
    tuned += f". {xml_comment(status)}" if status else ""
    I = 0.4 * mass_kg * radius_m ** 2
    r = repr(float(radius_m))
    return f"""<?xml version="1.0"?>
<!-- {name} head for PyBullet: solid sphere, one constant contactStiffness fitted to Hertz by least squares{tuned} (see the JSON). -->
<robot name="{name}_head">
  <link name="head">
    <contact>
      <lateral_friction value="{float(lateral_friction)!r}"/>
      <stiffness value="{float(stiffness)!r}"/>
      <damping value="{float(damping)!r}"/>
    </contact>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="{float(mass_kg)!r}"/>
      <inertia ixx="{I!r}" ixy="0" ixz="0" iyy="{I!r}" iyz="0" izz="{I!r}"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="{r}"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="{r}"/></geometry>
    </collision>
  </link>
</robot>
"""


def snippet_text(meta: dict[str, Any], urdf_name: str) -> str:
    ep = meta["engine_parameters"]
    return f'''"""PyBullet head-drop set-up for {meta["subject"]} calibrated to Hertz.

Criterion {meta["criterion"]!r} ({meta["mode"]}), timestep {meta["timestep_s"]!r} s, heights {meta["heights_m"]} m,
PyBullet {meta["engine_version"]}. Start the drop at touchdown (centre at z = R, vz = -v0) or above it.
The calibration holds only at this timestep with numSubSteps 0 and contactSlop 0.
{_status_text(meta)}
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


def contact_stiffness_for_speed(v0_mps):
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
    p.changeDynamics(plane, -1, contactStiffness={PLANE_STIFFNESS!r}, contactDamping=0.0, lateralFriction=1.0,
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
'''


def _engine_settings(K: float, C: float, lateral_friction: float, timestep_s: float, g: float) -> dict[str, Any]:
    """The record's PyBullet settings: the head's changeDynamics values, the physics engine
    parameters the contact was tuned with, the rigid plane and the start."""
    return {"engine_parameters": {"contactStiffness": K, "contactDamping": C, "lateralFriction": lateral_friction,
                                  "restitution": 0.0, "linearDamping": 0.0, "angularDamping": 0.0},
            "physics_engine_parameters": {"fixedTimeStep": float(timestep_s), "numSubSteps": 0, "contactSlop": 0.0,
                                          "gravity": [0.0, 0.0, -g]},
            "plane": {"contactStiffness": PLANE_STIFFNESS, "contactDamping": 0.0, "lateralFriction": 1.0},
            "start": "touchdown: centre at z = R with vz = -v0 (v0 = sqrt(2 g h))"}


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


def export(subject: str | DropScene, timestep_s: float, heights_m: Sequence[float], out_dir: Path,
           criterion: str = "curve_lsq", **kw: Any) -> dict[str, Any]:
    """Calibrate and write URDF, JSON and snippet to ``out_dir``; returns the JSON dict
    (plus ``files``: the written paths)."""
    surface = kw.pop("surface", "aluminium")
    contact_damping = float(kw.pop("contact_damping", 0.0))
    restitution = kw.pop("restitution", None)
    damping_formula = kw.pop("damping_formula", "exact")
    lateral_friction = float(kw.pop("lateral_friction", 0.5))
    max_evaluations = int(kw.pop("max_evaluations", pf.MAX_EVALUATIONS))
    force = bool(kw.pop("force", False))
    argv = kw.pop("argv", None)
    if kw:
        raise TypeError(f"export: unknown options {sorted(kw)}")
    heights = [float(h) for h in heights_m]
    if not heights:
        raise ValueError("export: heights_m is empty")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if not isinstance(subject, DropScene):
        subject = registry.canonical_subject(subject)
    scenes = pf.scenes_for(subject, heights, timestep_s, surface)
    s0 = scenes[0]
    name, surface = s0.head.name, s0.surface.name
    stem = f"{name}_pybullet" + ("" if surface == "aluminium" else f"_{surface}")
    urdf_path, json_path, snip_path = (out_dir / f"{stem}_head.urdf", out_dir / f"{stem}.json",
                                       out_dir / f"{stem}_snippet.py")
    refuse_overwrite({"json": json_path, "urdf": urdf_path, "snippet": snip_path}, force)
    if restitution is not None and float(restitution) != 1.0:
        return _export_dissipative(name, scenes, timestep_s, heights, out_dir, float(restitution), damping_formula,
                                   lateral_friction, stem)
    cal = pf.calibrate(subject, heights, timestep_s, criterion, contact_damping, lateral_friction,
                       max_evaluations=max_evaluations, surface=surface)
    K, C = cal.params["contactStiffness"], cal.params["contactDamping"]
    restitution_info = None
    if restitution is not None:
        rc = pf.damping_for_restitution(subject, heights[0], timestep_s, float(restitution),
                                        contact_stiffness=K, surface=surface)
        C = rc.params["contactDamping"]
        restitution_info = {"target": float(restitution), "achieved": rc.extra["achieved_restitution"],
                            "converged": rc.converged, "damping_effect_pct": rc.extra["damping_effect_pct"],
                            "simulations": rc.simulations}
    # errors of the exported parameters at every height
    achieved = [{k: r[k] for k in ("height_m",) + _ERR}
                for r in pf.evaluate_params(subject, heights, timestep_s, K, C, surface=surface)]
    law = None
    if len(set(heights)) > 1:   # K fitted per impact speed and K = c v0^p, for users who know v0
        sl = pf.stiffness_law(subject, sorted(set(heights)), timestep_s, criterion, C, surface=surface)
        law = {k: sl[k] for k in ("c", "p", "law", "max_law_deviation_pct", "converged", "simulations")}
        law["fits"] = [{k: f[k] for k in ("height_m", "v0_mps", "contactStiffness", "converged")} for f in sl["fits"]]
    # the speed law at each height: what drop.py --params and the report's PyBullet row run
    achieved_law = None
    if law:
        achieved_law = [{k: r[k] for k in ("height_m",) + _ERR}
                        for s in scenes
                        for r in pf.evaluate_params(s, [s.drop_height_m], timestep_s,
                                                    pf.stiffness_for_speed(law, s.v0_mps), C, surface=surface)]
    verdict = target_verdict(achieved, TARGET_TOL_PCT)
    verdict_law = target_verdict(achieved_law, TARGET_TOL_PCT) if achieved_law else None
    prov = provenance(argv)
    status = _status_text({"achieved": achieved, "meets_target": verdict, "achieved_speed_law": achieved_law,
                           "meets_target_speed_law": verdict_law})
    write_text(urdf_path, urdf_text(name, s0.mass_kg, s0.head.radius_m, K, C, lateral_friction, pybullet_version(),
                                    status=f"{status} {provenance_line(prov, xml_comment=True)}"))
    # re-simulate from the written URDF (its <contact> block supplies K, C, friction)
    eng = PybulletEngine(urdf_path=urdf_path, lateral_friction=lateral_friction)
    try:
        urdf_check = [{k: r[k] for k in ("height_m",) + _ERR}
                      for r in (pf.errors_vs_hertz(eng.simulate(s), s) for s in scenes)]
    finally:
        eng.close()
    meta: dict[str, Any] = {
        "engine": "pybullet",
        "engine_version": pybullet_version(),
        "subject": name,
        "surface": surface,
        "mass_kg": s0.mass_kg,
        "radius_m": s0.head.radius_m,
        "contact_stiffness_N_per_m1.5": s0.stiffness_N_per_m1p5,
        "timestep_s": float(timestep_s),
        "heights_m": heights,
        "impact_speeds_mps": [s.v0_mps for s in scenes],
        "criterion": criterion,
        "mode": cal.mode,
        **_engine_settings(K, C, lateral_friction, timestep_s, s0.gravity_mps2),
        "reference": "HertzEngine(contact_gravity=True): m x'' = m g - k x^1.5",
        "achieved": achieved,
        "urdf_check": urdf_check,
        # converged: the optimiser's own stop; meets_target: the law holds within TARGET_TOL_PCT of Hertz
        "converged": cal.converged,
        "meets_target": verdict,
        "achieved_speed_law": achieved_law,
        "meets_target_speed_law": verdict_law,
        "head": {"modulus_Pa": s0.head.modulus_Pa, "poisson": s0.head.poisson},
        "surface_material": {"modulus_Pa": s0.surface.modulus_Pa, "poisson": s0.surface.poisson},
        "simulations": cal.simulations + (restitution_info or {}).get("simulations", 0),
        "evaluations": cal.evaluations,
        "wall_s": cal.wall_s,
        "message": cal.message,
        "restitution": restitution_info,
        "stiffness_law": law,
        "provenance": prov,
        "files": {"urdf": str(urdf_path), "json": str(json_path), "snippet": str(snip_path)},
    }
    write_text(snip_path, snippet_text(meta, urdf_path.name))
    write_text(json_path, json.dumps(meta, indent=2, default=float) + "\n")
    return meta


def _export_dissipative(name, scenes, timestep_s, heights, out_dir, restitution, damping_formula,
                        lateral_friction, stem) -> dict[str, Any]:
    """K and C fitted together per height to the Hunt–Crossley reference
    (:func:`fit.dissipative_law`), the speed laws K = c v0^p and C = cC v0^pC, and a URDF
    holding the law's K and C at the median height. ``achieved`` re-measures those constant
    K, C at every height; ``restitution`` records alpha, the reference's and the achieved
    restitution per height. A linear damper (C u) is not the law's alpha k x^1.5 u: the
    achieved errors say how far that takes it."""
    s0 = scenes[0]
    law = pf.dissipative_law(s0, heights, timestep_s, restitution, damping_formula)
    v_mid = float(sorted(s.v0_mps for s in scenes)[len(scenes) // 2])
    K = pf.stiffness_for_speed(law["stiffness"], v_mid)
    C = pf.stiffness_for_speed(law["damping"], v_mid)
    eng = PybulletEngine(contact_stiffness=K, contact_damping=C, lateral_friction=lateral_friction)
    try:
        rows = [pf.errors_vs_dissipative(eng.simulate(s), s, restitution, damping_formula) for s in scenes]
    finally:
        eng.close()
    urdf_path, json_path, snip_path = (out_dir / f"{stem}_head.urdf", out_dir / f"{stem}.json",
                                       out_dir / f"{stem}_snippet.py")
    write_text(urdf_path, urdf_text(name, s0.mass_kg, s0.head.radius_m, K, C, lateral_friction, pybullet_version()))
    ok, worst, worst_e = pf._diss_ok(rows)
    keys = ("height_m",) + _ERR + ("rebound_velocity_ratio", "reference_restitution", "restitution_err")
    meta: dict[str, Any] = {
        "engine": "pybullet", "engine_version": pybullet_version(), "subject": name, "surface": s0.surface.name,
        "mass_kg": s0.mass_kg, "radius_m": s0.head.radius_m,
        "contact_stiffness_N_per_m1.5": s0.stiffness_N_per_m1p5, "timestep_s": float(timestep_s),
        "heights_m": heights, "impact_speeds_mps": [s.v0_mps for s in scenes],
        "criterion": "least squares of peak, pulse, compression and restitution (K and C together)",
        "mode": "dissipative",
        **_engine_settings(K, C, lateral_friction, timestep_s, s0.gravity_mps2),
        "reference": "Hunt-Crossley with gravity: m x'' = m g - k x^1.5 (1 + alpha xdot), engines.hertz.dissipative",
        "achieved": [{k: r[k] for k in keys} for r in rows],
        "converged": ok, "worst_err_pct": worst, "worst_restitution_err": worst_e,
        "simulations": law["simulations"] + len(rows),
        "message": (f"worst |err| {worst:.3f} % (tol {pf.TOL_DISSIPATIVE_PCT} %), worst |restitution err| "
                    f"{worst_e:.4f} (tol {pf.RESTITUTION_TOL}); a linear spring-damper cannot follow "
                    "k x^1.5 (1 + alpha xdot)"),
        "restitution": {"target": restitution, "damping_formula": damping_formula,
                        "damping_alpha_s_per_m": [r["damping_alpha_s_per_m"] for r in rows],
                        "reference": [r["reference_restitution"] for r in rows],
                        "achieved": [r["rebound_velocity_ratio"] for r in rows], "converged": ok},
        "stiffness_law": {k: law["stiffness"][k] for k in ("c", "p", "law", "max_law_deviation_pct")},
        "damping_law": {k: law["damping"][k] for k in ("c", "p", "law", "max_law_deviation_pct")},
        "fits": [{k: f.get(k) for k in ("height_m", "v0_mps", "contactStiffness", "contactDamping", "converged")}
                 for f in law["fits"]],
        "files": {"urdf": str(urdf_path), "json": str(json_path), "snippet": str(snip_path)},
    }
    write_text(snip_path, snippet_text(meta, urdf_path.name))
    write_text(json_path, json.dumps(meta, indent=2, default=float) + "\n")
    return meta
