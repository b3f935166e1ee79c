"""check_model's report text: ``report.md`` (:func:`report_md`) and the console lines
(:func:`console_lines`), both from the check's record; nothing here runs a drop or writes a file.
"""
from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from hertz_head_drop import engines
from hertz_head_drop.compare.check_grade import GRADED


def _fmt(v) -> str:
    if isinstance(v, float):
        return "inf" if math.isinf(v) else ("" if math.isnan(v) else f"{v:.4g}")
    return str(v)


def _reference_law(hertz_kw: dict) -> str:
    """The law of the Hertz column: elastic, or Hunt-Crossley for a restitution below 1."""
    e = hertz_kw.get("restitution")
    if e is None or float(e) == 1.0:
        return "m x'' = m g - k x^1.5 (engines.hertz, gravity during contact)"
    return (f"m x'' = m g - k x^1.5 (1 + alpha xdot) (Hunt-Crossley, restitution {float(e):g}, damping formula "
            f"{hertz_kw.get('damping_formula', 'exact')}; engines.hertz.dissipative, gravity during contact)")


def report_md(rec: dict, rows: pd.DataFrame, fits: pd.DataFrame, falls=()) -> str:
    from hertz_head_drop.compare.report import md_table
    tol = rec["tolerance_pct"]
    L = [f"# Model check: `{Path(rec['model']).name}` {rec['selector']} `{rec['head']}` vs the {rec['subject']} law", ""]
    L += [f"**Verdict ({', '.join(rec.get('verdict_stages', [rec['verdict_stage']]))}): "
          f"{'PASS' if rec['passed'] else 'FAIL'}** - tolerance on |departure from "
          f"Hertz|: peak acceleration, pulse width, compression {tol['peak_accel_g']:g} %, HIC15 {tol['hic15']:g} %.", ""]
    L += _setup_md(rec) + _geometry_md(rec, fits)
    for stage in rows.stage.unique():
        d = rows[rows.stage == stage]
        L += [f"## Pass/fail: {stage}" + (" (against the exact force-law contact in the same whole model; `hertz` "
                                          "is that reference)" if stage == "whole_model" else
                                          " (isolated head: the certification-style drop, valid for that test "
                                          "only)"),
              "",
              md_table(d[["height_m", "metric", "unit", "model", "hertz", "departure_pct", "tol_pct", "pass",
                          "test_mean", "corridor_low", "corridor_high", "inside_corridor", "corridor_source"]]), ""]
    L += ["Corridors are the infant test mean +- 1 SD (data/infant_drop_tests.csv, all directions; aluminium only); "
          "empty where the paper gives no SD or no test at that height.", ""]
    if rec.get("whole_model"):
        L += whole_model_md(rec["whole_model"], rec)
    if falls:
        from hertz_head_drop.compare import own_fall
        L += own_fall.report_md(falls)
    for key, stage in (("applied", "applied"), ("applied_whole", "whole_model")):
        if rec.get(key):
            a = rec[key]
            L += [f"## Applied parameters ({a.get('impact', 'isolated head')})", "",
                  f"Patched model: `{Path(a['file']).name}` (re-checked above as `{stage}`).", "",
                  "```", *(f"{k}: {v}" for k, v in a.items() if k not in ("file", "changeDynamics_per_height")),
                  "```", ""]
    if rec["notes"]:
        L += ["## Notes", "", *(f"- {n}" for n in rec["notes"]), ""]
    L += ["![acceleration](figures/check_accel.png)", "", "![force-compression](figures/check_force_compression.png)", ""]
    return "\n".join(L) + "\n"


def _setup_md(rec: dict) -> list[str]:
    """The report's "Protocol" section: engine, timestep, heights, the isolated head, the reference."""
    L = ["## Protocol", "",
          f"- Engine {rec['engine']}, timestep {rec['timestep_s']:g} s"
          + (f" (the model's own: {rec['model_timestep_s']:g} s)" if rec.get("model_timestep_s") else "")
          + f"; drops from {', '.join(f'{h:g}' for h in rec['heights_m'])} m onto {rec['surface']}.",
          f"- Isolated head: the {rec['selector']} `{rec['head']}` as a free rigid body, mass {rec['head_mass_kg']:.4g} kg "
          f"({rec['mass_source']}); principal inertia {', '.join(f'{v:.4g}' for v in rec['inertia_kg_m2'])} kg m^2; "
          + _site_md(rec) + ", with no rotation.",
          f"- Mass that governs: {rec['mass_governing']}. The {rec['subject']} subject's own head mass is "
          f"{rec['subject_mass_kg']:.4g} kg.",
          f"- Reference: {rec['reference']['law']}, k = {rec['reference']['stiffness_N_per_m1p5']:.4g} N/m^1.5 "
          f"({rec['reference']['stiffness_source']}), m = {rec['head_mass_kg']:.4g} kg.",
          f"- Head contact parameters as found: `{rec['head_contact']}`.", ""]
    for note in engines.backend(rec["engine"]).report_notes():
        L += [f"- {note}", ""]
    return L


