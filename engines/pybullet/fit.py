"""Calibrate PyBullet's linear contact (contactStiffness K, contactDamping C) to Hertz.

The reference is always ``HertzEngine(contact_gravity=True)`` (PyBullet keeps gravity
during contact, so like is compared with like), simulated for the same scene; PyBullet
runs at the user's timestep, because the backward-Euler contact's numerical damping
(about ``K dt``) depends on it.

Criteria (``criterion=``, explicit and selectable):

* ``"peak_accel"``       K so that the peak contact acceleration equals Hertz's;
* ``"pulse_width"``      K so that the contact duration equals Hertz's;
* ``"max_compression"``  K so that the maximum penetration equals Hertz's;
* ``"curve_lsq"``        K minimising the RMS of a(t) - a_Hertz(t) (``curve_rms_pct``).

A linear spring cannot match Hertz in peak and pulse at once (``a tau = pi v0`` for a
linear spring, ``3.679 v0`` for Hertz), so every criterion trades the others; see
:func:`tradeoff`. All 1-D fits start from the closed-form undamped linear-oscillator
value of K that matches the criterion (peak ``m (a/v0)^2``, pulse ``m (pi/tau)^2``,
compression ``m (v0/d)^2``; curve_lsq brackets between the pulse and peak values) and use
a bracketed root find (Brent) for the first three or a bounded scalar minimisation
(bounded Brent in log K) for ``curve_lsq``; each is limited to ``max_evaluations`` (25)
parameter evaluations, and every PyBullet drop is counted in ``simulations``. With one
height one evaluation is one simulation; a multi-height fit (least squares of the
criterion over the heights) costs ``len(heights)`` simulations per evaluation. A fit that
runs out of budget, ends on a bound or misses its tolerance has ``converged=False``.
"""
from __future__ import annotations

import math
import time
from dataclasses import asdict, dataclass, field
from typing import Any, Callable, Iterable, Sequence

import numpy as np
import pandas as pd
from scipy import optimize

from hertz_head_drop.engines.metrics import curve_rms_pct, metrics
from hertz_head_drop.engines.base import EngineError, scene_heights
from hertz_head_drop.engines.metrics import worst_err_pct
from hertz_head_drop.scenes.defaults import DEFAULT_TIMESTEP_S
from hertz_head_drop.engines.hertz import HertzEngine
from hertz_head_drop.engines.pybullet.drop import PybulletEngine, pybullet_version
from hertz_head_drop.scenes import DropScene
from hertz_head_drop.scenes import registry
from hertz_head_drop.scenes.scene import EngineSettings

CRITERIA = ("peak_accel", "pulse_width", "max_compression", "curve_lsq")
_METRIC_OF = {"peak_accel": "peak_accel_g", "pulse_width": "pulse_width_ms",
              "max_compression": "max_compression_mm"}
_ERR_OF = {"peak_accel": "peak_accel_err_pct", "pulse_width": "pulse_width_err_pct",
           "max_compression": "max_compression_err_pct", "curve_lsq": "curve_rms_pct"}
_ERR_KEYS = ("peak_accel_err_pct", "pulse_width_err_pct", "max_compression_err_pct", "curve_rms_pct")
MAX_EVALUATIONS = 25
ROOT_FTOL = 1e-4        # |metric/target - 1| at which a root-find criterion is met (0.01 %)


@dataclass
class PybulletCalibration:
    """Result of one calibration.

    params: engine parameters by PyBullet names (contactStiffness, contactDamping,
    lateralFriction; ``schedule`` in scheduled mode). criterion: the fitted criterion
    (or "schedule"/"restitution"). achieved: per height, errors vs Hertz (gravity kept)
    in %: peak_accel_err_pct, pulse_width_err_pct, max_compression_err_pct, curve_rms_pct.
    simulations: PyBullet drops run; evaluations: objective evaluations.
    """

    params: dict[str, Any]
    criterion: str
    timestep_s: float
    heights_m: list[float]
    simulations: int
    wall_s: float
    converged: bool
    achieved: list[dict[str, float]]
    subject: str = ""
    mode: str = "single_height"
    evaluations: int = 0
    message: str = ""
    extra: dict[str, Any] = field(default_factory=dict)

    @property
    def contact_stiffness(self) -> float | None:
        return self.params.get("contactStiffness")

    def to_dict(self) -> dict[str, Any]:
        return asdict(self)


