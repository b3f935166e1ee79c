"""Calibrate MuJoCo's solref/solimp so a free-sphere drop follows the scene's Hertz law.

Force law being tuned (engines/mujoco/drop.py, verified in tests)::

    F = m (d(x)/dmax)^2 S x + m (d(x)/dmax) D xdot + m d(x) g,   solref = (-S, -D)

Target: HertzEngine(contact_gravity=True), i.e. m x'' = m g - k x^1.5 (MuJoCo keeps
gravity during contact, so the comparison is like with like).

Start map (near closed form, :func:`engines.mujoco.drop.hertz_start_params`): the
scale-free problem (x/d, t v0/d) has one best solimp *shape* (d0/dmax, width/d,
midpoint, power), found once by this fit and stored as a constant; S then follows in
closed form from equal stored energy at the Hertz compression d:
``m S int_0^d (imp/dmax)^2 x dx = (2/5) k d^2.5``.

Fit: bounded least squares (scipy ``least_squares``, trf) on the a(t) residuals
(MuJoCo interpolated onto the Hertz samples, as a fraction of the Hertz peak) plus the
relative errors of peak acceleration, pulse width and max compression, at the user's
timestep/integrator. Jacobians are forward differences evaluated as one batched
``mujoco.rollout`` call. Parameters: ln S, power, ln d0 (dmax, width/d and midpoint fixed by the start map:
width and power are nearly degenerate once the midpoint is small).

Mass: S (and D) are per unit effective mass. The same force for a body of mass m'
needs ``S' = S m/m'``, ``D' = D m/m'`` (:meth:`MujocoCalibration.params_for_mass`); for a
head on an articulated neck the effective contact mass differs from the head mass
(``diagexact`` makes MuJoCo use the exact one).

Counting: ``rollouts`` = parameter sets simulated (each over every fitted height);
``simulations`` = rollouts x heights.
"""
from __future__ import annotations

import math
import time
from typing import Sequence

import mujoco
import numpy as np
from mujoco import rollout as mj_rollout
from scipy import optimize

from hertz_head_drop.engines.metrics import _crossing, curve_rms_pct, metrics
from hertz_head_drop.engines.base import EngineError, scene_heights
from hertz_head_drop.engines.hertz import HertzEngine, peaks_gravity
from hertz_head_drop.engines.mujoco.calibration_record import MujocoCalibration
from hertz_head_drop.engines.mujoco.drop import MujocoEngine, hertz_start_params, impedance
from hertz_head_drop.scenes import DropScene

DEFAULT_HEIGHTS_M = (0.15, 0.3, 0.6, 1.0, 2.0)
# universal shapes (d0/dmax, width/d_ref, midpoint, power); d_ref = Hertz compression at
# the (largest) calibrated height. Found by running the free fit on the scale-free problem.
SHAPE_SINGLE = (0.452, 4.48, 0.001, 6.17)
SHAPE_MULTI = (0.453, 4.48, 0.001, 7.76)
TOL_SINGLE_PCT = 1.0
TOL_MULTI_PCT = 2.0
RESTITUTION_TOL = 0.02    # |achieved - reference restitution| of a dissipative fit
TOL_DISSIPATIVE_PCT = 2.0  # peak, pulse width, compression vs the Hunt-Crossley reference (issue 15 target)
# weight of the a(t) residuals in a dissipative fit: the targets are the scalars, and at
# weight 1 the curve (6-7 % RMS, the damping forms differ) holds them ~1 % further off
W_CURVE_DISSIPATIVE = 0.3


