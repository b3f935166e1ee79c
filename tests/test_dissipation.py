"""Issue 15: the dissipative (Hunt–Crossley) reference, restitution in the engines, elastic unchanged."""
from __future__ import annotations

import json

import numpy as np
import pytest

from hertz_head_drop.compare import drop as drop_cli
from hertz_head_drop.engines.hertz import HertzEngine, peaks, peaks_gravity
from hertz_head_drop.engines.hertz import dissipative as D
from hertz_head_drop.engines.metrics import metrics
from hertz_head_drop.scenes import registry
from tests.helpers import require  # noqa: E402

G = 9.81


@pytest.fixture(scope="module")
def aprica():
    sc = registry.drop("aprica", "steel", registry.APRICA_HEIGHT_M)
    return sc, sc.mass_kg, sc.stiffness_N_per_m1p5, sc.v0_mps


@pytest.mark.parametrize("e", [0.2, 0.5, 0.75, 0.95])
@pytest.mark.parametrize("g", [0.0, G])
def test_exact_alpha_gives_requested_restitution(aprica, e, g):
    _, m, k, v0 = aprica
    a = D.alpha_for(m, k, v0, e, "exact", g)
    assert abs(D.solve(m, k, v0, a, g).restitution - e) < 1e-9


def test_published_formulas_achieved_restitution_aprica(aprica):
    """Measured facts (contact-facts.md, Dissipation): at e = 0.75 the relations give 0.794,
    0.815, 0.730 and the exact alpha is 0.1770 s/m with 108.3 g, 9.01 ms, 7.21 mm."""
    _, m, k, v0 = aprica
    got = {f: D.solve(m, k, v0, D.alpha_for(m, k, v0, 0.75, f, G), G).restitution for f in D.FORMULAS[1:]}
    assert got["hunt_crossley"] == pytest.approx(0.794, abs=6e-4)
    assert got["lankarani_nikravesh"] == pytest.approx(0.815, abs=6e-4)
    assert got["flores"] == pytest.approx(0.730, abs=6e-4)
    a = D.alpha_for(m, k, v0, 0.75, "exact", G)
    s = D.solve(m, k, v0, a, G)
    assert a == pytest.approx(0.1770, abs=6e-5)
    assert s.peak_accel_mps2 / G == pytest.approx(108.3, abs=0.06)
    assert s.t_sep_s * 1e3 == pytest.approx(9.01, abs=0.006)
    assert s.max_compression_m * 1e3 == pytest.approx(7.21, abs=0.006)


def test_formulas_first_order_limit():
    """Near e = 1 the energy lost along the elastic path is (2/3) alpha m v0^3 (integral of
    alpha k x^1.5 xdot^2 over the Hertz pulse), so 1 - e^2 = (4/3) alpha v0: Lankarani and
    Nikravesh's relation is exact to first order, Hunt and Crossley's agrees to first order,
    Flores et al.'s 8/5 differs (it is built for the whole range of e)."""
    m, k, v0 = 0.85, 1.378e6, 2.716
    e = 0.999
    for f in ("hunt_crossley", "lankarani_nikravesh"):
        got = D.solve(m, k, v0, D.alpha_for(m, k, v0, e, f, 0.0), 0.0).restitution
        assert (1 - got) / (1 - e) == pytest.approx(1.0, abs=2e-3)
    got = D.solve(m, k, v0, D.alpha_for(m, k, v0, e, "flores", 0.0), 0.0).restitution
    assert (1 - got) / (1 - e) == pytest.approx(1.6 / 1.5, abs=3e-3)


def test_no_gravity_depends_on_alpha_v0_only():
    """Without gravity the scale-free problem has one parameter, alpha v0: e is unchanged
    when k, m and v0 change at fixed alpha v0 (why the relations are of the form f(e)/v0)."""
    e1 = D.solve(0.85, 1.378e6, 2.716, 0.5 / 2.716, 0.0).restitution
    e2 = D.solve(0.4, 3.0e5, 5.0, 0.5 / 5.0, 0.0).restitution
    assert e1 == pytest.approx(e2, abs=1e-10)