# --- scenes and references ----------------------------------------------------------------
def scenes_for(subject: str | DropScene, heights_m: Iterable[float], timestep_s: float,
               surface: str = "aluminium") -> list[DropScene]:
    """Drop scenes of a registry subject (or variants of a given scene) at the heights."""
    out = []
    for h in heights_m:
        if isinstance(subject, DropScene):
            s = subject.with_(height_m=float(h), contact_velocity_mps=None)
            out.append(s.with_settings(timestep_s=float(timestep_s)))
        else:
            out.append(registry.drop(subject, surface, float(h),
                                     settings=EngineSettings(timestep_s=float(timestep_s))))
    return out


def _subject_name(subject: str | DropScene) -> str:
    return subject.head.name if isinstance(subject, DropScene) else str(subject)


_REF_CACHE: dict[tuple, tuple[Any, dict[str, float]]] = {}


def hertz_reference(scene: DropScene):
    """(trajectory, metrics) of HertzEngine(contact_gravity=True) for the scene (cached)."""
    key = (scene.mass_kg, scene.stiffness_N_per_m1p5, scene.v0_mps, scene.gravity_mps2)
    if key not in _REF_CACHE:
        tr = HertzEngine(contact_gravity=True).simulate(scene)
        _REF_CACHE[key] = (tr, metrics(tr))
    return _REF_CACHE[key]


def errors_vs_hertz(traj, scene: DropScene) -> dict[str, float]:
    """Errors (%) of a PyBullet trajectory against the Hertz reference of its scene."""
    ref, mh = hertz_reference(scene)
    m = metrics(traj)
    return {
        "height_m": float(scene.drop_height_m),
        "peak_accel_err_pct": 100.0 * (m["peak_accel_g"] / mh["peak_accel_g"] - 1.0),
        "pulse_width_err_pct": 100.0 * (m["pulse_width_ms"] / mh["pulse_width_ms"] - 1.0),
        "max_compression_err_pct": 100.0 * (m["max_compression_mm"] / mh["max_compression_mm"] - 1.0),
        "curve_rms_pct": curve_rms_pct(traj, ref),
        "peak_accel_g": m["peak_accel_g"], "pulse_width_ms": m["pulse_width_ms"],
        "max_compression_mm": m["max_compression_mm"], "rebound_velocity_ratio": m["rebound_velocity_ratio"],
        "hertz_peak_accel_g": mh["peak_accel_g"], "hertz_pulse_width_ms": mh["pulse_width_ms"],
        "hertz_max_compression_mm": mh["max_compression_mm"],
    }


class _Counter:
    """Runs PyBullet drops on one engine client and counts them."""

    def __init__(self, engine: PybulletEngine | None = None, lateral_friction: float = 0.5):
        self.own = engine is None
        self.engine = engine or PybulletEngine(lateral_friction=lateral_friction)
        self.simulations = 0

    def run(self, scene: DropScene, K: float, C: float):
        self.engine.contact_stiffness, self.engine.contact_damping = float(K), float(C)
        self.engine.schedule = None
        self.simulations += 1
        return self.engine.simulate(scene.with_settings(options={}))

    def close(self):
        if self.own:
            self.engine.close()


class _BudgetExhausted(Exception):
    pass


class _Done(Exception):
    pass


