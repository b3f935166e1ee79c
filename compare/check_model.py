"""Check your own model: drop-test the head of an MJCF or URDF model and grade it
against the Hertz law of an infant age group and the infant corridors.

    python compare/check_model.py MODEL (--body NAME | --geom NAME) --subject GROUP
        [--engine mujoco|pybullet] [--heights 0.15,0.30] [--surface aluminium]
        [--apply PARAMS.json] [--out DIR] [--tol-pct 5] [--hic-tol-pct 10]
        [--timestep 1e-4] [--mass KG] [--whole-model]
    python compare/check_model.py MODEL (--body NAME | --geom NAME) --protocol NAME [--subject GROUP]
    python compare/check_model.py --protocol list

The head (the named body with all its collision geoms, or the named geom alone) is taken
out of the model as a free rigid body with its own mass, inertia and collision geometry
and dropped without rotation from each height (the isolated-head protocol dummy heads are
certified with). The reference is the age group's calibrated Hertz law (its k, on the
surface as ``scenes.registry.drop`` gives it) with the *model head's* mass, gravity kept
during contact. ``--apply`` patches exported contact parameters (calibration/export.py)
into the model, writes the patched file next to the report and re-runs the check on it.
A MuJoCo head attached to a body is also graded, by default, in the whole model falling head first
from each height onto the model's own floor (``--scenario drop:lead:H``); ``--scenario`` grades
falls of your own (drop:SITE:H, topple:DIR[:DEG], keyframe:NAME, state:FILE.json) against the
exact force law in the same model and fall, and ``--isolated-only`` keeps the isolated test alone.
``--whole-model`` (MuJoCo) drops the whole model with the head leading on a plane of its own, grades its native
head contact against the exact force-law contact (F = k x^1.5 applied each step) in the same
model, and reports the effective mass at the contact; with ``--apply`` a second patched
model is written for that impact (``*_patched_whole.xml``). This stage is part of the verdict.

``--protocol NAME`` (compare/protocols.py, data/protocols.csv) runs a certification drop: the
protocol's heights and surface, SAE J211 CFC 1000, and grades the peak resultant corridor,
unimodality/ringing and the duration rule, each with its measured value (the off-axis limit is
not graded: the drop records the normal force only, and the verdict line says so); with
``--subject`` the age-group check runs too (on the protocol's heights and surface) and both
verdicts count. The impact site is recorded but not applied (the isolated drop strikes the
head's underside).

Outputs in --out (default results/check_model/): check.csv, check.json, report.md,
figures/check_accel.png, figures/check_force_compression.png, the patched model; protocol.csv
with --protocol.
Exit code: 0 every graded metric passes, 1 some fail, 2 bad input.
"""
from __future__ import annotations

import argparse
import math
import sys
from dataclasses import replace
from pathlib import Path


import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from hertz_head_drop import io  # noqa: E402
from hertz_head_drop.engines.metrics import METRIC_UNITS, curve_rms_pct, hic, metrics  # noqa: E402
from hertz_head_drop import engines  # noqa: E402
from hertz_head_drop.engines import EngineError  # noqa: E402
from hertz_head_drop.engines.user_model import CheckError, _one_line  # noqa: E402
from hertz_head_drop.engines.base import MIN_STEPS_PER_PULSE  # noqa: E402
from hertz_head_drop.engines.hertz import HertzEngine, peaks_gravity, pulse_and_compression  # noqa: E402
from hertz_head_drop.scenes import G_MPS2, EngineSettings, SceneError, registry  # noqa: E402
from hertz_head_drop.calibration.restitution_args import add_restitution_args, check_restitution_args  # noqa: E402

DEFAULT_HEIGHTS_M = (0.15, 0.30)
DEFAULT_TIMESTEP_S = 1e-4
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
                         "critically damped) or it is still on the plane; pulse width undefined (--duration S "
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
            "give the head a compliant contact (e.g. --apply an exported calibration)")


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
        raise CheckError(f"check_model: --apply {_one_line(e)}") from None
    want = registry.canonical_subject(subject)
    if params.get("subject") != want:
        raise CheckError(f"check_model: {path.name} was calibrated for subject {params.get('subject')!r}, not {want!r}; "
                         f"export with --subject {subject} or check with --subject {params.get('subject')}")
    return params


