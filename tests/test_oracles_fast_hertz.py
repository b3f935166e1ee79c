"""Fast Hertz metrics (engines/hertz/fast.py, issue 27) against independent values: without
gravity the closed form by the incomplete beta function (t(x) = (d/v0)(2/5) B(w; 2/5, 1/2),
w = (x/d)^(5/2)); with gravity the test's own scipy ODE of m x'' = m g - k x^1.5 with events at
10 %, 90 % and 100 % of the peak. Covers the tabulated path, the per-case quadrature path
(gamma above the table) and the near-zero-speed fallback."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import optimize, special

from tests.helpers import hertz_pulse_ode

from hertz_head_drop.engines.hertz.fast import hertz_metrics

G = 9.81


def _closed_form(m, k, v0):
    d = (1.25 * m * v0 ** 2 / k) ** 0.4
    A = k * d ** 1.5 / m
    a, b = 0.4, 0.5

    def t_at(frac):   # a / A = (x/d)^1.5 = frac  ->  w = (x/d)^2.5 = frac^(5/3)
        return d / v0 * 0.4 * special.betainc(a, b, frac ** (5 / 3)) * special.beta(a, b)
    t_pk = d / v0 * 0.4 * special.beta(a, b)
    return {"peak_accel_g": A / G, "max_compression_mm": d * 1e3, "time_to_peak_ms": t_pk * 1e3,
            "pulse_width_ms": 2e3 * t_pk, "peak_force_N": k * d ** 1.5,
            "rise_10_90_ms": (t_at(0.9) - t_at(0.1)) * 1e3, "loading_jerk_g_per_ms": 0.8 * A / G / ((t_at(0.9) - t_at(0.1)) * 1e3)}


def _ode(m, k, v0, g):
    o = hertz_pulse_ode(m, k, v0, g)                  # tests/helpers: energy-balance root and ODE events
    A, d, tpk, t10, t90 = o["A"], o["d"], o["tpk"], o["t10"], o["t90"]
    return {"peak_accel_g": A / G, "max_compression_mm": d * 1e3, "time_to_peak_ms": tpk * 1e3,
            "pulse_width_ms": 2e3 * tpk, "peak_force_N": k * d ** 1.5,
            "loading_jerk_g_per_ms": 0.8 * A / G / ((t90 - t10) * 1e3)}


CASES = [(0.534, 177905.2, 1.7155), (0.85, 1.2e6, 2.716), (4.54, 4.0e7, 6.26), (0.6, 3.0e5, 0.9)]
KEYS = ("peak_accel_g", "max_compression_mm", "time_to_peak_ms", "pulse_width_ms", "peak_force_N",
        "loading_jerk_g_per_ms")


def test_without_gravity_every_metric_is_the_incomplete_beta_closed_form():
    m, k, v0 = (np.array(c) for c in zip(*CASES))
    fast = hertz_metrics(m, k, v0, 0.0)
    for i, c in enumerate(CASES):
        want = _closed_form(*c)
        for q in KEYS:
            # the Gauss-Jacobi quadrature and Chebyshev table reach rounding: measured 3e-15
            assert fast[q][i] == pytest.approx(want[q], rel=1e-13), q
        assert fast["loading_jerk_g_per_ms"][i] > 0


@pytest.mark.parametrize("m,k,v0", CASES + [(0.6, 3.0e5, 0.25)])   # the last: gamma = g/A above the table (0.2)
def test_with_gravity_every_metric_is_the_odes(m, k, v0):
    fast = {q: float(v) for q, v in hertz_metrics(m, k, v0, G).items()}
    want = _ode(m, k, v0, G)
    for q in KEYS:
        # the ODE at rtol 1e-12 and its event roots: measured 1.0e-11 at worst
        assert fast[q] == pytest.approx(want[q], rel=1e-10), q


def test_near_zero_speed_fallback_against_the_ode():
    m, k, v0 = 0.6, 3.0e5, 0.01      # 1 - 2.5 g/A < 0.05: the per-case fallback of a sampled history
    d = optimize.brentq(lambda d: 0.4 * k / m * d ** 2.5 - G * d - 0.5 * v0 ** 2, 1e-15, 1.0)
    assert 1 - 2.5 * G / (k / m * d ** 1.5) < 0.05
    fast = {q: float(v) for q, v in hertz_metrics(m, k, v0, G).items()}
    want = _ode(m, k, v0, G)
    for q in ("peak_accel_g", "max_compression_mm", "time_to_peak_ms", "pulse_width_ms", "peak_force_N"):
        assert fast[q] == pytest.approx(want[q], rel=1e-10), q     # measured 3.6e-13
    # the fallback's jerk interpolates a 4001-sample history linearly at 10 % and 90 %: measured 3.6e-7
    assert fast["loading_jerk_g_per_ms"] == pytest.approx(want["loading_jerk_g_per_ms"], rel=4e-6)
