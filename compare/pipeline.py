"""The run_all pipeline: each step isolated so that one failure never loses the others.

The engine steps (each engine run's calibrations and drops, each engine's calibration
targets) are independent of one another and of the Hertz steps, so with ``workers > 1``
they run on worker processes while this process computes the reproduction and the Hertz
figures. Results are collected, files written and steps recorded in one fixed order, so
the outputs do not depend on the number of workers (tested byte for byte; only the
measured wall times differ).
"""
from __future__ import annotations

import multiprocessing
import os
import re
import sys
import time
import traceback
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd

from hertz_head_drop.calibration import paper_model
from hertz_head_drop import engines as engine_registry
from hertz_head_drop import io
from hertz_head_drop.compare import aprica
from hertz_head_drop.compare import engine_figures, engine_runs, html_report, population, report, sections
from hertz_head_drop.compare.reproduce import reproduction_table, table_average_check
from hertz_head_drop.scenes import registry

SUMMARY_COLUMNS = ["case", "engine", "metric", "value", "reference", "reference_kind", "diff_pct"]
# every file a run writes (relative to --out; fnmatch patterns): an earlier run's copies are
# removed when a run starts, so none of them can pass for this run's (tests/test_stale_outputs.py
# checks that a run writes nothing outside this list)
RUN_OUTPUTS = ("manifest.json", "report.md", "report.html", "summary.csv", "reproduction.csv", "model_building.csv",
               "range_estimate.csv", "population.csv", "aprica_restitution.csv", "engine_rows.csv",
               "engine_parameters.json", "engine_failures.csv", "inconsistencies_measured.csv", "targets_*.csv",
               "figures/aprica_history.png", "figures/age_properties.png", "figures/table11_soft_surfaces.png",
               "figures/infant_corridors.png", "figures/drops_2m.png", "figures/population_corridors.png",
               "figures/engines_*.png", "figures/direction_corridors.png") + tuple(
    o for s_ in sections.sections() for o in s_.outputs)


def _progress(enabled: bool, msg: str) -> None:
    if enabled:
        print(msg, file=sys.stderr, flush=True)


def summary_from_reproduction(rep: pd.DataFrame) -> pd.DataFrame:
    """Hertz rows of summary.csv: both variants vs the paper's model value and the test mean.
    The impact direction is said one way, as the engine rows say it: the case is the scenario
    and a direction other than "all" is in ``reference_kind``, e.g. "test (Table 13, vertex)"."""
    rows = []
    for _, r in rep.drop_duplicates(["scenario", "direction", "quantity", "table"]).iterrows():
        where = r.table if r.direction == "all" else f"{r.table}, {r.direction}"
        for eng, col in (("hertz", "ours_gravity"), ("hertz_eq1", "ours_eq1")):
            for kind, ref in (("paper_model", r.paper_model), (r.test_kind if isinstance(r.test_kind, str) else "test", r.test_mean)):
                if pd.isna(ref):
                    continue
                rows.append((r.scenario, eng, r.quantity, r[col], ref, f"{kind} ({where})", (r[col] / ref - 1) * 100))
    df = pd.DataFrame(rows, columns=SUMMARY_COLUMNS)
    return df.drop_duplicates(["case", "engine", "metric", "reference_kind"]).reset_index(drop=True)


def default_workers() -> int:
    """Worker processes for the engine steps: the machine's cores, at most 2 (more engines than
    that rarely run, and the main process keeps working on the Hertz steps)."""
    return max(1, min(2, os.cpu_count() or 1))


