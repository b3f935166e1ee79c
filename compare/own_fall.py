"""The user's own fall, graded: the head's contact in a whole-body fall of the user's own
MuJoCo model against the exact force law in the same model and the same fall.

For each scenario (``engines.mujoco.fall``) and each contact set-up the model is stepped from
the same initial state; the reference is the same model with the native head-floor contact
switched off and ``F = k x^1.5 (1 + alpha xdot)`` applied at the deepest head point
(``HeadContact(mode="applied")``). Up to the head's touchdown both runs are the same model on the
same floor, so every difference is the head contact's.

Measured per run (``analyse``), over the head's first force pulse (first step with a head-floor
force to the first without):

* ``force_law_ratio_at_peak``: F / (k x^1.5) at the force peak, and its range where F > 25 % of
  the peak (``RATIO_BAND``); the loading exponent n of a log-log fit F ~ x^n over the loading
  samples above 5 % of the peak (Hertz: 1.5);
* ``m_eff_touchdown_kg`` and its range over the pulse: 1 / (n^T J M^-1 J^T n) at the deepest
  head point (``engines.mujoco.hertz_contact.effective_mass``);
* the head's peak acceleration along the floor normal (g; d(vz)/dt + g of the head body's
  centre of mass, forward difference), the pulse width (ms), the compression (max penetration
  of the deepest head geom, mm) and HIC15 of that acceleration (``engines.metrics.hic``);
* each head geom's share of the pulse's impulse; the floor force of every other part; a
  penetration without force (a constraint contact inactive while penetrating).

Targets (issue 23): ratio within 2 % at the peak and 5 % over the pulse; peak, pulse and
compression within 2 % of the reference, HIC within 5 %. A fall in which the head never touches
the floor within the simulated time is reported as "no head strike" and not graded.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from hertz_head_drop.engines.metrics import hic
from hertz_head_drop.scenes.defaults import DEFAULT_TIMESTEP_S

RATIO_BAND = 0.25            # the ratio's range is taken where F > 25 % of the peak force
LOADING_FLOOR = 0.05         # the loading exponent is fitted above 5 % of the peak force
TARGETS_PCT = {"force_law_ratio_at_peak": 2.0, "force_law_ratio_range": 5.0, "peak_accel_g": 2.0,
               "pulse_width_ms": 2.0, "max_compression_mm": 2.0, "hic15": 5.0}
DEPARTURE_METRICS = ("peak_accel_g", "pulse_width_ms", "max_compression_mm", "hic15")


PATCH_MASS_TOL = 0.02       # a static patch's law holds while m_eff stays within 2 % of the mass it was built for


def head_accel_g(st) -> np.ndarray:
    """The head's acceleration along the floor normal, g: d(vz)/dt + g of its centre of mass, a
    forward difference (the force in step i changes v_i into v_{i+1}); the last sample repeats."""
    vz, g = st.head_vz_mps, st.gravity_mps2
    a = np.empty_like(vz)
    a[:-1] = np.diff(vz) / st.timestep_s + g
    a[-1] = a[-2] if len(a) > 1 else 0.0
    return a / g


def analyse(st, k_N_per_m1p5: float) -> dict:
    """The head's first pulse in a fall (module docstring); ``st`` is ``engines.mujoco.fall.FallStates``."""
    F, x, dt = st.force_N, st.x_m, st.timestep_s
    on = np.flatnonzero(F > 0)
    out = {"contact": st.contact, "head_strike": bool(len(on)), "head_geoms": list(st.head_geoms),
           "head_body_mass_kg": st.head_mass_kg, "head_subtree_mass_kg": st.subtree_mass_kg,
           "total_mass_kg": st.total_mass_kg, "simulated_s": float(st.t_s[-1] - st.t_s[0]) if len(st.t_s) else 0.0}
    if not len(on):
        out["note"] = (f"no head strike: the head did not touch the floor in the {out['simulated_s']:.2f} s simulated "
                       "(not graded)")
        return out
    j0 = int(on[0])
    after = np.flatnonzero(F[j0:] <= 0)
    j1 = j0 + int(after[0]) if len(after) else len(F) - 1
    w = slice(j0, j1)
    a_g = head_accel_g(st)
    ipk = j0 + int(np.argmax(F[w]))
    Fpk = float(F[ipk])
    law = k_N_per_m1p5 * np.clip(x, 0.0, None) ** 1.5
    band = np.flatnonzero((F[w] > RATIO_BAND * Fpk) & (x[w] > 0)) + j0
    ratios = F[band] / law[band]
    load = np.flatnonzero((F[j0:ipk + 1] > LOADING_FLOOR * Fpk) & (x[j0:ipk + 1] > 0)) + j0
    expo = (float(np.polyfit(np.log(x[load]), np.log(F[load]), 1)[0]) if len(load) >= 3 else math.nan)
    me = st.m_eff_kg[w]
    t_rel = st.t_s - st.t_s[j0]
    pen = np.flatnonzero(x > 0)
    inactive = 0
    if len(pen) and pen[0] < j0:
        inactive = int(j0 - pen[0])
    imp = st.geom_force_N[w].sum(axis=0) * dt
    other_first = np.flatnonzero(st.other_force_N > 0)
    out.update({
        "touchdown_s": float(st.t_s[j0]),
        "peak_accel_g": float(a_g[w].max()),
        "pulse_width_ms": (j1 - j0) * dt * 1e3,
        "max_compression_mm": float(x[w].max()) * 1e3,
        "hic15": float(hic(t_rel[j0:j1 + 1], a_g[j0:j1 + 1])),
        "peak_force_N": Fpk,
        "force_law_ratio_at_peak": Fpk / float(law[ipk]) if law[ipk] > 0 else math.inf,
        "force_law_ratio_min": float(ratios.min()) if len(ratios) else math.nan,
        "force_law_ratio_max": float(ratios.max()) if len(ratios) else math.nan,
        "loading_exponent": expo,
        "m_eff_touchdown_kg": float(st.m_eff_kg[j0]),
        "m_eff_min_kg": float(np.nanmin(me)), "m_eff_max_kg": float(np.nanmax(me)),
        "head_separated": bool(len(after)),
        "strain_pct_of_radius": math.nan,
        "impulse_share": {n: (float(v / imp.sum()) if imp.sum() > 0 else math.nan)
                          for n, v in zip(st.head_geoms, imp)},
        "other_parts_first_s": float(st.t_s[other_first[0]]) if len(other_first) else math.nan,
        "other_force_during_pulse_N": float(st.other_force_N[w].max()) if j1 > j0 else 0.0,
        "penetration_without_force_ms": inactive * dt * 1e3,
        "penetration_at_first_force_mm": float(x[j0]) * 1e3,
    })
    out["notes"] = _pulse_notes(out, k_N_per_m1p5, inactive * dt * 1e3, float(x[j0]))
    return out


