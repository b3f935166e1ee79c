"""engines/pybullet/fit.py against values the test computes itself (issue 19, mutation score).

Independent values: the gravity-kept Hertz ODE of test_claims_engines (``hertz_ode``) and a dense
scipy solution of the same ODE for a(t) (``_hertz_curve``); the test's own PyBullet loop
(``pb_drop``); the closed forms of the module docstring (linear oscillator K = m (a/v0)^2,
m (pi/tau)^2, m (v0/d)^2); the documented record fields, defaults and messages written by hand.
A recording engine (``_Spy``) shows which contactStiffness values a fit really simulated.
"""
from __future__ import annotations

import math
import re
import time
import warnings

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from tests.helpers import require
from tests.test_claims_engines import DT, G, _errors, _measure, _scene, hertz_ode, pb_drop

require("pybullet")

from hertz_head_drop.engines.pybullet import fit as pf  # noqa: E402
from hertz_head_drop.engines.pybullet import restitution as pr  # noqa: E402
from hertz_head_drop.engines.pybullet import scheduled as ps  # noqa: E402
from hertz_head_drop.engines.pybullet import speed_law as psl  # noqa: E402
from hertz_head_drop.engines.pybullet import tune as pt  # noqa: E402
from hertz_head_drop.engines.pybullet.drop import PybulletEngine, pybullet_version  # noqa: E402
from hertz_head_drop.scenes import registry  # noqa: E402
from hertz_head_drop.scenes.scene import EngineSettings  # noqa: E402

ERR = ("peak_accel_err_pct", "pulse_width_err_pct", "max_compression_err_pct", "curve_rms_pct")
METRIC = {"peak_accel": "peak_accel_g", "pulse_width": "pulse_width_ms", "max_compression": "max_compression_mm"}
ROW_KEYS = {"height_m", *ERR, "peak_accel_g", "pulse_width_ms", "max_compression_mm", "rebound_velocity_ratio",
            "hertz_peak_accel_g", "hertz_pulse_width_ms", "hertz_max_compression_mm"}
UNKNOWN = "unknown criterion 'bogus'; valid: peak_accel, pulse_width, max_compression, curve_lsq"


def _ode(s):
    return hertz_ode(s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps)


def _linear_k(s):
    """Closed-form K of the undamped linear oscillator per criterion, from the test's Hertz ODE."""
    h = _ode(s)
    m, v0 = s.mass_kg, s.v0_mps
    a, tau, d = h["peak_accel_g"] * G, h["pulse_width_ms"] * 1e-3, h["max_compression_mm"] * 1e-3
    return {"peak_accel": m * (a / v0) ** 2, "pulse_width": m * (math.pi / tau) ** 2,
            "max_compression": m * (v0 / d) ** 2}


def _hertz_curve(s):
    """(t, a) of m x'' = m g - k x^1.5 from touchdown, densely sampled (test's own ODE)."""
    m, k = s.mass_kg, s.stiffness_N_per_m1p5

    def end(t, y):
        return y[0]
    end.terminal, end.direction = True, -1
    sol = solve_ivp(lambda t, y: [y[1], G - k / m * max(y[0], 0.0) ** 1.5], (0, 1.0), [0.0, s.v0_mps],
                    method="DOP853", rtol=1e-12, atol=[1e-15, 1e-12], events=[end], dense_output=True)
    t = np.linspace(0.0, float(sol.t_events[0][-1]), 4001)
    return t, k * np.maximum(sol.sol(t)[0], 0.0) ** 1.5 / m


def _own_rms(tr, s):
    """RMS of a(t) - a_Hertz(t) over the Hertz contact, % of the Hertz peak, both from touchdown."""
    t, ah = _hertz_curve(s)
    a = np.interp(t, tr.t_s, tr.a_mps2, left=0.0, right=0.0)
    return float(np.sqrt(np.mean((a - ah) ** 2)) / ah.max() * 100)


def _sim(s, K, C=0.0):
    with PybulletEngine(contact_stiffness=K, contact_damping=C) as e:
        return e.simulate(s)


class _Spy(PybulletEngine):
    """A PybulletEngine that records the (K, C, options) of every drop it runs."""

    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        self.runs = []

    def simulate(self, scene):
        self.runs.append((self.contact_stiffness, self.contact_damping, dict(scene.settings.options)))
        return super().simulate(scene)


@pytest.fixture
def spy():
    e = _Spy()
    yield e
    e.close()


@pytest.fixture(scope="module")
def lsq():
    """calibrate with every default: neonate, 0.30 m, dt 1e-4, curve_lsq, C 0, friction 0.5, 25, aluminium."""
    t0 = time.perf_counter()
    cal = pf.calibrate("neonate")
    cal.elapsed = time.perf_counter() - t0
    return cal


# ------------------------------------------------------------------ references and closed forms
def _record_engines(mp) -> list:
    """Make the module build recording engines (``_Spy``); returns them, in order."""
    out = []

    class Rec(_Spy):
        def __init__(self, *a, **kw):
            super().__init__(*a, **kw)
            out.append(self)
    mp.setattr(pf, "PybulletEngine", Rec)
    return out


@pytest.fixture()
def made(monkeypatch):
    """The PybulletEngine instances the module builds for itself, in order (each records its drops)."""
    return _record_engines(monkeypatch)


def test_hertz_reference_is_the_gravity_kept_hertz_solution():
    s = _scene("neonate", 0.3)
    tr, mh = pf.hertz_reference(s)
    want = _ode(s)
    for q in want:      # HertzEngine vs the test's DOP853, both at rtol 1e-12: measured 3e-12 relative
        assert mh[q] == pytest.approx(want[q], rel=1e-9), q
    assert pf.hertz_reference(_scene("neonate", 0.3))[0] is tr       # cached by the scene's physics


@pytest.mark.parametrize("subject,h", [("neonate", 0.3), ("aprica", 0.376)])
def test_closed_form_guesses_are_the_linear_oscillator_values(subject, h):
    s = _scene(subject, h)
    k = _linear_k(s)
    for c in ("peak_accel", "pulse_width", "max_compression"):
        assert pf.closed_form_guess(c, s) == pytest.approx(k[c], rel=1e-9), c   # ODE vs engine: measured 8e-12
    assert pf.closed_form_guess("curve_lsq", s) == pytest.approx(math.sqrt(k["peak_accel"] * k["pulse_width"]),
                                                                 rel=1e-9)


def test_documented_budget_and_tolerance():
    import inspect
    # module docstring: "each is limited to max_evaluations (25) parameter evaluations"; 0.01 %
    assert pf.MAX_EVALUATIONS == 25 and inspect.signature(pf.calibrate).parameters["max_evaluations"].default == 25
    assert pf.ROOT_FTOL == 1e-4


def test_unknown_criterion_messages():
    s = _scene("neonate", 0.3)
    for call in (lambda: pf.closed_form_guess("bogus", s), lambda: pf._check_criterion("bogus"),
                 lambda: pf.calibrate("neonate", criterion="bogus")):
        with pytest.raises(ValueError) as ei:
            call()
        assert str(ei.value) == UNKNOWN


def test_scenes_for_registry_subjects_and_scene_variants():
    a, b = pf.scenes_for("neonate", [0.15, 2], 5e-5)
    assert (a.drop_height_m, b.drop_height_m) == (0.15, 2.0) and a.surface.name == "aluminium"
    assert a.settings.timestep_s == 5e-5 and b.v0_mps == pytest.approx(math.sqrt(2 * G * 2.0), rel=1e-12)
    assert a.head.name == "neonate" and a.mass_kg == 0.534
    (c,) = pf.scenes_for("neonate", [0.3], DT, "steel")
    assert c.surface.name == "steel"
    base = registry.drop("aprica", "aluminium", 0.3).with_(height_m=None, contact_velocity_mps=5.0)
    (d,) = pf.scenes_for(base, [0.6], 2e-5)
    assert d.v0_mps == pytest.approx(math.sqrt(2 * G * 0.6), rel=1e-12) and d.contact_velocity_mps is None
    assert d.settings.timestep_s == 2e-5 and d.head.name == "aprica"
    assert pf._subject_name(base) == "aprica" and pf._subject_name("9mo") == "9mo"


