"""MuJoCo drop engine: a free sphere (the head) falling onto a plane.

Scene (built with ``mujoco.MjSpec``): a free body with the head's mass and solid-sphere
inertia 2/5 m R^2, one sphere geom (priority 1, so its solref/solimp/condim govern the
contact), a plane, gravity ``scene.gravity_mps2``, and timestep/integrator/solver/cone/
condim from ``scene.settings``. A touch sensor on a site enclosing the sphere reads the
normal contact force (``efc_force``, the same number as ``mj_contactForce``).

Start: the sphere centre is ``R + gap`` above the plane (gap = 1 mm by default) moving
down at ``sqrt(v0^2 - 2 g gap)``, so that it reaches the plane at exactly ``v0`` in
continuous time (with constant gravity the discrete velocity update is exact, the
discrete position is off by g dt t/2, < 1e-9 m here). ``t_s`` is measured from the
linearly interpolated instant the penetration crosses 0.

Contact force law (single contact on a free body, condim 1 or elliptic cone), verified
in tests/test_mujoco.py::

    F = m d(x) (K d(x) x + B xdot + g),   negative solref (-S, -D): K = S/dmax^2, B = D/dmax

so the spring part is ``m (d/dmax)^2 S x`` and gravity leaks in as ``m d g``. With a
solimp width w >= the compression and a concave impedance shape (large power, small
midpoint), ``(d/dmax)^2`` grows roughly like ``sqrt(x/w)`` and the law approximates
Hertz ``k x^1.5``. ``S`` is per unit (effective) mass: the same force for a body of mass
m' needs ``S' = S m / m'``.

Sampling: ``mujoco.rollout`` records the state *after* step i and the sensors computed
*during* step i, i.e. at the state before it; the engine pairs each force with the
state it was computed from (initial state, states 0..n-2).
"""
from __future__ import annotations

import math
from typing import Any, Sequence

import numpy as np

import mujoco
from mujoco import rollout as mj_rollout

from hertz_head_drop.engines.base import GAP_M, MIN_STEPS_PER_PULSE, EngineError, Trajectory, require_steps
from hertz_head_drop.engines.metrics import _crossing
from hertz_head_drop.engines.hertz import pulse_and_compression as _hertz_pulse
from hertz_head_drop.engines.mujoco.scene_mjcf import drop_mjcf
from hertz_head_drop.scenes import DropScene
from hertz_head_drop.scenes.scene import SceneError

DMAX = 0.5                 # impedance ceiling; the spring law only uses d/dmax, the
                           # gravity leak m d g shrinks with dmax (0.5 g at 0.5)

# Universal solimp shape (d0/dmax, width/d_hertz, midpoint, power) found by fitting the
# scale-free problem (see engines/mujoco/fit.py); used by the closed-form start map.
SHAPE_SINGLE = (0.452, 4.48, 0.001, 6.17)

def impedance(x, solimp: Sequence[float]) -> np.ndarray:
    """MuJoCo's solimp impedance d(x) at penetration x >= 0 (mj_makeImpedance)."""
    d0, dmax, width, mid, power = (float(v) for v in solimp)
    x = np.abs(np.asarray(x, float))
    r = np.clip(x / width, 0.0, 1.0) if width > 0 else np.ones_like(x)
    if power == 1:
        y = r
    else:
        a = 1.0 / mid ** (power - 1) if mid > 0 else np.inf
        b = 1.0 / (1 - mid) ** (power - 1) if mid < 1 else np.inf
        with np.errstate(invalid="ignore", over="ignore"):
            y = np.where(r <= mid, a * r ** power, 1.0 - b * (1.0 - r) ** power)
        y = np.where(r <= 0, 0.0, np.where(r >= 1, 1.0, y))
    return d0 + y * (dmax - d0)


