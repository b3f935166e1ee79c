"""OpenSim (Simbody) drop engine: a sphere (the head) falling onto a half-space, with the
native Hertz / Hunt-Crossley contact.

Model (built in memory with the OpenSim API): a body ``head`` with the head's mass and
solid-sphere inertia 2/5 m R^2 on a SliderJoint along ground +y (exact for a vertical,
frictionless drop: the force acts through the sphere's centre, so nothing rotates or drifts;
a FreeJoint gives the same metrics and costs ~3.5 ms more), a ``ContactSphere`` of radius R
on the head, a ``ContactHalfSpace`` on ground rotated -pi/2 about z (its outward normal,
local -x, becomes ground +y), and a ``HuntCrossleyForce`` with friction 0.

Contact law (Simbody ``HuntCrossleyForce.cpp``: per-surface stiffness stored as s^(2/3)
(HuntCrossleyForceImpl.h:66), combined as k = s1 s2/(s1+s2) in those units (:115, :123),
``fH = 4/3 k x sqrt(R k x)`` (:126), ``f = fH (1 + 1.5 c xdot)`` (:143))::

    F = 4/3 E_c sqrt(R) x^1.5 (1 + 1.5 c xdot),   E_c^(-2/3) = s1^(-2/3) + s2^(-2/3)

so with the same stiffness s on both surfaces E_c = s / 2^1.5, and Hunt-Crossley's
alpha = 1.5 c [s/m]. This is *not* Hertz's 1/E* = 1/E1 + 1/E2 for unequal surfaces: the
engine therefore puts s = 2^1.5 E_c on both, with E_c = 3 k / (4 sqrt(R)) from the scene's
own contact stiffness k (paper Eq. 2), so that F = k x^1.5 exactly.

Sampling: one ``Manager.integrate`` call with a ``TableReporter``; Simbody's error-controlled
Verlet integrator at accuracy 1e-4, reports every tau/1100 (tau: the no-gravity Hertz pulse),
which keeps the sampled time to peak within 0.1 %. With interpolation switched off (ctypes
into the bundled libSimTKmath, because ``Manager.getIntegrator()`` is not wrapped in 4.6),
every report is the end of a real step: ~23 ms per drop. Where that call is unavailable
(another platform or build), reports are interpolated: the same results at ~110 ms per drop
(``info['interpolated_reports']`` and ``info['abi_error']`` say so).

Force: with the slider the only forces on the head are gravity and the contact, so
F = m (y'' + g) exactly (agrees with the force's own record to 1e-15; the force's only
Output, ``potential_energy``, is always 0 in OpenSim 4.6).
"""
from __future__ import annotations

import math
import time

import numpy as np
import opensim as osim

from hertz_head_drop.engines.base import GAP_M, EngineError, Trajectory
from hertz_head_drop.engines.hertz.alpha_mode import alpha_of, check_alpha
from hertz_head_drop.engines.metrics import _crossing
from hertz_head_drop.engines.hertz.reference import PULSE_COEF, max_compression
from hertz_head_drop.scenes import DropScene, SceneError

HEAD, JOINT, COORD = "head", "drop_joint", "drop_y"
SPHERE, FLOOR, FORCE, REPORTER = "head_sphere", "floor", "head_floor_contact", "drop_reporter"
STIFFNESS_FACTOR = 2.0 ** 1.5     # s = 2^1.5 E_c on both surfaces gives E_c (Simbody's combination)
SAMPLES_PER_PULSE = 1100          # reports per Hertz pulse: sampled time to peak within 0.1 %
ACCURACY = 1e-4                   # Verlet error tolerance: every metric within 0.1 % (see calibrate)
INTEGRATORS = {
    "verlet": osim.Manager.IntegratorMethod_Verlet,
    "rungekuttamerson": osim.Manager.IntegratorMethod_RungeKuttaMerson,
    "rungekutta3": osim.Manager.IntegratorMethod_RungeKutta3,
    "semiexpliciteuler2": osim.Manager.IntegratorMethod_SemiExplicitEuler2,
    "cpodes": osim.Manager.IntegratorMethod_CPodes,
}

osim.Logger.setLevelString("warn")  # Model and Manager print info lines otherwise
osim.Logger.removeFileSink()        # OpenSim otherwise writes opensim.log into the user's working directory


def contact_modulus(k_N_per_m1p5: float, radius_m: float) -> float:
    """E_c [Pa] with 4/3 E_c sqrt(R) = k (paper Eq. 2 solved for the modulus)."""
    return 0.75 * k_N_per_m1p5 / math.sqrt(radius_m)