def test_errors_vs_hertz_row_against_the_tests_own_measurements():
    s = _scene("neonate", 0.3)
    tr = _sim(s, 2e4)
    row = pf.errors_vs_hertz(tr, s)
    assert set(row) == ROW_KEYS and row["height_m"] == 0.3
    want = _ode(s)
    got = _measure(np.concatenate([[-DT], tr.t_s]), np.concatenate([[-s.v0_mps * DT], tr.x_m]),
                   np.concatenate([[0.0], tr.force_N]), s.mass_kg)
    for q, e in _errors(got, want).items():
        assert row["hertz_" + q] == pytest.approx(want[q], rel=1e-5)        # engine vs ODE: < 1e-6
        # peak and compression are sample maxima in both; the pulse's crossings are interpolated
        # differently (~0.3 % of a 15 ms pulse on the 1e-4 s grid)
        assert row[q] == pytest.approx(got[q], rel=1e-9 if q != "pulse_width_ms" else 5e-3)
        err = row[q.replace("_g", "").replace("_ms", "").replace("_mm", "") + "_err_pct"]
        assert err == pytest.approx(100 * (row[q] / row["hertz_" + q] - 1), rel=1e-12)   # "errors (%)"
        assert err == pytest.approx(e, abs=0.5 if q == "pulse_width_ms" else 1e-3)
    # undamped linear spring, backward Euler: rebound just below 1 (numerical damping ~K dt)
    assert 0.95 < row["rebound_velocity_ratio"] < 1.0
    assert row["curve_rms_pct"] == pytest.approx(_own_rms(tr, s), abs=0.05)   # own resampling: measured < 0.02 pp


# ---------------------------------------------------------------------- the curve_lsq fit
def test_default_calibration_record(lsq):
    s = _scene("neonate", 0.3)
    k = _linear_k(s)
    K = lsq.contact_stiffness
    assert lsq.params == {"contactStiffness": K, "contactDamping": 0.0, "lateralFriction": 0.5}
    assert (lsq.criterion, lsq.mode, lsq.subject, lsq.timestep_s, lsq.heights_m) == (
        "curve_lsq", "single_height", "neonate", 1e-4, [0.3])
    assert lsq.converged and lsq.simulations == lsq.evaluations and 3 <= lsq.simulations <= 25
    assert 0 < lsq.wall_s <= lsq.elapsed
    lo, hi = k["pulse_width"] / 1.3, k["peak_accel"] * 1.3       # the documented bracket
    assert lsq.message == f"bounded Brent in log K on [{lo:.4g}, {hi:.4g}] N/m: Solution found."
    assert set(lsq.extra) == {"closed_form_guess_N_per_m", "pybullet_version", "details"}
    assert lsq.extra["pybullet_version"] == pybullet_version()
    assert lsq.extra["closed_form_guess_N_per_m"] == [pytest.approx(math.sqrt(k["peak_accel"] * k["pulse_width"]),
                                                                    rel=1e-5)]
    (row,) = lsq.achieved
    assert set(row) == {"height_m", *ERR} and row["height_m"] == 0.3
    (det,) = lsq.extra["details"]
    assert set(det) == ROW_KEYS and all(det[q] == row[q] for q in row)
    d = lsq.to_dict()
    assert d["params"]["contactStiffness"] == K and d["criterion"] == "curve_lsq" and d["evaluations"] == lsq.evaluations


def test_curve_lsq_stiffness_is_a_minimum_of_the_tests_own_rms(lsq):
    s = _scene("neonate", 0.3)
    K = lsq.contact_stiffness
    at = _own_rms(_sim(s, K), s)
    # +-3 % in K raises the RMS by 0.18 pp (measured), far above what the fit's log-K tolerance
    # (2e-4) and the resampling difference with curve_rms_pct (measured 0.001 pp) can move
    for f in (1.03, 1 / 1.03):
        assert _own_rms(_sim(s, K * f), s) > at, f
    assert lsq.achieved[0]["curve_rms_pct"] == pytest.approx(at, abs=0.05)


def test_curve_lsq_budget_stops_scipy_and_is_not_converged():
    k = _linear_k(_scene("neonate", 0.3))
    with warnings.catch_warnings():
        warnings.simplefilter("error")          # an option scipy does not know would warn
        cal = pf.calibrate("neonate", [0.3], DT, "curve_lsq", max_evaluations=2)
    assert not cal.converged and cal.simulations == cal.evaluations == 2
    assert cal.message == (f"bounded Brent in log K on [{k['pulse_width'] / 1.3:.4g}, {k['peak_accel'] * 1.3:.4g}] "
                           "N/m: Maximum number of function calls reached.")


def test_curve_lsq_optimum_on_a_bound_is_flagged(monkeypatch):
    real = pf.closed_form_guess
    monkeypatch.setattr(pf, "closed_form_guess", lambda c, s: 3 * real(c, s))   # bracket above the optimum
    cal = pf.calibrate("neonate", [0.3], DT, "curve_lsq")
    lo = 3 * _linear_k(_scene("neonate", 0.3))["pulse_width"] / 1.3
    assert not cal.converged and cal.message.endswith("N/m: Solution found.; optimum on a bound")
    assert cal.contact_stiffness == pytest.approx(lo, rel=2e-3)     # within the bound test's 1e-3 in log K


def test_multi_height_curve_lsq_bracket_spans_every_height():
    a, b = _scene("neonate", 0.15), _scene("neonate", 2.0)
    ka, kb = _linear_k(a), _linear_k(b)
    cal = pf.calibrate("neonate", [0.15, 2.0], DT)
    lo = min(ka["pulse_width"], kb["pulse_width"]) / 1.3
    hi = max(ka["peak_accel"], kb["peak_accel"]) * 1.3
    assert cal.message == f"bounded Brent in log K on [{lo:.4g}, {hi:.4g}] N/m: Solution found."
    assert cal.mode == "multi_height" and cal.simulations == 2 * cal.evaluations and cal.heights_m == [0.15, 2.0]
    assert [r["height_m"] for r in cal.achieved] == [0.15, 2.0] and cal.converged
    # least squares of the test's own RMS over both heights: +-3 % in K raises it (measured 0.057-0.059 pp)
    K = cal.contact_stiffness

    def rms(k):
        return math.sqrt(np.mean([_own_rms(_sim(x, k), x) ** 2 for x in (a, b)]))
    assert rms(K * 1.03) > rms(K) < rms(K / 1.03)


def test_bounded_log_fit_flags_an_optimum_on_a_bound():
    best, ok, on_bound, res = pf._bounded_log_fit(lambda x: x, 10.0, 11.0, 25)
    assert on_bound and not ok and best == pytest.approx(10.0, abs=1e-3)
    best, ok, on_bound, res = pf._bounded_log_fit(lambda x: -x, 10.0, 11.0, 25)
    assert on_bound and not ok and best == pytest.approx(11.0, abs=1e-3)
    # interior minimum 0.3 from the lower bound: converged to the documented xatol 2e-4
    best, ok, on_bound, res = pf._bounded_log_fit(lambda x: (x - 10.3) ** 2, 10.0, 11.0, 25)
    assert ok and not on_bound and abs(best - 10.3) < 5e-4
    _, ok, on_bound, res = pf._bounded_log_fit(lambda x: (x - 10.3) ** 2, 10.0, 11.0, 3)
    assert not ok and not on_bound and res.nfev == 3