def _geometry_md(rec: dict, fits: pd.DataFrame) -> list[str]:
    """The report's "Contact geometry" section and the force-law fits."""
    from hertz_head_drop.compare.report import md_table
    g = rec["geometry"]
    L = ["## Contact geometry", "",
          f"Touching shape: {g['shape']} ({g['curvature_note']}; {g['n_touching']} shape(s) touch first: "
          f"{', '.join(g['touching'])}). Principal radii at the lowest point: "
          f"{', '.join(_fmt(r) for r in g['principal_radii_m'])} m.", "",
          f"**Effective contact radius (1/mean curvature): {_fmt(g['effective_radius_m'])} m**; Gaussian radius "
          f"sqrt(R1 R2): {_fmt(g['gaussian_radius_m'])} m; the {rec['subject']} head radius is "
          f"{g['subject_radius_m']:.4g} m (departure {_fmt(g['effective_radius_departure_pct'])} %). "
          + ("The head is a sphere at the contact." if g["is_sphere"] else
             "The head is not a sphere: "
             + ("its surface is locally spherical at the contact (equal principal curvatures) but with this radius, "
                "not its size." if g["equal_principal_curvatures"] else
                "its curvature at the contact differs between directions, or it is flat or edged there "
                "(a line, face or edge contact is not a Hertz point contact).")),
          "", f"Hertz k from this radius with the subject's E* = {rec['reference']['effective_modulus_Pa']:.4g} Pa: "
          f"{_fmt(rec['reference']['stiffness_from_model_radius_N_per_m1p5'])} N/m^1.5 (not used for grading).", "",
          "Measured force law (loading branch): F = k_eff x^1.5 least squares, and the exponent n of F = c x^n; "
          "`radius_from_force_m` inverts k_eff = 4/3 E* sqrt(R) with the subject's E* (Hertz gives n = 1.5).", ""]
    cols = ["stage", "height_m", "k_eff_N_per_m1p5", "exponent", "radius_from_force_m", "curve_rms_pct", "max_tilt_deg",
            "max_head_contacts", "second_strike_ms"]
    L += [md_table(fits[cols]), ""]
    return L


