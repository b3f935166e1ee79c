"""Report section "Untuned engines: each engine's default contact" (issue 25): what a user gets
who drops the head with the engine's own default contact, the baseline the tuned rows improve on.

Each engine of the run whose ``targets`` module offers ``default_contact_states(scene)``
(MuJoCo: its default solref/solimp on a plane; PyBullet: its default rigid contact) drops the
head of every scenario of the run (``--quick``: the quick four) at the run's timestep; the
states are analysed here: peak acceleration (contact force / mass), max compression, HIC15 over
the trace and the pulse width when the head leaves the plane (a default contact that never lets
it go has no pulse width: ``no rebound``), each as a signed departure from Hertz,
(default / Hertz - 1) x 100, beside the tuned rows of the same engine. OpenSim has no default
contact law to drop with: ``HuntCrossleyForce``'s stiffness and dissipation default to 0 (no
force), so a user must give k, and the tuned ``opensim`` rows use the paper's k as given.
``untuned_defaults.csv`` has every row.
"""
from __future__ import annotations

import importlib
import math

import numpy as np
import pandas as pd

from hertz_head_drop import io
from hertz_head_drop.compare.report import md_table
from hertz_head_drop.compare.sections import Section

NAME = "untuned_defaults"
JOB = f"section:{NAME}"
CSV = "untuned_defaults.csv"
METRICS = (("peak_accel_g", "peak"), ("pulse_width_ms", "pulse"), ("max_compression_mm", "compression"),
           ("hic15", "HIC15"))


def _states_fn(backend: str):
    """The engine's ``default_contact_states`` (in its targets module), or None."""
    try:
        mod = importlib.import_module(f"hertz_head_drop.engines.{backend}.targets")
    except ImportError:
        return None
    return getattr(mod, "default_contact_states", None)


def with_defaults(engine_list) -> list[str]:
    """The backends of the run's engines (installed) that can drop with their default contact."""
    from hertz_head_drop import engines
    names = []
    for run in engine_list:
        if run in engines.run_names():
            b = engines.backend(run)
            if b.name not in names and b.available() and _states_fn(b.name) is not None:
                names.append(b.name)
    return names


def analyse(st: dict, mass_kg: float, radius_m: float) -> dict:
    """Metrics of a default-contact drop from its states: peak of F/m (g), HIC15 of F/m over the
    trace from touchdown, max penetration (mm), and the pulse width (ms) from touchdown to the
    first sample out of contact (linear crossing of x = 0; NaN when the head never leaves)."""
    from hertz_head_drop.engines.metrics import hic
    from hertz_head_drop.scenes import G_MPS2
    t, x = np.asarray(st["t_s"]), np.asarray(st["x_m"])
    a_g = np.asarray(st["force_N"]) / mass_kg / G_MPS2
    on = t >= 0
    out_at = np.flatnonzero(on & (x <= 0) & (np.arange(len(t)) > int(np.argmax(on))))
    pulse = math.nan
    if len(out_at):
        i = int(out_at[0])
        pulse = (t[i - 1] + (t[i] - t[i - 1]) * x[i - 1] / (x[i - 1] - x[i])) * 1e3
    return {"peak_accel_g": float(a_g[on].max()), "pulse_width_ms": pulse,
            "max_compression_mm": float(x.max()) * 1e3, "hic15": hic(t[on], a_g[on]),
            "rebound": bool(len(out_at)), "through_the_plane": bool(x.max() > radius_m)}


def compute(quick: bool, subjects, engine_list) -> pd.DataFrame:
    from hertz_head_drop.compare import engine_runs
    dt = engine_runs.TIMESTEP_S
    scenes = [s.with_settings(timestep_s=dt) for s in engine_runs.select_scenarios(quick, subjects)]
    rows = []
    for backend in with_defaults(engine_list):
        states = _states_fn(backend)
        for s in scenes:
            st = states(s)
            m, mh = analyse(st, s.mass_kg, s.head.radius_m), engine_runs.reference_metrics(s)
            row = {"case": s.name, "engine": backend, "contact": " ".join(f"{k} {v}" for k, v in st.items()
                                                                         if k in ("solref", "solimp")) or "default",
                   "rebound": m["rebound"], "through_the_plane": m["through_the_plane"]}
            for q, _ in METRICS:
                row[f"{q}_default"], row[f"{q}_hertz"] = m[q], mh[q]
                row[f"{q}_default_dep_pct"] = (m[q] / mh[q] - 1) * 100
            rows.append(row)
    return pd.DataFrame(rows)


def jobs(spec) -> list:
    return [(JOB, compute, (spec.quick, spec.subjects, spec.engines))] if with_defaults(spec.engines) else []


