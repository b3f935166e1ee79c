"""The engines' headline claims at their stated tolerances, measured by test code: the test
builds its own model from the parameters (or loads the exported file), steps the simulator
itself, measures peak acceleration, pulse width and compression itself, and compares them
with an independent Hertz solution (scipy ODE with gravity during contact).

Claims (engines/mujoco/targets.py, engines/pybullet/drop.py):
* MuJoCo, one height: peak, pulse width and compression within 1 % of Hertz at that height;
* MuJoCo, one set over 0.15-2 m: within 2 % at every height, tuned or not;
* PyBullet scheduled ``hertz``: within ~0.05 % of the Hertz peaks at dt 1e-4;
* every exported file reproduces those numbers when pasted into a fresh model.
"""
from __future__ import annotations

import json
import math
import re

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tests.helpers import pybullet_sphere_steps, require

mujoco = require("mujoco")
p = require("pybullet")

from hertz_head_drop.engines.mujoco.export import export as mj_export  # noqa: E402
from hertz_head_drop.engines.mujoco.fit import calibrate  # noqa: E402
from hertz_head_drop.engines.pybullet import fit as pf  # noqa: E402
from hertz_head_drop.engines.pybullet import scheduled as ps  # noqa: E402
from hertz_head_drop.engines.pybullet.drop import PybulletEngine  # noqa: E402
from hertz_head_drop.engines.pybullet.export import export as pb_export  # noqa: E402
from hertz_head_drop.scenes import registry  # noqa: E402
from hertz_head_drop.scenes.scene import EngineSettings  # noqa: E402

G = 9.81
DT = 1e-4
GAP = 1e-3                  # start 1 mm above the plane (m), touching down at v0
SINGLE_TOL_PCT = 1.0        # the single-height claim
MULTI_TOL_PCT = 2.0         # the 0.15-2 m claim
TUNED = (0.15, 0.3, 0.6, 1.0, 2.0)      # DEFAULT_HEIGHTS_M of the multi-height fit
UNTUNED = (0.2, 0.45, 0.8, 1.5)
ERR_KEY = {"peak_accel_g": "peak_accel_err_pct", "pulse_width_ms": "pulse_width_err_pct",
           "max_compression_mm": "max_compression_err_pct"}


def hertz_ode(m, k, v0, g=G):
    """(peak accel g, pulse ms, max compression mm) of m x'' = m g - k x^1.5 (x(0)=0, x'(0)=v0)."""
    def end(t, y):
        return y[0]
    end.terminal, end.direction = True, -1

    def vzero(t, y):
        return y[1]
    sol = solve_ivp(lambda t, y: [y[1], g - k / m * max(y[0], 0.0) ** 1.5], (0, 1.0), [0.0, v0],
                    method="DOP853", rtol=1e-12, atol=[1e-15, 1e-12], events=[end, vzero])
    tau = float(sol.t_events[0][-1])
    d = float(sol.y_events[1][0][0])
    return {"peak_accel_g": k * d ** 1.5 / m / G, "pulse_width_ms": tau * 1e3, "max_compression_mm": d * 1e3}


def _measure(t, x, F, m):
    """Metrics of a sampled drop: peak F/m, contact from the interpolated x = 0 crossings."""
    i = np.flatnonzero(x > 0)
    i0, i1 = i[0], i[-1]
    t_in = t[i0 - 1] + (t[i0] - t[i0 - 1]) * (-x[i0 - 1]) / (x[i0] - x[i0 - 1])
    t_out = t[i1] + (t[i1 + 1] - t[i1]) * x[i1] / (x[i1] - x[i1 + 1])
    assert np.all(x[i0:i1 + 1] > 0), "the head left the plane and came back during one contact"
    return {"peak_accel_g": float(F.max()) / m / G, "pulse_width_ms": (t_out - t_in) * 1e3,
            "max_compression_mm": float(x.max()) * 1e3}


def _errors(got, want):
    return {k: 100 * (got[k] / want[k] - 1) for k in want}