def build_model(mass_kg: float, radius_m: float, E_c_Pa: float, gravity_mps2: float,
                dissipation_c_s_per_m: float = 0.0, name: str = "hertz_drop") -> "osim.Model":
    """The drop model in memory; coordinate ``drop_y`` is the head centre's height, m."""
    model = osim.Model()
    model.setName(name)
    model.setGravity(osim.Vec3(0, -gravity_mps2, 0))
    inertia = 0.4 * mass_kg * radius_m ** 2
    body = osim.Body(HEAD, mass_kg, osim.Vec3(0), osim.Inertia(inertia, inertia, inertia))
    model.addBody(body)
    rz = osim.Vec3(0, 0, math.pi / 2)   # the slider translates along its frames' x: turn x onto ground +y
    joint = osim.SliderJoint(JOINT, model.getGround(), osim.Vec3(0), rz, body, osim.Vec3(0), rz)
    joint.updCoordinate().setName(COORD)
    model.addJoint(joint)
    model.addContactGeometry(osim.ContactSphere(radius_m, osim.Vec3(0), body, SPHERE))
    model.addContactGeometry(osim.ContactHalfSpace(osim.Vec3(0), osim.Vec3(0, 0, -math.pi / 2),
                                                   model.getGround(), FLOOR))
    hc = osim.HuntCrossleyForce()
    hc.setName(FORCE)
    hc.addGeometry(SPHERE)
    hc.addGeometry(FLOOR)
    hc.setStiffness(STIFFNESS_FACTOR * E_c_Pa)
    hc.setDissipation(dissipation_c_s_per_m)
    hc.setStaticFriction(0.0)
    hc.setDynamicFriction(0.0)
    hc.setViscousFriction(0.0)
    model.addForce(hc)
    return model


class _IntegratorABI:
    """``Integrator::setAllowInterpolation`` and the step counters, called on the C++ symbols of
    the wheel's libSimTKmath (SimTK::Integrator is not wrapped in the 4.6 bindings)."""

    def __init__(self):
        import ctypes
        import glob
        import os
        libs = sorted(glob.glob(os.path.join(os.path.dirname(osim.__file__), "libSimTKmath.so*")))
        if not libs:
            raise OSError("libSimTKmath.so not found beside the opensim package")
        lib = ctypes.CDLL(libs[0])
        vp = ctypes.c_void_p

        def fn(sym, args, res):
            f = getattr(lib, sym)
            f.argtypes, f.restype = args, res
            return f
        self.set_allow_interpolation = fn("_ZN5SimTK10Integrator21setAllowInterpolationEb", [vp, ctypes.c_bool], None)
        self.steps_taken = fn("_ZNK5SimTK10Integrator16getNumStepsTakenEv", [vp], ctypes.c_int)


try:
    _ABI, _ABI_ERROR = _IntegratorABI(), None
except Exception as exc:  # other platforms or builds: interpolated reports (correct, slower)
    _ABI, _ABI_ERROR = None, f"{type(exc).__name__}: {exc}"


def model_xml(model: "osim.Model") -> str:
    """The .osim text of ``model`` (OpenSim only prints to a file: print to a temporary one, read
    it back, so that the caller writes the real output atomically)."""
    import os
    import tempfile
    from pathlib import Path
    fd, tmp = tempfile.mkstemp(suffix=".osim")
    os.close(fd)
    try:
        model.printToXML(tmp)
        return Path(tmp).read_text()
    finally:
        os.unlink(tmp)


def opensim_version() -> str:
    return str(osim.__version__)