def closed_form_guess(criterion: str, scene: DropScene) -> float:
    """K (N/m) of an undamped linear oscillator (no gravity) matching Hertz in the criterion."""
    _, mh = hertz_reference(scene)
    m, v0 = scene.mass_kg, scene.v0_mps
    a = mh["peak_accel_g"] * 9.81
    tau = mh["pulse_width_ms"] * 1e-3
    d = mh["max_compression_mm"] * 1e-3
    k_peak, k_pulse, k_comp = m * (a / v0) ** 2, m * (math.pi / tau) ** 2, m * (v0 / d) ** 2
    if criterion == "peak_accel":
        return k_peak
    if criterion == "pulse_width":
        return k_pulse
    if criterion == "max_compression":
        return k_comp
    if criterion == "curve_lsq":
        return math.sqrt(k_peak * k_pulse)
    raise ValueError(f"unknown criterion {criterion!r}; valid: {', '.join(CRITERIA)}")


def _check_budget(max_evaluations) -> None:
    if not (isinstance(max_evaluations, (int, np.integer)) and max_evaluations >= 1):
        raise ValueError(f"max_evaluations must be an integer >= 1, got {max_evaluations!r}; "
                         f"the default is {MAX_EVALUATIONS}")


def _check_criterion(criterion: str) -> None:
    if criterion not in CRITERIA:
        raise ValueError(f"unknown criterion {criterion!r}; valid: {', '.join(CRITERIA)}")


def _bounded_log_fit(obj, lo: float, hi: float, max_evaluations: int):
    """Bounded Brent minimisation of obj(log K) on [lo, hi]; an optimum on a bound is
    not converged. Returns (best log K, converged, on_bound, scipy result)."""
    res = optimize.minimize_scalar(obj, bounds=(lo, hi), method="bounded",
                                   options={"xatol": 2e-4, "maxiter": max_evaluations})
    best = float(res.x)
    on_bound = min(best - lo, hi - best) < 1e-3
    return best, bool(res.success) and not on_bound, on_bound, res


