"""Report section "Engines vs Hertz and vs the infant data": every tuned engine run
(``compare.engine_runs.run_engine``, one worker job per run) against the exact Hertz law and the
infant test means; ``engine_rows.csv``, ``engine_failures.csv``, ``engine_parameters.json``, the
engine figures, and the engines' lines under *At a glance*.
"""
from __future__ import annotations

import sys

import numpy as np
import pandas as pd

from hertz_head_drop import io
from hertz_head_drop.compare import engine_figures, engine_runs
from hertz_head_drop.compare.report import md_table
from hertz_head_drop.compare.sections import Section
from hertz_head_drop.scenes import registry

SUMMARY_COLUMNS = ["case", "engine", "metric", "value", "reference", "reference_kind", "diff_pct"]
OUTPUTS = ("engine_rows.csv", "engine_parameters.json", "engine_failures.csv", "figures/engines_*.png",
           "figures/direction_corridors.png")


def tuned_runs(engine_list) -> list[str]:
    """The run's tuned engines (every name but the Hertz references)."""
    return [n for n in engine_list if n not in ("hertz", "hertz_eq1")]


def _progress(enabled: bool, msg: str) -> None:
    if enabled:
        print(msg, file=sys.stderr, flush=True)


def engine_job(name, quick, subjects, progress, diss=None):
    """One engine run (on a worker process)."""
    return engine_runs.run_engine(name, quick=quick, subjects=subjects, progress=lambda m: _progress(progress, m),
                                  **(diss or {}))


def jobs(spec) -> list:
    diss = spec.dissipation
    return [(f"engine:{n}", engine_job, (n, spec.quick, spec.subjects, spec.progress) + ((diss,) if diss else ()))
            for n in tuned_runs(spec.engines)]


def run(ctx) -> dict:
    frames, failures, params, traces = [], [], [], {}
    for name in tuned_runs(ctx.engines):
        res = ctx.collect(f"engine:{name}")
        if res is not None:
            frames.append(res["rows"])
            failures.extend(res["failures"])
            params.extend(res.get("params", []))
            traces[name] = res.get("traces", {})
            if res["failures"]:
                ctx.steps[-1]["status"] = "partial"
                ctx.steps[-1]["error"] = f"{len(res['failures'])} case(s) failed"
    rows = pd.concat(frames, ignore_index=True) if frames else pd.DataFrame(columns=SUMMARY_COLUMNS)
    if failures:
        io.write_csv(ctx.out / "engine_failures.csv", pd.DataFrame(failures))
    if params:
        io.write_json(ctx.out / "engine_parameters.json", params)
    if len(rows):
        io.write_csv(ctx.out / "engine_rows.csv", rows)
    # engine figures before the targets: the workers compute the targets meanwhile
    rep = ctx.get("paper_reproduction", "table")
    if any(traces.values()):
        ctx.step("fig:engines", lambda: engine_runs.figures(ctx.out, traces))
    if len(rows):
        ctx.step("fig:engine_rows", lambda: engine_figures.all_figures(ctx.out, rows, rep))
    elif rep is not None:
        ctx.step("fig:directions", lambda: engine_figures.direction_corridors(ctx.out, rows, rep))
    return {"rows": rows, "failures": failures, "params": params}


GLANCE_METRICS = ("peak_accel_g", "pulse_width_ms")
_TEST_TABLES = ("Table 2", "Table 5", "Table 6", "Table 7", "Table 8", "Table 9")  # all-direction test means


def _age_group(subject: str) -> str:
    try:
        g = registry.subject_record(subject)["group"]
    except Exception:  # a scenario the registry does not hold
        return "other"
    return g or subject


def _signed_worst(s: pd.Series) -> float:
    """The value of largest magnitude, with its sign."""
    s = s.dropna()
    return float(s.loc[s.abs().idxmax()]) if len(s) else float("nan")


def _test_departures(rep, eng_df) -> pd.DataFrame:
    """(engine, group, metric, dep_pct, in_corridor) for every all-direction test mean of
    Tables 2 and 5-9: Hertz (gravity on) from the reproduction, each engine from its rows."""
    parts = []
    if rep is not None:
        t = rep[(rep.test_kind == "test") & (rep.direction == "all") & rep.table.isin(_TEST_TABLES)
                & rep.quantity.isin(GLANCE_METRICS)].drop_duplicates(["scenario", "quantity"])
        parts.append(pd.DataFrame({"engine": "hertz", "group": t.subject.map(_age_group), "metric": t.quantity,
                                   "dep_pct": t.gravity_vs_test_pct,
                                   "in_corridor": t.in_corridor_gravity.where(t.test_sd.notna()), "table": t.table}))
    if eng_df is not None and len(eng_df):
        pat = "|".join(rf"^test \({x}\)$" for x in _TEST_TABLES)
        e = eng_df[eng_df.reference_kind.str.contains(pat) & eng_df.metric.isin(GLANCE_METRICS)]
        subj = e.case.map(lambda c: registry.scenario(c).head.name if c in registry.scenario_names() else c)
        parts.append(pd.DataFrame({"engine": e.engine, "group": subj.map(_age_group), "metric": e.metric,
                                   "dep_pct": e.diff_pct, "in_corridor": e.in_corridor,
                                   "table": e.reference_kind.str.extract(r"\((Table \d+)\)", expand=False)}))
    return pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(
        columns=["engine", "group", "metric", "dep_pct", "in_corridor", "table"])


FRACTURED_TABLE = "Table 9"   # the 2 m drops: the paper's heads fractured (Table 9)
FRACTURED_MARK = " (2 m)"


def _pct(v: float) -> str:
    return "" if not np.isfinite(v) else f"{round(v, 1) + 0.0:+.1f}"  # + 0.0: never "-0.0"