def run(out: Path, quick: bool = False, engines=None, subjects=None, progress: bool = True,
        workers: int | None = None, restitution: float | None = None, damping_formula: str = "exact") -> dict:
    """Every step of run_all into ``out``; ``manifest.json`` (written last) lists this run's files.

    ``workers``: processes for the engine steps (default :func:`default_workers`; 1 runs
    everything in this process). The outputs are the same for any number of workers.

    ``restitution`` e < 1 (with ``damping_formula``): the engine runs are tuned to, and
    compared with, the dissipative Hunt–Crossley reference (:func:`engine_runs.run_engine`);
    the paper reproduction stays elastic (the paper's law). None or 1: the elastic run,
    every output unchanged.

    An earlier run's outputs (its manifest first, then every file of :data:`RUN_OUTPUTS` and
    every file its manifest lists) are deleted when the run starts: a run killed part-way
    never leaves a directory that looks complete, and no stale ``report.*`` or
    ``summary.csv`` can pass for this run's. Other files in ``out`` are left alone.
    """
    out = Path(out)
    remove_earlier_outputs(out)
    workers = default_workers() if workers is None else int(workers)
    if workers < 1:
        raise ValueError(f"run_all: workers = {workers}; use workers >= 1")
    diss = engine_runs.dissipation(restitution, damping_formula)
    if diss:   # a published closed form: the engines are tuned to another e than the one asked
        import warnings
        from hertz_head_drop.engines.hertz.dissipative import DampingFormulaWarning, formula_note
        note = formula_note(engine_runs.select_scenarios(quick, subjects), diss["restitution"], diss["damping_formula"])
        if note:
            warnings.warn(note, DampingFormulaWarning, stacklevel=2)
    with io.recording() as written:
        status = _run(out, quick, engines, subjects, progress, workers, diss)
        files = sorted({str(p.relative_to(out)) for p in written if p.is_relative_to(out)})
    status_file = {k: v for k, v in status.items() if k != "console_summary"}
    io.write_json(out / "manifest.json", dict(status_file, provenance=status.get("provenance"), files=files))  # last: its presence means the run finished
    status["files"] = files
    return status


def remove_earlier_outputs(out: Path) -> list[str]:
    """Delete what an earlier run wrote into ``out`` (manifest first); returns the removed
    paths, relative to ``out``. Only run_all's own file names are touched."""
    import fnmatch
    import json
    out = Path(out)
    listed: list[str] = []
    try:
        listed = [str(f) for f in json.loads((out / "manifest.json").read_text()).get("files", [])]
    except (OSError, ValueError, AttributeError):  # no manifest (first run, or a killed one) or not ours
        pass
    io.remove(out / "manifest.json")
    removed = ["manifest.json"] if listed else []
    candidates = [p for d in (out, out / "figures") if d.is_dir() for p in d.iterdir() if p.is_file()]
    for p in candidates:
        rel = p.relative_to(out).as_posix()
        if rel in listed or any(fnmatch.fnmatchcase(rel, pat) for pat in RUN_OUTPUTS):
            io.remove(p)
            removed.append(rel)
    return removed


def _timed(fn, *args):
    """Run one step's work: ("ok", result, wall_s) or ("failed", error, traceback, wall_s).
    Module-level, so that a worker process can run it."""
    t0 = time.perf_counter()
    try:
        return ("ok", fn(*args), round(time.perf_counter() - t0, 3))
    except Exception as e:  # one failing step never loses the others
        return ("failed", f"{type(e).__name__}: {e}", traceback.format_exc(limit=5), round(time.perf_counter() - t0, 3))


def _engine_job(name, quick, subjects, progress, diss=None):
    return engine_runs.run_engine(name, quick=quick, subjects=subjects, progress=lambda m: _progress(progress, m),
                                  **(diss or {}))


def _section_job(name, quick):
    return sections.by_name(name).compute(quick)


def _sections_run(engine_list) -> list:
    """The report sections this run computes (each needs its engine in the run)."""
    return [s for s in sections.sections() if s.available(engine_list)]


def _targets_job(backend_name):
    return engine_registry.backend(backend_name).targets()


class _Jobs:
    """Engine steps started up front on worker processes (or run at collection time when
    there is one worker); collected by name, in the order the caller asks for them."""

    def __init__(self, jobs: list, workers: int, progress: bool):
        self.jobs = {name: (fn, args) for name, fn, args in jobs}
        self.progress = progress
        self.pool = self.futures = None
        if workers > 1 and len(jobs) > 0:
            ctx = multiprocessing.get_context("fork") if "fork" in multiprocessing.get_all_start_methods() else None
            self.pool = ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=ctx)
            self.futures = {}
            for name, fn, args in jobs:
                _progress(progress, f"[run_all] {name} ... (worker process)")
                self.futures[name] = self.pool.submit(_timed, fn, *args)

    def result(self, name):
        if self.futures is None:
            _progress(self.progress, f"[run_all] {name} ...")
            return _timed(*((self.jobs[name][0],) + tuple(self.jobs[name][1])))
        try:
            return self.futures[name].result()
        except Exception as e:  # a worker that died (killed, out of memory) fails only its step
            return ("failed", f"{type(e).__name__}: {e}", traceback.format_exc(limit=5), float("nan"))

    def close(self):
        if self.pool is not None:
            self.pool.shutdown(cancel_futures=True)