# --- the 1-D stiffness calibration -----------------------------------------------------------
def calibrate(subject: str | DropScene, heights_m: Sequence[float] = (0.30,), timestep_s: float = DEFAULT_TIMESTEP_S,
              criterion: str = "curve_lsq", contact_damping: float = 0.0, lateral_friction: float = 0.5,
              max_evaluations: int = MAX_EVALUATIONS, surface: str = "aluminium",
              engine: PybulletEngine | None = None) -> PybulletCalibration:
    """Fit contactStiffness K (C fixed) at one height (``mode="single_height"``) or several
    (``"multi_height"``: least squares of the criterion over the heights) at ``timestep_s``."""
    _check_criterion(criterion)
    _check_budget(max_evaluations)
    t_start = time.perf_counter()
    heights = [float(h) for h in heights_m]
    scs = scenes_for(subject, heights, timestep_s, surface)
    for s in scs:
        hertz_reference(s)
    runner = _Counter(engine, lateral_friction)
    C = float(contact_damping)
    cache: dict[float, list[dict[str, float]]] = {}
    evals = [0]

    def evaluate(logK: float) -> list[dict[str, float]]:
        if logK in cache:
            return cache[logK]
        if evals[0] >= max_evaluations:
            raise _BudgetExhausted()
        evals[0] += 1
        res = [errors_vs_hertz(runner.run(s, math.exp(logK), C), s) for s in scs]
        cache[logK] = res
        return res

    guesses = [closed_form_guess(criterion, s) for s in scs]
    logK0 = float(np.mean(np.log(guesses)))
    message, converged, best = "", False, logK0
    try:
        if criterion == "curve_lsq":
            lo = min(math.log(closed_form_guess("pulse_width", s)) for s in scs) - math.log(1.3)
            hi = max(math.log(closed_form_guess("peak_accel", s)) for s in scs) + math.log(1.3)

            def obj(lk):
                return float(np.sqrt(np.mean([r["curve_rms_pct"] ** 2 for r in evaluate(lk)])))

            best, converged, on_bound, res = _bounded_log_fit(obj, lo, hi, max_evaluations)
            message = f"bounded Brent in log K on [{math.exp(lo):.4g}, {math.exp(hi):.4g}] N/m: {res.message}"
            if on_bound:
                message += "; optimum on a bound"
        elif len(scs) == 1:
            ek = _ERR_OF[criterion]
            expo = 0.5 if criterion == "peak_accel" else -0.5    # linear-oscillator scaling

            def f(lk):
                val = evaluate(lk)[0][ek] / 100.0
                if abs(val) < ROOT_FTOL:
                    raise _Done(lk)
                return val

            a, fa = logK0, f(logK0)
            # power-law step to the other side (overshoot 20 % in the log step)
            # (|fa| >= ROOT_FTOL here, else f raised _Done, so |step| >= 2.4 log1p(ROOT_FTOL) > 0: no floor needed)
            step = -math.log1p(fa) / expo * 1.2 if fa > -0.9 else math.log(4.0) * (1 if expo > 0 else -1)
            b, fb = a + step, f(a + step)
            while fa * fb > 0:
                a, fa = b, fb
                b = b + step
                fb = f(b)
            best = float(optimize.brentq(f, min(a, b), max(a, b), xtol=1e-9, rtol=1e-12,
                                         maxiter=max_evaluations))
            converged = abs(evaluate(best)[0][ek]) < 10 * ROOT_FTOL * 100
            message = "bracketed Brent root (stopped on the K tolerance)"
        else:
            ek = _ERR_OF[criterion]
            lo, hi = math.log(min(guesses)) - math.log(1.5), math.log(max(guesses)) + math.log(1.5)

            def obj(lk):
                return float(np.mean([r[ek] ** 2 for r in evaluate(lk)]))

            best, converged, _, res = _bounded_log_fit(obj, lo, hi, max_evaluations)
            message = f"multi-height least squares of {ek}, bounded Brent: {res.message}"
    except _Done as done:
        best = float(done.args[0])
        converged = True
        message = f"bracketed Brent root (|criterion error| < {ROOT_FTOL * 100:g} %)"
    except _BudgetExhausted:    # after at least one evaluation (max_evaluations >= 1)
        converged = False
        best = min(cache, key=lambda lk: _score(criterion, cache[lk]))
        message = f"evaluation budget of {max_evaluations} exhausted; best point so far returned"
    except EngineError as e:
        if not cache:           # the very first drop failed: nothing to return
            runner.close()
            raise
        converged = False
        best = min(cache, key=lambda lk: _score(criterion, cache[lk]))
        message = f"engine error during the fit: {e}"
    # best is an evaluated point: brentq and bounded Brent return points they evaluated, the
    # handlers pick from the cache
    achieved = [{k: r[k] for k in ("height_m",) + _ERR_KEYS} for r in cache[best]]
    runner.close()
    K = math.exp(best)
    return PybulletCalibration(
        params={"contactStiffness": K, "contactDamping": C, "lateralFriction": lateral_friction},
        criterion=criterion, timestep_s=float(timestep_s), heights_m=heights,
        simulations=runner.simulations, wall_s=time.perf_counter() - t_start, converged=converged,
        achieved=achieved, subject=_subject_name(subject),
        mode="single_height" if len(heights) == 1 else "multi_height", evaluations=evals[0],
        message=message,
        extra={"closed_form_guess_N_per_m": guesses, "pybullet_version": pybullet_version(),
               "details": cache[best]})


def _score(criterion: str, rows: list[dict[str, float]]) -> float:
    key = _ERR_OF[criterion]
    return float(np.mean([r[key] ** 2 for r in rows]))


# --- evaluation helpers ---------------------------------------------------------------------------
def evaluate_params(subject: str | DropScene, heights_m: Sequence[float], timestep_s: float,
                    contact_stiffness: float | None = None, contact_damping: float = 0.0,
                    schedule: str | Callable | None = None, surface: str = "aluminium",
                    engine: PybulletEngine | None = None) -> list[dict[str, float]]:
    """Errors vs Hertz of given parameters (or a schedule) at each height."""
    eng = engine or PybulletEngine()
    try:
        eng.contact_stiffness, eng.contact_damping, eng.schedule = contact_stiffness, contact_damping, schedule
        return [errors_vs_hertz(eng.simulate(s), s) for s in scenes_for(subject, heights_m, timestep_s, surface)]
    finally:
        if engine is None:
            eng.close()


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


