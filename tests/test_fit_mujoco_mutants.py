"""engines/mujoco/fit.py piece by piece (issue 19): each helper of the MuJoCo calibration against
an independent value: hand-built trajectories with closed-form crossings, closed-form start maps
integrated by scipy ``quad``, the test's own MuJoCo loop (tests/test_claims_engines.py) and scipy
Hertz ODE, and the record fields, messages and defaults the exports and reports print, written out
by hand. Every fit here is small (one or two heights, often a one-rollout budget): ~0.1 s each."""
from __future__ import annotations

import json
import math
import time
from types import SimpleNamespace

import numpy as np
import pytest
from scipy.integrate import quad, solve_ivp

from tests.helpers import require
from tests.test_claims_engines import DT, G, GAP, _errors, _scene, hertz_ode, mj_drop, mjcf_model

mujoco = require("mujoco")

from hertz_head_drop.engines.base import EngineError  # noqa: E402
from hertz_head_drop.engines.mujoco import fit, timestep_search  # noqa: E402
from hertz_head_drop.engines.mujoco.drop import MujocoEngine, impedance  # noqa: E402
from hertz_head_drop.scenes import registry  # noqa: E402
from hertz_head_drop.scenes.scene import DropScene, EngineSettings  # noqa: E402

KEYS3 = ("peak_accel_err_pct", "pulse_width_err_pct", "max_compression_err_pct")
ROW_KEYS = {"height_m", *KEYS3, "curve_rms_pct", "rebound_velocity_ratio", "mujoco", "hertz"}
# a contact so soft (S per unit mass 1e-3) that the head goes through the plane: every run fails
TUNNEL = ((-1e-3, 0.0), (0.1, 0.5, 0.01, 0.001, 2.0))


# ------------------------------------------------------------------------------ the test's own tools
def own_contact(xml: str, R: float, h: float) -> tuple[float, float]:
    """(rebound velocity ratio -v_out/v_in, pulse width ms) of the test's own mj_step loop, stopped at
    the first exit (crossings of x = 0 interpolated linearly, velocity interpolated at them)."""
    model = mujoco.MjModel.from_xml_string(xml)
    data = mujoco.MjData(model)
    data.qvel[2] = -math.sqrt(2 * G * h - 2 * G * GAP)
    ts, xs, vs = [0.0], [-GAP], [float(-data.qvel[2])]
    for _ in range(int(0.08 / model.opt.timestep)):
        mujoco.mj_step(model, data)
        ts.append(data.time)
        xs.append(R - data.qpos[2])
        vs.append(-data.qvel[2])
        if xs[-1] < 0 < max(xs):
            break
    t, x, v = map(np.array, (ts, xs, vs))
    i = np.flatnonzero(x > 0)
    t_in = t[i[0] - 1] + (t[i[0]] - t[i[0] - 1]) * -x[i[0] - 1] / (x[i[0]] - x[i[0] - 1])
    t_out = t[i[-1]] + (t[i[-1] + 1] - t[i[-1]]) * x[i[-1]] / (x[i[-1]] - x[i[-1] + 1])
    return -float(np.interp(t_out, t, v)) / float(np.interp(t_in, t, v)), (t_out - t_in) * 1e3


def own_rebound(xml: str, R: float, h: float) -> float:
    return own_contact(xml, R, h)[0]


def own_hertz_series(m, k, v0, g=G):
    """Dense scipy solution of m x'' = m g - k x^1.5 from contact (x = 0, x' = v0) to exit."""
    def end(t, y):
        return y[0]
    end.terminal, end.direction = True, -1
    return solve_ivp(lambda t, y: [y[1], g - k / m * max(y[0], 0.0) ** 1.5], (0, 1.0), [0.0, v0],
                     method="DOP853", rtol=1e-12, atol=[1e-15, 1e-12], events=[end], dense_output=True)


def compression_m(scene, h):
    return hertz_ode(scene.mass_kg, scene.stiffness_N_per_m1p5, math.sqrt(2 * G * h))["max_compression_mm"] / 1e3


def energy_S(k, m, d, solimp):
    """S of the documented equal-energy start map: m S int_0^d (imp/dmax)^2 x dx = (2/5) k d^2.5."""
    kink = solimp[2] * solimp[3]          # impedance switches branch at midpoint * width
    integral = quad(lambda x: (impedance(x, solimp) / solimp[1]) ** 2 * x, 0, d, points=[kink],
                    epsabs=0, epsrel=1e-12, limit=200)[0]
    return 0.4 * k * d ** 2.5 / (m * integral)


def hand_cal(**kw):
    """A MujocoCalibration written by hand (non-default settings everywhere)."""
    base = dict(subject="P15F", solref=(-40000.0, -30.0), solimp=(0.2, 0.5, 0.05, 0.001, 6.0), mass_kg=0.8,
                radius_m=0.07, stiffness_N_per_m1p5=2.0e5, timestep_s=2e-4, integrator="rk4", solver="CG",
                cone="pyramidal", condim=3, heights_m=[0.3], mode="single_height", rollouts=7, simulations=7,
                wall_s=0.5, converged=True, achieved=[], tol_pct=1.0, surface="steel")
    base.update(kw)
    return fit.MujocoCalibration(**base)


def velocity_scene(subject="neonate", v0=2.0, surface="aluminium", **settings):
    """A registry scene given by contact velocity instead of height (the fit must switch it to heights)."""
    s = registry.drop(subject, surface, 0.3, settings=EngineSettings(timestep_s=DT, **settings))
    return s.with_(height_m=None, contact_velocity_mps=v0)


