"""Helpers shared by the test modules."""
from __future__ import annotations

import pytest


def require(module: str):
    """``pytest.importorskip`` that cannot hide a broken install: when the environment
    variable HHD_REQUIRE_ENGINES lists the module's engine (comma-separated, e.g.
    ``mujoco,pybullet``; ``.ci/run`` sets it), a failed import is a test failure."""
    import importlib
    import os
    required = {n.strip() for n in os.environ.get("HHD_REQUIRE_ENGINES", "").split(",") if n.strip()}
    engine = module.split(".")[0].split("_")[0]          # pybullet_data belongs to pybullet
    if engine in required:
        try:
            return importlib.import_module(module)
        except ImportError as e:
            pytest.fail(f"{module} is required (HHD_REQUIRE_ENGINES={os.environ['HHD_REQUIRE_ENGINES']}) but "
                        f"does not import: {e}", pytrace=False)
    return pytest.importorskip(module, reason=f"{module} not installed (set HHD_REQUIRE_ENGINES to fail instead)")



def hunt_crossley_ode(m: float, k: float, v0: float, alpha: float = 0.0, g: float = 9.81) -> dict:
    """The tests' own ODE of a mass on a Hunt-Crossley contact, m x'' = m g - k x^1.5 (1 + alpha xdot)
    (scipy, rtol 1e-12), from touchdown at v0 to lift-off: peak F/m (g), pulse (ms), compression
    (mm), peak force (N), restitution."""
    import numpy as np
    from scipy.integrate import solve_ivp

    def f(t, y):
        x, v = y
        return [v, g - max(k * max(x, 0.0) ** 1.5 * (1 + alpha * v), 0.0) / m]

    def out(t, y):
        return y[0] if t > 0 else 1.0
    out.terminal, out.direction = True, -1
    s = solve_ivp(f, (0, 1), [0.0, v0], events=out, rtol=1e-12, atol=1e-14, max_step=2e-6)
    x, v = s.y
    F = np.maximum(k * np.clip(x, 0, None) ** 1.5 * (1 + alpha * v), 0)
    return {"peak_accel_g": F.max() / m / g, "pulse_width_ms": s.t_events[0][0] * 1e3,
            "max_compression_mm": x.max() * 1e3, "peak_force_N": float(F.max()), "e": -s.y_events[0][0][1] / v0}


def alpha_for_restitution(m: float, k: float, v0: float, e: float, g: float = 9.81) -> float:
    """alpha (s/m) whose rebound in :func:`hunt_crossley_ode` is ``e``: Brent on the tests' own ODE
    (e falls with alpha from the elastic value; the bracket's top, 10 x the HC closed form 1.5 (1 - e)
    / v0, is past the root for every e tried)."""
    from scipy import optimize
    return optimize.brentq(lambda a: hunt_crossley_ode(m, k, v0, a, g)["e"] - e, 0.0, 10 * 1.5 * (1 - e) / v0,
                           xtol=1e-14, rtol=1e-12)


def hertz_pulse_ode(m: float, k: float, v0: float, g: float, n: int = 2) -> dict:
    """The tests' own ODE of the Hertz contact with gravity, m x'' = m g - k x^1.5 (DOP853, rtol
    1e-12), from touchdown at v0 to the peak: the peak compression d (energy balance, Brent), the
    peak F/m ``A``, the peak time and the 10 %/90 % rise times (s, ODE events), and a(t) (g) on n
    samples over the whole pulse (symmetric about its peak)."""
    import numpy as np
    from scipy import optimize
    from scipy.integrate import solve_ivp
    d = optimize.brentq(lambda d: 0.4 * k / m * d ** 2.5 - g * d - 0.5 * v0 ** 2, 1e-15, 10.0, xtol=1e-16, rtol=1e-15)
    A = k / m * d ** 1.5

    def f(t, y):
        return [y[1], g - k / m * max(y[0], 0.0) ** 1.5]

    def level(frac):
        def e(t, y):
            return k / m * max(y[0], 0.0) ** 1.5 - frac * A
        e.direction = 1
        return e

    def top(t, y):
        return y[1]
    top.terminal, top.direction = True, -1
    s = solve_ivp(f, (0, 1), [0.0, v0], events=[level(0.1), level(0.9), top], rtol=1e-12, atol=1e-15,
                  method="DOP853", dense_output=True)
    t10, t90, tpk = s.t_events[0][0], s.t_events[1][0], s.t_events[2][0]
    t = np.linspace(0.0, 2 * tpk, n)
    x = np.concatenate([s.sol(t[t <= tpk])[0], s.sol(2 * tpk - t[t > tpk])[0]])
    return {"A": A, "d": d, "tpk": tpk, "t10": t10, "t90": t90, "t": t,
            "a_g": k / m * np.clip(x, 0, None) ** 1.5 / 9.81}


def assert_same_drop(got, want, label: str = "") -> None:
    """Two trajectories of one drop agree: same samples, every array within 1e-12 of its range, and
    peak, pulse, compression and peak force within 1e-9 relative."""
    import numpy as np
    import pytest
    from hertz_head_drop.engines.metrics import metrics
    assert len(got.t_s) == len(want.t_s) > 100
    for k in ("t_s", "x_m", "v_mps", "a_mps2", "force_N"):
        w = getattr(want, k)
        np.testing.assert_allclose(getattr(got, k), w, rtol=0, atol=1e-12 * np.ptp(w), err_msg=f"{label} {k}")
    a, b = metrics(got), metrics(want)
    for q in ("peak_accel_g", "pulse_width_ms", "max_compression_mm", "peak_force_N"):
        assert a[q] == pytest.approx(b[q], rel=1e-9), (label, q)