def damping_for_restitution(subject: str | DropScene, height_m: float = 0.30, timestep_s: float = DEFAULT_TIMESTEP_S,
                            restitution: float = 0.75, contact_stiffness: float | None = None,
                            criterion: str = "curve_lsq", max_evaluations: int = MAX_EVALUATIONS,
                            surface: str = "aluminium", tol: float = 1e-3) -> PybulletCalibration:
    """contactDamping C giving a coefficient of restitution ``restitution`` (rebound/impact
    speed) at K fixed (fitted by ``criterion`` when not given). ``extra`` reports the
    errors without damping (``undamped``) so the effect of C on peak and pulse is explicit.
    Closed-form start: linear damped oscillator ``zeta = -ln e / sqrt(pi^2 + ln^2 e)``,
    ``C = 2 zeta sqrt(K m) - K dt`` (the implicit scheme already damps about ``K dt``)."""
    _check_budget(max_evaluations)
    t0 = time.perf_counter()
    sims = 0
    base = None
    if contact_stiffness is None:
        base = calibrate(subject, [height_m], timestep_s, criterion, 0.0, surface=surface)
        contact_stiffness, sims = base.contact_stiffness, base.simulations
    K = float(contact_stiffness)
    scene = scenes_for(subject, [height_m], timestep_s, surface)[0]
    runner = _Counter()
    cache: dict[float, dict[str, float]] = {}

    def ev(C):
        C = max(float(C), 0.0)
        if C not in cache:
            if len(cache) >= max_evaluations:
                raise _BudgetExhausted()
            cache[C] = errors_vs_hertz(runner.run(scene, K, C), scene)
        return cache[C]

    def f(C):
        return ev(C)["rebound_velocity_ratio"] - restitution

    m = scene.mass_kg
    le = math.log(restitution)
    zeta = -le / math.sqrt(math.pi ** 2 + le ** 2)
    C0 = max(2 * zeta * math.sqrt(K * m) - K * timestep_s, 0.0)
    converged, message, best = False, "", C0
    try:
        undamped = ev(0.0)
        if undamped["rebound_velocity_ratio"] < restitution:
            raise ValueError(f"with contactDamping 0 the restitution is already "
                             f"{undamped['rebound_velocity_ratio']:.4f} < {restitution} (numerical damping K dt); "
                             "reduce the timestep")
        a, b = C0 / 1.5, C0 * 1.5 if C0 > 0 else 1.0
        while f(b) > 0:
            a, b = b, b * 2
        if f(a) < 0:
            a = 0.0
        best = float(optimize.brentq(f, a, b, xtol=1e-9, rtol=1e-6, maxiter=max_evaluations))
        converged = abs(f(best)) < tol
        message = "bracketed Brent root on the rebound velocity ratio"
    except _BudgetExhausted:
        best = min(cache, key=lambda c: abs(cache[c]["rebound_velocity_ratio"] - restitution))
        message = f"evaluation budget of {max_evaluations} exhausted"
    r = cache[best]     # best is always an evaluated point: the root (evaluated by the tolerance check) or the best so far
    runner.close()
    return PybulletCalibration(
        params={"contactStiffness": K, "contactDamping": best, "lateralFriction": 0.5},
        criterion="restitution", timestep_s=float(timestep_s), heights_m=[float(height_m)],
        simulations=sims + runner.simulations, wall_s=time.perf_counter() - t0, converged=converged,
        achieved=[{k: r[k] for k in ("height_m",) + _ERR_KEYS}], subject=_subject_name(subject),
        mode="restitution", evaluations=len(cache), message=message,
        extra={"target_restitution": restitution, "achieved_restitution": r["rebound_velocity_ratio"],
               "closed_form_guess_C": C0, "stiffness_criterion": criterion if base else "given",
               "undamped": {k: undamped[k] for k in _ERR_KEYS + ("rebound_velocity_ratio",)},
               "damping_effect_pct": {k: r[k] - undamped[k] for k in ("peak_accel_err_pct", "pulse_width_err_pct",
                                                                      "max_compression_err_pct")}})