# ------------------------------------------------------------------------------ MuJoCo
def mjcf_model(m, R, solref, solimp, dt, integrator="implicitfast", extra_default="", geom_attrs=None):
    """A fresh drop model written by the test: a plane and a free sphere."""
    attrs = geom_attrs or (f'solref="{solref[0]!r} {solref[1]!r}" solimp="{" ".join(map(repr, solimp))}" '
                           'condim="1" priority="1"')
    I = 0.4 * m * R * R
    return f"""<mujoco><option timestep="{dt!r}" integrator="{integrator}" gravity="0 0 -{G}"/>
  <default>{extra_default}</default>
  <worldbody><geom name="floor" type="plane" size="1 1 0.1" condim="1"/>
    <body name="head" pos="0 0 {R + GAP!r}"><freejoint/>
      <inertial pos="0 0 0" mass="{m!r}" diaginertia="{I!r} {I!r} {I!r}"/>
      <geom name="head" type="sphere" size="{R!r}" {attrs}/></body></worldbody></mujoco>"""


def mj_drop(xml, R, m, h, qvel=None):
    """Step a model with mj_step from 1 mm above the plane; contact force from mj_contactForce."""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    data.qvel[2] = -math.sqrt(2 * G * h - 2 * G * GAP) if qvel is None else qvel
    n = int(0.06 / model.opt.timestep) + int(GAP / 0.5 / model.opt.timestep)
    t, x, F = np.empty(n), np.empty(n), np.zeros(n)
    f6 = np.zeros(6)
    for s in range(n):
        mujoco.mj_step(model, data)
        t[s], x[s] = data.time, R - data.qpos[2]
        for c in range(data.ncon):
            mujoco.mj_contactForce(model, data, c, f6)
            F[s] += f6[0]
        if x[s] < -GAP and s > 10 and F[:s].max() > 0:
            break
    return _measure(t[:s + 1], x[:s + 1], F[:s + 1], m)


def _scene(subject, h):
    return registry.drop(subject, "aluminium", h, settings=EngineSettings(timestep_s=DT))


@pytest.mark.parametrize("subject", ["neonate", "9mo", "aprica"])
def test_mujoco_single_height_within_1pct_at_each_tuned_height(subject):
    for h in (0.15, 0.3, 2.0):
        s = _scene(subject, h)
        cal = calibrate(s)
        got = mj_drop(mjcf_model(s.mass_kg, s.head.radius_m, cal.solref, cal.solimp, DT), s.head.radius_m,
                      s.mass_kg, h)
        err = _errors(got, hertz_ode(s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps))
        assert max(map(abs, err.values())) <= SINGLE_TOL_PCT, (subject, h, err)
        # measured 0.053-0.068 % (peak) at dt 1e-4; 0.2 % flags a fit that stopped early near its start map
        assert max(map(abs, err.values())) <= 0.2, (subject, h, err)
        assert cal.tol_pct == SINGLE_TOL_PCT and cal.converged


@pytest.fixture(scope="module")
def multi():
    return {subj: calibrate(_scene(subj, 0.3), TUNED) for subj in ("neonate", "9mo")}


@pytest.mark.parametrize("subject", ["neonate", "9mo"])
def test_mujoco_one_set_within_2pct_over_0p15_to_2m_tuned_and_untuned(multi, subject):
    cal = multi[subject]
    s = _scene(subject, 0.3)
    xml = mjcf_model(s.mass_kg, s.head.radius_m, cal.solref, cal.solimp, DT)
    worst = {}
    for h in TUNED + UNTUNED:
        err = _errors(mj_drop(xml, s.head.radius_m, s.mass_kg, h),
                      hertz_ode(s.mass_kg, s.stiffness_N_per_m1p5, math.sqrt(2 * G * h)))
        worst[h] = max(map(abs, err.values()))
    # measured worst 1.34 % (9mo, 0.15 m), untuned heights 0.82 %
    assert max(worst.values()) <= MULTI_TOL_PCT, worst
    # the calibration grades itself at the claimed 2 %, and its verdict matches what the test measured
    assert cal.tol_pct == MULTI_TOL_PCT and cal.mode == "multi_height"
    assert cal.converged == (cal.worst_err_pct() <= MULTI_TOL_PCT) and cal.converged
    assert cal.worst_err_pct() == pytest.approx(max(worst[h] for h in TUNED), abs=0.05)