class Checker:
    """One check run: isolate the head, drop it from each height, grade against Hertz."""

    def __init__(self, engine: str, subject: str, surface: str, heights_m, timestep_s: float,
                 tol_pct: float, hic_tol_pct: float, restitution: float | None = None,
                 damping_formula: str = "exact", impact_site: str | None = None, package_roots=None,
                 duration_s: float | None = None):
        self.engine, self.subject, self.surface = engine, subject, surface
        self.impact_site, self.package_roots, self.duration_s = impact_site, package_roots, duration_s
        # the reference: elastic Hertz, or the dissipative Hunt-Crossley law (engines/hertz/dissipative.py)
        self.hertz_kw = {"restitution": restitution, "damping_formula": damping_formula}
        self.backend = engines.backend(engine)
        self.heights = list(heights_m)
        self.dt = float(timestep_s)
        self.tol = _tolerances(tol_pct, hic_tol_pct)

    def isolate(self, path, body, geom, mass):
        """The head out of the model, turned so that the impact site strikes (engines.user_model)."""
        from hertz_head_drop.engines.user_model import turn_to_site
        kw = {"package_roots": self.package_roots} if self.package_roots else {}
        return turn_to_site(self.backend.isolate(path, body=body, geom=geom, mass_kg=mass, **kw), self.impact_site)

    def duration(self, tau: float) -> float:
        """Simulated time after touchdown, s: ``--duration``, else 10 Hertz pulses (at least 0.1 s)."""
        return float(self.duration_s) if self.duration_s else max(10 * tau, 0.1)

    def simulate(self, head, h, tau, contact_override=None):
        return self.backend.simulate_head(head, h, self.dt, G_MPS2, self.duration(tau),
                                          contact_override=contact_override)

    def run(self, head, stage: str, contact_override=None) -> dict:
        rows, traces, fits, notes = [], {}, [], []
        hz = HertzEngine(contact_gravity=True, **self.hertz_kw)
        for h in self.heights:
            sc = reference_scene(self.subject, self.surface, h, head.mass_kg, self.dt)
            tau, _ = pulse_and_compression(sc.mass_kg, sc.stiffness_N_per_m1p5, sc.v0_mps, sc.gravity_mps2)
            if tau / self.dt < MIN_STEPS_PER_PULSE:
                raise CheckError(f"check_model: --timestep {self.dt:g} s gives {tau / self.dt:.1f} steps over the "
                                 f"{tau * 1e3:.2f} ms Hertz pulse at {h:g} m; use --timestep {tau / MIN_STEPS_PER_PULSE:.2g} "
                                 "or less (e.g. 1e-4)")
            ref = hz.simulate(sc)
            override = contact_override(h) if callable(contact_override) else contact_override
            tr = self.simulate(head, h, tau, override)
            self._grade(stage, h, sc, tr, ref, rows, traces, fits, notes)
        return {"rows": rows, "traces": traces, "fits": fits, "notes": notes}

    def _grade(self, stage, h, sc, tr, ref, rows, traces, fits, notes) -> tuple[dict, dict]:
        """Metrics of one drop against Hertz and the corridors: appends the tidy rows, the force-law
        fit, the traces and any note; returns (model metrics, Hertz metrics)."""
        tr, strike = first_impact(tr)
        ref, _ = first_impact(ref)
        m, note = _safe_metrics(tr)
        mh = metrics(ref)
        for n_ in (strike, note):
            if n_:
                notes.append(f"{stage} {h:g} m: {n_}")
        rigid = _rigid_note(tr, self.dt)
        if rigid:
            notes.append(f"{stage} {h:g} m: {rigid}")
        tilt = float(tr.info.get("impact_tilt_deg", tr.info.get("max_tilt_deg", 0.0)))
        if tilt > TILT_LIMIT_DEG:
            notes.append(f"{stage} {h:g} m: the head turned {tilt:.1f} deg during the graded impact (limit "
                         f"{TILT_LIMIT_DEG:g} deg): the contact point moved and the compression (its centre's drop) "
                         "is partly rotation; the impact is not a centred Hertz strike "
                         + ("(the pose is the tool's head-leading one: --scenario grades a fall of your own)"
                            if stage == "whole_model" else "(choose an --impact-site under the centre of mass)"))
        fit = force_law_fit(tr, sc.effective_modulus_Pa)
        fit.update(height_m=h, stage=stage, max_tilt_deg=tilt, tilt_over_limit=tilt > TILT_LIMIT_DEG,
                   second_strike_ms=tr.info.get("second_strike_ms", math.nan),
                   max_head_contacts=tr.info.get("max_head_contacts", math.nan),
                   curve_rms_pct=curve_rms_pct(tr, ref) if not note else math.nan)
        fits.append(fit)
        traces[h] = (tr, ref)
        corr = _corridor(self.subject, self.surface, h)
        for q in REPORTED:
            mean, sd, table = corr.get(q, (math.nan, math.nan, ""))
            lo, hi = mean - sd, mean + sd          # NaN without a corridor or without its SD
            dep = (m[q] / mh[q] - 1) * 100         # every reported Hertz metric is > 0
            tol = self.tol.get(q)
            rows.append({"stage": stage, "height_m": h, "metric": q, "unit": METRIC_UNITS[q], "model": m[q],
                         "hertz": mh[q], "departure_pct": dep,
                         "test_mean": mean, "corridor_low": lo, "corridor_high": hi,
                         "corridor_source": table,
                         "inside_corridor": (bool(lo <= m[q] <= hi) if not math.isnan(lo) else pd.NA),
                         "tol_pct": tol if tol is not None else math.nan,
                         "pass": (bool(abs(dep) <= tol) if (tol is not None and math.isfinite(dep)) else
                                  (False if tol is not None else pd.NA))})
        return m, mh

    def run_whole(self, head, stage: str = "whole_model") -> dict:
        """The whole model dropped with the head leading: its native (as found or patched) head
        contact graded against the exact force-law contact F = k x^1.5 in the same model at each
        height (engines' ``simulate_whole(..., hertz_k=k)``), plus the effective mass."""
        wm = self.backend.prepare_whole(head, self.dt, G_MPS2)
        wm_ref = self.backend.prepare_whole(head, self.dt, G_MPS2, reference=True)
        rows, traces, fits, notes, per = [], {}, [], list(wm.notes), []
        for h in self.heights:
            sc = reference_scene(self.subject, self.surface, h, head.mass_kg, self.dt)
            k, v0 = sc.stiffness_N_per_m1p5, sc.v0_mps
            tau, _ = pulse_and_compression(sc.mass_kg, k, v0, sc.gravity_mps2)
            dur = self.duration(tau)
            tr, eff = self.backend.simulate_whole(wm, h, G_MPS2, dur)
            ref, eff_ref = self.backend.simulate_whole(wm_ref, h, G_MPS2, dur, hertz_k=k)
            ref_h = HertzEngine(contact_gravity=True).simulate(sc)
            m, mr = self._grade(stage, h, sc, tr, ref, rows, traces, fits, notes)
            mh = metrics(ref_h)
            ipk = int(np.argmax(tr.force_N))
            xpk = float(tr.x_m[ipk])
            law_ratio = float(tr.force_N[ipk] / (k * xpk ** 1.5)) if xpk > 0 else math.nan
            me = eff["m_eff_kg"]
            cands = {"head": wm.head_mass_kg, "whole model": wm.total_mass_kg}
            if abs(wm.head_body_mass_kg - wm.head_mass_kg) > 1e-9 * wm.head_mass_kg:
                cands[f"head body {wm.head_body!r}"] = wm.head_body_mass_kg
            gov = (min(cands, key=lambda c: abs(math.log(me / cands[c]))) if (math.isfinite(me) and me > 0) else "")
            if eff["other_geom_contact"]:   # other parts carried load during the pulse: no one mass governs
                gov = ""
            pk_eff = (peaks_gravity(me, k, v0, sc.gravity_mps2) if (math.isfinite(me) and me > 0) else None)
            a_eff = float(pk_eff.peak_accel_mps2) / G_MPS2 if pk_eff is not None else math.nan
            per.append({"height_m": h, "v0_mps": v0, **{q: m[q] for q in REPORTED}, **eff,
                        "force_law_ratio_at_peak": law_ratio, "reference_peak_accel_g": mr["peak_accel_g"],
                        "reference_max_head_contacts": eff_ref["max_head_contacts"],
                        "governing_mass": gov, "governing_mass_kg": cands.get(gov, math.nan),
                        "hertz_peak_accel_head_mass_g": mh["peak_accel_g"],
                        "hertz_peak_accel_m_eff_g": a_eff,
                        "hertz_peak_force_m_eff_N": float(pk_eff.peak_force_N) if pk_eff is not None else math.nan,
                        "peak_accel_departure_vs_head_mass_pct": (m["peak_accel_g"] / mh["peak_accel_g"] - 1) * 100,
                        "hertz_m_eff_vs_head_mass_pct": (a_eff / mh["peak_accel_g"] - 1) * 100})
            if eff["other_geom_contact"]:
                notes.append(f"{stage} {h:g} m: the head did not lead alone: {', '.join(eff['other_geoms'])} touched "
                             "the plane during the head's contact")
            if not eff["head_separated"]:
                notes.append(f"{stage} {h:g} m: the head was still on the plane at the end of the simulated "
                             f"{eff['pulse_end_ms']:.0f} ms; m_eff is over that window (the loading-phase m_eff, to "
                             f"the head's stop at {eff['head_stop_ms']:.1f} ms, is {eff['m_eff_loading_kg']:.4g} kg)")
            if eff["max_head_contacts"] > 1:
                notes.append(f"{stage} {h:g} m: the native contact had up to {eff['max_head_contacts']} head-plane "
                             "contacts at once, each with the full solref")
        info = {"model": str(head.model_path), "head_body": wm.head_body, "root_body": wm.root_body,
                "head_geoms": [r["name"] for r in head.records], "rotation_deg": wm.rotation_deg, "gap_m": wm.gap_m,
                "head_mass_kg": wm.head_mass_kg, "head_body_mass_kg": wm.head_body_mass_kg,
                "total_mass_kg": wm.total_mass_kg, "per_height": per,
                "reference": "the same whole model with the native head-plane contact excluded and F = k x^1.5 "
                             "applied at the head's deepest point (exact force law)"}
        return {"rows": rows, "traces": traces, "fits": fits, "notes": notes, "whole": info}


