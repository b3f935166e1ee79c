"""Tuned engines over the scenario registry: departures from Hertz and from the infant data.

For each engine, scenarios are grouped by their Hertz law (mass, k); one calibration per
group (multi-height over the group's heights, single-height when it has one) is made at
the run's timestep, then every scenario of the group is simulated with it. Each scenario
yields tidy rows per metric against the like-for-like Hertz reference (gravity during
contact) and, where the paper has one, against the infant test mean (+- SD corridor).
"""
from __future__ import annotations

import time
from collections import defaultdict
from typing import Callable

import numpy as np
import pandas as pd

from hertz_head_drop import engines, io
from hertz_head_drop.scenes.defaults import DEFAULT_TIMESTEP_S
from hertz_head_drop.engines.metrics import curve_rms_pct, metrics
from hertz_head_drop.compare.reproduce import infant_tests, load, scenario_for
from hertz_head_drop.engines.hertz import HertzEngine
from hertz_head_drop.engines.hertz.fast import scene_metrics
from hertz_head_drop.scenes import G_MPS2, registry

TIMESTEP_S = DEFAULT_TIMESTEP_S
METRICS = ("peak_accel_g", "pulse_width_ms", "max_compression_mm", "time_to_peak_ms", "peak_force_N", "hic15",
           "loading_jerk_g_per_ms")
QUICK_SCENARIOS = ("aprica_steel_base", "neonate_aluminium_15cm", "neonate_aluminium_30cm", "P14M_aluminium_30cm")

def reference_metrics(scene) -> dict[str, float]:
    """Exact Hertz metrics (gravity during contact) of one scene, by the closed forms of
    :mod:`engines.hertz.fast` instead of sampling the 2001-point history: the same numbers
    to within the sampled version's own error (HIC15 and jerk ~1e-6 relative), 20x cheaper."""
    return scene_metrics(scene, contact_gravity=True)


def available() -> list[str]:
    """The runs whose simulator is installed: hertz first, then each engine's tuned runs."""
    out = ["hertz"]
    for b in engines.backends(available_only=True):
        out += [r for r in b.runs if r not in out]
    return out


def tuner(name: str) -> Callable:
    """``tuner(run)(scenes, timestep_s, **dissipation) -> (engine, params)``: the engine's
    calibration for run ``name`` (``dissipation``: restitution, damping_formula, or none)."""
    tuned = [r for r in engines.run_names() if r != "hertz"]
    if name not in tuned:
        raise ValueError(f"unknown engine {name!r}; available: hertz, {', '.join(tuned)}")
    b = engines.backend(name)
    return lambda scenes, timestep_s, **dissipation: b.tune(name, scenes, timestep_s, **dissipation)


def _test_refs() -> dict:
    """scenario -> quantity -> [(mean, sd, label)] for every external reference of that case.

    Labels: ``test (Table 5)`` for the all-direction infant means (Tables 5-9), ``test
    (Table 12, vertex)`` for the per-direction means of Tables 12-15 (the sphere model is
    the same for every direction, so each direction's corridor is checked separately),
    ``test (Table 2)`` for the Aprica dummy and ``li2013_fe (Table 11)`` for Li et al.'s FE
    values on concrete and hard foam (no SD).
    """
    inf = infant_tests()
    out: dict = defaultdict(lambda: defaultdict(list))
    for _, r in inf.iterrows():
        scen = f"{registry.canonical_subject(r.subject)}_aluminium_{round(r.height_m * 100):d}cm"
        label = f"test ({r.table})" if r.direction == "all" else f"test ({r.table}, {r.direction})"
        out[scen][r.quantity].append((r["mean"], r["sd"], label))
    ap = load("aprica_dummy")
    for _, r in ap[(ap.kind == "test") & (ap.case == "base") & (ap.quantity != "restitution")].iterrows():
        out["aprica_steel_base"][r.quantity].append((r.value, np.nan, f"test ({r.table})"))
    li = load("li2013_fe")
    for _, r in li[li.kind == "li2013_fe"].iterrows():
        scen = scenario_for(r.subject, r.height_m, r.surface)
        out[scen]["peak_accel_g"].append((r.peak_accel_g, np.nan, f"li2013_fe ({r.table})"))
    return out


def in_corridor(value: float, mean: float, sd: float):
    """True when ``value`` lies in mean +- 1 SD (inclusive); NA when the reference has no SD."""
    if sd is None or not np.isfinite(sd):
        return pd.NA
    return bool(mean - sd <= value <= mean + sd)