@pytest.fixture(scope="module")
def mj_files(tmp_path_factory):
    out = tmp_path_factory.mktemp("mj_export")
    rec = mj_export("9mo", DT, [0.15, 0.3, 2.0], out)
    return out, rec


def test_exported_mujoco_files_reproduce_hertz_in_a_fresh_model(mj_files):
    """The default class pasted into a model the test writes; the stand-alone drop scene stepped from
    its own keyframes; the JSON's numbers typed into a third model. All three within 2 % of Hertz at
    every exported height (a multi-height export), and all three agree to 1e-9 with each other."""
    out, rec = mj_files
    doc = json.loads((out / "mujoco_P14M.json").read_text())
    m, R, k = doc["mass_kg"], doc["radius_m"], doc["contact_stiffness_N_per_m1.5"]
    default = (out / "mujoco_P14M_default.xml").read_text()
    cls = re.search(r"<default class=.*?</default>", default, re.S).group(0)
    name = re.search(r'class="([^"]+)"', cls).group(1)
    pasted = mjcf_model(m, R, None, None, doc["timestep_s"], doc["parameters"]["integrator"], extra_default=cls,
                        geom_attrs=f'class="{name}"')
    from_json = mjcf_model(m, R, doc["solref"], doc["solimp"], doc["timestep_s"], doc["parameters"]["integrator"])
    scene_model = mujoco.MjModel.from_xml_path(str(out / "mujoco_P14M_drop.xml"))
    for h in doc["heights_m"]:
        want = hertz_ode(m, k, math.sqrt(2 * G * h))
        a = mj_drop(pasted, R, m, h)
        b = mj_drop(from_json, R, m, h)
        key = scene_model.key(f"h{h:g}m")
        c = mj_drop((out / "mujoco_P14M_drop.xml").read_text(), R, m, h, qvel=float(key.qvel[2]))
        for got in (a, b, c):
            err = _errors(got, want)
            assert max(map(abs, err.values())) <= MULTI_TOL_PCT, (h, err)
            for q in got:
                assert got[q] == pytest.approx(a[q], rel=1e-9), (h, q)
        # the JSON's recorded errors are what the file really gives (to the sampling: 0.05 pp)
        ach = next(r for r in doc["achieved"] if r["height_m"] == h)
        for q, e in _errors(a, want).items():
            assert e == pytest.approx(ach[ERR_KEY[q]], abs=0.05), (h, q)


def test_exported_single_height_class_within_1pct(tmp_path):
    rec = mj_export("neonate", DT, [0.3], tmp_path)
    cls = re.search(r"<default class=.*?</default>", (tmp_path / "mujoco_neonate_default.xml").read_text(), re.S).group(0)
    name = re.search(r'class="([^"]+)"', cls).group(1)
    m, R = rec["mass_kg"], rec["radius_m"]
    got = mj_drop(mjcf_model(m, R, None, None, DT, extra_default=cls, geom_attrs=f'class="{name}"'), R, m, 0.3)
    err = _errors(got, hertz_ode(m, rec["contact_stiffness_N_per_m1.5"], math.sqrt(2 * G * 0.3)))
    assert max(map(abs, err.values())) <= SINGLE_TOL_PCT, err


# ------------------------------------------------------------------------------ PyBullet
def pb_drop(m, R, h, dt, K=None, C=0.0, urdf=None, schedule=None, k=None):
    """A PyBullet drop stepped by the test (tests.helpers.pybullet_sphere_steps): rigid plane, sphere
    at touchdown moving down at v0; the acceleration is -dv/dt of the base velocity per step, gravity removed."""
    v0 = math.sqrt(2 * G * h)
    t, x, a = pybullet_sphere_steps(m, R, v0, dt, K, C, urdf, schedule, k, g=G)
    t, x = np.concatenate([[-dt], t]), np.concatenate([[-v0 * dt], x])
    return _measure(t, x, np.concatenate([[0.0], m * a]), m)


