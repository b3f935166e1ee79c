"""check_model's stages: the isolated head dropped from each height (:meth:`Checker.run`) and
the whole model falling head first (:meth:`Checker.run_whole`), each drop graded against its
reference (the age group's Hertz law with the head's mass; in the whole model, the exact force
law F = k x^1.5 applied in the same model) and the infant corridors.

The timestep must resolve the Hertz pulse (``engines.base.require_steps``: at least
``MIN_STEPS_PER_PULSE`` steps over the exact pulse width).
"""
from __future__ import annotations

import math

import numpy as np
import pandas as pd

from hertz_head_drop import engines
from hertz_head_drop.compare.check_grade import (REPORTED, TILT_LIMIT_DEG, _corridor, _rigid_note, _safe_metrics,
                                                 _tolerances, first_impact, force_law_fit, reference_scene)
from hertz_head_drop.engines.base import MIN_STEPS_PER_PULSE, require_steps
from hertz_head_drop.engines.hertz import HertzEngine, alpha_for, peaks_gravity, pulse_and_compression
from hertz_head_drop.engines.metrics import METRIC_UNITS, curve_rms_pct, metrics
from hertz_head_drop.scenes import G_MPS2


def require_timestep(pulse_s: float, timestep_s: float, height_m: float) -> None:
    """The resolution rule for check_model's timestep at one height (TimestepTooCoarseError)."""
    require_steps(pulse_s, timestep_s, "check_model", f"at {height_m:g} m",
                  fix=f"Fix: use timestep_s <= {pulse_s / MIN_STEPS_PER_PULSE:.3g} s.")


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
            require_timestep(tau, self.dt, h)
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
                         + ("(the pose is the tool's head-leading one: scenarios=... grades a fall of your own)"
                            if stage == "whole_model" else "(choose an impact_site=... under the centre of mass)"))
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
            # a damped check: the same Hunt-Crossley law in the whole model, alpha solved for e at the
            # head's own impact (alpha is the law's constant; e depends on alpha v0, not on the mass)
            alpha = (alpha_for(sc.mass_kg, k, v0, self.hertz_kw["restitution"], self.hertz_kw["damping_formula"],
                               sc.gravity_mps2) if self.hertz_kw.get("restitution") is not None else 0.0)
            ref, eff_ref = self.backend.simulate_whole(wm_ref, h, G_MPS2, dur, hertz_k=k, hertz_alpha_s_per_m=alpha)
            ref_h = HertzEngine(contact_gravity=True, **self.hertz_kw).simulate(sc)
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