def _pulse_notes(m: dict, k_N_per_m1p5: float, inactive_ms: float, x0_m: float) -> list[str]:
    """What makes a fall's head pulse other than a lone Hertz strike: other parts on the floor,
    penetration before any force (``inactive_ms`` long, ``x0_m`` deep at the first force: an
    inactive constraint contact), no separation."""
    notes = []
    if m["other_force_during_pulse_N"] > 0:
        notes.append(f"other parts were on the floor during the head's pulse (up to {m['other_force_during_pulse_N']:.0f}"
                     " N): the head did not strike alone")
    if inactive_ms:
        notes.append(f"the head penetrated the floor {inactive_ms:.2f} ms before any force "
                     f"({x0_m * 1e3:.2f} mm at the first force; k x^1.5 would be {k_N_per_m1p5 * x0_m ** 1.5:.0f} N)")
    if not m["head_separated"]:
        notes.append("the head was still on the floor at the end of the simulated time")
    return notes


@dataclass
class SetupResult:
    """One contact set-up in one fall, against the reference in the same fall."""

    setup: str
    metrics: dict
    departures_pct: dict = field(default_factory=dict)
    passed: bool | None = None            # None: not graded (no head strike, or the reference itself)
    failed: list[str] = field(default_factory=list)

    def to_dict(self) -> dict:
        return {"setup": self.setup, "metrics": self.metrics, "departures_pct": self.departures_pct,
                "passed": self.passed, "failed": self.failed}


def grade(m: dict, ref: dict, targets=TARGETS_PCT) -> tuple[dict, bool | None, list[str]]:
    """(departures %, passed, failed metric names) of a set-up's metrics against the reference's."""
    if not (m.get("head_strike") and ref.get("head_strike")):
        return {}, None, []
    dep = {q: (m[q] / ref[q] - 1) * 100 if ref[q] else math.nan for q in DEPARTURE_METRICS}
    dep["force_law_ratio_at_peak"] = (m["force_law_ratio_at_peak"] - 1) * 100
    worst = max(abs(m["force_law_ratio_min"] - 1), abs(m["force_law_ratio_max"] - 1))
    dep["force_law_ratio_range"] = worst * 100 if math.isfinite(worst) else math.nan
    failed = [q for q, tol in targets.items() if not (abs(dep[q]) <= tol)]
    return dep, not failed, failed


