"""Benchmark of PyBullet against the exact Hertz law (issue 4 targets), as tidy rows.

``benchmark_rows(subjects, timestep_s)`` returns one row per (subject, mode/criterion,
height, metric) with the PyBullet value, the Hertz value (``HertzEngine(contact_gravity=
True)``), the error in %, the simulations and wall time of the calibration that produced
the parameters, and the parameters (contactStiffness, contactDamping). Modes:

* ``linear:<criterion>``  K fitted at the calibrated height 0.30 m by each criterion
  (peak_accel, pulse_width, max_compression, curve_lsq), evaluated at 0.15, 0.30, 2.0 m
  (the peak/pulse trade-off per criterion, and the drift with height);
* ``scheduled:hertz`` and ``scheduled:hertz_sqrt``  per-step stiffness schedules, at
  0.15, 0.30, 0.60, 1.0, 2.0 m;
* ``linear:curve_lsq@dt1e-5``  the LSQ fit at dt 1e-5 (the linear law's own floor).

Metrics: peak_accel_g, pulse_width_ms, max_compression_mm (err_pct = relative error) and
curve_rms_pct (pybullet_value = RMS % of the Hertz peak, hertz_value 0, err_pct = RMS).
Targets: linear LSQ within 8 % RMS at the calibrated height; scheduled within 2.5 % at
every height 0.15-2.0 m at dt 1e-4; 1-D calibrations <= 25 simulations
(:func:`targets` summarises them). Run ``python -m hertz_head_drop.engines.pybullet.targets``.
"""
from __future__ import annotations

import sys
import time
from typing import Sequence

import numpy as np
import pandas as pd

from hertz_head_drop.engines.base import TargetsReport, scene_heights
from hertz_head_drop.engines.pybullet import fit as pf
from hertz_head_drop.engines.pybullet.scheduled import scheduled
from hertz_head_drop.scenes.defaults import DEFAULT_TIMESTEP_S

CAL_HEIGHT_M = 0.30
EVAL_HEIGHTS_M = (0.15, 0.30, 2.0)
SCHEDULE_HEIGHTS_M = (0.15, 0.30, 0.60, 1.0, 2.0)
_METRICS = (("peak_accel_g", "peak_accel_err_pct"), ("pulse_width_ms", "pulse_width_err_pct"),
            ("max_compression_mm", "max_compression_err_pct"))


def _rows_from(subject, mode, details, simulations, wall_s, K, C, timestep_s, calibrated_height=None):
    out = []
    for d in details:
        base = {"subject": subject, "mode": mode, "height_m": d["height_m"], "timestep_s": timestep_s,
                "simulations": simulations, "wall_s": wall_s, "contactStiffness": K, "contactDamping": C,
                "calibrated_height": calibrated_height is not None and abs(d["height_m"] - calibrated_height) < 1e-9}
        for metric, ek in _METRICS:
            out.append({**base, "metric": metric, "pybullet_value": d[metric],
                        "hertz_value": d["hertz_" + metric], "err_pct": d[ek]})
        out.append({**base, "metric": "curve_rms_pct", "pybullet_value": d["curve_rms_pct"], "hertz_value": 0.0,
                    "err_pct": d["curve_rms_pct"]})
    return out


def benchmark_rows(subjects: Sequence[str] = ("aprica", "neonate", "P12M", "P14M", "P15F"),
                   timestep_s: float = DEFAULT_TIMESTEP_S) -> pd.DataFrame:
    rows = []
    for subj in subjects:
        for crit in pf.CRITERIA:
            cal = pf.calibrate(subj, [CAL_HEIGHT_M], timestep_s, crit)
            K, C = cal.params["contactStiffness"], cal.params["contactDamping"]
            det = pf.evaluate_params(subj, EVAL_HEIGHTS_M, timestep_s, K, C)
            rows += [dict(r, converged=cal.converged) for r in
                     _rows_from(subj, f"linear:{crit}", det, cal.simulations, cal.wall_s, K, C, timestep_s,
                                CAL_HEIGHT_M)]
        cal = pf.calibrate(subj, [CAL_HEIGHT_M], 1e-5, "curve_lsq")
        rows += [dict(r, converged=cal.converged) for r in
                 _rows_from(subj, "linear:curve_lsq@dt1e-5", cal.extra["details"], cal.simulations, cal.wall_s,
                            cal.contact_stiffness, 0.0, 1e-5, CAL_HEIGHT_M)]
        for sched in ("hertz", "hertz_sqrt"):
            t0 = time.perf_counter()
            cal = scheduled(subj, SCHEDULE_HEIGHTS_M, timestep_s, sched)
            rows += [dict(r, converged=cal.converged) for r in
                     _rows_from(subj, f"scheduled:{sched}", cal.extra["details"], cal.simulations,
                                time.perf_counter() - t0, None, 0.0, timestep_s)]
    return pd.DataFrame(rows)


