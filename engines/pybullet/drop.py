"""PyBullet head-drop engine: a multibody sphere on a plane with a linear contact spring.

PyBullet's ``contactStiffness K`` / ``contactDamping C`` make the normal force the
backward-Euler (implicit) linear spring-damper ``F_{n+1} = K x_{n+1} + C u_{n+1}``
(x penetration, u = dx/dt). A linear spring cannot reproduce Hertz ``k x^1.5`` in peak
and pulse width at once (see ``engines.pybullet.fit``); the *scheduled* mode updates
``contactStiffness`` before every step so that the linear law follows Hertz.

Scene set-up (one ``p.DIRECT`` client per engine instance, reused across drops):

* static plane (GEOM_PLANE) given a practically rigid contact (contactStiffness 1e30,
  contactDamping 0) because Bullet combines the two bodies' stiffnesses in series and
  *adds* their dampings (a plane left at Bullet's default would add damping 0.1);
* a multibody (not maximal-coordinate) sphere of the head's mass and radius, loaded from the
  URDF text the export writes (:func:`engines.pybullet.head_urdf.urdf_text`: one template,
  issue 24 rule 3), solid-sphere inertia 2/5 m R^2 from the file (stored in info);
* ``fixedTimeStep = scene.settings.timestep_s``, ``numSubSteps = 0`` (sub-steps would
  divide the reported normal force), linear and angular damping 0, restitution 0
  unless asked (Bullet multiplies the two bodies' restitutions, so the plane gets 1);
* the drop **starts at touchdown**: centre at z = R (penetration exactly 0) with
  vz = -v0 exactly (v0 = ``scene.v0_mps``), t = 0 at that instant; gravity acts
  throughout (compare with ``HertzEngine(contact_gravity=True)``).

Measurement: Bullet's reported ``normalForce`` is an impulse/dt of the last solver
pass and depends on sub-stepping, so the acceleration is measured from the base
velocity per step, ``a_net = dvz/dt = -dv/dt`` (v = -vz is the compression rate), the
robust measure; the contact force is ``force_N = m (a_net + g)`` (gravity removed) and
``a_mps2 = force_N / m``; ``x_m = R - z_centre``; ``v_mps = -vz``. Sample n is the state
after n steps; the force of step n -> n+1 is assigned to sample n+1 (backward Euler).

Scheduled stiffness needs a per-step callback, i.e. the user must drive
``stepSimulation`` themselves and call ``changeDynamics(head, -1, contactStiffness=K,
contactDamping=C)`` before every step; ``p.setRealTimeSimulation`` cannot do it.
``schedule="hertz"`` uses ``K = k sqrt(x_n) x_n / x_pred`` (see :func:`hertz_schedule`;
the backward-Euler force then equals ``k x_n^1.5``, within ~0.05 % of Hertz peaks at dt
1e-4); ``"hertz_sqrt"`` is the literal ``K = k sqrt(max(x_n, floor))`` (1.2-3 % low); a
callable ``schedule(x_m, u_mps, dt_s) -> K`` replaces either.

Pitfall found here: PyBullet's default ``contactSlop`` 1e-5 m shifts the spring
(``F = K (x - 1e-5)``); the engine sets ``contactSlop = 0`` so that F = K x + C u exactly.
"""
from __future__ import annotations

import math
import re
from functools import lru_cache
from pathlib import Path
from typing import Any, Callable

import numpy as np

from hertz_head_drop.engines.base import MIN_STEPS_PER_PULSE, STEPS_AFTER_REBOUND, EngineError, Trajectory, require_steps
from hertz_head_drop.engines.metrics import _crossing
from hertz_head_drop.engines.hertz import pulse_and_compression
from hertz_head_drop.engines.pybullet.head_urdf import load_head, urdf_text
from hertz_head_drop.engines.pybullet.quiet import import_pybullet
from hertz_head_drop.scenes import DropScene

PLANE_STIFFNESS = 1e30      # effectively rigid in series with the head's K
SCHEDULE_FLOOR_M = 1e-7     # penetration floor for the scheduled K (K > 0 at touchdown)


@lru_cache(maxsize=1)
def pybullet_version() -> str:
    p = import_pybullet()
    try:
        from importlib.metadata import version
        return version("pybullet")
    except Exception:  # pragma: no cover
        return str(getattr(p, "getAPIVersion", lambda: "?")())


