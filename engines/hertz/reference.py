"""Analytic Hertz reference for a sphere striking a half-space.

Paper Eq. 1 (no gravity during contact)::

    m x'' = -k x^(3/2),  x(0) = 0,  x'(0) = v0

Energy integral: v^2 = v0^2 (1 - w), w = (x/d)^(5/2), d = (5 m v0^2 / 4k)^(2/5), so

    t(x) = (d/v0) (2/5) B(w; 2/5, 1/2)

with B the (non-regularised) incomplete beta function; the history x(t) is exact via
``scipy.special.betaincinv``; the contact lasts tau = (4/5) B(2/5, 1/2) d / v0
= 2.9432 d / v0 and is symmetric about t = tau/2.

Physical drop (gravity kept during contact)::

    m x'' = m g - k x^(3/2)

Max compression from the energy balance (2/5) k d^(5/2) - m g d = m v0^2 / 2 (root),
time to max compression by quadrature of the energy integral (Gauss-Jacobi weight for
the 1/sqrt end singularity), history by a DOP853 solution at rtol 1e-12 (the system is
conservative, so the unloading half mirrors the loading half).
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy import integrate, optimize, special

from hertz_head_drop.engines.base import Trajectory
from hertz_head_drop.scenes import DropScene, SceneError

_A, _B = 0.4, 0.5
BETA_COMPLETE = float(special.beta(_A, _B))  # B(2/5, 1/2) = 3.6790...
PULSE_COEF = 0.8 * BETA_COMPLETE             # tau = PULSE_COEF * d / v0  (= 2.9432)
# Pulse width in the paper's form tau = C (m^2 / (v k^2))^(1/5) (Eq. 4 / A-1); exact C
# follows from d; the paper (after Abrate 2001) prints 3.2145.
PULSE_COEF_MKV = PULSE_COEF * 1.25 ** 0.4    # = 3.2181
PULSE_COEF_ABRATE = 3.2145
G0_MPS2 = 9.80665  # standard gravity, m/s^2, for converting accelerations to g


@dataclass(frozen=True)
class HertzPeaks:
    """Closed-form response (arrays broadcast over the inputs).

    max_compression_m: d; peak_force_N: k d^1.5; peak_accel_mps2: k d^1.5 / m;
    pulse_width_s: contact duration; time_to_peak_s: time of max compression (= of
    peak force); contact_gravity: whether gravity acted during contact.
    """

    max_compression_m: np.ndarray
    peak_force_N: np.ndarray
    peak_accel_mps2: np.ndarray
    pulse_width_s: np.ndarray
    time_to_peak_s: np.ndarray
    contact_gravity: bool


def _check_inputs(m, k, v0):
    m, k, v0 = (np.asarray(a, dtype=float) for a in (m, k, v0))
    for name, arr in (("mass_kg", m), ("stiffness_N_per_m1p5", k), ("v0_mps", v0)):
        bad = ~(np.isfinite(arr) & (arr > 0))
        if np.any(bad):
            raise SceneError(f"hertz: {name} must be finite and > 0, got {arr[bad].ravel()[:3].tolist()}")
    return m, k, v0


def max_compression(m, k, v0):
    """d = (5 m v0^2 / (4 k))^(2/5), m. Eq. 1 without gravity."""
    m, k, v0 = _check_inputs(m, k, v0)
    return (1.25 * m * v0 ** 2 / k) ** 0.4


def peaks(m, k, v0) -> HertzPeaks:
    """Closed-form peaks of paper Eq. 1 (no gravity); vectorised over m, k, v0."""
    m, k, v0 = _check_inputs(m, k, v0)
    d = (1.25 * m * v0 ** 2 / k) ** 0.4
    f = k * d ** 1.5
    tau = PULSE_COEF * d / v0
    return HertzPeaks(d, f, f / m, tau, tau / 2, contact_gravity=False)


def _gravity_dmax(km: float, v0: float, g: float) -> float:
    # (2/5) km d^{5/2} - g d - v0^2/2 = 0, single positive root above the no-gravity d
    fun = lambda d: 0.4 * km * d ** 2.5 - g * d - 0.5 * v0 ** 2
    lo = (1.25 * v0 ** 2 / km) ** 0.4
    hi = lo
    while fun(hi) < 0:
        hi *= 1.5
    return optimize.brentq(fun, lo, hi, xtol=1e-300, rtol=4 * np.finfo(float).eps, maxiter=500)


def _gravity_time_to_peak(km: float, d: float, g: float) -> float:
    """Time from contact to max compression d with gravity during contact, s.

    With x = d r^2 the energy integral t = int_0^d dx / sqrt(v0^2 + 2 g x - (4/5) km x^{5/2})
    becomes int_0^1 2 sqrt(d) r / sqrt((1 + r) H(r)) (1 - r)^(-1/2) dr where
    H(r) = (4/5) km d^{3/2} (1 + r + r^2 + r^3 + r^4)/(1 + r) - 2 g is smooth and > 0,
    i.e. a Gauss-Jacobi integral with no cancellation near max compression.
    """
    c = 0.8 * km * d ** 1.5

    def smooth(r):
        p = (1 + r + r * r + r ** 3 + r ** 4) / (1 + r)
        return 2.0 * math.sqrt(d) * r / math.sqrt((1 + r) * (c * p - 2 * g))

    val, _ = integrate.quad(smooth, 0.0, 1.0, weight="alg", wvar=(0.0, -0.5),
                            epsabs=0, epsrel=1e-13, limit=200)
    return val


def peaks_gravity(m, k, v0, g: float = 9.81) -> HertzPeaks:
    """Peaks with gravity during contact (m x'' = m g - k x^1.5); vectorised by loop."""
    m, k, v0 = _check_inputs(m, k, v0)
    m, k, v0 = np.broadcast_arrays(m, k, v0)
    d = np.empty(m.shape)
    th = np.empty(m.shape)
    for idx in np.ndindex(m.shape):
        km = float(k[idx] / m[idx])
        d[idx] = _gravity_dmax(km, float(v0[idx]), g)
        th[idx] = _gravity_time_to_peak(km, float(d[idx]), g)
    f = k * d ** 1.5
    return HertzPeaks(d, f, f / m, 2 * th, th, contact_gravity=True)


@lru_cache(maxsize=4096)
def pulse_and_compression(m: float, k: float, v0: float, g: float = 9.81) -> tuple[float, float]:
    """(pulse width s, max compression m) of the law with gravity, as floats; cached
    because the engines' timestep guard asks for the same few laws on every drop."""
    p = peaks_gravity(m, k, v0, g)
    return float(p.pulse_width_s), float(p.max_compression_m)