# ------------------------------------------------------------------------------ record methods
def test_record_defaults_mass_scaling_and_json():
    cal = hand_cal()
    assert cal.params() == {"solref": [-40000.0, -30.0], "solimp": [0.2, 0.5, 0.05, 0.001, 6.0], "condim": 3,
                            "cone": "pyramidal", "integrator": "rk4", "solver": "CG", "timestep": 2e-4, "priority": 1}
    assert (cal.optimizer_status, cal.message, cal.start_solref, cal.start_solimp, cal.restitution) == (0, "", (), (), None)
    assert cal.mujoco_version == mujoco.__version__
    # S' = S m/m' and D' = D m/m' (docstring): 0.8 kg -> 0.2 kg multiplies both by 4
    p = cal.params_for_mass(0.2)
    assert p["solref"] == [-160000.0, -120.0] and p["mass_kg"] == 0.2
    assert p["solimp"] == [0.2, 0.5, 0.05, 0.001, 6.0] and p["priority"] == 1
    assert (p["condim"], p["cone"], p["integrator"], p["solver"], p["timestep"]) == (3, "pyramidal", "rk4", "CG", 2e-4)
    txt = cal.to_json()
    assert txt.startswith('{\n  "subject": "P15F",\n  "solref": [\n    -40000.0,')      # default indent 2
    assert json.loads(txt)["surface"] == "steel" and json.loads(txt)["start_solimp"] == []
    assert cal.to_json(indent=None, sort_keys=True).startswith('{"achieved": [], "condim": 3, "cone": "pyramidal"')
    rows = [{"peak_accel_err_pct": 0.2, "pulse_width_err_pct": -0.1, "max_compression_err_pct": 0.3, "curve_rms_pct": 9},
            {"peak_accel_err_pct": -0.7, "pulse_width_err_pct": 0.4, "max_compression_err_pct": 0.1, "curve_rms_pct": 9}]
    assert hand_cal(achieved=rows).worst_err_pct() == 0.7           # |peak|, |pulse|, |compression| only


# ------------------------------------------------------------------------------ _fast_metrics
def _tent(shift_samples=3, peak_at="first"):
    """x(t) = min(2.0 (t - ta), 1.6 (tb - t)): in at ta = 2.5e-5 s, apex 1.95 mm at t = 1e-3 s (a sample),
    out at tb = 1e-3 + 1.95e-3/1.6 = 2.21875e-3 s; v linear from +2.0 at ta to -1.6 at tb (e = 0.8).
    Linear pieces: the interpolated crossings are exact."""
    dt, ta, tb = 1e-4, 2.5e-5, 2.21875e-3
    t = (np.arange(40) - shift_samples) * dt
    x = np.minimum(2.0 * (t - ta), 1.6 * (tb - t))
    v = 2.0 - 3.6 * (t - ta) / (tb - ta)
    inside = np.flatnonzero(x > 0)
    a = np.zeros_like(t)
    a[inside] = 300.0 - 10 * np.arange(len(inside)) if peak_at == "first" else 100.0 + 10 * np.arange(len(inside))
    return SimpleNamespace(t_s=t, x_m=x, v_mps=v, a_mps2=a), inside


@pytest.mark.parametrize("shift", [3, 1])       # 1: the sample before the touchdown is the first one
def test_fast_metrics_closed_form_crossings(shift):
    tr, inside = _tent(shift)
    s = fit._fast_metrics(tr)
    assert set(s) == {"t0", "pulse", "peak", "xmax", "e"}
    # linear pieces: exact up to rounding (1e-15 s)
    assert s["t0"] == pytest.approx(2.5e-5, abs=1e-15)
    assert s["pulse"] == pytest.approx(2.21875e-3 - 2.5e-5, abs=1e-15)
    assert s["xmax"] == pytest.approx(1.95e-3, rel=1e-12) and s["e"] == pytest.approx(0.8, rel=1e-12)
    assert s["peak"] == 300.0                                # a damped contact peaks on its first sample
    tr2, inside2 = _tent(shift, peak_at="last")
    assert fit._fast_metrics(tr2)["peak"] == 100.0 + 10 * (len(inside2) - 1)   # ... an undamped one late


def test_fast_metrics_incomplete_contacts_are_none():
    tr, _ = _tent()
    never = SimpleNamespace(**{**vars(tr), "x_m": -np.abs(tr.x_m) - 1e-3})
    starts_in = SimpleNamespace(**{k: v[4:] for k, v in vars(tr).items()})
    stays_in = SimpleNamespace(**{k: v[:15] for k, v in vars(tr).items()})
    assert fit._fast_metrics(never) is None
    assert fit._fast_metrics(starts_in) is None
    assert fit._fast_metrics(stays_in) is None


# ------------------------------------------------------------------------------ parameter vector
def test_pack_and_unpack_by_hand():
    solref, solimp = (-math.exp(2.0), 0.0), (math.exp(-3.0), 0.5, math.exp(-1.0), 0.01, 6.0)
    np.testing.assert_allclose(fit._pack(solref, solimp), [2.0, -1.0, 0.01, 6.0, -3.0], rtol=0, atol=1e-15)
    (S, D), imp = fit._unpack(np.array([2.0, -1.0, 0.01, 6.0, -3.0]), 0.5)
    assert S == pytest.approx(-math.exp(2.0), rel=1e-15) and D == 0.0               # elastic: D = 0
    assert imp == pytest.approx((math.exp(-3.0), 0.5, math.exp(-1.0), 0.01, 6.0), rel=1e-15)
    (S, D), imp = fit._unpack(np.array([2.0, -1.0, 0.01, 6.0, -3.0, math.log(40.0)]), 0.7)   # p[5] = ln D
    assert D == pytest.approx(-40.0, rel=1e-14) and imp[1] == 0.7