def _figures(out: Path, runs: dict, head_name: str) -> list[str]:
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from hertz_head_drop.compare.report import ENGINE_COLOURS
    heights = sorted({h for r in runs.values() for h in r["traces"]})
    n = max(len(heights), 1)
    fig, axs = plt.subplots(1, n, figsize=(4.2 * n, 3.5), squeeze=False)
    fig2, axs2 = plt.subplots(1, n, figsize=(4.2 * n, 3.5), squeeze=False)
    styles = {"as_given": "--", "applied": ":", "whole_model": "-."}
    for i, h in enumerate(heights):
        ref = next(r["traces"][h][1] for r in runs.values() if h in r["traces"])
        axs[0, i].plot(ref.t_s * 1e3, ref.a_mps2 / G_MPS2, color=ENGINE_COLOURS["hertz"], label="Hertz (infant law)")
        axs2[0, i].plot(ref.x_m * 1e3, ref.force_N, color=ENGINE_COLOURS["hertz"], label="Hertz (infant law)")
        for stage, r in runs.items():
            if h not in r["traces"]:
                continue
            tr = r["traces"][h][0]
            # the whole trace to the end of its own force pulse (a longer pulse than Hertz's is not cut off)
            on = np.flatnonzero(tr.force_N > 0)
            t_end = max(ref.t_s[-1] * 1.5, float(tr.t_s[on[-1]]) * 1.1 if len(on) else 0.0, 0.0) + 5e-3
            sel = (tr.t_s > -1e-3) & (tr.t_s < t_end)
            col = (ENGINE_COLOURS.get(tr.engine) if stage == "as_given" else
                   "tab:purple" if stage == "whole_model" else "tab:green")
            # each panel says "clipped" only for the quantity it clips
            clip_a = tr.a_mps2[sel].max() > CLIP_FACTOR * ref.a_mps2.max()
            clip_f = tr.force_N[sel].max() > CLIP_FACTOR * ref.force_N.max()
            lab = f"{head_name} {stage}"
            tag = f" (clipped at {CLIP_FACTOR:g}x Hertz peak)"
            axs[0, i].plot(tr.t_s[sel] * 1e3, tr.a_mps2[sel] / G_MPS2, styles.get(stage, "-."), color=col,
                           label=lab + (tag if clip_a else ""))
            axs2[0, i].plot(tr.x_m[sel] * 1e3, tr.force_N[sel], styles.get(stage, "-."), color=col,
                            label=lab + (tag if clip_f else ""))
            if clip_a:
                axs[0, i].set_ylim(-0.05 * CLIP_FACTOR * ref.a_mps2.max() / G_MPS2, CLIP_FACTOR * ref.a_mps2.max() / G_MPS2)
            if clip_f:
                axs2[0, i].set_ylim(-0.05 * CLIP_FACTOR * ref.force_N.max(), CLIP_FACTOR * ref.force_N.max())
        axs[0, i].set(title=f"{h:g} m", xlabel="time since contact [ms]", ylabel="head acceleration [g]")
        axs2[0, i].set(title=f"{h:g} m", xlabel="compression [mm]", ylabel="contact force [N]", xlim=(0, None))
        for ax in (axs[0, i], axs2[0, i]):
            ax.grid(alpha=0.3)
            # below the axes: a legend inside covers the curves and tick labels of long traces
            ax.legend(fontsize=7, loc="upper center", bbox_to_anchor=(0.5, -0.18), frameon=False)
    io.save_figure(out / "figures" / "check_accel.png", fig)
    io.save_figure(out / "figures" / "check_force_compression.png", fig2)
    return ["figures/check_accel.png", "figures/check_force_compression.png"]


def _fmt(v) -> str:
    if isinstance(v, float):
        return "inf" if math.isinf(v) else ("" if math.isnan(v) else f"{v:.4g}")
    return str(v)


def _reference_law(hertz_kw: dict) -> str:
    """The law of the Hertz column: elastic, or Hunt-Crossley for a restitution below 1."""
    e = hertz_kw.get("restitution")
    if e is None or float(e) == 1.0:
        return "m x'' = m g - k x^1.5 (engines.hertz, gravity during contact)"
    return (f"m x'' = m g - k x^1.5 (1 + alpha xdot) (Hunt-Crossley, restitution {float(e):g}, damping formula "
            f"{hertz_kw.get('damping_formula', 'exact')}; engines.hertz.dissipative, gravity during contact)")