def _run(out: Path, quick: bool, engines, subjects, progress: bool, workers: int = 1, diss=None) -> dict:
    diss = diss or {}
    engine_list = engines if engines is not None else engine_runs.available()
    # engines left out because their simulator is missing: said in the report, not a failure
    skipped = [{"engine": b.name, "reason": b.unavailable_reason or f"{b.simulator} is not installed"}
               for b in engine_registry.backends() if not b.available()] if engines is None else []
    runs = [n for n in engine_list if n not in ("hertz", "hertz_eq1")]
    target_backends = [] if quick else [b.name for b in (engine_registry.backend(n) for n in engine_list
                                                         if n in engine_registry.REGISTRY) if b.offers("targets")]
    secs = [] if diss else _sections_run(engine_list)   # (the sections are elastic-law studies)
    jobs = _Jobs([(f"section:{s.name}", _section_job, (s.name, quick)) for s in secs]
                 + [(f"engine:{n}", _engine_job, (n, quick, subjects, progress) + ((diss,) if diss else ())) for n in runs]
                 + [(f"targets:{b}", _targets_job, (b,)) for b in target_backends], workers, progress)
    try:
        return _run_steps(out, quick, engine_list, subjects, runs, target_backends, jobs, progress, skipped, diss, secs)
    finally:
        jobs.close()