def _textbook_schedule(x, u, dt, m, k, g=G):
    """K that makes the backward-Euler spring force K x_{n+1} equal k x_n^1.5: predict x_{n+1}
    with the full second-order step x + u dt + dt^2 (g - k x^1.5 / m) (written here, from the
    backward-Euler update, not taken from the engine)."""
    xp = x + u * dt + dt * dt * (g - k * max(x, 0.0) ** 1.5 / m)
    if x <= 1e-7 or xp <= 1e-7:
        return k * math.sqrt(max(x, xp, 1e-7))
    return k * math.sqrt(x) * x / xp


@pytest.mark.parametrize("subject", ["neonate", "aprica", "P15F"])
def test_pybullet_scheduled_within_0p1pct(subject):
    """Claim: ~0.05 % at dt 1e-4 (measured 0.02-0.05 %). Tolerance 0.1 %: above the measured worst,
    below the 0.15 % that a predictor without its dt^2 term gives. The engine's own scheduled run
    and the test's loop with the textbook schedule must both meet it."""
    cal = ps.scheduled(subject, (0.15, 0.30, 2.0), DT, "hertz")
    assert cal.converged
    for h in (0.15, 0.3, 2.0):
        s = _scene(subject, h)
        want = hertz_ode(s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps)
        with PybulletEngine(schedule="hertz") as eng:
            tr = eng.simulate(s)
        engine_run = _measure(np.concatenate([[-DT], tr.t_s]), np.concatenate([[-s.v0_mps * DT], tr.x_m]),
                              np.concatenate([[0.0], tr.force_N]), s.mass_kg)
        ours = pb_drop(s.mass_kg, s.head.radius_m, h, DT, schedule=_textbook_schedule, k=s.stiffness_N_per_m1p5)
        for got in (engine_run, ours):
            err = _errors(got, want)
            assert abs(err["peak_accel_g"]) <= 0.1 and abs(err["max_compression_mm"]) <= 0.1, (subject, h, err)
            # pulse width: the crossings are interpolated on a 1e-4 s grid (~0.3 % of a 15 ms pulse)
            assert abs(err["pulse_width_ms"]) <= 0.5, (subject, h, err)


def test_exported_urdf_resimulated_by_the_test(tmp_path):
    """The URDF's <contact> block, loaded by the test's own PyBullet loop, gives the errors the JSON
    records (one linear K over 0.15 and 0.3 m: -16 % / -12 % peak), at every exported height."""
    meta = pb_export("neonate", DT, [0.15, 0.3], tmp_path)
    urdf = tmp_path / "neonate_pybullet_head.urdf"
    doc = json.loads((tmp_path / "neonate_pybullet.json").read_text())
    for ach in doc["achieved"]:
        h = ach["height_m"]
        got = pb_drop(doc["mass_kg"], doc["radius_m"], h, doc["timestep_s"], urdf=urdf)
        err = _errors(got, hertz_ode(doc["mass_kg"], doc["contact_stiffness_N_per_m1.5"], math.sqrt(2 * G * h)))
        assert err["peak_accel_g"] == pytest.approx(ach["peak_accel_err_pct"], abs=0.05)
        assert err["max_compression_mm"] == pytest.approx(ach["max_compression_err_pct"], abs=0.05)
        assert err["pulse_width_ms"] == pytest.approx(ach["pulse_width_err_pct"], abs=0.5)
    # and the K written in the URDF is the JSON's
    K = float(re.search(r'<stiffness value="([^"]+)"', urdf.read_text()).group(1))
    assert K == doc["engine_parameters"]["contactStiffness"] == meta["engine_parameters"]["contactStiffness"]