def check(model_path, subject: str, body: str | None = None, geom: str | None = None, engine: str = "mujoco",
          heights_m=DEFAULT_HEIGHTS_M, surface: str = "aluminium", apply: str | None = None,
          out: str | Path = "results/check_model", tol_pct: float = 5.0, hic_tol_pct: float = 10.0,
          timestep_s: float | None = None, mass_kg: float | None = None, whole_model: bool = False,
          restitution: float | None = None, damping_formula: str = "exact", impact_site: str | None = None,
          package_roots=None, duration_s: float | None = None, scenarios=None, floor=None,
          keyframe: str | None = None, isolated_only: bool = False) -> dict:
    """Run the check and write every output; returns the JSON record (``passed`` is the verdict
    of the last isolated-head stage: the patched model when ``apply`` is given; the
    ``whole_model`` stage, graded against the force-law reference in the same model, too)."""
    checkable = model_engines()
    if engine not in checkable:
        raise CheckError(f"check_model: --engine {engine!r}; valid: {', '.join(checkable)}")
    backend = engines.backend(engine)
    if whole_model and not backend.whole_model:
        whole = [engines.backend(n) for n in checkable if engines.backend(n).whole_model]
        raise CheckError(f"check_model: --whole-model is {', '.join(b.label for b in whole) or 'no engine'} only "
                         "(it drops the whole model through the engine's own model loader); use "
                         + " or ".join(f"--engine {b.name}" for b in whole))
    try:
        subject_c = registry.canonical_subject(subject)
        registry.surface(surface)
    except SceneError as e:
        raise CheckError(f"check_model: {e}") from None
    heights = [float(h) for h in heights_m]
    if not heights or any(not (h > 0 and math.isfinite(h)) for h in heights):
        raise CheckError(f"check_model: --heights {heights_m!r} must be drop heights > 0 in m, e.g. 0.15,0.30")
    for t in (tol_pct, hic_tol_pct):
        if not (t > 0 and math.isfinite(t)):
            raise CheckError(f"check_model: tolerance {t!r} must be a percentage > 0")
    params = load_params(apply, engine, subject) if apply else None
    dt = float(timestep_s) if timestep_s is not None else float(
        (params or {}).get("timestep_s") or DEFAULT_TIMESTEP_S)
    if not (dt > 0 and math.isfinite(dt)):
        raise CheckError(f"check_model: --timestep {timestep_s!r} must be > 0 s (e.g. 1e-4)")
    out = io.check_writable(Path(out))
    if duration_s is not None and not (duration_s > 0 and math.isfinite(duration_s)):
        raise CheckError(f"check_model: --duration {duration_s!r} must be > 0 s (e.g. 0.3)")
    if impact_site is not None:
        from hertz_head_drop.engines.user_model import impact_direction
        impact_direction(impact_site)   # bad input refused before anything runs
    ck = Checker(engine, subject_c, registry.surface(surface).name, heights, dt, tol_pct, hic_tol_pct,
                 restitution=restitution, damping_formula=damping_formula, impact_site=impact_site,
                 package_roots=package_roots, duration_s=duration_s)
    head = ck.isolate(model_path, body, geom, mass_kg)
    geo = head.geometry()
    m_strike = head.strike_effective_mass_kg()
    geo["strike_effective_mass_kg"] = m_strike
    if m_strike < ECCENTRIC_LIMIT * head.mass_kg:
        head.notes.append(
            f"off-centre strike: the lowest point is not under the head's centre of mass, so the free head's "
            f"effective mass there is {m_strike:.4g} kg = {m_strike / head.mass_kg:.2f} of its {head.mass_kg:.4g} kg "
            f"(limit {ECCENTRIC_LIMIT:g}); the head turns about the contact while the reference is a centred Hertz "
            "strike of the full mass, so the departures mix the contact law with that rotation "
            "(--impact-site picks a strike under the centre of mass)")
    subj_head = registry.subject(subject_c)
    from hertz_head_drop.engines.user_model import MASS_PLAUSIBLE_FACTOR
    if abs(math.log(head.mass_kg / subj_head.mass_kg)) > math.log(MASS_PLAUSIBLE_FACTOR):
        head.notes.append(f"implausible head mass for this comparison: {head.mass_kg:.4g} kg ({head.mass_source}) is "
                          f"{head.mass_kg / subj_head.mass_kg:.2g} x the {subject_c} head's {subj_head.mass_kg:.4g} kg "
                          f"(warned beyond {MASS_PLAUSIBLE_FACTOR:g} x either way); check the mass, or pass --mass KG")
    runs = {"as_given": ck.run(head, "as_given")}
    runs_head = {"as_given": head}
    dt_model = head.options.get("timestep")
    if dt_model:
        scenes = [reference_scene(subject_c, ck.surface, h, head.mass_kg, dt) for h in heights]
        pulse_s = min(pulse_and_compression(s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps, s.gravity_mps2)[0]
                      for s in scenes)  # cached: the as_given run computed the same pulses
        if pulse_s / float(dt_model) < MIN_STEPS_PER_PULSE:
            head.notes.append(
                f"the model's own timestep {float(dt_model):g} s gives only {pulse_s / float(dt_model):.1f} steps over "
                f"the shortest Hertz pulse here ({pulse_s * 1e3:.2f} ms); at least {MIN_STEPS_PER_PULSE} are needed, so "
                f"at its own timestep no contact parameters can reproduce the infant pulse. This check ran at "
                f"{dt:g} s; set the model's timestep <= {pulse_s / MIN_STEPS_PER_PULSE:.2g} s"
                + (" (the patched model written with --apply has it)"
                   if params is not None and backend.apply_sets_timestep else ""))
    applied = None
    if params is not None:
        patched, applied, apply_notes = backend.apply(head, params, out, heights)
        head.notes.extend(apply_notes)
        head2 = ck.isolate(patched, body, geom, mass_kg)
        runs["applied"] = ck.run(head2, "applied")
        runs_head["applied"] = head2
    last = list(runs)[-1]
    whole = None
    applied_whole = None
    if whole_model:
        whole_head = head
        if params is not None:   # a second patched model, built for the whole model's own impact
            patched_w, applied_whole, notes_w = backend.apply_whole(head, params, out, heights, dt, G_MPS2)
            head.notes.extend(notes_w)
            whole_head = ck.isolate(patched_w, body, geom, mass_kg)
        runs["whole_model"] = ck.run_whole(whole_head, "whole_model")
        whole = runs["whole_model"]["whole"]
    falls = []
    if scenarios is None and not isolated_only and backend.whole_model and not whole_model:
        # (--whole-model asks for the head-leading whole-model stage itself, graded there)
        from hertz_head_drop.compare import own_fall
        scenarios = own_fall.default_scenarios(model_path, head, heights, package_roots)
    if isolated_only:
        scenarios = ()
    if scenarios:
        from hertz_head_drop.compare import own_fall
        if not backend.whole_model:
            raise CheckError(f"check_model: --scenario steps the whole model, which --engine {engine} cannot here; "
                             "use --engine mujoco with an MJCF model")
        falls = own_fall.scenario_stage(model_path, head.body_name, scenarios, subject_c, ck.surface, dt,
                                        patched=(patched if params is not None else None), params=apply,
                                        floor=floor, keyframe=keyframe, restitution=restitution,
                                        package_roots=package_roots,
                                        geoms=([r["name"] if r["named"] else r["id"] for r in head.records]
                                               if head.selector == "geom" else None),
                                        head=head, out=out, params_record=params)
    rows = pd.DataFrame([r for run in runs.values() for r in run["rows"]])
    fits = pd.DataFrame([f for run in runs.values() for f in run["fits"]])
    verdict_stages = [last] + (["whole_model"] if whole_model else [])
    graded = rows[rows.stage.isin(verdict_stages) & rows.metric.isin(GRADED)]
    passed = bool(graded["pass"].astype(bool).all())
    if falls:
        from hertz_head_drop.compare import own_fall
        fall_ok = own_fall.verdict(falls)
        verdict_stages.append("own_falls")
        passed = passed and fall_ok is not False
    figs = _figures(out, runs, head.name)
    sc0 = reference_scene(subject_c, ck.surface, heights[0], head.mass_kg, dt)
    E_star = sc0.effective_modulus_Pa
    r_eff = geo["effective_radius_m"]
    k_geom = 4 / 3 * E_star * math.sqrt(r_eff) if (math.isfinite(r_eff) and r_eff > 0) else math.nan
    record = {
        "model": str(model_path), "engine": engine, "selector": head.selector, "head": head.name,
        "subject": subject_c, "surface": ck.surface, "heights_m": heights, "timestep_s": dt,
        "model_timestep_s": head.options.get("timestep"), "tolerance_pct": ck.tol, "passed": passed,
        "verdict_stage": last, "verdict_stages": verdict_stages,
        "impact_site": head.site or {"site": "reference pose (no turn: the head's lowest point as it sits in the "
                                              "model)"},
        "head_mass_kg": head.mass_kg, "mass_source": head.mass_source, "subject_mass_kg": subj_head.mass_kg,
        "mass_governing": "the isolated head's own mass (isolated-head protocol); the Hertz reference uses it with "
                          "the age group's k",
        "inertia_kg_m2": head.inertia_diag.tolist(), "head_contact": head.contact,
        "model_options": head.options if backend.reports_model_options else {},
        "geometry": {**geo, "subject_radius_m": subj_head.radius_m,
                     "effective_radius_departure_pct": (r_eff / subj_head.radius_m - 1) * 100
                     if math.isfinite(r_eff) else math.inf},
        "reference": {"law": _reference_law(ck.hertz_kw),
                      "stiffness_N_per_m1p5": sc0.stiffness_N_per_m1p5, "mass_kg": head.mass_kg,
                      "stiffness_source": "age group's calibrated k (scenes.registry.drop on this surface)",
                      "effective_modulus_Pa": E_star,
                      "stiffness_from_model_radius_N_per_m1p5": k_geom},
        "force_law_fits": fits.to_dict("records"),
        "notes": head.notes + [n for run in runs.values() for n in run["notes"]],
        "applied": applied, "applied_whole": applied_whole, "figures": figs,
        "whole_model": whole,
        **({"own_falls": [r.to_dict() for r in falls]} if falls else {}),
        "files": {"csv": str(out / "check.csv"), "json": str(out / "check.json"), "report": str(out / "report.md")},
    }
    io.write_csv(out / "check.csv", rows)
    io.write_json(out / "check.json", record)
    if falls:
        io.write_csv(out / "own_falls.csv", pd.DataFrame(own_fall.rows(falls)))
        record["files"]["own_falls_csv"] = str(out / "own_falls.csv")
    io.write_text(out / "report.md", report_md(record, rows, fits, falls))
    return record


