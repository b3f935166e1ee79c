"""OpenSim "calibration": the contact law is native (F = k x^1.5 exactly, see .drop), so
calibrating means choosing the cheapest integrator setting that reproduces the exact Hertz
reference (gravity during contact) within TOL_PCT on every metric at every tuned height.

Settings are tried from the cheapest: (Verlet accuracy, reports per pulse). The first whose
worst error over peak acceleration, pulse width, max compression and time to peak is within
TOL_PCT is returned; if none is, the most accurate one is returned with ``converged: False``
and its measured errors.
"""
from __future__ import annotations

import time

from hertz_head_drop.engines.base import scene_heights
from hertz_head_drop.engines.hertz import HertzEngine
from hertz_head_drop.engines.hertz.alpha_mode import (ConstantAlphaReference, alpha_statement, check_alpha_mode,
                                                    constant_alpha)
from hertz_head_drop.engines.metrics import metrics
from hertz_head_drop.engines.opensim.drop import OpensimEngine, opensim_version

TOL_PCT = 0.1                                   # issue target: each metric within 0.1 % of exact Hertz
TOL_RESTITUTION = 0.02                          # dissipative target: restitution within 0.02 of the reference
LADDER = ((1e-3, 1100), (1e-4, 1100), (1e-5, 2200), (1e-6, 4400))   # (accuracy, reports per pulse), cheapest first
COMPARED = ("peak_accel_g", "pulse_width_ms", "max_compression_mm", "time_to_peak_ms")


def achieved(engine: OpensimEngine, scenes, restitution=None, damping_formula="exact",
             alpha_v0_mps: float | None = None) -> list[dict]:
    """Per scene: the engine's metrics, the reference's (elastic Hertz, or the Hunt-Crossley
    law at ``restitution``: alpha per impact speed, or with ``alpha_v0_mps`` the constant alpha
    that gives it at that speed), the error in % of each compared metric and, dissipative, the
    restitution error (absolute)."""
    hz = (HertzEngine(contact_gravity=True, restitution=restitution, damping_formula=damping_formula)
          if restitution is None or alpha_v0_mps is None
          else ConstantAlphaReference(restitution, damping_formula, alpha_v0_mps))
    out = []
    for s in scenes:
        m, mh = metrics(engine.simulate(s)), metrics(hz.simulate(s))
        row = {"height_m": s.drop_height_m, "opensim": {q: m[q] for q in COMPARED}, "hertz": {q: mh[q] for q in COMPARED}}
        row.update({f"{q.rsplit('_', 1)[0]}_err_pct": (m[q] / mh[q] - 1) * 100 for q in COMPARED})
        if restitution is not None:
            row.update(rebound_velocity_ratio=m["rebound_velocity_ratio"],
                       reference_restitution=mh["rebound_velocity_ratio"],
                       restitution_err=m["rebound_velocity_ratio"] - mh["rebound_velocity_ratio"])
        out.append(row)
    return out


def meets(rows) -> bool:
    return worst(rows) <= TOL_PCT and all(abs(r.get("restitution_err", 0.0)) <= TOL_RESTITUTION for r in rows)


def worst(rows) -> float:
    return max(abs(v) for r in rows for k, v in r.items() if k.endswith("_err_pct"))


def alpha_choice(scenes, restitution: float | None, damping_formula: str = "exact",
                 alpha_mode: str = "per_speed") -> dict:
    """Where the damped engine's alpha comes from (:mod:`engines.hertz.alpha_mode`): the mode, its
    sentence and, constant, the alpha, the height and impact speed it gives ``restitution`` at
    (the median of ``scenes``); {} for an elastic run."""
    mode = check_alpha_mode(alpha_mode)
    if restitution is None:
        return {}
    if mode == "per_speed":
        return {"alpha_mode": mode, "alpha": alpha_statement(mode, restitution)}
    alpha, at = constant_alpha(list(scenes), restitution, damping_formula)
    return {"alpha_mode": mode, "alpha_s_per_m": alpha, "alpha_height_m": at.drop_height_m, "alpha_v0_mps": at.v0_mps,
            "alpha": alpha_statement(mode, restitution, alpha, at.drop_height_m)}


def tuned(scenes, timestep_s: float, restitution: float | None = None, damping_formula: str = "exact",
          alpha_mode: str = "per_speed"):
    """``(OpensimEngine, params)`` for the Hertz law shared by ``scenes`` at ``timestep_s``
    (the integrator's largest step); with ``restitution``, for the Hunt-Crossley law (Simbody's
    own force law: c = alpha / 1.5), alpha re-derived per impact (``alpha_mode="per_speed"``,
    the default) or one constant alpha, the median tuned height's (``"constant"``: the
    reference is the same law, and e varies with the impact speed)."""
    restitution = None if restitution is None or float(restitution) == 1.0 else float(restitution)
    base = [s.with_settings(timestep_s=timestep_s) for s in scenes]
    by_height = {h: next(s for s in base if round(s.drop_height_m, 9) == h) for h in scene_heights(base)}
    choice = alpha_choice(by_height.values(), restitution, damping_formula, alpha_mode)
    v_ref = choice.get("alpha_v0_mps")
    t0, tried = time.perf_counter(), []
    for acc, spp in LADDER:
        eng = OpensimEngine(accuracy=acc, samples_per_pulse=spp, restitution=restitution,
                            damping_formula=damping_formula, alpha_mode=alpha_mode, alpha_v0_mps=v_ref)
        rows = achieved(eng, by_height.values(), restitution, damping_formula, v_ref)
        tried.append({"accuracy": acc, "samples_per_pulse": spp, "worst_err_pct": round(worst(rows), 5)})
        if meets(rows):
            break
    s0 = base[0]
    params = {"engine": "opensim", "subject": s0.head.name, "surface": s0.surface.name,
              "mode": "native_hertz", "timestep_s": timestep_s, "mass_kg": s0.mass_kg,
              "contact_stiffness_N_per_m1.5": s0.stiffness_N_per_m1p5, **eng.params(s0),
              "converged": meets(rows), "tol_pct": TOL_PCT, "simulations": len(tried) * len(rows),
              "fit_wall_s": round(time.perf_counter() - t0, 3), "worst_err_pct": round(worst(rows), 5),
              "settings_tried": tried, "achieved": rows, "opensim_version": opensim_version()}
    if choice:
        params["restitution"] = {"target": restitution, "damping_formula": damping_formula, **choice}
    return eng, params
