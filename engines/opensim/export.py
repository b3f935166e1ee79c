"""OpenSim export: a drop model ``.osim`` with the tuned ``HuntCrossleyForce``, the force's
XML element to paste into a model's ``<ForceSet>``, and the JSON record.

The force is native Hertz/Hunt-Crossley (see .drop): exporting means writing k as Simbody's
per-surface stiffness (s = 2^1.5 E_c, E_c = 3 k / (4 sqrt(R)) on *both* contact geometries),
the dissipation c (alpha = 1.5 c; 0 = elastic) and the integrator setting that reproduced the
exact Hertz reference within tolerance at the tuned heights.
"""
from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Any, Sequence

import opensim as osim

from hertz_head_drop.engines.base import GAP_M, Trajectory
from hertz_head_drop.engines.opensim.drop import (COORD, FORCE, STIFFNESS_FACTOR, OpensimEngine, build_model,
                                                  model_xml, opensim_version)
from hertz_head_drop.engines.export_text import file_stem, refuse_overwrite, xml_comment
from hertz_head_drop.engines.opensim.fit import TOL_PCT, TOL_RESTITUTION, achieved, meets, tuned, worst
from hertz_head_drop.io import provenance, provenance_line, write_text
from hertz_head_drop.scenes import DropScene, registry


def write_osim(path: Path, scene, engine: OpensimEngine, comment: str = "") -> str:
    """The drop model of ``scene`` with ``engine``'s contact as an .osim file; the slider's
    default value and speed are the drop's start (GAP_M above the plane, touching at v0).
    ``comment``: an XML comment placed after the XML declaration."""
    p = engine.params(scene)
    model = build_model(scene.mass_kg, scene.head.radius_m, p["contact_modulus_Pa"], scene.gravity_mps2,
                        engine.c, name=f"hertz_drop_{scene.head.name}")
    model.finalizeConnections()
    coord = model.updCoordinateSet().get(COORD)
    coord.setDefaultValue(scene.head.radius_m + GAP_M)
    coord.setDefaultSpeedValue(-math.sqrt(scene.v0_mps ** 2 - 2 * scene.gravity_mps2 * GAP_M))
    coord.setRangeMin(-10.0)
    coord.setRangeMax(10.0)
    text = model_xml(model)
    if comment:
        decl, nl, rest = text.partition("\n") if text.startswith("<?xml") else ("", "", text)
        text = decl + nl + f"<!-- {xml_comment(comment)} -->\n" + rest
    write_text(Path(path), text)
    return text


def worst_at(rows) -> tuple[float, str, float]:
    """(|error| %, metric, height m) of the worst graded error in ``rows`` (fit.worst's value)."""
    return max((abs(v), k.replace("_err_pct", "").replace("_", " "), r["height_m"])
               for r in rows for k, v in r.items() if k.endswith("_err_pct"))


def start_note(scenes) -> str:
    """The impact the exported .osim starts (the first tuned height's speed), said in its comment."""
    s0 = scenes[0]
    v_start = math.sqrt(s0.v0_mps ** 2 - 2 * s0.gravity_mps2 * GAP_M)
    start = (f"The .osim model starts the drop from {s0.drop_height_m:g} m, the first tuned height: the slider's "
             f"default value is R + {GAP_M * 1e3:g} mm and its default speed -{v_start:.4g} m/s, so the head touches "
             f"the plane at the impact speed v0 = {s0.v0_mps:.4g} m/s; set the default speed for another drop.")
    return start


def dissipation_note(c_file, restitution, damping_formula, c_height_m=None, rows=None, scenes=None,
                     alpha: str | None = None) -> str:
    """Elastic, or the file's constant c and the speed-dependent restitution it gives (``rows``:
    :func:`fit.achieved` of the file's force at ``scenes``), and what the graded reference's e
    rests on (``alpha``: :func:`engines.hertz.alpha_mode.alpha_statement`)."""
    if restitution is None:
        return "Dissipation 0: elastic, restitution 1 at every impact speed."
    text = (f"Dissipation c = {c_file:.6g} s/m (alpha = 1.5 c = {1.5 * c_file:.6g} s/m): the c for restitution "
            f"{restitution:g} ({damping_formula}) at the median tuned height"
            + (f" ({c_height_m:g} m)" if c_height_m is not None else "") + ". Hunt-Crossley with a constant c gives "
            "a restitution that depends on the impact speed (alpha v0 sets it)")
    if rows and scenes:
        text += ": this file gives e = " + "; ".join(
            f"{r['rebound_velocity_ratio']:.3f} at {s.drop_height_m:g} m (v0 {s.v0_mps:.3g} m/s)"
            for r, s in zip(rows, scenes))
    return text + "." + (f" Graded against the Hunt-Crossley reference with {alpha}." if alpha else "")


def force_element(osim_text: str) -> str:
    """The ``<HuntCrossleyForce>`` element of an .osim text (to paste into a ``<ForceSet>``)."""
    m = re.search(r"[ \t]*<HuntCrossleyForce name=\"%s\">.*?</HuntCrossleyForce>" % FORCE, osim_text, re.S)
    return m.group(0) if m else ""