def tradeoff(subject: str | DropScene, height_m: float = 0.30, timestep_s: float = DEFAULT_TIMESTEP_S,
             criteria: Sequence[str] = CRITERIA, contact_damping: float = 0.0,
             surface: str = "aluminium") -> pd.DataFrame:
    """For each criterion: the fitted K and the resulting error in every metric (one row each)."""
    rows = []
    for c in criteria:
        cal = calibrate(subject, [height_m], timestep_s, c, contact_damping, surface=surface)
        rows.append({"subject": cal.subject, "criterion": c, "height_m": float(height_m), "timestep_s": timestep_s,
                     "contactStiffness": cal.contact_stiffness, "contactDamping": contact_damping,
                     **{k: cal.achieved[0][k] for k in _ERR_KEYS},
                     "simulations": cal.simulations, "converged": cal.converged, "wall_s": cal.wall_s})
    return pd.DataFrame(rows)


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


# --- dissipative (Hunt-Crossley) targets ------------------------------------------------------
RESTITUTION_TOL = 0.02          # |achieved - reference restitution|
TOL_DISSIPATIVE_PCT = 2.0       # peak, pulse width, compression vs the Hunt-Crossley reference
# weight of the restitution error against the (fractional) peak/pulse/compression errors: a
# linear spring misses the peak by ~12 % whatever C is, and at weight 1 the compromise leaves
# the restitution 0.085 off; at 10 the restitution is met and the peak moves < 1 %
W_RESTITUTION = 10.0
_DISS_REF_CACHE: dict[tuple, tuple[Any, dict[str, float]]] = {}


def dissipative_reference(scene: DropScene, restitution: float, damping_formula: str = "exact"):
    """(trajectory, metrics) of the Hunt–Crossley reference (gravity kept) for the scene (cached)."""
    key = (scene.mass_kg, scene.stiffness_N_per_m1p5, scene.v0_mps, scene.gravity_mps2, restitution, damping_formula)
    if key not in _DISS_REF_CACHE:
        tr = HertzEngine(contact_gravity=True, restitution=restitution, damping_formula=damping_formula).simulate(scene)
        _DISS_REF_CACHE[key] = (tr, metrics(tr))
    return _DISS_REF_CACHE[key]


def errors_vs_dissipative(traj, scene: DropScene, restitution: float, damping_formula: str = "exact") -> dict:
    """Errors (%) of a trajectory against the Hunt–Crossley reference, plus the restitution error."""
    ref, mh = dissipative_reference(scene, restitution, damping_formula)
    m = metrics(traj)
    return {"height_m": float(scene.drop_height_m),
            **{f"{q}_err_pct": 100.0 * (m[k] / mh[k] - 1.0) for q, k in
               (("peak_accel", "peak_accel_g"), ("pulse_width", "pulse_width_ms"),
                ("max_compression", "max_compression_mm"))},
            "curve_rms_pct": curve_rms_pct(traj, ref), "rebound_velocity_ratio": m["rebound_velocity_ratio"],
            "reference_restitution": mh["rebound_velocity_ratio"],
            "restitution_err": m["rebound_velocity_ratio"] - mh["rebound_velocity_ratio"],
            "damping_alpha_s_per_m": ref.info["dissipation"]["damping_alpha_s_per_m"]}


def _diss_ok(rows) -> tuple[bool, float, float]:
    worst = max(abs(r[k]) for r in rows for k in _ERR_KEYS[:3])
    worst_e = max(abs(r["restitution_err"]) for r in rows)
    return worst <= TOL_DISSIPATIVE_PCT and worst_e <= RESTITUTION_TOL, worst, worst_e