def run(ctx):
    if not with_defaults(ctx.engines):
        return None
    res = ctx.collect(JOB)
    if res is None or ctx.step(f"write:{NAME}", lambda: io.write_csv(ctx.out / CSV, res) or True) is None:
        return None
    return res


def _fmt(v: float) -> str:
    return "" if not math.isfinite(v) else f"{round(v, 1) + 0.0:+.1f}"


def _signed(x: pd.Series) -> tuple[str, str]:
    """(median, signed worst) of the finite values, formatted; blanks when none."""
    x = x[np.isfinite(x)]
    if not len(x):
        return "", ""
    return _fmt(float(x.median())), _fmt(float(x.loc[x.abs().idxmax()]))


def summary(df: pd.DataFrame, tuned: pd.DataFrame | None) -> pd.DataFrame:
    """Per engine and metric: median and signed worst departure, default contact and tuned."""
    out = []
    for eng, d in df.groupby("engine", sort=False):
        for q, lab in METRICS:
            row = {"engine": eng, "metric": lab, "scenarios": str(len(d))}
            row["default: median [%]"], row["default: worst [%]"] = _signed(d[f"{q}_default_dep_pct"])
            if q == "pulse_width_ms":
                row["default: no rebound"] = f"{int((~d.rebound.astype(bool)).sum())} of {len(d)}"
            t = tuned[(tuned.engine == eng) & (tuned.metric == q) & tuned.case.isin(d.case)].diff_pct \
                if tuned is not None else pd.Series(dtype=float)
            row["tuned: median [%]"], row["tuned: worst [%]"] = _signed(t)
            out.append(row)
    cols = ["engine", "metric", "scenarios", "default: median [%]", "default: worst [%]", "default: no rebound",
            "tuned: median [%]", "tuned: worst [%]"]
    return pd.DataFrame(out).reindex(columns=cols).fillna("")


def _tuned_rows(ctx):
    eng = ctx.get("engines_vs_hertz", "rows")
    return eng[eng.reference_kind == "hertz"] if eng is not None and len(eng) else None


def markdown(ctx) -> list[str]:
    df = ctx.get(NAME)
    if df is None or not len(df):
        return []
    contacts = "; ".join(f"{e}: {c}" for e, c in df.drop_duplicates("engine")[["engine", "contact"]].values
                         if c != "default") or "none"
    L = ["## Untuned engines: each engine's default contact", "",
         "What a user gets with the engine's own default contact, the baseline the tuned rows improve on: the "
         "head of every scenario of this run dropped at the run's timestep with MuJoCo's default solref/solimp "
         f"({contacts}) and PyBullet's default rigid contact (no contactStiffness), against the exact Hertz law. "
         "Signed departures, (default / Hertz - 1) "
         "x 100, median and worst over the scenarios, beside the tuned rows of the same engine and scenarios. "
         "MuJoCo's default contact is critically damped (dampratio 1) and PyBullet's is inelastic (restitution 0): "
         "where the head never leaves the plane there is no pulse width (`no rebound`). PyBullet's rigid contact "
         "stops the head within a step or two, so its peak grows as 1/timestep. OpenSim has no default contact "
         "law: `HuntCrossleyForce`'s stiffness and dissipation default to 0 (no force); the tuned `opensim` rows "
         f"use the paper's k as given. Every row: `{CSV}`.", ""]
    if (df.through_the_plane.astype(bool)).any():
        L += ["Through the plane (compression > head radius): " + ", ".join(
            f"{r.engine} {r.case}" for r in df[df.through_the_plane.astype(bool)].itertuples()) + ".", ""]
    return L + [md_table(summary(df, _tuned_rows(ctx))), ""]


def glance(ctx) -> list[str]:
    df = ctx.get(NAME)
    if df is None or not len(df):
        return []
    L = ["Untuned engines (each engine's default contact), signed worst departure from Hertz:", ""]
    for eng, d in df.groupby("engine", sort=False):
        worst = [(lab, _signed(d[f"{q}_default_dep_pct"])[1]) for q, lab in METRICS]
        parts = [f"{lab} {w} %" if w else f"{lab} n/a" for lab, w in worst]
        nr = int((~d.rebound.astype(bool)).sum())
        L.append(f"- `{eng}` defaults: " + ", ".join(parts) + (f" (no rebound in {nr} of {len(d)})" if nr else ""))
    return L + [""]


SECTION = Section(NAME, "Untuned engines: each engine's default contact", (CSV,), report_order=45, run_order=94,
                  run=run, jobs=jobs, markdown=markdown, glance=glance, elastic_only=True, job_cost_s=3.0)
