"""Report section "Reproduction targets": the done-when check of the paper reproduction (our
Eq. 1 value against the paper's model column, Tables 2-11; ``compare.reproduce.table_average_check``),
right under *At a glance*."""
from __future__ import annotations

from hertz_head_drop.compare.report import md_table
from hertz_head_drop.compare.sections import Section


def markdown(ctx) -> list[str]:
    checks = ctx.get("paper_reproduction", "checks")
    if checks is None:
        return []
    return ["### Reproduction targets (our Eq. 1 value vs the paper's model column)", "", md_table(checks), ""]


SECTION = Section("reproduction_targets", "Reproduction targets", report_order=10, markdown=markdown)
