"""The damped PyBullet export (a restitution below 1): linear contactStiffness K and
contactDamping C fitted together per height to the Hunt–Crossley reference
``m x'' = m g - k x^1.5 (1 + alpha xdot)`` (:func:`restitution.dissipative_law`), the speed
laws K = c v0^p and C = cC v0^pC, and a URDF holding the laws' K and C at the median height.

``achieved`` re-measures that constant K, C at every height against the reference; the
``restitution`` block lists, per height, alpha, the reference's e and the achieved e, and says
which alpha mode the reference used (:mod:`engines.hertz.alpha_mode`): ``per_speed`` (default)
re-derives alpha at every impact speed (the reference's e is the target by construction),
``constant`` keeps the median height's alpha (the reference's e then depends on the impact
speed). A linear damper (C u) is not the law's alpha k x^1.5 u: the achieved errors say how far
that takes it.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Any

from hertz_head_drop.engines.hertz.alpha_mode import alpha_statement, check_alpha_mode, constant_alpha
from hertz_head_drop.engines.pybullet.drop import PybulletEngine, pybullet_version
from hertz_head_drop.engines.pybullet.export import _ERR, _engine_settings
from hertz_head_drop.engines.pybullet.files import damped_status_text, snippet_text, urdf_text
from hertz_head_drop.engines.pybullet.restitution import (RESTITUTION_TOL, TOL_DISSIPATIVE_PCT, _diss_ok,
                                                          dissipative_law, errors_vs_dissipative)
from hertz_head_drop.engines.pybullet.speed_law import stiffness_for_speed
from hertz_head_drop.io import provenance, provenance_line, write_text

_ROW_KEYS = ("height_m",) + _ERR + ("rebound_velocity_ratio", "reference_restitution", "restitution_err")


def _alpha(scenes, restitution: float, damping_formula: str, alpha_mode: str) -> dict[str, Any]:
    """The alpha mode's record: its name and sentence, and in the constant mode the alpha and the
    impact (median height) it gives the restitution at."""
    mode = check_alpha_mode(alpha_mode)
    if mode == "per_speed":
        return {"alpha_mode": mode, "alpha": alpha_statement(mode, restitution)}
    alpha, at = constant_alpha(scenes, restitution, damping_formula)
    return {"alpha_mode": mode, "alpha_s_per_m": alpha, "alpha_height_m": at.drop_height_m, "alpha_v0_mps": at.v0_mps,
            "alpha": alpha_statement(mode, restitution, alpha, at.drop_height_m)}


def _fitted(scenes, timestep_s, heights, restitution, damping_formula, lateral_friction, v_ref):
    """(law, K, C, rows): the speed laws, their K and C at the median impact speed, and that
    constant contact's errors at every height (a row per scene)."""
    law = dissipative_law(scenes[0], heights, timestep_s, restitution, damping_formula, alpha_v0_mps=v_ref)
    v_mid = float(sorted(s.v0_mps for s in scenes)[len(scenes) // 2])
    K = stiffness_for_speed(law["stiffness"], v_mid)
    C = stiffness_for_speed(law["damping"], v_mid)
    eng = PybulletEngine(contact_stiffness=K, contact_damping=C, lateral_friction=lateral_friction)
    try:
        rows = [errors_vs_dissipative(eng.simulate(s), s, restitution, damping_formula, v_ref) for s in scenes]
    finally:
        eng.close()
    return law, K, C, rows


def export_damped(name, scenes, timestep_s, heights, out_dir, restitution, damping_formula, lateral_friction,
                  stem, argv=None, alpha_mode: str = "per_speed") -> dict[str, Any]:
    """Fit, write URDF, snippet and JSON (``<stem>_head.urdf``, ``<stem>_snippet.py``,
    ``<stem>.json`` in ``out_dir``) and return the JSON record."""
    s0 = scenes[0]
    choice = _alpha(scenes, restitution, damping_formula, alpha_mode)
    law, K, C, rows = _fitted(scenes, timestep_s, heights, restitution, damping_formula, lateral_friction,
                              choice.get("alpha_v0_mps"))
    out_dir = Path(out_dir)
    urdf_path, json_path, snip_path = (out_dir / f"{stem}_head.urdf", out_dir / f"{stem}.json",
                                       out_dir / f"{stem}_snippet.py")
    ok, worst, worst_e = _diss_ok(rows)
    prov = provenance(argv)
    meta = _record(name, s0, scenes, timestep_s, heights, K, C, lateral_friction, rows)
    meta.update({
        "converged": ok, "worst_err_pct": worst, "worst_restitution_err": worst_e,
        "meets_target": {"met": ok, "tol_pct": TOL_DISSIPATIVE_PCT, "worst_err_pct": worst,
                         "restitution_tol": RESTITUTION_TOL, "worst_restitution_err": worst_e},
        "simulations": law["simulations"] + len(rows),
        "message": (f"worst |err| {worst:.3f} % (tol {TOL_DISSIPATIVE_PCT} %), worst |restitution err| "
                    f"{worst_e:.4f} (tol {RESTITUTION_TOL}); a linear spring-damper cannot follow "
                    "k x^1.5 (1 + alpha xdot)"),
        "restitution": {"target": restitution, "damping_formula": damping_formula, **choice,
                        "damping_alpha_s_per_m": [r["damping_alpha_s_per_m"] for r in rows],
                        "reference": [r["reference_restitution"] for r in rows],
                        "achieved": [r["rebound_velocity_ratio"] for r in rows], "converged": ok},
        "stiffness_law": {k: law["stiffness"][k] for k in ("c", "p", "law", "max_law_deviation_pct")},
        "damping_law": {k: law["damping"][k] for k in ("c", "p", "law", "max_law_deviation_pct")},
        "fits": [{k: f.get(k) for k in ("height_m", "v0_mps", "contactStiffness", "contactDamping", "converged")}
                 for f in law["fits"]],
        "provenance": prov,
        "files": {"urdf": str(urdf_path), "json": str(json_path), "snippet": str(snip_path)},
    })
    status = damped_status_text(meta)
    write_text(urdf_path, urdf_text(name, s0.mass_kg, s0.head.radius_m, K, C, lateral_friction, pybullet_version(),
                                    status=f"{status} {provenance_line(prov, xml_comment=True)}"))
    write_text(snip_path, snippet_text(meta, urdf_path.name))
    write_text(json_path, json.dumps(meta, indent=2, default=float) + "\n")
    return meta


def _record(name, s0, scenes, timestep_s, heights, K, C, lateral_friction, rows) -> dict[str, Any]:
    """The damped record's first fields: engine, head, timestep and heights, criterion, settings,
    reference and the constant contact's achieved rows."""
    return {
        "engine": "pybullet", "engine_version": pybullet_version(), "subject": name, "surface": s0.surface.name,
        "mass_kg": s0.mass_kg, "radius_m": s0.head.radius_m,
        "contact_stiffness_N_per_m1.5": s0.stiffness_N_per_m1p5, "timestep_s": float(timestep_s),
        "heights_m": heights, "impact_speeds_mps": [s.v0_mps for s in scenes],
        "criterion": "least squares of peak, pulse, compression and restitution (K and C together)",
        "mode": "dissipative",
        **_engine_settings(K, C, lateral_friction, timestep_s, s0.gravity_mps2),
        "reference": "Hunt-Crossley with gravity: m x'' = m g - k x^1.5 (1 + alpha xdot), engines.hertz.dissipative",
        "achieved": [{k: r[k] for k in _ROW_KEYS} for r in rows],
    }
