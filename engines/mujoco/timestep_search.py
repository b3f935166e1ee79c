"""How coarse a timestep a MuJoCo calibration stands (``export --timestep-search``, the targets
table): the calibrated contact re-run, not refitted, over a grid of timesteps against Hertz.
Times s, errors percent."""
from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from hertz_head_drop.engines.base import EngineError
from hertz_head_drop.engines.hertz import peaks_gravity
from hertz_head_drop.engines.mujoco.drop import MujocoEngine
from hertz_head_drop.engines.mujoco.fit import MujocoCalibration, _fast_metrics
from hertz_head_drop.scenes import DropScene


def scene_for(cal: MujocoCalibration, height_m: float, timestep_s: float | None = None,
              gravity_mps2: float = 9.81) -> DropScene:
    """A drop scene carrying exactly what the calibration holds for (m, R, k, settings)."""
    from hertz_head_drop.scenes.scene import EngineSettings, Head, Surface
    head = Head(name=cal.subject, mass_kg=cal.mass_kg, radius_m=cal.radius_m, modulus_Pa=1e6, poisson=0.45,
                stiffness_N_per_m1p5=cal.stiffness_N_per_m1p5)
    surf = Surface(name=cal.surface, modulus_Pa=70e9, poisson=0.33)
    st = EngineSettings(timestep_s=timestep_s or cal.timestep_s, integrator=cal.integrator, solver=cal.solver,
                        cone=cal.cone, condim=cal.condim)
    return DropScene(name=f"{cal.subject}_{height_m:g}m", head=head, surface=surf, height_m=float(height_m),
                     settings=st, gravity_mps2=gravity_mps2)


def max_timestep_within(cal: MujocoCalibration, tol_pct: float = 1.0, grid=None,
                        heights_m: Sequence[float] | None = None) -> dict[str, Any]:
    """Largest timestep (on ``grid``, default 24 log-spaced values 1e-5..2e-3 s) at which
    the calibrated parameters stay within ``tol_pct`` of Hertz in peak acceleration at
    every calibrated height, *and* every finer grid timestep does too (contiguous from
    the finest). Parameters are not refitted per timestep. Returns the table as well."""
    grid = np.geomspace(1e-5, 2e-3, 24) if grid is None else np.sort(np.asarray(grid, float))
    heights = list(heights_m or cal.heights_m)
    eng = MujocoEngine(solref=cal.solref, solimp=cal.solimp, check_timestep=False)
    rows, best, best_all, ok, ok_all = [], None, None, True, True
    for dt in grid:
        worst = {"peak": 0.0, "pulse": 0.0, "xmax": 0.0}
        for h in heights:
            sc = scene_for(cal, h, float(dt))
            hp = peaks_gravity(sc.mass_kg, sc.stiffness_N_per_m1p5, sc.v0_mps, sc.gravity_mps2)
            ref = {"peak": float(hp.peak_accel_mps2), "pulse": float(hp.pulse_width_s),
                   "xmax": float(hp.max_compression_m)}
            try:
                s = _fast_metrics(eng.simulate(sc))
            except EngineError:
                s = None
            for key in worst:
                err = math.inf if s is None else abs(100 * (s[key] / ref[key] - 1))
                worst[key] = max(worst[key], err)
        rows.append({"timestep_s": float(dt), "worst_peak_accel_err_pct": float(worst["peak"]),
                     "worst_pulse_width_err_pct": float(worst["pulse"]),
                     "worst_max_compression_err_pct": float(worst["xmax"])})
        ok = ok and worst["peak"] <= tol_pct
        ok_all = ok_all and max(worst.values()) <= tol_pct
        best = float(dt) if ok else best
        best_all = float(dt) if ok_all else best_all
    return {"max_timestep_s": best, "max_timestep_all_metrics_s": best_all, "tol_pct": tol_pct,
            "limited_by_grid": best is not None and best >= float(grid[-1]), "heights_m": heights, "grid": rows,
            "calibrated_at_s": cal.timestep_s}
