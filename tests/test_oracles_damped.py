"""Damped paths (issue 27, item 3): the commands that take --restitution (drop with each engine,
check-model), run with e < 1 and checked against the test's own dissipative reference: a scipy
ODE of m x'' = m g - k x^1.5 (1 + alpha xdot), with alpha either the Hunt-Crossley closed form
alpha = 3 (1 - e) / (2 v0) or, for the default "exact" formula, the test's own root of
e(alpha) = e on that ODE. run-all's damped path is tested in test_run_all_restitution.py,
export's in test_fit_*_mutants.py and test_issue25.py."""
from __future__ import annotations

import json
import math

import pandas as pd
import pytest
from scipy import optimize
from scipy.integrate import solve_ivp

from hertz_head_drop.compare import drop as drop_cli
from hertz_head_drop.scenes import registry
from hertz_head_drop.scenes.scene import EngineSettings
from tests.helpers import require

G = 9.81
E = 0.75


def hc_ode(m, k, v0, alpha, g=G):
    """Touchdown at v0 to lift-off (x back to 0): events at max compression (v = 0), at the force
    peak (dF/dt = 0) and at lift-off; DOP853 at rtol 1e-12 (no step cap: the events are roots of
    the dense output, so the peaks are not limited by the sampling)."""
    def F(x, v):
        return max(k * max(x, 0.0) ** 1.5 * (1 + alpha * v), 0.0)

    def f(t, y):
        return [y[1], g - F(*y) / m]

    def dF(t, y):
        x, v = max(y[0], 0.0), y[1]
        return k * (1.5 * math.sqrt(x) * v * (1 + alpha * v) + alpha * x ** 1.5 * (g - F(x, v) / m))
    dF.direction = -1

    def vmax(t, y):
        return y[1]
    vmax.direction = -1

    def out(t, y):
        return y[0] if t > 1e-6 else 1.0
    out.terminal, out.direction = True, -1
    s = solve_ivp(f, (0, 1), [0.0, v0], events=[dF, vmax, out], rtol=1e-12, atol=1e-15, method="DOP853")
    ypk = s.y_events[0][0]
    return {"peak_accel_g": F(*ypk) / m / G, "peak_force_N": F(*ypk), "max_compression_mm": s.y_events[1][0][0] * 1e3,
            "pulse_width_ms": s.t_events[2][0] * 1e3, "e": -s.y_events[2][0][1] / v0,
            "time_to_peak_ms": s.t_events[0][0] * 1e3}


def exact_alpha(m, k, v0, e):
    """alpha whose ODE rebound is e (bracket: 0 gives e = 1; the HC closed form overshoots below e)."""
    return optimize.brentq(lambda a: hc_ode(m, k, v0, a)["e"] - e, 0.0, 10 * 1.5 * (1 - e) / v0, xtol=1e-14, rtol=1e-12)


def test_own_ode_against_the_shared_helper():
    """The fast event ODE above against tests/helpers.hunt_crossley_ode, whose peaks are sampled at 2 us
    steps: measured 7e-9 (compression) at worst."""
    from tests.helpers import hunt_crossley_ode
    m, k, v0 = 2.1594, 949000.0, math.sqrt(2 * G * 0.3)
    a, b = hc_ode(m, k, v0, 0.19), hunt_crossley_ode(m, k, v0, 0.19)
    for q in ("peak_accel_g", "pulse_width_ms", "max_compression_mm", "e"):
        assert a[q] == pytest.approx(b[q], rel=1e-7), q


QS = ("peak_accel_g", "pulse_width_ms", "max_compression_mm", "peak_force_N", "time_to_peak_ms")


def _drop(capsys, *args):
    assert drop_cli.main(["--subject", "9mo", "--height", "0.3", "--restitution", str(E), "--json", *args]) == 0
    return json.loads(capsys.readouterr().out)


def test_drop_hertz_hunt_crossley_formula_against_the_ode(capsys):
    d = _drop(capsys, "--damping-formula", "hunt_crossley")
    s = registry.drop("9mo", "aluminium", 0.3)
    v0 = math.sqrt(2 * G * 0.3)
    assert d["contact_velocity_mps"] == pytest.approx(v0, rel=1e-15)
    alpha = 1.5 * (1 - E) / v0                                # Hunt & Crossley's chi = 3 (1 - e) / 2
    assert d["damping_alpha_s_per_m"] == pytest.approx(alpha, rel=1e-14)
    want = hc_ode(s.mass_kg, s.stiffness_N_per_m1p5, v0, alpha)
    # the engine's reference against this ODE (both at rtol ~1e-12): measured 4.3e-12 at worst
    for q in QS:
        assert d[q] == pytest.approx(want[q], rel=1e-10), q
    assert d["coefficient_of_restitution"] == pytest.approx(want["e"], abs=1e-9)
    assert want["e"] > E + 0.02          # the closed form is only first order: it misses e = 0.75


