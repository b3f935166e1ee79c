"""Mutation-found gaps in engines/hertz/dissipative.py (issue 27 item 1): the public functions'
defaults (g = 9.81, damping formula "exact", the note's fix text), the input checks' messages, the
state outside [0, t_sep], a scene with another gravity, and the formula note's numbers. Oracle: the
test's own scipy ODE of m x'' = m g - k x^1.5 (1 + alpha xdot) and its own root of e(alpha) = e."""
from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from scipy import optimize
from scipy.integrate import solve_ivp

from hertz_head_drop.engines.hertz import dissipative as D
from hertz_head_drop.scenes import registry

M, K, V0 = 1.2, 4.0e5, 2.4          # kg, N/m^1.5, m/s: a 9-month head dropped about 0.3 m


def _ode(m, k, v0, alpha, g):
    """(restitution, peak force N) of the test's own integration, contact ending at x = 0 or force = 0."""
    rhs = lambda t, y: [y[1], g - k / m * max(y[0], 0.0) ** 1.5 * (1 + alpha * y[1])]  # noqa: E731
    out = lambda t, y: y[0] if t > 0 else 1.0  # noqa: E731
    out.terminal, out.direction = True, -1
    stick = lambda t, y: 1 + alpha * y[1]  # noqa: E731
    stick.terminal, stick.direction = True, -1
    s = solve_ivp(rhs, (0, 1.0), [0.0, v0], events=[out, stick], rtol=1e-12, atol=[1e-15, 1e-13], method="DOP853",
                  dense_output=True, max_step=1e-4)
    x, v = s.sol(np.linspace(0.0, s.t[-1], 200001))
    return -s.y[1, -1] / v0, float(np.max(k * np.clip(x, 0, None) ** 1.5 * (1 + alpha * v)))


def _alpha_for_e(m, k, v0, e, g):
    return optimize.brentq(lambda a: _ode(m, k, v0, a, g)[0] - e, 0.0, 5.0 * (1 - e) / v0, xtol=1e-12)


def test_the_default_gravity_is_9_81():
    alpha = 1.5 * (1 - 0.7) / V0
    e_ode, f_ode = _ode(M, K, V0, alpha, 9.81)
    assert D.restitution_of(M, K, V0, alpha) == pytest.approx(e_ode, rel=1e-8)
    assert D.solve(M, K, V0, alpha).peak_force_N == pytest.approx(f_ode, rel=1e-8)   # the ODE's dense output on 2e5 samples
    a = D.exact_alpha(M, K, V0, 0.7)
    assert _ode(M, K, V0, a, 9.81)[0] == pytest.approx(0.7, abs=1e-8)
    assert D.alpha_for(M, K, V0, 0.7) == pytest.approx(a, rel=1e-12)       # the default formula is exact


def test_the_engine_default_formula_is_the_exact_root():
    s = registry.drop("9mo", "aluminium", 0.3)
    want = _alpha_for_e(s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps, 0.7, s.gravity_mps2)
    assert D.DissipativeHertzEngine(restitution=0.7).alpha(s) == pytest.approx(want, rel=1e-7)


def test_formula_restitutions_use_the_scenes_own_gravity():
    moon = dataclasses.replace(registry.drop("9mo", "aluminium", 0.3), gravity_mps2=1.62)
    (_, e), = D.formula_restitutions([moon], 0.7, "exact")
    assert e == pytest.approx(0.7, abs=1e-9)
    (_, e_hc), = D.formula_restitutions([moon], 0.7, "hunt_crossley")
    want = _ode(moon.mass_kg, moon.stiffness_N_per_m1p5, moon.v0_mps, 1.5 * 0.3 / moon.v0_mps, 1.62)[0]
    assert e_hc == pytest.approx(want, rel=1e-8)


def test_the_formula_note_names_each_drops_achieved_e_and_the_default_fix():
    scenes = [registry.drop("9mo", "aluminium", h) for h in (0.3, 0.6)]
    note = D.formula_note(scenes, 0.7, "hunt_crossley")
    es = [_ode(s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps, 1.5 * 0.3 / s.v0_mps, s.gravity_mps2)[0] for s in scenes]
    assert f"{es[0]:.3f} at 0.3 m, {es[1]:.3f} at 0.6 m" in note
    assert "damping_formula='exact' gives e = 0.7" in note
    assert D.formula_note(scenes, 0.7, "exact") is None and D.formula_note(scenes, None, "flores") is None