def report_md(rec: dict, rows: pd.DataFrame, fits: pd.DataFrame, falls=()) -> str:
    from hertz_head_drop.compare.report import md_table
    g = rec["geometry"]
    tol = rec["tolerance_pct"]
    L = [f"# Model check: `{Path(rec['model']).name}` {rec['selector']} `{rec['head']}` vs the {rec['subject']} law", ""]
    L += [f"**Verdict ({', '.join(rec.get('verdict_stages', [rec['verdict_stage']]))}): "
          f"{'PASS' if rec['passed'] else 'FAIL'}** - tolerance on |departure from "
          f"Hertz|: peak acceleration, pulse width, compression {tol['peak_accel_g']:g} %, HIC15 {tol['hic15']:g} %.", ""]
    L += ["## Protocol", "",
          f"- Engine {rec['engine']}, timestep {rec['timestep_s']:g} s"
          + (f" (the model's own: {rec['model_timestep_s']:g} s)" if rec.get("model_timestep_s") else "")
          + f"; drops from {', '.join(f'{h:g}' for h in rec['heights_m'])} m onto {rec['surface']}.",
          f"- Isolated head: the {rec['selector']} `{rec['head']}` as a free rigid body, mass {rec['head_mass_kg']:.4g} kg "
          f"({rec['mass_source']}); principal inertia {', '.join(f'{v:.4g}' for v in rec['inertia_kg_m2'])} kg m^2; "
          + _site_md(rec) + ", with no rotation.",
          f"- Mass that governs: {rec['mass_governing']}. The {rec['subject']} subject's own head mass is "
          f"{rec['subject_mass_kg']:.4g} kg.",
          f"- Reference: {rec['reference']['law']}, k = {rec['reference']['stiffness_N_per_m1p5']:.4g} N/m^1.5 "
          f"({rec['reference']['stiffness_source']}), m = {rec['head_mass_kg']:.4g} kg.",
          f"- Head contact parameters as found: `{rec['head_contact']}`.", ""]
    for note in engines.backend(rec["engine"]).report_notes():
        L += [f"- {note}", ""]
    L += ["## Contact geometry", "",
          f"Touching shape: {g['shape']} ({g['curvature_note']}; {g['n_touching']} shape(s) touch first: "
          f"{', '.join(g['touching'])}). Principal radii at the lowest point: "
          f"{', '.join(_fmt(r) for r in g['principal_radii_m'])} m.", "",
          f"**Effective contact radius (1/mean curvature): {_fmt(g['effective_radius_m'])} m**; Gaussian radius "
          f"sqrt(R1 R2): {_fmt(g['gaussian_radius_m'])} m; the {rec['subject']} head radius is "
          f"{g['subject_radius_m']:.4g} m (departure {_fmt(g['effective_radius_departure_pct'])} %). "
          + ("The head is a sphere at the contact." if g["is_sphere"] else
             "The head is not a sphere: "
             + ("its surface is locally spherical at the contact (equal principal curvatures) but with this radius, "
                "not its size." if g["equal_principal_curvatures"] else
                "its curvature at the contact differs between directions, or it is flat or edged there "
                "(a line, face or edge contact is not a Hertz point contact).")),
          "", f"Hertz k from this radius with the subject's E* = {rec['reference']['effective_modulus_Pa']:.4g} Pa: "
          f"{_fmt(rec['reference']['stiffness_from_model_radius_N_per_m1p5'])} N/m^1.5 (not used for grading).", "",
          "Measured force law (loading branch): F = k_eff x^1.5 least squares, and the exponent n of F = c x^n; "
          "`radius_from_force_m` inverts k_eff = 4/3 E* sqrt(R) with the subject's E* (Hertz gives n = 1.5).", ""]
    cols = ["stage", "height_m", "k_eff_N_per_m1p5", "exponent", "radius_from_force_m", "curve_rms_pct", "max_tilt_deg",
            "max_head_contacts", "second_strike_ms"]
    L += [md_table(fits[cols]), ""]
    for stage in rows.stage.unique():
        d = rows[rows.stage == stage]
        L += [f"## Pass/fail: {stage}" + (" (against the exact force-law contact in the same whole model; `hertz` "
                                          "is that reference)" if stage == "whole_model" else
                                          " (isolated head: the certification-style drop, valid for that test "
                                          "only)"),
              "",
              md_table(d[["height_m", "metric", "unit", "model", "hertz", "departure_pct", "tol_pct", "pass",
                          "test_mean", "corridor_low", "corridor_high", "inside_corridor", "corridor_source"]]), ""]
    L += ["Corridors are the infant test mean +- 1 SD (data/infant_drop_tests.csv, all directions; aluminium only); "
          "empty where the paper gives no SD or no test at that height.", ""]
    if rec.get("whole_model"):
        L += whole_model_md(rec["whole_model"], rec)
    if falls:
        from hertz_head_drop.compare import own_fall
        L += own_fall.report_md(falls)
    for key, stage in (("applied", "applied"), ("applied_whole", "whole_model")):
        if rec.get(key):
            a = rec[key]
            L += [f"## Applied parameters ({a.get('impact', 'isolated head')})", "",
                  f"Patched model: `{Path(a['file']).name}` (re-checked above as `{stage}`).", "",
                  "```", *(f"{k}: {v}" for k, v in a.items() if k not in ("file", "changeDynamics_per_height")),
                  "```", ""]
    if rec["notes"]:
        L += ["## Notes", "", *(f"- {n}" for n in rec["notes"]), ""]
    L += ["![acceleration](figures/check_accel.png)", "", "![force-compression](figures/check_force_compression.png)", ""]
    return "\n".join(L) + "\n"