def test_drop_hertz_exact_formula_against_the_ode(capsys):
    d = _drop(capsys)
    s = registry.drop("9mo", "aluminium", 0.3)
    v0 = d["contact_velocity_mps"]
    alpha = exact_alpha(s.mass_kg, s.stiffness_N_per_m1p5, v0, E)
    assert d["damping_alpha_s_per_m"] == pytest.approx(alpha, rel=1e-10)     # measured 8e-12
    want = hc_ode(s.mass_kg, s.stiffness_N_per_m1p5, v0, alpha)
    for q in QS:
        assert d[q] == pytest.approx(want[q], rel=1e-10), q                   # measured 4.1e-12
    assert d["coefficient_of_restitution"] == pytest.approx(E, abs=1e-9)


@pytest.mark.parametrize("engine", ["mujoco", "pybullet"])
def test_drop_engine_reference_and_errors_are_the_damped_odes(capsys, engine):
    require(engine)
    d = _drop(capsys, "--engine", engine)
    s = registry.drop("9mo", "aluminium", 0.3)
    v0 = math.sqrt(2 * G * 0.3)
    want = hc_ode(s.mass_kg, s.stiffness_N_per_m1p5, v0, exact_alpha(s.mass_kg, s.stiffness_N_per_m1p5, v0, E))
    assert d["reference_coefficient_of_restitution"] == pytest.approx(E, abs=1e-9)
    for q in ("peak_accel_g", "pulse_width_ms", "max_compression_mm", "peak_force_N", "time_to_peak_ms"):
        assert d["hertz"][q] == pytest.approx(want[q], rel=1e-10), q           # measured 4.1e-12
        # each error is the engine's value against the damped reference, in percent
        assert d["err_pct_vs_hertz"][q] == pytest.approx((d[q] / want[q] - 1) * 100, abs=1e-6), q
    assert d["coefficient_of_restitution"] == d["rebound_velocity_ratio"]
    # the engine is tuned to this reference: its rebound is near e (report's tolerance 0.02)
    assert abs(d["rebound_velocity_ratio"] - E) < 0.02


def _damped_9mo_head(tmp_path):
    """(MJCF path, mass kg, k N/m^1.5): a free 9mo head with a damped MuJoCo contact (solref D > 0:
    the report's damped calibration for 9mo, rounded)."""
    s = registry.drop("9mo", "aluminium", 0.3, settings=EngineSettings(timestep_s=1e-4))
    m, R, k = s.mass_kg, s.head.radius_m, s.stiffness_N_per_m1p5
    I = 0.4 * m * R * R
    path = tmp_path / "h.xml"
    path.write_text(f"""<mujoco><option timestep="0.0001"/><worldbody><geom name="floor" type="plane" size="1 1 .1"/>
<body name="head" pos="0 0 1"><freejoint/><inertial pos="0 0 0" mass="{m!r}" diaginertia="{I!r} {I!r} {I!r}"/>
<geom name="head" type="sphere" size="{R!r}" condim="1" priority="1" solref="-80631 -58.712"
 solimp="0.176741 0.5 0.118205 0.001 10.6812"/></body></worldbody></mujoco>""")
    return path, m, k


def test_check_model_restitution_grades_against_the_damped_ode(tmp_path):
    require("mujoco")
    from hertz_head_drop.compare import check_model as cm
    path, m, k = _damped_9mo_head(tmp_path)
    heights = (0.15, 0.3)
    cm.check(path, "9mo", body="head", heights_m=heights, out=tmp_path / "o", restitution=E)
    rows = pd.read_csv(tmp_path / "o" / "check.csv")
    assert set(rows.height_m) == set(heights)
    for h in heights:
        v0 = math.sqrt(2 * G * h)
        want = hc_ode(m, k, v0, exact_alpha(m, k, v0, E))
        elastic = hc_ode(m, k, v0, 0.0)
        for q in ("peak_accel_g", "pulse_width_ms", "max_compression_mm"):
            r = rows[(rows.height_m == h) & (rows.metric == q)].iloc[0]
            # the Hertz column is the damped reference: measured 2.3e-10 against this ODE (CSV digits)
            assert r.hertz == pytest.approx(want[q], rel=2e-9), (h, q)
            assert abs(elastic[q] / want[q] - 1) > 2e-3          # and the elastic law is told apart
            assert r.departure_pct == pytest.approx((r.model / r.hertz - 1) * 100, abs=1e-6)
            assert bool(r["pass"]) == (abs(r.departure_pct) <= r.tol_pct)


def test_check_model_restitution_record_names_the_damped_law(tmp_path):
    """check.json and report.md say which law the Hertz column is: Hunt-Crossley with e < 1."""
    require("mujoco")
    from hertz_head_drop.compare import check_model as cm
    path, m, _ = _damped_9mo_head(tmp_path)
    for e, damped in ((E, True), (None, False), (1.0, False)):
        out = tmp_path / f"o{e}"
        rec = cm.check(path, "9mo", body="head", heights_m=(0.3,), out=out, restitution=e)
        law = json.loads((out / "check.json").read_text())["reference"]["law"]
        assert law == rec["reference"]["law"]
        assert ("(1 + alpha xdot)" in law) == damped and ("restitution 0.75" in law) == damped, law
        assert law in (out / "report.md").read_text()
