"""Certification drop protocols: grade a head's drop the way dummy heads are certified.

The protocols (49 CFR 572.32 Hybrid III 50th, 572.6 Hybrid II 50th, 572.212 Q3s frontal
and lateral, and the paper's Loyd infant drops) are data: ``data/protocols.csv`` holds the
drop height, surface, impact site and every acceptance limit, each with its source and a
note of what could not be checked against the CFR text.

Grading (:func:`grade_pulse`), on the head acceleration filtered with SAE J211 CFC 1000
(:func:`engines.metrics.cfc_filter`); the resultant is |a| of the filtered channel(s):

* peak resultant inside the corridor [low, high] g (inclusive);
* unimodal: one local maximum of the resultant whose prominence is >= 10 % of the peak
  over the main pulse (572.32's "ten percent" reading, used for 572.6's bare "unimodal");
* ringing: the largest resultant after the main pulse, < ringing fraction x peak; the main
  pulse ends at the first local minimum after the peak below that fraction of the peak;
* duration: the time the resultant lies at or above the level (572.6: 100 g), inside
  [min, max] ms (linear interpolation at the crossings);
* off-axis (lateral or X component): max |filtered component| <= limit; not graded (and
  said so) when the drop gives no off-axis channel.

Hertz reference (:func:`hertz_reference`): an elastic head of mass m dropped from h with
gravity during contact (m x'' = m g - k x^1.5, engines.hertz) has a peak a(k/m, v0) that
grows with k, so the corridor maps to one interval of k (root finding on the closed form),
and of E* = 3 k / (4 sqrt(R)) for a radius R (paper Eq. 2). The corridor's middle is the k
whose exact peak is (low + high) / 2.
"""
from __future__ import annotations

import math

import numpy as np
from scipy import signal

from hertz_head_drop.calibration.protocols import (PROTOCOLS_CSV, Protocol, ProtocolError, _v0, get,
                                                   hertz_peak_g, infant_corridor, k_for_peak, list_text, load)
from hertz_head_drop.engines.hertz import history_gravity, peaks_gravity
from hertz_head_drop.engines.metrics import cfc_filter
from hertz_head_drop.scenes import G_MPS2

__all__ = ["PROTOCOLS_CSV", "Protocol", "ProtocolError", "get", "hertz_peak_g", "infant_corridor", "k_for_peak",
           "list_text", "load", "grade_pulse", "hertz_reference", "hertz_trace", "reference_lines", "check_protocol",
           "rules_frame", "verdict_word", "report_lines"]

UNIMODAL_PROMINENCE_FRAC = 0.10   # a second local maximum this prominent (fraction of peak) is a second mode
CFC_WARP = 2.0775                 # SAE J211: design frequency = 2.0775 CFC, Hz
J211_MIN_RATE_PER_CFC = 10.0      # sample rate below 10 x CFC is noted (J211 asks well above the -3 dB point)
SITE_NOT_APPLIED = "not applied: the isolated drop strikes the head's underside"
OFFAXIS_NOT_MEASURED = ("not measured: the isolated head falls straight down without rotation and the drop "
                        "records the normal contact force only, so this limit is not graded")
OFFAXIS_NO_SITE = ("not graded: the isolated drop strikes the head's lowest point in its reference pose, not the "
                   "protocol's site; give impact_site=... (e.g. forehead) to strike it there and grade the head-frame "
                   "component")
# the protocol's off-axis component: its index in the head frame (+x forehead, +y left, +z crown; engines.user_model)
OFFAXIS_HEAD_AXIS = {"lateral": 1, "x": 0}


# -- grading ------------------------------------------------------------------------------
def _uniform(t_s, *chans):
    """Channels on a uniform grid (the CFC filter's recursion assumes one sample rate)."""
    t = np.asarray(t_s, float)
    dt = float(np.median(np.diff(t)))
    if np.allclose(np.diff(t), dt, rtol=1e-6, atol=0):
        return t, dt, [np.asarray(c, float) for c in chans]
    tu = np.arange(t[0], t[-1] + 0.5 * dt, dt)
    return tu, dt, [np.interp(tu, t, np.asarray(c, float)) for c in chans]