def whole_model_md(w: dict, rec: dict) -> list[str]:
    """The report section of the whole-model stage."""
    from hertz_head_drop.compare.report import md_table
    per = pd.DataFrame(w["per_height"])
    L = ["## Whole model, head leading", "",
         f"The whole model (`{Path(w['model']).name}`, root body `{w['root_body']}`, all joints with their damping, "
         "stiffness and limits, actuators passive) turned rigidly about its centre of mass in the reference pose "
         f"qpos0 by {w['rotation_deg']:.4g} deg (the minimal rotation that points the direction from its centre of "
         "mass to the head's centre straight down), its head's lowest point "
         f"{w['gap_m'] * 1e3:g} mm above the same plane as the isolated drop, every part falling at the speed that "
         "brings the head down at v0 = sqrt(2 g h); internal joints start at rest.", "",
         f"- Measured motion: the head's centre (its COM point) on body `{w['head_body']}`, the body that owns the "
         f"head geoms ({', '.join(w['head_geoms'])}); acceleration = d(vz)/dt + g of that point (a head "
         "accelerometer), force = the plane's normal force on the head geoms alone. Compression = that point's "
         "drop below its touchdown height.",
         f"- Masses: isolated head {w['head_mass_kg']:.4g} kg; body `{w['head_body']}` {w['head_body_mass_kg']:.4g} kg; "
         f"whole model {w['total_mass_kg']:.4g} kg.",
         "- Effective mass at the contact: m_eff = (contact impulse, integral of F dt over the head's force pulse) / "
         "(the head's upward velocity change over it with gravity's share g t taken out); the isolated head gives "
         "m_eff = its own mass. `m_eff_loading_kg` is the same up to the head's stop (vertical velocity 0). "
         "The governing mass is the candidate mass m_eff is closest to (by ratio). Check of the force measurement: "
         "`momentum_mass_kg` = impulse / (the whole model's COM velocity change + g t) equals the whole model's mass "
         "when only the head touches. m_eff < whole-model mass exactly when the head's velocity changes more than "
         "the COM's (the body behind the head is still moving down onto it); a body rebounding off a head that stays "
         "down would give m_eff above it. `mass_at_peak_force_kg` = F / a at the force peak: the mass behind the "
         "head at that instant (it sets the peak acceleration, and is below m_eff when the rest of the body joins "
         "in only later in the pulse).",
         "- Grading: the native head contact (as found, or patched for this impact with `apply=...`) against the "
         "**exact force-law reference in the same whole model**: the native head-plane contact excluded and "
         "F = k x^1.5 (the age group's k) applied at the head's deepest point each step. It is part of the verdict. "
         "`force_law_ratio_at_peak` = F / (k x^1.5) at the native force peak (1 for the Hertz law; x = the head's "
         "penetration). `hertz_peak_accel_m_eff_g` is the closed-form Hertz peak with m_eff (same k, v0) and "
         "`hertz_peak_accel_head_mass_g` with the head's own mass, to show what the mass behind the head changes.", ""]
    cols = ["height_m", "peak_accel_g", "reference_peak_accel_g", "force_law_ratio_at_peak", "max_head_contacts",
            "pulse_width_ms", "max_compression_mm", "peak_force_N", "m_eff_kg",
            "m_eff_loading_kg", "head_mass_kg", "total_mass_kg", "governing_mass", "other_geom_contact"]
    L += [md_table(per[cols]), ""]
    cols2 = ["height_m", "hertz_peak_accel_head_mass_g", "peak_accel_departure_vs_head_mass_pct",
             "hertz_peak_accel_m_eff_g", "hertz_m_eff_vs_head_mass_pct", "impulse_Ns", "delta_v_mps",
             "delta_v_com_mps", "momentum_mass_kg", "mass_at_peak_force_kg", "head_separated", "pulse_end_ms"]
    L += [md_table(per[cols2]), ""]
    for r in w["per_height"]:
        gov = (f"the {r['governing_mass']} mass governs" if r["governing_mass"] else
               "no single mass governs: other parts touched the plane during the head's pulse"
               if r.get("other_geom_contact") else "the governing mass is undetermined (no velocity change)")
        L.append(f"- {r['height_m']:g} m: m_eff = {_fmt(r['m_eff_kg'])} kg, so **{gov}** "
                 f"({_fmt(r['governing_mass_kg'])} kg)"
                 + ("; another geom touched the plane during the head's contact: " + ", ".join(r["other_geoms"])
                    + " (the head did not lead alone)" if r["other_geom_contact"] else
                    "; no other geom touched the plane during the head's contact") + ".")
    return L + [""]


def _site_md(rec: dict) -> str:
    s = rec.get("impact_site") or {}
    if "direction_head_frame" not in s:
        return "dropped in its reference-pose orientation (impact site: its lowest point there)"
    return (f"impact site **{s['site']}** (head-frame direction {', '.join(f'{v:.3g}' for v in s['direction_head_frame'])}; "
            "+x forehead, +y left, +z crown): turned "
            f"{s['turn_from_reference_pose_deg']:.1f} deg from its reference pose so that this point strikes; the "
            "whole_model=True stage strikes the same site")



