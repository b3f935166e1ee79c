"""Report section "Engine parameters to take home": per engine and Hertz law, the tuned contact
parameters of this run, the heights they hold for and the worst error against Hertz (the engine
runs' calibration records; ``engine_parameters.json`` has every record)."""
from __future__ import annotations

import numpy as np
import pandas as pd

from hertz_head_drop.compare.report import md_table
from hertz_head_drop.compare.sections import Section


def _cell(v) -> str:
    """A parameter-table cell: 6 significant figures, counts as integers, no '-0.0'."""
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_cell(x) for x in v) + "]"
    if isinstance(v, (bool, np.bool_)):
        return str(bool(v))
    if isinstance(v, (int, np.integer)):
        return str(int(v))
    if isinstance(v, (float, np.floating)):
        if not np.isfinite(v):
            return ""
        if float(v).is_integer() and abs(v) < 1e6:
            return str(int(v))
        return f"{float(v) + 0.0:.6g}"
    return "" if v is None else str(v)


def _nested(v) -> bool:
    """A record (a dict, or a list holding dicts): too long for a table cell."""
    return isinstance(v, dict) or (isinstance(v, (list, tuple)) and any(isinstance(x, dict) for x in v))


def params_md(params: list[dict]) -> str:
    """One table per engine, only the columns that engine fills. Records (per-height errors,
    settings tried) are left to ``engine_parameters.json``, and so are the calibrations' wall
    times (this machine's timing, not a result)."""
    df = pd.DataFrame(params)
    out = []
    for eng, d in df.groupby("engine", sort=False):
        d = d.dropna(axis=1, how="all").drop(columns=["engine", "surface", "subject"], errors="ignore")
        left = [c for c in d.columns if c.endswith("wall_s") or d[c].map(_nested).any()]
        d = d.drop(columns=left)
        cols = ["group"] + [c for c in d.columns if c != "group"]
        out += [f"### {eng}", "", md_table(d[cols].map(_cell)), ""]
        if left:
            out += [f"In `engine_parameters.json` only: {', '.join(f'`{c}`' for c in left)}"
                    + (" (`*wall_s`: this machine's timing of the calibration, not a result)"
                       if any(c.endswith("wall_s") for c in left) else "") + ".", ""]
    return "\n".join(out)


def markdown(ctx) -> list[str]:
    params = ctx.get("engines_vs_hertz", "params")
    if not params:
        return []
    return ["## Engine parameters to take home", "",
            "One calibration per Hertz law (group), at the run's timestep, over the heights listed; every row of "
            "this report for that group uses it. `converged` is the optimiser's own stop; `worst_err_pct` is the "
            "largest |error| vs Hertz over those heights. A `speed_law` row runs contactStiffness K = c v0^p at each "
            "impact speed, which is what `calibration/export.py` records as `achieved_speed_law`; its URDF holds "
            "one constant K, whose larger errors it records as `achieved`. A `single_height` row holds at that "
            "height only (a MuJoCo fit at 0.30 m alone errs about -11.5 % in peak acceleration at 2 m).", "",
            params_md(params), ""]


SECTION = Section("engine_parameters", "Engine parameters to take home", report_order=20, markdown=markdown)