# ------------------------------------------------------------------------------ start maps
def test_start_params_single_and_multi_closed_form():
    s = _scene("neonate", 0.3)
    m, k = s.mass_kg, s.stiffness_N_per_m1p5
    d = compression_m(s, 0.3)
    solref, solimp = fit.start_params(s, [0.3])
    want = (0.452 * 0.5, 0.5, 4.48 * d, 0.001, 6.17)                   # SHAPE_SINGLE, dmax 0.5
    assert solimp == pytest.approx(want, rel=1e-9)                         # hertz_ode vs closed-form d: 1e-12
    assert solref[0] == pytest.approx(-energy_S(k, m, d, want), rel=1e-6)  # 2001-point trapezoid vs quad
    assert solref[1] == 0
    hs = [2.0, 0.15, 0.6]                                                  # unsorted on purpose
    solref, solimp = fit.start_params(s, hs)
    dlo, dhi = compression_m(s, 0.15), compression_m(s, 2.0)
    want = (0.453 * 0.5, 0.5, 4.48 * dhi, 0.001, 7.76)                 # SHAPE_MULTI, width on the largest d
    assert solimp == pytest.approx(want, rel=1e-9)
    # S from equal energy at the geometric-mean compression sqrt(d_min d_max)
    assert solref[0] == pytest.approx(-energy_S(k, m, math.sqrt(dlo * dhi), want), rel=1e-6)


def test_damping_start_closed_form():
    s = _scene("aprica", 0.3)
    solimp = (0.226, 0.5, 0.06, 0.001, 6.2)

    def D_for(h, e):        # (1 - e^2) m v0^2 / 2 = 2 m D int_0^d (imp/dmax) v0 sqrt(1 - (x/d)^2.5) dx
        v0, d = math.sqrt(2 * G * h), compression_m(s, h)
        w = quad(lambda x: impedance(x, solimp) / 0.5 * math.sqrt(1 - (x / d) ** 2.5), 0, d,
                 points=[solimp[2] * solimp[3]], epsabs=0, epsrel=1e-12, limit=200)[0]
        return (1 - e * e) * v0 / (4 * w)
    # sqrt end point: the 2001-point trapezoid is ~1e-5 off the quad
    assert fit.damping_start(s, [0.3], solimp, 0.75) == pytest.approx(D_for(0.3, 0.75), rel=1e-4)
    want = (D_for(0.15, 0.6) + D_for(2.0, 0.6)) / 2                     # mean over heights
    assert fit.damping_start(s, [0.15, 2.0], solimp, 0.6) == pytest.approx(want, rel=1e-4)


# ------------------------------------------------------------------------------ the batched problem
@pytest.fixture(scope="module")
def prob():
    return fit._Problem(_scene("neonate", 0.3), [0.15, 0.6])


def test_problem_runs_each_set_at_each_height_like_the_own_loop(prob):
    s = _scene("neonate", 0.3)
    sets = [((-50000.0, 0.0), (0.226, 0.5, 0.06, 0.001, 6.2)), ((-30000.0, 0.0), (0.2, 0.5, 0.08, 0.001, 5.0))]
    r0 = prob.rollouts
    trajs = prob.run(sets)
    assert prob.rollouts - r0 == 2
    prob.run(sets[:1])
    assert prob.rollouts - r0 == 3                       # rollouts counts parameter sets, all heights each
    for (solref, solimp), row in zip(sets, trajs):
        xml = mjcf_model(s.mass_kg, s.head.radius_m, solref, solimp, DT)
        for h, tr in zip((0.15, 0.6), row):
            own = mj_drop(xml, s.head.radius_m, s.mass_kg, h)
            # same physics, different bookkeeping: agree to rounding (measured 1e-13)
            assert tr.a_mps2.max() / G == pytest.approx(own["peak_accel_g"], rel=1e-9)
            assert tr.x_m.max() * 1e3 == pytest.approx(own["max_compression_mm"], rel=1e-9)
            assert tr.t_s[-1] > 2 * own["pulse_width_ms"] / 1e3         # ~3 pulse widths simulated
        res = prob.residuals(row)
        n = 201                                                           # default n_ref Hertz samples
        assert res.shape == (2 * (n + 3),)                               # per height: a(t), peak, pulse, compression
        for j, h in enumerate((0.15, 0.6)):
            want = _errors(mj_drop(xml, s.head.radius_m, s.mass_kg, h),
                           hertz_ode(s.mass_kg, s.stiffness_N_per_m1p5, math.sqrt(2 * G * h)))
            got = res[j * (n + 3) + n: (j + 1) * (n + 3)]
            # relative errors (not %); ODE vs closed-form Hertz and crossing interpolation agree to 1e-8
            np.testing.assert_allclose(got, [want[k] / 100 for k in want], rtol=0, atol=1e-8)


def test_problem_failed_runs_cost_one_everywhere(prob):
    tr, _ = _tent()
    no_contact = SimpleNamespace(**{**vars(tr), "x_m": -np.abs(tr.x_m) - 1e-3})
    for row in ([EngineError("mujoco: boom"), no_contact], [no_contact, EngineError("mujoco: boom")]):
        np.testing.assert_array_equal(prob.residuals(row), np.ones(2 * (201 + 3)))   # 100 % on every residual
    failed = prob.run([TUNNEL])[0]
    assert all(isinstance(e, EngineError) and "tunnelled" in str(e) for e in failed)
    np.testing.assert_array_equal(prob.residuals(failed), np.ones(2 * (201 + 3)))