@pytest.mark.parametrize("args, words", [((-1.0, K, V0, 0.1, 9.81), "mass_kg must be finite and > 0, got -1.0"),
                                         ((M, 0.0, V0, 0.1, 9.81), "stiffness_N_per_m1p5 must be finite and > 0, got 0.0"),
                                         ((M, K, math.nan, 0.1, 9.81), "v0_mps must be finite and > 0, got nan"),
                                         ((M, K, V0, -0.1, 9.81), "damping alpha_s_per_m must be finite and >= 0, got -0.1"),
                                         ((M, K, V0, 0.1, -1.0), "gravity during contact must be finite and >= 0, got -1.0")])
def test_each_bad_input_is_named(args, words):
    with pytest.raises(ValueError) as e:
        D.solve(*args)
    assert str(e.value) == "hertz: " + words


def test_the_state_is_held_outside_the_contact():
    imp = D.solve(M, K, V0, 0.05, 9.81)
    x, v = imp.state([-1.0, 0.0])
    assert x[0] == x[1] == 0.0 and v[0] == v[1] == V0
    x, v = imp.state([imp.t_sep_s, imp.t_sep_s + 1.0])
    assert x[0] == x[1] and v[0] == v[1] == pytest.approx(-imp.restitution * V0, rel=1e-12)


def test_the_engines_defaults_keep_gravity_and_its_name():
    s = registry.drop("9mo", "aluminium", 0.3)
    eng = D.DissipativeHertzEngine(restitution=0.7)
    assert eng.name == "hertz_dissipative" and eng.contact_gravity is True
    e = _ode(s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps, eng.alpha(s), 9.81)[0]
    assert e == pytest.approx(0.7, abs=1e-8)
    eq1 = D.DissipativeHertzEngine(restitution=0.7, contact_gravity=False)
    assert eq1.name == "hertz_dissipative_eq1"
    want = _alpha_for_e(s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps, 0.7, 0.0)    # paper Eq. 1: no gravity
    assert eq1.alpha(s) == pytest.approx(want, rel=1e-7)


def test_the_engines_bad_arguments_are_named():
    with pytest.raises(ValueError, match="give exactly one of restitution or alpha_s_per_m"):
        D.DissipativeHertzEngine()
    with pytest.raises(ValueError, match="valid: exact, hunt_crossley, lankarani_nikravesh, flores"):
        D.DissipativeHertzEngine(restitution=0.7, damping_formula="nope")


def test_the_force_law_is_zero_off_the_surface():
    imp = D.solve(M, K, V0, 0.05, 9.81)
    assert imp.force(-1e-3, 0.0) == 0.0 and imp.force(-1e-3, -1.0) == 0.0
    assert imp.force(1e-3, -0.5) == pytest.approx(K * 1e-3 ** 1.5 * (1 - 0.05 * 0.5), rel=1e-14)
    assert imp.force(1e-3, -100.0) == 0.0        # 1 + alpha v < 0: the surface does not pull


def test_the_record_fields_are_the_impacts():
    imp = D.solve(M, K, V0, 0.05, 9.81)
    rec = D.dissipation_record(imp, 0.7, "exact")
    assert rec == {"coefficient_of_restitution": imp.restitution, "requested_restitution": 0.7,
                   "damping_formula": "exact", "damping_alpha_s_per_m": 0.05,
                   "residual_compression_mm": imp.x_sep_m * 1e3, "contact_ends_by": imp.ends_by,
                   "dissipated_energy_J": imp.dissipated_J}


@pytest.mark.parametrize("v0", [0.5, V0])
@pytest.mark.parametrize("e", [0.3, 0.7, 0.95])
def test_the_dissipated_energy_is_the_lost_kinetic_energy(e, v0):
    """Contact starts and ends at x = 0, so gravity's work over it is zero and the energy balance
    gives the dissipated energy in closed form: (1/2) m v0^2 (1 - e^2)."""
    imp = D.solve(M, K, v0, D.exact_alpha(M, K, v0, e, 9.81), 9.81)
    assert imp.ends_by == "x=0"
    assert imp.dissipated_J == pytest.approx(0.5 * M * v0 ** 2 * (1 - imp.restitution ** 2), rel=1e-10)


