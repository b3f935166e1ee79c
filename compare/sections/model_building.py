"""Report section "Model building": each reading of the paper's Appendix procedure (Eq. A-1 ...
A-5a) for the age groups' k and E, with residuals against the paper's stated values
(``calibration.paper_model.model_building_table``); ``model_building.csv``."""
from __future__ import annotations

import pandas as pd

from hertz_head_drop import io
from hertz_head_drop.calibration import paper_model
from hertz_head_drop.compare.report import md_table
from hertz_head_drop.compare.sections import Section

CSV = "model_building.csv"
COLUMNS = ["group", "reading", "mass_kg", "radius_m", "pulse_width_s", "stiffness_N_per_m1p5", "modulus_Pa",
           "stiffness_residual_pct", "modulus_residual_pct"]


def run(ctx):
    mb = ctx.step("model_building", lambda: pd.DataFrame(paper_model.model_building_table()))
    if mb is not None:
        io.write_csv(ctx.out / CSV, mb)
    return mb


def markdown(ctx) -> list[str]:
    mb = ctx.get("model_building")
    if mb is None:
        return []
    return ["## Model building (Appendix Eq. A-1 ... A-5a)", "",
            "Each reading of the paper's procedure; residuals against the paper's stated k and E. The paper says "
            "A-5a holds 'for the same contact velocity' although the dummy fell 0.376 m and the infants 0.30 m.", "",
            md_table(mb[COLUMNS].round(5)), "", "![E and k vs age](figures/age_properties.png)", ""]


SECTION = Section("model_building", "Model building", (CSV,), report_order=80, run_order=20, run=run,
                  markdown=markdown)
