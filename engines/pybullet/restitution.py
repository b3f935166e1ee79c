"""PyBullet contactDamping for a restitution, and the linear contact fitted to the
Hunt–Crossley reference.

* :func:`damping_for_restitution`: C giving a coefficient of restitution at a fixed K, the
  elastic comparison (errors against exact Hertz) kept;
* :func:`calibrate_dissipative`: K and C fitted together to the Hunt–Crossley reference
  ``m x'' = m g - k x^1.5 (1 + alpha xdot)`` (:mod:`engines.hertz.dissipative`) at one height,
  and :func:`dissipative_law` the speed laws K = c v0^p, C = cC v0^pC over several.

A linear spring-damper ``F = K x + C u`` (backward Euler) cannot follow ``k x^1.5 (1 + alpha
xdot)``; the scheduled stiffness of :mod:`.scheduled` can.
"""
from __future__ import annotations

import math
import time
from typing import Any, Sequence

import numpy as np
from scipy import optimize

from hertz_head_drop.engines.base import EngineError
from hertz_head_drop.engines.hertz import HertzEngine
from hertz_head_drop.engines.hertz.alpha_mode import ConstantAlphaReference
from hertz_head_drop.engines.metrics import curve_rms_pct, metrics
from hertz_head_drop.engines.pybullet.drop import PybulletEngine
from hertz_head_drop.engines.pybullet.fit import (_ERR_KEYS, MAX_EVALUATIONS, PybulletCalibration, _BudgetExhausted,
                                                  _check_budget, _Counter, _subject_name, calibrate,
                                                  closed_form_guess, errors_vs_hertz, scenes_for)
from hertz_head_drop.engines.pybullet.speed_law import stiffness_for_speed
from hertz_head_drop.scenes import DropScene
from hertz_head_drop.scenes.defaults import DEFAULT_TIMESTEP_S


def damped_oscillator_damping(K: float, mass_kg: float, restitution: float, timestep_s: float) -> float:
    """contactDamping C (N s/m) of a linear damped oscillator with restitution e, the start of
    :func:`damping_for_restitution`: ``zeta = -ln e / sqrt(pi^2 + ln^2 e)``, ``C = 2 zeta sqrt(K m)
    - K dt`` (the implicit scheme already damps about ``K dt``), floored at 0."""
    le = math.log(restitution)
    zeta = -le / math.sqrt(math.pi ** 2 + le ** 2)
    return max(2 * zeta * math.sqrt(K * mass_kg) - K * timestep_s, 0.0)


class _DampingRuns:
    """Drops at a fixed K for a contactDamping C (floored at 0), cached by C and counted
    against the budget: a new C past ``max_evaluations`` raises :class:`_BudgetExhausted`."""

    def __init__(self, runner: _Counter, scene: DropScene, K: float, max_evaluations: int):
        self.runner, self.scene, self.K, self.max_evaluations = runner, scene, K, max_evaluations
        self.cache: dict[float, dict[str, float]] = {}

    def __call__(self, C: float) -> dict[str, float]:
        C = max(float(C), 0.0)
        if C not in self.cache:
            if len(self.cache) >= self.max_evaluations:
                raise _BudgetExhausted()
            self.cache[C] = errors_vs_hertz(self.runner.run(self.scene, self.K, C), self.scene)
        return self.cache[C]


def _damping_root(ev: _DampingRuns, restitution: float, C0: float, max_evaluations: int,
                  tol: float) -> tuple[dict[str, float], float, bool, str]:
    """(undamped row, C, converged, message): Brent's root of e(C) = restitution. The first
    bracket is [C0 / 1.5, 1.5 C0] ([0, 1] when C0 = 0); its top is doubled until e falls below
    the target, and its bottom is 0 when e is already below it there. ``converged``: |e - target|
    < ``tol`` at the root. An exhausted budget returns the evaluated C nearest the target.
    Raises ValueError when the undamped drop already rebounds below the target (at equality C = 0)."""
    def f(C):
        return ev(C)["rebound_velocity_ratio"] - restitution

    undamped = ev(0.0)
    if undamped["rebound_velocity_ratio"] < restitution:
        raise ValueError(f"with contactDamping 0 the restitution is already "
                         f"{undamped['rebound_velocity_ratio']:.4f} < {restitution} (numerical damping K dt); "
                         "reduce the timestep")
    try:
        a, b = C0 / 1.5, C0 * 1.5 if C0 > 0 else 1.0
        while f(b) > 0:
            a, b = b, b * 2
        if f(a) < 0:
            a = 0.0
        best = float(optimize.brentq(f, a, b, xtol=1e-9, rtol=1e-6, maxiter=max_evaluations))
        return undamped, best, abs(f(best)) < tol, "bracketed Brent root on the rebound velocity ratio"
    except _BudgetExhausted:
        best = min(ev.cache, key=lambda c: abs(ev.cache[c]["rebound_velocity_ratio"] - restitution))
        return undamped, best, False, f"evaluation budget of {max_evaluations} exhausted"


