"""Report section "PyBullet as pasted: the exported URDF" (issue 25).

The report's ``pybullet`` rows run the speed law K = c v0^p (one contactStiffness per impact
speed, fitted per height), which is what ``--params`` runs from an export; the URDF the export
writes holds one constant contactStiffness, and that is what a user who pastes the URDF gets.
This section simulates that constant K (``engines.pybullet.targets.pasted_urdf``: the export's
own fit over the group's heights) at every height of the run's calibration groups and shows its
signed departures from Hertz beside the ``pybullet`` rows of the same cases; ``pasted_urdf.csv``.
"""
from __future__ import annotations

import math

import pandas as pd

from hertz_head_drop import io
from hertz_head_drop.compare.report import md_table
from hertz_head_drop.compare.sections import Section

NAME = "pasted_urdf"
JOB = f"section:{NAME}"
CSV = "pasted_urdf.csv"
RUN = "pybullet"                 # the report's rows this section stands beside
METRICS = (("peak_accel_g", "peak"), ("pulse_width_ms", "pulse"), ("max_compression_mm", "compression"),
           ("hic15", "HIC15"))


def compute(quick: bool, subjects=None) -> pd.DataFrame:
    """One row per scenario of the run: the URDF's constant K and its signed departures from
    Hertz, (URDF / Hertz - 1) x 100, in %."""
    from hertz_head_drop.compare import engine_runs
    from hertz_head_drop.engines.metrics import metrics
    from hertz_head_drop.engines.pybullet.targets import pasted_urdf
    dt = engine_runs.TIMESTEP_S
    scenes = [s.with_settings(timestep_s=dt) for s in engine_runs.select_scenarios(quick, subjects)]
    rows = []
    for rec in pasted_urdf(list(engine_runs.calibration_groups(scenes).values()), dt):
        s = next(x for x in scenes if x.name == rec["case"])
        m, mh = metrics(rec["trajectory"]), engine_runs.reference_metrics(s)
        row = {"case": rec["case"], "group": rec["group"], "heights_m": " ".join(f"{h:g}" for h in rec["heights_m"]),
               "urdf_contactStiffness_N_per_m": rec["contactStiffness"], "urdf_contactDamping_N_s_per_m": rec["contactDamping"]}
        for q, _ in METRICS:
            row[f"{q}_urdf"], row[f"{q}_hertz"] = m[q], mh[q]
            row[f"{q}_urdf_dep_pct"] = (m[q] / mh[q] - 1) * 100
        rows.append(row)
    return pd.DataFrame(rows)


def jobs(spec) -> list:
    return [(JOB, compute, (spec.quick, spec.subjects))]


def run(ctx):
    res = ctx.collect(JOB)
    if res is None or ctx.step(f"write:{NAME}", lambda: io.write_csv(ctx.out / CSV, res) or True) is None:
        return None
    return res


def _beside(ctx, df: pd.DataFrame) -> pd.DataFrame:
    """The URDF's departures next to the report's ``pybullet`` (speed-law) rows of the same cases."""
    eng = ctx.get("engines_vs_hertz", "rows")
    h = eng[(eng.engine == RUN) & (eng.reference_kind == "hertz")] if eng is not None and len(eng) else None
    out = df[["case", "group", "urdf_contactStiffness_N_per_m"]].copy()
    for q, lab in METRICS:
        out[f"{lab} URDF [%]"] = df[f"{q}_urdf_dep_pct"]
        if h is not None:
            d = h[h.metric == q].set_index("case").diff_pct
            out[f"{lab} {RUN} row [%]"] = df.case.map(d)
    return out


def _signed_worst(s: pd.Series) -> float:
    s = s.dropna()
    return float(s.loc[s.abs().idxmax()]) if len(s) else math.nan


def markdown(ctx) -> list[str]:
    df = ctx.get(NAME)
    if df is None or not len(df):
        return []
    shown = _beside(ctx, df)
    for c in shown.columns[2:]:
        shown[c] = shown[c].map(lambda v: "" if not isinstance(v, float) or not math.isfinite(v) else f"{v + 0.0:+.2f}"
                                if c != "urdf_contactStiffness_N_per_m" else f"{v:.6g}")
    return ["## PyBullet as pasted: the exported URDF", "",
            f"The `{RUN}` rows of this report run the speed law K = c v0^p, one contactStiffness per impact speed "
            "(what `drop --params` runs from an export). The URDF that `export --engine pybullet` writes holds one "
            "constant contactStiffness (its least-squares fit on a(t) over the heights, contactDamping 0), and that "
            "is what a user who pastes the URDF gets. Here that constant, fitted over each calibration group's "
            "heights as the export fits it, is simulated at every height; signed departures from Hertz, "
            f"(URDF / Hertz - 1) x 100, beside the `{RUN}` row of the same case (where a group has one height the two are the same fit). The "
            "scheduled mode (`pybullet_scheduled`, K = k sqrt(x) each step) follows Hertz but needs the user's own "
            "step loop (the export's snippet). Rows: `{CSV}`.", "",
            md_table(shown), ""]


def glance(ctx) -> list[str]:
    df = ctx.get(NAME)
    if df is None or not len(df):
        return []
    parts = [f"{lab} {_signed_worst(df[f'{q}_urdf_dep_pct']):+.1f} %" for q, lab in METRICS]
    return [f"PyBullet as pasted (the exported URDF's one constant contactStiffness; the `{RUN}` rows run the "
            f"speed law instead), signed worst departure from Hertz over {len(df)} scenario(s): " + ", ".join(parts)
            + ".", ""]


SECTION = Section(NAME, "PyBullet as pasted: the exported URDF", (CSV,), report_order=42, run_order=92, run=run,
                  jobs=jobs, markdown=markdown, glance=glance, engine="pybullet", elastic_only=True, job_cost_s=8.0)
