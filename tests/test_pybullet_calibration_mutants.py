"""The PyBullet calibration modules issue 24 split out of fit.py (restitution, scheduled, fit's
root finder), against values the test sets itself: survivors of the core set's re-run of
2026-12-18 (issue 27; docs/development.md).

Independent values: stub evaluators whose rebound ratio or criterion error the test writes by
hand (a line, an exponential, a step), so the bracket, the root and the "converged" flag are
known without PyBullet; the tests' own Hunt-Crossley ODE (``tests.helpers.hunt_crossley_ode``)
for the default damping formula; a re-simulated drop for the row a budget-limited fit reports.
"""
from __future__ import annotations

import math

import numpy as np
import pytest

from tests.helpers import hunt_crossley_ode, require
from tests.test_claims_engines import DT, _scene

require("pybullet")

from hertz_head_drop.engines.pybullet import fit as pf  # noqa: E402
from hertz_head_drop.engines.pybullet import restitution as pr  # noqa: E402
from hertz_head_drop.engines.pybullet import scheduled as ps  # noqa: E402
from hertz_head_drop.engines.pybullet.drop import PybulletEngine  # noqa: E402

ROW = {"height_m": 0.3, "peak_accel_err_pct": 1.0, "pulse_width_err_pct": -1.0, "max_compression_err_pct": 0.5,
       "curve_rms_pct": 2.0}


class _Rebounds:
    """A stand-in for restitution._DampingRuns: e(C) written by the test, every C asked recorded."""

    def __init__(self, e_of_C):
        self.e_of_C, self.asked, self.cache = e_of_C, [], {}

    def __call__(self, C):
        C = max(float(C), 0.0)
        self.asked.append(C)
        self.cache.setdefault(C, {**ROW, "rebound_velocity_ratio": self.e_of_C(C)})
        return self.cache[C]


def _first_distinct(xs, n):
    out = []
    for x in xs:
        if x not in out:
            out.append(x)
    return out[:n]


# ------------------------------------------------------------------- the damping root's bracket
def test_damping_bracket_starts_at_the_closed_form_over_and_times_one_and_a_half():
    """e(C) = exp(-C), target 0.5 (root ln 2): from C0 = 0.6 the drops asked are C = 0 (the
    undamped check), then 1.5 C0 and C0 / 1.5, the documented first bracket, then Brent."""
    ev = _Rebounds(lambda C: math.exp(-C))
    undamped, C, converged, msg = pr._damping_root(ev, 0.5, 0.6, 50, 1e-3)
    assert _first_distinct(ev.asked, 3) == [0.0, pytest.approx(0.9, rel=1e-15), pytest.approx(0.4, rel=1e-15)]
    assert undamped["rebound_velocity_ratio"] == 1.0
    assert C == pytest.approx(math.log(2), abs=1e-6) and converged
    assert msg == "bracketed Brent root on the rebound velocity ratio"


def test_damping_bracket_from_a_zero_guess_is_zero_to_one():
    """C0 = 0 (the closed form floors at 0): the first bracket is [0, 1]; here it must double
    twice (root ln 4 = 1.386 for e = exp(-C), target 0.25)."""
    ev = _Rebounds(lambda C: math.exp(-C))
    _, C, converged, _ = pr._damping_root(ev, 0.25, 0.0, 50, 1e-3)
    assert _first_distinct(ev.asked, 3) == [0.0, 1.0, 2.0]
    assert C == pytest.approx(math.log(4), abs=1e-6) and converged


def test_a_target_equal_to_the_undamped_restitution_needs_no_damping():
    """The refusal is for a target *above* what C = 0 gives; at equality the answer is C = 0."""
    ev = _Rebounds(lambda C: 0.9 - 0.1 * C)
    _, C, converged, _ = pr._damping_root(ev, 0.9, 1.0, 50, 1e-3)
    assert C == 0.0 and converged
    with pytest.raises(ValueError, match=r"already 0\.9000 < 0\.9000001"):
        pr._damping_root(_Rebounds(lambda C: 0.9 - 0.1 * C), 0.9000001, 1.0, 50, 1e-3)


@pytest.mark.parametrize("jump, want", [(0.15, False), (4e-4, True)])
def test_restitution_converged_only_within_the_documented_tolerance(monkeypatch, jump, want):
    """A rebound ratio with a jump at C = 1 (e = 0.75 +- jump/2): Brent stops at the jump, where
    |e - target| = jump / 2. "converged" must mean that distance is below tol = 1e-3 (default)."""
    made = []

    def runs(runner, scene, K, max_evaluations):
        made.append(_Rebounds(lambda C: 0.75 + (jump / 2 if C < 1.0 else -jump / 2)))
        return made[-1]
    monkeypatch.setattr(pr, "_DampingRuns", runs)
    monkeypatch.setattr(pr, "damped_oscillator_damping", lambda K, m, e, dt: 0.8)
    cal = pr.damping_for_restitution("neonate", 0.3, DT, 0.75, contact_stiffness=2e4)
    assert cal.params["contactDamping"] == pytest.approx(1.0, abs=1e-6)
    assert abs(cal.extra["achieved_restitution"] - 0.75) == pytest.approx(jump / 2, rel=1e-9)
    assert cal.converged is want
    assert isinstance(cal.wall_s, float) and 0 < cal.wall_s < 60
    assert cal.evaluations == len(made[0].cache)