# ------------------------------------------------------------------------------------
class _Problem:
    """Batched evaluation of parameter sets over the calibration heights.

    ``dissipation``: None (elastic Hertz reference) or {"restitution", "damping_formula"}
    for the Hunt–Crossley reference; the residuals then also hold the restitution error."""

    def __init__(self, base: DropScene, heights: Sequence[float], n_ref: int = 201, nthread: int = 1,
                 dissipation: dict | None = None):
        self.heights = [float(h) for h in heights]
        # (the scene names only reach EngineError messages, which run() turns into residuals)
        self.scenes = [base.with_(height_m=h, contact_velocity_mps=None) for h in self.heights]
        self.engine = MujocoEngine()  # (its timestep check is never called here)
        self.m, self.k = base.mass_kg, base.stiffness_N_per_m1p5
        self.dissipation = dissipation or None
        self.refs = [HertzEngine(contact_gravity=True, n_samples=n_ref, **(dissipation or {})).simulate(s)
                     for s in self.scenes]
        self.hp = [r.info["exact"] for r in self.refs]
        taus = [p["pulse_width_s"] for p in self.hp]
        # one model; heights differ only by initial velocity
        sol0, imp0 = hertz_start_params(self.k, self.m, self.hp[-1]["max_compression_m"])
        self.model = self.engine.build(self.scenes[0], sol0, imp0)
        self.x0 = np.stack([self.engine.initial_state(self.model, s) for s in self.scenes])
        self.nstep = max(self.engine.n_steps(s, t) for s, t in zip(self.scenes, taus))
        self.nthread = max(1, int(nthread))
        self.datas = [mujoco.MjData(self.model) for _ in range(self.nthread)]
        self.rollouts = 0

    def models(self, params: Sequence[tuple]) -> list:
        out = []
        for solref, solimp in params:
            mm = self.model.__copy__()
            mm.geom_solref[1] = solref
            mm.geom_solimp[1] = solimp
            out.append(mm)
        return out

    def run(self, params: Sequence[tuple]):
        """Trajectories [set][height] (EngineError instances for failed runs)."""
        nh = len(self.scenes)
        models = [mm for mm in self.models(params) for _ in range(nh)]
        x0 = np.tile(self.x0, (len(params), 1))
        states, sens = mj_rollout.rollout(models, self.datas, x0, nstep=self.nstep)
        self.rollouts += len(params)
        out = []
        for i in range(len(params)):
            row = []
            for j, sc in enumerate(self.scenes):
                b = i * nh + j
                try:
                    row.append(self.engine._trajectory(sc, models[b], x0[b], states[b], sens[b],
                                                       self.hp[j]["pulse_width_s"], 0))
                except EngineError as e:
                    row.append(e)
            out.append(row)
        return out

    def residuals(self, trajs, w_curve: float = 1.0, w_scalar: float = 1.0) -> np.ndarray:
        res = []
        for tr, ref, hp in zip(trajs, self.refs, self.hp):
            n = len(ref.t_s)
            n_scalar = 3 if self.dissipation is None else 4
            if isinstance(tr, Exception):
                res.append(np.full(n + n_scalar, 1.0))
                continue
            s = _fast_metrics(tr)
            if s is None:
                res.append(np.full(n + n_scalar, 1.0))
                continue
            pk = hp["peak_accel_mps2"]
            a = np.interp(ref.t_s + s["t0"], tr.t_s, tr.a_mps2, left=0.0, right=0.0)
            scalars = [s["peak"] / pk - 1, s["pulse"] / hp["pulse_width_s"] - 1,
                       s["xmax"] / hp["max_compression_m"] - 1]
            if self.dissipation is not None:  # restitution error, weighted as 1 % per 0.01
                scalars.append(s["e"] - ref.info["dissipation"]["coefficient_of_restitution"])
            res.append(np.concatenate([w_curve * (a - ref.a_mps2) / pk / math.sqrt(n),
                                       w_scalar * np.array(scalars)]))
        return np.concatenate(res)


def _fast_metrics(tr) -> dict | None:
    t, x = tr.t_s, tr.x_m
    inside = x > 0
    if not inside.any():
        return None
    i1 = int(np.argmax(inside))
    after = ~inside[i1:]
    if not after.any() or i1 == 0:
        return None
    i2 = i1 + int(np.argmax(after))
    t0, t1 = _crossing(t, x, i1 - 1, i1), _crossing(t, x, i2 - 1, i2)
    vin = np.interp(t0, t, tr.v_mps)
    vout = np.interp(t1, t, tr.v_mps)
    return {"t0": t0, "pulse": t1 - t0, "peak": float(tr.a_mps2[i1 - 1:i2 + 1].max()),
            "xmax": float(x.max()), "e": -vout / vin}


# parameter vector p = [ln S, ln width, midpoint, power, ln d0]; dmax fixed
def _pack(solref, solimp) -> np.ndarray:
    return np.array([math.log(-solref[0]), math.log(solimp[2]), solimp[3], solimp[4], math.log(solimp[0])])


def _unpack(p, dmax, D=0.0):
    if len(p) > 5:  # dissipative fit: p[5] = ln D
        D = math.exp(p[5])
    return (-math.exp(p[0]), -D), (math.exp(p[4]), dmax, math.exp(p[1]), float(p[2]), float(p[3]))