# ---------------------------------------------------------------------- the root-find fits
@pytest.mark.parametrize("criterion", ["peak_accel", "pulse_width", "max_compression"])
def test_root_fit_starts_at_the_closed_form_and_steps_by_the_power_law(criterion, spy):
    s = _scene("neonate", 2.0)
    cal = pf.calibrate("neonate", [2.0], DT, criterion, engine=spy)
    K0 = _linear_k(s)[criterion]
    Ks = [r[0] for r in spy.runs]
    assert Ks[0] == pytest.approx(K0, rel=1e-5)          # ODE vs engine closed form: < 1e-6
    # second point: K0 (1 + e0)^(-1.2 / p), p = 1/2 for the peak, -1/2 otherwise (overshoot 20 %)
    e0 = _errors(pb_drop(s.mass_kg, s.head.radius_m, 2.0, DT, K=Ks[0]), _ode(s))[METRIC[criterion]] / 100
    p = 0.5 if criterion == "peak_accel" else -0.5
    # the test's loop and the engine agree to ~1e-11 here (same steps, linear crossings)
    assert Ks[1] == pytest.approx(K0 * (1 + e0) ** (-1.2 / p), rel=1e-6)
    assert cal.converged and cal.message == "bracketed Brent root (|criterion error| < 0.01 %)"
    assert abs(cal.achieved[0][pf._ERR_OF[criterion]]) < 0.01                       # ROOT_FTOL, 0.01 %
    assert cal.simulations == cal.evaluations == len(Ks) and cal.mode == "single_height"
    assert cal.contact_stiffness == Ks[-1] and spy.runs[-1][1] == 0.0
    # the test's own loop at the fitted K meets the criterion (own crossings: 0.5 % for the pulse)
    got = _errors(pb_drop(s.mass_kg, s.head.radius_m, 2.0, DT, K=cal.contact_stiffness), _ode(s))
    assert abs(got[METRIC[criterion]]) < 0.02          # 0.01 % criterion + the loops' ~1e-9 % difference
    assert spy.client_id == spy._cid and spy._cid is not None          # a passed engine is left open


def test_fit_ignores_the_scene_options_and_keeps_its_damping(spy):
    s = _scene("aprica", 0.376).with_settings(options={"contactStiffness": 1e3, "contactDamping": 40.0})
    cal = pf.calibrate(s, [0.376], DT, "peak_accel", contact_damping=2.0, lateral_friction=0.9, engine=spy)
    assert all(opts == {} and C == 2.0 for _, C, opts in spy.runs)
    assert cal.params == {"contactStiffness": cal.contact_stiffness, "contactDamping": 2.0, "lateralFriction": 0.9}
    assert cal.subject == "aprica" and cal.converged
    got = _errors(pb_drop(s.mass_kg, s.head.radius_m, 0.376, DT, K=cal.contact_stiffness, C=2.0), _ode(s))
    assert abs(got["peak_accel_g"]) < 0.02          # own loop, same sample maxima: measured < 0.01 %


def test_own_engine_gets_the_lateral_friction(made):
    pf.calibrate("neonate", [0.3], DT, "peak_accel", lateral_friction=0.8)
    assert [e.lateral_friction for e in made] == [0.8] and made[0]._cid is None     # built, then closed
    made.clear()
    pf.calibrate("neonate", [0.3], DT, "peak_accel")
    assert made[0].lateral_friction == 0.5


@pytest.mark.parametrize("criterion", ["pulse_width", "max_compression"])
def test_root_fit_recovers_from_a_start_far_off(monkeypatch, spy, criterion):
    """A start whose metric is < 10 % of the target steps by factors of 4 towards it (a start
    that far below the peak target tunnels through the plane, so only K too large is tried)."""
    factor = 400.0
    real = pf.closed_form_guess
    monkeypatch.setattr(pf, "closed_form_guess", lambda c, s: factor * real(c, s))
    cal = pf.calibrate("neonate", [0.3], DT, criterion, engine=spy)
    assert cal.converged and abs(cal.achieved[0][pf._ERR_OF[criterion]]) < 0.01, cal.message
    Ks = [r[0] for r in spy.runs]
    K = _linear_k(_scene("neonate", 0.3))[criterion]
    assert Ks[0] == pytest.approx(factor * K, rel=1e-5)
    assert Ks[1] / Ks[0] == pytest.approx(0.25, rel=1e-12)    # log(4) steps
    assert cal.simulations <= 25


@pytest.mark.parametrize("factor", [1 / 4, 4.0])     # pulse 2x too long (then -13 %), half (then +15 %)
def test_root_fit_budget_returns_the_best_point_so_far(monkeypatch, spy, factor):
    real = pf.closed_form_guess
    monkeypatch.setattr(pf, "closed_form_guess", lambda c, s: real(c, s) * factor)
    cal = pf.calibrate("neonate", [0.3], DT, "pulse_width", max_evaluations=2, engine=spy)
    assert not cal.converged and cal.message == "evaluation budget of 2 exhausted; best point so far returned"
    s = _scene("neonate", 0.3)
    Ks = [r[0] for r in spy.runs]
    own = [abs(_errors(pb_drop(s.mass_kg, s.head.radius_m, 0.3, DT, K=k), _ode(s))["pulse_width_ms"]) for k in Ks]
    assert len(Ks) == 2 and (Ks[1] > Ks[0]) == (factor < 1) and cal.contact_stiffness == pytest.approx(Ks[int(np.argmin(own))], rel=1e-12)


def test_engine_error_mid_fit_returns_the_best_point(spy):
    # C = 150 N s/m: the undamped-guess K rebounds, the softer K the peak root steps to are
    # too heavily damped to separate: "no rebound" on the last drop
    cal = pf.calibrate("neonate", [0.3], DT, "peak_accel", contact_damping=150.0, engine=spy)
    assert cal.converged is False and cal.message.startswith("engine error during the fit: pybullet: no rebound")
    s = _scene("neonate", 0.3)
    ok = [k for k, _, _ in spy.runs[:-1]]                  # the drops before the failing one
    peak = _ode(s)["peak_accel_g"]                     # own peak: max force / m of each drop
    own = [abs(_sim(s, k, 150.0).force_N.max() / s.mass_kg / G / peak - 1) for k in ok]
    assert len(ok) >= 2 and cal.contact_stiffness == ok[int(np.argmin(own))]


class _FailsOnThird(_Spy):
    """An engine that breaks down on its third drop."""

    def simulate(self, scene):
        if len(self.runs) == 2:
            self.runs.append((self.contact_stiffness, self.contact_damping, None))
            raise pf.EngineError("engine lost its server")
        return super().simulate(scene)


def test_engine_error_returns_the_best_of_the_drops_that_ran(monkeypatch):
    real = pf.closed_form_guess
    monkeypatch.setattr(pf, "closed_form_guess", lambda c, s: real(c, s) / 4)     # pulse 2x too long
    eng = _FailsOnThird()
    try:
        cal = pf.calibrate("neonate", [0.3], DT, "pulse_width", engine=eng)
    finally:
        eng.close()
    assert cal.converged is False and cal.message == "engine error during the fit: engine lost its server"
    s = _scene("neonate", 0.3)
    Ks = [k for k, _, _ in eng.runs[:2]]
    own = [abs(_errors(pb_drop(s.mass_kg, s.head.radius_m, 0.3, DT, K=k), _ode(s))["pulse_width_ms"]) for k in Ks]
    assert Ks[1] > Ks[0] and cal.contact_stiffness == Ks[int(np.argmin(own))] and cal.simulations == 3


