"""Export a MuJoCo calibration of a registry subject: MJCF default class, stand-alone
drop scene and a JSON record (parameters, provenance, achieved errors vs Hertz).

``export(subject, timestep_s, heights_m, out_dir, **kw)`` is called by the CLI in
``calibration/export.py``. Files are written atomically (temp file in the same
directory, then ``os.replace``):

* ``mujoco_<subject>_default.xml``: ``<mujoco><default><default class="infant_head_<subject>">``
  with the geom solref/solimp/condim/priority, for ``<include file=.../>``;
* ``mujoco_<subject>_drop.xml``: complete drop scene (options, class, plane, free head
  with mass and 2/5 m R^2 inertia, touch sensor, one keyframe per calibrated height:
  centre 1 mm above the plane moving down at sqrt(v0^2 - 2 g gap), i.e. touching down
  at v0);
* ``mujoco_<subject>.json``.

(``<subject>`` is followed by ``_<surface>`` off aluminium.) An existing file is never
replaced unless ``force=True`` (:class:`FileExistsError` names it and its heights and
timestep). The JSON keeps ``converged`` (the optimiser stopped normally) apart from
``meets_target`` (the worst error over the heights is within the stated tolerance), and
every file's comment gives the achieved errors and the provenance (date, versions,
commit, command line).

Mass: solref's S (and D) are per unit effective mass; for a head of mass m' use
``S' = S m / m'`` (the JSON gives the rule and the unit-mass value).
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any, Sequence

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout

from hertz_head_drop.engines.mujoco.fit import MujocoCalibration, calibrate
from hertz_head_drop.engines.mujoco.timestep_search import max_timestep_within, scene_for
from hertz_head_drop.engines.base import Trajectory
from hertz_head_drop.engines.mujoco import scene_mjcf
from hertz_head_drop.engines.mujoco.drop import GAP_M, MujocoEngine
from hertz_head_drop.engines.mujoco.scene_mjcf import _f, class_name, drop_mjcf
from hertz_head_drop.scenes import registry
from hertz_head_drop.scenes.defaults import DEFAULT_TIMESTEP_S
from hertz_head_drop.scenes.scene import EngineSettings
from hertz_head_drop.io import provenance, provenance_line, write_text
from hertz_head_drop.scenes.scene import DropScene
from hertz_head_drop.engines.export_text import (achieved_line, file_stem, refuse_overwrite, target_verdict,
                                                 xml_comment)

_SETTINGS_KEYS = ("integrator", "solver", "cone", "condim", "duration_s")


def default_class_xml(cal: MujocoCalibration, indent: str = "    ") -> str:
    return scene_mjcf.default_class_xml(class_name(cal.subject), cal.radius_m, cal.condim, cal.solref, cal.solimp,
                                        indent=indent)


BODY_TOL = 0.02
BODY_NOTE = ("On a head attached to a body the contact sees the effective mass behind the head, which changes "
             "with the pose and during the pulse, and MuJoCo's force scales with it: this class holds where that "
             "effective mass is the mass above (within 2 %); for your fall run check-model with its apply and "
             "scenario options, or use hertz_head_drop.HeadContact in your loop.")


def _status(record: dict) -> str:
    t = record["meets_target"]
    verdict = "meets" if t["met"] else "does NOT meet"
    return (f"{verdict} its target: worst |error| {t['worst_err_pct']:.2f} % vs Hertz (tolerance {t['tol_pct']:g} %); "
            f"achieved {achieved_line(record['achieved'])}")


def snippet_xml(cal: MujocoCalibration, record: dict | None = None) -> str:
    status = f" This contact {_status(record)}. {provenance_line(record['provenance'], xml_comment=True)}." if record else ""
    return ("<!-- " + xml_comment(f"MuJoCo {mujoco.__version__} contact class for {cal.subject}: Hertz k="
            f"{cal.stiffness_N_per_m1p5:g} N/m^1.5, m={cal.mass_kg:g} kg, tuned at timestep {cal.timestep_s:g} s "
            f"({cal.integrator}), heights {cal.heights_m} m. The <option timestep> below sets that timestep: include "
            "this file after your own <option> (a later <option timestep> overrides it, and the law then no longer "
            f"holds). solref S is per unit mass: for mass m' use S' = S*{cal.mass_kg:g}/m'. priority=1 makes these "
            f"params govern contacts with priority-0 geoms. {BODY_NOTE}{status}") + " -->\n"
            f'<mujoco>\n  <option timestep="{_f(cal.timestep_s)}"/>\n  <default>\n' + default_class_xml(cal)
            + "  </default>\n</mujoco>\n")


def scene_xml(cal: MujocoCalibration, gravity_mps2: float = 9.81, gap_m: float = GAP_M, record: dict | None = None) -> str:
    """The stand-alone drop scene: the simulation's own template (:func:`.scene_mjcf.drop_mjcf`) with
    the calibrated contact and one keyframe per calibrated height."""
    status = xml_comment(_status(record) + ". " + provenance_line(record["provenance"], xml_comment=True)) if record else ""
    scene = scene_for(cal, cal.heights_m[0], gravity_mps2=gravity_mps2)
    return drop_mjcf(scene, cal.solref, cal.solimp, gap_m=gap_m, model_name=f"drop_{cal.subject}",
                     heights_m=cal.heights_m, status=status)


def simulate_mjcf(path: str | Path, cal: MujocoCalibration, height_m: float) -> Trajectory:
    """Load an exported drop MJCF, start from its keyframe for ``height_m`` and roll it out;
    returns the Trajectory with the engine's conventions."""
    model = mujoco.MjModel.from_xml_path(str(path))
    data = mujoco.MjData(model)
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, f"h{height_m:g}m")
    if key < 0:
        raise KeyError(f"{path}: no keyframe for height {height_m:g} m")
    mujoco.mj_resetDataKeyframe(model, data, key)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    x0 = np.empty(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, x0, spec)
    sc = scene_for(cal, height_m, model.opt.timestep, gravity_mps2=-float(model.opt.gravity[2]))
    eng = MujocoEngine(check_timestep=False)
    tau = eng.check_resolution(sc)
    n = eng.n_steps(sc, tau)
    states, sens = mj_rollout.rollout(model, data, x0[None, :], nstep=n)
    return eng._trajectory(sc, model, x0, states[0], sens[0], tau, 0)