def load_model(path) -> tuple[Any, dict]:
    """An exported (or any single-sphere) drop .osim: the model and its head body's mass, sphere
    radius and the HuntCrossleyForce's stiffness/dissipation (first ContactParameters set; the
    4.6 bindings do not wrap the others)."""
    model = osim.Model(str(path))
    hc = next(osim.HuntCrossleyForce.safeDownCast(model.getForceSet().get(i))
              for i in range(model.getForceSet().getSize())
              if model.getForceSet().get(i).getConcreteClassName() == "HuntCrossleyForce")
    cgs = model.getContactGeometrySet()
    sphere = next(osim.ContactSphere.safeDownCast(cgs.get(i)) for i in range(cgs.getSize())
                  if cgs.get(i).getConcreteClassName() == "ContactSphere")
    model.finalizeConnections()
    body = model.getBodySet().get(sphere.getFrame().findBaseFrame().getName())
    R = sphere.getRadius()
    E_c = hc.getStiffness() / STIFFNESS_FACTOR
    return model, {"mass_kg": body.getMass(), "radius_m": R, "contact_modulus_Pa": E_c,
                   "contact_stiffness_N_per_m1.5": 4.0 / 3.0 * E_c * math.sqrt(R),
                   "dissipation": hc.getDissipation(), "gravity_mps2": -model.getGravity().get(1)}


def simulate_osim(path, scene, **engine_kw) -> Trajectory:
    """Re-simulate an exported .osim file's own model (its mass, sphere and force) for ``scene``'s
    impact speed; ``scene`` supplies the speed and timestep only."""
    model, p = load_model(path)
    eng = OpensimEngine(k_N_per_m1p5=p["contact_stiffness_N_per_m1.5"], dissipation_c_s_per_m=p["dissipation"],
                        **engine_kw)
    head = scene.head.__class__(scene.head.name, p["mass_kg"], p["radius_m"], scene.head.modulus_Pa,
                                scene.head.poisson, stiffness_N_per_m1p5=p["contact_stiffness_N_per_m1.5"])
    return eng.simulate(scene.with_(head=head), model=model)


def _scenes(subject, heights: list[float], dt: float, surface: str) -> list[DropScene]:
    """The drop scenes at ``heights`` of a registry subject on ``surface``, or of a given DropScene."""
    if isinstance(subject, DropScene):
        return [subject.with_(height_m=h, contact_velocity_mps=None).with_settings(timestep_s=dt) for h in heights]
    name0 = registry.canonical_subject(subject)
    return [registry.drop(name0, surface, h).with_settings(timestep_s=dt) for h in heights]


