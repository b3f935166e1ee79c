"""check_model's grading of one drop: the reference scene (the age group's Hertz law with the
model head's mass), the first impact, the measurable metrics, the force-law fit, the rigid-contact
and corridor look-ups, the exported-parameter reader. No I/O, no argparse.

The first impact (:func:`first_impact`) ends where the contact force falls below
``STRIKE_FORCE_FRAC`` of its peak; a later force above ``REST_G`` head weights is a second
strike (cut off and named), below it the head resting. The force law (:func:`force_law_fit`)
is F = k_eff x^1.5 by least squares on the loading branch, and k = 4/3 E* sqrt(R) (paper Eq. 2)
inverted for the radius the measured law implies.
"""
from __future__ import annotations

import math
from dataclasses import replace
from pathlib import Path

import numpy as np

from hertz_head_drop import engines
from hertz_head_drop.engines.metrics import hic, metrics
from hertz_head_drop.engines.user_model import CheckError, _one_line
from hertz_head_drop.scenes import G_MPS2, EngineSettings, registry

DEFAULT_HEIGHTS_M = (0.15, 0.30)
GRADED = ("peak_accel_g", "pulse_width_ms", "max_compression_mm", "hic15")
REPORTED = GRADED + ("time_to_peak_ms", "peak_force_N")
CLIP_FACTOR = 3.0   # figures: y-range capped at this multiple of the Hertz peak
TILT_LIMIT_DEG = 10.0      # a head turning more than this during its graded impact is flagged
ECCENTRIC_LIMIT = 0.9      # strike effective mass / head mass below this: the off-centre strike is flagged
                           # (a 10 % mass deficit moves the Hertz peak acceleration by ~4 %, a ~ (k/m)^0.4)
STRIKE_FORCE_FRAC = 1e-3   # a contact force above this fraction of the peak counts as a strike
REST_G = 2.0               # a later force below this (head mass x g) is the head resting, not a second strike
ROTATED_DEG = 1.0          # a head turned less than this during its first pulse has not rotated


def _tolerances(tol_pct: float, hic_tol_pct: float) -> dict[str, float]:
    return {"peak_accel_g": tol_pct, "pulse_width_ms": tol_pct, "max_compression_mm": tol_pct, "hic15": hic_tol_pct}


def reference_scene(subject: str, surface: str, height_m: float, mass_kg: float, timestep_s: float):
    """The age group's Hertz law (k as the registry gives it on ``surface``) with the model's mass."""
    sc = registry.drop(subject, surface, height_m, settings=EngineSettings(timestep_s=timestep_s))
    k = sc.stiffness_N_per_m1p5
    return sc.with_(head=replace(sc.head, mass_kg=mass_kg, stiffness_N_per_m1p5=k),
                    name=f"check_{sc.head.name}_{surface}_{round(height_m * 100):d}cm")


def _safe_metrics(tr) -> tuple[dict, str]:
    """metrics(), or the measurable subset when the head never leaves the plane."""
    try:
        return metrics(tr), ""
    except ValueError as e:
        sel = tr.t_s >= 0
        a_g = tr.a_mps2 / G_MPS2
        i = int(np.argmax(np.where(sel, a_g, -np.inf)))
        out = {"peak_accel_g": float(a_g[i]), "pulse_width_ms": math.nan,
               "max_compression_mm": float(tr.x_m.max()) * 1e3, "time_to_peak_ms": float(tr.t_s[i]) * 1e3,
               "peak_force_N": float(tr.force_N[sel].max()), "hic15": hic(tr.t_s, a_g),
               "loading_jerk_g_per_ms": math.nan, "rebound_velocity_ratio": 0.0}
        if tr.x_m.max() <= 0:
            return out, ("the head never penetrated the plane (a rigid, impulsive contact): compression 0, "
                         "pulse width undefined")
        if "still in contact" in str(e):
            return out, (f"the head did not rebound within the {tr.t_s[-1] * 1e3:.0f} ms simulated: the contact "
                         "absorbed the impact (a heavily damped contact such as MuJoCo's default solref 0.02 1 is "
                         "critically damped) or it is still on the plane; pulse width undefined (duration_s=S "
                         "simulates longer)")
        return out, f"{_one_line(e)}; pulse width undefined"