def test_problem_residuals_of_a_scaled_hertz_pulse():
    """A trajectory that is Hertz with a(t) 10 % high: curve residuals 0.1 a(t)/peak/sqrt(n), scalars
    (0.1, 0, 0); weights multiply the two parts."""
    s = _scene("neonate", 0.3)
    m, k, v0 = s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps
    prob = fit._Problem(s, [0.3], n_ref=51)
    sol = own_hertz_series(m, k, v0)
    tau = float(sol.t_events[0][0])
    tc, dt = 3.3e-4, 1e-6                                    # touchdown between samples
    t = np.arange(-5e-4, tau + tc + 5e-4, dt)
    inside = (t > tc) & (t < tc + tau)
    y = sol.sol(np.clip(t - tc, 0, tau))
    x = np.where(inside, y[0], np.where(t <= tc, v0 * (t - tc), -v0 * (t - tc - tau)))
    v = np.where(inside, y[1], np.where(t <= tc, v0, -v0))
    a = np.where(inside, 1.1 * k * np.clip(x, 0, None) ** 1.5 / m, 0.0)
    tr = SimpleNamespace(t_s=t, x_m=x, v_mps=v, a_mps2=a)
    d = float(np.max(sol.sol(np.linspace(0, tau, 20001))[0]))
    pk = k * d ** 1.5 / m
    ts = np.linspace(0, tau, 51)
    a_ref = k * np.clip(sol.sol(ts)[0], 0, None) ** 1.5 / m
    n = 51
    res = prob.residuals([tr])
    assert res.shape == (n + 3,)
    # 1e-6 s sampling: interpolation and sampled-peak errors < 1e-6 of the peak
    np.testing.assert_allclose(res[:n], 0.1 * a_ref / pk / math.sqrt(n), rtol=0, atol=1e-6)
    np.testing.assert_allclose(res[n:], [0.1, 0.0, 0.0], rtol=0, atol=2e-6)
    w = prob.residuals([tr], w_curve=0.5, w_scalar=3.0)
    np.testing.assert_allclose(w, np.concatenate([0.5 * res[:n], 3.0 * res[n:]]), rtol=1e-12, atol=0)


def test_problem_dissipative_residual_is_the_restitution_error():
    s = _scene("aprica", 0.3)
    prob = fit._Problem(s, [0.3], dissipation={"restitution": 0.75})
    solref, solimp = (-190000.0, -80.0), (0.226, 0.5, 0.06, 0.001, 6.2)
    res = prob.residuals(prob.run([(solref, solimp)])[0])
    assert res.shape == (201 + 4,)                            # + restitution error
    e = own_rebound(mjcf_model(s.mass_kg, s.head.radius_m, solref, solimp, DT), s.head.radius_m, 0.3)
    # the "exact" Hunt-Crossley formula gives the target restitution (tests/test_dissipation.py: 1e-9)
    assert res[-1] == pytest.approx(e - 0.75, abs=1e-6)       # crossing interpolation, both linear: ~1e-9
    assert abs(res[-1]) > 0.01                                 # this D is not the fitted one
    np.testing.assert_array_equal(prob.residuals([EngineError("mujoco: boom")]), np.ones(201 + 4))


# ------------------------------------------------------------------------------ _achieved
def test_achieved_rows_against_the_own_loop():
    s = velocity_scene("neonate", 2.0)
    h = 2.0 ** 2 / (2 * G)
    solref, solimp = (-50000.0, 0.0), (0.226, 0.5, 0.06, 0.001, 6.2)
    row, = fit._achieved(s, [h], solref, solimp)
    assert set(row) == ROW_KEYS and row["height_m"] == h
    xml = mjcf_model(s.mass_kg, s.head.radius_m, solref, solimp, DT)
    own, ref = mj_drop(xml, s.head.radius_m, s.mass_kg, h), hertz_ode(s.mass_kg, s.stiffness_N_per_m1p5, 2.0)
    for q, key in zip(("peak_accel_g", "pulse_width_ms", "max_compression_mm"), KEYS3):
        # the 2001-sample Hertz reference vs the ODE event: 1e-4 % (measured 2e-6 %)
        assert row[key] == pytest.approx(_errors(own, ref)[q], abs=1e-3)
        assert row["mujoco"][q] == pytest.approx(own[q], rel=1e-9)
        assert row["hertz"][q] == pytest.approx(ref[q], rel=1e-5)   # gravity during contact: 0.5 % apart without
    assert 0 < row["curve_rms_pct"] < 5 and row["rebound_velocity_ratio"] == pytest.approx(
        own_rebound(xml, s.head.radius_m, h), abs=1e-6)


def test_achieved_failed_run_and_coarse_timestep():
    s = _scene("neonate", 0.3)
    row, = fit._achieved(s, [0.3], *TUNNEL)
    assert set(row) == {"height_m", "error", *KEYS3, "curve_rms_pct"} and row["height_m"] == 0.3
    assert all(row[k] == math.inf for k in (*KEYS3, "curve_rms_pct"))
    assert row["error"].startswith("mujoco: the head tunnelled into the plane in 'neonate_0.3m'")
    # 1e-3 s gives 16.8 steps per pulse, below the engine's 20: the fit still grades it
    coarse = s.with_settings(timestep_s=1e-3)
    row, = fit._achieved(coarse, [0.3], (-50000.0, 0.0), (0.226, 0.5, 0.06, 0.001, 6.2))
    assert "error" not in row and abs(row["peak_accel_err_pct"]) < 10


def test_achieved_dissipative_row():
    s = _scene("aprica", 0.3)
    solref, solimp = (-190000.0, -80.0), (0.226, 0.5, 0.06, 0.001, 6.2)
    row, = fit._achieved(s, [0.3], solref, solimp, {"restitution": 0.75})
    assert set(row) == ROW_KEYS | {"reference_restitution", "restitution_err"}
    assert row["reference_restitution"] == pytest.approx(0.75, abs=1e-9)
    e = own_rebound(mjcf_model(s.mass_kg, s.head.radius_m, solref, solimp, DT), s.head.radius_m, 0.3)
    assert row["rebound_velocity_ratio"] == pytest.approx(e, abs=1e-6)
    assert row["restitution_err"] == pytest.approx(e - 0.75, abs=1e-6)


