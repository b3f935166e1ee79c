"""Benchmark of the MuJoCo calibration against the issue's targets.

Targets (dt = 1e-4 s, Hertz with gravity during contact as reference):
* single height: peak acceleration, pulse width, max compression within 1 %, RMS of
  a(t) - a_hertz(t) <= 1 % of the Hertz peak;
* one parameter set over 0.15-2.0 m: within 2 % at every height;
* calibration <= ~100 rollouts (deterministic, graded here); its wall time (the issue's < 2 s on
  one core) depends on the machine's load, so it is reported as this machine's timing, never
  graded (``compare/bench.py`` times the calibrations).

Single-height calibrations are run at each of the subject's registry heights (Aprica:
0.376 m on steel; infants: 0.15, 0.30, 2.0 m on aluminium); the multi-height set over
0.15, 0.3, 0.6, 1.0, 2.0 m on the same surface. ``python -m hertz_head_drop.engines.mujoco.targets``
prints the table and a pass/fail summary.
"""
from __future__ import annotations

import numpy as np
import pandas as pd

from hertz_head_drop.engines.base import TargetsReport
from hertz_head_drop.engines.mujoco.fit import DEFAULT_HEIGHTS_M, calibrate
from hertz_head_drop.engines.mujoco.timestep_search import max_timestep_within
from hertz_head_drop.scenes import registry
from hertz_head_drop.scenes.defaults import DEFAULT_TIMESTEP_S
from hertz_head_drop.scenes.scene import EngineSettings

ROLLOUT_BUDGET = 100   # parameter sets per calibration
METRICS = (("peak_accel_g", "peak_accel_err_pct"), ("pulse_width_ms", "pulse_width_err_pct"),
           ("max_compression_mm", "max_compression_err_pct"))


def _subject_setup(subject: str):
    if registry.canonical_subject(subject) == "aprica":
        return "steel", [registry.APRICA_HEIGHT_M]
    return "aluminium", list(registry.INFANT_HEIGHTS_M)


def _rows(subject, cal, tol):
    out = []
    common = {"subject": subject, "mode": cal.mode, "rollouts": cal.rollouts, "wall_s": cal.wall_s,
              "solref": tuple(round(v, 6) for v in cal.solref), "solimp": tuple(round(v, 6) for v in cal.solimp),
              "converged": cal.converged}
    for a in cal.achieved:
        for metric, key in METRICS:
            out.append({**common, "height_m": a["height_m"], "metric": metric,
                        "mujoco_value": a["mujoco"][metric], "hertz_value": a["hertz"][metric],
                        "err_pct": a[key], "target_pct": tol, "pass": abs(a[key]) <= tol})
        if cal.mode == "single_height":
            out.append({**common, "height_m": a["height_m"], "metric": "curve_rms_pct_of_peak",
                        "mujoco_value": a["curve_rms_pct"], "hertz_value": 0.0, "err_pct": a["curve_rms_pct"],
                        "target_pct": 1.0, "pass": a["curve_rms_pct"] <= 1.0})
    h = cal.heights_m[0] if cal.mode == "single_height" else float("nan")
    out.append({**common, "height_m": h, "metric": "calibration_rollouts", "mujoco_value": cal.rollouts,
                "hertz_value": float("nan"), "err_pct": float("nan"), "target_pct": ROLLOUT_BUDGET, "pass": cal.rollouts <= ROLLOUT_BUDGET})
    return out   # the calibration's wall time is in each row's wall_s (a timing, not graded)