def calibrate_dissipative(scene: DropScene, restitution: float, damping_formula: str = "exact",
                          max_evaluations: int = 60) -> dict[str, Any]:
    """Fit contactStiffness K and contactDamping C together (linear spring-damper, backward
    Euler ``F = K x + C u``) to the Hunt–Crossley reference at one height: bounded least
    squares (trf) in (ln K, ln C) on the peak, pulse and compression errors (fractions) and
    the restitution error (weighted :data:`W_RESTITUTION`). Start: K of the elastic curve_lsq closed form, C of
    :func:`damping_for_restitution`'s damped-oscillator guess."""
    _check_budget(max_evaluations)
    _, mh = dissipative_reference(scene, restitution, damping_formula)
    m, dt = scene.mass_kg, scene.settings.timestep_s
    K0 = closed_form_guess("curve_lsq", scene)
    le = math.log(max(mh["rebound_velocity_ratio"], 1e-6))
    C0 = max(2 * (-le / math.sqrt(math.pi ** 2 + le ** 2)) * math.sqrt(K0 * m) - K0 * dt, 1e-3)
    runner = _Counter()
    rows: dict[bytes, dict] = {}

    def row(q):
        key = np.asarray(q, float).tobytes()
        if key not in rows:
            if len(rows) >= max_evaluations:
                raise _BudgetExhausted()
            try:
                rows[key] = errors_vs_dissipative(runner.run(scene, math.exp(q[0]), math.exp(q[1])), scene,
                                                  restitution, damping_formula)
            except EngineError:
                rows[key] = None
        return rows[key]

    def fun(q):
        r = row(q)
        if r is None:
            return np.full(4, 1.0)
        return np.array([r["peak_accel_err_pct"] / 100, r["pulse_width_err_pct"] / 100,
                         r["max_compression_err_pct"] / 100, W_RESTITUTION * r["restitution_err"]])

    q0 = np.array([math.log(K0), math.log(C0)])
    try:
        res = optimize.least_squares(fun, q0, bounds=(q0 - [2, 6], q0 + [2, 4]), method="trf", diff_step=1e-3,
                                     xtol=1e-6, ftol=1e-8, max_nfev=max_evaluations)
        q, msg = res.x, f"least_squares: {res.message}"
    except _BudgetExhausted:
        q = min((np.frombuffer(k) for k, r in rows.items() if r is not None),
                key=lambda qq: float(fun(qq) @ fun(qq)))
        msg = f"evaluation budget {max_evaluations} exhausted; best point so far"
    r = row(q) if np.asarray(q, float).tobytes() in rows or len(rows) < max_evaluations else None
    runner.close()
    ok, worst, worst_e = _diss_ok([r]) if r else (False, math.inf, math.inf)
    return {"height_m": scene.drop_height_m, "v0_mps": scene.v0_mps, "contactStiffness": math.exp(q[0]),
            "contactDamping": math.exp(q[1]), "converged": ok, "simulations": runner.simulations,
            "message": msg + f"; worst |err| {worst:.3f} % (tol {TOL_DISSIPATIVE_PCT} %), |restitution err| "
                             f"{worst_e:.4f} (tol {RESTITUTION_TOL})", **(r or {})}


def dissipative_law(base: DropScene, heights_m: Sequence[float], timestep_s: float, restitution: float,
                    damping_formula: str = "exact") -> dict[str, Any]:
    """(K, C) fitted per height and the laws K = c v0^p, C = cC v0^pC (least squares, log-log)."""
    fits = [calibrate_dissipative(s, restitution, damping_formula)
            for s in scenes_for(base, heights_m, timestep_s)]
    v = np.array([f["v0_mps"] for f in fits])
    out = {"fits": fits, "simulations": int(sum(f["simulations"] for f in fits)),
           "converged": all(f["converged"] for f in fits)}
    for name, key in (("stiffness", "contactStiffness"), ("damping", "contactDamping")):
        y = np.array([f[key] for f in fits])
        p, logc = np.polyfit(np.log(v), np.log(y), 1) if len(v) > 1 else (0.0, math.log(y[0]))
        out[name] = {"c": float(math.exp(logc)), "p": float(p),
                     "law": f"{key} = {math.exp(logc):.6g} * v0^{p:.4f} (v0 in m/s)",
                     "max_law_deviation_pct": float(np.max(np.abs(math.exp(logc) * v ** p / y - 1)) * 100)}
    return out