# ------------------------------------------------------------------- calibrate_dissipative
def test_a_budget_limited_dissipative_fit_reports_its_best_drop():
    """Out of budget (3 drops: the start and its two Jacobian neighbours), the (K, C) returned is one
    that ran, and the row reported is that drop's, re-simulated here."""
    s = _scene("neonate", 0.3)
    res = pr.calibrate_dissipative(s, 0.75, max_evaluations=3)
    assert res["simulations"] == 3 and res["converged"] is False
    with PybulletEngine(contact_stiffness=res["contactStiffness"], contact_damping=res["contactDamping"]) as e:
        again = pr.errors_vs_dissipative(e.simulate(s), s, 0.75)
    for k in ("peak_accel_err_pct", "pulse_width_err_pct", "max_compression_err_pct", "restitution_err"):
        assert res[k] == pytest.approx(again[k], abs=1e-9), k
    worst = max(abs(again[k]) for k in ("peak_accel_err_pct", "pulse_width_err_pct", "max_compression_err_pct"))
    assert f"worst |err| {worst:.3f} % (tol 2.0 %)" in res["message"]


# ------------------------------------------------------------------- the scheduled HC engine
def test_scheduled_hunt_crossley_default_formula_is_the_exact_alpha():
    """DissipativeScheduledPybullet(e) defaults to the "exact" formula: its alpha, put in the tests'
    own Hunt-Crossley ODE (gravity kept), rebounds at e."""
    s = _scene("neonate", 0.3)
    eng = ps.DissipativeScheduledPybullet(0.75)
    assert (eng.damping_formula, eng.alpha_mode, eng.alpha_v0_mps) == ("exact", "per_speed", None)
    alpha = eng.alpha(s)
    ode = hunt_crossley_ode(s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps, alpha)
    assert ode["e"] == pytest.approx(0.75, abs=1e-6)


# ------------------------------------------------------------------- fit's root finder
def _step_errors(jump_pct, at_lk=-0.03):
    """An evaluator whose peak error is +jump/2 % above ln K = at_lk and -jump/2 % below it (a criterion
    that jumps, as a pulse width quantised by the timestep does): no K meets ROOT_FTOL."""
    calls = []

    def evaluate(lk):
        calls.append(lk)
        if len(calls) > 200:                        # a budget, as the fit's own evaluator has
            raise pf._BudgetExhausted()
        return [{"peak_accel_err_pct": jump_pct / 2 if lk > at_lk else -jump_pct / 2}]
    return evaluate


@pytest.mark.parametrize("jump_pct, want", [(1.0, False), (0.1, True)])
def test_root_stopped_on_the_K_tolerance_is_converged_within_ten_root_tolerances(jump_pct, want):
    """Brent ends on xtol at the jump: converged iff |error| < 10 ROOT_FTOL (0.1 %), and the message
    says the stop was on the K tolerance, not on the criterion."""
    lk, converged, msg = pf._fit_root(_step_errors(jump_pct), "peak_accel", 0.0, 100)
    assert lk == pytest.approx(-0.03, abs=1e-8)
    assert converged is want
    assert msg == "bracketed Brent root (stopped on the K tolerance)"
    assert 10 * pf.ROOT_FTOL * 100 == pytest.approx(0.1, rel=1e-12) and np.isfinite(lk)


# ------------------------------------------------------- unseen sample (offset 2) of 2026-12-18
def _power_law_errors(at_lk, expo=0.5):
    """Peak error (%) of a linear oscillator whose peak scales as K^expo, exact at ln K = at_lk."""
    def evaluate(lk):
        return [{"peak_accel_err_pct": 100.0 * (math.exp(expo * (lk - at_lk)) - 1.0)}]
    return evaluate


def test_root_fit_from_a_peak_far_below_steps_up_by_factors_of_four():
    """A start whose peak is < 10 % of the target (ln K 10 below: peak exp(-5) = 0.7 % of it): the
    step is ln 4 upwards (peak ~ sqrt(K)), not a log1p of -0.99; the root is then found."""
    seen = []
    ev = _power_law_errors(0.0)

    def evaluate(lk):
        seen.append(lk)
        if len(seen) > 50:                           # the fit's own budget: a wrong-way step never ends
            raise pf._BudgetExhausted()
        return ev(lk)
    with pytest.raises(pf._Done) as done:            # the criterion met within ROOT_FTOL ends the fit
        pf._fit_root(evaluate, "peak_accel", -10.0, 100)
    assert seen[1] - seen[0] == pytest.approx(math.log(4.0), rel=1e-12)
    assert float(done.value.args[0]) == pytest.approx(0.0, abs=4e-4)     # |err| < 0.01 % <=> |ln K| < 2e-4


def test_the_dissipative_fit_budget_defaults_to_sixty(monkeypatch):
    """calibrate_dissipative's default budget is 60 evaluations: the number it checks and gives its rows
    (observed through the budget check; a signature default can be shadowed by a wrapper)."""
    asked = []

    def budget(n):
        asked.append(n)
        raise pf._BudgetExhausted()
    monkeypatch.setattr(pr, "_check_budget", budget)
    with pytest.raises(pf._BudgetExhausted):
        pr.calibrate_dissipative(_scene("neonate", 0.3), 0.75)
    assert asked == [60]
