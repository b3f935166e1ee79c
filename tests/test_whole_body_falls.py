"""The report section "Whole-body falls" (issue 26): MIMo's falls, one row per fall and set-up,
and a verdict word only where the row's own numbers earn it."""
from __future__ import annotations

import math

import pandas as pd
import pytest

from tests.helpers import require

require("mujoco")

from hertz_head_drop.compare import own_fall  # noqa: E402
from hertz_head_drop.compare.sections import sections, whole_body_falls as wbf  # noqa: E402


@pytest.fixture(scope="module")
def quick():
    return wbf.compute(quick=True)


def test_the_section_is_found_and_needs_mujoco_in_the_run():
    s = {x.name: x for x in sections()}["whole_body_falls"]
    assert s.available(["hertz", "mujoco"]) and not s.available(["hertz"])
    assert set(s.outputs) == {"whole_body_falls.csv", "figures/whole_body_falls.png"}


def test_quick_is_one_fall_with_every_setup(quick, tmp_path):
    df = quick["rows"]
    assert list(df.fall.unique()) == [wbf.FALLS[0][0]]
    assert list(df.setup) == list(wbf.SETUPS)
    wbf.write(tmp_path, quick)
    csv = pd.read_csv(tmp_path / "whole_body_falls.csv")
    for c in ("fall", "setup", "peak_accel_g_dep_pct", "pulse_width_ms_dep_pct", "max_compression_mm_dep_pct",
              "hic15_dep_pct", "m_eff_touchdown_kg", "force_law_ratio_at_peak", "force_law_ratio_min"):
        assert c in csv.columns
    assert (tmp_path / "figures" / "whole_body_falls.png").stat().st_size > 10_000


def test_verdict_words_are_earned_by_the_rows_numbers(quick):
    df = quick["rows"].set_index("setup")
    for setup, r in df.iterrows():
        if setup == "reference":
            assert r.meets_targets == ""
            continue
        worst_range = max(abs(r.force_law_ratio_min - 1), abs(r.force_law_ratio_max - 1)) * 100
        earned = (abs(r.force_law_ratio_at_peak_dep_pct) <= 2 and worst_range <= 5
                  and all(abs(r[f"{q}_dep_pct"]) <= own_fall.TARGETS_PCT[q] for q in
                          ("peak_accel_g", "pulse_width_ms", "max_compression_mm", "hic15")))
        assert bool(r.meets_targets) == earned, setup
    # head-first, the isolated export pasted as is: several times k x^1.5 (issue 23 measured 5.76)
    assert df.loc["isolated_export", "force_law_ratio_at_peak"] == pytest.approx(5.76, rel=0.03)
    assert df.loc["head_contact", "peak_accel_g_dep_pct"] == 0.0     # the reference's own law
    assert df.loc["reference", "m_eff_touchdown_kg"] == pytest.approx(10.27, rel=0.01)


def test_markdown_says_the_age_mismatch_and_glance_has_one_line_per_setup(quick):
    md = "\n".join(wbf.markdown(quick))
    assert "MIMo is 18 months; the paper's oldest law is 11 months" in md and "`quick=True`" in md
    lines = [x for x in wbf.glance(quick) if x.startswith("- `")]
    assert [x.split("`")[1] for x in lines] == list(wbf.SETUPS[:-1])
    assert all(not math.isnan(float(x.split("peak ")[1].split(" %")[0])) for x in lines)


def test_the_rows_departures_notes_and_the_fall_specific_patch(quick):
    """(Survivors of an unseen sample, 2026-12-18.) Each row's departures are its metrics against the
    reference row's, recomputed here (0 on the reference itself); rows name the fall's pose; the
    patch built for this fall, at its touchdown effective mass, follows k x^1.5 at the peak (within
    5 %) where the isolated export pasted as is is several times off; each setup's own notes reach
    the section's notes."""
    df = quick["rows"]
    assert set(quick) == {"rows", "traces", "notes", "quick"} and quick["quick"] is True
    label, scenario, pose = wbf.FALLS[0]
    assert list(df["pose"].unique()) == [pose] and list(df["scenario"].unique()) == [scenario]
    ref = df.set_index("setup").loc["reference"]
    for q in ("peak_accel_g", "pulse_width_ms", "max_compression_mm", "hic15"):
        assert ref[f"{q}_dep_pct"] == 0.0
        for _, r in df[df.setup != "reference"].iterrows():
            assert r[f"{q}_dep_pct"] == pytest.approx((r[q] / ref[q] - 1) * 100, rel=1e-9, abs=1e-9), (r.setup, q)
    rows = df.set_index("setup")
    assert abs(rows.loc["patch_for_this_fall", "force_law_ratio_at_peak"] - 1) < 0.05
    assert rows.loc["isolated_export", "force_law_ratio_at_peak"] > 3
    assert any(n.startswith(f"{label}, isolated_export: this patch was built for an effective mass of")
               for n in quick["notes"])