def _file_contact(tuned_eng: OpensimEngine, scenes, k: float, restitution, damping_formula, v_ref):
    """(c in the file, its height, the file's engine, its rows): the one constant c an .osim holds
    (the median tuned height's c; in the constant alpha mode that alpha / 1.5) and the errors of
    that force at every height against the reference (``v_ref``: the constant-alpha law)."""
    cs = sorted(tuned_eng.dissipation_c(s, k) for s in scenes)
    c_file = cs[len(cs) // 2]
    eng = OpensimEngine(dissipation_c_s_per_m=c_file, integrator=tuned_eng.integrator, accuracy=tuned_eng.accuracy,
                        samples_per_pulse=tuned_eng.samples_per_pulse)
    rows = achieved(eng, scenes, restitution, damping_formula, v_ref)   # what the written file gives, per height
    c_height = next(s.drop_height_m for s in scenes if tuned_eng.dissipation_c(s, k) == c_file)
    return c_file, c_height, eng, rows


def export(subject, timestep_s: float, heights_m: Sequence[float], out_dir, surface: str = "aluminium",
           force: bool = False, argv=None, restitution: float | None = None, damping_formula: str = "exact",
           alpha_mode: str = "per_speed", **_: Any) -> dict[str, Any]:
    """Tune (choose the integrator setting) for ``subject`` (a registry name, or a DropScene for
    a custom head or surface) at ``heights_m`` and write ``opensim_<subject>_drop.osim``,
    ``..._force.xml`` and ``....json`` to ``out_dir`` (existing files refused unless ``force``).

    With ``restitution`` the force's dissipation is Simbody's c = alpha / 1.5 of the Hunt-Crossley
    law at that restitution. An .osim holds one constant c while the law's alpha varies with the
    impact speed (alpha ~ (1 - e) / v0), so the file holds the c of the median tuned height and
    ``achieved`` re-measures that constant c at every height (restitution error included), against
    the reference of ``alpha_mode``: ``"per_speed"`` (default) alpha re-derived per impact speed
    (e the target at every height), ``"constant"`` the file's own alpha (e varying with the speed).
    """
    out_dir = Path(out_dir)
    heights = [float(h) for h in heights_m]
    if not heights:
        raise ValueError("export: heights_m is empty")
    dt = float(timestep_s)
    scenes = _scenes(subject, heights, dt, surface)
    s0 = scenes[0]
    stem = file_stem("opensim", s0)
    paths = {"osim": out_dir / f"{stem}_drop.osim", "force_xml": out_dir / f"{stem}_force.xml",
             "json": out_dir / f"{stem}.json"}
    refuse_overwrite(paths, force)
    restitution = None if restitution is None or float(restitution) == 1.0 else float(restitution)
    tuned_eng, params = tuned(scenes, dt, restitution, damping_formula, alpha_mode)
    choice = params.get("restitution", {})
    k = s0.stiffness_N_per_m1p5
    c_file, c_height, eng, rows = _file_contact(tuned_eng, scenes, k, restitution, damping_formula,
                                                choice.get("alpha_v0_mps"))
    c_height = choice.get("alpha_height_m", c_height)   # constant alpha: every height's c is the file's
    ok = meets(rows)
    prov = provenance(argv)
    start = start_note(scenes)
    diss = dissipation_note(c_file, restitution, damping_formula, c_height, rows, scenes, choice.get("alpha"))
    w, metric, wh = worst_at(rows)
    graded = (f"worst |error| vs the reference {w:.3g} % ({metric} at {wh:g} m) over "
              f"{', '.join(f'{h:g}' for h in heights)} m ({'meets' if ok else 'does NOT meet'} the {TOL_PCT:g} % target)")
    text = write_osim(paths["osim"], s0, eng,
                      comment=f"hertz-head-drop: {s0.head.name} on {s0.surface.name}, OpenSim HuntCrossleyForce with "
                              f"the Hertz k = {k:.6g} N/m^1.5 for a {s0.head.radius_m:g} m sphere; {graded}. {start} "
                              f"{diss} {provenance_line(prov, xml_comment=True)}")
    record = _record(s0, scenes, dt, heights, restitution, damping_formula, eng, tuned_eng, c_file, rows, ok, params,
                     choice)
    record.update({"provenance": prov, "tuned_for": f"{start} {diss}",
                   "files": {k2: str(v) for k2, v in paths.items()}})
    write_text(paths["force_xml"], "<!-- " + xml_comment(
               f"hertz-head-drop: {s0.head.name} on {s0.surface.name}, k = {k:.6g} N/m^1.5 for a {s0.head.radius_m:g} m "
               f"sphere; {graded}. {diss}") + " -->\n" + force_element(text) + "\n")
    write_text(paths["json"], json.dumps(record, indent=2, default=float) + "\n")
    return record


def _record(s0, scenes, dt, heights, restitution, damping_formula, eng, tuned_eng, c_file, rows, ok, params,
            choice) -> dict[str, Any]:
    """The export's JSON record, up to its provenance."""
    k = s0.stiffness_N_per_m1p5
    p = eng.params(s0)
    return {
        "engine": "opensim", "engine_version": opensim_version(), "subject": s0.head.name, "surface": s0.surface.name,
        "mass_kg": s0.mass_kg, "radius_m": s0.head.radius_m,
        "contact_stiffness_N_per_m1.5": k, "timestep_s": dt, "heights_m": heights, "mode": "native_hertz",
        "reference": ("Hertz with gravity during contact (m x'' = m g - k x^1.5), engines.hertz" if restitution is None
                      else "Hunt-Crossley with gravity during contact (m x'' = m g - k x^1.5 (1 + alpha xdot)), "
                           f"restitution {restitution:g} by {damping_formula}, engines.hertz.dissipative"),
        "engine_parameters": {"k_N_per_m1p5": k,
                              "stiffness": p["HuntCrossleyForce.stiffness"], "dissipation": c_file,
                              "static_friction": 0.0, "dynamic_friction": 0.0, "viscous_friction": 0.0,
                              "rule": "set this stiffness on both the head's ContactSphere and the floor's "
                                      "ContactHalfSpace: Simbody combines E^(-2/3) = s1^(-2/3) + s2^(-2/3), so "
                                      "E_c = s / 2^1.5 and F = 4/3 E_c sqrt(R) x^1.5 = k x^1.5"},
        "contact_modulus_Pa": p["contact_modulus_Pa"],
        "integrator": {"method": eng.integrator, "accuracy": eng.accuracy, "samples_per_pulse": eng.samples_per_pulse,
                       "max_step_s": dt},
        "achieved": rows, "worst_err_pct": round(worst(rows), 5), "tol_pct": TOL_PCT,
        "converged": params["converged"],
        "meets_target": {"met": ok, "tol_pct": TOL_PCT, "worst_err_pct": worst(rows),
                         **({"restitution_tol": TOL_RESTITUTION,
                             "worst_restitution_err": max(abs(r["restitution_err"]) for r in rows)}
                            if restitution is not None else {})},
        "restitution": None if restitution is None else {
            "target": restitution, "damping_formula": damping_formula, "dissipation_c_in_file": c_file,
            "alpha_in_file_s_per_m": 1.5 * c_file,
            "c_per_height": [{"height_m": s.drop_height_m, "c": tuned_eng.dissipation_c(s, k)} for s in scenes],
            **{key: v for key, v in choice.items() if key not in ("target", "damping_formula")}},
        "settings_tried": params["settings_tried"],
    }