@dataclass
class FallResult:
    """A scenario: its set-up notes, the reference and each graded set-up (SciPy-style result)."""

    scenario: str
    notes: list[str]
    reference: dict
    setups: list[SetupResult]
    k_N_per_m1p5: float
    traces: dict = field(default_factory=dict)    # setup -> (t from touchdown ms, a g), with keep_traces

    @property
    def success(self) -> bool:
        graded = [s.passed for s in self.setups if s.passed is not None]
        return bool(graded) and all(graded)

    @property
    def status(self) -> str:
        if not self.reference.get("head_strike"):
            return "no head strike (not graded)"
        return "PASS" if self.success else "FAIL"

    def to_dict(self) -> dict:
        return {"scenario": self.scenario, "status": self.status, "success": self.success, "notes": self.notes,
                "k_N_per_m1p5": self.k_N_per_m1p5, "targets_pct": dict(TARGETS_PCT),
                "reference": self.reference, "setups": [s.to_dict() for s in self.setups]}


def check_fall(model_path, body: str, scenario: str, subject: str = "11mo", surface: str = "aluminium",
               setups: dict | None = None, timestep_s: float = DEFAULT_TIMESTEP_S, floor=None, keyframe: str | None = None,
               restitution: float | None = None, package_roots=None, geoms=None, more_setups=None,
               keep_traces: bool = False) -> FallResult:
    """Grade the head contact of ``model_path`` in one scenario.

    ``setups``: name -> ``(model_path, contact_factory)``; ``contact_factory(model)`` returns a
    :class:`HeadContact` or None (the model's own contact). Default: ``{"as_given": (model_path,
    None)}``. ``more_setups(reference_metrics)`` adds set-ups built from the reference (a patch
    made for this fall's effective mass). The reference is ``HeadContact(mode="applied")`` in
    ``model_path`` itself."""
    from hertz_head_drop.engines.mujoco import fall as fl
    from hertz_head_drop.engines.mujoco.head_contact import HeadContact, law_stiffness
    k = law_stiffness(subject, surface)
    setups = setups or {"as_given": (model_path, None)}
    model, notes = fl.load(model_path, body, timestep_s, package_roots, floor, keyframe)
    fall = fl.prepare(model, body, scenario, floor=floor, keyframe=keyframe, geoms=geoms)
    notes = notes + fall.notes
    ref_contact = HeadContact(model, body, k_N_per_m1p5=k, restitution=restitution, floor=floor, geoms=geoms,
                              quiet=True)
    traces = {}
    st_ref = fl.rollout(fall, ref_contact)
    ref = analyse(st_ref, k)
    if keep_traces:
        traces["reference"] = accel_trace(st_ref)
    ref["contact"] = "reference: exact force law k x^1.5" + (f" with restitution {restitution:g}" if restitution
                                                             else "")
    results = []
    if more_setups is not None:
        setups = {**setups, **more_setups(ref)}
    for name, (path, factory) in setups.items():
        m_, n_ = fl.load(path, body, timestep_s, package_roots, floor, keyframe)
        f_ = fl.prepare(m_, body, scenario, floor=floor, keyframe=keyframe, geoms=geoms)
        contact = factory(m_) if factory is not None else None
        if contact is not None:
            notes.extend(f"{name}: {n}" for n in contact.notes)
        st_ = fl.rollout(f_, contact)
        met = analyse(st_, k)
        met["model_file"] = str(path)
        if keep_traces:
            traces[name] = accel_trace(st_, touchdown_s=ref.get("touchdown_s"))
        built = fl.built_for_kg(m_)
        if built is not None and met.get("head_strike"):
            met["patch_built_for_m_eff_kg"] = built
            r_ = met["m_eff_touchdown_kg"] / built
            if abs(r_ - 1) > PATCH_MASS_TOL:
                met.setdefault("notes", []).append(
                    f"this patch was built for an effective mass of {built:.4g} kg; in this fall the head contact sees "
                    f"{met['m_eff_touchdown_kg']:.4g} kg at touchdown ({r_:.3g} x), outside the +-{PATCH_MASS_TOL:.0%} "
                    "where its law holds (diagexact: force ~ m_eff / m_built): use HeadContact in your loop, or "
                    "check-model --apply --scenario for this fall")
        dep, ok, failed = grade(met, ref)
        results.append(SetupResult(name, met, dep, ok, failed))
    if not ref.get("head_strike"):
        notes.append(ref.get("note", "no head strike"))
    return FallResult(fall.scenario.text, notes, ref, results, k, traces)