def targets(df: pd.DataFrame) -> pd.DataFrame:
    """One row per subject: the three issue targets, measured."""
    out = []
    for subj, g in df.groupby("subject", sort=False):
        lsq = g[(g["mode"] == "linear:curve_lsq") & g["calibrated_height"] & (g["metric"] == "curve_rms_pct")]
        sch = g[(g["mode"] == "scheduled:hertz") & (g["metric"] != "curve_rms_pct")]
        sqrt = g[(g["mode"] == "scheduled:hertz_sqrt") & (g["metric"] != "curve_rms_pct")]
        one_d = g[g["mode"].str.startswith("linear:") & ~g["mode"].str.contains("@")]
        out.append({"subject": subj,
                    "lsq_rms_pct": float(lsq["err_pct"].iloc[0]),
                    "lsq_rms_target_8_met": bool(lsq["err_pct"].iloc[0] <= 8.0),
                    "scheduled_max_abs_err_pct": float(sch["err_pct"].abs().max()),
                    "scheduled_target_2p5_met": bool(sch["err_pct"].abs().max() <= 2.5),
                    "sqrt_schedule_max_abs_err_pct": float(sqrt["err_pct"].abs().max()),
                    "max_simulations_1d": int(one_d["simulations"].max()),
                    "simulations_target_25_met": bool(one_d["simulations"].max() <= 25)})
    return pd.DataFrame(out)


def report() -> TargetsReport:
    """The run_all report's PyBullet targets section: the targets per subject and the
    peak/pulse trade-off of each criterion at the calibrated height."""
    df = benchmark_rows()
    cal = df[df["calibrated_height"] & df["mode"].str.startswith("linear:")]
    trade = cal.pivot_table(index=["subject", "mode"], columns="metric", values="err_pct").reset_index()
    t = targets(df)

    def verdict(value, limit, unit):
        return "met" if value <= limit else f"missed: {value:.3g}{unit} > {limit:g}{unit}"
    shown = pd.DataFrame({
        "subject": t.subject,
        "least-squares RMS of a(t) [% of peak]": t.lsq_rms_pct.round(3),
        "target RMS <= 8 %": [verdict(v, 8.0, " %") for v in t.lsq_rms_pct],
        "scheduled k sqrt(x): worst abs error [%]": t.scheduled_max_abs_err_pct.round(3),
        "target <= 2.5 %": [verdict(v, 2.5, " %") for v in t.scheduled_max_abs_err_pct],
        "sqrt-only schedule: worst abs error [%]": t.sqrt_schedule_max_abs_err_pct.round(3),
        "simulations per one-height fit": t.max_simulations_1d,
        "budget <= 25": [verdict(v, 25, "") for v in t.max_simulations_1d]})
    blocks = ["### PyBullet (calibration targets, dt = 1e-4 s; `targets_pybullet.csv` has every row)",
              "Linear contactStiffness fitted at 0.30 m alone by each criterion (this table's own calibrations, not "
              "the per-case ones above); the linear law cannot match Hertz in peak and pulse width at once. "
              "Scheduled mode updates contactStiffness every step.",
              shown, "Trade-off at the calibrated height (% error vs Hertz per criterion):",
              trade.round(3)]
    return TargetsReport(csv={"targets_pybullet.csv": df}, blocks=blocks)