def test_multi_height_root_criterion_is_a_least_squares_fit():
    a, b = _scene("neonate", 0.15), _scene("neonate", 2.0)
    cal = pf.calibrate("neonate", [0.15, 2.0], DT, "max_compression")
    assert cal.message == "multi-height least squares of max_compression_err_pct, bounded Brent: Solution found."
    assert cal.converged and cal.mode == "multi_height" and cal.simulations == 2 * cal.evaluations
    assert cal.extra["closed_form_guess_N_per_m"] == [pytest.approx(_linear_k(x)["max_compression"], rel=1e-5)
                                                      for x in (a, b)]
    K = cal.contact_stiffness

    def msq(k):
        return np.mean([_errors(pb_drop(x.mass_kg, x.head.radius_m, x.drop_height_m, DT, K=k), _ode(x))
                        ["max_compression_mm"] ** 2 for x in (a, b)])
    # errors straddle zero and +-1 % in K raises the mean square (curvature ~ 2 (pp)^2 per %)
    e = [r["max_compression_err_pct"] for r in cal.achieved]
    assert e[0] * e[1] < 0 and msq(K * 1.01) > msq(K) < msq(K / 1.01)


# ---------------------------------------------------------------- law, tuned engines, trade-off
def test_stiffness_law_defaults_and_record():
    law = psl.stiffness_law("neonate")
    assert [f["height_m"] for f in law["fits"]] == [0.15, 0.3, 0.6, 1.0, 2.0]
    assert (law["subject"], law["criterion"], law["timestep_s"]) == ("neonate", "curve_lsq", 1e-4)
    assert law["law"] == f"contactStiffness = {law['c']:.6g} * v0^{law['p']:.4f} (N/m, v0 in m/s)"
    for f in law["fits"]:
        assert set(f) == {"height_m", "v0_mps", "contactStiffness", "converged", "simulations", *ERR}
        assert f["v0_mps"] == pytest.approx(math.sqrt(2 * G * f["height_m"]), rel=1e-12)
    devs = [abs(law["c"] * f["v0_mps"] ** law["p"] / f["contactStiffness"] - 1) * 100 for f in law["fits"]]
    assert max(devs) == pytest.approx(law["max_law_deviation_pct"], rel=1e-9)
    assert 0.3 < law["p"] < 0.5 and law["max_law_deviation_pct"] < 2.0      # test_pybullet's claim


def test_stiffness_law_passes_criterion_damping_and_surface():
    law = psl.stiffness_law("neonate", (0.3, 0.6), DT, "peak_accel", contact_damping=5.0, surface="hard_foam")
    assert law["criterion"] == "peak_accel" and law["converged"]
    for f in law["fits"]:
        s = registry.drop("neonate", "hard_foam", f["height_m"], settings=EngineSettings(timestep_s=DT))
        got = _errors(pb_drop(s.mass_kg, s.head.radius_m, f["height_m"], DT, K=f["contactStiffness"], C=5.0), _ode(s))
        assert abs(got["peak_accel_g"]) < 0.02, f      # the 0.01 % root + the loops' ~1e-9 % difference


def test_scheduled_tolerance_is_on_peak_pulse_and_compression_only():
    cal = ps.scheduled("neonate", (0.3,), DT, "hertz", tol_pct=0.5)
    # measured: peak/pulse/compression <= 0.02 %, curve RMS ~1.3 % (contact-start alignment)
    assert cal.converged and cal.message == "every peak/pulse/compression error within 0.5 %"
    assert cal.achieved[0]["curve_rms_pct"] > 0.5


def test_stiffness_for_speed_and_the_speed_law_engine():
    assert psl.stiffness_for_speed({"c": 2.0, "p": 0.5}, 4) == 4.0
    law = {"c": 5e4, "p": 0.4}
    eng = psl._SpeedLawPybullet(law)
    try:
        assert eng.name == "pybullet" and eng.engine.contact_stiffness == 5e4
        s = _scene("neonate", 0.6)
        tr = eng.simulate(s)
        assert tr.info["contactStiffness"] == pytest.approx(5e4 * math.sqrt(2 * G * 0.6) ** 0.4, rel=1e-12)
    finally:
        eng.engine.close()


def _common(s):
    return {"subject": "neonate", "surface": "aluminium", "timestep_s": 5e-5, "mass_kg": 0.534,
            "contact_stiffness_N_per_m1.5": s.stiffness_N_per_m1p5}


def test_tuned_single_height_record_and_engine():
    s = _scene("neonate", 0.3)
    eng, params = pt.tuned([s, s], 5e-5)                # one distinct height
    try:
        K = eng.contact_stiffness
        assert isinstance(eng, PybulletEngine) and eng.contact_damping == 0.0 and eng.schedule is None
        assert set(params) == {"engine", "criterion", "contactDamping", "mode", "contactStiffness", "converged",
                               "simulations", "fit_wall_s", "worst_err_pct", *_common(s)}
        assert {k: params[k] for k in _common(s)} == _common(s)
        assert (params["engine"], params["criterion"], params["contactDamping"], params["mode"]) == (
            "pybullet", "curve_lsq", 0.0, "single_height")
        assert params["contactStiffness"] == float(f"{K:.6g}") and params["converged"] is True
        assert params["simulations"] >= 3 and params["fit_wall_s"] == round(params["fit_wall_s"], 3) > 0
        # worst error, from the test's own loop at the returned K (pulse crossings: 0.5 pp)
        err = _errors(pb_drop(s.mass_kg, s.head.radius_m, 0.3, 5e-5, K=K), _ode(s))
        assert params["worst_err_pct"] == pytest.approx(max(map(abs, err.values())), abs=0.05)
        assert params["worst_err_pct"] == round(params["worst_err_pct"], 3)
        assert eng.simulate(s).info["timestep_s"] == DT       # the engine runs the scene's own timestep
    finally:
        eng.close()


def test_tuned_speed_law_record_and_engine():
    a, b, c6 = _scene("neonate", 0.15), _scene("neonate", 2.0), _scene("neonate", 0.6)
    eng, params = pt.tuned([b, a, c6, a], DT)
    try:
        assert isinstance(eng, psl._SpeedLawPybullet)
        law = eng.law
        assert [f["height_m"] for f in law["fits"]] == [0.15, 0.6, 2.0] and law["timestep_s"] == DT
        assert set(params) == {"engine", "criterion", "contactDamping", "mode", "contactStiffness", "converged",
                               "simulations", "worst_err_pct", "max_law_deviation_pct", *_common(a)}
        assert (params["engine"], params["criterion"], params["mode"], params["contactDamping"]) == (
            "pybullet", "curve_lsq", "speed_law", 0.0)
        assert params["subject"] == "neonate" and params["timestep_s"] == DT
        c, p = law["c"], law["p"]
        assert params["contactStiffness"] == f"contactStiffness = {c:.6g} * v0^{p:.4f} (N/m, v0 in m/s)"
        assert params["converged"] is True and params["simulations"] == sum(f["simulations"] for f in law["fits"])
        dev = max(abs(c * f["v0_mps"] ** p / f["contactStiffness"] - 1) for f in law["fits"]) * 100
        assert params["max_law_deviation_pct"] == pytest.approx(dev, abs=5e-4)    # rounded to 3 decimals
        assert params["max_law_deviation_pct"] == round(dev, 3) and dev > 0.01
        worst = max(abs(f[k]) for f in law["fits"] for k in ERR[:3])
        assert params["worst_err_pct"] == round(worst, 3)                      # documented: 3 decimals
        for s in (a, b, c6):
            K = eng.simulate(s).info["contactStiffness"]
            assert K == pytest.approx(c * math.sqrt(2 * G * s.drop_height_m) ** p, rel=1e-12)
    finally:
        eng.engine.close()