def accel_trace(st, touchdown_s=None, before_ms: float = 2.0, after_ms: float = 30.0):
    """(t from the head's touchdown ms, head acceleration along the floor normal g) around the pulse;
    ``touchdown_s`` sets the time origin (default this run's own first head force)."""
    on = np.flatnonzero(st.force_N > 0)
    if touchdown_s is None:
        touchdown_s = float(st.t_s[on[0]]) if len(on) else float(st.t_s[-1])
    a_g = head_accel_g(st)
    t = (st.t_s - touchdown_s) * 1e3
    w = (t >= -before_ms) & (t <= after_ms)
    return t[w], a_g[w]


# -- check_model's scenario stage -----------------------------------------------------------
from hertz_head_drop.scenes.registry import SMALL_STRAIN_LIMIT as STRAIN_LIMIT   # compression / radius


def scenario_stage(model_path, body: str, scenarios, subject: str, surface: str, timestep_s: float,
                   patched=None, params=None, floor=None, keyframe: str | None = None,
                   restitution: float | None = None, package_roots=None, geoms=None, head=None, out=None,
                   params_record: dict | None = None) -> list[FallResult]:
    """check_model ``--scenario``: each scenario graded for the model as given, the patched file
    (``--apply``, built for the isolated head), with an export a patch built for this fall's
    effective mass at touchdown (``*_patched_<scenario>.xml``, written to ``out``) and
    ``HeadContact(mode="scaled")``. The verdict set-up is the file check-model hands the user for
    that fall: the patch built for it, else the ``--apply`` patch, else the model as given."""
    from hertz_head_drop.engines.mujoco.head_contact import HeadContact
    setups = {"as_given": (model_path, None)}
    if patched is not None:
        setups["patched"] = (patched, None)
    if params is not None:
        setups["head_contact_scaled"] = (model_path, lambda m: HeadContact(m, body, params=params, mode="scaled",
                                                                           floor=floor, geoms=geoms, quiet=True))
    from hertz_head_drop.engines.mujoco.fall import head_radii_m
    radii = head_radii_m(model_path, body, package_roots)     # the user's head spheres, read once
    results = []
    for s in scenarios:
        more = None
        if params_record is not None and head is not None and out is not None:
            more = _fall_patch(head, params_record, out, s)
        r = check_fall(model_path, body, s, subject, surface, setups, timestep_s, floor, keyframe, restitution,
                       package_roots, geoms, more)
        names = [su.setup for su in r.setups]
        verdict_setup = next(n for n in ("patched_for_this_fall", "patched", "as_given") if n in names)
        for su in r.setups:
            su.metrics["verdict_setup"] = su.setup == verdict_setup
        for su in [SetupResult("reference", r.reference)] + r.setups:
            top = max(su.metrics.get("impulse_share", {}).items(), key=lambda kv: kv[1], default=(None, 0))[0]
            if su.metrics.get("head_strike") and top is not None:
                rad = radii.get(top, math.nan)
                su.metrics["strain_pct_of_radius"] = su.metrics["max_compression_mm"] * 1e-3 / rad * 100
                if su.metrics["max_compression_mm"] * 1e-3 > STRAIN_LIMIT * rad:
                    su.metrics.setdefault("notes", []).append(
                        f"compression {su.metrics['max_compression_mm']:.1f} mm is "
                        f"{su.metrics['strain_pct_of_radius']:.0f} % of the head radius {rad * 1e3:.1f} mm (beyond "
                        f"{STRAIN_LIMIT:.0%}, Hertz's small-strain premise no longer holds)")
        results.append(r)
    return results


def _slug(text: str) -> str:
    import re
    return re.sub(r"[^A-Za-z0-9.]+", "_", text).strip("_")


def _fall_patch(head, params_record: dict, out, scenario: str):
    """A set-up maker: the export patched into the model, re-calibrated for the effective mass the
    reference sees at touchdown in this fall (``engines.mujoco.user_model.apply_mujoco``)."""
    from pathlib import Path
    from hertz_head_drop.engines.mujoco.user_model import apply_mujoco

    def make(ref: dict) -> dict:
        if not ref.get("head_strike"):
            return {}
        path = Path(out) / f"{Path(head.model_path).stem}_patched_{_slug(scenario)}.xml"
        apply_mujoco(head, params_record, path, m_eff_kg=ref["m_eff_touchdown_kg"], impact=f"scenario {scenario}")
        return {"patched_for_this_fall": (path, None)}
    return make