def pasted_urdf(groups, timestep_s: float = DEFAULT_TIMESTEP_S) -> list[dict]:
    """What a user who pastes the exported URDF gets, per calibration group (the scenes of one head
    and surface, over its heights): the one constant contactStiffness the export writes into the
    URDF (``engines.pybullet.export.export``: ``fit.calibrate`` by least squares on a(t) over those
    heights, contactDamping 0, lateral friction 0.5), simulated at every height of the group.
    Returns one record per scene: ``case``, ``group``, ``contactStiffness`` (N/m), ``contactDamping``
    (N s/m), ``heights_m`` and ``trajectory`` (the engine's :class:`Trajectory`)."""
    from hertz_head_drop.engines.pybullet.drop import PybulletEngine
    out = []
    for scenes in groups:
        base = scenes[0]
        hs = scene_heights(scenes)
        cal = pf.calibrate(base, heights_m=hs, timestep_s=timestep_s, criterion="curve_lsq")
        K, C = cal.params["contactStiffness"], cal.params["contactDamping"]
        eng = PybulletEngine(contact_stiffness=K, contact_damping=C)
        try:
            for s in scenes:
                out.append({"case": s.name, "group": f"{base.head.name}/{base.surface.name}", "contactStiffness": K,
                            "contactDamping": C, "heights_m": list(hs), "trajectory": eng.simulate(s)})
        finally:
            eng.close()
    return out


DEFAULT_CONTACT_DURATION_S = 0.01   # a rigid constraint stops the head within a few steps


def default_contact_states(scene, duration_s: float = DEFAULT_CONTACT_DURATION_S) -> dict:
    """The head dropped with PyBullet's default contact (no contactStiffness/contactDamping, the
    default restitution 0, contactSlop and solver: a rigid constraint), from touchdown at v0, at
    the scene's timestep, for ``duration_s``. Per-step arrays ``t_s``, ``x_m`` (penetration),
    ``v_mps`` (compression rate) and ``force_N`` = m (dv/dt + g), the contact force from the
    velocity change of each step, assigned to the state after it (as ``PybulletEngine`` measures).
    States only; the caller analyses them."""
    from hertz_head_drop.engines.pybullet.quiet import import_pybullet
    p = import_pybullet()
    cid = p.connect(p.DIRECT)
    try:
        R, m, dt, g = scene.head.radius_m, scene.mass_kg, float(scene.settings.timestep_s), scene.gravity_mps2
        p.setGravity(0, 0, -g, physicsClientId=cid)
        p.setTimeStep(dt, physicsClientId=cid)
        p.createMultiBody(0, p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid), physicsClientId=cid)
        head = p.createMultiBody(m, p.createCollisionShape(p.GEOM_SPHERE, radius=R, physicsClientId=cid),
                                 basePosition=[0, 0, R], physicsClientId=cid)
        p.resetBaseVelocity(head, [0, 0, -scene.v0_mps], [0, 0, 0], physicsClientId=cid)
        n = int(round(duration_s / dt))
        z, vz = np.empty(n + 1), np.empty(n + 1)
        z[0], vz[0] = R, -scene.v0_mps
        for i in range(n):
            p.stepSimulation(physicsClientId=cid)
            z[i + 1] = p.getBasePositionAndOrientation(head, physicsClientId=cid)[0][2]
            vz[i + 1] = p.getBaseVelocity(head, physicsClientId=cid)[0][2]
    finally:
        p.disconnect(cid)
    f = np.concatenate([[0.0], m * (np.diff(vz) / dt + g)])
    return {"t_s": np.arange(n + 1) * dt, "x_m": R - z, "v_mps": -vz, "force_N": f}


if __name__ == "__main__":  # pragma: no cover
    t0 = time.perf_counter()
    subjects = tuple(sys.argv[1:]) or ("aprica", "neonate", "P12M", "P14M", "P15F")
    df = benchmark_rows(subjects)
    pd.set_option("display.width", 200)
    cal = df[df["calibrated_height"] & df["mode"].str.startswith("linear:")]
    print(cal.pivot_table(index=["subject", "mode"], columns="metric", values="err_pct").round(3).to_string())
    print(targets(df).round(3).to_string())
    print(f"{len(df)} rows in {time.perf_counter() - t0:.1f} s")
