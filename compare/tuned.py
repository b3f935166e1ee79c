"""Adapters: calibrate an engine to the Hertz law of a group of scenes and hand back a
ready engine plus the parameters (by engine names) it was tuned to.

Each function takes the scenes that share one Hertz law (same head mass and k) and the
timestep, fits at every height among them jointly (one height: single-height mode), and
returns ``(engine, params)``. A fit that misses its tolerance is still returned, with
``converged: False`` in params, so that its departures are reported, not hidden.
"""
from __future__ import annotations


def _heights(scenes) -> list[float]:
    return sorted({round(s.drop_height_m, 9) for s in scenes})


def mujoco_for(scenes, timestep_s: float):
    from calibration import mujoco_fit
    from engines.mujoco_drop import MujocoEngine
    base = scenes[0].with_settings(timestep_s=timestep_s)
    hs = _heights(scenes)
    cal = mujoco_fit.calibrate(base, heights_m=hs if len(hs) > 1 else None)
    params = {"engine": "mujoco", "subject": base.head.name, "surface": base.surface.name, "mode": cal.mode,
              "timestep_s": timestep_s, "mass_kg": cal.mass_kg, "contact_stiffness_N_per_m1.5": cal.stiffness_N_per_m1p5,
              "solref": [round(float(v), 6) for v in cal.solref], "solimp": [float(f"{v:.6g}") for v in cal.solimp],
              "converged": cal.converged, "rollouts": cal.rollouts, "fit_wall_s": round(cal.wall_s, 3),
              "worst_err_pct": round(cal.worst_err_pct(), 3), "mujoco_version": cal.mujoco_version}
    return MujocoEngine(solref=cal.solref, solimp=cal.solimp), params


def pybullet_for(scenes, timestep_s: float):
    from calibration import pybullet_fit
    from engines.pybullet_drop import PybulletEngine
    base = scenes[0].with_settings(timestep_s=timestep_s)
    hs = _heights(scenes)
    cal = pybullet_fit.calibrate(base, heights_m=hs, timestep_s=timestep_s, criterion="curve_lsq")
    K = cal.params["contactStiffness"]
    worst = max(abs(a[k]) for a in cal.achieved for k in ("peak_accel_err_pct", "pulse_width_err_pct", "max_compression_err_pct"))
    params = {"engine": "pybullet", "subject": base.head.name, "surface": base.surface.name, "mode": cal.mode,
              "criterion": cal.criterion, "timestep_s": timestep_s, "mass_kg": base.mass_kg,
              "contact_stiffness_N_per_m1.5": base.stiffness_N_per_m1p5, "contactStiffness": float(f"{K:.6g}"),
              "contactDamping": cal.params.get("contactDamping", 0.0), "converged": cal.converged,
              "simulations": cal.simulations, "fit_wall_s": round(cal.wall_s, 3), "worst_err_pct": round(worst, 3)}
    return PybulletEngine(contact_stiffness=K, contact_damping=cal.params.get("contactDamping", 0.0)), params


def pybullet_scheduled_for(scenes, timestep_s: float):
    """PyBullet with contactStiffness = k sqrt(x) updated every step (needs a step callback)."""
    from engines.pybullet_drop import PybulletEngine
    base = scenes[0]
    params = {"engine": "pybullet_scheduled", "subject": base.head.name, "surface": base.surface.name,
              "mode": "scheduled", "timestep_s": timestep_s, "mass_kg": base.mass_kg,
              "contact_stiffness_N_per_m1.5": base.stiffness_N_per_m1p5,
              "schedule": "contactStiffness = k sqrt(x) each step", "converged": True, "simulations": 0}
    return PybulletEngine(schedule="hertz"), params
