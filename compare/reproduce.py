"""Reproduction of the paper's model tables (2-11, 12-15) from our exact Hertz reference.

One tidy row per (table, scenario, direction, quantity): our value with the paper's
Eq. 1 (``ours_eq1``, no gravity during contact) and with gravity (``ours_gravity``),
the paper's model value, the test mean +- SD, and the % differences.
"""
from __future__ import annotations

from functools import lru_cache

import numpy as np
import pandas as pd

from hertz_head_drop.engines.metrics import metrics
from hertz_head_drop.engines.hertz import HertzEngine
from hertz_head_drop.scenes import registry

QUANTITIES = ("peak_accel_g", "pulse_width_ms", "max_compression_mm", "peak_force_N", "time_to_peak_ms")


def load(name: str) -> pd.DataFrame:
    """The paper's table ``data/<name>.csv``, read by its one reader (``registry.table``)."""
    return registry.table(name)


def infant_tests() -> pd.DataFrame:
    """The infant drop tests' own values (``kind == "test"``: mean, SD, per table and direction) of
    ``data/infant_drop_tests.csv``, the one source of the test corridors (Tables 5-9, 12-15)."""
    d = load("infant_drop_tests")
    return d[d.kind == "test"]


@lru_cache(maxsize=None)
def hertz_metrics(scenario_name: str, contact_gravity: bool) -> dict[str, float]:
    return metrics(HertzEngine(contact_gravity=contact_gravity).simulate(registry.scenario(scenario_name)))


def scenario_for(subject: str, height_m: float, surface: str = "aluminium") -> str:
    subj = {"P13M": "P12M"}.get(subject, subject)  # Table 11's "P13M [5-month old]" is P12M
    return f"{registry.canonical_subject(subj)}_{surface}_{round(height_m * 100):d}cm"


def pct(a, b):
    """(a - b) / b in %."""
    return (np.asarray(a, float) / np.asarray(b, float) - 1.0) * 100.0


def _rows_from(df: pd.DataFrame, key_cols: list[str], value_col: str) -> pd.DataFrame:
    model = df[df.kind == "paper_model"].set_index(key_cols)[value_col].rename("paper_model")
    test_kinds = [k for k in df.kind.unique() if k not in ("paper_model", "paper_reported_diff")]
    out = model.to_frame()
    for k in test_kinds:
        t = df[df.kind == k].set_index(key_cols)
        out = out.join(t[value_col].rename("test_mean"), how="outer")
        if "sd" in t:
            out = out.join(t["sd"].rename("test_sd"), how="left")
        out["test_kind"] = k
    return out.reset_index()


def reproduction_table() -> pd.DataFrame:
    """The reproduction of Tables 2-15 (tidy)."""
    parts = []
    # Tables 2-4: Aprica dummy
    ap = load("aprica_dummy")
    ap = ap[ap.quantity != "restitution"].rename(columns={"value": "v"})
    ap["sd"] = np.nan
    t = _rows_from(ap, ["table", "case", "quantity"], "v")
    t["scenario"] = [("aprica_steel_base" if c == "base" else f"aprica_steel_{c}") for c in t.case]
    t["direction"] = "all"
    t["subject"] = "aprica"
    t["height_m"] = registry.APRICA_HEIGHT_M
    parts.append(t)
    # Tables 5-10, 12-15: infants
    inf = load("infant_drop_tests")
    inf = inf[inf.kind.isin(["test", "paper_model"])]
    t = _rows_from(inf, ["table", "subject", "height_m", "direction", "quantity"], "mean")
    t["scenario"] = [scenario_for(s, h) for s, h in zip(t.subject, t.height_m)]
    parts.append(t)
    # Table 11: soft surfaces vs Li et al. 2013 FE
    li = load("li2013_fe").copy()
    li["quantity"] = "peak_accel_g"
    li["sd"] = np.nan
    t = _rows_from(li, ["table", "subject", "surface", "height_m", "quantity"], "peak_accel_g")
    t["scenario"] = [scenario_for(s, h, surface=sf) for s, h, sf in zip(t.subject, t.height_m, t.surface)]
    t["direction"] = "all"
    parts.append(t)
    df = pd.concat(parts, ignore_index=True, sort=False)
    df["ours_eq1"] = [hertz_metrics(s, False)[q] for s, q in zip(df.scenario, df.quantity)]
    df["ours_gravity"] = [hertz_metrics(s, True)[q] for s, q in zip(df.scenario, df.quantity)]
    df["gravity_effect_pct"] = pct(df.ours_gravity, df.ours_eq1)
    df["eq1_vs_paper_pct"] = pct(df.ours_eq1, df.paper_model)
    df["gravity_vs_paper_pct"] = pct(df.ours_gravity, df.paper_model)
    df["gravity_vs_test_pct"] = pct(df.ours_gravity, df.test_mean)
    df["paper_vs_test_pct"] = pct(df.paper_model, df.test_mean)
    lo, hi = df.test_mean - df.test_sd, df.test_mean + df.test_sd
    df["in_corridor_gravity"] = np.where(df.test_sd.notna(), (df.ours_gravity >= lo) & (df.ours_gravity <= hi), pd.NA)
    df["better_variant"] = np.where(df.paper_model.isna(), "",
                                    np.where(df.eq1_vs_paper_pct.abs() <= df.gravity_vs_paper_pct.abs(), "eq1", "gravity"))
    cols = ["table", "scenario", "subject", "surface", "height_m", "direction", "quantity", "ours_eq1", "ours_gravity",
            "paper_model", "test_mean", "test_sd", "test_kind", "eq1_vs_paper_pct", "gravity_vs_paper_pct",
            "gravity_vs_test_pct", "paper_vs_test_pct", "gravity_effect_pct", "in_corridor_gravity", "better_variant"]
    df["surface"] = df.get("surface", pd.Series(index=df.index, dtype=object)).fillna(
        df.scenario.map(lambda s: registry.scenario(s).surface.name))
    order = {f"Table {i}": i for i in range(1, 16)}
    df = df.sort_values(["table", "scenario", "direction", "quantity"], key=lambda c: c.map(order) if c.name == "table" else c)
    return df[cols].reset_index(drop=True)


def table_average_check(rep: pd.DataFrame) -> pd.DataFrame:
    """Done-when check: Tables 2-4 within 1.5 %, Tables 5-8 averages and 11 within 3 %
    of the paper's model values (Eq. 1 variant, as the paper computed)."""
    rows = []
    limits = {"Table 2": 1.5, "Table 3": 1.5, "Table 4": 1.5, "Table 5": 3.0, "Table 6": 3.0, "Table 7": 3.0,
              "Table 8": 3.0, "Table 11": 3.0}
    for tb, lim in limits.items():
        sel = rep[(rep.table == tb) & rep.paper_model.notna()]
        if tb in ("Table 5", "Table 6"):
            sel = sel[sel.subject == "neonate"]
        worst = sel.loc[sel.eq1_vs_paper_pct.abs().idxmax()]
        rows.append({"table": tb, "limit_pct": lim, "worst_abs_diff_pct": abs(worst.eq1_vs_paper_pct),
                     "worst_row": f"{worst.scenario} {worst.quantity}", "within": abs(worst.eq1_vs_paper_pct) <= lim})
    return pd.DataFrame(rows)