def _record(scene: DropScene, cal: MujocoCalibration, diss: dict | None, paths: dict, argv) -> dict[str, Any]:
    """The JSON record: the subject, the parameters by their MuJoCo names, the mass rule, the
    achieved errors against the reference, the verdicts, provenance and the files written."""
    subject = scene.head.name
    keys = ("height_m", "peak_accel_err_pct", "pulse_width_err_pct", "max_compression_err_pct",
            "curve_rms_pct", "rebound_velocity_ratio", "mujoco", "hertz", "error", "reference_restitution",
            "restitution_err")
    achieved = [{k: a[k] for k in keys if k in a} for a in cal.achieved]
    return {
        "engine": "mujoco",
        "engine_version": mujoco.__version__,
        "subject": subject,
        "surface": scene.surface.name,
        "mass_kg": cal.mass_kg,
        "radius_m": cal.radius_m,
        "head": {"modulus_Pa": scene.head.modulus_Pa, "poisson": scene.head.poisson},
        "surface_material": {"modulus_Pa": scene.surface.modulus_Pa, "poisson": scene.surface.poisson},
        "contact_stiffness_N_per_m1.5": cal.stiffness_N_per_m1p5,
        "timestep_s": cal.timestep_s,
        "heights_m": cal.heights_m,
        "mode": cal.mode,
        "reference": ("Hertz with gravity during contact (m x'' = m g - k x^1.5), engines.hertz" if diss is None else
                      "Hunt-Crossley with gravity during contact (m x'' = m g - k x^1.5 (1 + alpha xdot)), "
                      "engines.hertz.dissipative"),
        # the engine parameters by their MuJoCo names, at top level and with the settings
        "solref": [float(v) for v in cal.solref],
        "solimp": [float(v) for v in cal.solimp],
        "parameters": {**cal.params(), "default_class": class_name(subject)},
        "mass_scaling": {"rule": "solref = (-S, -D) is per unit effective mass: F = m (d/dmax)^2 S x + "
                                 "m (d/dmax) D xdot + m d g, so for mass m' use S' = S m/m', D' = D m/m'",
                         "holds_for_mass_kg": cal.mass_kg,
                         "solref_per_unit_mass_kg": [cal.solref[0] * cal.mass_kg, cal.solref[1] * cal.mass_kg],
                         # the force is proportional to the effective mass the contact sees (diagexact): the law
                         # holds within BODY_TOL while m_eff stays within BODY_TOL of the mass it was built for
                         "built_for_m_eff_kg": cal.mass_kg,
                         "m_eff_range_within_2pct_kg": [cal.mass_kg * (1 - BODY_TOL), cal.mass_kg * (1 + BODY_TOL)],
                         "on_a_body": BODY_NOTE},
        "achieved": achieved,
        # converged: the optimiser's own stop; meets_target: the law holds within the stated tolerance
        "converged": cal.converged,
        "meets_target": target_verdict(achieved, cal.tol_pct),
        "calibration": {"rollouts": cal.rollouts, "simulations": cal.simulations, "wall_s": cal.wall_s,
                        "converged": cal.converged, "tol_pct": cal.tol_pct, "message": cal.message,
                        "start_solref": list(cal.start_solref), "start_solimp": list(cal.start_solimp)},
        "restitution": cal.restitution and {k: v for k, v in cal.restitution.items() if k != "elastic_achieved"},
        "provenance": provenance(argv),
        "files": {k: str(p) for k, p in paths.items()},
    }