def hertz_schedule(k: float, mass_kg: float | None = None, g: float = 9.81,
                   floor_m: float = SCHEDULE_FLOOR_M) -> Callable[[float, float, float], float]:
    """Energy-consistent Hertz schedule (``schedule="hertz"``).

    Bullet's force is backward Euler, ``F = K x_{n+1}``; choosing
    ``K = k sqrt(x_n) * x_n / x_pred`` with the predicted end-of-step penetration
    ``x_pred = x_n + u_n dt + (g - k x_n^1.5 / m) dt^2`` makes ``F ~= k x_n^1.5`` (a
    symplectic-Euler Hertz force), which removes the implicit scheme's numerical damping
    (``K dt``) that makes the plain ``k sqrt(x_n)`` schedule lose 1.5-3 % of peak at
    dt 1e-4. At touchdown/separation (x_n or x_pred below ``floor_m``) it falls back to
    ``k sqrt(max(x_n, x_pred, floor))``; the correction factor is capped at 4.
    """
    def schedule(x_m: float, u_mps: float, dt_s: float) -> float:
        xp = x_m + u_mps * dt_s
        if mass_kg is not None:
            xp += dt_s * dt_s * (g - k * max(x_m, 0.0) ** 1.5 / mass_kg)
        if x_m <= floor_m or xp <= floor_m:
            return k * math.sqrt(max(xp, x_m, floor_m))
        return k * math.sqrt(x_m) * min(x_m / xp, 4.0)
    schedule.__name__ = f"hertz_schedule(k={k:g})"
    return schedule


def sqrt_schedule(k: float, floor_m: float = SCHEDULE_FLOOR_M) -> Callable[[float, float, float], float]:
    """The literal schedule ``K = k sqrt(max(x_n, floor))`` (``schedule="hertz_sqrt"``);
    first order, 1.2-3 % low in peak acceleration at dt 1e-4 (implicit damping K dt)."""
    def schedule(x_m: float, u_mps: float, dt_s: float) -> float:
        return k * math.sqrt(max(x_m, floor_m))
    schedule.__name__ = f"sqrt_schedule(k={k:g})"
    return schedule


SCHEDULES = ("hertz", "hertz_sqrt")


def check_timestep(scene: DropScene) -> float:
    """Raise TimestepTooCoarseError unless dt resolves the analytic Hertz pulse (the rule of
    :func:`engines.base.require_steps`, its fix worded for PyBullet). Returns the analytic pulse
    width (gravity during contact), s."""
    tau, _ = pulse_and_compression(scene.mass_kg, scene.stiffness_N_per_m1p5, scene.v0_mps, scene.gravity_mps2)
    require_steps(tau, float(scene.settings.timestep_s), "pybullet", f"of scene {scene.name!r}",
                  fix=f"Fix: use timestep_s <= {tau / MIN_STEPS_PER_PULSE:.3g} s (e.g. 1e-4 s), i.e. "
                      "EngineSettings(timestep_s=...) / p.setPhysicsEngineParameter(fixedTimeStep=...)")
    return tau