def history(m: float, k: float, v0: float, t_s) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Exact (x, v, a_contact) of Eq. 1 at times t_s (s since contact), a = k x^1.5 / m.

    Outside [0, tau] the head is in free flight (x < 0, no force) at +-v0.
    """
    m, k, v0 = (float(a) for a in _check_inputs(m, k, v0))
    t = np.asarray(t_s, dtype=float)
    d = (1.25 * m * v0 ** 2 / k) ** 0.4
    t_half = 0.5 * PULSE_COEF * d / v0
    tau = 2 * t_half
    s = np.where(t <= t_half, t, tau - t)                # mirror the unloading half
    frac = np.clip(s / t_half, 0.0, 1.0)
    w = special.betaincinv(_A, _B, frac)
    x = d * w ** 0.4
    v = v0 * np.sqrt(np.clip(1.0 - w, 0.0, None)) * np.where(t <= t_half, 1.0, -1.0)
    before, after = t < 0, t > tau
    x = np.where(before, v0 * t, np.where(after, -v0 * (t - tau), x))
    v = np.where(before, v0, np.where(after, -v0, v))
    a = np.where(before | after, 0.0, k * np.clip(x, 0, None) ** 1.5 / m)
    return x, v, a


def history_gravity(m: float, k: float, v0: float, g: float, t_s):
    """(x, v, a_contact) with gravity during contact, from a DOP853 solution (rtol 1e-12).

    Only the loading half is integrated; the unloading half is its mirror image.
    """
    m, k, v0 = (float(a) for a in _check_inputs(m, k, v0))
    km = k / m
    d = _gravity_dmax(km, v0, g)
    t_half = _gravity_time_to_peak(km, d, g)

    def rhs(_t, y):
        return [y[1], g - km * max(y[0], 0.0) ** 1.5]

    sol = integrate.solve_ivp(rhs, (0.0, t_half), [0.0, v0], method="DOP853", rtol=1e-12,
                              atol=[1e-16, 1e-13], dense_output=True)
    t = np.asarray(t_s, dtype=float)
    tau = 2 * t_half
    s = np.clip(np.where(t <= t_half, t, tau - t), 0.0, t_half)
    y = sol.sol(s)
    x = y[0]
    v = y[1] * np.where(t <= t_half, 1.0, -1.0)
    before, after = t < 0, t > tau
    # free flight with gravity outside contact
    x = np.where(before, v0 * t + 0.5 * g * t ** 2, np.where(after, -v0 * (t - tau) + 0.5 * g * (t - tau) ** 2, x))
    v = np.where(before, v0 + g * t, np.where(after, -v0 + g * (t - tau), v))
    a = np.where(before | after, 0.0, k * np.clip(x, 0, None) ** 1.5 / m)
    return x, v, a


class HertzEngine:
    """Analytic Hertz 'engine': the exact reference trajectory for a scene.

    contact_gravity=False is the paper's Eq. 1 (closed form, betaincinv);
    contact_gravity=True is the physical drop with gravity (root + quadrature + DOP853).
    The trajectory covers [0, tau] with ``n_samples`` points (odd, so that the peak is
    a sample) and ``info`` carries the closed-form peaks.

    ``restitution`` (None or 1: elastic, the output above unchanged) selects the
    dissipative Hunt–Crossley reference F = k x^1.5 (1 + alpha xdot) of
    :mod:`.dissipative`, alpha from ``damping_formula`` (default "exact": the achieved
    restitution equals the request); :meth:`simulate` then returns its trajectory.
    """

    def __init__(self, contact_gravity: bool = True, n_samples: int = 2001, restitution: float | None = None,
                 damping_formula: str = "exact"):
        self.contact_gravity = bool(contact_gravity)
        self.n_samples = int(n_samples) | 1
        self.name = "hertz" if self.contact_gravity else "hertz_eq1"
        self.dissipative = None
        if restitution is not None and float(restitution) != 1.0:
            from hertz_head_drop.engines.hertz.dissipative import DissipativeHertzEngine
            self.dissipative = DissipativeHertzEngine(restitution=restitution, damping_formula=damping_formula,
                                                      contact_gravity=contact_gravity, n_samples=n_samples)

    def peaks(self, scene: DropScene) -> HertzPeaks:
        m, k, v0 = scene.mass_kg, scene.stiffness_N_per_m1p5, scene.v0_mps
        if self.contact_gravity:
            return peaks_gravity(m, k, v0, scene.gravity_mps2)
        return peaks(m, k, v0)

    def simulate(self, scene: DropScene) -> Trajectory:
        if self.dissipative is not None:
            return self.dissipative.simulate(scene)
        m, k, v0 = scene.mass_kg, scene.stiffness_N_per_m1p5, scene.v0_mps
        p = self.peaks(scene)
        tau = float(p.pulse_width_s)
        t = np.linspace(0.0, tau, self.n_samples)
        if self.contact_gravity:
            x, v, a = history_gravity(m, k, v0, scene.gravity_mps2, t)
        else:
            x, v, a = history(m, k, v0, t)
        return Trajectory(t_s=t, x_m=x, v_mps=v, a_mps2=a, force_N=a * m, mass_kg=m,
                          engine=self.name, scene=scene.name, contact_gravity=self.contact_gravity,
                          info={"stiffness_N_per_m1p5": k, "v0_mps": v0,
                                "exact": {"max_compression_m": float(p.max_compression_m),
                                          "peak_force_N": float(p.peak_force_N),
                                          "peak_accel_mps2": float(p.peak_accel_mps2),
                                          "pulse_width_s": tau,
                                          "time_to_peak_s": float(p.time_to_peak_s)}})
