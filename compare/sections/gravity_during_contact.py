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
    L += [md_table(rounded(peak_rows(rep))), ""]
    bv = rep[rep.better_variant != ""].better_variant.value_counts()
    L += [f"Rows where Eq. 1 (no gravity) is closer to the paper's value: {int(bv.get('eq1', 0))}; "
          f"with gravity closer: {int(bv.get('gravity', 0))}. The paper's numbers are Eq. 1 numbers.", ""]
    return L


SECTION = Section("gravity_during_contact", "Gravity during contact", report_order=60, markdown=markdown)
