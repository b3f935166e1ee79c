"""Impact metrics from any :class:`engines.Trajectory`.

Peak acceleration is contact force / head mass in g (g = 9.81 m/s^2, the paper's
value), what a head accelerometer reads. Pulse width is the contact duration: from the
instant the compression x crosses 0 going in to the instant it crosses 0 coming out
(linear interpolation between samples). HIC15 follows the usual definition
``max (t2 - t1) [mean a over (t1, t2)]^2.5`` (a in g, t in s, t2 - t1 <= 15 ms).
Loading-phase jerk is the mean slope of a(t) between 10 % and 90 % of the peak on the
rising edge (g/ms). SAE J211 / ISO 6487 CFC filtering is available for sampled traces.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import signal

from hertz_head_drop.engines.base import Trajectory
from hertz_head_drop.scenes import G_MPS2

METRIC_UNITS = {
    "peak_accel_g": "g",
    "pulse_width_ms": "ms",
    "max_compression_mm": "mm",
    "time_to_peak_ms": "ms",
    "peak_force_N": "N",
    "hic15": "-",
    "loading_jerk_g_per_ms": "g/ms",
    "rebound_velocity_ratio": "-",
}


def _crossing(t: np.ndarray, x: np.ndarray, i0: int, i1: int) -> float:
    """Time where x crosses 0 between samples i0 and i1 (linear interpolation); the callers pass
    a pair on either side of the surface (one x <= 0, the other > 0), so x1 != x0."""
    x0, x1 = x[i0], x[i1]
    return float(t[i0] + (t[i1] - t[i0]) * (0.0 - x0) / (x1 - x0))


def contact_interval(traj: Trajectory) -> tuple[float, float]:
    """(t_start, t_end) of the first contact, s. Raises if there is no complete contact."""
    t, x = traj.t_s, traj.x_m
    inside = x > 0
    if not inside.any():
        raise ValueError(f"{traj.engine}/{traj.scene}: the head never touched the surface")
    i_first = int(np.argmax(inside))
    t_start = float(t[0]) if i_first == 0 else _crossing(t, x, i_first - 1, i_first)
    after = ~inside[i_first:]
    if not after.any():
        raise ValueError(f"{traj.engine}/{traj.scene}: the head is still in contact at the end of the "
                         "trajectory; simulate longer (EngineSettings.duration_s)")
    i_last = i_first + int(np.argmax(after))  # first sample out of contact
    return t_start, _crossing(t, x, i_last - 1, i_last)


def hic(t_s: np.ndarray, a_g: np.ndarray, max_window_s: float = 0.015) -> float:
    """HIC = max over windows (t2-t1 <= max_window_s) of (t2-t1) [mean a]^2.5.

    a in g, t in s; the integral is the trapezoid rule on the samples; every pair of
    samples is a candidate window. Exact over all pairs, vectorised in blocks; windows
    are searched only between the samples bounding the non-zero part of a (an optimal
    window never starts or ends on a stretch where a = 0: dropping that stretch keeps
    the integral I and shrinks dt, and I^2.5 / dt^1.5 grows).
    """
    t = np.asarray(t_s, float)
    a = np.clip(np.asarray(a_g, float), 0, None)
    nz = np.flatnonzero(a > 0)
    if len(nz) == 0:
        return 0.0
    lo, hi = max(int(nz[0]) - 1, 0), min(int(nz[-1]) + 2, len(t))
    t, a = t[lo:hi], a[lo:hi]
    n = len(t)
    if n < 2:
        return 0.0
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (a[1:] + a[:-1]) * np.diff(t))])
    j_end = np.searchsorted(t, t + max_window_s * (1 + 1e-12), side="right")  # exclusive, per start i
    best = 0.0
    block = max(1, 100_000 // n)
    for i0 in range(0, n - 1, block):
        i = np.arange(i0, min(i0 + block, n - 1))
        span = int(j_end[i].max()) - i0
        j = np.minimum(i0 + np.arange(1, span + 1), n - 1)[None, :]
        ii = i[:, None]
        valid = (j > ii) & (j < j_end[i][:, None])
        dt = np.where(valid, t[j] - t[ii], 1.0)
        avg = np.clip((cum[j] - cum[ii]) / dt, 0.0, None)
        val = np.where(valid, dt * avg ** 2.5, 0.0)
        best = max(best, float(val.max()))
    return best


def _hic_loop(t_s: np.ndarray, a_g: np.ndarray, max_window_s: float = 0.015) -> float:
    """The plain O(N * window) loop over every sample pair; kept to check :func:`hic`."""
    t = np.asarray(t_s, float)
    a = np.clip(np.asarray(a_g, float), 0, None)
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (a[1:] + a[:-1]) * np.diff(t))])
    best = 0.0
    for i in range(len(t) - 1):
        j_end = int(np.searchsorted(t, t[i] + max_window_s * (1 + 1e-12), side="right"))
        if j_end <= i + 1:
            continue
        dt = t[i + 1:j_end] - t[i]
        best = max(best, float(np.max(dt * ((cum[i + 1:j_end] - cum[i]) / dt) ** 2.5)))
    return best


def cfc_filter(a: np.ndarray, sample_rate_hz: float, cfc: float = 1000.0) -> np.ndarray:
    """SAE J211 / ISO 6487 channel-frequency-class filter.

    2-pole Butterworth with wd = 2 pi CFC 2.0775 (pre-warped), run forward then
    backward (phaseless, 4-pole overall).
    """
    T = 1.0 / sample_rate_hz
    wd = 2 * math.pi * cfc * 2.0775
    wa = math.sin(wd * T / 2) / math.cos(wd * T / 2)
    a0 = wa ** 2 / (1 + math.sqrt(2) * wa + wa ** 2)
    a1, a2 = 2 * a0, a0
    b1 = -2 * (wa ** 2 - 1) / (1 + math.sqrt(2) * wa + wa ** 2)
    b2 = (-1 + math.sqrt(2) * wa - wa ** 2) / (1 + math.sqrt(2) * wa + wa ** 2)
    b = [a0, a1, a2]
    den = [1.0, -b1, -b2]
    return signal.filtfilt(b, den, np.asarray(a, float), padtype="even")


def metrics(traj: Trajectory, cfc: float | None = None) -> dict[str, float]:
    """All scalar metrics of one trajectory (see module docstring for definitions)."""
    t, a_g = traj.t_s, traj.a_mps2 / G_MPS2
    if cfc is not None:
        a_g = cfc_filter(a_g, 1.0 / float(np.median(np.diff(t))), cfc)
    t0, t1 = contact_interval(traj)
    sel = (t >= t0 - 1e-12) & (t <= t1 + 1e-12)
    i_pk = int(np.argmax(np.where(sel, a_g, -np.inf)))
    peak = float(a_g[i_pk])
    # rising edge 10-90 %
    rise = np.arange(len(t))[sel & (np.arange(len(t)) <= i_pk)]
    jerk = math.nan
    if len(rise) >= 3 and peak > 0:
        ar, tr = a_g[rise], t[rise]
        t10 = float(np.interp(0.1 * peak, ar, tr)) if np.all(np.diff(ar) >= 0) else float(tr[np.argmax(ar >= 0.1 * peak)])
        t90 = float(np.interp(0.9 * peak, ar, tr)) if np.all(np.diff(ar) >= 0) else float(tr[np.argmax(ar >= 0.9 * peak)])
        if t90 > t10:
            jerk = 0.8 * peak / ((t90 - t10) * 1e3)
    v_in = float(np.interp(t0, t, traj.v_mps))
    v_out = float(np.interp(t1, t, traj.v_mps))
    return {
        "peak_accel_g": peak,
        "pulse_width_ms": (t1 - t0) * 1e3,
        "max_compression_mm": float(np.max(traj.x_m)) * 1e3,
        "time_to_peak_ms": (float(t[i_pk]) - t0) * 1e3,
        "peak_force_N": float(np.max(traj.force_N[sel])),
        "hic15": hic(t, a_g),
        "loading_jerk_g_per_ms": jerk,
        "rebound_velocity_ratio": -v_out / v_in if v_in != 0 else math.nan,
    }


def curve_rms_pct(traj: Trajectory, ref: Trajectory) -> float:
    """RMS of a(t) - a_ref(t) over the reference contact, as % of the reference peak.

    Both traces are aligned at their own contact start; ``traj`` is interpolated onto
    the reference samples (zero outside its contact).
    """
    t0, _ = contact_interval(traj)
    r0, r1 = contact_interval(ref)
    tr = ref.t_s[(ref.t_s >= r0) & (ref.t_s <= r1)]
    ar = np.interp(tr, ref.t_s, ref.a_mps2)
    a = np.interp(tr - r0 + t0, traj.t_s, traj.a_mps2, left=0.0, right=0.0)
    return float(np.sqrt(np.mean((a - ar) ** 2)) / np.max(ar) * 100.0)


ERR_KEYS = ("peak_accel_err_pct", "pulse_width_err_pct", "max_compression_err_pct")


def worst_err_pct(achieved) -> float:
    """Largest |error vs Hertz| in % over the heights of a calibration's ``achieved`` rows
    (peak acceleration, pulse width, max compression)."""
    return max(abs(a[k]) for a in achieved for k in ERR_KEYS)
