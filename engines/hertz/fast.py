"""Exact Hertz impact metrics at closed-form cost, vectorised over arrays of cases.

Law (paper Eq. 1 with optional gravity during contact, g = 0 gives Eq. 1 itself)::

    m x'' = m g - k x^(3/2),  x(0) = 0,  x'(0) = v0

Every metric follows from four exact facts of this conservative, symmetric pulse:

* max compression d is the root of (2/5) (k/m) d^(5/2) - g d - v0^2/2 = 0 (energy
  balance; Newton from the no-gravity closed form d0 = (5 m v0^2 / 4k)^(2/5));
* with x = d r^2 the speed is v(r)^2 = d (1 - r^2) (c p(r) - 2 g), c = (4/5)(k/m) d^1.5,
  p(r) = (1 + r + r^2 + r^3 + r^4) / (1 + r) (the energy integral, factored so that
  nothing cancels near max compression);
* the time from compression d r^2 to max compression is
  h(r) = sqrt(1 - r) * int_0^1 S(r + (1 - r) u) (1 - u)^(-1/2) du,
  S(rho) = 2 sqrt(d) rho / sqrt((1 + rho)(c p(rho) - 2 g)), S analytic on [0, 1]: a
  Gauss-Jacobi rule (weight (1-u)^(-1/2)) of N_NODES nodes is exact to rounding;
* the contact acceleration a = (k/m) x^1.5 rises and falls symmetrically about the
  peak, so for any window width the centred window holds the most impulse, and
  int a dt over the centred window of half-width h(r) is 2 (v(r) + g h(r))
  (momentum: dv/dt = g - a).

HIC (max (t2-t1) [mean a / g0]^2.5, t2 - t1 <= window) is therefore the maximum over r of
(2h)^(-1.5) (2 (v + g h) / g0)^2.5, stationary where a h = 0.6 (v + g h).

Universal pulse: with xi = x/d and time in T0 = sqrt(d/A) (A = (k/m) d^1.5, the peak
acceleration), the law becomes xi'' = gamma - xi^1.5 with one parameter gamma = g/A in
[0, 0.4) (0 without gravity). So time to peak = T0 f1(gamma), the HIC-optimal half window
= T0 f2(gamma), HIC = T0 (A/g0)^2.5 f3(gamma) and the 10 %/90 % rise times T0 f4, T0 f5.
These five functions are computed once by the quadrature above (the HIC optimum by
bisection of the stationarity condition) at Chebyshev points of [0, GAMMA_TABLE_MAX] and
evaluated by Chebyshev series (agreement with the per-case quadrature: 2e-15, tested).
Without gravity this is the issue's HIC15 = tau A^2.5 H(15 ms / tau). Cases with gamma
above the table go through the same quadrature per case (vectorised). When the optimal
window 2 T0 f2 exceeds the HIC window, the window is the full 15 ms, centred, and r solves
2 h(r) = window (vectorised Newton in s = sqrt(1 - r)).

Loading jerk is 0.8 A / (t90 - t10) (g/ms), with a = 0.1 A and 0.9 A at r = 0.1^(1/3),
0.9^(1/3) (a / A = r^3), as :func:`engines.metrics.metrics` defines it on samples.

Validity: cases with 1 - 2.5 gamma < GAMMA_MARGIN (impact speed nearly 0, A under about
2.6 g) lose the analytic integrand; they are routed to the per-case reference solution
(:func:`engines.hertz.reference.peaks_gravity`, and HIC and jerk of a 4001-sample history).

Cost: about 1 us per case (1e6 cases in about 1 s on one core), against about 23 ms for
the sampled trajectory plus :func:`engines.metrics.metrics`.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
from scipy import special

from hertz_head_drop.scenes import G_MPS2

N_NODES = 20                 # Gauss-Jacobi nodes; 20 reach rounding (2e-14) for gamma <= 0.38 (tested)
HIC_WINDOW_S = 0.015         # HIC15
GAMMA_MARGIN = 0.05          # 1 - 2.5 gamma below this: per-case fallback (see module docstring)
NEWTON_ITER = 60             # cap; both Newton solves converge in < 10 for every tested case
R10, R90 = 0.1 ** (1 / 3), 0.9 ** (1 / 3)   # r where a = 10 % and 90 % of the peak
GAMMA_TABLE_MAX = 0.2        # gamma = g/A tabulated up to here (A >= 5 g); above: quadrature per case
CHEB_DEG = 20                # Chebyshev degree of the table; rounding-level (tested against quadrature)
FAST_METRICS = ("peak_accel_g", "pulse_width_ms", "max_compression_mm", "time_to_peak_ms", "peak_force_N",
                "hic15", "loading_jerk_g_per_ms")


def _nodes() -> tuple[np.ndarray, np.ndarray]:
    """Nodes u in (0, 1) and weights for int_0^1 f(u) (1-u)^(-1/2) du (N_NODES of them)."""
    return _nodes_for(N_NODES)


@lru_cache(maxsize=None)
def _nodes_for(n: int) -> tuple[np.ndarray, np.ndarray]:
    x, w = special.roots_jacobi(n, -0.5, 0.0)
    return (x + 1.0) / 2.0, w / np.sqrt(2.0)


def _p(r):
    return (1 + r * (1 + r * (1 + r * (1 + r)))) / (1 + r)


def max_compression(km, v0, g) -> np.ndarray:
    """Root d of (2/5) km d^2.5 - g d - v0^2/2 = 0 (m); km = k/m in N/(kg m^1.5).

    F is convex in d and F >= 0 at d_hi = max((2.5 v0^2/km)^0.4, (5 g/km)^(2/3)) (one of
    the two terms of the balance is at least half of it), so Newton from d_hi falls
    monotonically to the root."""
    km, v0, g = np.broadcast_arrays(*(np.asarray(a, float) for a in (km, v0, g)))
    if not np.any(g):
        return (1.25 * v0 ** 2 / km) ** 0.4
    d = np.maximum((2.5 * v0 ** 2 / km) ** 0.4, (5 * g / km) ** (2 / 3))
    for _ in range(NEWTON_ITER):
        f = 0.4 * km * d ** 2.5 - g * d - 0.5 * v0 ** 2
        step = f / (km * d ** 1.5 - g)
        d = d - step
        if np.all(np.abs(step) <= 4e-16 * d):
            break
    return d


def _half_time(r, d, c, g) -> np.ndarray:
    """h(r): time (s) from compression d r^2 to max compression (module docstring)."""
    u, w = _nodes()
    r = np.asarray(r, float)[..., None]
    rho = r + (1 - r) * u
    S = 2 * np.sqrt(d)[..., None] * rho / np.sqrt((1 + rho) * (c[..., None] * _p(rho) - 2 * g[..., None]))
    return np.sqrt(1 - r[..., 0]) * (S @ w)


def _speed(r, d, c, g) -> np.ndarray:
    return np.sqrt(d * np.clip(1 - r * r, 0, None) * (c * _p(r) - 2 * g))


def _stationarity(r, gamma):
    """psi(r) = (a h - 0.6 (v + g h)) / (A sqrt(1-r)) in units where A = 1, d = 1: zero at the HIC optimum."""
    one = np.ones_like(gamma)
    c = 0.8 * one
    h = _half_time(r, one, c, gamma)
    v = _speed(r, one, c, gamma)
    return (r ** 3 * h - 0.6 * (v + gamma * h)) / np.sqrt(1 - r)


def _r_star(gamma) -> np.ndarray:
    """r*(gamma), the HIC optimum, by bisection of the stationarity condition (60 halvings)."""
    gamma = np.asarray(gamma, float)
    lo, hi = np.full(gamma.shape, 1e-6), np.full(gamma.shape, 1 - 1e-9)
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        neg = _stationarity(mid, gamma) < 0
        lo, hi = np.where(neg, mid, lo), np.where(neg, hi, mid)
    return 0.5 * (lo + hi)


def _dimensionless(gamma) -> np.ndarray:
    """Rows: t_peak, h(r*), HIC, h(r10), h(r90) of the pulse xi'' = gamma - xi^1.5 (d = A = 1,
    time unit T0 = sqrt(d/A), HIC unit T0 (A/g0)^2.5): the universal pulse of one parameter."""
    gamma = np.asarray(gamma, float)
    one = np.ones_like(gamma)
    c = 0.8 * one
    rs = _r_star(gamma)
    hs = _half_time(rs, one, c, gamma)
    hic = (2 * hs) ** -1.5 * (2 * (_speed(rs, one, c, gamma) + gamma * hs)) ** 2.5
    return np.stack([_half_time(np.zeros_like(gamma), one, c, gamma), hs, hic,
                     _half_time(np.full_like(gamma, R10), one, c, gamma), _half_time(np.full_like(gamma, R90), one, c, gamma)])


@lru_cache(maxsize=None)
def _table() -> np.ndarray:
    """Chebyshev coefficients (one row per :func:`_dimensionless` quantity) on [0, GAMMA_TABLE_MAX]."""
    x = np.cos(np.pi * (np.arange(CHEB_DEG + 1) + 0.5) / (CHEB_DEG + 1))   # Chebyshev points of the 1st kind
    vals = _dimensionless(0.5 * GAMMA_TABLE_MAX * (x + 1))
    return np.stack([np.polynomial.chebyshev.chebfit(x, v, CHEB_DEG) for v in vals])


def _from_table(gamma) -> np.ndarray:
    return np.polynomial.chebyshev.chebval(2 * gamma / GAMMA_TABLE_MAX - 1, _table().T)


def _hic_at(r, d, c, g, h) -> np.ndarray:
    """HIC of the window of half-width h (s) centred on the peak, whose ends are at r = x/d."""
    v = _speed(r, d, c, g)
    return (2 * h) ** -1.5 * (2 * (v + g * h) / G_MPS2) ** 2.5


def _r_for_half_time(h_target, d, c, g, r0) -> np.ndarray:
    """r with h(r) = h_target (h falls from t_peak at r = 0 to 0 at r = 1), by Newton in
    s = sqrt(1 - r), where h is close to linear (h = s J)."""
    s = np.sqrt(1 - r0)
    for _ in range(NEWTON_ITER):
        r = 1 - s * s
        h = _half_time(r, d, c, g)
        S = 2 * np.sqrt(d) * r / np.sqrt((1 + r) * (c * _p(r) - 2 * g))
        step = (h - h_target) / (2 * S)   # dh/dr = -S / s and dr/ds = -2 s
        s = np.clip(s - step, 1e-12, 1.0)
        if np.all(np.abs(step) <= 1e-14):
            break
    return 1 - s * s


def _fast_block(m, k, v0, g, window_s, use_table: bool) -> dict[str, np.ndarray]:
    km = k / m
    d = max_compression(km, v0, g)
    A = km * d ** 1.5
    T0 = np.sqrt(d / A)
    gamma = g / A
    q = np.empty((5,) + d.shape)   # the _dimensionless rows, in units of T0 / of T0 (A/g0)^2.5
    tab = (gamma <= GAMMA_TABLE_MAX) if use_table else np.zeros(d.shape, bool)
    if np.any(tab):
        q[:, tab] = _from_table(gamma[tab])
    if not np.all(tab):
        q[:, ~tab] = _dimensionless(gamma[~tab])
    t_peak, h_star = T0 * q[0], T0 * q[1]
    hic = T0 * (A / G_MPS2) ** 2.5 * q[2]
    capped = 2 * h_star > window_s
    if np.any(capped):
        i = np.flatnonzero(capped)
        c = 0.8 * A[i]
        half = np.full(len(i), 0.5 * window_s)
        r_star = _r_star(gamma[i])
        r_cap = _r_for_half_time(half, d[i], c, g[i], r_star)
        hic[i] = _hic_at(r_cap, d[i], c, g[i], half)
    return {"peak_accel_g": A / G_MPS2, "pulse_width_ms": 2e3 * t_peak, "max_compression_mm": d * 1e3,
            "time_to_peak_ms": 1e3 * t_peak, "peak_force_N": k * d ** 1.5, "hic15": hic,
            "loading_jerk_g_per_ms": 0.8 * A / G_MPS2 / (T0 * (q[3] - q[4]) * 1e3)}


def _fallback_one(m, k, v0, g, window_s) -> dict[str, float]:
    """One near-zero-speed case by the reference solution and a dense sampled HIC."""
    from hertz_head_drop.engines.hertz.reference import peaks, peaks_gravity, history, history_gravity
    from hertz_head_drop.engines.metrics import hic as sampled_hic
    p = peaks_gravity(m, k, v0, g) if g > 0 else peaks(m, k, v0)
    tau = float(p.pulse_width_s)
    t = np.linspace(0.0, tau, 4001)
    a = (history_gravity(m, k, v0, g, t) if g > 0 else history(m, k, v0, t))[2] / G_MPS2
    A = float(p.peak_accel_mps2)
    half_at = lambda frac: 0.5 * tau - float(np.interp(frac * A, a[:2001] * G_MPS2, t[:2001]))  # rising edge
    return {"peak_accel_g": A / G_MPS2, "pulse_width_ms": tau * 1e3, "max_compression_mm": float(p.max_compression_m) * 1e3,
            "time_to_peak_ms": float(p.time_to_peak_s) * 1e3, "peak_force_N": float(p.peak_force_N),
            "hic15": sampled_hic(t, a, window_s),
            "loading_jerk_g_per_ms": 0.8 * A / G_MPS2 / ((half_at(0.1) - half_at(0.9)) * 1e3)}


def hertz_metrics(mass_kg, stiffness_N_per_m1p5, v0_mps, gravity_mps2=0.0, window_s: float = HIC_WINDOW_S,
                  chunk: int = 65536, use_table: bool = True) -> dict[str, np.ndarray]:
    """Exact metrics of every case (arrays broadcast together), as :data:`FAST_METRICS`.

    gravity_mps2 = 0 is the paper's Eq. 1; > 0 keeps gravity during contact. Units as in
    :data:`engines.metrics.METRIC_UNITS` (accelerations in g = 9.81 m/s^2). Cases are
    processed ``chunk`` at a time so that memory stays ~ chunk x N_NODES x 8 bytes per
    temporary.
    """
    arrs = np.broadcast_arrays(*(np.asarray(a, float) for a in (mass_kg, stiffness_N_per_m1p5, v0_mps, gravity_mps2)))
    shape = arrs[0].shape
    m, k, v0, g = (a.ravel() for a in arrs)
    for name, arr in (("mass_kg", m), ("stiffness_N_per_m1p5", k), ("v0_mps", v0)):
        bad = ~(np.isfinite(arr) & (arr > 0))
        if np.any(bad):
            raise ValueError(f"hertz fast: {name} must be finite and > 0, got {arr[bad][:3].tolist()}; fix the input")
    if np.any(~np.isfinite(g) | (g < 0)):
        raise ValueError(f"hertz fast: gravity_mps2 must be finite and >= 0, got {g[~np.isfinite(g) | (g < 0)][:3].tolist()}")
    out = {q: np.empty(m.shape) for q in FAST_METRICS}
    km = k / m
    d = max_compression(km, v0, g)
    slow = 1 - 2.5 * g / (km * d ** 1.5) < GAMMA_MARGIN    # gamma = g / A near 0.4: v0 nearly 0
    fast = np.flatnonzero(~slow)
    for i0 in range(0, len(fast), chunk):
        idx = fast[i0:i0 + chunk]
        blk = _fast_block(m[idx], k[idx], v0[idx], g[idx], window_s, use_table)
        for q in FAST_METRICS:
            out[q][idx] = blk[q]
    for i in np.flatnonzero(slow):
        one = _fallback_one(float(m[i]), float(k[i]), float(v0[i]), float(g[i]), window_s)
        for q in FAST_METRICS:
            out[q][i] = one[q]
    return {q: v.reshape(shape) for q, v in out.items()}


def scene_metrics(scene, contact_gravity: bool = True) -> dict[str, float]:
    """:func:`hertz_metrics` of one DropScene, as floats (the keys of :data:`FAST_METRICS`)."""
    g = scene.gravity_mps2 if contact_gravity else 0.0
    r = hertz_metrics(scene.mass_kg, scene.stiffness_N_per_m1p5, scene.v0_mps, g)
    return {q: float(v) for q, v in r.items()}