class _DissipativeLinearPybullet:
    """Linear PyBullet contact whose K and C follow the fitted speed laws (dissipative mode)."""

    name = "pybullet"

    def __init__(self, law: dict):
        self.law = law
        self.engine = PybulletEngine(contact_stiffness=law["stiffness"]["c"])

    def simulate(self, scene):
        self.engine.contact_stiffness = stiffness_for_speed(self.law["stiffness"], scene.v0_mps)
        self.engine.contact_damping = stiffness_for_speed(self.law["damping"], scene.v0_mps)
        return self.engine.simulate(scene)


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


class _DissipativeScheduledPybullet:
    """Scheduled PyBullet with the Hunt–Crossley factor; alpha from the scene's reference."""

    name = "pybullet_scheduled"

    def __init__(self, restitution: float, damping_formula: str = "exact"):
        self.restitution, self.damping_formula = restitution, damping_formula
        self.engine = PybulletEngine(schedule="hertz")

    def alpha(self, scene) -> float:
        ref, _ = dissipative_reference(scene, self.restitution, self.damping_formula)
        return ref.info["dissipation"]["damping_alpha_s_per_m"]

    def simulate(self, scene):
        self.engine.schedule = hunt_crossley_schedule(scene.stiffness_N_per_m1p5, scene.mass_kg, self.alpha(scene),
                                                      scene.gravity_mps2)
        return self.engine.simulate(scene)


def tuned_dissipative(scenes, timestep_s: float, restitution: float, damping_formula: str = "exact",
                      scheduled_mode: bool = False):
    """``(engine, params)`` tuned to the Hunt–Crossley reference: linear K and C fitted together
    per height (speed laws over several heights), or the scheduled mode with the HC factor."""
    base = scenes[0]       # its head and surface; every fit runs scenes_for(base, ..., timestep_s)
    hs = scene_heights(scenes)
    common = {"subject": base.head.name, "surface": base.surface.name, "timestep_s": timestep_s,
              "mass_kg": base.mass_kg, "contact_stiffness_N_per_m1.5": base.stiffness_N_per_m1p5,
              "restitution": {"target": restitution, "damping_formula": damping_formula}}
    if scheduled_mode:
        eng = _DissipativeScheduledPybullet(restitution, damping_formula)
        rows = [errors_vs_dissipative(eng.simulate(s), s, restitution, damping_formula)
                for s in scenes_for(base, hs, timestep_s)]
        ok, worst, worst_e = _diss_ok(rows)
        params = {**common, "engine": "pybullet_scheduled", "mode": "scheduled",
                  "schedule": "contactStiffness = K_hertz (1 + alpha u) each step, contactDamping 0",
                  "converged": ok, "simulations": len(rows), "worst_err_pct": round(worst, 3),
                  "worst_restitution_err": round(worst_e, 4), "achieved": rows}
        return eng, params
    law = dissipative_law(base, hs, timestep_s, restitution, damping_formula)
    ok, worst, worst_e = _diss_ok(law["fits"])
    params = {**common, "engine": "pybullet", "mode": "speed_law" if len(hs) > 1 else "single_height",
              "contactStiffness": law["stiffness"]["law"], "contactDamping": law["damping"]["law"],
              "converged": ok, "simulations": law["simulations"], "worst_err_pct": round(worst, 3),
              "worst_restitution_err": round(worst_e, 4), "achieved": law["fits"]}
    return _DissipativeLinearPybullet(law), params