def at_a_glance_md(rep, eng_df) -> str:
    """Per engine and age group, the signed departure from the infant test means (median,
    worst, N) for peak acceleration and pulse width and the corridor count; then each
    engine's signed departure from Hertz."""
    dep = _test_departures(rep, eng_df)
    order = {"dummy": 0, "neonate": 1, "5mo": 2, "9mo": 3, "11mo": 4}
    rows, marked = [], False
    for (eng, grp), d in dep.groupby(["engine", "group"], sort=False):
        row = {"engine": eng, "age group": grp}
        for q, label in (("peak_accel_g", "peak acceleration"), ("pulse_width_ms", "pulse width")):
            dq = d[d.metric == q].dropna(subset=["dep_pct"])
            x = dq.dep_pct
            row[f"{label}: N"] = str(len(x))
            row[f"{label}: median [%]"] = _pct(float(x.median())) if len(x) else ""
            w = _pct(_signed_worst(x))
            if len(x) and dq.loc[x.abs().idxmax(), "table"] == FRACTURED_TABLE:
                w += FRACTURED_MARK
                marked = True
            row[f"{label}: worst [%]"] = w
        c = d.in_corridor.dropna()
        row["inside mean +- 1 SD"] = f"{int(c.astype(bool).sum())} of {len(c)}" if len(c) else "no SD"
        rows.append(row)
    engines_sorted = ["hertz"] + sorted(e for e in dep.engine.unique() if e != "hertz")
    rows.sort(key=lambda r: (engines_sorted.index(r["engine"]), order.get(r["age group"], 9), r["age group"]))
    L = ["Signed departure from the infant test mean, (model / test - 1) x 100, over the test means of Tables 2 "
         "(Aprica dummy) and 5-9 (infants, all impact directions; Table 9's 2 m heads fractured). "
         "`hertz` is the exact Hertz law with gravity during contact; the engines are tuned to it. "
         "`inside mean +- 1 SD` counts the test means the paper prints with a standard deviation (the age group's "
         "peak acceleration and pulse width at 15 and 30 cm, Tables 5-8; Tables 2 and 9 print none) and, of those, "
         "how many the model lies inside (k of n); `no SD` where none has one.", ""]
    L += [md_table(pd.DataFrame(rows)) if rows else "(no test rows in this run)", ""]
    if marked:
        L += [f"`{FRACTURED_MARK.strip()}`: this worst is a 2 m drop ({FRACTURED_TABLE}), where the paper's heads "
              "fractured: an elastic contact law is not expected to hold there.", ""]
    if eng_df is not None and len(eng_df):
        h = eng_df[(eng_df.reference_kind == "hertz") & eng_df.metric.isin(["peak_accel_g", "pulse_width_ms",
                                                                              "max_compression_mm"])]
        hr = []
        for eng, d in h.groupby("engine"):
            w = d.loc[d.diff_pct.abs().idxmax()]
            hr.append({"engine": eng, "N": str(len(d)), "median [%]": _pct(float(d.diff_pct.median())),
                       "worst [%]": _pct(float(w.diff_pct)), "worst case": f"{w.case} {w.metric}",
                       "calibrations": str(d.group.nunique())})
        L += ["Signed departure from Hertz, (engine / Hertz - 1) x 100, over peak acceleration, pulse width and max "
              "compression of every scenario run (each engine calibrated once per Hertz law, at 1e-4 s; "
              "*Engine parameters to take home* lists each calibration):", "", md_table(pd.DataFrame(hr)), ""]
    L += ["![signed departure from the test means, corridors shaded](figures/engines_corridor_departures.png)"]
    return "\n".join(L)


def engines_md(eng_df: pd.DataFrame, failures: list[dict]) -> str:
    h = eng_df[eng_df.reference_kind == "hertz"]
    piv = h.pivot_table(index=["case", "engine"], columns="metric", values="diff_pct", aggfunc="first").reset_index()
    out = ["### Departure from Hertz (% unless curve_rms_pct, which is % of peak)", "", md_table(piv.round(3)), ""]
    summ = h.groupby(["engine", "metric"]).diff_pct.agg(worst=lambda s: s.abs().max(), median=lambda s: s.abs().median()).reset_index()
    out += ["### Worst and median |departure| per engine and metric", "", md_table(summ.round(3)), ""]
    out += ["Rows against the infant test data and Li et al.'s FE values are in each study's section of "
            "*The paper reproduced* below; every row is in `engine_rows.csv`.", ""]
    out += ["![departures from Hertz](figures/engines_hertz_departures.png)", "",
            "![engines](figures/engines_accel.png)", "", "![force-compression](figures/engines_force_compression.png)", ""]
    if failures:
        out += ["### Failed cases", "", md_table(pd.DataFrame(failures)), ""]
    return "\n".join(out)


def markdown(ctx) -> list[str]:
    rows = ctx.get("engines_vs_hertz", "rows")
    if rows is None or not len(rows):
        return []
    return ["## Engines vs Hertz and vs the infant data", "", engines_md(rows, ctx.get("engines_vs_hertz", "failures")),
            ""]


def glance(ctx) -> list[str]:
    return [at_a_glance_md(ctx.get("paper_reproduction", "table"), ctx.get("engines_vs_hertz", "rows")), ""]


SECTION = Section("engines_vs_hertz", "Engines vs Hertz and vs the infant data", OUTPUTS, report_order=40,
                  run_order=70, run=run, jobs=jobs, markdown=markdown, glance=glance, job_cost_s=10.0,
                  failed_cases=lambda ctx: len(ctx.get("engines_vs_hertz", "failures") or []))