def damping_start(scene: DropScene, heights_m: Sequence[float], solimp, e_target: float) -> float:
    """First-order D (solref (-S, -D)) for restitution ``e_target``: the energy lost,
    ``m v0^2 (1 - e^2)/2``, equated to the damping work along the elastic Hertz path,
    ``2 m D int_0^d (imp(x)/dmax) v(x) dx`` with ``v = v0 sqrt(1 - (x/d)^2.5)``; mean over heights."""
    out = []
    for h in heights_m:
        v0 = math.sqrt(2 * scene.gravity_mps2 * h)
        d = float(peaks_gravity(scene.mass_kg, scene.stiffness_N_per_m1p5, v0, scene.gravity_mps2).max_compression_m)
        xs = np.linspace(0.0, d, 2001)
        w = impedance(xs, solimp) / solimp[1] * v0 * np.sqrt(1 - (xs / d) ** 2.5)  # xs <= d: never negative
        out.append(0.5 * v0 ** 2 * (1 - e_target ** 2) / (2 * float(np.trapezoid(w, xs))))
    return float(np.mean(out))


def start_params(scene: DropScene, heights_m: Sequence[float]) -> tuple[tuple, tuple]:
    """Closed-form start map from (k, m, Hertz compression at the largest height)."""
    hs = sorted(heights_m)
    shape = SHAPE_SINGLE if len(hs) == 1 else SHAPE_MULTI
    d = [float(peaks_gravity(scene.mass_kg, scene.stiffness_N_per_m1p5, math.sqrt(2 * scene.gravity_mps2 * h),
                             scene.gravity_mps2).max_compression_m) for h in hs]
    solref, solimp = hertz_start_params(scene.stiffness_N_per_m1p5, scene.mass_kg, d[-1], shape)
    if len(hs) > 1:
        # S from equal stored energy at the geometric-mean compression (width stays on d_max)
        dm = math.sqrt(d[0] * d[-1])
        xs = np.linspace(0.0, dm, 2001)

        phi = (impedance(xs, solimp) / solimp[1]) ** 2
        S = 0.4 * scene.stiffness_N_per_m1p5 * dm ** 2.5 / (scene.mass_kg * float(np.trapezoid(phi * xs, xs)))
        solref = (-S, solref[1])
    return solref, solimp


def _achieved(scene: DropScene, heights, solref, solimp, dissipation: dict | None = None) -> list[dict]:
    eng = MujocoEngine(solref=solref, solimp=solimp, check_timestep=False)
    out = []
    for h in heights:
        sc = scene.with_(height_m=h, contact_velocity_mps=None, name=f"{scene.head.name}_{h:g}m")
        ref = HertzEngine(contact_gravity=True, **(dissipation or {})).simulate(sc)
        try:
            tr = eng.simulate(sc)
        except EngineError as e:
            out.append({"height_m": h, "error": str(e), "peak_accel_err_pct": math.inf,
                        "pulse_width_err_pct": math.inf, "max_compression_err_pct": math.inf,
                        "curve_rms_pct": math.inf})
            continue
        mm, mh = metrics(tr), metrics(ref)
        out.append({"height_m": h,
                    "peak_accel_err_pct": 100 * (mm["peak_accel_g"] / mh["peak_accel_g"] - 1),
                    "pulse_width_err_pct": 100 * (mm["pulse_width_ms"] / mh["pulse_width_ms"] - 1),
                    "max_compression_err_pct": 100 * (mm["max_compression_mm"] / mh["max_compression_mm"] - 1),
                    "curve_rms_pct": curve_rms_pct(tr, ref),
                    "rebound_velocity_ratio": mm["rebound_velocity_ratio"],
                    "mujoco": {k: mm[k] for k in ("peak_accel_g", "pulse_width_ms", "max_compression_mm")},
                    "hertz": {k: mh[k] for k in ("peak_accel_g", "pulse_width_ms", "max_compression_mm")}})
        if dissipation:
            out[-1]["reference_restitution"] = ref.info["dissipation"]["coefficient_of_restitution"]
            out[-1]["restitution_err"] = mm["rebound_velocity_ratio"] - out[-1]["reference_restitution"]
    return out


class _Budget(Exception):
    """The rollout budget is spent."""