def contact_force_law(x, xdot, mass_kg: float, solref: Sequence[float], solimp: Sequence[float],
                      g: float = 9.81) -> np.ndarray:
    """Normal force MuJoCo should produce at penetration x, rate xdot (x > 0 in contact)."""
    x = np.asarray(x, float)
    xdot = np.asarray(xdot, float)
    d = impedance(x, solimp)
    dmax = float(solimp[1])
    if solref[0] < 0:
        K, B = -solref[0] / dmax ** 2, -solref[1] / dmax
    else:
        tc, z = solref
        K, B = 1.0 / (dmax ** 2 * tc ** 2 * z ** 2), 2.0 / (dmax * tc)
    f = mass_kg * d * (K * d * x + B * xdot + g)
    return np.where(x > 0, np.maximum(f, 0.0), 0.0)


def hertz_start_params(k: float, m: float, d_m: float, shape: Sequence[float] = SHAPE_SINGLE,
                       damping: float = 0.0, dmax: float = DMAX) -> tuple[tuple[float, float], tuple]:
    """Closed-form start map (k, m, Hertz compression d) -> (solref, solimp).

    solimp = (d0r*dmax, dmax, c*d, midpoint, power) from the universal ``shape``;
    S matches the Hertz work to compression d:
    ``m S int_0^d (imp(x)/dmax)^2 x dx = (2/5) k d^(5/2)``, so both laws store the same
    energy at d (same max compression, gravity leak aside). Returns (solref, solimp).
    """
    d0r, c, mid, power = shape
    solimp = (max(1e-4, d0r * dmax), dmax, c * d_m, mid, power)
    xs = np.linspace(0.0, d_m, 2001)
    phi = (impedance(xs, solimp) / dmax) ** 2
    integral = float(np.trapezoid(phi * xs, xs))
    S = 0.4 * k * d_m ** 2.5 / (m * integral)
    return (-S, -float(damping)), solimp


def default_params(scene: DropScene) -> tuple[tuple[float, float], tuple]:
    """Uncalibrated default: the closed-form start map at the scene's own Hertz compression."""
    _, d = _hertz_pulse(scene.mass_kg, scene.stiffness_N_per_m1p5, scene.v0_mps, scene.gravity_mps2)
    return hertz_start_params(scene.stiffness_N_per_m1p5, scene.mass_kg, d)


def scaled_solref(doc: dict[str, Any], mass_kg: float) -> tuple[float, float]:
    """An exported solref for a head of ``mass_kg`` (negative solref is per unit mass: S' = S m/m')."""
    S, D = (float(v) for v in doc["solref"])
    if S >= 0:  # (timeconst, dampratio) form is mass-independent
        return S, D
    f = float(doc["mass_kg"]) / float(mass_kg)
    return S * f, D * f


def build_spec(scene: DropScene, solref, solimp, margin: float = 0.0, gap_m: float = GAP_M) -> mujoco.MjSpec:
    """The drop scene as an MjSpec (sphere centre at R + gap, at rest; velocity set by caller),
    parsed from the one template the export writes too (:func:`.scene_mjcf.drop_mjcf`)."""
    return mujoco.MjSpec.from_string(drop_mjcf(scene, solref, solimp, margin, gap_m))


def _check_params(solref, solimp) -> None:
    if len(solref) != 2 or len(solimp) != 5 or not all(math.isfinite(float(v)) for v in (*solref, *solimp)):
        raise EngineError(f"mujoco: solref must be 2 finite numbers and solimp 5, got {solref!r}, {solimp!r}")