def _run_steps(out: Path, quick: bool, engine_list, subjects, runs, target_backends, jobs: _Jobs,
               progress: bool, skipped=(), diss=None, secs=()) -> dict:
    prov = io.provenance()
    steps: list[dict] = []
    results: dict = {}

    def record(name, res):
        if res[0] == "ok":
            results[name] = res[1]
            steps.append({"step": name, "status": "ok", "wall_s": res[2]})
        else:
            steps.append({"step": name, "status": "failed", "error": res[1], "traceback": res[2], "wall_s": res[3]})
            _progress(progress, f"[run_all] {name} FAILED: {res[1]}")
        return results.get(name)

    def step(name, fn):
        _progress(progress, f"[run_all] {name} ...")
        return record(name, _timed(fn))

    rep = step("reproduction", reproduction_table)
    if rep is not None:
        io.write_csv(out / "reproduction.csv", rep)
        results["checks"] = table_average_check(rep)
    mb = step("model_building", lambda: pd.DataFrame(paper_model.model_building_table()))
    if mb is not None:
        io.write_csv(out / "model_building.csv", mb)
    rng = step("range_estimate", lambda: pd.DataFrame(
        [r for s in ("P03M", "neonate", "P12M", "P14M", "P15F") for r in paper_model.range_estimate(s)]))
    if rng is not None:
        io.write_csv(out / "range_estimate.csv", rng)
    # the Hertz figures need no engine: made here while the workers run the engines
    for fig_name, fn in (("fig:aprica_history", lambda: report.fig_aprica_history(out)),
                         ("fig:age_properties", lambda: report.fig_age_properties(out, mb)),
                         ("fig:table11", lambda: report.fig_table11(out, rep)),
                         ("fig:corridors", lambda: report.fig_corridors(out, rep)),
                         ("fig:2m", lambda: report.fig_2m(out))):
        if (mb is None and "age" in fig_name) or (rep is None and fig_name in ("fig:table11", "fig:corridors")):
            continue
        step(fig_name, fn)
    pop = step("population", lambda: population.study())
    if pop is not None:
        io.write_csv(out / "population.csv", pop)
        step("fig:population", lambda: population.figure(out, pop))
    step("aprica_restitution", lambda: aprica.section(out))   # needs no engine either

    eng_frames, eng_failures, eng_params, eng_traces = [], [], [], {}
    for name in runs:
        res = record(f"engine:{name}", jobs.result(f"engine:{name}"))
        if res is not None:
            eng_frames.append(res["rows"])
            eng_failures.extend(res["failures"])
            eng_params.extend(res.get("params", []))
            eng_traces[name] = res.get("traces", {})
            if res["failures"]:
                steps[-1]["status"] = "partial"
                steps[-1]["error"] = f"{len(res['failures'])} case(s) failed"
    eng_df = pd.concat(eng_frames, ignore_index=True) if eng_frames else pd.DataFrame(columns=SUMMARY_COLUMNS)
    if eng_failures:
        io.write_csv(out / "engine_failures.csv", pd.DataFrame(eng_failures))
    if eng_params:
        io.write_json(out / "engine_parameters.json", eng_params)

    # engine figures before the targets: the workers compute the targets meanwhile
    if any(eng_traces.values()):
        step("fig:engines", lambda: engine_runs.figures(out, eng_traces))
    if len(eng_df):
        step("fig:engine_rows", lambda: engine_figures.all_figures(out, eng_df, rep))
    elif rep is not None:
        step("fig:directions", lambda: engine_figures.direction_corridors(out, eng_df, rep))
    targets_md = []
    for b in target_backends:
        r = record(f"targets:{b}", jobs.result(f"targets:{b}"))
        if r is not None:  # each block a paragraph or a table
            for fname, df in r.csv.items():
                io.write_csv(out / fname, df)
            targets_md += [x for blk in r.blocks for x in ((blk if isinstance(blk, str) else report.md_table(blk)), "")]
    results["targets_md"] = "\n".join(targets_md)

    summary = pd.concat([summary_from_reproduction(rep) if rep is not None else pd.DataFrame(columns=SUMMARY_COLUMNS),
                         eng_df[SUMMARY_COLUMNS] if len(eng_df) else pd.DataFrame(columns=SUMMARY_COLUMNS)],
                        ignore_index=True)
    summary = summary.sort_values(["case", "engine", "metric", "reference_kind"], kind="mergesort").reset_index(drop=True)
    io.write_csv(out / "summary.csv", summary)
    if len(eng_df):
        io.write_csv(out / "engine_rows.csv", eng_df)

    sec_md, sec_glance = [], []
    for sec in secs:   # each report section: computed on a worker, written here (so the manifest lists it)
        res = record(f"section:{sec.name}", jobs.result(f"section:{sec.name}"))
        if res is None:
            continue
        step(f"write:{sec.name}", lambda: sec.write(out, res))
        if steps[-1]["status"] == "ok":
            sec_md += sec.markdown(res)
            sec_glance += sec.glance(res)
    inc = None
    if rep is not None and mb is not None:
        inc = step("inconsistencies", lambda: report.computed_inconsistencies(rep, mb))
        if inc is not None:
            io.write_csv(out / "inconsistencies_measured.csv", inc)
    console = engine_runs.console_summary(summary, eng_df)
    def write_report():
        md = build_markdown(rep, mb, rng, results.get("checks"), inc, eng_df, eng_failures, eng_params, steps, quick,
                            results.get("targets_md", ""), skipped, results.get("aprica_restitution") or "",
                            provenance=prov, pop=results.get("population"), dissipation=diss,
                            sections_md=sec_md, glance_md=sec_glance)
        md = _mark_missing_figures(md, out)
        io.write_text(out / "report.md", md)
        io.write_text(out / "report.html", html_report.markdown_to_html(md, out))
    step("report", write_report)
    status = {"steps": steps, "quick": quick, "engines": engine_list, "skipped_engines": skipped, "subjects": subjects,
              "failed_cases": len(eng_failures), "complete": True, "console_summary": console, "provenance": prov}
    if diss:  # only a dissipative run says so: an elastic manifest keeps its keys
        status["engine_reference"] = dict(diss, law="Hunt-Crossley F = k x^1.5 (1 + alpha xdot), gravity during contact")
    return status


def _mark_missing_figures(md: str, out: Path) -> str:
    """Replace links to figures this run did not produce by a visible note (no broken links)."""
    def fix(line: str) -> str:
        m = re.fullmatch(r"!\[[^\]]*\]\((figures/[^)]+)\)", line.strip())
        if m and not (out / m.group(1)).is_file():
            return f"*(figure `{m.group(1)}` not produced in this run: a --quick or engine-filtered run leaves it out; " \
                   "a failed step is listed under Run status)*"
        return line
    return "\n".join(fix(ln) for ln in md.split("\n"))


