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

The texts of the URDF and the snippet are in :mod:`.files`; the damped export (a restitution
below 1) in :mod:`.export_damped`.

Keyword options: ``surface`` ("aluminium"), ``contact_damping`` (fixed C, default 0),
``restitution`` (target coefficient of restitution below 1: K and C are then fitted together to the
Hunt–Crossley reference, alpha by ``damping_formula``, see :mod:`.export_damped`; 1 is the elastic
export, as ``--restitution 1``),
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
from hertz_head_drop.engines.pybullet.files import _status_text, snippet_text, urdf_text
from hertz_head_drop.engines.pybullet.speed_law import stiffness_for_speed, stiffness_law
from hertz_head_drop.scenes import registry
from hertz_head_drop.io import provenance, provenance_line, write_text
from hertz_head_drop.engines.export_text import refuse_overwrite, target_verdict
from hertz_head_drop.scenes.scene import DropScene

_ERR = ("peak_accel_err_pct", "pulse_width_err_pct", "max_compression_err_pct", "curve_rms_pct")
# the MuJoCo multi-height tolerance, so that meets_target means the same for both engines
TARGET_TOL_PCT = 2.0
_OPTIONS = {"surface": "aluminium", "contact_damping": 0.0, "restitution": None, "damping_formula": "exact",
            "lateral_friction": 0.5, "max_evaluations": pf.MAX_EVALUATIONS, "force": False, "argv": None,
            "alpha_mode": "per_speed"}


def _engine_settings(K: float, C: float, lateral_friction: float, timestep_s: float, g: float) -> dict[str, Any]:
    """The record's PyBullet settings: the head's changeDynamics values, the physics engine
    parameters the contact was tuned with, the rigid plane and the start."""
    return {"engine_parameters": {"contactStiffness": K, "contactDamping": C, "lateralFriction": lateral_friction,
                                  "restitution": 0.0, "linearDamping": 0.0, "angularDamping": 0.0},
            "physics_engine_parameters": {"fixedTimeStep": float(timestep_s), "numSubSteps": 0, "contactSlop": 0.0,
                                          "gravity": [0.0, 0.0, -g]},
            "plane": {"contactStiffness": PLANE_STIFFNESS, "contactDamping": 0.0, "lateralFriction": 1.0},
            "start": "touchdown: centre at z = R with vz = -v0 (v0 = sqrt(2 g h))"}


def _options(kw: dict[str, Any]) -> dict[str, Any]:
    """The export's keyword options with their defaults (:data:`_OPTIONS`); TypeError names unknown ones."""
    unknown = sorted(set(kw) - set(_OPTIONS))
    if unknown:
        raise TypeError(f"export: unknown options {unknown}")
    o = {**_OPTIONS, **kw}
    o.update(contact_damping=float(o["contact_damping"]), lateral_friction=float(o["lateral_friction"]),
             max_evaluations=int(o["max_evaluations"]), force=bool(o["force"]))
    return o


def _paths(out_dir: Path, s0: DropScene) -> tuple[str, Path, Path, Path]:
    """(stem, URDF, JSON, snippet) of the export of ``s0``'s head and surface."""
    stem = f"{s0.head.name}_pybullet" + ("" if s0.surface.name == "aluminium" else f"_{s0.surface.name}")
    return stem, out_dir / f"{stem}_head.urdf", out_dir / f"{stem}.json", out_dir / f"{stem}_snippet.py"


def _speed_law(subject, heights, scenes, timestep_s, criterion, C, surface):
    """(law, achieved_law): K fitted per impact speed and K = c v0^p, for users who know v0, and
    the law's errors at each height (what drop.py --params and the report's PyBullet row run);
    (None, None) for one height."""
    if len(set(heights)) <= 1:
        return None, None
    sl = stiffness_law(subject, sorted(set(heights)), timestep_s, criterion, C, surface=surface)
    law = {k: sl[k] for k in ("c", "p", "law", "max_law_deviation_pct", "converged", "simulations")}
    law["fits"] = [{k: f[k] for k in ("height_m", "v0_mps", "contactStiffness", "converged")} for f in sl["fits"]]
    achieved_law = [{k: r[k] for k in ("height_m",) + _ERR}
                    for s in scenes
                    for r in pf.evaluate_params(s, [s.drop_height_m], timestep_s,
                                                stiffness_for_speed(law, s.v0_mps), C, surface=surface)]
    return law, achieved_law