@pytest.mark.parametrize("e", [0.1, 0.5, 0.75])
def test_energy_balance(aprica, e):
    """Rebound KE = impact KE + gravity work - energy left in the spring - integral of the
    dissipated power (quadrature of the solution, independent of the integrator)."""
    _, m, k, v0 = aprica
    s = D.solve(m, k, v0, D.alpha_for(m, k, v0, e, "exact", G), G)
    rhs = 0.5 * m * v0 ** 2 + m * G * s.x_sep_m - 0.4 * k * s.x_sep_m ** 2.5 - s.dissipated_J
    assert 0.5 * m * s.v_sep_mps ** 2 == pytest.approx(rhs, rel=1e-8)
    assert s.dissipated_J == pytest.approx(0.5 * m * v0 ** 2 * (1 - e ** 2), rel=1e-8)


def test_contact_ends_at_x0_for_hunt_crossley(aprica):
    """The force factor u = 1 + alpha xdot obeys u' = alpha g - (alpha k / m) x^1.5 u, so it never
    crosses 0 (the module has no force-zero end event): without gravity u(t) = u(0) exp(-(alpha k / m)
    int x^1.5 dt) exactly, checked on the solution by the test's own quadrature of x^1.5 up to and
    at separation, at damping up to alpha v0 = 30 (e ~ 0.02); with gravity u stays > 0 and the
    head leaves at x = 0 with |xdot| < 1 / alpha."""
    from scipy import integrate
    _, m, k, v0 = aprica
    for av0 in (0.5, 3.0, 30.0):
        alpha = av0 / v0
        s = D.solve(m, k, v0, alpha, 0.0)
        t = np.linspace(0.0, s.t_sep_s, 4001)
        x, v = s.state(t)
        x15 = np.clip(x, 0.0, None) ** 1.5
        integral = integrate.cumulative_trapezoid(x15, t, initial=0.0)
        u_pred = (1.0 + alpha * v0) * np.exp(-alpha * k / m * integral)
        assert np.max(np.abs(1.0 + alpha * v - u_pred)) < 1e-5 * (1.0 + alpha * v0)
        assert s.ends_by == "x=0" and s.x_sep_m == 0.0 and 1.0 + alpha * s.v_sep_mps > 0.0
    for e in (0.05, 0.3, 0.75):
        alpha = D.alpha_for(m, k, v0, e, "exact", G)
        s = D.solve(m, k, v0, alpha, G)
        x, v = s.state(np.linspace(0.0, s.t_sep_s, 2001))
        assert np.min(1.0 + alpha * v) > 0.0 and -s.v_sep_mps < 1.0 / alpha
        assert s.x_sep_m == 0.0 and abs(x[-1]) < 1e-12


@pytest.mark.parametrize("gravity", [False, True])
def test_zero_damping_is_the_elastic_reference(aprica, gravity):
    _, m, k, v0 = aprica
    g = G if gravity else 0.0
    s = D.solve(m, k, v0, 0.0, g)
    p = peaks_gravity(m, k, v0, g) if gravity else peaks(m, k, v0)
    assert s.restitution == pytest.approx(1.0, abs=1e-11)
    assert s.t_sep_s == pytest.approx(float(p.pulse_width_s), rel=1e-10)
    assert s.max_compression_m == pytest.approx(float(p.max_compression_m), rel=1e-10)
    assert s.peak_force_N == pytest.approx(float(p.peak_force_N), rel=1e-10)


def test_trajectory_metrics_match_events(aprica):
    sc, *_ = aprica
    tr = HertzEngine(restitution=0.75).simulate(sc)
    mt, ex = metrics(tr), tr.info["exact"]
    assert mt["peak_accel_g"] * G == pytest.approx(ex["peak_accel_mps2"], rel=1e-12)
    assert mt["max_compression_mm"] == pytest.approx(ex["max_compression_m"] * 1e3, rel=1e-12)
    assert mt["pulse_width_ms"] == pytest.approx(ex["pulse_width_s"] * 1e3, rel=1e-12)
    assert mt["rebound_velocity_ratio"] == pytest.approx(0.75, abs=1e-9)


