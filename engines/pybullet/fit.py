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

The other roles of the PyBullet calibration live beside this module: :mod:`.speed_law` (K
fitted per impact speed, K = c v0^p), :mod:`.restitution` (contactDamping for a restitution,
K and C fitted together to the Hunt–Crossley reference), :mod:`.scheduled` (the per-step
stiffness schedules, elastic and Hunt–Crossley) and :mod:`.tune` (what the backend's
``tune`` returns).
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
from hertz_head_drop.engines.base import EngineError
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
class _Evaluations:
    """The error rows (one per scene) of each evaluated ln K, cached, and counted against the
    budget: a new point past ``max_evaluations`` raises :class:`_BudgetExhausted`."""

    def __init__(self, runner: _Counter, scenes: list[DropScene], contact_damping: float, max_evaluations: int):
        self.runner, self.scenes, self.C, self.max_evaluations = runner, scenes, contact_damping, max_evaluations
        self.cache: dict[float, list[dict[str, float]]] = {}
        self.count = 0

    def __call__(self, logK: float) -> list[dict[str, float]]:
        if logK in self.cache:
            return self.cache[logK]
        if self.count >= self.max_evaluations:
            raise _BudgetExhausted()
        self.count += 1
        res = [errors_vs_hertz(self.runner.run(s, math.exp(logK), self.C), s) for s in self.scenes]
        self.cache[logK] = res
        return res


def _fit_curve(evaluate: _Evaluations, max_evaluations: int) -> tuple[float, bool, str]:
    """curve_lsq: bounded Brent in ln K between the pulse and peak closed forms (30 % margin)."""
    scs = evaluate.scenes
    lo = min(math.log(closed_form_guess("pulse_width", s)) for s in scs) - math.log(1.3)
    hi = max(math.log(closed_form_guess("peak_accel", s)) for s in scs) + math.log(1.3)

    def obj(lk):
        return float(np.sqrt(np.mean([r["curve_rms_pct"] ** 2 for r in evaluate(lk)])))

    best, converged, on_bound, res = _bounded_log_fit(obj, lo, hi, max_evaluations)
    message = f"bounded Brent in log K on [{math.exp(lo):.4g}, {math.exp(hi):.4g}] N/m: {res.message}"
    if on_bound:
        message += "; optimum on a bound"
    return best, converged, message


def _fit_root(evaluate: _Evaluations, criterion: str, logK0: float, max_evaluations: int) -> tuple[float, bool, str]:
    """One height, a metric criterion: the root of its error in ln K, bracketed by power-law steps
    from the closed form, then Brent; raises :class:`_Done` at the first point within ROOT_FTOL."""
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
    return best, converged, "bracketed Brent root (stopped on the K tolerance)"


def _fit_heights(evaluate: _Evaluations, criterion: str, guesses: list[float],
                 max_evaluations: int) -> tuple[float, bool, str]:
    """Several heights, a metric criterion: bounded Brent on the mean squared error in ln K."""
    ek = _ERR_OF[criterion]
    lo, hi = math.log(min(guesses)) - math.log(1.5), math.log(max(guesses)) + math.log(1.5)

    def obj(lk):
        return float(np.mean([r[ek] ** 2 for r in evaluate(lk)]))

    best, converged, _, res = _bounded_log_fit(obj, lo, hi, max_evaluations)
    return best, converged, f"multi-height least squares of {ek}, bounded Brent: {res.message}"


def _fit(evaluate: _Evaluations, criterion: str, guesses: list[float], max_evaluations: int) -> tuple[float, bool, str]:
    """(best ln K, converged, message) of the criterion's fit. An exhausted budget or an engine
    error returns the best point evaluated so far, not converged (an engine error on the very
    first drop has nothing to return and is raised)."""
    try:
        if criterion == "curve_lsq":
            return _fit_curve(evaluate, max_evaluations)
        if len(evaluate.scenes) == 1:
            return _fit_root(evaluate, criterion, float(np.mean(np.log(guesses))), max_evaluations)
        return _fit_heights(evaluate, criterion, guesses, max_evaluations)
    except _Done as done:
        return float(done.args[0]), True, f"bracketed Brent root (|criterion error| < {ROOT_FTOL * 100:g} %)"
    except _BudgetExhausted:    # after at least one evaluation (max_evaluations >= 1)
        best = min(evaluate.cache, key=lambda lk: _score(criterion, evaluate.cache[lk]))
        return best, False, f"evaluation budget of {max_evaluations} exhausted; best point so far returned"
    except EngineError as e:
        if not evaluate.cache:  # the very first drop failed: nothing to return
            evaluate.runner.close()
            raise
        best = min(evaluate.cache, key=lambda lk: _score(criterion, evaluate.cache[lk]))
        return best, False, f"engine error during the fit: {e}"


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
    evaluate = _Evaluations(runner, scs, C, max_evaluations)
    guesses = [closed_form_guess(criterion, s) for s in scs]
    best, converged, message = _fit(evaluate, criterion, guesses, max_evaluations)
    # best is an evaluated point: brentq and bounded Brent return points they evaluated, the
    # handlers pick from the cache
    achieved = [{k: r[k] for k in ("height_m",) + _ERR_KEYS} for r in evaluate.cache[best]]
    runner.close()
    K = math.exp(best)
    return PybulletCalibration(
        params={"contactStiffness": K, "contactDamping": C, "lateralFriction": lateral_friction},
        criterion=criterion, timestep_s=float(timestep_s), heights_m=heights,
        simulations=runner.simulations, wall_s=time.perf_counter() - t_start, converged=converged,
        achieved=achieved, subject=_subject_name(subject),
        mode="single_height" if len(heights) == 1 else "multi_height", evaluations=evaluate.count,
        message=message,
        extra={"closed_form_guess_N_per_m": guesses, "pybullet_version": pybullet_version(),
               "details": evaluate.cache[best]})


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