def test_tuned_scheduled_record_and_engine():
    s = _scene("aprica", 0.376)
    eng, params = pt.tuned_scheduled([s], DT)
    try:
        assert params == {"engine": "pybullet_scheduled", "subject": "aprica", "surface": "aluminium",
                          "mode": "scheduled", "timestep_s": DT, "mass_kg": s.mass_kg,
                          "contact_stiffness_N_per_m1.5": s.stiffness_N_per_m1p5,
                          "schedule": "contactStiffness = k sqrt(x) each step", "converged": True, "simulations": 0}
        assert eng.schedule == "hertz"
        tr = eng.simulate(s)
        got = _measure(np.concatenate([[-DT], tr.t_s]), np.concatenate([[-s.v0_mps * DT], tr.x_m]),
                       np.concatenate([[0.0], tr.force_N]), s.mass_kg)
        err = _errors(got, _ode(s))
        assert abs(err["peak_accel_g"]) <= 0.1 and abs(err["max_compression_mm"]) <= 0.1   # the 0.05 % claim
    finally:
        eng.close()


def test_tradeoff_table():
    s = registry.drop("neonate", "hard_foam", 0.3, settings=EngineSettings(timestep_s=DT))   # k 25 % below
    df = pf.tradeoff("neonate", criteria=("peak_accel",), contact_damping=3.0, surface="hard_foam")
    assert list(df.columns) == ["subject", "criterion", "height_m", "timestep_s", "contactStiffness",
                                "contactDamping", *ERR, "simulations", "converged", "wall_s"]
    (r,) = df.to_dict("records")
    assert (r["subject"], r["criterion"], r["height_m"], r["timestep_s"], r["contactDamping"]) == (
        "neonate", "peak_accel", 0.3, 1e-4, 3.0)
    assert r["converged"] and r["simulations"] >= 1 and r["wall_s"] > 0 and abs(r["peak_accel_err_pct"]) < 0.01
    got = _errors(pb_drop(s.mass_kg, s.head.radius_m, 0.3, DT, K=r["contactStiffness"], C=3.0), _ode(s))
    assert abs(got["peak_accel_g"]) < 0.02                       # fitted with the damping: measured < 0.01 %
    assert r["max_compression_err_pct"] == pytest.approx(got["max_compression_mm"], abs=1e-3)


def test_evaluate_params_with_and_without_an_engine(spy):
    s = _scene("neonate", 0.3)
    (row,) = pf.evaluate_params("neonate", [0.3], DT, contact_stiffness=2e4, contact_damping=3.0)
    got = _errors(pb_drop(s.mass_kg, s.head.radius_m, 0.3, DT, K=2e4, C=3.0), _ode(s))
    assert row["peak_accel_err_pct"] == pytest.approx(got["peak_accel_g"], abs=1e-3)   # same sample maxima
    rows = pf.evaluate_params("neonate", [0.3], DT, 2e4, engine=spy)
    assert spy.runs == [(2e4, 0.0, {})] and spy._cid is not None and rows[0]["height_m"] == 0.3
    foam = registry.drop("neonate", "hard_foam", 0.3, settings=EngineSettings(timestep_s=DT))
    (row,) = pf.evaluate_params("neonate", [0.3], DT, 2e4, surface="hard_foam")
    got = _errors(pb_drop(foam.mass_kg, foam.head.radius_m, 0.3, DT, K=2e4), _ode(foam))
    assert row["peak_accel_err_pct"] == pytest.approx(got["peak_accel_g"], abs=1e-3)


# ------------------------------------------------------------------------------- restitution
def test_restitution_defaults(made):
    cal = pr.damping_for_restitution("neonate")             # 0.30 m, dt 1e-4, e 0.75, K by curve_lsq
    assert cal.params["lateralFriction"] == 0.5 and [e.lateral_friction for e in made] == [0.5, 0.5]
    assert cal.heights_m == [0.3] and cal.timestep_s == 1e-4 and cal.extra["target_restitution"] == 0.75
    assert cal.extra["stiffness_criterion"] == "curve_lsq" and cal.converged
    assert abs(cal.extra["achieved_restitution"] - 0.75) < 1e-3                     # documented tol
    assert cal.params["contactStiffness"] == pytest.approx(pf.calibrate("neonate").contact_stiffness, rel=1e-12)
    peak = pr.damping_for_restitution("neonate", 0.3, DT, 0.75, criterion="peak_accel", surface="hard_foam")
    assert peak.extra["stiffness_criterion"] == "peak_accel" and peak.converged
    s = registry.drop("neonate", "hard_foam", 0.3, settings=EngineSettings(timestep_s=DT))
    got = _errors(pb_drop(s.mass_kg, s.head.radius_m, 0.3, DT, K=peak.params["contactStiffness"]), _ode(s))
    assert abs(got["peak_accel_g"]) < 0.02                          # K fitted on the peak, on hard foam
    damped = _errors(pb_drop(s.mass_kg, s.head.radius_m, 0.3, DT, K=peak.params["contactStiffness"],
                             C=peak.params["contactDamping"]), _ode(s))
    assert peak.achieved[0]["peak_accel_err_pct"] == pytest.approx(damped["peak_accel_g"], abs=1e-3)  # vs foam Hertz
    # own exit-speed interpolation vs the engine's: gravity over a step, g dt / v0 ~ 4e-4
    assert abs(_own_rebound(_sim(s, peak.params["contactStiffness"], peak.params["contactDamping"]), s) - 0.75) < 2e-3


def test_restitution_bracket_reaches_down_to_zero_damping():
    """e = 0.9755 at K = 2e4, just below the undamped 0.9758: the closed form (which takes the
    numerical damping as K dt) overestimates C, the root lies below the first bracket's lower end,
    so the bracket must start at C = 0."""
    cal = pr.damping_for_restitution("aprica", 0.376, DT, 0.9755, contact_stiffness=2e4)
    assert cal.converged and abs(cal.extra["achieved_restitution"] - 0.9755) < 1e-3
    assert 0 < cal.params["contactDamping"] < cal.extra["closed_form_guess_C"] / 1.5


def test_restitution_above_the_undamped_one_is_refused():
    s = _scene("neonate", 0.3)
    with pytest.raises(ValueError) as ei:
        pr.damping_for_restitution("neonate", 0.3, DT, 0.99999, contact_stiffness=2e4)
    m = re.fullmatch(r"with contactDamping 0 the restitution is already (0\.\d{4}) < 0\.99999 "
                     r"\(numerical damping K dt\); reduce the timestep", str(ei.value))
    assert m, str(ei.value)
    tr = _sim(s, 2e4)           # undamped rebound from the trajectory: exit speed over impact speed
    assert float(m.group(1)) == pytest.approx(pf.errors_vs_hertz(tr, s)["rebound_velocity_ratio"], abs=5e-5)


def test_restitution_bracket_grows_past_a_low_guess():
    """e = 0.2 at K = 1e5: the damped-oscillator C is ~1.5x too small (the unilateral contact
    separates early), so the root lies beyond the first bracket, which must grow to reach it."""
    cal = pr.damping_for_restitution("neonate", 0.3, DT, 0.2, contact_stiffness=1e5)
    s = _scene("neonate", 0.3)
    le = math.log(0.2)
    C0 = 2 * (-le / math.sqrt(math.pi ** 2 + le ** 2)) * math.sqrt(1e5 * s.mass_kg) - 1e5 * DT
    assert cal.extra["closed_form_guess_C"] == pytest.approx(C0, rel=1e-12)
    assert cal.converged and cal.message == "bracketed Brent root on the rebound velocity ratio"
    assert abs(cal.extra["achieved_restitution"] - 0.2) < 1e-3               # documented tol
    assert cal.params["contactDamping"] > 1.5 * C0 and cal.evaluations <= 25
    row = pf.errors_vs_hertz(_sim(s, 1e5, cal.params["contactDamping"]), s)  # re-simulated: same rebound
    assert row["rebound_velocity_ratio"] == pytest.approx(cal.extra["achieved_restitution"], abs=1e-9)