def _start(scene: DropScene, heights, prob: _Problem, dissipation: dict | None, fit_shape: bool):
    """(p0, lo, hi, free, start solref, start solimp): the closed-form start map, the bounds, and the
    entries of p that are fitted (ln S, power, ln d0; and ln D for a dissipative fit)."""
    sol0, imp0 = start_params(scene, heights)
    p0 = _pack(sol0, imp0)
    # width (p[1]) and midpoint (p[2]) are never free (see ``free`` below): no bounds
    lo = np.array([p0[0] - 3, np.nan, np.nan, 1.0, math.log(1e-4)])
    hi = np.array([p0[0] + 3, np.nan, np.nan, 20.0, math.log(0.9 * imp0[1])])
    if dissipation is not None:
        e_ref = float(np.mean([r.info["dissipation"]["coefficient_of_restitution"] for r in prob.refs]))
        lnD0 = math.log(damping_start(scene, heights, imp0, e_ref))
        sol0 = (sol0[0], -math.exp(lnD0))
        p0, lo, hi = np.append(p0, lnD0), np.append(lo, lnD0 - 4), np.append(hi, lnD0 + 4)
    # midpoint stays at its small start value (the fit drives it to its bound anyway), and
    # the width stays at its start value: with midpoint -> 0, 1 - (1 - x/w)^p ~ 1 - exp(-p x/w)
    # makes width and power nearly degenerate (a flat valley the optimizer wanders along)
    free = np.array([0, 3, 4]) if fit_shape else np.array([0])
    if dissipation is not None:
        free = np.append(free, 5)
    return p0, lo, hi, free, sol0, imp0


def _least_squares(prob: _Problem, p0, lo, hi, free, dmax: float, max_rollouts: int, w_curve: float):
    """Bounded trf least squares over ``p[free]``, Jacobians by forward differences evaluated as
    one batched rollout; (status, message, fitted p). When the budget runs out: the best point
    so far (least_squares evaluates x0 first, so there is one)."""
    cache: dict[bytes, np.ndarray] = {}
    best = {"cost": math.inf}

    def full(q):
        p = p0.copy()
        p[free] = q
        return p

    def evaluate(ps):
        todo = [p for p in ps if p.tobytes() not in cache]
        if todo:
            if prob.rollouts + len(todo) > max_rollouts:
                raise _Budget()
            trajs = prob.run([_unpack(p, dmax) for p in todo])
            for p, row in zip(todo, trajs):
                res = prob.residuals(row, w_curve=w_curve)
                cache[p.tobytes()] = res
                c = float(res @ res)
                if c < best["cost"]:
                    best.update(cost=c, p=p.copy())
        return [cache[p.tobytes()] for p in ps]

    def fun(q):
        return evaluate([full(q)])[0]

    def jac(q):
        f0 = fun(q)
        steps = 1e-4 * np.maximum(1.0, np.abs(q))
        ps = []
        for i in range(len(q)):
            qq = q.copy()
            h = steps[i] if q[i] + steps[i] <= hi[free][i] else -steps[i]
            qq[i] += h
            steps[i] = h
            ps.append(full(qq))
        fs = evaluate(ps)
        return np.stack([(f - f0) / h for f, h in zip(fs, steps)], axis=1)

    try:
        r = optimize.least_squares(fun, p0[free], jac=jac, bounds=(lo[free], hi[free]), method="trf",
                                   x_scale="jac", max_nfev=max_rollouts, xtol=1e-6, ftol=1e-6, gtol=1e-8)
        return int(r.status), r.message, full(r.x)
    except _Budget:
        return 0, f"rollout budget {max_rollouts} exhausted; best point so far returned", best["p"]


def _restitution(dissipation: dict, ach: list[dict], solref) -> dict:
    """The dissipative fit's record: D, the reference and achieved restitutions, the worst error."""
    worst_de = max(abs(a.get("restitution_err", math.inf)) for a in ach)
    return {"target": dissipation["restitution"], "damping_formula": dissipation.get("damping_formula", "exact"),
            "D": -float(solref[1]), "reference": "Hunt-Crossley F = k x^1.5 (1 + alpha xdot)",
            "reference_restitution": [a.get("reference_restitution") for a in ach],
            "rebound_velocity_ratio": [a.get("rebound_velocity_ratio") for a in ach],
            "worst_restitution_err": worst_de, "tol": RESTITUTION_TOL}


