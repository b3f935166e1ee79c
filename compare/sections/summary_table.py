"""``summary.csv``, the run's tidy table of every number (the Hertz rows of the reproduction and
every engine row), and the lines run_all prints at the end. No report text of its own."""
from __future__ import annotations

import pandas as pd

from hertz_head_drop import io
from hertz_head_drop.compare.sections import Section

SUMMARY_COLUMNS = ["case", "engine", "metric", "value", "reference", "reference_kind", "diff_pct"]
CSV = "summary.csv"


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


def run(ctx) -> pd.DataFrame:
    rep, rows = ctx.get("paper_reproduction", "table"), ctx.get("engines_vs_hertz", "rows")
    empty = pd.DataFrame(columns=SUMMARY_COLUMNS)
    summary = pd.concat([summary_from_reproduction(rep) if rep is not None else empty,
                         rows[SUMMARY_COLUMNS] if rows is not None and len(rows) else empty], ignore_index=True)
    summary = summary.sort_values(["case", "engine", "metric", "reference_kind"], kind="mergesort").reset_index(drop=True)
    io.write_csv(ctx.out / CSV, summary)
    return summary


def console_summary(summary: pd.DataFrame, eng_df: pd.DataFrame) -> str:
    lines = ["engine      rows  worst|dev from Hertz| %  (peak, pulse, compression)"]
    if eng_df is not None and len(eng_df):
        for eng, d in eng_df.groupby("engine"):
            h = d[(d.reference_kind == "hertz") & d.metric.isin(["peak_accel_g", "pulse_width_ms", "max_compression_mm"])]
            lines.append(f"{eng:<10} {len(d):5d}  {h.diff_pct.abs().max():8.3f}")
    hz = summary[summary.engine == "hertz_eq1"]
    pm = hz[hz.reference_kind.str.startswith("paper_model")]
    lines.append(f"hertz_eq1  {len(hz):5d}  vs paper model: median |diff| {pm.diff_pct.abs().median():.3f} %")
    return "\n".join(lines)


def console(ctx) -> list[str]:
    return [console_summary(ctx.get("summary_table"), ctx.get("engines_vs_hertz", "rows"))]


SECTION = Section("summary_table", "summary.csv", (CSV,), run_order=75, run=run, console=console)