def test_unknown_formula_lists_every_valid_one():
    """alpha_for and the engine name all four formulas (words written here)."""
    for call in (lambda: D.alpha_for(M, K, V0, 0.7, "hunt"),
                 lambda: D.DissipativeHertzEngine(restitution=0.7, damping_formula="hunt")):
        with pytest.raises(D.SceneError) as err:
            call()
        assert str(err.value) == ("damping formula 'hunt' is unknown; valid: exact, hunt_crossley, "
                                  "lankarani_nikravesh, flores")


def test_the_engine_needs_exactly_one_of_restitution_or_alpha():
    for kw in ({}, {"restitution": 0.7, "alpha_s_per_m": 0.1}):
        with pytest.raises(D.SceneError) as err:
            D.DissipativeHertzEngine(**kw)
        assert str(err.value) == "DissipativeHertzEngine: give exactly one of restitution or alpha_s_per_m"


def test_a_given_alpha_is_recorded_as_given_and_the_info_holds_the_odes_values():
    """With alpha given, the record says formula "given"; the trajectory's info carries v0 and the
    exact peak force, equal to the test's own ODE."""
    scene = registry.drop("9mo", "aluminium", 0.3)
    alpha = 0.2
    eng = D.DissipativeHertzEngine(alpha_s_per_m=alpha)
    assert eng.damping_formula == "given"
    tr = eng.simulate(scene)
    assert tr.info["dissipation"]["damping_formula"] == "given"
    assert tr.info["v0_mps"] == scene.v0_mps
    e_ode, f_ode = _ode(scene.mass_kg, scene.stiffness_N_per_m1p5, scene.v0_mps, alpha, scene.gravity_mps2)
    assert tr.info["exact"]["peak_force_N"] == pytest.approx(f_ode, rel=1e-6)
    assert tr.info["dissipation"]["coefficient_of_restitution"] == pytest.approx(e_ode, abs=1e-6)


def test_a_head_that_settles_names_the_time_bound():
    """So damped that the head settles on the surface (alpha v0 = 50, gravity on): the contact never
    ends, and the error names the bound, 50 elastic pulse widths: 50 x 2.9432 (1.25 m v0^2 / k)^0.4 / v0
    (the elastic width, Hertz 1882, as in the module)."""
    bound = 50 * 2.9432 * (1.25 * M * V0 ** 2 / K) ** 0.4 / V0
    with pytest.raises(RuntimeError) as err:
        D.solve(M, K, V0, 50.0 / V0, 9.81)
    assert f"did not end within {bound:.3g} s" in str(err.value)


# ---- survivors of an unseen 1/10 sample (offset 5) of 2026-12-18 ----------------------------------
@pytest.mark.parametrize("e", [1.5, 1.0000001, 0.0, -0.2])
def test_a_restitution_outside_zero_to_one_is_refused(e):
    with pytest.raises(D.SceneError) as ei:
        D._check_e(e)
    assert str(ei.value).startswith(f"restitution {e!r} is out of range; give a coefficient of restitution in (0, 1]")
    assert D._check_e(1.0) == 1.0 and D._check_e("0.75") == 0.75


def test_the_trajectory_is_evenly_sampled_across_its_segments_and_names_its_stiffness():
    """The contact's samples run through the event-split segments (peak force, maximum compression)
    with no dropped sample at their joins: no step more than ~1.5x the contact's own sampling step;
    info names the stiffness and speed it was run with."""
    s = registry.drop("neonate", "hard_foam", 0.3)
    tr = D.DissipativeHertzEngine(restitution=0.6).simulate(s)
    dt = np.diff(tr.t_s)
    assert dt.min() > 0 and dt.max() < 1.5 * np.median(dt)
    assert tr.info["stiffness_N_per_m1p5"] == s.stiffness_N_per_m1p5 and tr.info["v0_mps"] == s.v0_mps
