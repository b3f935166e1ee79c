"""The report is assembled from the registered sections (issue 24 rule 6), and the report's
sentences agree with the tables they summarise (issue 25)."""
from __future__ import annotations

import json
import re

import pandas as pd
import pytest

from hertz_head_drop import io
from hertz_head_drop.compare import pipeline, sections
from hertz_head_drop.compare.sections import Section

PROBE_TEXT = "Probe section text, placed by its report_order."


def _probe_run(ctx):
    r = ctx.step("probe", lambda: 42)
    io.write_text(ctx.out / "probe.csv", "x\n1\n")   # the suite's atomic writer, which the manifest records
    return r


PROBE = Section("probe", "Probe", ("probe.csv",), report_order=65, run_order=95, run=_probe_run,
                markdown=lambda ctx: ["## Probe", "", PROBE_TEXT, f"result {ctx.get('probe')}", ""],
                glance=lambda ctx: ["Probe glance line.", ""])


@pytest.fixture(scope="module")
def hertz_run(tmp_path_factory):
    """A Hertz-only run with one extra section registered, as a new module would be."""
    out = tmp_path_factory.mktemp("sections")
    real = sections.sections
    mp = pytest.MonkeyPatch()
    mp.setattr(sections, "sections", lambda: real() + [PROBE])
    try:
        status = pipeline.run(out, engines=["hertz"], progress=False, workers=1)
    finally:
        mp.undo()
    return out, status


def test_a_new_section_module_is_run_placed_and_listed(hertz_run):
    out, status = hertz_run
    md = (out / "report.md").read_text()
    heads = [ln for ln in md.splitlines() if ln.startswith("## ")]
    # report_order 65: after Gravity during contact (60), before The paper reproduced (70)
    assert heads.index("## Probe") == heads.index("## Gravity during contact") + 1
    assert heads.index("## The paper reproduced") == heads.index("## Probe") + 1
    assert "result 42" in md and "Probe glance line." in md.split("## Engine")[0]
    steps = [s["step"] for s in json.loads((out / "manifest.json").read_text())["steps"]]
    assert steps.index("probe") == steps.index("inconsistencies") - 1     # run_order 95 < 100
    assert "probe.csv" in status["files"]


def test_run_outputs_are_the_sections_outputs():
    want = {o for s in sections.sections() for o in s.outputs}
    assert set(pipeline.RUN_OUTPUTS) == want | {"manifest.json", "report.md", "report.html"}
    assert pipeline.RUN_OUTPUTS[0] == "manifest.json"
    names = [s.name for s in sections.sections()]
    assert len(names) == len(set(names))
    orders = [s.report_order for s in sections.sections() if s.report_order is not None]
    assert len(orders) == len(set(orders)), "two sections at one report position"


def _md_table_after(md: str, heading: str) -> tuple[pd.DataFrame, str]:
    """The first Markdown table under ``heading`` and the first paragraph after it."""
    lines = md[md.index(heading):].splitlines()
    start = next(i for i, ln in enumerate(lines) if ln.startswith("|"))
    end = next(i for i in range(start, len(lines)) if not lines[i].startswith("|"))
    cells = [[c.strip() for c in ln.strip().strip("|").split("|")] for ln in lines[start:end]]
    para = next(ln for ln in lines[end:] if ln.strip())
    return pd.DataFrame(cells[2:], columns=cells[0]), para


def test_gravity_sentence_counts_the_rows_of_its_table(hertz_run):
    """Issue 25: "97 vs 22" summarised every quantity of every table under a 36-row table of
    peak accelerations. The sentence must give the table's own counts, and say what the
    other numbers count; both recomputed here from reproduction.csv."""
    out, _ = hertz_run
    rep = pd.read_csv(out / "reproduction.csv", keep_default_na=False)
    table, sentence = _md_table_after((out / "report.md").read_text(), "## Gravity during contact")
    peak = rep[rep.quantity == "peak_accel_g"].drop_duplicates("scenario")
    assert list(table.scenario) == list(peak.scenario)
    n_eq1, n_grav = int((table.better_variant == "eq1").sum()), int((table.better_variant == "gravity").sum())
    assert (n_eq1, n_grav) == (int((peak.better_variant == "eq1").sum()), int((peak.better_variant == "gravity").sum()))
    assert f"In the table above ({len(table)} scenarios, peak acceleration)" in sentence
    assert f"closer to the paper's value in {n_eq1}, with gravity in {n_grav}." in sentence
    a_eq1, a_grav = int((rep.better_variant == "eq1").sum()), int((rep.better_variant == "gravity").sum())
    assert f"{a_eq1 + a_grav} rows with a paper value): {a_eq1} and {a_grav}." in sentence
    first = re.search(r"closer to the paper's value\D*(\d+)", sentence).group(1)
    assert int(first) == n_eq1 != a_eq1   # the first count after the table is the table's own