class OpensimEngine:
    """OpenSim drop engine (``simulate(scene) -> Trajectory``).

    k: contact stiffness N/m^1.5 (default: the scene's); dissipation_c_s_per_m: Simbody's c
    (alpha = 1.5 c); or restitution (+ damping_formula): c = alpha/1.5 with the Hunt-Crossley
    alpha that gives that restitution for each scene's impact (engines.hertz.dissipative), i.e.
    the dissipative reference's own law; integrator/accuracy: Simbody's error-controlled
    integrator; samples_per_pulse: reports per Hertz pulse. The scene's timestep is the
    integrator's largest step.
    """

    name = "opensim"

    def __init__(self, k_N_per_m1p5: float | None = None, dissipation_c_s_per_m: float = 0.0,
                 integrator: str = "verlet", accuracy: float = ACCURACY,
                 samples_per_pulse: int = SAMPLES_PER_PULSE, gap_m: float = GAP_M,
                 restitution: float | None = None, damping_formula: str = "exact",
                 alpha_mode: str = "per_speed", alpha_v0_mps: float | None = None):
        if str(integrator).lower() not in INTEGRATORS:
            raise SceneError(f"opensim: integrator {integrator!r}; valid: {', '.join(INTEGRATORS)}")
        for what, v in (("accuracy", accuracy), ("samples_per_pulse", samples_per_pulse)):
            if not (math.isfinite(v) and v > 0):
                raise SceneError(f"opensim: {what} = {v!r} must be finite and > 0")
        if k_N_per_m1p5 is not None and not (math.isfinite(k_N_per_m1p5) and k_N_per_m1p5 > 0):
            raise EngineError(f"opensim: contact stiffness {k_N_per_m1p5!r} must be finite and > 0 N/m^1.5")
        self.k = k_N_per_m1p5
        self.c = float(dissipation_c_s_per_m)
        self.integrator = str(integrator).lower()
        self.accuracy = float(accuracy)
        self.samples_per_pulse = int(samples_per_pulse)
        self.gap_m = float(gap_m)
        self.restitution = None if restitution is None or float(restitution) == 1.0 else float(restitution)
        self.damping_formula = damping_formula
        self.alpha_mode = check_alpha(alpha_mode, alpha_v0_mps if self.restitution is not None else 0.0)
        self.alpha_v0_mps = None if alpha_v0_mps is None else float(alpha_v0_mps)

    def dissipation_c(self, scene: DropScene, k: float) -> float:
        """Simbody's c for ``scene``: the fixed one, or alpha / 1.5 with alpha from the restitution at
        the scene's impact speed (``alpha_mode="per_speed"``) or at ``alpha_v0_mps`` (``"constant"``)."""
        if self.restitution is None:
            return self.c
        return alpha_of(scene, self.restitution, self.damping_formula, self.alpha_mode, self.alpha_v0_mps, k) / 1.5

    def params(self, scene: DropScene) -> dict:
        k = self.k if self.k is not None else scene.stiffness_N_per_m1p5
        E_c = contact_modulus(k, scene.head.radius_m)
        return {"contact_stiffness_N_per_m1.5": k, "contact_modulus_Pa": E_c,
                "HuntCrossleyForce.stiffness": STIFFNESS_FACTOR * E_c,
                "HuntCrossleyForce.dissipation": self.dissipation_c(scene, k),
                "integrator": self.integrator, "accuracy": self.accuracy, "samples_per_pulse": self.samples_per_pulse}

    def _timing(self, scene: DropScene, k: float, c: float) -> tuple[float, float, float, float]:
        """(tau, report interval, duration, largest step), s: tau is the no-gravity elastic pulse,
        which sizes the run; the peak comes earlier with dissipation (t_peak/(tau/2) = 0.77 at
        alpha v0 = 0.48), hence finer reports."""
        m, g, v0 = scene.mass_kg, scene.gravity_mps2, scene.v0_mps
        d = float(max_compression(m, k, v0))
        tau = PULSE_COEF * d / v0
        alpha_v0 = 1.5 * c * v0
        report_dt = tau / (self.samples_per_pulse * (1.0 + 0.7 * max(alpha_v0, 0.0)))
        a_peak = k * d ** 1.5 / m
        duration = (scene.settings.duration_s if scene.settings.duration_s is not None else
                    (1.01 + 2.0 * g / a_peak + 0.2 * max(alpha_v0, 0.0)) * tau + 3 * report_dt)
        return tau, report_dt, duration, min(scene.settings.timestep_s, tau / 10.0)

    def _manager(self, model, state, max_step: float):
        """The Manager with this engine's integrator, interpolation off where the ABI call works;
        returns (manager, integrator pointer or None)."""
        mgr = osim.Manager(model)
        mgr.setIntegratorMethod(INTEGRATORS[self.integrator])   # (re)creates the integrator: first
        mgr.setWriteToStorage(False)
        mgr.setPerformAnalyses(False)
        mgr.setRecordStatesTrajectory(False)
        mgr.setIntegratorAccuracy(self.accuracy)
        mgr.setIntegratorMaximumStepSize(max_step)
        ptr = None
        if _ABI is not None:
            try:
                ptr = int(mgr.getIntegrator())
                _ABI.set_allow_interpolation(ptr, False)
            except Exception:  # pragma: no cover - a wheel without the pointer
                ptr = None
        mgr.initialize(state)
        return mgr, ptr

    def _integrate(self, scene: DropScene, model, report_dt: float, t_end: float, max_step: float, tau: float):
        """Integrate the drop from GAP_M above the plane (touching at v0): the reported states
        (t, y, ydot, yddot), the integrate calls, whether reports were interpolated and the
        integrator's steps (None when its counter is out of reach)."""
        R, g = scene.head.radius_m, scene.gravity_mps2
        rep = osim.TableReporter()
        rep.setName(REPORTER)
        rep.set_report_time_interval(report_dt)
        model.addComponent(rep)
        model.finalizeFromProperties()
        coord = model.getCoordinateSet().get(COORD)
        for out, label in (("value", "y"), ("speed", "ydot"), ("acceleration", "yddot")):
            rep.addToReport(coord.getOutput(out), label)
        state = model.initSystem()
        coord.setValue(state, R + self.gap_m)
        coord.setSpeedValue(state, -math.sqrt(scene.v0_mps ** 2 - 2 * g * self.gap_m))   # touches at exactly v0
        state.setTime(0.0)
        mgr, ptr = self._manager(model, state, max_step)
        calls = 1
        try:
            mgr.integrate(t_end)
            table = osim.TableReporter.safeDownCast(model.getComponent(REPORTER)).getTable()
            while table.getDependentColumn("y")[table.getNumRows() - 1] <= R and calls < 12:
                t_end += 0.25 * tau                     # rare: the contact outlasted the estimate
                mgr.integrate(t_end)
                calls += 1
        except Exception as e:
            raise EngineError(f"opensim: integration of {scene.name!r} failed: {' '.join(str(e).split())}") from None
        y, ydot, yddot = table.getMatrix().to_numpy().T
        # the step count while the manager (which owns the integrator) is alive
        steps = _ABI.steps_taken(ptr) if ptr is not None else None
        return np.array(table.getIndependentColumn()), y, ydot, yddot, calls, ptr is None, steps

    def simulate(self, scene: DropScene, model: "osim.Model | None" = None) -> Trajectory:
        p = self.params(scene)
        m, R, g, v0 = scene.mass_kg, scene.head.radius_m, scene.gravity_mps2, scene.v0_mps
        k = p["contact_stiffness_N_per_m1.5"]
        wall0 = time.perf_counter()
        c = p["HuntCrossleyForce.dissipation"]
        tau, report_dt, duration, max_step = self._timing(scene, k, c)
        t_touch = (v0 - math.sqrt(v0 ** 2 - 2 * g * self.gap_m)) / g
        model = model or build_model(m, R, p["contact_modulus_Pa"], g, c, name=f"drop_{scene.name}")
        t, y, ydot, yddot, calls, interpolated, steps = self._integrate(scene, model, report_dt, t_touch + duration,
                                                                        max_step, tau)
        info = {"opensim_version": opensim_version(), **p, "report_dt_s": report_dt, "max_step_s": max_step,
                "interpolated_reports": interpolated, "abi_error": _ABI_ERROR, "integrate_calls": calls,
                "steps_taken": steps,
                "wall_s": time.perf_counter() - wall0, "gap_m": self.gap_m, "v0_mps": v0}
        return trajectory(scene, t, y, ydot, yddot, info)


