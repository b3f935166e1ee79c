"""Report section "The paper's internal inconsistencies": those the reproduction measures
(``inconsistencies_measured.csv``: numbers, not opinions) and those found while transcribing the
paper (``data/inconsistencies.csv``, read by the one table reader ``compare.reproduce.load``)."""
from __future__ import annotations

import pandas as pd

from hertz_head_drop import io
from hertz_head_drop.compare.report import md_table
from hertz_head_drop.compare.reproduce import load
from hertz_head_drop.compare.sections import Section
from hertz_head_drop.scenes import G_MPS2, registry

CSV = "inconsistencies_measured.csv"


def computed_inconsistencies(rep: pd.DataFrame, mb: pd.DataFrame) -> pd.DataFrame:
    """Inconsistencies the reproduction measures (numbers, not opinions)."""
    rows = []
    n = registry.drop("neonate")
    k_er = n.stiffness_N_per_m1p5
    a15 = rep[(rep.scenario == "neonate_aluminium_15cm") & (rep.quantity == "peak_accel_g") & (rep.table == "Table 5")].iloc[0]
    km_tab = (a15.paper_model * G_MPS2 / (1.25 * 2 * G_MPS2 * 0.15) ** 0.6) ** 2.5
    rows.append(("neonate_k", "stated k = 0.129e6 N/m^1.5 (Results 2)",
                 f"Eq. 2 with E 0.464 MPa, R 0.0514 m, nu 0.46 on aluminium gives k = {k_er:.4g} ({(k_er / 0.129e6 - 1) * 100:+.1f} %); "
                 f"the Table 5 neonate estimate 35.13 g implies k/m = {km_tab:.4g} s^-2, i.e. k = {km_tab * 0.534:.4g} with m 0.534 kg"))
    r = mb.set_index(["group", "reading"])
    for g in ("neonate", "5mo", "9mo", "11mo"):
        a = r.loc[(g, "A5a_same_velocity_appendix")]
        b = r.loc[(g, "A5a_velocity_ratio_appendix")]
        rows.append((f"model_building_{g}", f"E as stated {a.paper_modulus_Pa / 1e6:.3g} MPa",
                     f"A-5a as written (same velocity) gives {a.modulus_Pa / 1e6:.4g} MPa ({a.modulus_residual_pct:+.1f} %); "
                     f"with the velocity factor (0.376 vs 0.30 m) {b.modulus_Pa / 1e6:.4g} MPa ({b.modulus_residual_pct:+.1f} %)"))
    for subj, grp in (("P14M", "9mo"), ("P15F", "11mo"), ("P12M", "5mo")):
        rec = registry.subject_record(subj)
        rows.append((f"mass_{subj}", f"mass {float(rec['mass_kg']):.4g} kg implied by the Table 8 estimate and stated k",
                     rec["mass_source"].split(";")[-1].strip()))
    t9 = rep[(rep.table == "Table 9") & (rep.quantity == "peak_accel_g")]
    for _, x in t9.iterrows():
        rows.append((f"table9_{x.subject}", f"Table 9 estimate {x.paper_model:g} g at 2 m",
                     f"the k/m that reproduces Tables 7/8 gives {x.ours_eq1:.4g} g ({x.eq1_vs_paper_pct:+.1f} %)"))
    t56 = rep[rep.table.isin(["Table 5", "Table 6"]) & (rep.subject != "neonate") & (rep.eq1_vs_paper_pct.abs() > 1.0)]
    for _, x in t56.iterrows():
        rows.append((f"{x.table.replace(' ', '').lower()}_{x.subject}_{x.quantity}",
                     f"{x.table} {x.subject} {x.quantity} estimate {x.paper_model:g}",
                     f"the k/m that reproduces the Table 5 peak acceleration gives {x.ours_eq1:.4g} ({x.eq1_vs_paper_pct:+.1f} %)"))
    return pd.DataFrame(rows, columns=["id", "paper_reading", "measured_by_reproduction"])


def run(ctx):
    rep, mb = ctx.get("paper_reproduction", "table"), ctx.get("model_building")
    if rep is None or mb is None:
        return None
    inc = ctx.step("inconsistencies", lambda: computed_inconsistencies(rep, mb))
    if inc is not None:
        io.write_csv(ctx.out / CSV, inc)
    return inc


def markdown(ctx) -> list[str]:
    L = ["## The paper's internal inconsistencies", ""]
    inc = ctx.get("inconsistencies")
    if inc is not None:
        L += ["### Measured by this reproduction", "", md_table(inc), ""]
    try:
        paper_inc = load("inconsistencies")
        L += ["### Found while transcribing (data/inconsistencies.csv)", "", md_table(paper_inc.fillna("")), ""]
    except Exception as e:  # pragma: no cover
        L += [f"(could not read data/inconsistencies.csv: {e})", ""]
    return L


SECTION = Section("inconsistencies", "The paper's internal inconsistencies", (CSV,), report_order=120, run_order=100,
                  run=run, markdown=markdown)