def benchmark_rows(subjects=("aprica", "neonate", "P12M", "P14M", "P15F"), timestep_s=DEFAULT_TIMESTEP_S) -> pd.DataFrame:
    """Tidy rows (subject, mode, height_m, metric, mujoco_value, hertz_value, err_pct,
    rollouts, wall_s, solref, solimp, target_pct, pass, converged)."""
    rows = []
    st = EngineSettings(timestep_s=timestep_s)
    for subj in subjects:
        surface, heights = _subject_setup(subj)
        for h in heights:
            cal = calibrate(registry.drop(subj, surface, h, settings=st))
            rows += _rows(subj, cal, 1.0)
        cal = calibrate(registry.drop(subj, surface, DEFAULT_HEIGHTS_M[0], settings=st), list(DEFAULT_HEIGHTS_M))
        rows += _rows(subj, cal, 2.0)
    cols = ["subject", "mode", "height_m", "metric", "mujoco_value", "hertz_value", "err_pct", "rollouts",
            "wall_s", "solref", "solimp", "target_pct", "pass", "converged"]
    return pd.DataFrame(rows, columns=cols)


def report() -> TargetsReport:
    """The run_all report's MuJoCo targets section: the summary per mode and metric, and the
    largest timestep at which a set calibrated at 1e-4 s stays within 1 %."""
    df = benchmark_rows()
    g = df.assign(abs_err=df.err_pct.abs()).groupby(["mode", "metric"]).agg(
        worst_abs_err_pct=("abs_err", "max"), target_pct=("target_pct", "first"), all_pass=("pass", "all"),
        max_rollouts=("rollouts", "max"), max_wall_s=("wall_s", "max")).reset_index()
    ts = []
    for subj, surf, h in (("aprica", "steel", 0.376), ("neonate", "aluminium", 0.30), ("P14M", "aluminium", 0.30)):
        cal = calibrate(registry.drop(subj, surf, h, settings=EngineSettings(timestep_s=DEFAULT_TIMESTEP_S)))
        r = max_timestep_within(cal, tol_pct=1.0)
        ts.append({"subject": subj, "height_m": h, "calibrated_at_s": DEFAULT_TIMESTEP_S,
                   "max_timestep_peak_within_1pct_s": r["max_timestep_s"],
                   "max_timestep_all_metrics_within_1pct_s": r["max_timestep_all_metrics_s"],
                   "limited_by_grid_2e-3": r["limited_by_grid"]})
    cost_metrics = ["calibration_rollouts"]
    acc = g[~g.metric.isin(cost_metrics)]
    acc = pd.DataFrame({"mode": acc["mode"], "metric": acc.metric, "worst_abs_err_pct": acc.worst_abs_err_pct.round(3),
                        "tolerance_pct": acc.target_pct,
                        "within": [("yes" if ok else f"NO: {w:.3g} % > {t:g} %")
                                   for ok, w, t in zip(acc.all_pass, acc.worst_abs_err_pct, acc.target_pct)]})
    cost = df[df.metric == "calibration_rollouts"].groupby("mode").agg(
        max_rollouts=("rollouts", "max"), max_wall_s=("wall_s", "max")).reset_index()
    cost["rollout_budget"] = ROLLOUT_BUDGET
    cost["within_rollout_budget"] = [("yes" if r <= ROLLOUT_BUDGET else f"NO: {int(r)} rollouts > {ROLLOUT_BUDGET}")
                                     for r in cost.max_rollouts]
    cost["max_wall_s"] = cost.max_wall_s.round(3)
    cost = cost[["mode", "max_rollouts", "rollout_budget", "within_rollout_budget", "max_wall_s"]]
    blocks = ["### MuJoCo (calibration targets, dt = 1e-4 s; `targets_mujoco.csv` has every row)",
              "These calibrations are this table's own: single height, each subject calibrated at each of its heights "
              "alone (tolerance 1 %); multi height, one set over 0.15, 0.3, 0.6, 1.0 and 2.0 m (tolerance 2 %). "
              "They differ from the per-case calibrations above (one per Hertz law, over that case's own heights), "
              "so the worst errors differ too. Rollouts are parameter sets simulated per calibration.",
              acc, "Cost per calibration: rollouts against their budget (a budget, not a tolerance); "
              "`max_wall_s` is this machine's wall time for the slowest calibration in this run, which depends on "
              "the machine and its load: a timing, not a result (`compare/bench.py` times calibrations).", cost,
              "Largest timestep (24 log-spaced values 1e-5..2e-3 s, parameters not refitted) at which the "
              "set calibrated at 1e-4 s stays within 1 % of Hertz (peak acceleration; all three metrics):",
              pd.DataFrame(ts),
              "Caution: past ~20 steps per pulse (the engine's own guard, which refuses such timesteps) "
              "the errors are not monotonic in dt and a sampled peak can land within 1 % by chance; "
              "treat timesteps above pulse/20 as unsupported even where this table passes them."]
    return TargetsReport(csv={"targets_mujoco.csv": df.astype({"solref": str, "solimp": str})}, blocks=blocks)