# ------------------------------------------------------------------------------ calibrate
def test_calibrate_one_rollout_budget_record():
    """max_rollouts=1: the start point is simulated, the Jacobian would exceed the budget: status 0,
    the start point returned, not converged even under a 50 % tolerance."""
    s = velocity_scene("neonate", 2.0, "steel", integrator="rk4", solver="CG", cone="pyramidal", condim=3)
    h = 2.0 ** 2 / (2 * G)
    t0 = time.perf_counter()
    cal = fit.calibrate(s, max_rollouts=1, tol_pct=50.0)
    elapsed = time.perf_counter() - t0
    d = compression_m(s, h)
    want_imp = (0.452 * 0.5, 0.5, 4.48 * d, 0.001, 6.17)
    assert cal.solimp == pytest.approx(want_imp, rel=1e-9) 
    assert cal.start_solimp == pytest.approx(cal.solimp, rel=1e-14)   # returned through exp(log(.))
    assert cal.solref[0] == pytest.approx(-energy_S(s.stiffness_N_per_m1p5, s.mass_kg, d, want_imp), rel=1e-6)
    assert cal.solref[1] == 0 and cal.start_solref == pytest.approx(cal.solref, rel=1e-14)
    assert (cal.rollouts, cal.simulations, cal.optimizer_status, cal.converged) == (1, 1, 0, False)
    assert all(abs(cal.achieved[0][k]) < 50 for k in KEYS3)            # within tolerance, but unfinished
    worst = max(abs(v) for v in _errors(mj_drop(mjcf_model(s.mass_kg, s.head.radius_m, cal.solref, cal.solimp, DT,
                                                           "RK4"), s.head.radius_m, s.mass_kg, h),
                                        hertz_ode(s.mass_kg, s.stiffness_N_per_m1p5, 2.0)).values())
    head, tail = cal.message.split("worst |err| ")
    assert head == "least_squares status 0 (rollout budget 1 exhausted; best point so far returned); "
    assert tail.endswith(" % vs tolerance 50.0 %")
    assert float(tail.split(" ")[0]) == pytest.approx(worst, abs=1.5e-3)   # printed to 3 decimals
    assert (cal.subject, cal.mass_kg, cal.radius_m, cal.stiffness_N_per_m1p5) == (
        "neonate", s.mass_kg, s.head.radius_m, s.stiffness_N_per_m1p5)
    assert (cal.timestep_s, cal.integrator, cal.solver, cal.cone, cal.condim) == (DT, "rk4", "CG", "pyramidal", 3)
    assert (cal.heights_m, cal.mode, cal.tol_pct, cal.restitution) == ([h], "single_height", 50.0, None)
    assert cal.surface == "steel" and cal.mujoco_version == mujoco.__version__
    assert 0 < cal.wall_s <= elapsed


def test_calibrate_modes_tolerances_and_free_parameters():
    s = _scene("neonate", 0.3)
    multi = fit.calibrate(s, [0.6, 0.15])
    assert (multi.heights_m, multi.mode, multi.tol_pct) == ([0.15, 0.6], "multi_height", 2.0)
    assert multi.simulations == 2 * multi.rollouts and multi.optimizer_status > 0 and multi.converged
    assert [a["height_m"] for a in multi.achieved] == [0.15, 0.6]
    single = fit.calibrate(s)
    assert (single.heights_m, single.mode, single.tol_pct) == ([0.3], "single_height", 1.0)
    # fitted: ln S, power, ln d0; dmax, width and midpoint stay on the start map
    assert single.solimp[1:4] == pytest.approx(single.start_solimp[1:4], rel=1e-14)
    assert single.solref[0] != single.start_solref[0]
    assert single.solimp[0] != single.start_solimp[0] and single.solimp[4] != single.start_solimp[4]
    s_only = fit.calibrate(s, fit_shape=False)                 # S only
    assert s_only.solimp == pytest.approx(s_only.start_solimp, rel=1e-14) and s_only.solref[0] != s_only.start_solref[0]
    assert s_only.optimizer_status > 0 and s_only.converged
    # the claims' check, by the test's own loop: 1 % / 2 %; and how far the fit really gets: measured
    # 0.062 % (single), 0.25 % (0.15 + 0.6 m); a fit that stops after one step leaves 0.6 % (multi)
    for cal, reached in ((multi, 0.4), (single, 0.2), (s_only, 1.0)):
        xml = mjcf_model(s.mass_kg, s.head.radius_m, cal.solref, cal.solimp, DT)
        for h in cal.heights_m:
            err = _errors(mj_drop(xml, s.head.radius_m, s.mass_kg, h),
                          hertz_ode(s.mass_kg, s.stiffness_N_per_m1p5, math.sqrt(2 * G * h)))
            assert max(map(abs, err.values())) <= min(cal.tol_pct, reached), (cal.mode, h, err)


@pytest.fixture(scope="module")
def diss():
    s = registry.drop("aprica", "steel", registry.APRICA_HEIGHT_M, settings=EngineSettings(timestep_s=DT))
    return s, fit.calibrate(s, fit_shape=False, dissipation={"restitution": 0.75}, tol_pct=0.01)