class PybulletEngine:
    """PyBullet drop engine (see module docstring for set-up and measurement).

    contact_stiffness: linear contactStiffness K, N/m (None: ``scene.settings.options
    ["contactStiffness"]``; required in linear mode). contact_damping: contactDamping C,
    N s/m (``options["contactDamping"]`` overrides the default 0). schedule: None
    (linear), ``"hertz"`` or a callable ``(x_m, u_mps, dt_s) -> K`` called before every
    step. restitution: Bullet restitution of the head (0 = off). contact_slop: PyBullet's
    global ``contactSlop`` (default here 0, Bullet's 1e-5 m shifts the spring to
    ``K (x - slop)``; a slop of ~1.5 mm acts as a dead zone that mimics Hertz's soft onset). urdf_path: load the head
    from the user's URDF (its ``<contact>`` block supplies K, C, friction) instead of the export's
    template :func:`.head_urdf.urdf_text` filled in with this engine's K, C and friction.
    """

    name = "pybullet"

    def __init__(self, contact_stiffness: float | None = None, contact_damping: float = 0.0,
                 schedule: str | Callable[[float, float, float], float] | None = None,
                 restitution: float = 0.0, lateral_friction: float = 0.5, contact_slop: float = 0.0,
                 urdf_path: str | Path | None = None, stop_after_rebound: bool = True, **kw: Any):
        if kw:
            raise TypeError(f"PybulletEngine: unknown options {sorted(kw)}")
        if schedule is not None and not (schedule in SCHEDULES or callable(schedule)):
            raise ValueError(f"PybulletEngine: schedule={schedule!r}; use None, 'hertz', 'hertz_sqrt' "
                             "or a callable (x_m, u_mps, dt_s) -> contactStiffness")
        self.contact_stiffness = None if contact_stiffness is None else float(contact_stiffness)
        self.contact_damping = float(contact_damping)
        self.schedule = schedule
        self.restitution = float(restitution)
        self.lateral_friction = float(lateral_friction)
        self.contact_slop = float(contact_slop)
        self.urdf_path = None if urdf_path is None else str(urdf_path)
        self.stop_after_rebound = bool(stop_after_rebound)
        self._p = None
        self._cid: int | None = None
        self.n_drops = 0

    # --- client ------------------------------------------------------------------------
    @property
    def client_id(self) -> int:
        if self._cid is None:
            p = import_pybullet()
            self._p = p
            self._cid = p.connect(p.DIRECT)
            if self._cid < 0:
                raise EngineError("pybullet: could not connect a DIRECT client")
        return self._cid

    def close(self) -> None:
        if self._cid is not None and self._p is not None:
            try:
                if self._p.isConnected(self._cid):
                    self._p.disconnect(self._cid)
            except Exception:
                pass
        self._cid = None

    def __del__(self):  # pragma: no cover - interpreter shutdown order
        try:
            self.close()
        except Exception:
            pass

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()

    # --- parameters ----------------------------------------------------------------------
    def _params(self, scene: DropScene) -> tuple[float | None, float]:
        opts = dict(scene.settings.options or {})
        K = opts.get("contactStiffness", self.contact_stiffness)
        C = float(opts.get("contactDamping", self.contact_damping))
        return (None if K is None else float(K)), C

    def head_urdf(self, scene: DropScene, K: float, C: float) -> str:
        """The URDF text of the simulated head (:func:`.head_urdf.urdf_text`, the export's template):
        the scene's mass and radius, contactStiffness ``K`` (N/m), contactDamping ``C`` (N s/m), this
        engine's lateral friction (a head name that is not a plain word is written with ``_``s: it
        names the robot in XML and changes no number)."""
        return urdf_text(re.sub(r"[^A-Za-z0-9_.-]", "_", scene.head.name), scene.mass_kg, scene.head.radius_m, K, C, self.lateral_friction)

    def _build(self, scene: DropScene, K0: float, C: float) -> int:
        p, cid = self._p, self.client_id
        p = self._p
        R = scene.head.radius_m
        p.resetSimulation(physicsClientId=cid)
        p.setGravity(0, 0, -scene.gravity_mps2, physicsClientId=cid)
        p.setPhysicsEngineParameter(fixedTimeStep=float(scene.settings.timestep_s), numSubSteps=0, contactSlop=self.contact_slop,
                                    physicsClientId=cid)
        plane_shape = p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid)
        plane = p.createMultiBody(baseMass=0, baseCollisionShapeIndex=plane_shape, physicsClientId=cid)
        p.changeDynamics(plane, -1, contactStiffness=PLANE_STIFFNESS, contactDamping=0.0,
                         lateralFriction=1.0, restitution=1.0 if self.restitution > 0 else 0.0,
                         physicsClientId=cid)
        if self.urdf_path is not None:   # the user's URDF: its <contact> block supplies K, C, friction
            head = load_head(p, cid, R, urdf=self.urdf_path)
            p.changeDynamics(head, -1, linearDamping=0.0, angularDamping=0.0, physicsClientId=cid)
        else:   # the export's template (rule 3): the URDF text the export writes, with K0, C, friction
            head = load_head(p, cid, R, text=self.head_urdf(scene, K0, C))
            p.changeDynamics(head, -1, linearDamping=0.0, angularDamping=0.0,
                             contactStiffness=K0, contactDamping=C, lateralFriction=self.lateral_friction,
                             restitution=self.restitution, physicsClientId=cid)
        p.resetBasePositionAndOrientation(head, [0, 0, R], [0, 0, 0, 1], physicsClientId=cid)
        p.resetBaseVelocity(head, [0, 0, -scene.v0_mps], [0, 0, 0], physicsClientId=cid)
        return head

    # --- simulation --------------------------------------------------------------------------
    def _schedule(self, scene: DropScene) -> tuple[Callable | None, float, float, str]:
        """(schedule or None, K before the first step, C, mode "scheduled"/"urdf"/"linear"); the
        linear mode's K and C checked."""
        K, C = self._params(scene)
        if self.schedule is not None:
            if self.schedule == "hertz":
                sched = hertz_schedule(scene.stiffness_N_per_m1p5, scene.mass_kg, scene.gravity_mps2)
            elif self.schedule == "hertz_sqrt":
                sched = sqrt_schedule(scene.stiffness_N_per_m1p5)
            else:
                sched = self.schedule
            return sched, float(sched(0.0, scene.v0_mps, float(scene.settings.timestep_s))), C, "scheduled"
        if self.urdf_path is not None:
            return None, float("nan"), C, "urdf"
        if K is None:
            raise EngineError("pybullet: no contactStiffness; pass contact_stiffness=..., "
                              "settings.options['contactStiffness'] or schedule='hertz'")
        if not (K > 0 and math.isfinite(K)) or C < 0 or not math.isfinite(C):
            raise EngineError(f"pybullet: contactStiffness={K!r} must be finite > 0 and "
                              f"contactDamping={C!r} finite >= 0")
        return None, K, C, "linear"

    def _rollout(self, scene: DropScene, head: int, sched, K0: float, C: float, n_max: int):
        """Step the drop: (z, vz, K, left_at), z and vz the base's state after n steps, K the
        contactStiffness in force, ``left_at`` the step the head left the plane (None: no
        rebound); stopped STEPS_AFTER_REBOUND steps after it left."""
        p, cid, dt = self._p, self.client_id, float(scene.settings.timestep_s)
        R = scene.head.radius_m
        z, vz, Ks = np.empty(n_max + 1), np.empty(n_max + 1), np.empty(n_max + 1)
        z[0], vz[0], Ks[0] = R, -scene.v0_mps, K0
        n_used, left_at = n_max, None
        step, getpos, getvel, chdyn = (p.stepSimulation, p.getBasePositionAndOrientation,
                                       p.getBaseVelocity, p.changeDynamics)
        for n in range(n_max):
            if sched is not None:
                Kn = float(sched(R - z[n], -vz[n], dt))
                if not (Kn > 0 and math.isfinite(Kn)):
                    raise EngineError(f"pybullet: schedule returned contactStiffness {Kn!r} at step {n}")
                chdyn(head, -1, contactStiffness=Kn, contactDamping=C, physicsClientId=cid)
                Ks[n] = Kn
            step(physicsClientId=cid)
            z[n + 1] = getpos(head, physicsClientId=cid)[0][2]
            vz[n + 1] = getvel(head, physicsClientId=cid)[0][2]
            Ks[n + 1] = Ks[n]
            _check_state(scene, n + 1, z[n + 1], vz[n + 1], Ks[n + 1], dt)
            if left_at is None and R - z[n + 1] < 0 and n > 0 and vz[n + 1] > 0:
                left_at = n + 1
            if left_at is not None and self.stop_after_rebound and n + 1 >= left_at + STEPS_AFTER_REBOUND:
                n_used = n + 1
                break
        return z[:n_used + 1], vz[:n_used + 1], Ks[:n_used + 1], left_at

    def simulate(self, scene: DropScene) -> Trajectory:
        tau = check_timestep(scene)
        cid, p = self.client_id, self._p
        dt = float(scene.settings.timestep_s)
        sched, K0, C, mode = self._schedule(scene)
        head = self._build(scene, K0 if mode != "urdf" else 1.0, C)
        if mode == "urdf":
            dyn = p.getDynamicsInfo(head, -1, physicsClientId=cid)
            K0, C = float(dyn[9]), float(dyn[8])  # contactStiffness, contactDamping
        dyn = p.getDynamicsInfo(head, -1, physicsClientId=cid)
        duration = scene.settings.duration_s or 3.0 * tau
        z, vz, Ks, left_at = self._rollout(scene, head, sched, K0, C, int(math.ceil(duration / dt)))
        if left_at is None:
            raise EngineError(
                f"pybullet: no rebound within {duration * 1e3:.2f} ms in scene {scene.name!r} "
                f"(max penetration {(scene.head.radius_m - z.min()) * 1e3:.3f} mm); simulate longer "
                "(EngineSettings.duration_s) or check contactStiffness/contactDamping")
        self.n_drops += 1
        info = {
            "pybullet_version": pybullet_version(), "client_id": cid, "mode": mode,
            "contactStiffness": K0 if mode != "scheduled" else None,
            "contactDamping": C, "contactSlop": self.contact_slop, "lateralFriction": self.lateral_friction, "restitution": self.restitution,
            "schedule": None if sched is None else getattr(sched, "__name__", repr(sched)),
            "timestep_s": dt, "numSubSteps": 0, "linearDamping": 0.0, "angularDamping": 0.0,
            "plane_contactStiffness": PLANE_STIFFNESS, "mass_kg": float(dyn[0]),
            "local_inertia": tuple(float(v) for v in dyn[2]),
            "start": "touchdown: centre at z = R, vz = -v0", "v0_mps": scene.v0_mps,
            "n_steps": len(z) - 1, "hertz_pulse_width_s": tau, "steps_per_pulse": tau / dt,
            "acceleration": "a = dvz/dt + g from base velocity per step (contact force only)",
            "urdf_path": self.urdf_path,
        }
        if sched is not None:
            info["contactStiffness_history"] = Ks
        return trajectory(scene, z, vz, info, self.name)