def select_scenarios(quick: bool, subjects) -> list:
    if quick:
        sc = [registry.scenario(n) for n in QUICK_SCENARIOS]
    else:
        sc = registry.scenarios()
    if subjects:
        want = {registry.canonical_subject(s) for s in subjects}
        sc = [s for s in sc if s.head.name in want]
    return sc


def dissipation(restitution: float | None = None, damping_formula: str = "exact") -> dict:
    """{} for the elastic reference (restitution None or 1: every call exactly as before),
    else the keywords of the Hunt–Crossley reference and of each engine's ``tune``."""
    if restitution is None or float(restitution) == 1.0:
        return {}
    return {"restitution": float(restitution), "damping_formula": str(damping_formula)}


def calibration_groups(scenes) -> dict:
    """The scenes grouped by their Hertz law: (head, surface, k, mass) -> scenes, in order. One
    calibration per group (:func:`run_engine`)."""
    groups: dict = defaultdict(list)
    for s in scenes:
        groups[(s.head.name, s.surface.name, round(s.stiffness_N_per_m1p5, 6), s.head.mass_kg)].append(s)
    return groups


def run_engine(name: str, quick: bool = False, subjects=None, timestep_s: float = TIMESTEP_S,
               progress: Callable[[str], None] = lambda m: None, restitution: float | None = None,
               damping_formula: str = "exact") -> dict:
    """Calibrate and run one engine over the selected scenarios; never raises per case.

    The reference is exact Hertz with gravity during contact; with ``restitution`` e < 1 it
    is the dissipative Hunt–Crossley law F = k x^1.5 (1 + alpha xdot) with alpha from
    ``damping_formula`` (engines/hertz/dissipative.py), every engine is tuned to that law
    (its backend's ``tune(..., restitution, damping_formula)``), and the rows gain
    ``rebound_velocity_ratio`` (the achieved e against the reference's). Rows keep
    ``reference_kind == 'hertz'``: the run's reference, named in the report and manifest.
    """
    tune = tuner(name)
    diss = dissipation(restitution, damping_formula)
    metric_names = METRICS + (("rebound_velocity_ratio",) if diss else ())
    scen = [s.with_settings(timestep_s=timestep_s) for s in select_scenarios(quick, subjects)]
    groups = calibration_groups(scen)
    refs = _test_refs()
    rows, failures, params, traces = [], [], [], {}
    hertz = HertzEngine(contact_gravity=True, **diss)
    n_done, n_all = 0, len(scen)
    for key, members in groups.items():
        t0 = time.perf_counter()
        try:
            engine, p = tune(members, timestep_s, **diss)
            label = members[0].name if len(members) == 1 else "/".join(map(str, key[:2]))
            p = dict(p, group=label, heights_m=sorted({m.drop_height_m for m in members}),
                     calibration_wall_s=round(time.perf_counter() - t0, 3))
            params.append(p)
        except Exception as e:
            for s in members:
                failures.append({"case": s.name, "engine": name, "stage": "calibration", "error": f"{type(e).__name__}: {e}"})
            n_done += len(members)
            progress(f"[{name}] calibration for {key[0]} on {key[1]} FAILED: {e}")
            continue
        for s in members:
            n_done += 1
            progress(f"[{name}] {n_done}/{n_all} {s.name}")
            try:
                tr = engine.simulate(s)
                ref = hertz.simulate(s)   # the sampled history, for curve_rms_pct and the figures
                # elastic: the closed forms; dissipative: the reference history (its peaks are samples)
                m, mh = metrics(tr), (metrics(ref) if diss else reference_metrics(s))
                m["curve_rms_pct"], mh["curve_rms_pct"] = curve_rms_pct(tr, ref), 0.0
                if s.name in QUICK_SCENARIOS:  # kept for the overlay figures
                    traces[s.name] = (tr, ref)
            except Exception as e:
                failures.append({"case": s.name, "engine": name, "stage": "simulate", "error": f"{type(e).__name__}: {e}"})
                continue
            for q in metric_names + ("curve_rms_pct",):
                rows.append({"case": s.name, "engine": name, "metric": q, "value": m[q], "reference": mh[q],
                             "reference_kind": "hertz", "diff_pct": (m[q] / mh[q] - 1) * 100 if q != "curve_rms_pct" else m[q],
                             "in_corridor": pd.NA, "group": p["group"]})
                for mean, sd, label in refs.get(s.name, {}).get(q, []):
                    rows.append({"case": s.name, "engine": name, "metric": q, "value": m[q], "reference": mean,
                                 "reference_kind": label, "diff_pct": (m[q] / mean - 1) * 100,
                                 "in_corridor": in_corridor(m[q], mean, sd), "group": p["group"]})
    return {"rows": pd.DataFrame(rows), "failures": failures, "params": params, "traces": traces}