def verdict(results: list[FallResult]) -> bool | None:
    """True/False over every graded scenario's verdict set-up; None when none was graded."""
    graded = [su.passed for r in results for su in r.setups if su.metrics.get("verdict_setup") and su.passed is not None]
    return None if not graded else all(graded)


def rows(results: list[FallResult]) -> list[dict]:
    """One row per scenario and set-up (the reference included): metrics and signed departures."""
    keys = ("m_eff_touchdown_kg", "m_eff_min_kg", "m_eff_max_kg", "force_law_ratio_at_peak", "force_law_ratio_min",
            "force_law_ratio_max", "loading_exponent", "peak_accel_g", "pulse_width_ms", "max_compression_mm",
            "hic15", "peak_force_N", "strain_pct_of_radius", "penetration_without_force_ms")
    out = []
    for r in results:
        for name, m, dep, ok in ([("reference", r.reference, {}, None)]
                                 + [(s.setup, s.metrics, s.departures_pct, s.passed) for s in r.setups]):
            row = {"scenario": r.scenario, "setup": name, "head_strike": m.get("head_strike", False)}
            row.update({k: m.get(k, math.nan) for k in keys})
            row.update({f"{q}_dep_pct": dep.get(q, math.nan) for q in TARGETS_PCT})
            row["impulse_share"] = "; ".join(f"{g} {v:.3f}" for g, v in m.get("impulse_share", {}).items())
            row["pass"] = "" if ok is None else ("PASS" if ok else "FAIL")
            out.append(row)
    return out


def report_md(results: list[FallResult]) -> list[str]:
    """The report section "Your own falls"."""
    import pandas as pd
    from hertz_head_drop.compare.report import md_table
    L = ["## Your own falls (whole model, graded against the exact force law in the same fall)", "",
         "Each scenario starts the user's whole model from the same state on its own floor; the reference is the same "
         "model with the native head-floor contact switched off and F = k x^1.5 applied at the deepest head point. "
         "Targets: F/(k x^1.5) within "
         f"{TARGETS_PCT['force_law_ratio_at_peak']:g} % at the force peak and {TARGETS_PCT['force_law_ratio_range']:g} % "
         "where F > 25 % of the peak; peak acceleration, pulse width, compression within "
         f"{TARGETS_PCT['peak_accel_g']:g} %, HIC15 within {TARGETS_PCT['hic15']:g} %. A result holds for the fall it "
         "was measured in only.", ""]
    if results:
        cols = ["scenario", "setup", "m_eff_touchdown_kg", "m_eff_min_kg", "m_eff_max_kg", "force_law_ratio_at_peak",
                "force_law_ratio_min", "force_law_ratio_max", "loading_exponent", "peak_accel_g", "peak_accel_g_dep_pct",
                "pulse_width_ms_dep_pct", "max_compression_mm_dep_pct", "hic15_dep_pct", "impulse_share", "pass"]
        L += [md_table(pd.DataFrame(rows(results))[cols]), ""]
    for r in results:
        L += [f"- `{r.scenario}`: {r.status}. " + " ".join(f"{n}." for n in r.notes)]
        for s in r.setups:
            for n in s.metrics.get("notes", []):
                L += [f"  - {s.setup}: {n}"]
    L += ["", "`HeadContact` (Python: `hertz_head_drop.HeadContact(model, body, subject)`) keeps the head-floor force "
          "on the law per step in any fall; `mode=\"applied\"` is the reference above.", ""]
    return L


def attached_bodies(model_path, head, package_roots=None) -> int:
    """How many bodies besides the head's subtree fall with the head (0: a free head on its own);
    a head selected as a geom counts the other collision geoms of its body as attached too."""
    from hertz_head_drop.engines.mujoco.fall import attached_count
    own = [int(r["id"]) for r in head.records] if head.selector == "geom" else None
    return attached_count(model_path, head.body_name, own, package_roots)


def default_scenarios(model_path, head, heights_m, package_roots=None) -> tuple[str, ...]:
    """The verdict is about the user's model: a head attached to anything is also graded in the
    whole model falling head-first (``drop:lead:H``) from each height; a free head is not."""
    n = attached_bodies(model_path, head, package_roots)
    if not n:
        return ()
    head.notes.append(f"the head is attached ({n} other bodies or geoms fall with it): the verdict includes the whole "
                      "model falling head-first from each height on its own floor (scenario drop:lead:H); scenarios=... "
                      "grades your own fall, isolated_only=True the isolated head alone")
    return tuple(f"drop:lead:{h:g}" for h in heights_m)