def whole_model_md(w: dict, rec: dict) -> list[str]:
    """The report section of the whole-model stage."""
    from hertz_head_drop.compare.report import md_table
    per = pd.DataFrame(w["per_height"])
    L = ["## Whole model, head leading", "",
         f"The whole model (`{Path(w['model']).name}`, root body `{w['root_body']}`, all joints with their damping, "
         "stiffness and limits, actuators passive) turned rigidly about its centre of mass in the reference pose "
         f"qpos0 by {w['rotation_deg']:.4g} deg (the minimal rotation that points the direction from its centre of "
         "mass to the head's centre straight down), its head's lowest point "
         f"{w['gap_m'] * 1e3:g} mm above the same plane as the isolated drop, every part falling at the speed that "
         "brings the head down at v0 = sqrt(2 g h); internal joints start at rest.", "",
         f"- Measured motion: the head's centre (its COM point) on body `{w['head_body']}`, the body that owns the "
         f"head geoms ({', '.join(w['head_geoms'])}); acceleration = d(vz)/dt + g of that point (a head "
         "accelerometer), force = the plane's normal force on the head geoms alone. Compression = that point's "
         "drop below its touchdown height.",
         f"- Masses: isolated head {w['head_mass_kg']:.4g} kg; body `{w['head_body']}` {w['head_body_mass_kg']:.4g} kg; "
         f"whole model {w['total_mass_kg']:.4g} kg.",
         "- Effective mass at the contact: m_eff = (contact impulse, integral of F dt over the head's force pulse) / "
         "(the head's upward velocity change over it with gravity's share g t taken out); the isolated head gives "
         "m_eff = its own mass. `m_eff_loading_kg` is the same up to the head's stop (vertical velocity 0). "
         "The governing mass is the candidate mass m_eff is closest to (by ratio). Check of the force measurement: "
         "`momentum_mass_kg` = impulse / (the whole model's COM velocity change + g t) equals the whole model's mass "
         "when only the head touches. m_eff < whole-model mass exactly when the head's velocity changes more than "
         "the COM's (the body behind the head is still moving down onto it); a body rebounding off a head that stays "
         "down would give m_eff above it. `mass_at_peak_force_kg` = F / a at the force peak: the mass behind the "
         "head at that instant (it sets the peak acceleration, and is below m_eff when the rest of the body joins "
         "in only later in the pulse).",
         "- Grading: the native head contact (as found, or patched for this impact with `--apply`) against the "
         "**exact force-law reference in the same whole model**: the native head-plane contact excluded and "
         "F = k x^1.5 (the age group's k) applied at the head's deepest point each step. It is part of the verdict. "
         "`force_law_ratio_at_peak` = F / (k x^1.5) at the native force peak (1 for the Hertz law; x = the head's "
         "penetration). `hertz_peak_accel_m_eff_g` is the closed-form Hertz peak with m_eff (same k, v0) and "
         "`hertz_peak_accel_head_mass_g` with the head's own mass, to show what the mass behind the head changes.", ""]
    cols = ["height_m", "peak_accel_g", "reference_peak_accel_g", "force_law_ratio_at_peak", "max_head_contacts",
            "pulse_width_ms", "max_compression_mm", "peak_force_N", "m_eff_kg",
            "m_eff_loading_kg", "head_mass_kg", "total_mass_kg", "governing_mass", "other_geom_contact"]
    L += [md_table(per[cols]), ""]
    cols2 = ["height_m", "hertz_peak_accel_head_mass_g", "peak_accel_departure_vs_head_mass_pct",
             "hertz_peak_accel_m_eff_g", "hertz_m_eff_vs_head_mass_pct", "impulse_Ns", "delta_v_mps",
             "delta_v_com_mps", "momentum_mass_kg", "mass_at_peak_force_kg", "head_separated", "pulse_end_ms"]
    L += [md_table(per[cols2]), ""]
    for r in w["per_height"]:
        gov = (f"the {r['governing_mass']} mass governs" if r["governing_mass"] else
               "no single mass governs: other parts touched the plane during the head's pulse"
               if r.get("other_geom_contact") else "the governing mass is undetermined (no velocity change)")
        L.append(f"- {r['height_m']:g} m: m_eff = {_fmt(r['m_eff_kg'])} kg, so **{gov}** "
                 f"({_fmt(r['governing_mass_kg'])} kg)"
                 + ("; another geom touched the plane during the head's contact: " + ", ".join(r["other_geoms"])
                    + " (the head did not lead alone)" if r["other_geom_contact"] else
                    "; no other geom touched the plane during the head's contact") + ".")
    return L + [""]