def calibrate(scene: DropScene, heights_m: Sequence[float] | None = None, max_rollouts: int = 100,
              fit_shape: bool = True, tol_pct: float | None = None, nthread: int = 1,
              dissipation: dict | None = None) -> MujocoCalibration:
    """Fit solref/solimp to Hertz at the scene's settings (timestep, integrator...).

    heights_m: None -> the scene's own height (single-height mode); a list of one height
    -> single; several -> one parameter set fitted jointly (multi_height).
    ``max_rollouts`` bounds the parameter sets simulated. ``fit_shape=False`` fits S only.
    ``nthread``: rollout threads (default 1, the one-core cost the targets are stated for).
    ``dissipation``: None (elastic Hertz) or {"restitution": e, "damping_formula": f}: the
    target is then the Hunt–Crossley reference and the damping D (solref (-S, -D)) is fitted
    with S and the shape; converged also needs |restitution error| <= RESTITUTION_TOL.
    MuJoCo's damping m (d/dmax) D xdot is linear in xdot, the reference's alpha k x^1.5 xdot
    is not: the achieved rows say how close it gets.
    """
    t_start = time.perf_counter()
    heights = [scene.drop_height_m] if heights_m is None else sorted(float(h) for h in heights_m)
    mode = "single_height" if len(heights) == 1 else "multi_height"
    tol = tol_pct if tol_pct is not None else (TOL_DISSIPATIVE_PCT if dissipation else
                                               TOL_SINGLE_PCT if mode == "single_height" else TOL_MULTI_PCT)
    dissipation = dissipation or None
    prob = _Problem(scene, heights, nthread=nthread, dissipation=dissipation)
    p0, lo, hi, free, sol0, imp0 = _start(scene, heights, prob, dissipation, fit_shape)
    dmax = imp0[1]
    status, rmsg, p_fit = _least_squares(prob, p0, lo, hi, free, dmax, max_rollouts,
                                         W_CURVE_DISSIPATIVE if dissipation else 1.0)
    solref, solimp = _unpack(p_fit, dmax)
    wall = time.perf_counter() - t_start
    ach = _achieved(scene, heights, solref, solimp, dissipation)
    keys = ("peak_accel_err_pct", "pulse_width_err_pct", "max_compression_err_pct")
    within = all(abs(a[k]) <= tol for a in ach for k in keys)
    st = scene.settings
    msg = (f"least_squares status {status} ({rmsg}); worst |err| "
           f"{max(abs(a[k]) for a in ach for k in keys):.3f} % vs tolerance {tol} %")
    restitution = None
    if dissipation is not None:
        restitution = _restitution(dissipation, ach, solref)
        within = within and restitution["worst_restitution_err"] <= RESTITUTION_TOL
        msg += f"; worst |restitution err| {restitution['worst_restitution_err']:.4f} vs tolerance {RESTITUTION_TOL}"
    return MujocoCalibration(
        subject=scene.head.name, solref=tuple(solref), solimp=tuple(solimp), mass_kg=scene.mass_kg,
        radius_m=scene.head.radius_m, stiffness_N_per_m1p5=scene.stiffness_N_per_m1p5,
        timestep_s=st.timestep_s, integrator=st.integrator, solver=st.solver, cone=st.cone,
        condim=st.condim, heights_m=heights, mode=mode, rollouts=prob.rollouts,
        simulations=prob.rollouts * len(heights), wall_s=wall, converged=bool(status > 0 and within),
        achieved=ach, tol_pct=tol, optimizer_status=status, message=msg,
        start_solref=tuple(sol0), start_solimp=tuple(imp0), surface=scene.surface.name,
        restitution=restitution)


def tuned(scenes, timestep_s: float, restitution: float | None = None, damping_formula: str = "exact"):
    """Calibrate to the Hertz law shared by ``scenes`` (every height jointly; one height:
    single-height mode) at ``timestep_s``: ``(MujocoEngine, params)``. With ``restitution``
    the target is the Hunt–Crossley reference and D is fitted too (:func:`calibrate`)."""
    base = scenes[0].with_settings(timestep_s=timestep_s)
    hs = scene_heights(scenes)
    diss = None if restitution is None else {"restitution": float(restitution), "damping_formula": damping_formula}
    cal = calibrate(base, heights_m=hs if len(hs) > 1 else None, dissipation=diss)
    params = {"engine": "mujoco", "subject": base.head.name, "surface": base.surface.name, "mode": cal.mode,
              "timestep_s": timestep_s, "mass_kg": cal.mass_kg, "contact_stiffness_N_per_m1.5": cal.stiffness_N_per_m1p5,
              "solref": [round(float(v), 6) for v in cal.solref], "solimp": [float(f"{v:.6g}") for v in cal.solimp],
              "converged": cal.converged, "rollouts": cal.rollouts, "fit_wall_s": round(cal.wall_s, 3),
              "worst_err_pct": round(cal.worst_err_pct(), 3), "tol_pct": cal.tol_pct,
              "mujoco_version": cal.mujoco_version}
    if cal.restitution is not None:
        params["restitution"] = {k: cal.restitution[k] for k in ("target", "damping_formula", "D",
                                                                 "rebound_velocity_ratio", "worst_restitution_err")}
    return MujocoEngine(solref=cal.solref, solimp=cal.solimp), params
