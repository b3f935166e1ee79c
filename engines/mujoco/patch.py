"""MuJoCo ``--apply``: patch an exported contact into the head geoms of a user's model.

The contact is re-calibrated on a free sphere of the effective mass the head contact sees
(:mod:`engines.mujoco.effective_mass`) and ``diagexact`` is enabled, so that MuJoCo's force
``m_eff d (K d x + B xdot + g)`` uses that exact mass.
"""
from __future__ import annotations

import math
import os
from pathlib import Path

from hertz_head_drop.engines.mujoco.equivalent_sphere import EQUIV_SPHERE, _equivalent_sphere, uses_equivalent_sphere
from hertz_head_drop.engines.mujoco.model_file import _mj, load_mujoco_spec
from hertz_head_drop.engines.user_model import CheckError, IsolatedHead, _one_line


def calibrate_for_mass(params: dict, m_eff_kg: float) -> dict:
    """Re-calibrate an exported MuJoCo contact (its subject's k, heights, timestep and settings)
    on a free sphere whose mass is ``m_eff_kg`` (engines.mujoco.fit.calibrate). With
    ``diagexact`` the patched model then sees exactly that mass at the contact, so the law
    holds there without the compression-range drift of the S m/m' rescaling.

    A damped export with its restitution record (``--restitution`` e < 1) is re-fitted as it was
    made: S, the shape and D together against the Hunt-Crossley reference at ``m_eff_kg``
    (``calibrate(..., dissipation=...)``). Keeping D's damping force instead (D' = D m/m_eff, below)
    gave the 9mo head on a 3 kg torso a rebound of 0.825 for e = 0.75 (the re-fit: 0.746): a linear
    damping force's share of the energy falls with the mass behind it. Any other exported damping D
    keeps its damping force (D' = D m/m_eff)."""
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
    diss = _dissipation(params)
    cal = calibrate(sc, heights if len(heights) > 1 else None, dissipation=diss)
    D = (float(cal.solref[1]) if diss else
         float(params["solref"][1]) * float(params["mass_kg"]) / float(m_eff_kg))
    out = {"solref": [float(cal.solref[0]), D], "solimp": [float(v) for v in cal.solimp],
           "calibrated_mass_kg": float(m_eff_kg), "converged": bool(cal.converged),
           "worst_err_pct": float(cal.worst_err_pct()), "tol_pct": cal.tol_pct, "heights_m": heights,
           "rollouts": cal.rollouts}
    if diss:
        out["restitution"] = {k: cal.restitution[k] for k in ("target", "damping_formula", "D",
                                                              "rebound_velocity_ratio", "worst_restitution_err", "tol")}
    return out


def _dissipation(params: dict) -> dict | None:
    """The export's own dissipative target ({restitution, damping_formula}), None for an elastic one."""
    r = params.get("restitution")
    if not isinstance(r, dict) or r.get("target") is None or float(r["target"]) >= 1.0:
        return None
    return {"restitution": float(r["target"]), "damping_formula": r.get("damping_formula", "exact")}


def _patch_geoms(spec, model, head: IsolatedHead, solref, solimp, condim: int, strike_rot) -> dict:
    """The contact written into the head geoms (or the equivalent sphere that replaces them) and
    into their explicit ``<pair>``s: solref, solimp, condim, a priority above every other geom,
    margin and gap 0. Returns what was patched."""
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
    return {"names": names, "sphere": sphere, "pairs": pairs, "priority": priority}


def _patch_options(spec, head: IsolatedHead, params: dict, m_eff: float) -> float:
    """diagexact on, the effective mass and k stated as ``<numeric>``, the tuned timestep, mesh and
    texture directories absolute (the patched file is written elsewhere); returns the model's own timestep."""
    mujoco = _mj()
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
    return dt_model


def _comment(head: IsolatedHead, params: dict, impact: str, m_eff: float, recal: dict, condim: int, patched: dict,
             dt_model: float, dt_patched: float) -> str:
    """The XML comment the patched file starts with: what was changed and why."""
    solref, solimp, names, sphere, pairs = (recal["solref"], recal["solimp"], patched["names"], patched["sphere"],
                                            patched["pairs"])
    m_cal, priority = float(params["mass_kg"]), patched["priority"]
    comment = (f"<!-- patched by compare/check_model.py for the {impact} impact: the head contact sees an "
               f"effective mass of {m_eff:.6g} kg there; geoms {', '.join(names)} get solref {solref}, solimp "
               f"{solimp} (re-calibrated on a free sphere of {m_eff:.6g} kg; exported {params['solref']} for "
               f"{m_cal:g} kg), condim {condim}, priority {priority}, margin 0, gap 0; flag diagexact enabled (a "
               f"global option: every contact uses its exact effective mass); option timestep {dt_model:g} -> "
               f"{dt_patched:g} s (the contact holds only at the tuned timestep). For another "
               "effective mass or a changing one, use engines.mujoco.hertz_contact.MassScaledContact -->\n")
    if sphere:
        comment = comment.replace(" -->\n", f"; the head's {', '.join(r['name'] for r in head.records)} stop "
                                  f"colliding and a sphere {EQUIV_SPHERE} of radius {sphere['radius_m']:.5g} m "
                                  f"({sphere['radius_source']}) at {[round(v, 6) for v in sphere['centre_body_m']]} in "
                                  "the head body carries the contact: one head-plane contact, the head's own law -->\n")
    if pairs:
        comment = comment.replace(" -->\n", f"; <pair> {', '.join(pairs)} patched the same (a pair's own "
                                  "parameters override its geoms') -->\n")
    return comment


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
    spec, model = load_mujoco_spec(head.model_path)
    m_cal = float(params["mass_kg"])  # load_params checked it
    m_eff = float(head.mass_kg if m_eff_kg is None else m_eff_kg)
    recal = calibrate_for_mass(params, m_eff)
    solref, solimp = recal["solref"], recal["solimp"]
    condim = int(params.get("parameters", {}).get("condim", 1))
    patched = _patch_geoms(spec, model, head, solref, solimp, condim, strike_rot)
    dt_model = _patch_options(spec, head, params, m_eff)
    from hertz_head_drop.io import write_text
    try:
        xml = spec.to_xml()
    except Exception as e:
        raise CheckError(f"check_model: could not write the patched model: {_one_line(e)}") from None
    write_text(out_path, _comment(head, params, impact, m_eff, recal, condim, patched, dt_model,
                                  float(spec.option.timestep)) + xml)
    names, sphere, pairs, priority = patched["names"], patched["sphere"], patched["pairs"], patched["priority"]
    return {"file": str(out_path), "impact": impact, "geoms": names, "pairs": pairs,
            "equivalent_sphere": ({k: v for k, v in sphere.items() if k != "geom"} | {"replaces": [r["name"] for r in head.records]}
                                  if sphere else None), "solref": solref, "solimp": solimp,
            "condim": condim, "priority": priority, "margin": 0.0, "gap": 0.0, "diagexact": True,
            "effective_mass_kg": m_eff, "head_mass_kg": head.mass_kg, "exported_solref": list(params["solref"]),
            "exported_mass_kg": m_cal, "mass_rule": "re-calibrated on a free sphere of the effective mass, diagexact",
            "recalibration": recal,
            "exported_timestep_s": params.get("timestep_s"), "model_timestep_s": dt_model,
            "patched_timestep_s": float(spec.option.timestep)}
