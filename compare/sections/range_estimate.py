"""Report section "Range estimate": the paper's Discussion estimate from the pulse width mean +- SD
(``calibration.paper_model.range_estimate``) for five subjects; ``range_estimate.csv``."""
from __future__ import annotations

import numpy as np
import pandas as pd

from hertz_head_drop import io
from hertz_head_drop.calibration import paper_model
from hertz_head_drop.compare.report import md_table, rounded
from hertz_head_drop.compare.sections import Section

CSV = "range_estimate.csv"
SUBJECTS = ("P03M", "neonate", "P12M", "P14M", "P15F")


def run(ctx):
    rng = ctx.step("range_estimate", lambda: pd.DataFrame([r for s in SUBJECTS for r in paper_model.range_estimate(s)]))
    if rng is not None:
        io.write_csv(ctx.out / CSV, rng)
    return rng


def range_text(rng: pd.DataFrame) -> str:
    """The paper's quoted range estimate next to what the table below gives for it."""
    d = rng[rng.subject == "P03M"]
    at15 = d[np.isclose(d.height_m, 0.15)].peak_accel_g
    near = d.iloc[(d.peak_accel_g - 47).abs().argsort()[:1]]
    txt = ("The paper (Discussion) quotes 47 g for P03M at 15 cm from 'E_mean + SD' (test 49.8 g; single estimate "
           "38.38 g). ")
    if len(at15) and len(near):
        n = near.iloc[0]
        txt += (f"Below, P03M at 0.15 m spans {at15.min():.1f}-{at15.max():.1f} g over the band; the row nearest 47 g "
                f"is {n.peak_accel_g:.2f} g at {n.height_m:g} m ({n.band}), so the paper's 47 g matches a 30 cm "
                "value, not a 15 cm one." if not np.isclose(n.height_m, 0.15) else
                f"Below, P03M at 0.15 m spans {at15.min():.1f}-{at15.max():.1f} g over the band.")
    return txt


def markdown(ctx) -> list[str]:
    rng = ctx.get("range_estimate")
    if rng is None:
        return []
    return ["### Range estimate from pulse width mean +- SD (Discussion)", "", range_text(rng), "",
            md_table(rounded(rng)), ""]


SECTION = Section("range_estimate", "Range estimate", (CSV,), report_order=90, run_order=30, run=run,
                  markdown=markdown)