def test_calibrate_dissipative_record(diss):
    s, cal = diss
    h = registry.APRICA_HEIGHT_M
    assert cal.solimp == pytest.approx(cal.start_solimp, rel=1e-14) and cal.solref[1] < 0 and cal.tol_pct == 0.01
    r = cal.restitution
    assert set(r) == {"target", "damping_formula", "D", "reference", "reference_restitution",
                      "rebound_velocity_ratio", "worst_restitution_err", "tol"}
    assert (r["target"], r["damping_formula"], r["tol"]) == (0.75, "exact", 0.02)
    assert r["reference"] == "Hunt-Crossley F = k x^1.5 (1 + alpha xdot)"
    assert r["D"] == -cal.solref[1]
    assert r["reference_restitution"][0] == pytest.approx(0.75, abs=1e-9)
    e = own_rebound(mjcf_model(s.mass_kg, s.head.radius_m, cal.solref, cal.solimp, DT), s.head.radius_m, h)
    assert r["rebound_velocity_ratio"][0] == pytest.approx(e, abs=1e-6)
    assert r["worst_restitution_err"] == pytest.approx(abs(e - 0.75), abs=1e-6) and abs(e - 0.75) <= 0.02
    # the start damping is the closed-form first-order D (damping_start, checked above by quad)
    assert cal.start_solref[1] == pytest.approx(-fit.damping_start(s, [h], cal.start_solimp, 0.75), rel=1e-12)
    # restitution met, peaks 0.01 % not: not converged although least_squares stopped normally
    assert cal.optimizer_status > 0 and not cal.converged
    assert cal.message.endswith(f"; worst |restitution err| {abs(e - 0.75):.4f} vs tolerance 0.02")
    assert cal.message.startswith(f"least_squares status {cal.optimizer_status} (")
    assert " % vs tolerance 0.01 %; worst |restitution err| " in cal.message


def test_calibrate_dissipative_full_fit():
    """Shape and D fitted (the run_all case): the issue-15 targets, 2 % and 0.02, by margin. Measured
    1.02 % / 0.005 with the a(t) residuals weighted 0.3 (W_CURVE_DISSIPATIVE); at weight 1 (the elastic
    weight) 1.21 % / 0.011, and a fit stopped after its first step 1.66 %: 1.1 % / 0.008 flag both."""
    s = registry.drop("aprica", "steel", registry.APRICA_HEIGHT_M, settings=EngineSettings(timestep_s=DT))
    cal = fit.calibrate(s, dissipation={"restitution": 0.75})
    assert cal.converged and cal.tol_pct == 2.0 and cal.optimizer_status > 0
    assert cal.worst_err_pct() <= 1.1 and cal.restitution["worst_restitution_err"] <= 0.008
    e = own_rebound(mjcf_model(s.mass_kg, s.head.radius_m, cal.solref, cal.solimp, DT), s.head.radius_m, s.height_m)
    assert abs(e - 0.75) == pytest.approx(cal.restitution["worst_restitution_err"], abs=1e-6)
    assert cal.solimp[4] != cal.start_solimp[4] and cal.solref[1] != cal.start_solref[1]   # shape and D moved


def test_calibrate_every_run_failing():
    """duration_s too short for any rebound: every run fails; the record says so instead of crashing."""
    s = registry.drop("aprica", "steel", registry.APRICA_HEIGHT_M,
                      settings=EngineSettings(timestep_s=DT, duration_s=1e-3))
    cal = fit.calibrate(s, max_rollouts=1, dissipation={"restitution": 0.75})
    row, = cal.achieved
    assert "no rebound" in row["error"] and row["peak_accel_err_pct"] == math.inf and not cal.converged
    r = cal.restitution
    assert (r["reference_restitution"], r["rebound_velocity_ratio"], r["worst_restitution_err"]) == ([None], [None], math.inf)
    assert cal.message.endswith("worst |err| inf % vs tolerance 2.0 %; worst |restitution err| inf vs tolerance 0.02")


def test_calibrate_dissipative_default_tolerance_and_budget():
    s = registry.drop("aprica", "steel", registry.APRICA_HEIGHT_M, settings=EngineSettings(timestep_s=DT))
    cal = fit.calibrate(s, fit_shape=False, dissipation={"restitution": 0.75, "damping_formula": "exact"})
    assert cal.tol_pct == 2.0 and cal.mode == "single_height"
    # a linear damper cannot match every peak to 2 % with the start shape (measured 2.8 %) -> not converged
    worst = max(abs(a[k]) for a in cal.achieved for k in KEYS3)
    assert cal.converged == (worst <= 2.0 and cal.restitution["worst_restitution_err"] <= 0.02)
    one = fit.calibrate(s, max_rollouts=1, dissipation={"restitution": 0.75}, tol_pct=50.0)
    assert one.restitution["damping_formula"] == "exact" and one.rollouts == 1 and not one.converged
    assert one.solref == pytest.approx(one.start_solref, rel=1e-14) and one.solref[1] < 0
    assert fit.calibrate(s, max_rollouts=1, dissipation={}).restitution is None     # {}: elastic
    hc = fit.calibrate(s, max_rollouts=1, dissipation={"restitution": 0.75, "damping_formula": "hunt_crossley"})
    assert hc.restitution["damping_formula"] == "hunt_crossley"


def test_documented_defaults():
    """calibrate: 100-rollout budget (engines/mujoco/targets.py: <= ~100 rollouts), shape fitted, tolerance
    by mode, one thread, elastic; max_timestep_within: 1 %; tuned: elastic, "exact" formula."""
    import inspect
    d = {k: v.default for k, v in inspect.signature(fit.calibrate).parameters.items()}
    assert (d["heights_m"], d["max_rollouts"], d["fit_shape"], d["tol_pct"], d["nthread"], d["dissipation"]) == (
        None, 100, True, None, 1, None)
    assert inspect.signature(timestep_search.max_timestep_within).parameters["tol_pct"].default == 1.0
    t = inspect.signature(fit.tuned).parameters
    assert (t["restitution"].default, t["damping_formula"].default) == (None, "exact")