# (tables, section title, figures): one report section per study of the paper
STUDIES = (
    (["Table 2", "Table 3", "Table 4"], "Aprica dummy (Tables 2-4)", ["aprica_history.png"]),
    (["Table 5", "Table 6"], "Neonates, 15 and 30 cm (Tables 5-6)", ["infant_corridors.png", "engines_corridor_departures.png"]),
    (["Table 7", "Table 8"], "5-, 9-, 11-month heads (Tables 7-8)", []),
    (["Table 9"], "2 m drops (Table 9, Figures 4-6)", ["drops_2m.png", "engines_jerk_2m.png"]),
    (["Table 10"], "P05F dynamic compression (Table 10)", []),
    (["Table 11"], "Concrete and hard foam vs Li et al. 2013 FE (Table 11, Figure 9)",
     ["table11_soft_surfaces.png", "engines_soft_surfaces.png"]),
    (["Table 12", "Table 13", "Table 14", "Table 15"], "Impact direction (Tables 12-15)", ["direction_corridors.png"]),
)


def study_engine_md(eng_df, tables) -> list[str]:
    """The engine rows checked against one study's test values, with the share inside its corridors."""
    if eng_df is None or not len(eng_df):
        return []
    pat = "|".join(rf"\({t}[,)]" for t in tables)
    t = eng_df[eng_df.reference_kind.str.contains(pat)]
    if not len(t):
        return []
    L = [f"Tuned engines against these tables' test values ({len(t)} rows):", ""]
    c = t[t.in_corridor.notna()]
    if len(c):
        share = c.groupby("engine").in_corridor.agg(lambda s: f"{s.astype(bool).mean() * 100:.0f} % of {len(s)}")
        L += ["Inside the corridor (mean +- 1 SD): " + "; ".join(f"{e} {v}" for e, v in share.items()) + ".", ""]
    L += [report.md_table(t[["case", "engine", "metric", "value", "reference", "reference_kind", "diff_pct",
                             "in_corridor"]].round(3)), ""]
    return L


def _rounded(df: pd.DataFrame, digits: int = 4) -> pd.DataFrame:
    """Floats to ``digits`` significant figures, -0.0 shown as 0; booleans and text unchanged."""
    def r(v):
        if isinstance(v, float) and np.isfinite(v) and v != 0:
            return float(f"{v:.{digits}g}") + 0.0
        return v + 0.0 if isinstance(v, float) and v == 0 else v
    return df.map(r) if hasattr(df, "map") else df.applymap(r)


def _range_text(rng: pd.DataFrame) -> str:
    """The paper's quoted range estimate next to what the table below gives for it."""
    d = rng[rng.subject == "P03M"]
    at15 = d[np.isclose(d.height_m, 0.15)].peak_accel_g
    near = d.iloc[(d.peak_accel_g - 47).abs().argsort()[:1]]
    txt = ("The paper (Discussion) quotes 47 g for P03M at 15 cm from 'E_mean + SD' (test 49.8 g; single estimate "
           "38.38 g). ")
    if len(at15) and len(near):
        n = near.iloc[0]
        txt += (f"Below, P03M at 0.15 m spans {at15.min():.1f}-{at15.max():.1f} g over the band; the row nearest 47 g "
                f"is {n.peak_accel_g:.2f} g at {n.height_m:g} m ({n.band}), so the paper's 47 g matches a 30 cm "
                "value, not a 15 cm one." if not np.isclose(n.height_m, 0.15) else
                f"Below, P03M at 0.15 m spans {at15.min():.1f}-{at15.max():.1f} g over the band.")
    return txt


