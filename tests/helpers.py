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
