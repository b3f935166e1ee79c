"""Report section "Gravity during contact": the paper's Eq. 1 (no gravity in the contact phase)
against the exact law with gravity, per scenario's peak acceleration, from the reproduction table."""
from __future__ import annotations

from hertz_head_drop.compare.report import md_table, rounded
from hertz_head_drop.compare.sections import Section

COLUMNS = ["scenario", "ours_eq1", "ours_gravity", "paper_model", "gravity_effect_pct", "better_variant"]


def peak_rows(rep):
    """The table's rows: one per scenario, its peak acceleration (the first row of each scenario)."""
    return rep[rep.quantity == "peak_accel_g"].drop_duplicates("scenario")[COLUMNS]


def markdown(ctx) -> list[str]:
    rep = ctx.get("paper_reproduction", "table")
    if rep is None:
        return []
    L = ["## Gravity during contact", "",
         "The paper's Eq. 1 leaves gravity out of the contact phase; every engine has it. Both variants are "
         "computed; `gravity_effect_pct` is (with gravity / without - 1) x 100. `better_variant` says which one is "
         "closer to the paper's own model value (`paper_model`; blank where the paper gives none).", ""]
    rows = peak_rows(rep)
    L += [md_table(rounded(rows)), ""]
    t_eq1, t_grav = closer_counts(rows)
    a_eq1, a_grav = closer_counts(rep)
    L += [f"In the table above ({len(rows)} scenarios, peak acceleration): Eq. 1 (no gravity) is closer to the "
          f"paper's value in {t_eq1}, with gravity in {t_grav}. Over every quantity of every table "
          f"(`reproduction.csv`, {a_eq1 + a_grav} rows with a paper value): {a_eq1} and {a_grav}. "
          "The paper's numbers are Eq. 1 numbers.", ""]
    return L


def closer_counts(rows) -> tuple[int, int]:
    """(rows where Eq. 1 is closer to the paper's value, rows where gravity is), blanks left out."""
    bv = rows[rows.better_variant.isin(["eq1", "gravity"])].better_variant.value_counts()
    return int(bv.get("eq1", 0)), int(bv.get("gravity", 0))


SECTION = Section("gravity_during_contact", "Gravity during contact", report_order=60, markdown=markdown)