# ------------------------------------------------------------------------------ scene_for
def test_scene_for_carries_the_calibration():
    cal = hand_cal()
    sc = timestep_search.scene_for(cal, 0.45)
    assert isinstance(sc, DropScene) and sc.name == "P15F_0.45m" and sc.height_m == 0.45
    assert (sc.head.name, sc.mass_kg, sc.head.radius_m, sc.stiffness_N_per_m1p5) == ("P15F", 0.8, 0.07, 2.0e5)
    assert sc.surface.name == "steel" and sc.surface.radius_m == math.inf and sc.gravity_mps2 == 9.81
    st = sc.settings
    assert (st.timestep_s, st.integrator, st.solver, st.cone, st.condim) == (2e-4, "rk4", "CG", "pyramidal", 3)
    sc2 = timestep_search.scene_for(cal, 1, 5e-5, gravity_mps2=9.5)
    assert sc2.settings.timestep_s == 5e-5 and sc2.gravity_mps2 == 9.5 and sc2.name == "P15F_1m"


# ------------------------------------------------------------------------------ max_timestep_within
@pytest.fixture(scope="module")
def cal03():
    return fit.calibrate(_scene("neonate", 0.3))


def _own_worst(cal, dt, heights):
    s = _scene("neonate", 0.3)
    xml = mjcf_model(s.mass_kg, s.head.radius_m, cal.solref, cal.solimp, dt)
    errs = []
    for h in heights:
        got = mj_drop(xml, s.head.radius_m, s.mass_kg, h)
        got["pulse_width_ms"] = own_contact(xml, s.head.radius_m, h)[1]   # crossing of the first exit
        errs.append(_errors(got, hertz_ode(s.mass_kg, s.stiffness_N_per_m1p5, math.sqrt(2 * G * h))))
    return {q: max(abs(e[q]) for e in errs) for q in errs[0]}


# errors fall with dt at 0.15/0.6 m but dip at 2e-4 s at the calibrated 0.3 m (measured): both patterns
@pytest.mark.parametrize("grid, heights", [([4e-4, 5e-5, 2e-3, 1e-4], [0.15, 0.6]),
                                           ([8e-4, 1e-4, 4e-4, 2e-4, 5e-5], None)])
def test_max_timestep_rows_are_the_own_loop(cal03, grid, heights):
    r = timestep_search.max_timestep_within(cal03, grid=grid, heights_m=heights)      # grid unsorted: rows come back sorted
    hs = heights or [0.3]
    assert r["heights_m"] == hs and r["calibrated_at_s"] == DT and r["tol_pct"] == 1.0
    assert [g["timestep_s"] for g in r["grid"]] == sorted(grid)
    own = {}
    for row in r["grid"]:
        assert set(row) == {"timestep_s", "worst_peak_accel_err_pct", "worst_pulse_width_err_pct",
                            "worst_max_compression_err_pct"}
        own[row["timestep_s"]] = o = _own_worst(cal03, row["timestep_s"], hs)
        # same samples, closed-form vs ODE Hertz: 1e-6 percentage points (measured 1e-9)
        assert row["worst_peak_accel_err_pct"] == pytest.approx(o["peak_accel_g"], abs=1e-6)
        assert row["worst_pulse_width_err_pct"] == pytest.approx(o["pulse_width_ms"], abs=1e-6)
        assert row["worst_max_compression_err_pct"] == pytest.approx(o["max_compression_mm"], abs=1e-6)
    # documented rule: the largest dt such that it and every finer one is within tol
    for tol in sorted({o["peak_accel_g"] for o in own.values()} | {max(o.values()) for o in own.values()}):
        for tol_pct in (tol * 0.999, tol * 1.001):                  # just below / above each measured error
            rr = timestep_search.max_timestep_within(cal03, tol_pct, grid=grid, heights_m=heights)
            want, want_all = None, None
            for dt in sorted(own):
                if own[dt]["peak_accel_g"] > tol_pct:
                    break
                want = dt
            for dt in sorted(own):
                if max(own[dt].values()) > tol_pct:
                    break
                want_all = dt
            assert (rr["max_timestep_s"], rr["max_timestep_all_metrics_s"]) == (want, want_all), tol_pct
            assert rr["limited_by_grid"] == (want == max(grid)) and rr["tol_pct"] == tol_pct


def test_max_timestep_default_grid(cal03):
    """Documented default: 24 log-spaced values 1e-5..2e-3 s."""
    ts = [g["timestep_s"] for g in timestep_search.max_timestep_within(cal03)["grid"]]
    assert len(ts) == 24 and ts[0] == pytest.approx(1e-5, rel=1e-12) and ts[-1] == pytest.approx(2e-3, rel=1e-12)
    np.testing.assert_allclose(np.diff(np.log(ts)), math.log(200) / 23, rtol=1e-9)


def test_max_timestep_failed_runs_are_infinite():
    cal = hand_cal(subject="neonate", solref=TUNNEL[0], solimp=TUNNEL[1], mass_kg=0.534, radius_m=0.0575,
                   stiffness_N_per_m1p5=177905.2, timestep_s=DT, integrator="implicitfast", solver="Newton",
                   cone="elliptic", condim=1)
    r = timestep_search.max_timestep_within(cal, grid=[1e-4, 2e-4])
    assert (r["max_timestep_s"], r["max_timestep_all_metrics_s"], r["limited_by_grid"]) == (None, None, False)
    assert r["heights_m"] == [0.3]
    for row in r["grid"]:
        assert all(row[k] == math.inf for k in row if k != "timestep_s")


# ------------------------------------------------------------------------------ tuned (run_all's entry)
TUNED_KEYS = {"engine", "subject", "surface", "mode", "timestep_s", "mass_kg", "contact_stiffness_N_per_m1.5",
              "solref", "solimp", "converged", "rollouts", "fit_wall_s", "worst_err_pct", "tol_pct", "mujoco_version"}