# ------------------------------------------------------------- dissipative (Hunt-Crossley) targets
def _hc_ode(s, alpha):
    """peak (g), pulse (ms), compression (mm), rebound ratio of m x'' = m g - k x^1.5 (1 + alpha x')."""
    m, k = s.mass_kg, s.stiffness_N_per_m1p5

    def force(x, u):
        return k * max(x, 0.0) ** 1.5 * (1 + alpha * u)

    def end(t, y):
        return y[0]
    end.terminal, end.direction = True, -1
    sol = solve_ivp(lambda t, y: [y[1], G - force(y[0], y[1]) / m], (0, 1.0), [0.0, s.v0_mps], method="DOP853",
                    rtol=1e-12, atol=[1e-15, 1e-12], events=[end], dense_output=True)
    tau = float(sol.t_events[0][-1])
    t = np.linspace(0, tau, 20001)
    x, u = sol.sol(t)
    F = np.array([force(a, b) for a, b in zip(x, u)])
    return {"peak_accel_g": F.max() / m / G, "pulse_width_ms": tau * 1e3, "max_compression_mm": x.max() * 1e3,
            "rebound": -float(sol.y_events[0][-1][1]) / s.v0_mps}


def _own_rebound(tr, s):
    """Exit speed (linear in the step that crosses x = 0 outwards) over the impact speed."""
    i = np.flatnonzero(tr.x_m > 0)[-1]
    f = tr.x_m[i] / (tr.x_m[i] - tr.x_m[i + 1])
    return -(tr.v_mps[i] + f * (tr.v_mps[i + 1] - tr.v_mps[i])) / s.v0_mps


DISS_KEYS = {"height_m", *ERR, "rebound_velocity_ratio", "reference_restitution", "restitution_err",
             "damping_alpha_s_per_m"}


def test_documented_dissipative_tolerances_and_defaults():
    import inspect
    assert (pr.RESTITUTION_TOL, pr.TOL_DISSIPATIVE_PCT, pr.W_RESTITUTION) == (0.02, 2.0, 10.0)
    assert inspect.signature(pr.calibrate_dissipative).parameters["max_evaluations"].default == 60
    assert inspect.signature(pr.damping_for_restitution).parameters["tol"].default == 1e-3


def test_dissipative_reference_is_the_hunt_crossley_ode():
    s = _scene("neonate", 0.3)
    tr, mh = pr.dissipative_reference(s, 0.6, "hunt_crossley")
    alpha = 3 * (1 - 0.6) / (2 * s.v0_mps)                                 # Hunt & Crossley 1975
    assert tr.info["dissipation"]["damping_alpha_s_per_m"] == pytest.approx(alpha, rel=1e-12)
    want = _hc_ode(s, alpha)
    for q in ("peak_accel_g", "pulse_width_ms", "max_compression_mm"):   # dense ODE vs the engine's events
        assert mh[q] == pytest.approx(want[q], rel=1e-6), q
    assert mh["rebound_velocity_ratio"] == pytest.approx(want["rebound"], rel=1e-8)
    assert pr.dissipative_reference(s, 0.6, "hunt_crossley")[0] is tr                      # cached
    tr2, mh2 = pr.dissipative_reference(s, 0.6)                       # default "exact": e achieved exactly
    assert mh2["rebound_velocity_ratio"] == pytest.approx(0.6, abs=1e-9)
    assert _hc_ode(s, tr2.info["dissipation"]["damping_alpha_s_per_m"])["rebound"] == pytest.approx(0.6, abs=1e-8)


def test_errors_vs_dissipative_row_against_the_tests_own_measurements():
    s = _scene("neonate", 0.3)
    tr = _sim(s, 2e4, 15.0)
    row = pr.errors_vs_dissipative(tr, s, 0.6, "hunt_crossley")
    assert set(row) == DISS_KEYS and row["height_m"] == 0.3
    alpha = 3 * (1 - 0.6) / (2 * s.v0_mps)
    want = _hc_ode(s, alpha)
    got = _measure(np.concatenate([[-DT], tr.t_s]), np.concatenate([[-s.v0_mps * DT], tr.x_m]),
                   np.concatenate([[0.0], tr.force_N]), s.mass_kg)
    for q, e in _errors(got, {q: want[q] for q in got}).items():
        key = q.replace("_g", "").replace("_ms", "").replace("_mm", "") + "_err_pct"
        assert row[key] == pytest.approx(e, abs=0.5 if q == "pulse_width_ms" else 1e-3), q   # pulse: crossings
    assert row["reference_restitution"] == pytest.approx(want["rebound"], rel=1e-8)
    assert row["rebound_velocity_ratio"] == pytest.approx(_own_rebound(tr, s), abs=2e-3)    # gravity over a step
    assert row["restitution_err"] == pytest.approx(row["rebound_velocity_ratio"] - want["rebound"], abs=1e-8)
    assert row["damping_alpha_s_per_m"] == pytest.approx(alpha, rel=1e-12)
    assert 0 < row["curve_rms_pct"] < 100


def test_diss_ok_thresholds_are_inclusive_and_ignore_the_curve():
    def r(pk=0.0, pw=0.0, mc=0.0, re=0.0):
        return {"peak_accel_err_pct": pk, "pulse_width_err_pct": pw, "max_compression_err_pct": mc,
                "curve_rms_pct": 50.0, "restitution_err": re}
    assert pr._diss_ok([r(pk=-2.0, re=0.02)]) == (True, 2.0, 0.02)
    assert pr._diss_ok([r(pw=1.0), r(mc=-2.01)]) == (False, 2.01, 0.0)
    assert pr._diss_ok([r(re=-0.021), r(pk=0.5)]) == (False, 0.5, 0.021)


@pytest.fixture(scope="module")
def diss_fit():
    """calibrate_dissipative on neonate 0.3 m, e 0.75 (exact), every drop recorded."""
    mp = pytest.MonkeyPatch()
    made = _record_engines(mp)
    try:
        res = pr.calibrate_dissipative(_scene("neonate", 0.3), 0.75)
    finally:
        mp.undo()
    return res, made