def strain_md() -> list[str]:
    """Max Hertz compression / head radius per scenario, against the small-strain limit."""
    from hertz_head_drop.engines.hertz import HertzEngine
    rows = []
    for s in registry.scenarios():
        d = HertzEngine().peaks(s).max_compression_m
        rows.append({"scenario": s.name, "max_compression_mm": round(d * 1e3, 2), "radius_mm": round(s.head.radius_m * 1e3, 2),
                     "compression_over_radius_pct": round(d / s.head.radius_m * 100, 1)})
    df = pd.DataFrame(rows).sort_values("compression_over_radius_pct", ascending=False)
    lim = registry.SMALL_STRAIN_LIMIT * 100
    over = df[df.compression_over_radius_pct > lim]
    top = df.iloc[0]
    neo2 = df[df.scenario.str.endswith("_200cm") & df.scenario.map(
        lambda n: registry.subject_record(registry.scenario(n).head.name)["group"] == "neonate")]
    span = (f"{neo2.compression_over_radius_pct.min():.0f}-{neo2.compression_over_radius_pct.max():.0f} %"
            if len(neo2) else "n/a")
    return ["## Hertz's small-strain range", "",
            f"Hertz's law assumes small strain; this suite warns past a compression of {lim:.0f} % of the head radius "
            "(elastomer spheres follow Hertz up to about 10 % of the diameter, Tatara 1991). "
            f"{len(over)} of {len(df)} scenarios pass it; the largest is {top.scenario} at "
            f"{top.compression_over_radius_pct:.1f} % ({top.max_compression_mm:.1f} mm on a {top.radius_mm:.1f} mm "
            f"radius): the soft neonate heads at 2 m reach {span} of their radius, far outside the range the law "
            "was derived for, so their numbers (the paper's and every engine's) are extrapolations.", "",
            report.md_table(over.head(40)), ""]