def default_contact() -> tuple[tuple[float, ...], tuple[float, ...]]:
    """MuJoCo's own default geom contact, (solref, solimp), read from a fresh ``MjSpec`` (MuJoCo
    documents solref (0.02, 1) and solimp (0.9, 0.95, 0.001, 0.5, 2))."""
    import mujoco
    d = mujoco.MjSpec().default
    d = d() if callable(d) else d
    return tuple(float(v) for v in d.geom.solref), tuple(float(v) for v in d.geom.solimp)


DEFAULT_CONTACT_DURATION_S = 0.15   # seven times its time constant 0.02 s: the impact and its settling


def default_contact_states(scene, duration_s: float = DEFAULT_CONTACT_DURATION_S) -> dict:
    """The drop scene with MuJoCo's default contact, stepped for ``duration_s`` (from the start,
    1 mm above the plane, touching down at v0): per-step arrays ``t_s`` (from touchdown), ``x_m``
    (penetration), ``v_mps`` (compression rate) and ``force_N`` (the touch sensor: normal contact
    force), plus ``solref``/``solimp``. States only; the caller analyses them (the default contact
    is critically damped, dampratio 1, and may never let the head go: no rebound)."""
    import mujoco
    from hertz_head_drop.engines.mujoco.drop import MujocoEngine
    solref, solimp = default_contact()
    eng = MujocoEngine(solref=solref, solimp=solimp)
    model = eng.build(scene, solref, solimp)
    data = mujoco.MjData(model)
    mujoco.mj_setState(model, data, eng.initial_state(model, scene, data), mujoco.mjtState.mjSTATE_FULLPHYSICS)
    n = int(round(duration_s / model.opt.timestep))
    R = scene.head.radius_m
    x, v, f = np.empty(n + 1), np.empty(n + 1), np.empty(n + 1)
    for i in range(n + 1):
        mujoco.mj_forward(model, data)     # the sensor at this state, as the engine pairs them
        x[i], v[i], f[i] = R - data.qpos[2], -data.qvel[2], data.sensordata[0]
        mujoco.mj_step(model, data)
    t = np.arange(n + 1) * model.opt.timestep
    i1 = int(np.argmax(x > 0))
    t_c = t[i1 - 1] + (t[i1] - t[i1 - 1]) * (0 - x[i1 - 1]) / (x[i1] - x[i1 - 1])
    return {"t_s": t - t_c, "x_m": x, "v_mps": v, "force_N": f, "solref": solref, "solimp": solimp}


if __name__ == "__main__":  # pragma: no cover
    pd.set_option("display.width", 200, "display.max_rows", 500)
    df = benchmark_rows()
    print(df.drop(columns=["solref", "solimp"]).to_string(index=False, float_format=lambda v: f"{v:.4g}"))
    print("\nworst |err| by mode and metric:")
    print(df.assign(abs_err=df.err_pct.abs()).groupby(["mode", "metric"]).abs_err.max())
    print("\nfailures:")
    print(df[~df["pass"]].drop(columns=["solref", "solimp"]).to_string(index=False))