def trajectory(scene: DropScene, t, y, ydot, yddot, info: dict) -> Trajectory:
    """The drop's Trajectory from the reported states: x = R - y, v = -ydot, F = m (y'' + g) in
    contact (0 outside, round-off), t = 0 at the interpolated first crossing of x = 0
    (:func:`engines.metrics._crossing`); EngineError for a non-finite, missed or tunnelled contact."""
    m, R, g = scene.mass_kg, scene.head.radius_m, scene.gravity_mps2
    x, v = R - y, -ydot
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(yddot))):
        raise EngineError(f"opensim: simulation of {scene.name!r} went non-finite; check the contact parameters")
    inside = x > 0
    if not inside.any():
        raise EngineError(f"opensim: the head never touched the plane in {scene.name!r}")
    if x.max() >= R:
        raise EngineError(f"opensim: the head tunnelled into the plane in {scene.name!r}: penetration "
                          f"{x.max() * 1e3:.2f} mm >= radius {R * 1e3:.1f} mm; the contact is far too soft")
    force = np.where(inside, m * (yddot + g), 0.0)   # zero out of contact (round-off)
    i = int(np.argmax(inside))
    t_c = t[i] if i == 0 else _crossing(t, x, i - 1, i)
    return Trajectory(t_s=t - t_c, x_m=x, v_mps=v, a_mps2=force / m, force_N=force, mass_kg=m,
                      engine="opensim", scene=scene.name, contact_gravity=True, info=info)
