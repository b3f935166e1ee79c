"""What the PyBullet backend's ``tune`` returns: ``(engine, params)`` for a scene group.

* :func:`tuned`: linear contactStiffness by least squares on a(t) (one height), or the speed
  law K = c v0^p over several (:mod:`.speed_law`);
* :func:`tuned_scheduled`: the per-step Hertz schedule (no fit);
* :func:`tuned_dissipative`: the Hunt–Crossley targets, linear K and C fitted together
  (:mod:`.restitution`) or the scheduled Hunt–Crossley stiffness (:mod:`.scheduled`), alpha
  re-derived per impact speed or constant (``alpha_mode``).
"""
from __future__ import annotations

from hertz_head_drop.engines.base import scene_heights
from hertz_head_drop.engines.hertz.alpha_mode import alpha_statement, check_alpha_mode, constant_alpha
from hertz_head_drop.engines.metrics import worst_err_pct
from hertz_head_drop.engines.pybullet.drop import PybulletEngine
from hertz_head_drop.engines.pybullet.fit import calibrate, scenes_for
from hertz_head_drop.engines.pybullet.restitution import (_diss_ok, _DissipativeLinearPybullet, dissipative_law,
                                                          errors_vs_dissipative)
from hertz_head_drop.engines.pybullet.scheduled import DissipativeScheduledPybullet
from hertz_head_drop.engines.pybullet.speed_law import _SpeedLawPybullet, stiffness_law


def tuned(scenes, timestep_s: float):
    """Linear contactStiffness, least squares on a(t): ``(engine, params)``. One height: a
    single fit; several: a fit per height and the law K = c v0^p (one linear K over
    0.15-2 m drifts by 8-19 % RMS, so the speed law is what is exported and run)."""
    base = scenes[0]       # its head and surface; every fit runs scenes_for(base, ..., timestep_s)
    hs = scene_heights(scenes)
    common = {"engine": "pybullet", "subject": base.head.name, "surface": base.surface.name, "criterion": "curve_lsq",
              "timestep_s": timestep_s, "mass_kg": base.mass_kg, "contact_stiffness_N_per_m1.5": base.stiffness_N_per_m1p5,
              "contactDamping": 0.0}
    if len(hs) == 1:
        cal = calibrate(base, heights_m=hs, timestep_s=timestep_s, criterion="curve_lsq")
        K = cal.params["contactStiffness"]
        worst = worst_err_pct(cal.achieved)
        params = {**common, "mode": cal.mode, "contactStiffness": float(f"{K:.6g}"), "converged": cal.converged,
                  "simulations": cal.simulations, "fit_wall_s": round(cal.wall_s, 3), "worst_err_pct": round(worst, 3)}
        return PybulletEngine(contact_stiffness=K, contact_damping=cal.params.get("contactDamping", 0.0)), params
    law = stiffness_law(base, heights_m=hs, timestep_s=timestep_s, criterion="curve_lsq")
    worst = worst_err_pct(law["fits"])
    params = {**common, "mode": "speed_law", "contactStiffness": law["law"], "converged": law["converged"],
              "simulations": law["simulations"], "worst_err_pct": round(worst, 3),
              "max_law_deviation_pct": round(law["max_law_deviation_pct"], 3)}
    return _SpeedLawPybullet(law), params


def tuned_scheduled(scenes, timestep_s: float):
    """PyBullet with contactStiffness = k sqrt(x) updated every step (needs a step callback)."""
    base = scenes[0]
    params = {"engine": "pybullet_scheduled", "subject": base.head.name, "surface": base.surface.name,
              "mode": "scheduled", "timestep_s": timestep_s, "mass_kg": base.mass_kg,
              "contact_stiffness_N_per_m1.5": base.stiffness_N_per_m1p5,
              "schedule": "contactStiffness = k sqrt(x) each step", "converged": True, "simulations": 0}
    return PybulletEngine(schedule="hertz"), params


def _alpha_choice(scenes, restitution: float, damping_formula: str, alpha_mode: str) -> dict:
    """The params' record of where alpha comes from: the mode, its sentence, and in the constant
    mode the alpha and the impact (median tuned height) it gives e at."""
    mode = check_alpha_mode(alpha_mode)
    if mode == "per_speed":
        return {"alpha_mode": mode, "alpha": alpha_statement(mode, restitution)}
    alpha, at = constant_alpha(scenes, restitution, damping_formula)
    return {"alpha_mode": mode, "alpha_s_per_m": alpha, "alpha_height_m": at.drop_height_m,
            "alpha_v0_mps": at.v0_mps, "alpha": alpha_statement(mode, restitution, alpha, at.drop_height_m)}


def tuned_dissipative(scenes, timestep_s: float, restitution: float, damping_formula: str = "exact",
                      scheduled_mode: bool = False, alpha_mode: str = "per_speed"):
    """``(engine, params)`` tuned to the Hunt–Crossley reference: linear K and C fitted together
    per height (speed laws over several heights), or the scheduled mode with the HC factor.
    ``alpha_mode`` (:mod:`engines.hertz.alpha_mode`): ``"per_speed"`` (default) alpha re-derived
    at every impact speed, e the target by construction; ``"constant"`` one alpha (the median
    tuned height's), the reference the same law, e varying with the impact speed."""
    base = scenes[0]       # its head and surface; every fit runs scenes_for(base, ..., timestep_s)
    hs = scene_heights(scenes)
    group = scenes_for(base, hs, timestep_s)
    choice = _alpha_choice(group, restitution, damping_formula, alpha_mode)
    v_ref = choice.get("alpha_v0_mps")
    common = {"subject": base.head.name, "surface": base.surface.name, "timestep_s": timestep_s,
              "mass_kg": base.mass_kg, "contact_stiffness_N_per_m1.5": base.stiffness_N_per_m1p5,
              "restitution": {"target": restitution, "damping_formula": damping_formula, **choice}}
    if scheduled_mode:
        eng = DissipativeScheduledPybullet(restitution, damping_formula, choice["alpha_mode"], v_ref)
        rows = [errors_vs_dissipative(eng.simulate(s), s, restitution, damping_formula, v_ref) for s in group]
        ok, worst, worst_e = _diss_ok(rows)
        params = {**common, "engine": "pybullet_scheduled", "mode": "scheduled",
                  "schedule": "contactStiffness = K_hertz (1 + alpha u) each step, contactDamping 0",
                  "converged": ok, "simulations": len(rows), "worst_err_pct": round(worst, 3),
                  "worst_restitution_err": round(worst_e, 4), "achieved": rows}
        return eng, params
    law = dissipative_law(base, hs, timestep_s, restitution, damping_formula, alpha_v0_mps=v_ref)
    ok, worst, worst_e = _diss_ok(law["fits"])
    params = {**common, "engine": "pybullet", "mode": "speed_law" if len(hs) > 1 else "single_height",
              "contactStiffness": law["stiffness"]["law"], "contactDamping": law["damping"]["law"],
              "converged": ok, "simulations": law["simulations"], "worst_err_pct": round(worst, 3),
              "worst_restitution_err": round(worst_e, 4), "achieved": law["fits"]}
    return _DissipativeLinearPybullet(law), params
