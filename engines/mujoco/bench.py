"""MuJoCo benchmarks: one drop through the suite vs a bare ``mj_step`` loop, and the cost
of one calibration (compare/bench.py runs them through the backend)."""
from __future__ import annotations

import time

import mujoco
import numpy as np

from hertz_head_drop.engines.metrics import worst_err_pct
from hertz_head_drop.engines.mujoco.drop import MujocoEngine, build_spec, default_params
from hertz_head_drop.engines.mujoco.fit import calibrate


def drop_pair(scene):
    """(suite drop, bare loop, steps, close): the same scene and parameters both ways."""
    solref, solimp = default_params(scene)
    eng = MujocoEngine(solref=solref, solimp=solimp)
    n = eng.n_steps(scene, eng.check_resolution(scene))
    v_start = eng.start_velocity(scene)

    def bare():
        m = build_spec(scene, solref, solimp).compile()
        d = mujoco.MjData(m)
        d.qvel[2] = -v_start
        z, f = np.empty(n), np.empty(n)
        for i in range(n):
            mujoco.mj_step(m, d)
            z[i], f[i] = d.qpos[2], d.sensordata[0]
        return z, f
    return (lambda: eng.simulate(scene)), bare, n, None


def calibration_cost(scene, heights_m) -> dict:
    t0 = time.perf_counter()
    cal = calibrate(scene, heights_m=heights_m)
    return {"mode": cal.mode, "evaluations": int(cal.rollouts), "unit": "rollouts",
            "wall_s": round(time.perf_counter() - t0, 3), "worst_err_pct": round(worst_err_pct(cal.achieved), 3)}


def head_contact_cost(scenario: str = "drop:lead:0.3", repeats: int = 5) -> dict:
    """Wall time per step of ``HeadContact.step`` (applied law) against a bare ``mj_step`` on MIMo,
    over the same fall from the same state (interleaved repeats, medians)."""
    from hertz_head_drop.engines import example_model
    from hertz_head_drop.engines.mujoco import fall as fl
    from hertz_head_drop.engines.mujoco.head_contact import HeadContact
    path = example_model("mimo")
    bare_m, _ = fl.load(path, "head", 1e-4)
    hc_m, _ = fl.load(path, "head", 1e-4)
    f0 = fl.prepare(bare_m, "head", scenario)
    hc = HeadContact(hc_m, "head", "11mo", quiet=True)
    n = int(0.03 / 1e-4)      # 30 ms: the approach and the whole head pulse

    def run(model, step):
        d = mujoco.MjData(model)
        d.qpos[:], d.qvel[:] = f0.qpos, f0.qvel
        t0 = time.perf_counter()
        for _ in range(n):
            step(d)
        return time.perf_counter() - t0
    tb, th = [], []
    for _ in range(repeats):
        tb.append(run(bare_m, lambda d: mujoco.mj_step(bare_m, d)))
        th.append(run(hc_m, hc.step))
    b, h = float(np.median(tb)) / n, float(np.median(th)) / n
    return {"model": "MIMo (nv 53)", "scenario": scenario, "steps": n, "bare_mj_step_us": round(b * 1e6, 2),
            "head_contact_step_us": round(h * 1e6, 2), "ratio": round(h / b, 3)}