def _site_md(rec: dict) -> str:
    s = rec.get("impact_site") or {}
    if "direction_head_frame" not in s:
        return "dropped in its reference-pose orientation (impact site: its lowest point there)"
    return (f"impact site **{s['site']}** (head-frame direction {', '.join(f'{v:.3g}' for v in s['direction_head_frame'])}; "
            "+x forehead, +y left, +z crown): turned "
            f"{s['turn_from_reference_pose_deg']:.1f} deg from its reference pose so that this point strikes; the "
            "--whole-model stage strikes the same site")


def _heights(s: str) -> list[float]:
    try:
        return [float(v) for v in s.split(",") if v.strip()]
    except ValueError:
        raise CheckError(f"check_model: --heights {s!r} must be comma-separated heights in m, e.g. 0.15,0.30") from None


def _error_line(e: BaseException) -> str:
    """A bad input's one stderr line: a CheckError as written, anything else prefixed."""
    return str(e) if isinstance(e, CheckError) else f"check_model: {' '.join(str(e).split())}"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("model", help="MJCF (.xml) or URDF (.urdf) file")
    sel = ap.add_mutually_exclusive_group(required=True)
    sel.add_argument("--body", help="the head body (MuJoCo) or link (PyBullet)")
    sel.add_argument("--geom", help="the head geom (MuJoCo), e.g. a sphere geom of the torso body")
    ap.add_argument("--subject", help="age group or subject: neonate, 5mo, 9mo, 11mo, aprica, ... (required "
                    "unless --protocol names a protocol with a stated corridor)")
    ap.add_argument("--engine", default="mujoco", choices=model_engines())
    ap.add_argument("--heights", help="drop heights, m, comma-separated (default 0.15,0.30)")
    ap.add_argument("--surface", help="struck surface (default aluminium)")
    ap.add_argument("--protocol", help="grade the head as a certification drop (compare/protocols.py, "
                    "data/protocols.csv): sets the heights and surface; 'list' prints the protocols and sources")
    ap.add_argument("--apply", help="exported parameter JSON (calibration/export.py) to patch into the model")
    ap.add_argument("--out", default="results/check_model")
    ap.add_argument("--tol-pct", type=float, default=5.0, help="tolerance on peak, pulse width, compression, %%")
    ap.add_argument("--hic-tol-pct", type=float, default=10.0, help="tolerance on HIC15, %%")
    ap.add_argument("--timestep", type=float, help="s; default: the --apply JSON's, else 1e-4")
    ap.add_argument("--mass", type=float, help="head mass, kg, where the model gives the head none of its own")
    ap.add_argument("--whole-model", action="store_true",
                    help="also drop the whole model with the head leading (MuJoCo only), graded against the exact "
                         "force-law contact in the same model")
    ap.add_argument("--allow-high", action="store_true",
                    help=f"accept --heights above {registry.MAX_PLAUSIBLE_HEIGHT_M:g} m (refused by default: usually a unit slip)")
    ap.add_argument("--impact-site", help="the point of the head that strikes: crown, forehead, occiput, left, right, "
                    "underside, or a direction x,y,z in the head body's frame (+x forehead, +y left, +z crown); "
                    "default: the head's lowest point in the model's reference pose")
    ap.add_argument("--package-root", action="append",
                    help="directory holding ROS packages (or a package itself) for package:// paths in a URDF; "
                         "repeatable; $ROS_PACKAGE_PATH is searched after it")
    ap.add_argument("--duration", type=float, help="s simulated after touchdown (default: 10 Hertz pulses, >= 0.1 s)")
    ap.add_argument("--scenario", action="append",
                    help="grade the whole model in a fall of its own (MuJoCo; repeatable): drop:SITE:H (SITE lead, "
                         "crown, forehead, occiput, left, right, underside), topple:back|forward|left|right[:DEG], "
                         "keyframe:NAME, state:FILE.json")
    ap.add_argument("--isolated-only", action="store_true",
                    help="grade the isolated head only (the certification-style test); by default a MuJoCo head "
                         "attached to a body is also graded in the whole model falling head-first from each height")
    ap.add_argument("--floor", help="the model's floor geom for --scenario (default: its only world plane)")
    ap.add_argument("--keyframe", help="the pose --scenario topple/drop starts from (default: the reference pose)")
    add_restitution_args(ap)
    args = list(sys.argv[1:] if argv is None else argv)
    if any(x in ("--protocol=list",) for x in args) or any(
            x == "--protocol" and args[i + 1:i + 2] == ["list"] for i, x in enumerate(args)):
        from hertz_head_drop.compare import protocols
        print(protocols.list_text())
        return 0
    io.add_verbose_flag(ap)
    a = ap.parse_args(argv)
    io.set_verbose(a.verbose)
    try:
        proto = _protocol_args(a)
        if proto is not None and a.subject is None:
            return _protocol_only(a, proto)
        check_restitution_args(a)
        registry.check_mass(a.mass)
        for h in _heights(a.heights):
            registry.check_height(h, a.allow_high, "--heights")
        rec = check(a.model, a.subject, body=a.body, geom=a.geom, engine=a.engine, heights_m=_heights(a.heights),
                    surface=a.surface, apply=a.apply, out=a.out, tol_pct=a.tol_pct, hic_tol_pct=a.hic_tol_pct,
                    timestep_s=a.timestep, mass_kg=a.mass, whole_model=a.whole_model,
                    restitution=a.restitution, damping_formula=a.damping_formula, impact_site=a.impact_site,
                    package_roots=a.package_root, duration_s=a.duration, scenarios=a.scenario,
                    floor=a.floor, keyframe=a.keyframe, isolated_only=a.isolated_only)
    except (SceneError, EngineError, ValueError, OSError) as e:   # CheckError is a ValueError
        print(_error_line(e), file=sys.stderr)
        return 2
    rows = pd.read_csv(Path(a.out) / "check.csv")
    d = rows[rows.stage.isin(rec["verdict_stages"]) & rows.metric.isin(GRADED)]
    if rec.get("own_falls"):   # the isolated drop holds for that test only; the falls below are the user's model
        print("isolated head (the certification-style drop; valid for that test only):")
    for _, r in d.iterrows():
        print(f"{r.stage:>11} {r.height_m:5.2f} m {r.metric:>20}: {r.model:10.4g} vs Hertz {r.hertz:10.4g} "
              f"({r.departure_pct:+8.2f} %, tol {r.tol_pct:g} %) {'PASS' if r['pass'] else 'FAIL'}")
    for r in (rec.get("whole_model") or {}).get("per_height", []):
        print(f"whole_model {r['height_m']:5.2f} m: peak {r['peak_accel_g']:.4g} g (force-law reference "
              f"{r['reference_peak_accel_g']:.4g} g), F/(k x^1.5) at the force peak {r['force_law_ratio_at_peak']:.4g}, "
              f"m_eff {r['m_eff_kg']:.4g} kg (head {r['head_mass_kg']:.4g} kg, whole model {r['total_mass_kg']:.4g} kg)")
    for key in ("applied", "applied_whole"):   # what the tool changed in the user's model, said on the console
        ap_ = rec.get(key)
        if ap_ and ap_.get("file"):
            print(f"  patched {Path(ap_['file']).name}: head geoms {', '.join(ap_.get('geoms', []))} get solref "
                  f"{ap_.get('solref')}, solimp {ap_.get('solimp')}, condim {ap_.get('condim')}"
                  + (" (frictionless)" if ap_.get("condim") == 1 else "") + f", priority {ap_.get('priority')}"
                  + ("; diagexact enabled (a global option: every contact of the model now uses its exact effective "
                     "mass)" if ap_.get("diagexact") else "")
                  + (f"; timestep {ap_['model_timestep_s']:g} -> {ap_['patched_timestep_s']:g} s"
                     if ap_.get("patched_timestep_s") and ap_.get("model_timestep_s") != ap_.get("patched_timestep_s")
                     else ""))
    for r in rec.get("own_falls", []):
        for su in r["setups"]:
            m, dep = su["metrics"], su["departures_pct"]
            if not m.get("head_strike"):
                print(f"  own fall {r['scenario']} {su['setup']}: no head strike (not graded)")
                continue
            print(f"  own fall {r['scenario']} {su['setup']}: m_eff {m['m_eff_touchdown_kg']:.4g} kg, F/(k x^1.5) "
                  f"{m['force_law_ratio_at_peak']:.4g} at the peak ({m['force_law_ratio_min']:.4g}-"
                  f"{m['force_law_ratio_max']:.4g}), peak {dep['peak_accel_g']:+.2f} %, pulse "
                  f"{dep['pulse_width_ms']:+.2f} %, compression {dep['max_compression_mm']:+.2f} %, HIC15 "
                  f"{dep['hic15']:+.2f} % vs the force law in that fall: {'PASS' if su['passed'] else 'FAIL'}")
    passed = rec["passed"]
    word = "PASS" if passed else "FAIL"
    if proto is not None:
        from hertz_head_drop.compare import protocols
        try:
            passed = _protocol_section(a, proto, rec) and passed
        except (SceneError, EngineError, ValueError, OSError) as e:
            print(_error_line(e), file=sys.stderr)
            return 2
        word = protocols.verdict_word(rec["protocol"], passed)   # names the protocol's ungraded rules
    held = [f"{r['scenario']}: {Path(su['metrics']['model_file']).name}" for r in rec.get("own_falls", [])
            for su in r["setups"] if su["metrics"].get("verdict_setup") and su["passed"]]
    print(f"check_model: {word}; report {Path(a.out) / 'report.md'}"
          + (f" (the file that holds in each fall graded: {'; '.join(held)})" if held and passed else ""))
    return 0 if passed else 1