def export(subject: str | DropScene, timestep_s: float | None, heights_m: Sequence[float] | None, out_dir,
           **kw: Any) -> dict:
    """Calibrate MuJoCo for ``subject`` (a registry name, or a DropScene for a custom head
    or surface) at ``timestep_s`` over ``heights_m`` (one height: single_height mode;
    several: one set fitted jointly) and write the three files.

    Keyword options: surface ("aluminium"), integrator/solver/cone/condim/duration_s
    (EngineSettings), max_rollouts (100), restitution (None or a target e, e.g. 0.75: the
    target becomes the Hunt–Crossley reference and solref's damping D is fitted with S and
    solimp; ``restitution`` in the record then holds D and the achieved restitution per
    height), damping_formula ("exact"), timestep_search (False: also run max_timestep_within),
    force (False: refuse to replace existing files), argv (the command line recorded).
    Returns the JSON record (a dict) with ``files`` listing the paths written.
    """
    out_dir = Path(out_dir)
    timestep_s = DEFAULT_TIMESTEP_S if timestep_s is None else float(timestep_s)
    heights = [float(h) for h in (heights_m or (0.15, 0.3, 0.6, 1.0, 2.0))]
    settings = EngineSettings(timestep_s=timestep_s, **{k: kw[k] for k in _SETTINGS_KEYS if k in kw})
    if isinstance(subject, DropScene):
        scene = subject.with_(height_m=heights[0], contact_velocity_mps=None).with_settings(
            timestep_s=timestep_s, **{k: kw[k] for k in _SETTINGS_KEYS if k in kw})
    else:
        scene = registry.drop(registry.canonical_subject(subject), kw.get("surface", "aluminium"), heights[0],
                              settings=settings)
    subject = scene.head.name
    stem = file_stem("mujoco", scene)
    paths = {"default_class_mjcf": out_dir / f"{stem}_default.xml",
             "scene_mjcf": out_dir / f"{stem}_drop.xml", "json": out_dir / f"{stem}.json"}
    refuse_overwrite(paths, bool(kw.get("force", False)))
    diss = None
    if kw.get("restitution") is not None and float(kw["restitution"]) != 1.0:
        # stiffness, shape and damping fitted together to the Hunt-Crossley reference
        diss = {"restitution": float(kw["restitution"]), "damping_formula": kw.get("damping_formula", "exact")}
    cal = calibrate(scene, heights, max_rollouts=int(kw.get("max_rollouts", 100)), dissipation=diss)
    record = _record(scene, cal, diss, paths, kw.get("argv"))
    if cal.mode == "single_height":
        from hertz_head_drop.engines.mujoco import BACKEND
        record["single_height_note"] = BACKEND.single_height_note
    if kw.get("timestep_search"):
        record["timestep_search"] = max_timestep_within(cal)
    write_text(paths["default_class_mjcf"], snippet_xml(cal, record))
    write_text(paths["scene_mjcf"], scene_xml(cal, gravity_mps2=scene.gravity_mps2, record=record))
    write_text(paths["json"], json.dumps(record, indent=2, default=float) + "\n")
    return record
