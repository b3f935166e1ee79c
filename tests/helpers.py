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


def pybullet_sphere_steps(m: float, R: float, v0: float, dt: float, K: float | None = None, C: float = 0.0,
                          urdf=None, schedule=None, k: float | None = None, g: float = 9.81):
    """The tests' own PyBullet drop of a sphere (or of the head in ``urdf``) on a rigid plane, stepped
    by the test from touchdown (centre at z = R) moving down at ``v0`` (m/s) until the head is 0.1 mm
    clear of the plane: (t s, x = R - z m, a = dvz/dt + g m/s^2) per step, the first sample t = 0.
    Without ``urdf`` the sphere gets contactStiffness ``K`` (or ``schedule(x, u, dt, m, k)`` per step)
    and contactDamping ``C``; restitution and body damping 0 (used by test_claims_engines.pb_drop and
    test_oracles_report)."""
    import numpy as np
    p = require("pybullet")
    cid = p.connect(p.DIRECT)
    try:
        p.setGravity(0, 0, -g, physicsClientId=cid)
        p.setPhysicsEngineParameter(fixedTimeStep=dt, numSubSteps=0, contactSlop=0.0, physicsClientId=cid)
        plane = p.createMultiBody(0, p.createCollisionShape(p.GEOM_PLANE, physicsClientId=cid), physicsClientId=cid)
        p.changeDynamics(plane, -1, contactStiffness=1e30, contactDamping=0.0, physicsClientId=cid)
        if urdf:
            head = p.loadURDF(str(urdf), [0, 0, R], flags=p.URDF_USE_INERTIA_FROM_FILE, physicsClientId=cid)
            p.changeDynamics(head, -1, linearDamping=0.0, angularDamping=0.0, restitution=0.0, physicsClientId=cid)
        else:
            head = p.createMultiBody(m, p.createCollisionShape(p.GEOM_SPHERE, radius=R, physicsClientId=cid),
                                     basePosition=[0, 0, R], physicsClientId=cid)
            p.changeDynamics(head, -1, contactStiffness=K or 1.0, contactDamping=C, linearDamping=0.0,
                             angularDamping=0.0, restitution=0.0, physicsClientId=cid)
        p.resetBaseVelocity(head, [0, 0, -v0], [0, 0, 0], physicsClientId=cid)
        ts, xs, acc, vz_prev = [0.0], [0.0], [0.0], -v0
        for n in range(1, 20000):
            if schedule:
                p.changeDynamics(head, -1, contactStiffness=schedule(xs[-1], -vz_prev, dt, m, k), contactDamping=0.0,
                                 physicsClientId=cid)
            p.stepSimulation(physicsClientId=cid)
            z = p.getBasePositionAndOrientation(head, physicsClientId=cid)[0][2]
            vz = p.getBaseVelocity(head, physicsClientId=cid)[0][2]
            ts.append(n * dt)
            xs.append(R - z)
            acc.append((vz - vz_prev) / dt + g)
            vz_prev = vz
            if xs[-1] < -1e-4:
                break
    finally:
        p.disconnect(cid)
    return np.array(ts), np.array(xs), np.array(acc)