# -- the console ---------------------------------------------------------------------------
def _stage_lines(rec: dict, rows: pd.DataFrame) -> list[str]:
    """One line per graded metric of the verdict's stages, and one per whole-model height."""
    d = rows[rows.stage.isin(rec["verdict_stages"]) & rows.metric.isin(GRADED)]
    L = (["isolated head (the certification-style drop; valid for that test only):"]   # the falls below are the
         if rec.get("own_falls") else [])                                                # user's own model
    L += [f"{r.stage:>11} {r.height_m:5.2f} m {r.metric:>20}: {r.model:10.4g} vs Hertz {r.hertz:10.4g} "
          f"({r.departure_pct:+8.2f} %, tol {r.tol_pct:g} %) {'PASS' if r['pass'] else 'FAIL'}" for _, r in d.iterrows()]
    L += [f"whole_model {r['height_m']:5.2f} m: peak {r['peak_accel_g']:.4g} g (force-law reference "
          f"{r['reference_peak_accel_g']:.4g} g), F/(k x^1.5) at the force peak {r['force_law_ratio_at_peak']:.4g}, "
          f"m_eff {r['m_eff_kg']:.4g} kg (head {r['head_mass_kg']:.4g} kg, whole model {r['total_mass_kg']:.4g} kg)"
          for r in (rec.get("whole_model") or {}).get("per_height", [])]
    return L


def _patch_lines(rec: dict) -> list[str]:
    """What the tool changed in the user's model (the patched files), said on the console."""
    L = []
    for key in ("applied", "applied_whole"):
        ap_ = rec.get(key)
        if ap_ and ap_.get("file"):
            L.append(f"  patched {Path(ap_['file']).name}: head geoms {', '.join(ap_.get('geoms', []))} get solref "
                     f"{ap_.get('solref')}, solimp {ap_.get('solimp')}, condim {ap_.get('condim')}"
                     + (" (frictionless)" if ap_.get("condim") == 1 else "") + f", priority {ap_.get('priority')}"
                     + ("; diagexact enabled (a global option: every contact of the model now uses its exact "
                        "effective mass)" if ap_.get("diagexact") else "")
                     + (f"; timestep {ap_['model_timestep_s']:g} -> {ap_['patched_timestep_s']:g} s"
                        if ap_.get("patched_timestep_s") and ap_.get("model_timestep_s") != ap_.get("patched_timestep_s")
                        else ""))
    return L


def _fall_lines(rec: dict) -> list[str]:
    """One line per set-up of each of the user's own falls."""
    L = []
    for r in rec.get("own_falls", []):
        for su in r["setups"]:
            m, dep = su["metrics"], su["departures_pct"]
            if not m.get("head_strike"):
                L.append(f"  own fall {r['scenario']} {su['setup']}: no head strike (not graded)")
                continue
            L.append(f"  own fall {r['scenario']} {su['setup']}: m_eff {m['m_eff_touchdown_kg']:.4g} kg, F/(k x^1.5) "
                     f"{m['force_law_ratio_at_peak']:.4g} at the peak ({m['force_law_ratio_min']:.4g}-"
                     f"{m['force_law_ratio_max']:.4g}), peak {dep['peak_accel_g']:+.2f} %, pulse "
                     f"{dep['pulse_width_ms']:+.2f} %, compression {dep['max_compression_mm']:+.2f} %, HIC15 "
                     f"{dep['hic15']:+.2f} % vs the force law in that fall: {'PASS' if su['passed'] else 'FAIL'}")
    return L


def protocol_lines(prec: dict) -> list[str]:
    """The console lines of a protocol's grading: one per height and rule, then its verdict."""
    from hertz_head_drop.compare import protocols
    L = []
    for g in prec["per_height"]:
        for r in g["rules"]:
            word = "not graded" if r["pass"] is None else ("PASS" if r["pass"] else "FAIL")
            L.append(f"   protocol {g['height_m']:5.3f} m {r['rule']:>24}: {r['measured']:10.4g} {r['unit']} "
                     f"(limit {r['limit']}) {word}")
    return L + [f"protocol {prec['protocol']}: {protocols.verdict_word(prec)}"]


def console_lines(res) -> list[str]:
    """Everything ``check_model`` prints for a :class:`compare.check_api.CheckResult`, in order."""
    rec = res.record
    L = [] if res.protocol_only else _stage_lines(rec, res.rows) + _patch_lines(rec) + _fall_lines(rec)
    if res.protocol is not None:
        L += protocol_lines(res.protocol)
    held = [f"{r['scenario']}: {Path(su['metrics']['model_file']).name}" for r in rec.get("own_falls", [])
            for su in r["setups"] if su["metrics"].get("verdict_setup") and su["passed"]]
    return L + [f"check_model: {res.message}; report {res.out / 'report.md'}"
                + (f" (the file that holds in each fall graded: {'; '.join(held)})" if held and res.success else "")]
