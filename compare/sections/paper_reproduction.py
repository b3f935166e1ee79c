"""Report section "The paper reproduced": the paper's model tables (2-15) from the exact Hertz
reference (``compare.reproduce``), one subsection per study, each with the tuned engines' rows
against that study's test values and its figures.

Its result (``{"table", "checks"}``) is the reproduction table the other sections read
(``reproduction.csv``), and the done-when check of Tables 2-11 (*Reproduction targets*).
"""
from __future__ import annotations

from hertz_head_drop import io
from hertz_head_drop.compare.report import md_table, rounded
from hertz_head_drop.compare.reproduce import reproduction_table, table_average_check
from hertz_head_drop.compare.sections import Section

CSV = "reproduction.csv"
# (tables, section title, figures): one subsection per study of the paper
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
COLUMNS = ["table", "scenario", "direction", "quantity", "ours_eq1", "ours_gravity", "paper_model", "test_mean",
           "test_sd", "eq1_vs_paper_pct", "gravity_vs_test_pct", "in_corridor_gravity"]


def run(ctx):
    rep = ctx.step("reproduction", reproduction_table)
    if rep is None:
        return None
    io.write_csv(ctx.out / CSV, rep)
    return {"table": rep, "checks": table_average_check(rep)}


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
    L += [md_table(t[["case", "engine", "metric", "value", "reference", "reference_kind", "diff_pct",
                      "in_corridor"]].round(3)), ""]
    return L


def markdown(ctx) -> list[str]:
    rep = ctx.get("paper_reproduction", "table")
    if rep is None:
        return []
    eng_df, aprica_md = ctx.get("engines_vs_hertz", "rows"), ctx.get("aprica_rebound") or ""
    L = ["## The paper reproduced", "",
         "Columns: ours with Eq. 1 / with gravity, the paper's model value, the test mean +- SD, and % differences. "
         "Individual neonates' k/m is derived from their Table 5 peak-acceleration estimate (Loyd's individual "
         "masses and circumferences are not in the paper), so their Table 5 acceleration rows agree by "
         "construction; Table 6 and the pulse widths are then independent checks.", ""]
    for tables, title, figs in STUDIES:
        t = rep[rep.table.isin(tables)][COLUMNS]
        if "Table 11" in tables:  # Li et al.'s values are FE results, not drop tests
            t = t.rename(columns={"test_mean": "li2013_fe", "gravity_vs_test_pct": "gravity_vs_li2013_fe_pct",
                                  "in_corridor_gravity": "in_corridor (no SD: n/a)"})
        L += [f"### {title}", "", md_table(rounded(t)), ""]
        L += study_engine_md(eng_df, tables)
        for f in figs:
            L += [f"![{title}](figures/{f})", ""]
        if "Table 2" in tables and aprica_md:   # the rebound: elastic vs dissipative vs the test
            L += [aprica_md, ""]
    return L


SECTION = Section("paper_reproduction", "The paper reproduced", (CSV,), report_order=70, run_order=10, run=run,
                  markdown=markdown)