def _urdf_check(urdf_path: Path, scenes, lateral_friction: float) -> list[dict]:
    """The errors re-simulated from the written URDF (its <contact> block supplies K, C, friction)."""
    eng = PybulletEngine(urdf_path=urdf_path, lateral_friction=lateral_friction)
    try:
        return [{k: r[k] for k in ("height_m",) + _ERR} for r in (pf.errors_vs_hertz(eng.simulate(s), s) for s in scenes)]
    finally:
        eng.close()


def export(subject: str | DropScene, timestep_s: float, heights_m: Sequence[float], out_dir: Path,
           criterion: str = "curve_lsq", **kw: Any) -> dict[str, Any]:
    """Calibrate and write URDF, JSON and snippet to ``out_dir``; returns the JSON dict
    (plus ``files``: the written paths)."""
    o = _options(kw)
    heights = [float(h) for h in heights_m]
    if not heights:
        raise ValueError("export: heights_m is empty")
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    if not isinstance(subject, DropScene):
        subject = registry.canonical_subject(subject)
    scenes = pf.scenes_for(subject, heights, timestep_s, o["surface"])
    s0 = scenes[0]
    stem, urdf_path, json_path, snip_path = _paths(out_dir, s0)
    refuse_overwrite({"json": json_path, "urdf": urdf_path, "snippet": snip_path}, o["force"])
    if o["restitution"] is not None and float(o["restitution"]) != 1.0:
        from hertz_head_drop.engines.pybullet.export_damped import export_damped
        return export_damped(s0.head.name, scenes, timestep_s, heights, out_dir, float(o["restitution"]),
                             o["damping_formula"], o["lateral_friction"], stem, o["argv"], o["alpha_mode"])
    cal = pf.calibrate(subject, heights, timestep_s, criterion, o["contact_damping"], o["lateral_friction"],
                       max_evaluations=o["max_evaluations"], surface=s0.surface.name)
    K = cal.params["contactStiffness"]
    # restitution 1 is the elastic export, as the command's --restitution 1: a contactDamping cannot
    # cancel PyBullet's own numerical damping (e = 0.969 at C = 0, 9mo, dt 1e-4), so solving C for e = 1
    # only ever raised
    C, restitution_info = o["contact_damping"], None
    # errors of the exported parameters at every height
    achieved = [{k: r[k] for k in ("height_m",) + _ERR}
                for r in pf.evaluate_params(subject, heights, timestep_s, K, C, surface=s0.surface.name)]
    law, achieved_law = _speed_law(subject, heights, scenes, timestep_s, criterion, C, s0.surface.name)
    verdict = target_verdict(achieved, TARGET_TOL_PCT)
    verdict_law = target_verdict(achieved_law, TARGET_TOL_PCT) if achieved_law else None
    prov = provenance(o["argv"])
    status = _status_text({"achieved": achieved, "meets_target": verdict, "achieved_speed_law": achieved_law,
                           "meets_target_speed_law": verdict_law})
    write_text(urdf_path, urdf_text(s0.head.name, s0.mass_kg, s0.head.radius_m, K, C, o["lateral_friction"],
                                    pybullet_version(), status=f"{status} {provenance_line(prov, xml_comment=True)}"))
    meta = _record(s0, scenes, timestep_s, heights, criterion, cal, K, C, o["lateral_friction"])
    meta.update({"achieved": achieved, "urdf_check": _urdf_check(urdf_path, scenes, o["lateral_friction"]),
                 # converged: the optimiser's own stop; meets_target: the law holds within TARGET_TOL_PCT of Hertz
                 "converged": cal.converged, "meets_target": verdict, "achieved_speed_law": achieved_law,
                 "meets_target_speed_law": verdict_law})
    meta.update(_tail(s0, cal, restitution_info, law, prov, urdf_path, json_path, snip_path))
    write_text(snip_path, snippet_text(meta, urdf_path.name))
    write_text(json_path, json.dumps(meta, indent=2, default=float) + "\n")
    return meta


def _record(s0, scenes, timestep_s, heights, criterion, cal, K, C, lateral_friction) -> dict[str, Any]:
    """The export record's first fields: the engine, the head and contact law, the timestep and
    heights, the criterion and mode, the PyBullet settings and the reference."""
    return {
        "engine": "pybullet",
        "engine_version": pybullet_version(),
        "subject": s0.head.name,
        "surface": s0.surface.name,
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
    }


def _tail(s0, cal, restitution_info, law, prov, urdf_path, json_path, snip_path) -> dict[str, Any]:
    """The export record's last fields: materials, cost, the restitution and speed law, provenance, files."""
    return {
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