RESIDUAL_LINTHRESH_PCT = 0.1  # residual axes are linear below 0.1 % of the Hertz peak, logarithmic above


def _hertz_at(ref, tr):
    """Hertz acceleration at the engine's sample times and Hertz force at the engine's
    compressions (loading branch of F(x) = k x^1.5, which is single-valued), zero off contact."""
    a = np.interp(tr.t_s, ref.t_s, ref.a_mps2, left=0.0, right=0.0)
    i = int(np.argmax(ref.x_m))
    f = np.interp(tr.x_m, ref.x_m[:i + 1], ref.force_N[:i + 1], left=0.0)
    return a, f


def figures(out_dir, traces: dict) -> None:
    """Acceleration overlays and force-compression curves of the runs' own trajectories, each
    with a residual panel below: (engine - Hertz) in % of the Hertz peak, on one shared
    symmetric-log axis, so that an engine lying under the Hertz curve is still visible.

    traces: engine -> scenario -> (trajectory, Hertz reference), from :func:`run_engine`.
    """
    import matplotlib.pyplot as plt
    from hertz_head_drop.compare.report import ENGINE_COLOURS, ENGINE_MARKERS, legend_below
    cases = [c for c in QUICK_SCENARIOS if any(c in t for t in traces.values())]
    n = max(len(cases), 1)
    kw = dict(figsize=(4 * n, 5.2), squeeze=False, height_ratios=(2, 1), sharex="col")
    fig, axs = plt.subplots(2, n, **kw)
    fig2, axs2 = plt.subplots(2, n, **kw)
    for ax in axs[1, 1:]:
        ax.sharey(axs[1, 0])
    for ax in axs2[1, 1:]:
        ax.sharey(axs2[1, 0])
    for i, c in enumerate(cases):
        ref = next(t[c][1] for t in traces.values() if c in t)
        a_peak, f_peak = float(np.max(ref.a_mps2)), float(np.max(ref.force_N))
        axs[0, i].plot(ref.t_s * 1e3, ref.a_mps2 / G_MPS2, color=ENGINE_COLOURS["hertz"], lw=2.0, label="Hertz")
        axs2[0, i].plot(ref.x_m * 1e3, ref.force_N, color=ENGINE_COLOURS["hertz"], lw=2.0, label="Hertz")
        for e, by_case in sorted(traces.items()):
            if c not in by_case:
                continue
            tr = by_case[c][0]
            sel = (tr.t_s > -1e-3) & (tr.t_s < ref.t_s[-1] * 1.3)
            style = dict(ls="--", lw=1.0, color=ENGINE_COLOURS.get(e), marker=ENGINE_MARKERS.get(e, "o"), mfc="none",
                         ms=5, markevery=max(int(sel.sum()) // 12, 1), label=e)
            a_h, f_h = _hertz_at(ref, tr)
            axs[0, i].plot(tr.t_s[sel] * 1e3, tr.a_mps2[sel] / G_MPS2, **style)
            axs2[0, i].plot(tr.x_m[sel] * 1e3, tr.force_N[sel], **style)
            axs[1, i].plot(tr.t_s[sel] * 1e3, (tr.a_mps2[sel] - a_h[sel]) / a_peak * 100, **style)
            axs2[1, i].plot(tr.x_m[sel] * 1e3, (tr.force_N[sel] - f_h[sel]) / f_peak * 100, **style)
        axs[0, i].set(title=c, ylabel="head acceleration [g]")
        axs[1, i].set(xlabel="time since contact [ms]", ylabel="engine - Hertz\n[% of Hertz peak]")
        axs2[0, i].set(title=c, ylabel="contact force [N]", xlim=(0, None))
        axs2[1, i].set(xlabel="compression [mm]", ylabel="engine - Hertz\n[% of Hertz peak]")
        for ax in (axs[1, i], axs2[1, i]):
            ax.set_yscale("symlog", linthresh=RESIDUAL_LINTHRESH_PCT)
            ax.axhline(0, color=ENGINE_COLOURS["hertz"], lw=0.8)
        for ax in (*axs[:, i], *axs2[:, i]):
            ax.grid(alpha=0.3)
    for f, a in ((fig, axs), (fig2, axs2)):
        f.tight_layout()
        legend_below(f, a, ncol=6)
    io.save_figure(out_dir / "figures" / "engines_accel.png", fig)
    io.save_figure(out_dir / "figures" / "engines_force_compression.png", fig2)
