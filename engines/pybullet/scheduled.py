"""PyBullet's per-step stiffness schedules evaluated against the references: the elastic
Hertz schedule (:func:`scheduled`, no fit) and the Hunt–Crossley schedule
``K = K_hertz (1 + alpha u)`` (:class:`DissipativeScheduledPybullet`), whose alpha is either
re-derived per impact speed or one constant (``alpha_mode``, :mod:`engines.hertz.alpha_mode`).
The schedules themselves (K from the state before each step) are in :mod:`.drop`.
"""
from __future__ import annotations

import time
from typing import Callable, Sequence

from hertz_head_drop.engines.hertz.alpha_mode import alpha_of, check_alpha
from hertz_head_drop.engines.pybullet.drop import PybulletEngine, pybullet_version
from hertz_head_drop.engines.pybullet.fit import _ERR_KEYS, PybulletCalibration, _subject_name, evaluate_params
from hertz_head_drop.engines.pybullet.restitution import dissipative_reference
from hertz_head_drop.scenes import DropScene
from hertz_head_drop.scenes.defaults import DEFAULT_TIMESTEP_S


def scheduled(subject: str | DropScene, heights_m: Sequence[float] = (0.15, 0.30, 2.0),
              timestep_s: float = DEFAULT_TIMESTEP_S, schedule: str | Callable = "hertz",
              surface: str = "aluminium", tol_pct: float = 2.5) -> PybulletCalibration:
    """Scheduled-stiffness mode: no fit, just evaluate ``schedule`` (K updated every step)
    and report the errors; ``converged`` means every peak/pulse/compression error is
    within ``tol_pct``."""
    t0 = time.perf_counter()
    rows = evaluate_params(subject, heights_m, timestep_s, schedule=schedule, surface=surface)
    ok = all(abs(r[k]) <= tol_pct for r in rows for k in _ERR_KEYS[:3])
    return PybulletCalibration(
        params={"contactStiffness": None, "contactDamping": 0.0, "lateralFriction": 0.5,
                "schedule": schedule if isinstance(schedule, str) else getattr(schedule, "__name__", "callable")},
        criterion="schedule", timestep_s=float(timestep_s), heights_m=[float(h) for h in heights_m],
        simulations=len(rows), wall_s=time.perf_counter() - t0, converged=ok,
        achieved=[{k: r[k] for k in ("height_m",) + _ERR_KEYS} for r in rows], subject=_subject_name(subject),
        mode="scheduled", evaluations=len(rows),
        message=f"every peak/pulse/compression error within {tol_pct} %" if ok else
                f"some peak/pulse/compression error exceeds {tol_pct} %",
        extra={"details": rows, "pybullet_version": pybullet_version()})


def hunt_crossley_schedule(k: float, mass_kg: float, alpha: float, g: float = 9.81):
    """Scheduled stiffness carrying the Hunt–Crossley factor: ``K = K_hertz (1 + alpha u_n)``
    with K_hertz of :func:`drop.hertz_schedule`, so Bullet's ``K x_{n+1}`` ~= k x_n^1.5 (1 + alpha
    u_n); contactDamping stays 0 (a constant C would add a force linear in u). The factor is
    floored at 1e-9 (K must stay > 0), i.e. the force is ~0 where the law's force is."""
    from hertz_head_drop.engines.pybullet.drop import hertz_schedule
    base = hertz_schedule(k, mass_kg, g)

    def schedule(x_m, u_mps, dt_s):
        return base(x_m, u_mps, dt_s) * max(1.0 + alpha * u_mps, 1e-9)
    schedule.__name__ = f"hunt_crossley_schedule(k={k:g}, alpha={alpha:g})"
    return schedule


class DissipativeScheduledPybullet:
    """Scheduled PyBullet with the Hunt–Crossley factor (:func:`hunt_crossley_schedule`).

    alpha per scene: ``alpha_mode="per_speed"`` (default) the dissipative reference's own alpha
    for that impact (e = ``restitution`` at every height by construction); ``"constant"`` the
    alpha that gives ``restitution`` at the impact speed ``alpha_v0_mps``, the same at every
    height (e then depends on the impact speed).
    """

    name = "pybullet_scheduled"

    def __init__(self, restitution: float, damping_formula: str = "exact", alpha_mode: str = "per_speed",
                 alpha_v0_mps: float | None = None):
        self.restitution, self.damping_formula = restitution, damping_formula
        self.alpha_mode = check_alpha(alpha_mode, alpha_v0_mps)
        self.alpha_v0_mps = alpha_v0_mps
        self.engine = PybulletEngine(schedule="hertz")

    def alpha(self, scene) -> float:
        if self.alpha_mode == "constant":
            return alpha_of(scene, self.restitution, self.damping_formula, "constant", self.alpha_v0_mps)
        ref, _ = dissipative_reference(scene, self.restitution, self.damping_formula)
        return ref.info["dissipation"]["damping_alpha_s_per_m"]

    def simulate(self, scene):
        self.engine.schedule = hunt_crossley_schedule(scene.stiffness_N_per_m1p5, scene.mass_kg, self.alpha(scene),
                                                      scene.gravity_mps2)
        return self.engine.simulate(scene)