def damping_for_restitution(subject: str | DropScene, height_m: float = 0.30, timestep_s: float = DEFAULT_TIMESTEP_S,
                            restitution: float = 0.75, contact_stiffness: float | None = None,
                            criterion: str = "curve_lsq", max_evaluations: int = MAX_EVALUATIONS,
                            surface: str = "aluminium", tol: float = 1e-3) -> PybulletCalibration:
    """contactDamping C giving a coefficient of restitution ``restitution`` (rebound/impact
    speed) at K fixed (fitted by ``criterion`` when not given). ``extra`` reports the
    errors without damping (``undamped``) so the effect of C on peak and pulse is explicit.
    Closed-form start: :func:`damped_oscillator_damping`."""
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
    ev = _DampingRuns(runner, scene, K, max_evaluations)
    C0 = damped_oscillator_damping(K, scene.mass_kg, restitution, timestep_s)
    undamped, best, converged, message = _damping_root(ev, restitution, C0, max_evaluations, tol)
    r = ev.cache[best]  # best is always an evaluated point: the root (evaluated by the tolerance check) or the best so far
    runner.close()
    return PybulletCalibration(
        params={"contactStiffness": K, "contactDamping": best, "lateralFriction": 0.5},
        criterion="restitution", timestep_s=float(timestep_s), heights_m=[float(height_m)],
        simulations=sims + runner.simulations, wall_s=time.perf_counter() - t0, converged=converged,
        achieved=[{k: r[k] for k in ("height_m",) + _ERR_KEYS}], subject=_subject_name(subject),
        mode="restitution", evaluations=len(ev.cache), message=message,
        extra={"target_restitution": restitution, "achieved_restitution": r["rebound_velocity_ratio"],
               "closed_form_guess_C": C0, "stiffness_criterion": criterion if base else "given",
               "undamped": {k: undamped[k] for k in _ERR_KEYS + ("rebound_velocity_ratio",)},
               "damping_effect_pct": {k: r[k] - undamped[k] for k in ("peak_accel_err_pct", "pulse_width_err_pct",
                                                                      "max_compression_err_pct")}})


# --- the Hunt-Crossley reference and the linear contact fitted to it -------------------------------
RESTITUTION_TOL = 0.02          # |achieved - reference restitution|
TOL_DISSIPATIVE_PCT = 2.0       # peak, pulse width, compression vs the Hunt-Crossley reference
# weight of the restitution error against the (fractional) peak/pulse/compression errors: a
# linear spring misses the peak by ~12 % whatever C is, and at weight 1 the compromise leaves
# the restitution 0.085 off; at 10 the restitution is met and the peak moves < 1 %
W_RESTITUTION = 10.0
_DISS_REF_CACHE: dict[tuple, tuple[Any, dict[str, float]]] = {}


def dissipative_reference(scene: DropScene, restitution: float, damping_formula: str = "exact",
                          alpha_v0_mps: float | None = None):
    """(trajectory, metrics) of the Hunt–Crossley reference (gravity kept) for the scene (cached):
    alpha re-derived from ``restitution`` at the scene's impact speed, or, with ``alpha_v0_mps``,
    the constant alpha that gives it at that speed (:mod:`engines.hertz.alpha_mode`)."""
    key = (scene.mass_kg, scene.stiffness_N_per_m1p5, scene.v0_mps, scene.gravity_mps2, restitution, damping_formula,
           alpha_v0_mps)
    if key not in _DISS_REF_CACHE:
        ref = (HertzEngine(contact_gravity=True, restitution=restitution, damping_formula=damping_formula)
               if alpha_v0_mps is None else ConstantAlphaReference(restitution, damping_formula, alpha_v0_mps))
        tr = ref.simulate(scene)
        _DISS_REF_CACHE[key] = (tr, metrics(tr))
    return _DISS_REF_CACHE[key]


def errors_vs_dissipative(traj, scene: DropScene, restitution: float, damping_formula: str = "exact",
                          alpha_v0_mps: float | None = None) -> dict:
    """Errors (%) of a trajectory against the Hunt–Crossley reference (constant alpha with
    ``alpha_v0_mps``), plus the restitution error against the reference's own e."""
    ref, mh = dissipative_reference(scene, restitution, damping_formula, alpha_v0_mps)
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
                          max_evaluations: int = 60, alpha_v0_mps: float | None = None) -> dict[str, Any]:
    """Fit contactStiffness K and contactDamping C together (linear spring-damper, backward
    Euler ``F = K x + C u``) to the Hunt–Crossley reference at one height: bounded least
    squares (trf) in (ln K, ln C) on the peak, pulse and compression errors (fractions) and
    the restitution error (weighted :data:`W_RESTITUTION`). Start: K of the elastic curve_lsq closed form, C of
    :func:`damping_for_restitution`'s damped-oscillator guess. ``alpha_v0_mps``: the reference
    keeps the constant alpha that gives ``restitution`` at that impact speed."""
    _check_budget(max_evaluations)
    _, mh = dissipative_reference(scene, restitution, damping_formula, alpha_v0_mps)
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
                                                  restitution, damping_formula, alpha_v0_mps)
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
                    damping_formula: str = "exact", alpha_v0_mps: float | None = None) -> dict[str, Any]:
    """(K, C) fitted per height and the laws K = c v0^p, C = cC v0^pC (least squares, log-log);
    ``alpha_v0_mps``: fitted to the constant-alpha reference (:func:`calibrate_dissipative`)."""
    fits = [calibrate_dissipative(s, restitution, damping_formula, alpha_v0_mps=alpha_v0_mps)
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