def first_impact(tr) -> tuple:
    """The first impact of a drop: (trajectory, note). A second strike (the contact force back
    above STRIKE_FORCE_FRAC of its peak after falling below it, e.g. a head that rotated onto
    another point) is cut off and named; if the head's centre had not risen back to its
    touchdown height when the first force pulse ended (it rotated), that impact ends with its
    force (x set just below 0 there, so pulse width is the force pulse and compression the
    centre's drop within it)."""
    from hertz_head_drop.engines.base import Trajectory
    F, t = tr.force_N, tr.t_s
    if not len(F) or not F.max() > 0:
        return tr, ""
    on = F > STRIKE_FORCE_FRAC * F.max()
    j0 = int(np.argmax(on))
    off = np.flatnonzero(~on[j0:])
    if not len(off):
        return tr, ""
    j1 = j0 + int(off[0])
    if "tilt_deg" in tr.info:   # the turn during the first force pulse (not the tumble after it)
        tr.info["impact_tilt_deg"] = float(np.max(tr.info["tilt_deg"][:j1 + 1]))
    later = np.flatnonzero(on[j1:])
    if not len(later):
        return tr, ""
    k2 = j1 + int(later[0])
    pk2_g = float(F[k2:].max() / tr.mass_kg / G_MPS2)
    x = tr.x_m[:k2].copy()
    n = k2
    how = ""
    if not (x[j1:] <= 0).any():
        x[j1] = -1e-12
        n = j1 + 1
        turned = float(tr.info.get("impact_tilt_deg", math.nan))
        why = ("it rotated" if turned > ROTATED_DEG else
               f"it turned {turned:.1f} deg, so not by rotation: the body behind it held it down"
               if math.isfinite(turned) else "it had not rebounded")
        how = (f"; the head's centre had not risen back to its touchdown height when that force ended ({why}), "
               "so the first impact ends with its force"
               + (" and its compression is partly rotation" if turned > ROTATED_DEG else ""))
    if pk2_g < REST_G:   # the head lying on the floor under its weight (about 1 g), not a strike
        info = dict(tr.info, rest_after_ms=float(t[k2]) * 1e3, rest_g=pk2_g, first_impact_end_ms=float(t[j1]) * 1e3)
        cut = Trajectory(t_s=t[:n], x_m=x[:n], v_mps=tr.v_mps[:n], a_mps2=tr.a_mps2[:n], force_N=F[:n],
                         mass_kg=tr.mass_kg, engine=tr.engine, scene=tr.scene, contact_gravity=tr.contact_gravity,
                         info=info)
        return cut, (f"the head came to rest on the surface from {t[k2] * 1e3:.1f} ms (at most {pk2_g:.3g} g, below "
                     f"{REST_G:g} g: not a second strike); the first impact (force pulse to {t[j1] * 1e3:.1f} ms) is "
                     f"graded{how}")
    info = dict(tr.info, second_strike_ms=float(t[k2]) * 1e3, second_strike_peak_g=pk2_g,
                first_impact_end_ms=float(t[j1]) * 1e3)
    if "tilt_deg" in info:
        info["max_tilt_deg"] = float(np.max(info["tilt_deg"][:n]))
    cut = Trajectory(t_s=t[:n], x_m=x[:n], v_mps=tr.v_mps[:n], a_mps2=tr.a_mps2[:n], force_N=F[:n],
                     mass_kg=tr.mass_kg, engine=tr.engine, scene=tr.scene, contact_gravity=tr.contact_gravity, info=info)
    return cut, (f"second strike at {t[k2] * 1e3:.1f} ms after touchdown (peak {pk2_g:.4g} g), not graded: the "
                 f"first impact (force pulse to {t[j1] * 1e3:.1f} ms) is graded{how}")


