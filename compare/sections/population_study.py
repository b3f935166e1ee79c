"""Report section "Population study": a seeded Monte-Carlo over head modulus, radius and mass per
age group beside the infant test corridors (``compare.population``); ``population.csv`` and its
figure."""
from __future__ import annotations

from hertz_head_drop import io
from hertz_head_drop.compare import population
from hertz_head_drop.compare.sections import Section

CSV = "population.csv"


def run(ctx):
    pop = ctx.step("population", lambda: population.study())
    if pop is not None:
        io.write_csv(ctx.out / CSV, pop)
        ctx.step("fig:population", lambda: population.figure(ctx.out, pop))
    return pop


def markdown(ctx) -> list[str]:
    pop = ctx.get("population_study")
    return [] if pop is None else population.report_md(pop)


SECTION = Section("population_study", "Population study", (CSV, "figures/population_corridors.png"), report_order=110,
                  run_order=50, run=run, markdown=markdown)