def _check_tuned(eng, p, scenes, dt):
    s = scenes[0]
    assert isinstance(eng, MujocoEngine) and eng.check_timestep
    assert (p["engine"], p["subject"], p["surface"], p["timestep_s"]) == ("mujoco", s.head.name, "aluminium", dt)
    assert p["mass_kg"] == s.mass_kg and p["contact_stiffness_N_per_m1.5"] == s.stiffness_N_per_m1p5
    assert p["mujoco_version"] == mujoco.__version__ and p["converged"] is True and 1 < p["rollouts"] <= 100
    # solref to 1e-6 (absolute), solimp to 6 significant digits, of the engine's own parameters
    assert p["solref"] == [round(v, 6) for v in eng.solref]
    assert p["solimp"] == [float(f"{v:.6g}") for v in eng.solimp] != list(eng.solimp)
    assert p["fit_wall_s"] == round(p["fit_wall_s"], 3) and p["worst_err_pct"] == round(p["worst_err_pct"], 3)
    # the returned engine is the calibrated one: the test's own loop, at the fit timestep, within tolerance
    xml = mjcf_model(s.mass_kg, s.head.radius_m, eng.solref, eng.solimp, dt)
    worst = 0.0
    for h in sorted({sc.height_m for sc in scenes}):
        err = _errors(mj_drop(xml, s.head.radius_m, s.mass_kg, h),
                      hertz_ode(s.mass_kg, s.stiffness_N_per_m1p5, math.sqrt(2 * G * h)))
        worst = max(worst, *map(abs, err.values()))
    assert p["worst_err_pct"] == pytest.approx(worst, abs=1.5e-3)     # rounded to 3 decimals
    return worst


def test_tuned_single_height():
    scenes = [_scene("neonate", 0.3)]
    t0 = time.perf_counter()
    eng, p = fit.tuned(scenes, 5e-5)                                   # the scenes' 1e-4 is overridden
    assert set(p) == TUNED_KEYS and p["mode"] == "single_height" and p["tol_pct"] == fit.TOL_SINGLE_PCT
    assert 0 < p["fit_wall_s"] <= time.perf_counter() - t0 + 5e-4
    assert _check_tuned(eng, p, scenes, 5e-5) <= 1.0


def test_tuned_two_heights_and_restitution():
    scenes = [_scene("neonate", 0.6), _scene("neonate", 0.15), _scene("neonate", 0.6)]
    eng, p = fit.tuned(scenes, DT)
    assert set(p) == TUNED_KEYS and p["mode"] == "multi_height" and p["tol_pct"] == fit.TOL_MULTI_PCT
    assert _check_tuned(eng, p, scenes, DT) <= 2.0
    ap = [registry.drop("aprica", "aluminium", registry.APRICA_HEIGHT_M, settings=EngineSettings(timestep_s=DT))]
    eng, p = fit.tuned(ap, DT, restitution=0.75)
    assert set(p) == TUNED_KEYS | {"restitution"} and p["mode"] == "single_height"
    assert p["tol_pct"] == fit.TOL_DISSIPATIVE_PCT
    r = p["restitution"]
    assert set(r) == {"target", "damping_formula", "D", "rebound_velocity_ratio", "worst_restitution_err"}
    assert (r["target"], r["damping_formula"]) == (0.75, "exact") and r["D"] == -eng.solref[1] > 0
    s = ap[0]
    e = own_rebound(mjcf_model(s.mass_kg, s.head.radius_m, eng.solref, eng.solimp, DT), s.head.radius_m, s.height_m)
    assert r["rebound_velocity_ratio"] == [pytest.approx(e, abs=1e-6)] and abs(e - 0.75) <= 0.02


def test_achieved_grades_every_height_after_a_failed_one():
    """S = 1e4 per unit mass: the 2 m drop tunnels, the 1 cm drop does not; both heights get a
    row, in the order given (one failure does not end the table)."""
    s = _scene("neonate", 0.3)
    rows = fit._achieved(s, [2.0, 0.01], (-1e4, 0.0), (0.1, 0.5, 0.01, 0.001, 2.0))
    assert [r["height_m"] for r in rows] == [2.0, 0.01]
    assert "error" in rows[0] and "error" not in rows[1] and math.isfinite(rows[1]["peak_accel_err_pct"])



def test_least_squares_out_of_budget_returns_the_cheapest_point_evaluated():
    """_least_squares on a stand-in problem whose residual is p - target (cost |p - target|^2): out of
    rollouts, the point returned is the cheapest of every point evaluated (start, Jacobian steps,
    trial steps), not the last one."""
    import math
    import numpy as np
    from hertz_head_drop.engines.mujoco import fit as mf

    target = np.array([2.0, -1.0, 0.5, 3.0, -2.0])

    class Problem:
        def __init__(self):
            self.rollouts, self.seen = 0, []

        def run(self, params):
            self.rollouts += len(params)
            return list(params)

        def residuals(self, row, w_curve):
            (s0, _), (i0, _, i2, i3, i4) = row
            p = np.array([math.log(-s0), math.log(i2), i3, i4, math.log(i0)])
            self.seen.append(p)
            return p - target

    prob = Problem()
    p0 = np.array([0.0, 0.0, 1.0, 2.0, 0.0])
    lo, hi = p0 - 10, p0 + 10
    status, msg, p = mf._least_squares(prob, p0, lo, hi, np.ones(5, bool), 0.95, 12, 0.0)
    assert status == 0 and msg == "rollout budget 12 exhausted; best point so far returned"
    costs = [float((q - target) @ (q - target)) for q in prob.seen]
    assert len(prob.seen) == 12 and np.argmin(costs) != len(costs) - 1   # the last point is not the best
    np.testing.assert_allclose(p, prob.seen[int(np.argmin(costs))], rtol=0, atol=1e-12)