def test_calibrate_dissipative_start_and_record(diss_fit):
    res, made = diss_fit
    s = _scene("neonate", 0.3)
    k = _linear_k(s)
    K0 = math.sqrt(k["peak_accel"] * k["pulse_width"])           # elastic curve_lsq closed form
    le = math.log(0.75)
    C0 = 2 * (-le / math.sqrt(math.pi ** 2 + le ** 2)) * math.sqrt(K0 * s.mass_kg) - K0 * DT
    (eng,) = made
    assert eng.runs[0][:2] == (pytest.approx(K0, rel=1e-5), pytest.approx(C0, rel=1e-5)) and eng._cid is None
    assert set(res) == {"height_m", "v0_mps", "contactStiffness", "contactDamping", "converged", "simulations",
                        "message"} | DISS_KEYS
    assert res["height_m"] == 0.3 and res["v0_mps"] == pytest.approx(math.sqrt(2 * G * 0.3), rel=1e-12)
    assert res["simulations"] == len(eng.runs) <= 60                     # default budget 60
    K, C = res["contactStiffness"], res["contactDamping"]
    assert (K, C) in [(pytest.approx(a, rel=1e-12), pytest.approx(b, rel=1e-12)) for a, b, _ in eng.runs]
    # the test's own drop at (K, C) against its own Hunt-Crossley ODE
    tr = _sim(s, K, C)
    alpha = pr.dissipative_reference(s, 0.75)[0].info["dissipation"]["damping_alpha_s_per_m"]
    want = _hc_ode(s, alpha)
    assert want["rebound"] == pytest.approx(0.75, abs=1e-8)              # the "exact" alpha, checked by the ODE
    assert abs(_own_rebound(tr, s) - 0.75) < 0.02                        # RESTITUTION_TOL met (weight 10)
    peak = tr.force_N.max() / s.mass_kg / G / want["peak_accel_g"] * 100 - 100
    assert res["peak_accel_err_pct"] == pytest.approx(peak, abs=1e-3)
    # a linear spring misses the Hunt-Crossley peak by > 2 %: not converged, and the message says why
    worst = max(abs(res[q]) for q in ERR[:3])
    assert not res["converged"] and worst > 2.0
    m = re.fullmatch(r"least_squares: .*; worst \|err\| (\d+\.\d{3}) % \(tol 2\.0 %\), \|restitution err\| "
                     r"(\d\.\d{4}) \(tol 0\.02\)", res["message"])
    assert m and float(m.group(1)) == pytest.approx(worst, abs=6e-4)
    assert float(m.group(2)) == pytest.approx(abs(res["restitution_err"]), abs=6e-5)


def test_calibrate_dissipative_budget(monkeypatch):
    res = pr.calibrate_dissipative(_scene("neonate", 0.3), 0.75, max_evaluations=3)
    assert res["simulations"] == 3 and not res["converged"]
    assert res["message"].startswith("evaluation budget 3 exhausted; best point so far; worst |err| ")
    # e = 0.98: 2 zeta sqrt(K m) < K dt, so the start is the floor C = 1e-3 (ln C must exist)
    made = _record_engines(monkeypatch)
    pr.calibrate_dissipative(_scene("neonate", 0.3), 0.98, max_evaluations=1)
    assert made[0].runs[0][1] == pytest.approx(1e-3, rel=1e-9)


def test_dissipative_law_one_height_and_its_engine():
    s = _scene("neonate", 0.3)
    law = pr.dissipative_law(s, [0.3], DT, 0.75)
    (f,) = law["fits"]
    assert law["simulations"] == f["simulations"] and law["converged"] == f["converged"]
    for name, key in (("stiffness", "contactStiffness"), ("damping", "contactDamping")):
        L = law[name]
        assert L["p"] == 0.0 and L["c"] == pytest.approx(f[key], rel=1e-12) and L["max_law_deviation_pct"] < 1e-9
        assert L["law"] == f"{key} = {L['c']:.6g} * v0^0.0000 (v0 in m/s)"
    eng = pr._DissipativeLinearPybullet({"stiffness": {"c": 3e4, "p": 0.4}, "damping": {"c": 10.0, "p": 0.2}})
    try:
        assert eng.name == "pybullet" and eng.engine.contact_stiffness == 3e4
        info = eng.simulate(_scene("neonate", 0.6)).info
        v = math.sqrt(2 * G * 0.6)
        assert info["contactStiffness"] == pytest.approx(3e4 * v ** 0.4, rel=1e-12)
        assert info["contactDamping"] == pytest.approx(10.0 * v ** 0.2, rel=1e-12)
    finally:
        eng.engine.close()


def test_hunt_crossley_schedule_values_and_floor():
    from hertz_head_drop.engines.pybullet.drop import hertz_schedule
    k, m = 177905.2, 0.534
    sch = ps.hunt_crossley_schedule(k, m, 0.25)
    base = hertz_schedule(k, m, 9.81)
    for x, u in ((2e-3, 1.5), (8e-3, -1.0), (1e-8, 2.4)):
        assert sch(x, u, DT) == pytest.approx(base(x, u, DT) * (1 + 0.25 * u), rel=1e-12)
    assert sch(5e-3, -10.0, DT) == pytest.approx(base(5e-3, -10.0, DT) * 1e-9, rel=1e-12)   # 1 + alpha u < 0
    assert sch.__name__ == "hunt_crossley_schedule(k=177905, alpha=0.25)"
    moon = ps.hunt_crossley_schedule(k, m, 0.25, g=1.62)
    assert moon(5e-3, 1.0, DT) == pytest.approx(hertz_schedule(k, m, 1.62)(5e-3, 1.0, DT) * 1.25, rel=1e-12)


def test_tuned_dissipative_scheduled_record_and_engine():
    s = _scene("neonate", 0.3)
    eng, params = pt.tuned_dissipative([s], DT, 0.75, "hunt_crossley", scheduled_mode=True)
    try:
        assert isinstance(eng, ps.DissipativeScheduledPybullet) and eng.name == "pybullet_scheduled"
        alpha = 3 * (1 - 0.75) / (2 * s.v0_mps)
        assert eng.alpha(s) == pytest.approx(alpha, rel=1e-12)
        (row,) = params.pop("achieved")
        assert params == {"subject": "neonate", "surface": "aluminium", "timestep_s": DT, "mass_kg": 0.534,
                          "contact_stiffness_N_per_m1.5": s.stiffness_N_per_m1p5,
                          "restitution": {"target": 0.75, "damping_formula": "hunt_crossley", "alpha_mode": "per_speed",
                                          "alpha": "alpha re-derived per impact speed: e = 0.75 is the target by "
                                                   "construction at every height"},
                          "engine": "pybullet_scheduled", "mode": "scheduled",
                          "schedule": "contactStiffness = K_hertz (1 + alpha u) each step, contactDamping 0",
                          "converged": True, "simulations": 1, "worst_err_pct": params["worst_err_pct"],
                          "worst_restitution_err": params["worst_restitution_err"]}
        tr = eng.simulate(s)
        assert tr.info["schedule"] == f"hunt_crossley_schedule(k={s.stiffness_N_per_m1p5:g}, alpha={alpha:g})"
        want = _hc_ode(s, alpha)
        got = _measure(np.concatenate([[-DT], tr.t_s]), np.concatenate([[-s.v0_mps * DT], tr.x_m]),
                       np.concatenate([[0.0], tr.force_N]), s.mass_kg)
        err = _errors(got, {q: want[q] for q in got})
        # the 2 % claim, measured by the test (pulse crossings interpolated: +0.5 pp)
        assert abs(err["peak_accel_g"]) <= 2.0 and abs(err["max_compression_mm"]) <= 2.0
        assert abs(err["pulse_width_ms"]) <= 2.5
        assert abs(_own_rebound(tr, s) - want["rebound"]) <= 0.02
        worst = max(abs(row[q]) for q in ERR[:3])
        assert params["worst_err_pct"] == round(worst, 3) and params["worst_err_pct"] == pytest.approx(
            max(abs(err["peak_accel_g"]), abs(err["max_compression_mm"])), abs=0.5)
        assert params["worst_restitution_err"] == round(abs(row["restitution_err"]), 4) > 0
        # on the Moon: the schedule is built with the scene's gravity (exactly the hand-built one's drop)
        moon = s.with_(gravity_mps2=1.62)
        a_moon = eng.alpha(moon)
        with PybulletEngine(schedule=ps.hunt_crossley_schedule(s.stiffness_N_per_m1p5, 0.534, a_moon, g=1.62)) as ref:
            np.testing.assert_array_equal(eng.simulate(moon).x_m, ref.simulate(moon).x_m)
    finally:
        eng.engine.close()