# -- --protocol (compare/protocols.py): a certification drop graded on its own limits ------
def _protocol_args(a):
    """The protocol named by --protocol, with the heights and surface it sets (or None)."""
    if a.protocol is None:
        if a.subject is None:
            raise CheckError("check_model: --subject is required (e.g. --subject 9mo), unless --protocol NAME is given")
        a.heights, a.surface = a.heights or "0.15,0.30", a.surface or "aluminium"
        return None
    from hertz_head_drop.compare import protocols
    try:
        p = protocols.get(a.protocol)
    except protocols.ProtocolError as e:
        raise CheckError(f"check_model: {e}") from None
    for opt, val in (("--heights", a.heights), ("--surface", a.surface)):
        if val is not None:
            raise CheckError(f"check_model: --protocol {p.name} sets the drop heights and surface; drop {opt} {val}")
    if p.uses_subject_corridor and a.subject is None:
        raise CheckError(f"check_model: --protocol {p.name} grades against an age group's corridor; give --subject "
                         "(neonate, 5mo, 9mo, 11mo)")
    a.heights, a.surface = ",".join(f"{h:g}" for h in p.heights_m), p.surface
    return p


def _protocol_run(a, p):
    from hertz_head_drop.compare import protocols
    dt = a.timestep if a.timestep is not None else DEFAULT_TIMESTEP_S
    if not (dt > 0 and math.isfinite(dt)):
        raise CheckError(f"check_model: --timestep {a.timestep!r} must be > 0 s (e.g. 1e-4)")
    try:
        prec, _ = protocols.check_protocol(p, a.model, a.body, a.geom, a.engine, dt, mass_kg=a.mass, subject=a.subject)
    except protocols.ProtocolError as e:
        raise CheckError(f"check_model: {e}") from None
    for g in prec["per_height"]:
        for r in g["rules"]:
            word = "not graded" if r["pass"] is None else ("PASS" if r["pass"] else "FAIL")
            print(f"   protocol {g['height_m']:5.3f} m {r['rule']:>24}: {r['measured']:10.4g} {r['unit']} "
                  f"(limit {r['limit']}) {word}")
    print(f"protocol {p.name}: {protocols.verdict_word(prec)}")
    return prec, protocols.rules_frame(prec), protocols.report_lines(prec)


def _protocol_section(a, p, rec) -> bool:
    """Add the protocol's grading to check.json and report.md of a check already written."""
    prec, df, lines = _protocol_run(a, p)
    out = Path(a.out)
    rec["protocol"] = prec
    io.write_csv(out / "protocol.csv", df)
    io.write_json(out / "check.json", rec)
    io.write_text(out / "report.md", (out / "report.md").read_text().rstrip("\n") + "\n\n" + "\n".join(lines) + "\n")
    return prec["passed"]


def _protocol_only(a, p) -> int:
    """--protocol without --subject: only the protocol's own grading (no infant Hertz law)."""
    from hertz_head_drop.compare import protocols
    for opt in ("apply", "whole_model", "restitution"):
        if getattr(a, opt, None):
            raise CheckError(f"check_model: --{opt.replace('_', '-')} grades against an age group's law; "
                             "give --subject with it")
    out = io.check_writable(Path(a.out))
    prec, df, lines = _protocol_run(a, p)
    io.write_csv(out / "protocol.csv", df)
    io.write_json(out / "check.json", {"passed": prec["passed"], "protocol": prec})
    io.write_text(out / "report.md", f"# Model check: `{Path(a.model).name}` against {p.name}\n\n" + "\n".join(lines) + "\n")
    print(f"check_model: {protocols.verdict_word(prec)}; report {out / 'report.md'}")
    return 0 if prec["passed"] else 1


if __name__ == "__main__":
    sys.exit(io.run_command(main))
