"""Adapters: calibrate an engine to the Hertz law of a group of scenes and hand back a
ready engine plus the parameters (by engine names) it was tuned to.

Each function takes the scenes that share one Hertz law (same head mass and k) and the
timestep, fits at every height among them jointly (one height: single-height mode), and
returns ``(engine, params)``. A fit that misses its tolerance is still returned, with
``converged: False`` in params, so that its departures are reported, not hidden.
"""
from __future__ import annotations

from calibration import worst_err_pct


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


class _SpeedLawPybullet:
    """A linear PyBullet contact whose contactStiffness follows the fitted law
    K = c v0^p for the scene's impact speed (what a user who knows the speed does)."""

    name = "pybullet"

    def __init__(self, law: dict):
        from engines.pybullet_drop import PybulletEngine
        self.law = law
        self.engine = PybulletEngine(contact_stiffness=law["c"])

    def simulate(self, scene):
        from calibration.pybullet_fit import stiffness_for_speed
        self.engine.contact_stiffness = stiffness_for_speed(self.law, scene.v0_mps)
        return self.engine.simulate(scene)


def pybullet_for(scenes, timestep_s: float):
    """Linear contactStiffness, least squares on a(t). One height: a single fit; several:
    a fit per height and the law K = c v0^p (one linear K over 0.15-2 m drifts by 8-19 %
    RMS, so the speed law is what is exported and run)."""
    from calibration import pybullet_fit
    from engines.pybullet_drop import PybulletEngine
    base = scenes[0].with_settings(timestep_s=timestep_s)
    hs = _heights(scenes)
    common = {"engine": "pybullet", "subject": base.head.name, "surface": base.surface.name, "criterion": "curve_lsq",
              "timestep_s": timestep_s, "mass_kg": base.mass_kg, "contact_stiffness_N_per_m1.5": base.stiffness_N_per_m1p5,
              "contactDamping": 0.0}
    if len(hs) == 1:
        cal = pybullet_fit.calibrate(base, heights_m=hs, timestep_s=timestep_s, criterion="curve_lsq")
        K = cal.params["contactStiffness"]
        worst = worst_err_pct(cal.achieved)
        params = {**common, "mode": cal.mode, "contactStiffness": float(f"{K:.6g}"), "converged": cal.converged,
                  "simulations": cal.simulations, "fit_wall_s": round(cal.wall_s, 3), "worst_err_pct": round(worst, 3)}
        return PybulletEngine(contact_stiffness=K, contact_damping=cal.params.get("contactDamping", 0.0)), params
    law = pybullet_fit.stiffness_law(base, heights_m=hs, timestep_s=timestep_s, criterion="curve_lsq")
    worst = worst_err_pct(law["fits"])
    params = {**common, "mode": "speed_law", "contactStiffness": law["law"], "converged": law["converged"],
              "simulations": law["simulations"], "worst_err_pct": round(worst, 3),
              "max_law_deviation_pct": round(law["max_law_deviation_pct"], 3)}
    return _SpeedLawPybullet(law), params


def pybullet_scheduled_for(scenes, timestep_s: float):
    """PyBullet with contactStiffness = k sqrt(x) updated every step (needs a step callback)."""
    from engines.pybullet_drop import PybulletEngine
    base = scenes[0]
    params = {"engine": "pybullet_scheduled", "subject": base.head.name, "surface": base.surface.name,
              "mode": "scheduled", "timestep_s": timestep_s, "mass_kg": base.mass_kg,
              "contact_stiffness_N_per_m1.5": base.stiffness_N_per_m1p5,
              "schedule": "contactStiffness = k sqrt(x) each step", "converged": True, "simulations": 0}
    return PybulletEngine(schedule="hertz"), params