def test_elastic_engine_unchanged(aprica):
    """restitution None or 1 keeps the elastic HertzEngine's output bit for bit."""
    sc, *_ = aprica
    for grav in (True, False):
        a = HertzEngine(contact_gravity=grav).simulate(sc)
        for b in (HertzEngine(contact_gravity=grav, restitution=None).simulate(sc),
                  HertzEngine(contact_gravity=grav, restitution=1.0, damping_formula="flores").simulate(sc)):
            for f in ("t_s", "x_m", "v_mps", "a_mps2", "force_N"):
                assert np.array_equal(getattr(a, f), getattr(b, f))
            assert a.info == b.info and a.engine == b.engine


def test_drop_cli_elastic_unchanged_and_dissipative_fields(capsys):
    base = ["--subject", "aprica", "--surface", "steel", "--height", "0.376", "--json"]
    assert drop_cli.main(base) == 0
    plain = capsys.readouterr().out
    assert drop_cli.main(base + ["--restitution", "1"]) == 0
    assert capsys.readouterr().out == plain
    assert "coefficient_of_restitution" not in plain
    assert drop_cli.main(base + ["--restitution", "0.75", "--damping-formula", "hunt_crossley"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["coefficient_of_restitution"] == pytest.approx(0.794, abs=6e-4)
    assert d["damping_alpha_s_per_m"] == pytest.approx(1.5 * 0.25 / d["contact_velocity_mps"], rel=1e-12)
    assert d["residual_compression_mm"] == 0.0


@pytest.mark.parametrize("bad", ["0", "1.2", "-0.5", "nan"])
def test_drop_cli_bad_restitution(capsys, bad):
    assert drop_cli.main(["--subject", "aprica", "--restitution", bad]) == 2
    err = capsys.readouterr().err
    assert "--restitution" in err and "(0, 1]" in err and len(err.strip().splitlines()) == 1


def test_published_alpha_rejects_exact_and_bad_e():
    with pytest.raises(ValueError, match="no closed form"):
        D.published_alpha(0.75, 2.0, "exact")
    with pytest.raises(ValueError, match=r"\(0, 1\]"):
        D.alpha_for(0.85, 1e6, 2.0, 0.0)


def test_aprica_section_numbers():
    from hertz_head_drop.compare import aprica
    df = aprica.table().set_index("model")
    hc = df.loc["Hunt-Crossley (paper k), e = 0.75 by exact"]
    assert hc.restitution == pytest.approx(0.75, abs=1e-9)
    assert hc.peak_accel_g == pytest.approx(108.3, abs=0.1)
    best = df.loc["Hunt-Crossley, k and alpha fitted to the test"]
    assert best.restitution == pytest.approx(0.75, abs=0.01)
    # the best Hunt-Crossley law cannot reach the test's pulse at its peak: both errors stay > 1 %
    assert abs(best.peak_accel_g_vs_test_pct) > 1 and abs(best.pulse_width_ms_vs_test_pct) > 1


def _aprica_scene(dt=1e-4):
    from hertz_head_drop.scenes import EngineSettings
    return registry.drop("aprica", "steel", registry.APRICA_HEIGHT_M, settings=EngineSettings(timestep_s=dt))


def test_mujoco_joint_damping_fit_meets_targets_single_height():
    require("mujoco")
    from hertz_head_drop.engines.mujoco.fit import calibrate
    cal = calibrate(_aprica_scene(), [registry.APRICA_HEIGHT_M], dissipation={"restitution": 0.75})
    a = cal.achieved[0]
    assert cal.solref[1] < 0                      # damping D fitted
    assert abs(a["restitution_err"]) <= 0.02
    assert max(abs(a[k]) for k in ("peak_accel_err_pct", "pulse_width_err_pct", "max_compression_err_pct")) <= 2.0
    assert cal.converged


def test_pybullet_dissipative_modes():
    require("pybullet")
    from hertz_head_drop import engines
    sc = _aprica_scene()
    _, p = engines.backend("pybullet").tune("pybullet_scheduled", [sc], 1e-4, restitution=0.75)
    assert p["converged"] and p["worst_err_pct"] <= 2.0 and p["worst_restitution_err"] <= 0.02
    _, p = engines.backend("pybullet").tune("pybullet", [sc], 1e-4, restitution=0.75)
    r = p["achieved"][0]
    assert abs(r["restitution_err"]) <= 0.02
    # a linear spring-damper cannot follow k x^1.5 (1 + alpha xdot): the peak stays > 5 % low
    assert r["peak_accel_err_pct"] < -5 and not p["converged"]