def test_tuned_dissipative_speed_law_record():
    a, b, c6 = _scene("neonate", 0.15), _scene("neonate", 2.0), _scene("neonate", 0.6)
    eng, params = pt.tuned_dissipative([b, a, c6], DT, 0.75, "hunt_crossley")
    try:
        law = eng.law
        fits = params["achieved"]
        assert fits is law["fits"] and [f["height_m"] for f in fits] == [0.15, 0.6, 2.0]
        assert (params["engine"], params["mode"], params["restitution"]) == (
            "pybullet", "speed_law", {"target": 0.75, "damping_formula": "hunt_crossley", "alpha_mode": "per_speed",
                                      "alpha": "alpha re-derived per impact speed: e = 0.75 is the target by "
                                               "construction at every height"})
        for f in fits:                                          # fitted to the Hunt-Crossley 1975 alpha
            assert f["damping_alpha_s_per_m"] == pytest.approx(3 * 0.25 / (2 * f["v0_mps"]), rel=1e-12)
        assert params["subject"] == "neonate" and params["timestep_s"] == DT and params["mass_kg"] == 0.534
        for name, key in (("stiffness", "contactStiffness"), ("damping", "contactDamping")):
            c, p = law[name]["c"], law[name]["p"]
            assert params[key] == f"{key} = {c:.6g} * v0^{p:.4f} (v0 in m/s)"
            v = np.array([f["v0_mps"] for f in fits])
            y = np.array([f[key] for f in fits])
            pp, lc = np.polyfit(np.log(v), np.log(y), 1)                 # the test's own log-log fit
            assert (p, c) == (pytest.approx(pp, rel=1e-9), pytest.approx(math.exp(lc), rel=1e-9))
            dev = 100 * np.max(np.abs(c * v ** p / y - 1))
            assert law[name]["max_law_deviation_pct"] == pytest.approx(dev, rel=1e-9) and dev > 1e-3
        worst = max(abs(f[q]) for f in fits for q in ERR[:3])
        worst_e = max(abs(f["restitution_err"]) for f in fits)
        assert params["worst_err_pct"] == round(worst, 3) and params["worst_restitution_err"] == round(worst_e, 4)
        assert params["converged"] is (worst <= 2.0 and worst_e <= 0.02)
        assert params["simulations"] == sum(f["simulations"] for f in fits)
        for s in (a, b, c6):
            info = eng.simulate(s).info
            assert info["contactStiffness"] == pytest.approx(law["stiffness"]["c"] * s.v0_mps ** law["stiffness"]["p"],
                                                             rel=1e-12)
    finally:
        eng.engine.close()
    _, one = pt.tuned_dissipative([a], DT, 0.75)
    assert one["mode"] == "single_height"


# ---------------------------------------------------------------- budgets, failing engines, defaults
@pytest.mark.parametrize("call", [
    lambda n: pf.calibrate("neonate", (0.3,), DT, max_evaluations=n),
    lambda n: pr.damping_for_restitution("neonate", 0.3, DT, 0.75, contact_stiffness=2e4, max_evaluations=n),
    lambda n: pr.calibrate_dissipative(_scene("neonate", 0.3), 0.75, max_evaluations=n),
])
@pytest.mark.parametrize("n", [0, -3, 2.5])
def test_a_budget_below_one_evaluation_is_refused(call, n):
    with pytest.raises(ValueError) as e:
        call(n)
    assert str(e.value) == f"max_evaluations must be an integer >= 1, got {n!r}; the default is 25"


class _AlwaysFails(PybulletEngine):
    def simulate(self, scene):
        from hertz_head_drop.engines.base import EngineError
        raise EngineError("the head tunnelled through the plane")


def test_a_fit_whose_first_drop_fails_raises_the_engine_error():
    """Nothing was measured, so there is no best point to return: the engine's own error."""
    from hertz_head_drop.engines.base import EngineError
    eng = _AlwaysFails()
    try:
        for criterion in ("peak_accel", "curve_lsq"):
            with pytest.raises(EngineError, match="tunnelled"):
                pf.calibrate("neonate", (0.3,), DT, criterion, engine=eng)
    finally:
        eng.close()


def test_scheduled_names_a_callable_without_a_name():
    class Schedule:                      # a callable object: no __name__
        def __call__(self, x_m, u_mps, dt_s):
            return 1.5 * 177905.2 * math.sqrt(max(x_m, 1e-7))
    cal = ps.scheduled("neonate", (0.3,), DT, Schedule())
    assert cal.params["schedule"] == "callable"


def test_law_and_tradeoff_fit_without_damping_by_default():
    """Documented default contactDamping 0: the law's K at 0.3 m is the single-height curve_lsq fit
    with C = 0 (the same deterministic drops), and the trade-off rows report C = 0 and its K."""
    law = psl.stiffness_law("neonate", (0.3, 0.6), DT)
    undamped = pf.calibrate("neonate", (0.3,), DT, "curve_lsq", 0.0)
    assert law["fits"][0]["contactStiffness"] == undamped.contact_stiffness
    df = pf.tradeoff("neonate", criteria=("curve_lsq",))
    assert df.contactDamping.tolist() == [0.0] and df.contactStiffness.tolist() == [undamped.contact_stiffness]


def test_tuned_dissipative_two_heights_is_a_speed_law():
    eng, params = pt.tuned_dissipative([_scene("neonate", 0.15), _scene("neonate", 0.3)], DT, 0.75)
    try:
        assert params["mode"] == "speed_law" and [f["height_m"] for f in params["achieved"]] == [0.15, 0.3]
    finally:
        eng.engine.close()


def test_restitution_budget_returns_the_drop_closest_to_the_target(monkeypatch):
    """Out of budget, the damping returned is the one of the drops run whose rebound ratio (measured
    here by the test's own exit-speed interpolation) is closest to the target; with K given, every
    evaluation is one drop."""
    made = _record_engines(monkeypatch)
    s = _scene("aprica", 0.376)
    cal = pr.damping_for_restitution("aprica", 0.376, DT, 0.75, contact_stiffness=1.2e5, max_evaluations=3)
    runs = made[0].runs
    assert cal.simulations == cal.evaluations == len(runs) == 3 and not cal.converged
    own = {C: _own_rebound(_sim(s, K, C), s) for K, C, _ in runs}
    closest = min(own, key=lambda C: abs(own[C] - 0.75))
    assert cal.params["contactDamping"] == closest and closest != min(own)
    given = pr.damping_for_restitution("aprica", 0.376, DT, 0.75, contact_stiffness=1.2e5)
    assert given.simulations == given.evaluations                    # no stiffness fit before it


def test_dissipative_fit_whose_runs_all_fail_is_not_converged(monkeypatch):
    """Every drop raises (e.g. a tunnelling head): the residuals are the unit penalty, the fit
    stays at its start and says so."""
    from hertz_head_drop.engines.base import EngineError

    def fail(self, scene, K, C):
        self.simulations += 1
        raise EngineError("tunnelled")
    monkeypatch.setattr(pf._Counter, "run", fail)
    res = pr.calibrate_dissipative(_scene("neonate", 0.3), 0.75, max_evaluations=6)
    assert res["converged"] is False and res["simulations"] >= 1
    assert "worst |err| inf % (tol 2.0 %), |restitution err| inf (tol 0.02)" in res["message"]
    assert "peak_accel_err_pct" not in res                     # no measured row to report


def test_budget_exhausted_is_reported_as_false_not_just_falsy(monkeypatch, spy):
    """converged is a bool in every record (it is written to JSON and compared with `is`)."""
    cal = pf.calibrate("neonate", [0.3], DT, "peak_accel", max_evaluations=1, engine=spy)
    assert cal.converged is False and cal.message.startswith("evaluation budget of 1 exhausted")