class MujocoEngine:
    """MuJoCo free-sphere drop (see module docstring).

    Parameters come from, in order of precedence: ``solref``/``solimp`` given here,
    ``scene.settings.options['solref'/'solimp']``, else :func:`default_params` (the
    closed-form Hertz start map for that scene, calibrated for nothing). ``check_timestep``
    (default True) raises :class:`TimestepTooCoarseError` below ``MIN_STEPS_PER_PULSE``
    steps per analytic Hertz pulse.
    """

    name = "mujoco"

    def __init__(self, solref=None, solimp=None, margin: float = 0.0, gap_m: float = GAP_M,
                 check_timestep: bool = True, **kw: Any):
        self.solref = None if solref is None else tuple(float(v) for v in solref)
        self.solimp = None if solimp is None else tuple(float(v) for v in solimp)
        self.margin = float(margin)
        self.gap_m = float(gap_m)
        self.check_timestep = bool(check_timestep)
        self.extra = dict(kw)

    # ---------------------------------------------------------------------------------
    def resolve_params(self, scene: DropScene) -> tuple[tuple, tuple, str]:
        opts = dict(scene.settings.options or {})
        need_default = (self.solref is None and "solref" not in opts) or (self.solimp is None and "solimp" not in opts)
        dref, dimp = default_params(scene) if need_default else (None, None)
        solref, src_r = (self.solref, "engine") if self.solref is not None else \
            ((tuple(opts["solref"]), "scene.options") if "solref" in opts else (dref, "default_start_map"))
        solimp, src_i = (self.solimp, "engine") if self.solimp is not None else \
            ((tuple(opts["solimp"]), "scene.options") if "solimp" in opts else (dimp, "default_start_map"))
        solref = tuple(float(v) for v in solref)
        solimp = tuple(float(v) for v in solimp)
        _check_params(solref, solimp)
        return solref, solimp, f"solref:{src_r},solimp:{src_i}"

    def check_resolution(self, scene: DropScene) -> float:
        """Raise TimestepTooCoarseError if dt cannot resolve the Hertz pulse; returns the pulse width."""
        tau, _ = _hertz_pulse(scene.mass_kg, scene.stiffness_N_per_m1p5, scene.v0_mps, scene.gravity_mps2)
        if self.check_timestep:
            require_steps(tau, scene.settings.timestep_s, "mujoco", f"of scene {scene.name!r}",
                          fix=f"Fix: use EngineSettings(timestep_s <= {tau / MIN_STEPS_PER_PULSE:.2g}) (e.g. 1e-4 s).")
        return tau

    def n_steps(self, scene: DropScene, tau: float) -> int:
        st = scene.settings
        v_start = self.start_velocity(scene)
        t_gap = (v_start - math.sqrt(v_start ** 2 + 2 * scene.gravity_mps2 * self.gap_m)) / -scene.gravity_mps2 \
            if self.gap_m > 0 else 0.0
        dur = st.duration_s if st.duration_s is not None else 3.0 * tau
        return int(math.ceil((t_gap + dur) / st.timestep_s)) + 1

    def start_velocity(self, scene: DropScene) -> float:
        v2 = scene.v0_mps ** 2 - 2 * scene.gravity_mps2 * self.gap_m
        if v2 <= 0:
            raise SceneError(f"mujoco: gap {self.gap_m} m exceeds the drop height {scene.drop_height_m} m")
        return math.sqrt(v2)

    def build(self, scene: DropScene, solref, solimp) -> mujoco.MjModel:
        return build_spec(scene, solref, solimp, self.margin, self.gap_m).compile()

    def initial_state(self, model: mujoco.MjModel, scene: DropScene, data: mujoco.MjData | None = None) -> np.ndarray:
        data = mujoco.MjData(model) if data is None else data
        data.qvel[2] = -self.start_velocity(scene)
        spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
        state = np.empty(mujoco.mj_stateSize(model, spec))
        mujoco.mj_getState(model, data, state, spec)
        return state

    # ---------------------------------------------------------------------------------
    def simulate(self, scene: DropScene) -> Trajectory:
        solref, solimp, src = self.resolve_params(scene)
        tau = self.check_resolution(scene)
        model = self.build(scene, solref, solimp)
        return self.run_models(scene, [model], tau, info_extra={"params_source": src})[0]

    def run_models(self, scene: DropScene, models: list, tau: float | None = None,
                   info_extra: dict | None = None, nthread: int | None = None,
                   raise_errors: bool = True) -> list:
        """Roll out one scene on several models (same scene, different contact params)
        with ``mujoco.rollout``; returns a list of Trajectory (or EngineError when
        ``raise_errors`` is False)."""
        if tau is None:
            tau = self.check_resolution(scene)
        n = self.n_steps(scene, tau)
        nthread = nthread or 1
        datas = [mujoco.MjData(models[0]) for _ in range(nthread)]
        x0 = self.initial_state(models[0], scene, datas[0])  # rollout resets the data from x0
        states, sens = mj_rollout.rollout(models, datas, x0[None, :], nstep=n)
        warn = sum(int(dd.warning[mujoco.mjtWarning.mjWARN_BADQACC].number) for dd in datas)
        out = []
        for i, model in enumerate(models):
            try:
                tr = self._trajectory(scene, model, x0, states[i], sens[i], tau, warn)
                if info_extra:
                    tr.info.update(info_extra)
                out.append(tr)
            except EngineError as e:
                if raise_errors:
                    raise
                out.append(e)
        return out

    def _trajectory(self, scene, model, x0, states, sens, tau, warn) -> Trajectory:
        m, R = scene.mass_kg, scene.head.radius_m
        # pair sensors of step i with the state before step i
        st = np.vstack([x0[None, :], states[:-1]])
        t = st[:, 0]
        z = st[:, 1 + 2]             # qpos = [x y z qw qx qy qz]
        vz = st[:, 1 + 7 + 2]        # qvel = [vx vy vz wx wy wz]
        F = sens[:, 0].copy()
        if not (np.all(np.isfinite(st)) and np.all(np.isfinite(F))) or warn:
            raise EngineError(f"mujoco: simulation of {scene.name!r} went non-finite (or MuJoCo reset it after a "
                              f"bad acceleration); solref/solimp too stiff for dt={scene.settings.timestep_s} s?")
        x = R - z
        if np.any(z < 0) or np.any(x > R):
            i = int(np.argmax((z < 0) | (x > R)))
            raise EngineError(f"mujoco: the head tunnelled into the plane in {scene.name!r}: penetration "
                              f"{x[i] * 1e3:.2f} mm >= radius {R * 1e3:.1f} mm at t={t[i] * 1e3:.2f} ms; "
                              "the contact is far too soft (solref S or solimp) for this impact")
        inside = x > 0
        if not inside.any():
            raise EngineError(f"mujoco: the head never touched the plane in {scene.name!r}")
        i1 = int(np.argmax(inside))
        if i1 == 0:
            raise EngineError("mujoco: the head starts in contact; use a positive gap")
        t_c = _crossing(t, x, i1 - 1, i1)
        if not (~inside[i1:]).any():
            raise EngineError(f"mujoco: no rebound within the simulated {t[-1] - t_c:.4f} s after contact in "
                              f"{scene.name!r} (max penetration {x.max() * 1e3:.2f} mm); the contact is too soft "
                              "or dissipative, or duration_s too short")
        info = {"mujoco_version": mujoco.__version__, "solref": list(map(float, model.geom_solref[1])),
                "solimp": list(map(float, model.geom_solimp[1])), "margin": self.margin,
                "condim": int(scene.settings.condim), "cone": scene.settings.cone,
                "integrator": scene.settings.integrator, "solver": scene.settings.solver,
                "timestep_s": scene.settings.timestep_s, "gap_m": self.gap_m,
                "start": "sphere 1 gap above the plane, v = sqrt(v0^2 - 2 g gap): touches down at v0",
                "v_start_mps": self.start_velocity(scene), "v0_mps": scene.v0_mps,
                "hertz_pulse_width_s": tau, "n_steps": len(t), "mass_kg": m, "radius_m": R,
                "stiffness_N_per_m1p5": scene.stiffness_N_per_m1p5}
        return Trajectory(t_s=t - t_c, x_m=x, v_mps=-vz, a_mps2=F / m, force_N=F, mass_kg=m,
                          engine=self.name, scene=scene.name, contact_gravity=True, info=info)