def _time_at_or_above(t, a, level, i_pk) -> float:
    """Length (s) of the contiguous stretch around sample i_pk where a >= level (interpolated)."""
    if a[i_pk] < level:
        return 0.0
    i0 = i_pk
    while i0 > 0 and a[i0 - 1] >= level:
        i0 -= 1
    i1 = i_pk
    while i1 < len(a) - 1 and a[i1 + 1] >= level:
        i1 += 1
    t0 = t[i0] if i0 == 0 else t[i0 - 1] + (t[i0] - t[i0 - 1]) * (level - a[i0 - 1]) / (a[i0] - a[i0 - 1])
    t1 = t[i1] if i1 == len(a) - 1 else t[i1] + (t[i1 + 1] - t[i1]) * (a[i1] - level) / (a[i1] - a[i1 + 1])
    return float(t1 - t0)


def _rule(rule, measured, unit, limit, passed, note=""):
    return {"rule": rule, "measured": measured, "unit": unit, "limit": limit,
            "pass": passed, "note": note}


def _offaxis_rule(p: Protocol, offaxis_filtered_g, bound_g: float = 0.0, note: str = "") -> dict:
    """The off-axis limit: max |filtered off-axis component| <= ``p.offaxis_max_g``, or not graded
    (``note`` says why, default :data:`OFFAXIS_NOT_MEASURED`) when the drop gives no off-axis channel.
    ``bound_g``: the channel's uncertainty (g, after filtering); graded only where the measured
    value +- that bound lies on one side of the limit."""
    rule, limit = f"{p.offaxis_axis}_component", f"<= {p.offaxis_max_g:g} g"
    if offaxis_filtered_g is None:
        return _rule(rule, math.nan, "g", limit, None, note or OFFAXIS_NOT_MEASURED)
    off = float(np.abs(offaxis_filtered_g).max())
    passed = (True if off + bound_g <= p.offaxis_max_g else False if off - bound_g > p.offaxis_max_g else None)
    why = "" if passed is not None else f"; not graded: within +-{bound_g:.3g} g of the limit"
    return _rule(rule, off, "g", limit, passed, note + (f" (+-{bound_g:.3g} g)" if bound_g else "") + why)