def build_markdown(rep, mb, rng, checks, inc, eng_df, eng_failures, eng_params, steps, quick, targets_md="",
                   skipped=(), aprica_md="", provenance=None, pop=None, dissipation=None, sections_md=(),
                   glance_md=()) -> str:
    md = report.md_table
    L = ["# hertz-head-drop report", ""]
    L += ["Generated by `python compare/run_all.py`" + (" --quick" if quick else "")
          + (f" --restitution {dissipation['restitution']:g} --damping-formula {dissipation['damping_formula']}"
             if dissipation else "") + ".",
          "Acceleration is contact force / head mass in g (g = 9.81 m/s^2, the paper's value).", ""]
    if provenance:
        L += ["Provenance: " + io.provenance_line(provenance) + ".", ""]
    if dissipation:
        L += [f"**Engine reference: dissipative.** The engines are tuned to, and compared with, the Hunt–Crossley law "
              f"F = k x^1.5 (1 + alpha xdot) with gravity during contact, restitution "
              f"{dissipation['restitution']:g} (damping formula `{dissipation['damping_formula']}`, "
              "engines/hertz/dissipative.py); in the engine rows, figures and tables below, `hertz` and "
              "\"departure from Hertz\" mean that reference, and `rebound_velocity_ratio` is each engine's achieved "
              "restitution against the reference's. The paper reproduction (Hertz / Eq. 1 rows) stays elastic, as in the paper.",
              ""]
    L += ["## At a glance", ""]
    L += [engine_runs.at_a_glance_md(rep, eng_df), ""]
    L += list(glance_md)
    failed = [s for s in steps if s["status"] != "ok"]
    if failed:
        L += ["**Failed steps:** " + "; ".join(f"`{s['step']}`: {s.get('error', '')}" for s in failed), ""]
    if checks is not None:
        L += ["### Reproduction targets (our Eq. 1 value vs the paper's model column)", "", md(checks), ""]
    if eng_params:
        L += ["## Engine parameters to take home", "",
              "One calibration per Hertz law (group), at the run's timestep, over the heights listed; every row of "
              "this report for that group uses it. `converged` is the optimiser's own stop; `worst_err_pct` is the "
              "largest |error| vs Hertz over those heights. A `speed_law` row runs contactStiffness K = c v0^p at each "
              "impact speed, which is what `calibration/export.py` records as `achieved_speed_law`; its URDF holds "
              "one constant K, whose larger errors it records as `achieved`. A `single_height` row holds at that "
              "height only (a MuJoCo fit at 0.30 m alone errs about -11.5 % in peak acceleration at 2 m).", "",
              engine_runs.params_md(eng_params), ""]
    if targets_md:
        L += ["## Engine calibration targets (measured)", "", targets_md, ""]
    if len(eng_df):
        L += ["## Engines vs Hertz and vs the infant data", "", engine_runs.engines_md(eng_df, eng_failures), ""]
    L += list(sections_md)
    if rep is not None:
        L += ["## Gravity during contact", "",
              "The paper's Eq. 1 leaves gravity out of the contact phase; every engine has it. Both variants are "
              "computed; `gravity_effect_pct` is (with gravity / without - 1) x 100. `better_variant` says which one is "
              "closer to the paper's own model value (`paper_model`; blank where the paper gives none).", ""]
        g = rep[rep.quantity == "peak_accel_g"].drop_duplicates("scenario")[
            ["scenario", "ours_eq1", "ours_gravity", "paper_model", "gravity_effect_pct", "better_variant"]]
        L += [md(_rounded(g)), ""]
        bv = rep[rep.better_variant != ""].better_variant.value_counts()
        L += [f"Rows where Eq. 1 (no gravity) is closer to the paper's value: {int(bv.get('eq1', 0))}; "
              f"with gravity closer: {int(bv.get('gravity', 0))}. The paper's numbers are Eq. 1 numbers.", ""]
        L += ["## The paper reproduced", "",
              "Columns: ours with Eq. 1 / with gravity, the paper's model value, the test mean +- SD, and % differences. "
              "Individual neonates' k/m is derived from their Table 5 peak-acceleration estimate (Loyd's individual "
              "masses and circumferences are not in the paper), so their Table 5 acceleration rows agree by "
              "construction; Table 6 and the pulse widths are then independent checks.", ""]
        for tables, title, figs in STUDIES:
            t = rep[rep.table.isin(tables)][["table", "scenario", "direction", "quantity", "ours_eq1", "ours_gravity",
                                            "paper_model", "test_mean", "test_sd", "eq1_vs_paper_pct", "gravity_vs_test_pct",
                                            "in_corridor_gravity"]]
            if "Table 11" in tables:  # Li et al.'s values are FE results, not drop tests
                t = t.rename(columns={"test_mean": "li2013_fe", "gravity_vs_test_pct": "gravity_vs_li2013_fe_pct",
                                      "in_corridor_gravity": "in_corridor (no SD: n/a)"})
            L += [f"### {title}", "", md(_rounded(t)), ""]
            L += study_engine_md(eng_df, tables)
            for f in figs:
                L += [f"![{title}](figures/{f})", ""]
            if "Table 2" in tables and aprica_md:   # the rebound: elastic vs dissipative vs the test
                L += [aprica_md, ""]
    if mb is not None:
        L += ["## Model building (Appendix Eq. A-1 ... A-5a)", "",
              "Each reading of the paper's procedure; residuals against the paper's stated k and E. The paper says "
              "A-5a holds 'for the same contact velocity' although the dummy fell 0.376 m and the infants 0.30 m.", ""]
        L += [md(mb[["group", "reading", "mass_kg", "radius_m", "pulse_width_s", "stiffness_N_per_m1p5", "modulus_Pa",
                     "stiffness_residual_pct", "modulus_residual_pct"]].round(5)), ""]
        L += ["![E and k vs age](figures/age_properties.png)", ""]
    if rng is not None:
        L += ["### Range estimate from pulse width mean +- SD (Discussion)", "", _range_text(rng), "",
              md(_rounded(rng)), ""]
    if rep is not None:
        L += strain_md()
    if pop is not None:
        L += population.report_md(pop)
    L += ["## The paper's internal inconsistencies", ""]
    if inc is not None:
        L += ["### Measured by this reproduction", "", md(inc), ""]
    try:
        paper_inc = pd.read_csv(registry.DATA_DIR / "inconsistencies.csv")
        L += ["### Found while transcribing (data/inconsistencies.csv)", "", md(paper_inc.fillna("")), ""]
    except Exception as e:  # pragma: no cover
        L += [f"(could not read data/inconsistencies.csv: {e})", ""]
    L += ["## Run status", "", md(pd.DataFrame([{k: v for k, v in s.items() if k != "traceback"} for s in steps])), ""]
    if skipped:
        L += ["Engines not run (not installed here): " + "; ".join(f"`{s['engine']}`: {s['reason']}" for s in skipped)
              + ".", ""]
    return "\n".join(L) + "\n"