def _check_state(scene: DropScene, n: int, z: float, vz: float, K: float, dt: float) -> None:
    """EngineError for a non-finite state or a head tunnelled through the plane after step n."""
    if not (math.isfinite(z) and math.isfinite(vz)):
        raise EngineError(f"pybullet: non-finite state at step {n} (t = {n * dt:.4g} s) "
                          f"in scene {scene.name!r}; reduce the timestep or the stiffness")
    R = scene.head.radius_m
    pen = R - z
    if pen > R or z < 0:
        raise EngineError(
            f"pybullet: the head tunnelled into the plane in scene {scene.name!r} (penetration "
            f"{pen * 1e3:.2f} mm > radius {R * 1e3:.1f} mm at t = {n * dt * 1e3:.2f} ms); "
            f"contactStiffness {K:.4g} N/m is far too small for this impact")


def trajectory(scene: DropScene, z: np.ndarray, vz: np.ndarray, info: dict, engine: str = "pybullet") -> Trajectory:
    """The drop's Trajectory from the stepped states: x = R - z, v = -vz, the contact
    acceleration a = dvz/dt + g from the base velocity per step (the force of step n-1 -> n on
    sample n; zero out of contact, round-off removed), t = 0 at the interpolated first crossing
    of x = 0 (:func:`engines.metrics._crossing`)."""
    dt, m, g = float(scene.settings.timestep_s), scene.mass_kg, scene.gravity_mps2
    t = np.arange(len(z)) * dt
    x = scene.head.radius_m - z
    v = -vz
    a_net = np.zeros_like(t)
    a_net[1:] = np.diff(vz) / dt          # upward acceleration of step n-1 -> n
    a = a_net + g
    a[0] = 0.0
    a[x <= 0] = np.where(np.abs(a[x <= 0]) < 1e-6 * g, 0.0, a[x <= 0])
    if np.any(a < -1e-6 * g):
        raise EngineError(f"pybullet: negative contact force {a.min() * m:.4g} N in scene {scene.name!r}")
    a = np.clip(a, 0.0, None)
    i1 = int(np.argmax(x > 0))            # first contact, t = 0 there
    t_c = 0.0 if i1 == 0 else _crossing(t, x, i1 - 1, i1)
    return Trajectory(t_s=t - t_c, x_m=x, v_mps=v, a_mps2=a, force_N=a * m, mass_kg=m,
                      engine=engine, scene=scene.name, contact_gravity=True, info=info)
