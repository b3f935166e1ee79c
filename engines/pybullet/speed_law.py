"""PyBullet contactStiffness fitted per impact speed: K fitted at each height by
:func:`.fit.calibrate` and the law K = c v0^p (least squares in log-log), for a user who
knows the impact speed; a linear K fitted at one height drifts as v0^0.4 (see :mod:`.fit`).
"""
from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

from hertz_head_drop.engines.pybullet.drop import PybulletEngine
from hertz_head_drop.engines.pybullet.fit import _ERR_KEYS, _subject_name, calibrate, scenes_for
from hertz_head_drop.scenes import DropScene
from hertz_head_drop.scenes.defaults import DEFAULT_TIMESTEP_S


def stiffness_law(subject: str | DropScene, heights_m: Sequence[float] = (0.15, 0.30, 0.60, 1.0, 2.0),
                  timestep_s: float = DEFAULT_TIMESTEP_S, criterion: str = "curve_lsq", contact_damping: float = 0.0,
                  surface: str = "aluminium") -> dict[str, Any]:
    """Fit K at each impact speed and the law K = c v0^p (least squares in log-log).

    Returns c, p, the per-height fits (height_m, v0_mps, K, converged, simulations) and
    the largest relative deviation of the law from the fitted K; pick K for a known
    impact speed with :func:`stiffness_for_speed`."""
    fits = []
    for s in scenes_for(subject, heights_m, timestep_s, surface):
        cal = calibrate(s, [s.drop_height_m], timestep_s, criterion, contact_damping)
        fits.append({"height_m": s.drop_height_m, "v0_mps": s.v0_mps, "contactStiffness": cal.contact_stiffness,
                     "converged": cal.converged, "simulations": cal.simulations,
                     **{k: cal.achieved[0][k] for k in _ERR_KEYS}})
    v = np.array([f["v0_mps"] for f in fits])
    K = np.array([f["contactStiffness"] for f in fits])
    p, logc = np.polyfit(np.log(v), np.log(K), 1)
    c = float(math.exp(logc))
    dev = float(np.max(np.abs(c * v ** p / K - 1.0)) * 100.0)
    return {"subject": _subject_name(subject), "criterion": criterion, "timestep_s": float(timestep_s),
            "c": c, "p": float(p), "law": f"contactStiffness = {c:.6g} * v0^{p:.4f} (N/m, v0 in m/s)",
            "max_law_deviation_pct": dev, "fits": fits,
            "simulations": int(sum(f["simulations"] for f in fits)),
            "converged": all(f["converged"] for f in fits)}


def stiffness_for_speed(law: dict[str, Any], v0_mps: float) -> float:
    """contactStiffness from a :func:`stiffness_law` result for a known impact speed."""
    return float(law["c"] * float(v0_mps) ** law["p"])



class _SpeedLawPybullet:
    """A linear PyBullet contact whose contactStiffness follows the fitted law
    K = c v0^p for the scene's impact speed (what a user who knows the speed does)."""

    name = "pybullet"

    def __init__(self, law: dict):
        self.law = law
        self.engine = PybulletEngine(contact_stiffness=law["c"])

    def simulate(self, scene):
        self.engine.contact_stiffness = stiffness_for_speed(self.law, scene.v0_mps)
        return self.engine.simulate(scene)