def cfc_gain_l1(sample_rate_hz: float, cfc: float) -> float:
    """sum |h| of the CFC filter's impulse response (engines.metrics.cfc_filter, forward-backward):
    the largest factor by which it can amplify the maximum of a bounded error sequence."""
    n = int(40 * sample_rate_hz / cfc) | 1
    d = np.zeros(n)
    d[n // 2] = 1.0
    return float(np.abs(cfc_filter(d, sample_rate_hz, cfc)).sum())


def offaxis_channel(p: Protocol, head, tr):
    """The protocol's off-axis component of the isolated head's acceleration in the head frame:
    (component g or None, its error bound g before filtering, note).

    The drop records the contact's normal (vertical) force F; a head-mounted accelerometer reads
    F/m along the world vertical e_z, whose head-frame components are R^T e_z (R = the head's
    world rotation at the strike, ``head.drop_rot``): component_i = R[2, i] F / m. A head that
    turns by theta during the drop moves that direction by at most 2 sin(theta / 2), so the error
    is at most |F/m| 2 sin(theta / 2) (``tr.info["tilt_deg"]``). Friction is not recorded; a head
    that does not turn has no slip at the contact. Not graded without a struck site (``head.site``)
    or without a recorded turn."""
    if not head.site:
        return None, 0.0, OFFAXIS_NO_SITE
    tilt = tr.info.get("tilt_deg")
    if tilt is None or len(tilt) != len(tr.t_s):
        return None, 0.0, (f"not graded: the {tr.engine} drop records no head orientation over time, so the head "
                           "frame during the pulse is unknown")
    i = OFFAXIS_HEAD_AXIS[p.offaxis_axis]
    R = np.asarray(head.drop_rot, float)
    a_g = tr.a_mps2 / G_MPS2
    bound = float(np.max(np.abs(a_g) * 2 * np.sin(np.radians(np.asarray(tilt, float)) / 2)))
    note = (f"head-frame {p.offaxis_axis} component (axis {'xyz'[i]} of body {head.body_name or head.name!r}) of "
            f"the normal contact acceleration, struck at {head.site['site']}: {R[2, i]:+.4g} x the resultant; the "
            f"head turned at most {float(np.max(tilt)):.3g} deg; friction not recorded")
    return R[2, i] * a_g, bound, note


def grade_pulse(p: Protocol, t_s, a_g, height_m: float, subject: str | None = None, offaxis_g=None,
                filtered: bool = False, offaxis_bound_g: float = 0.0, offaxis_note: str = "") -> dict:
    """Grade one drop: ``a_g`` is the head acceleration along the contact normal (g, signed),
    ``offaxis_g`` the protocol's off-axis component (g) when measured (``offaxis_bound_g`` its
    error bound before filtering, ``offaxis_note`` how it was measured or why not). Filters with
    CFC ``p.cfc`` (unless ``filtered``) and returns {rules: [...], passed, not_graded, ...}."""
    chans = [a_g] + ([offaxis_g] if offaxis_g is not None else [])
    t, dt, chans = _uniform(t_s, *chans)
    fs = 1.0 / dt
    notes = []
    if not filtered:
        if fs <= 2 * CFC_WARP * p.cfc:
            raise ProtocolError(f"sample rate {fs:g} Hz is too low for CFC {p.cfc:g} (needs > {2 * CFC_WARP * p.cfc:g} "
                                f"Hz); use a timestep <= {1 / (J211_MIN_RATE_PER_CFC * p.cfc):g} s")
        if fs < J211_MIN_RATE_PER_CFC * p.cfc * (1 - 1e-6):
            notes.append(f"sampled at {fs:g} Hz, below {J211_MIN_RATE_PER_CFC:g} x CFC; the filtered peak is "
                         "coarse (use a smaller timestep)")
        chans = [cfc_filter(c, fs, p.cfc) for c in chans]
    res = np.abs(chans[0])
    i_pk = int(np.argmax(res))
    peak = float(res[i_pk])
    lo, hi, src = p.corridor(height_m, subject)
    rules = [_rule("peak_resultant", peak, "g", f"{lo:.4g}-{hi:.4g} g ({src})", bool(lo <= peak <= hi))]
    frac = p.ringing_max_frac if p.ringing_max_frac is not None else UNIMODAL_PROMINENCE_FRAC
    # the main pulse ends at the first local minimum after the peak below frac x peak
    after = np.arange(i_pk + 1, len(res) - 1)
    trough = after[(res[after] <= res[after - 1]) & (res[after] <= res[after + 1]) & (res[after] < frac * peak)]
    i_end = int(trough[0]) if len(trough) else None
    if p.unimodal:
        seg = res[: (i_end if i_end is not None else len(res) - 1) + 1]
        pk, props = signal.find_peaks(np.concatenate([[0.0], seg, [0.0]]), prominence=UNIMODAL_PROMINENCE_FRAC * peak)
        prom = sorted(props["prominences"], reverse=True)
        second = float(prom[1] / peak * 100) if len(prom) > 1 else 0.0
        rules.append(_rule("unimodal", second, "% of peak (2nd mode prominence)",
                           f"one mode (no 2nd local max with prominence >= {UNIMODAL_PROMINENCE_FRAC * 100:g} % of peak)",
                           len(pk) <= 1, f"{len(pk)} mode(s)"))
    if p.ringing_max_frac is not None:
        if i_end is None:
            rules.append(_rule("ringing_after_pulse", math.nan, "% of peak", f"< {frac * 100:g} % of peak", None,
                               "not graded: the record ends before the main pulse does"))
        else:
            ring = float(res[i_end:].max() / peak * 100)
            win = (t[-1] - t[i_end]) * 1e3
            rules.append(_rule("ringing_after_pulse", ring, "% of peak", f"< {frac * 100:g} % of peak",
                               bool(ring < frac * 100), f"over the {win:.3g} ms recorded after the main pulse"))
    if p.duration_level_g is not None:
        dur = _time_at_or_above(t, res, p.duration_level_g, i_pk) * 1e3
        rules.append(_rule(f"time_at_or_above_{p.duration_level_g:g}g", dur, "ms",
                           f"{p.duration_min_ms:g}-{p.duration_max_ms:g} ms",
                           bool(p.duration_min_ms <= dur <= p.duration_max_ms)))
    if p.offaxis_max_g is not None:
        gain = cfc_gain_l1(fs, p.cfc) if (offaxis_bound_g and not filtered) else 1.0
        rules.append(_offaxis_rule(p, chans[1] if len(chans) > 1 else None, gain * offaxis_bound_g, offaxis_note))
    graded = [r for r in rules if r["pass"] is not None]
    return {"protocol": p.name, "height_m": float(height_m), "cfc": p.cfc, "sample_rate_hz": fs,
            "peak_resultant_g": peak, "rules": rules, "passed": all(r["pass"] for r in graded),
            "not_graded": [r["rule"] for r in rules if r["pass"] is None], "notes": notes}


# -- Hertz reference ----------------------------------------------------------------------
def hertz_trace(mass_kg: float, k: float, height_m: float, timestep_s: float, pad_s: float = 0.005):
    """(t_s, a_g) of the exact elastic drop sampled at ``timestep_s``, free flight (a = 0) for
    ``pad_s`` either side of the contact, for grading as an accelerometer would record it."""
    pk = peaks_gravity(mass_kg, k, _v0(height_m), G_MPS2)
    tau = float(pk.pulse_width_s)
    t = np.arange(-pad_s, tau + pad_s, timestep_s)
    _, _, a = history_gravity(mass_kg, k, _v0(height_m), G_MPS2, t)
    return t, a / G_MPS2


def hertz_reference(p: Protocol, mass_kg: float, radius_m: float | None = None, subject: str | None = None,
                    timestep_s: float = 1e-5) -> dict:
    """The elastic Hertz heads of mass ``mass_kg`` that the corridor admits, at every height:
    k range (and k/m; E* range for ``radius_m``), the corridor's middle, and the protocol's
    other rules graded on the exact pulse at both ends and the middle (sampled at ``timestep_s``)."""
    if not (mass_kg and mass_kg > 0 and math.isfinite(mass_kg)):
        raise ProtocolError(f"mass_kg={mass_kg!r}: give the head's mass in kg (> 0), e.g. mass_kg=4.54")
    per = []
    for h in p.heights_m:
        lo, hi, src = p.corridor(h, subject)
        k_lo, k_hi, k_mid = (k_for_peak(mass_kg, a, h) for a in (lo, hi, 0.5 * (lo + hi)))
        row = {"height_m": h, "v0_mps": _v0(h), "corridor_low_g": lo, "corridor_high_g": hi, "corridor_source": src,
               "k_low_N_per_m1p5": k_lo, "k_high_N_per_m1p5": k_hi, "k_mid_N_per_m1p5": k_mid,
               "k_over_m_low_per_s2": k_lo / mass_kg, "k_over_m_high_per_s2": k_hi / mass_kg}
        if radius_m:
            row.update({f"E_star_{w}_Pa": 0.75 * row[f"k_{w}_N_per_m1p5"] / math.sqrt(radius_m)
                        for w in ("low", "high", "mid")})
        for w, exact in (("low", lo), ("mid", 0.5 * (lo + hi)), ("high", hi)):
            t, a = hertz_trace(mass_kg, row[f"k_{w}_N_per_m1p5"], h, timestep_s)
            g = grade_pulse(p, t, a, h, subject)
            # at the ends the exact peak sits on the corridor's edge, so its pass/fail there is the
            # filter's rounding: report the filtered peak against the exact one instead
            rules = [r for r in g["rules"] if w == "mid" or r["rule"] != "peak_resultant"]
            row[f"grade_at_k_{w}"] = {r["rule"]: (r["measured"], r["pass"]) for r in rules}
            row[f"filtered_peak_at_k_{w}_g"] = g["peak_resultant_g"]
            row[f"cfc_peak_change_at_k_{w}_pct"] = (g["peak_resultant_g"] / exact - 1) * 100
            row[f"passes_at_k_{w}"] = all(r["pass"] for r in rules if r["pass"] is not None)
        pw = float(peaks_gravity(mass_kg, k_mid, _v0(h), G_MPS2).pulse_width_s)
        row["pulse_width_mid_ms"] = pw * 1e3
        per.append(row)
    k_lo = max(r["k_low_N_per_m1p5"] for r in per)
    k_hi = min(r["k_high_N_per_m1p5"] for r in per)
    k_mid = math.exp(np.mean([math.log(r["k_mid_N_per_m1p5"]) for r in per]))
    out = {"protocol": p.name, "cfc": p.cfc, "mass_kg": mass_kg, "radius_m": radius_m, "subject": subject,
           "law": "m x'' = m g - k x^1.5 (elastic, gravity during contact; engines.hertz)",
           "sample_timestep_s": timestep_s, "per_height": per,
           "k_low_N_per_m1p5": k_lo, "k_high_N_per_m1p5": k_hi, "k_mid_N_per_m1p5": k_mid,
           "range_exists": bool(k_lo <= k_hi),
           "k_mid_rule": ("the k of the corridor's middle" if len(per) == 1 else
                          "geometric mean over the heights of each height's corridor-middle k")}
    if radius_m:
        out.update({f"E_star_{w}_Pa": 0.75 * out[f"k_{w}_N_per_m1p5"] / math.sqrt(radius_m) for w in ("low", "high", "mid")})
    out["elastic_passes_all_rules_at_mid"] = all(r["passes_at_k_mid"] for r in per)
    return out


def reference_lines(ref: dict) -> list[str]:
    """Console/report lines of :func:`hertz_reference`."""
    L = [f"Hertz reference for {ref['protocol']}: elastic head, m = {ref['mass_kg']:.4g} kg, {ref['law']}"]
    for r in ref["per_height"]:
        L.append(f"  {r['height_m']:g} m (v0 {r['v0_mps']:.4g} m/s): corridor {r['corridor_low_g']:.4g}-"
                 f"{r['corridor_high_g']:.4g} g -> k {r['k_low_N_per_m1p5']:.4g}-{r['k_high_N_per_m1p5']:.4g} N/m^1.5 "
                 f"(k/m {r['k_over_m_low_per_s2']:.4g}-{r['k_over_m_high_per_s2']:.4g} s^-2), middle "
                 f"{r['k_mid_N_per_m1p5']:.4g} N/m^1.5, pulse {r['pulse_width_mid_ms']:.3g} ms"
                 + (f"; E* {r['E_star_low_Pa']:.4g}-{r['E_star_high_Pa']:.4g} Pa for R {ref['radius_m']:g} m"
                    if ref.get("radius_m") else ""))
        for w in ("low", "mid", "high"):
            rules = ", ".join(f"{k} {v[0]:.4g} {'PASS' if v[1] else ('FAIL' if v[1] is False else 'not graded')}"
                              for k, v in r[f"grade_at_k_{w}"].items())
            L.append(f"    at k_{w}: filtered peak {r[f'filtered_peak_at_k_{w}_g']:.4g} g "
                     f"(CFC {ref['cfc']:g} at {1 / ref['sample_timestep_s']:g} Hz: "
                     f"{r[f'cfc_peak_change_at_k_{w}_pct']:+.2f} % vs exact); {rules}")
    if not ref["range_exists"]:
        L.append(f"  no single k puts the head inside every height's corridor (k_low {ref['k_low_N_per_m1p5']:.4g} > "
                 f"k_high {ref['k_high_N_per_m1p5']:.4g})")
    L.append(f"  k for the corridor's middle: {ref['k_mid_N_per_m1p5']:.4g} N/m^1.5 ({ref['k_mid_rule']}); "
             + ("an elastic Hertz head there meets every graded rule" if ref["elastic_passes_all_rules_at_mid"] else
                "an elastic Hertz head there does NOT meet every rule (see the FAILs above; peak acceleration and "
                "pulse shape depend on k/m only, so no head mass changes that)"))
    return L


# -- a user's model (check_model --protocol) ----------------------------------------------
def check_protocol(p: Protocol, model_path, body: str | None, geom: str | None, engine: str, timestep_s: float,
                   mass_kg: float | None = None, subject: str | None = None, impact_site: str | None = None) -> dict:
    """Drop the isolated head of a user's model at the protocol's heights (engines'
    ``isolate`` / ``simulate_head``; the protocol's plate is the engine's rigid plane) and
    grade each drop with :func:`grade_pulse`; returns (record, {height: trajectory}); the
    record's ``passed`` is every graded rule at every height."""
    from hertz_head_drop import engines
    from hertz_head_drop.engines.base import MIN_STEPS_PER_PULSE, require_steps
    from hertz_head_drop.engines.user_model import turn_to_site
    backend = engines.backend(engine)
    head = turn_to_site(backend.isolate(model_path, body=body, geom=geom, mass_kg=mass_kg), impact_site)
    geo = head.geometry()
    r_eff = geo.get("effective_radius_m")
    r_eff = float(r_eff) if (r_eff is not None and math.isfinite(r_eff) and r_eff > 0) else None
    ref = hertz_reference(p, head.mass_kg, radius_m=r_eff, subject=subject, timestep_s=timestep_s)
    per, traces = [], {}
    for h, rh in zip(p.heights_m, ref["per_height"]):
        tau = rh["pulse_width_mid_ms"] * 1e-3
        require_steps(tau, timestep_s, "check_model", f"of the corridor's middle at {h:g} m",
                      fix=f"Fix: use timestep_s <= {tau / MIN_STEPS_PER_PULSE:.3g} s.")
        tr = backend.simulate_head(head, h, timestep_s, G_MPS2, max(10 * tau, 0.1))
        off, bound, note = offaxis_channel(p, head, tr) if p.offaxis_max_g is not None else (None, 0.0, "")
        g = grade_pulse(p, tr.t_s, tr.a_mps2 / G_MPS2, h, subject, offaxis_g=off, offaxis_bound_g=bound,
                        offaxis_note=note)
        g["max_tilt_deg"] = float(tr.info.get("max_tilt_deg", math.nan))
        per.append(g)
        traces[h] = tr
    site = ", ".join(p.sites)
    return {"protocol": p.name, "title": p.title, "regulation": p.regulation, "model": str(model_path),
            "engine": engine, "head": head.name, "selector": head.selector, "head_mass_kg": head.mass_kg,
            "mass_source": head.mass_source, "head_contact": head.contact, "timestep_s": timestep_s,
            "heights_m": list(p.heights_m), "height_tol_m": p.height_tol_m, "surface": p.surface,
            "surface_note": ("the engine's rigid plane (check_model's isolated drop); the protocol's plate is "
                             f"{p.surface}"),
            "site": (f"{site} ({SITE_NOT_APPLIED})" if not head.site else
                     f"{site}; struck at {head.site['site']} (impact_site=...; head-frame direction "
                     f"{', '.join(f'{v:.3g}' for v in head.site['direction_head_frame'])})"),
            "cfc": p.cfc, "per_height": per,
            "passed": all(g["passed"] for g in per), "not_graded": sorted({r for g in per for r in g["not_graded"]}),
            "hertz_reference": ref, "sources": p.sources, "unchecked": p.note}, traces


def rules_frame(rec: dict):
    """One row per height and rule (the protocol.csv of check_model)."""
    import pandas as pd
    return pd.DataFrame([{"protocol": rec["protocol"], "height_m": g["height_m"], **r}
                         for g in rec["per_height"] for r in g["rules"]])


def verdict_word(rec: dict, passed: bool | None = None) -> str:
    """PASS / FAIL on the graded rules, naming what was not graded (``passed``: the verdict to
    word, default the protocol's own)."""
    word = "PASS" if (rec["passed"] if passed is None else passed) else "FAIL"
    return word + (f" on the graded rules; not graded: {', '.join(rec['not_graded'])}" if rec["not_graded"] else "")


def report_lines(rec: dict) -> list[str]:
    """The check_model report section of a protocol run."""
    from hertz_head_drop.compare.report import md_table
    df = rules_frame(rec)
    df["pass"] = df["pass"].map(lambda v: "not graded" if v is None else ("PASS" if v else "FAIL"))
    tol = f" +- {rec['height_tol_m'] * 1e3:g} mm" if rec.get("height_tol_m") else ""
    L = [f"## Certification protocol: {rec['title']} ({rec['regulation']})", "",
         f"**Protocol verdict: {verdict_word(rec)}**", "",
         f"- Drop: {', '.join(f'{h:g}' for h in rec['heights_m'])} m{tol} (run at the nominal height) onto "
         f"{rec['surface_note']}; engine {rec['engine']}, timestep {rec['timestep_s']:g} s.",
         f"- Site: {rec['site']}.",
         f"- Head: {rec['selector']} `{rec['head']}`, {rec['head_mass_kg']:.4g} kg ({rec['mass_source']}); "
         f"contact as found `{rec['head_contact']}`.",
         f"- Filtering: SAE J211 CFC {rec['cfc']:g} (engines.metrics.cfc_filter) on the head acceleration; "
         "resultant = |filtered normal acceleration| (the isolated drop has one channel).", "",
         md_table(df[["height_m", "rule", "measured", "unit", "limit", "pass", "note"]]), ""]
    for g in rec["per_height"]:
        L += [f"- {g['height_m']:g} m: {n}" for n in g["notes"]]
    L += ["### Hertz reference for this head's mass", "", "```", *reference_lines(rec["hertz_reference"]), "```", "",
          "Sources of the protocol's numbers:", "", *(f"- {k}: {v}" for k, v in rec["sources"].items()),
          f"- not checked against the CFR text: {rec['unchecked']}", ""]
    return L