RIGID_PULSE_STEPS = 3   # a force pulse this many steps long or shorter: the contact is rigid


def _rigid_note(tr, dt: float) -> str:
    """A rigid (impulsive) contact stops the head within a step or two: its peak is about
    v0/dt, set by the timestep, not by the head (e.g. PyBullet without contactStiffness)."""
    F = tr.force_N
    if not len(F) or not F.max() > 0:
        return ""
    n = int(np.sum(F > STRIKE_FORCE_FRAC * F.max()))
    if n > RIGID_PULSE_STEPS:
        return ""
    v0 = float(tr.info.get("v0_mps", math.nan))
    pk = float(F.max() / tr.mass_kg / G_MPS2)
    return (f"the contact is rigid: the head stopped within {n} step(s) of {dt:g} s, so its peak ({pk:.4g} g; "
            f"v0/dt = {v0 / dt / G_MPS2:.4g} g) is set by the timestep, not by the head, and is no measure of it; "
            "give the head a compliant contact (e.g. apply=... an exported calibration)")


def force_law_fit(tr, E_star_Pa: float) -> dict:
    """Fit the loading branch: F = k_eff x^1.5 (least squares) and F = c x^n (log-log);
    invert k = 4/3 E* sqrt(R) for the radius that the measured law implies."""
    x, v, F = tr.x_m, tr.v_mps, tr.force_N
    sel = (x > 0) & (v > 0) & (F > 0)
    if sel.sum() < 4:
        return {"k_eff_N_per_m1p5": math.nan, "exponent": math.nan, "radius_from_force_m": math.nan, "n_points": int(sel.sum())}
    xs, Fs = x[sel], F[sel]
    k_eff = float(np.sum(Fs * xs ** 1.5) / np.sum(xs ** 3))
    big = xs > 0.05 * xs.max()
    n = float(np.polyfit(np.log(xs[big]), np.log(Fs[big]), 1)[0]) if big.sum() >= 3 else math.nan
    return {"k_eff_N_per_m1p5": k_eff, "exponent": n, "radius_from_force_m": (0.75 * k_eff / E_star_Pa) ** 2,
            "n_points": int(sel.sum())}


def _corridor(subject: str, surface: str, height_m: float) -> dict:
    from hertz_head_drop.compare.engine_runs import _test_refs
    if surface != "aluminium":
        return {}
    scen = f"{registry.canonical_subject(subject)}_aluminium_{round(height_m * 100):d}cm"
    # quantity -> (mean, sd, label) of the all-direction test values (Tables 5-9); the
    # per-direction corridors of Tables 12-15 are in the run_all report
    return {q: next(r for r in refs if "," not in r[2]) for q, refs in _test_refs().get(scen, {}).items()
            if any("," not in r[2] for r in refs)}


def model_engines() -> list[str]:
    """The engines that can read, drop and patch a user's model."""
    return [b.name for b in engines.backends() if b.offers("isolate")]


def load_params(path, engine: str, subject: str) -> dict:
    """Read an exported parameter JSON (calibration/export.py) and check it fits the run."""
    from hertz_head_drop.calibration.params_file import ParamsFileError, load
    path = Path(path)
    try:  # shared checks: missing/corrupt file, other engine, missing numbers; warns on a version change
        params = load(path, engine=engine)
    except ParamsFileError as e:
        raise CheckError(f"check_model: apply=... {_one_line(e)}") from None
    want = registry.canonical_subject(subject)
    if params.get("subject") != want:
        raise CheckError(f"check_model: {path.name} was calibrated for subject {params.get('subject')!r}, not {want!r}; "
                         f"export with subject={subject} or check with subject={params.get('subject')}")
    return params

