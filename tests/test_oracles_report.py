"""The report's aggregations (issue 27, item 2): every number and count the report computes,
against values the test derives by its own means.

* the reproduction (``compare.reproduce``): the paper's printed values read here from
  ``data/*.csv`` with the ``csv`` module, the Hertz columns from the closed forms of Eq. 1
  (d = (5 m v0^2 / 4k)^(2/5), a = k d^1.5 / m, tau = (4/5) B(2/5, 1/2) d / v0) and, with gravity,
  the energy-balance root and the tests' own ODE (``tests.helpers.hertz_pulse_ode``); k from Eq. 2
  on the printed E, R and nu where the scene has no fixed k;
* the section helpers (signed worst, age groups, departures, corridors, counts, summaries) on
  small hand-built frames whose answers are worked out by hand in the test (the most negative
  value beating a smaller positive, ties, NaN rows, a row at each corridor end and one past it);
* the engine-run helpers (``compare.engine_runs``) against the registry's scenes grouped by hand.

Each test names the plausible bug it was checked against (applied by hand, seen failing,
reverted); the list is in the helper's report (notes/h27-report.md).
"""
from __future__ import annotations

import csv
import math
from dataclasses import replace
from importlib import resources

import numpy as np
import pandas as pd
import pytest
from scipy import special

from hertz_head_drop.compare import engine_runs, reproduce
from hertz_head_drop.compare.sections import (engines_vs_hertz, gravity_during_contact, pasted_urdf,
                                               summary_table, untuned_defaults)
from hertz_head_drop.scenes import registry
from tests.helpers import hertz_pulse_ode, pybullet_sphere_steps, require

G = 9.81                  # m/s^2, the paper's g (Eq. 4): drop speed and the unit "g"
APRICA_HEIGHT_M = 0.376   # Methods 2 / Table 2: the dummy's drop height
SENSITIVITY = 0.25        # Tables 3-4: E and R +-25 %
NAN = float("nan")


# ----------------------------------------------------------------------------- the test's own reading
def _csv(name: str) -> list[dict]:
    with resources.files("hertz_head_drop.data").joinpath(f"{name}.csv").open(newline="") as f:
        return list(csv.DictReader(f))


def _num(s: str) -> float:
    return float(s) if s.strip() else NAN


def _e_star(E1, nu1, E2, nu2):
    """Eq. 2's effective modulus, 1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2 (Pa)."""
    return 1.0 / ((1 - nu1 ** 2) / E1 + (1 - nu2 ** 2) / E2)


def _law(scenario: str) -> tuple[float, float, float]:
    """(m kg, k N/m^1.5, v0 m/s) of a registry scenario, from the printed tables: k as given in
    subjects.csv on aluminium, else Eq. 2, k = (4/3) E* sqrt(R) (the paper's Table 11 and dummy)."""
    subj = {r["name"]: r for r in _csv("subjects")}
    surf = {r["name"]: r for r in _csv("surfaces")}
    parts = scenario.split("_")
    if parts[0] == "aprica":
        r, s = subj["aprica"], surf["steel"]
        E, R = float(r["modulus_Pa"]), float(r["radius_m"])
        case = "_".join(parts[2:])
        f = 1 + SENSITIVITY if case.endswith("plus25") else 1 - SENSITIVITY
        E, R = (E * f if case.startswith("E_") else E), (R * f if case.startswith("R_") else R)
        k = 4 / 3 * _e_star(E, float(r["poisson"]), float(s["modulus_Pa"]), float(s["poisson"])) * math.sqrt(R)
        return float(r["mass_kg"]), k, math.sqrt(2 * G * APRICA_HEIGHT_M)
    r, surface, h = subj[parts[0]], "_".join(parts[1:-1]), int(parts[-1][:-2]) / 100
    if surface == "aluminium":
        k = float(r["stiffness_N_per_m1.5"])
    else:
        s = surf[surface]
        k = 4 / 3 * _e_star(float(r["modulus_Pa"]), float(r["poisson"]), float(s["modulus_Pa"]),
                            float(s["poisson"])) * math.sqrt(float(r["radius_m"]))
    return float(r["mass_kg"]), k, math.sqrt(2 * G * h)


def _eq1(m, k, v0) -> dict:
    """Paper Eq. 1 in closed form (no gravity during contact)."""
    d = (5 * m * v0 ** 2 / (4 * k)) ** 0.4
    tau = 0.8 * special.beta(0.4, 0.5) * d / v0
    return {"peak_accel_g": k * d ** 1.5 / m / G, "pulse_width_ms": tau * 1e3, "max_compression_mm": d * 1e3,
            "peak_force_N": k * d ** 1.5, "time_to_peak_ms": tau / 2 * 1e3}


def _with_gravity(m, k, v0) -> dict:
    """m x'' = m g - k x^1.5: d from the energy balance, the peak time from the tests' ODE (the
    pulse is symmetric about it)."""
    o = hertz_pulse_ode(m, k, v0, G)
    d, tpk = o["d"], o["tpk"]
    return {"peak_accel_g": k * d ** 1.5 / m / G, "pulse_width_ms": 2 * tpk * 1e3, "max_compression_mm": d * 1e3,
            "peak_force_N": k * d ** 1.5, "time_to_peak_ms": tpk * 1e3}


def _printed() -> dict:
    """(table, scenario, direction, quantity) -> {paper_model, test_mean, test_sd, test_kind, subject,
    surface, height_m} from the three printed tables, by the test's own reading."""
    out: dict = {}

    def put(key, kind, value, sd, test_kind, **info):
        row = out.setdefault(key, {"paper_model": NAN, "test_mean": NAN, "test_sd": NAN, "test_kind": test_kind,
                                   **info})
        if kind == "paper_model":
            row["paper_model"] = value
        else:
            row["test_mean"], row["test_sd"] = value, sd
    for r in _csv("aprica_dummy"):
        if r["quantity"] == "restitution":
            continue
        scen = "aprica_steel_base" if r["case"] == "base" else f"aprica_steel_{r['case']}"
        put((r["table"], scen, "all", r["quantity"]), r["kind"], float(r["value"]), NAN, "test",
            subject="aprica", surface="steel", height_m=APRICA_HEIGHT_M)
    for r in _csv("infant_drop_tests"):
        if r["kind"] not in ("test", "paper_model"):
            continue
        h = float(r["height_m"])
        scen = f"{r['subject']}_aluminium_{round(h * 100)}cm"
        put((r["table"], scen, r["direction"], r["quantity"]), r["kind"], float(r["mean"]), _num(r["sd"]), "test",
            subject=r["subject"], surface="aluminium", height_m=h)
    for r in _csv("li2013_fe"):
        h = float(r["height_m"])
        subj = "P12M" if r["subject"] == "P13M" else r["subject"]   # Table 11's "P13M [5-month old]"
        scen = f"{subj}_{r['surface']}_{round(h * 100)}cm"
        put((r["table"], scen, "all", "peak_accel_g"), r["kind"], float(r["peak_accel_g"]), NAN, "li2013_fe",
            subject=r["subject"], surface=r["surface"], height_m=h)
    return out


@pytest.fixture(scope="module")
def rep():
    return reproduce.reproduction_table()


@pytest.fixture(scope="module")
def printed():
    return _printed()


@pytest.fixture(scope="module")
def hertz_values(rep):
    """scenario -> (Eq. 1 values, with-gravity values), the test's own."""
    return {s: (_eq1(*_law(s)), _with_gravity(*_law(s))) for s in rep.scenario.unique()}


def _same(a, b) -> bool:
    """Equal, NaN equal to NaN (and to NA)."""
    if pd.isna(a) or pd.isna(b):
        return bool(pd.isna(a) and pd.isna(b))
    return a == b


# ----------------------------------------------------------------------------- reproduce.pct
def test_pct_is_a_over_b_minus_one_in_percent():
    """Bugs: base swapped (b/a), no -1, *10 for *100."""
    assert reproduce.pct(110.0, 100.0) == pytest.approx(10.0, rel=1e-12)
    assert reproduce.pct(90.0, 100.0) == pytest.approx(-10.0, rel=1e-12)
    assert reproduce.pct(100.0, 110.0) == pytest.approx(-100 / 11, rel=1e-12)    # not +10: the base is b
    np.testing.assert_allclose(reproduce.pct([1, 3, 2], [2, 1, 2]), [-50.0, 200.0, 0.0], rtol=0, atol=1e-12)
    assert math.isnan(reproduce.pct(1.0, NAN)) and math.isnan(reproduce.pct(NAN, 1.0))
    # pandas Series in, array out (the table's columns)
    got = reproduce.pct(pd.Series([3.0, 5.0]), pd.Series([2.0, 4.0]))
    np.testing.assert_allclose(got, [50.0, 25.0], rtol=1e-12)
    # numbers held as objects (a column with a blank) still give floats (bug: the float conversion dropped)
    got = reproduce.pct(pd.Series([3, 5], dtype=object), pd.Series([2, 4], dtype=object))
    assert got.dtype == np.float64 and got.tolist() == [50.0, 25.0]


# ----------------------------------------------------------------------------- reproduce._rows_from
def _kinds_frame(with_sd=True):
    d = pd.DataFrame({
        "kind": ["paper_model", "test", "paper_model", "test", "paper_reported_diff"],
        "table": ["T", "T", "T", "T", "T"],
        "case": ["a", "a", "b", "c", "a"],
        "v": [1.0, 2.0, 3.0, 4.0, 99.0],
        "other": [-1.0, -2.0, -3.0, -4.0, -99.0],      # a second numeric column: value_col must pick "v"
        "sd": [NAN, 0.5, NAN, NAN, NAN]})
    return d if with_sd else d.drop(columns="sd")


def test_rows_from_joins_model_test_and_sd_by_key():
    """One row per key (outer: a model without a test and a test without a model both kept), the
    model's and the test's value from value_col, the test's SD, the printed differences left out.
    Bugs: how="inner"/"left" for the test join, the exclusion list missing paper_reported_diff
    (two test kinds), value_col read for one side only, the SD from the model rows."""
    out = reproduce._rows_from(_kinds_frame(), ["table", "case"], "v").sort_values("case").reset_index(drop=True)
    assert list(out.columns) == ["table", "case", "paper_model", "test_mean", "test_sd", "test_kind"]
    assert out.case.tolist() == ["a", "b", "c"] and out.table.tolist() == ["T", "T", "T"]
    assert [_same(a, b) for a, b in zip(out.paper_model, [1.0, 3.0, NAN])] == [True] * 3
    assert [_same(a, b) for a, b in zip(out.test_mean, [2.0, NAN, 4.0])] == [True] * 3
    assert [_same(a, b) for a, b in zip(out.test_sd, [0.5, NAN, NAN])] == [True] * 3
    assert out.test_kind.tolist() == ["test"] * 3


def test_rows_from_without_an_sd_column_has_no_test_sd():
    """Bug: the ``"sd" in t`` guard inverted (KeyError, or an SD column where the table has none)."""
    out = reproduce._rows_from(_kinds_frame(with_sd=False), ["table", "case"], "v")
    assert "test_sd" not in out.columns
    assert sorted(out.test_mean.dropna().tolist()) == [2.0, 4.0]
    # another test kind's name is carried as given
    d = _kinds_frame()
    d.loc[d.kind == "test", "kind"] = "li2013_fe"
    assert reproduce._rows_from(d, ["table", "case"], "v").test_kind.unique().tolist() == ["li2013_fe"]


# ----------------------------------------------------------------------------- reproduction_table, real data
REP_COLUMNS = ["table", "scenario", "subject", "surface", "height_m", "direction", "quantity", "ours_eq1",
               "ours_gravity", "paper_model", "test_mean", "test_sd", "test_kind", "eq1_vs_paper_pct",
               "gravity_vs_paper_pct", "gravity_vs_test_pct", "paper_vs_test_pct", "gravity_effect_pct",
               "in_corridor_gravity", "better_variant"]


def _key(r):
    return (r.table, r.scenario, r.direction, r.quantity)


def test_reproduction_rows_are_the_printed_values(rep, printed):
    """Every printed model value and test mean, one row per (table, scenario, direction, quantity),
    in table order (Table 2 ... Table 15, numerically), then scenario, direction, quantity.
    Bugs: the restitution row kept, a table or a test kind left out, Table 11's P13M not mapped
    to P12M, the tables sorted as strings (Table 11 before Table 2), an SD from the wrong column."""
    assert list(rep.columns) == REP_COLUMNS
    keys = [_key(r) for r in rep.itertuples()]
    assert len(keys) == len(set(keys)) == len(printed)
    want_order = sorted(printed, key=lambda k: (int(k[0].split()[1]), k[1], k[2], k[3]))
    assert keys == want_order
    for r in rep.itertuples():
        p = printed[_key(r)]
        for col in ("paper_model", "test_mean", "test_sd", "test_kind", "subject", "surface"):
            assert _same(getattr(r, col), p[col]), (_key(r), col, getattr(r, col), p[col])
        assert r.height_m == pytest.approx(p["height_m"], abs=1e-12), _key(r)


def test_reproduction_hertz_columns_are_the_closed_forms(rep, hertz_values):
    """ours_eq1: Eq. 1 in closed form; ours_gravity: the root and ODE with gravity (measured
    agreement 6e-12). Bugs: the two variants swapped, gravity on for Eq. 1, a wrong quantity."""
    for r in rep.itertuples():
        e1, gr = hertz_values[r.scenario]
        assert r.ours_eq1 == pytest.approx(e1[r.quantity], rel=1e-9), _key(r)
        assert r.ours_gravity == pytest.approx(gr[r.quantity], rel=1e-9), _key(r)


def test_reproduction_differences_corridor_and_better_variant(rep, printed, hertz_values):
    """The % columns from the test's own Hertz values and the printed ones, (x / ref - 1) x 100 written
    as 100 (x - ref) / ref; the corridor and the closer variant by hand. The data hold rows inside and
    outside the corridor and both closer variants, so either direction of each rule is checked.
    Bugs: a difference's base swapped (a/b for b/a), the corridor with < for <=, or on Eq. 1,
    better_variant's comparison inverted or on the test mean."""
    n = {"in": 0, "out": 0, "eq1": 0, "gravity": 0}
    for r in rep.itertuples():
        p = printed[_key(r)]
        e1, gr = hertz_values[r.scenario][0][r.quantity], hertz_values[r.scenario][1][r.quantity]
        pm, tm, sd = p["paper_model"], p["test_mean"], p["test_sd"]
        for col, want in (("gravity_effect_pct", 100 * (gr - e1) / e1), ("eq1_vs_paper_pct", 100 * (e1 - pm) / pm),
                          ("gravity_vs_paper_pct", 100 * (gr - pm) / pm), ("gravity_vs_test_pct", 100 * (gr - tm) / tm),
                          ("paper_vs_test_pct", 100 * (pm - tm) / tm)):
            got = getattr(r, col)
            assert (math.isnan(got) and math.isnan(want)) or got == pytest.approx(want, rel=1e-7, abs=1e-9), \
                (_key(r), col, got, want)
        if math.isnan(sd):
            assert pd.isna(r.in_corridor_gravity), _key(r)
        else:
            inside = abs(gr - tm) <= sd
            assert r.in_corridor_gravity is not pd.NA and bool(r.in_corridor_gravity) == inside, _key(r)
            n["in" if inside else "out"] += 1
        if math.isnan(pm):
            assert r.better_variant == "", _key(r)
        else:
            want = "eq1" if abs(e1 - pm) <= abs(gr - pm) else "gravity"
            assert r.better_variant == want, _key(r)
            n[want] += 1
    assert min(n.values()) > 0, n


def test_table_average_check_on_the_real_tables(rep, printed, hertz_values):
    """The done-when check from the printed model values and the test's Eq. 1 values: Tables 2-4
    within 1.5 %, Tables 5-8 (5 and 6: the neonate average only) and 11 within 3 %, worst |diff|."""
    limits = {"Table 2": 1.5, "Table 3": 1.5, "Table 4": 1.5, "Table 5": 3.0, "Table 6": 3.0, "Table 7": 3.0,
              "Table 8": 3.0, "Table 11": 3.0}
    got = reproduce.table_average_check(rep)
    assert got.table.tolist() == list(limits)
    for r in got.itertuples():
        cands = []
        for (tb, scen, _dirn, q), p in printed.items():
            if tb != r.table or math.isnan(p["paper_model"]):
                continue
            if tb in ("Table 5", "Table 6") and p["subject"] != "neonate":
                continue
            e1 = hertz_values[scen][0][q]
            cands.append((abs(100 * (e1 - p["paper_model"]) / p["paper_model"]), f"{scen} {q}"))
        worst, where = max(cands)
        assert r.limit_pct == limits[r.table]
        assert r.worst_abs_diff_pct == pytest.approx(worst, rel=1e-9), r.table
        assert r.worst_row == where and bool(r.within) == (worst <= limits[r.table]), r.table


# ----------------------------------------------------------------------------- reproduction_table, hand-built
def _fake_tables():
    aprica = pd.DataFrame([
        ("Table 2", "base", "peak_accel_g", "test", 100.0),
        ("Table 2", "base", "peak_accel_g", "paper_model", 128.0),
        ("Results 1.a", "base", "restitution", "test", 0.75),
        ("Table 3", "E_plus25", "pulse_width_ms", "paper_model", 8.0),
    ], columns=["table", "case", "quantity", "kind", "value"])
    inf = pd.DataFrame([
        ("Table 5", "neonate", 0.15, "all", "peak_accel_g", "test", 40.0, 10.0),
        ("Table 5", "neonate", 0.15, "all", "peak_accel_g", "paper_model", 36.0, NAN),
        ("Table 5", "neonate", 0.15, "all", "diff_pct_accel", "paper_reported_diff", 10.0, NAN),
        ("Table 5", "neonate", 0.15, "all", "pulse_width_ms", "test", 18.0, 2.0),
        ("Table 5", "neonate", 0.15, "all", "pulse_width_ms", "paper_model", 18.5, NAN),
        ("Table 10", "P05F", 0.30, "all", "peak_accel_g", "test", 50.0, NAN),
        ("Table 12", "neonate", 0.30, "vertex", "peak_accel_g", "test", 70.0, 5.0),
        ("Table 12", "neonate", 0.30, "vertex", "peak_accel_g", "paper_model", 53.0, NAN),
        ("Table 7", "P14M", 0.15, "all", "peak_accel_g", "test", 35.0, 2.0),
        ("Table 7", "P14M", 0.15, "all", "peak_accel_g", "paper_model", 36.0, NAN),
        ("Table 7", "P14M", 0.15, "all", "pulse_width_ms", "test", 15.0, 1.0),
        ("Table 7", "P14M", 0.15, "all", "pulse_width_ms", "paper_model", 15.3, NAN),
    ], columns=["table", "subject", "height_m", "direction", "quantity", "kind", "mean", "sd"])
    li = pd.DataFrame([
        ("Table 11", "P13M", "concrete", 0.20, "li2013_fe", 50.0),
        ("Table 11", "P13M", "concrete", 0.20, "paper_model", 56.0),
    ], columns=["table", "subject", "surface", "height_m", "kind", "peak_accel_g"])
    return {"aprica_dummy": aprica, "infant_drop_tests": inf, "li2013_fe": li}


# scenario -> quantity -> (Eq. 1, with gravity); chosen so that each rule meets both of its sides
FAKE_HERTZ = {
    "aprica_steel_base": {"peak_accel_g": (96.0, 160.0)},            # -25 % and +25 % of 128: a tie goes to eq1
    "aprica_steel_E_plus25": {"pulse_width_ms": (8.4, 8.2)},         # gravity closer to 8.0
    "neonate_aluminium_15cm": {"peak_accel_g": (35.0, 50.0),         # 50 = 40 + 10: on the upper end, inside
                               "pulse_width_ms": (17.0, 16.0)},      # 16 = 18 - 2: on the lower end, inside
    "P05F_aluminium_30cm": {"peak_accel_g": (45.0, 46.0)},           # no model value, no SD
    "neonate_aluminium_30cm": {"peak_accel_g": (40.0, 64.0)},        # 64 < 70 - 5: below, outside
    "P14M_aluminium_15cm": {"peak_accel_g": (36.5, 37.5),            # 37.5 > 35 + 2: above, outside
                            "pulse_width_ms": (15.1, 15.2)},         # inside
    "P12M_concrete_20cm": {"peak_accel_g": (55.0, 58.0)},
}


@pytest.fixture
def fake_rep(monkeypatch):
    tables = _fake_tables()
    monkeypatch.setattr(reproduce, "load", lambda name: tables[name].copy())
    monkeypatch.setattr(reproduce, "hertz_metrics",
                        lambda s, grav: {q: v[1 if grav else 0] for q, v in FAKE_HERTZ[s].items()})
    return reproduce.reproduction_table()


def test_reproduction_on_hand_built_tables(fake_rep):
    """Rows, order and every derived column worked out by hand. Bugs: the corridor with < for <=
    (the two rows on its ends), & for | or the bounds swapped (the rows below and above), the tie
    given to gravity, better_variant set where the paper has no value, Table 10 sorted before 2."""
    d = fake_rep.set_index(["scenario", "quantity"])
    assert [(r.table, r.scenario, r.quantity) for r in fake_rep.itertuples()] == [
        ("Table 2", "aprica_steel_base", "peak_accel_g"),
        ("Table 3", "aprica_steel_E_plus25", "pulse_width_ms"),
        ("Table 5", "neonate_aluminium_15cm", "peak_accel_g"),
        ("Table 5", "neonate_aluminium_15cm", "pulse_width_ms"),
        ("Table 7", "P14M_aluminium_15cm", "peak_accel_g"),
        ("Table 7", "P14M_aluminium_15cm", "pulse_width_ms"),
        ("Table 10", "P05F_aluminium_30cm", "peak_accel_g"),
        ("Table 11", "P12M_concrete_20cm", "peak_accel_g"),
        ("Table 12", "neonate_aluminium_30cm", "peak_accel_g")]
    corridor = {k: (None if pd.isna(v) else bool(v)) for k, v in d.in_corridor_gravity.items()}
    assert all(v is pd.NA for v in d.in_corridor_gravity[d.test_sd.isna()])     # NA, as engine_runs.in_corridor
    assert corridor == {("aprica_steel_base", "peak_accel_g"): None,
                        ("aprica_steel_E_plus25", "pulse_width_ms"): None,
                        ("neonate_aluminium_15cm", "peak_accel_g"): True,
                        ("neonate_aluminium_15cm", "pulse_width_ms"): True,
                        ("P14M_aluminium_15cm", "peak_accel_g"): False,
                        ("P14M_aluminium_15cm", "pulse_width_ms"): True,
                        ("P05F_aluminium_30cm", "peak_accel_g"): None,
                        ("P12M_concrete_20cm", "peak_accel_g"): None,
                        ("neonate_aluminium_30cm", "peak_accel_g"): False}
    assert d.better_variant.to_dict() == {
        ("aprica_steel_base", "peak_accel_g"): "eq1", ("aprica_steel_E_plus25", "pulse_width_ms"): "gravity",
        ("neonate_aluminium_15cm", "peak_accel_g"): "eq1", ("neonate_aluminium_15cm", "pulse_width_ms"): "eq1",
        ("P14M_aluminium_15cm", "peak_accel_g"): "eq1", ("P14M_aluminium_15cm", "pulse_width_ms"): "gravity",
        ("P05F_aluminium_30cm", "peak_accel_g"): "", ("P12M_concrete_20cm", "peak_accel_g"): "eq1",
        ("neonate_aluminium_30cm", "peak_accel_g"): "gravity"}
    r = d.loc[("aprica_steel_base", "peak_accel_g")]
    assert (r.table, r.subject, r.surface, r.direction, r.test_kind) == ("Table 2", "aprica", "steel", "all", "test")
    assert r.height_m == APRICA_HEIGHT_M and math.isnan(r.test_sd)
    assert (r.eq1_vs_paper_pct, r.gravity_vs_paper_pct) == (-25.0, 25.0)           # exact in binary: a true tie
    assert (r.gravity_vs_test_pct, r.paper_vs_test_pct) == (pytest.approx(60.0), pytest.approx(28.0))
    assert (r.ours_eq1, r.ours_gravity, r.paper_model, r.test_mean) == (96.0, 160.0, 128.0, 100.0)
    assert r.gravity_effect_pct == pytest.approx(100 * 64 / 96)
    r = d.loc[("P12M_concrete_20cm", "peak_accel_g")]
    assert (r.subject, r.surface, r.height_m, r.direction, r.test_kind) == ("P13M", "concrete", 0.2, "all", "li2013_fe")
    assert (r.paper_model, r.test_mean) == (56.0, 50.0) and math.isnan(r.test_sd)
    r = d.loc[("neonate_aluminium_30cm", "peak_accel_g")]
    assert (r.subject, r.surface, r.direction, r.test_sd) == ("neonate", "aluminium", "vertex", 5.0)
    assert r.gravity_vs_test_pct == pytest.approx(100 * (64 - 70) / 70)
    r = d.loc[("P05F_aluminium_30cm", "peak_accel_g")]
    assert math.isnan(r.paper_model) and math.isnan(r.eq1_vs_paper_pct) and r.test_mean == 50.0
    assert math.isnan(d.loc[("aprica_steel_E_plus25", "pulse_width_ms")].test_mean)


# ----------------------------------------------------------------------------- table_average_check, hand-built
def _avg_rows(values: dict) -> pd.DataFrame:
    rows = []
    for tb, vals in values.items():
        for i, (v, subject, pm) in enumerate(vals):
            rows.append({"table": tb, "scenario": f"{tb.replace(' ', '')}_s{i}", "quantity": "peak_accel_g",
                         "subject": subject, "paper_model": pm, "eq1_vs_paper_pct": v})
    return pd.DataFrame(rows)


def test_table_average_check_picks_the_worst_magnitude_against_each_limit():
    """Bugs: the worst by signed max (the -1.4 lost to +1.0), abs dropped in the verdict (-3.5 passing),
    < for <= (1.5 and -3.0 on their limits), the neonate filter dropped or applied to Table 7, rows
    without a paper value kept, a limit moved."""
    rep = _avg_rows({
        "Table 2": [(1.0, "aprica", 1.0), (-1.4, "aprica", 1.0), (0.5, "aprica", 1.0)],
        "Table 3": [(1.6, "aprica", 1.0), (50.0, "aprica", NAN)],              # no paper value: not counted
        "Table 4": [(1.5, "aprica", 1.0)],
        "Table 5": [(2.9, "neonate", 1.0), (10.0, "P03M", 1.0)],               # the individual is not the average
        "Table 6": [(-3.0, "neonate", 1.0), (-20.0, "P05F", 1.0)],
        "Table 7": [(0.2, "P12M", 1.0), (-3.5, "P14M", 1.0)],                  # every subject of Table 7
        "Table 8": [(3.2, "P15F", 1.0)],
        "Table 11": [(-2.0, "P13M", 1.0), (2.5, "P13M", 1.0)],
        "Table 9": [(99.0, "P12M", 1.0)],                                      # no limit: not in the check
    })
    got = reproduce.table_average_check(rep)
    assert list(got.columns) == ["table", "limit_pct", "worst_abs_diff_pct", "worst_row", "within"]
    want = [("Table 2", 1.5, 1.4, "Table2_s1", True), ("Table 3", 1.5, 1.6, "Table3_s0", False),
            ("Table 4", 1.5, 1.5, "Table4_s0", True), ("Table 5", 3.0, 2.9, "Table5_s0", True),
            ("Table 6", 3.0, 3.0, "Table6_s0", True), ("Table 7", 3.0, 3.5, "Table7_s1", False),
            ("Table 8", 3.0, 3.2, "Table8_s0", False), ("Table 11", 3.0, 2.5, "Table11_s1", True)]
    assert [(r.table, r.limit_pct, r.worst_abs_diff_pct, r.worst_row, bool(r.within)) for r in got.itertuples()] == \
        [(t, lim, w, f"{s} peak_accel_g", ok) for t, lim, w, s, ok in want]
    # the limits move with nothing but the table: a value just past each limit fails, one on it passes
    for tb, lim in (("Table 2", 1.5), ("Table 5", 3.0), ("Table 11", 3.0)):
        for v, ok in ((lim, True), (-lim, True), (lim + 0.01, False), (-(lim + 0.01), False)):
            r2 = rep.copy()
            r2.loc[r2.table == tb, "eq1_vs_paper_pct"] = v
            row = reproduce.table_average_check(r2).set_index("table").loc[tb]
            assert bool(row.within) == ok and row.worst_abs_diff_pct == abs(v), (tb, v)


# ----------------------------------------------------------------------------- signed worst (two sections)
@pytest.mark.parametrize("fn", [engines_vs_hertz._signed_worst, pasted_urdf._signed_worst],
                         ids=["engines_vs_hertz", "pasted_urdf"])
def test_signed_worst_keeps_the_sign_of_the_largest_magnitude(fn):
    """Bugs: max for max-magnitude (+4 beating -5), the sign dropped (abs), NaN not dropped, min."""
    assert fn(pd.Series([3.0, -5.0, 4.0, NAN])) == -5.0
    assert fn(pd.Series([NAN, -3.0, 5.0, 1.0])) == 5.0
    assert fn(pd.Series([-0.5, -0.25])) == -0.5
    assert fn(pd.Series([2.0, -2.0])) == 2.0 and fn(pd.Series([-2.0, 2.0])) == -2.0    # a tie: the first
    assert fn(pd.Series([7.0], index=[42])) == 7.0
    assert isinstance(fn(pd.Series([1.0, -2.0])), float)
    assert math.isnan(fn(pd.Series([NAN, NAN]))) and math.isnan(fn(pd.Series([], dtype=float)))


# ----------------------------------------------------------------------------- _age_group
def test_age_group_of_every_subject_is_its_printed_group(monkeypatch):
    """Each subjects.csv row's ``group`` (dummy, neonate, 5mo, 9mo, 11mo), the aliases through their
    subject; a name the registry does not hold is "other"; a subject with an empty group is itself.
    Bugs: the subject's name for its group, ``and`` for ``or``, the alias not resolved."""
    rows = _csv("subjects")
    assert len(rows) >= 11
    for r in rows:
        assert engines_vs_hertz._age_group(r["name"]) == r["group"], r["name"]
        assert engines_vs_hertz._age_group(r["name"].lower()) == r["group"], r["name"]
    assert {r["group"] for r in rows} == {"dummy", "neonate", "5mo", "9mo", "11mo"}
    for alias, subject in (("5mo", "P12M"), ("6mo", "P12M"), ("9mo", "P14M"), ("11mo", "P15F")):
        assert engines_vs_hertz._age_group(alias) == next(r["group"] for r in rows if r["name"] == subject)
    assert engines_vs_hertz._age_group("P13M") == "other"           # Table 11's label, not a registry subject
    assert engines_vs_hertz._age_group("my_own_head") == "other"
    monkeypatch.setattr(registry, "subject_record", lambda name: {"name": name, "group": ""})
    assert engines_vs_hertz._age_group("P14M") == "P14M"


# ----------------------------------------------------------------------------- _test_departures
DEP_COLUMNS = ["engine", "group", "metric", "dep_pct", "in_corridor", "table"]
PK, PW, MC = "peak_accel_g", "pulse_width_ms", "max_compression_mm"


def _dep_rep() -> pd.DataFrame:
    """A reproduction in small: kept rows first (one per table of Tables 2 and 5-9), then rows each
    failing exactly one condition, with departures (50+) that would show if they leaked."""
    cols = ["table", "scenario", "subject", "direction", "quantity", "test_kind", "gravity_vs_test_pct",
            "in_corridor_gravity", "test_sd"]
    return pd.DataFrame([
        ("Table 5", "neonate_aluminium_15cm", "neonate", "all", PK, "test", 4.0, True, 9.6),
        ("Table 5", "neonate_aluminium_15cm", "neonate", "all", PW, "test", -2.0, False, 5.0),
        ("Table 6", "P03M_aluminium_30cm", "P03M", "all", PK, "test", -7.0, pd.NA, NAN),
        ("Table 9", "P14M_aluminium_200cm", "P14M", "all", PK, "test", 33.0, pd.NA, NAN),
        ("Table 8", "P14M_aluminium_30cm", "P14M", "all", PK, "test", -3.0, True, 9.7),
        ("Table 2", "aprica_steel_base", "aprica", "all", PK, "test", 3.7, pd.NA, NAN),
        ("Table 7", "P12M_aluminium_15cm", "P12M", "all", PW, "test", 1.5, True, NAN),   # no SD: not counted
        ("Table 5", "P06M_aluminium_15cm", "P06M", "vertex", PK, "test", 51.0, True, 1.0),     # a direction
        ("Table 5", "P07M_aluminium_15cm", "P07M", "all", PK, "li2013_fe", 52.0, pd.NA, NAN),  # not a test
        ("Table 10", "P05F_aluminium_30cm", "P05F", "all", PK, "test", 53.0, pd.NA, NAN),    # not listed
        ("Table 3", "aprica_steel_E_plus25", "aprica", "all", PK, "test", 54.0, pd.NA, NAN),
        ("Table 12", "neonate_aluminium_30cm", "neonate", "all", PK, "test", 55.0, True, 1.0),
        ("Table 6", "neonate_aluminium_30cm", "neonate", "all", MC, "test", 56.0, True, 1.0),  # a quantity
        ("Table 6", "neonate_aluminium_15cm", "neonate", "all", PK, "test", 57.0, False, 1.0),  # a duplicate
    ], columns=cols)


def _dep_eng() -> pd.DataFrame:
    cols = ["case", "engine", "metric", "reference_kind", "diff_pct", "in_corridor", "group"]
    return pd.DataFrame([
        ("my_case", "pybullet", PK, "test (Table 7)", -5.0, pd.NA, "g1"),        # not a scenario: "other"
        ("P14M_aluminium_30cm", "mujoco", PK, "test (Table 8)", -45.0, False, "P14M/aluminium"),
        ("P14M_aluminium_200cm", "mujoco", PK, "test (Table 9)", 40.0, pd.NA, "P14M/aluminium"),
        ("neonate_aluminium_15cm", "mujoco", PK, "test (Table 5)", 6.0, True, "neonate/aluminium"),
        ("neonate_aluminium_15cm", "mujoco", PW, "test (Table 5)", -1.0, False, "neonate/aluminium"),
        ("aprica_steel_base", "mujoco", PK, "test (Table 2)", 1.0, pd.NA, "aprica_steel_base"),
        ("P12M_aluminium_15cm", "mujoco", PW, "test (Table 7)", 2.0, True, "P12M/aluminium"),
        ("P03M_aluminium_30cm", "mujoco", PK, "test (Table 6)", 3.0, pd.NA, "P03M/aluminium"),
        ("P15F", "mujoco", PW, "test (Table 8)", 0.5, True, "P15F/aluminium"),  # a subject's name as the case
        ("another_case", "mujoco", PK, "test (Table 5)", 7.5, pd.NA, "g2"),     # an unknown group, sorted last
        ("neonate_aluminium_15cm", "mujoco", PK, "test (Table 12, vertex)", 77.0, True, "neonate/aluminium"),
        ("P12M_concrete_20cm", "mujoco", PK, "li2013_fe (Table 11)", 78.0, pd.NA, "P12M/concrete"),
        ("P05F_aluminium_30cm", "mujoco", PK, "test (Table 10)", 80.0, pd.NA, "P05F/aluminium"),
        ("neonate_aluminium_15cm", "mujoco", MC, "test (Table 5)", 81.0, pd.NA, "neonate/aluminium"),
        ("neonate_aluminium_15cm", "mujoco", PK, "test (Table 50)", 82.0, pd.NA, "neonate/aluminium"),
        ("neonate_aluminium_15cm", "mujoco", PK, "hertz", -0.8, pd.NA, "neonate/aluminium"),
        ("neonate_aluminium_15cm", "mujoco", PW, "hertz", 0.3, pd.NA, "neonate/aluminium"),
        ("P14M_aluminium_30cm", "mujoco", MC, "hertz", 1.2, pd.NA, "P14M/aluminium"),
        ("P14M_aluminium_30cm", "mujoco", "hic15", "hertz", -90.0, pd.NA, "P14M/aluminium"),
        ("my_case", "pybullet", PK, "hertz", 0.04, pd.NA, "g1"),
        ("my_case", "pybullet", PW, "hertz", -0.04, pd.NA, "g1"),
    ], columns=cols)


HERTZ_DEP = [("hertz", "neonate", PK, 4.0, True, "Table 5"), ("hertz", "neonate", PW, -2.0, False, "Table 5"),
             ("hertz", "neonate", PK, -7.0, None, "Table 6"), ("hertz", "9mo", PK, 33.0, None, "Table 9"),
             ("hertz", "9mo", PK, -3.0, True, "Table 8"), ("hertz", "dummy", PK, 3.7, None, "Table 2"),
             ("hertz", "5mo", PW, 1.5, None, "Table 7")]
ENGINE_DEP = [("pybullet", "other", PK, -5.0, None, "Table 7"), ("mujoco", "9mo", PK, -45.0, False, "Table 8"),
              ("mujoco", "9mo", PK, 40.0, None, "Table 9"), ("mujoco", "neonate", PK, 6.0, True, "Table 5"),
              ("mujoco", "neonate", PW, -1.0, False, "Table 5"), ("mujoco", "dummy", PK, 1.0, None, "Table 2"),
              ("mujoco", "5mo", PW, 2.0, True, "Table 7"), ("mujoco", "neonate", PK, 3.0, None, "Table 6"),
              ("mujoco", "11mo", PW, 0.5, True, "Table 8"), ("mujoco", "other", PK, 7.5, None, "Table 5")]


def _tuples(dep: pd.DataFrame) -> list:
    return [(r.engine, r.group, r.metric, r.dep_pct, None if pd.isna(r.in_corridor) else bool(r.in_corridor),
             r.table) for r in dep.itertuples()]


def test_test_departures_keep_only_the_all_direction_test_means():
    """Hertz rows from the reproduction (test kind "test", direction "all", Tables 2 and 5-9, peak and
    pulse, first of each scenario and quantity; no SD: no corridor), then each engine's rows whose
    reference is one of those tables' test means. Bugs: a table left out of the list, ``|`` for ``&``
    in the filter, the duplicate kept, the corridor kept where there is no SD, the Table 12 direction
    rows or Li's FE values taken, the wrong column for the departure, the case not mapped to its head."""
    dep = engines_vs_hertz._test_departures(_dep_rep(), _dep_eng())
    assert list(dep.columns) == DEP_COLUMNS
    assert _tuples(dep) == HERTZ_DEP + ENGINE_DEP
    assert list(dep.index) == list(range(len(dep)))        # one tidy frame: each row its own label


def test_test_departures_with_one_side_missing():
    """No reproduction: the engine rows alone; no engine rows (None or empty): the Hertz rows
    alone; neither: an empty frame with the columns. Bug: a guard inverted."""
    assert _tuples(engines_vs_hertz._test_departures(None, _dep_eng())) == ENGINE_DEP
    assert _tuples(engines_vs_hertz._test_departures(_dep_rep(), None)) == HERTZ_DEP
    assert _tuples(engines_vs_hertz._test_departures(_dep_rep(), _dep_eng().iloc[:0])) == HERTZ_DEP
    empty = engines_vs_hertz._test_departures(None, None)
    assert list(empty.columns) == DEP_COLUMNS and len(empty) == 0


def _md_tables(md: str) -> list[pd.DataFrame]:
    out, cur = [], []
    for ln in md.splitlines() + [""]:
        if ln.startswith("|"):
            cur.append([c.strip() for c in ln.strip().strip("|").split("|")])
        elif cur:
            out.append(pd.DataFrame(cur[2:], columns=cur[0]))
            cur = []
    return out


def test_at_a_glance_numbers_by_hand():
    """Per engine (hertz first, then by name) and age group (dummy, neonate, 5mo, 9mo, 11mo, then
    others): N, median and signed worst of peak and pulse, the 2 m mark where the worst is Table 9's,
    k of n inside the corridor; then each engine's departures from Hertz. Bugs: the unsigned worst,
    the mark on a Table 8 worst, the corridor count over rows without an SD, the hic15 row in the
    Hertz table, the groups in order of appearance."""
    md = engines_vs_hertz.at_a_glance_md(_dep_rep(), _dep_eng())
    glance, hz = _md_tables(md)
    cols = ["engine", "age group", "peak acceleration: N", "peak acceleration: median [%]",
            "peak acceleration: worst [%]", "pulse width: N", "pulse width: median [%]", "pulse width: worst [%]",
            "inside mean +- 1 SD"]
    assert list(glance.columns) == cols
    assert glance.values.tolist() == [
        ["hertz", "dummy", "1", "+3.7", "+3.7", "0", "", "", "no SD"],
        ["hertz", "neonate", "2", "-1.5", "-7.0", "1", "-2.0", "-2.0", "1 of 2"],
        ["hertz", "5mo", "0", "", "", "1", "+1.5", "+1.5", "no SD"],
        ["hertz", "9mo", "2", "+15.0", "+33.0 (2 m)", "0", "", "", "1 of 1"],
        ["mujoco", "dummy", "1", "+1.0", "+1.0", "0", "", "", "no SD"],
        ["mujoco", "neonate", "2", "+4.5", "+6.0", "1", "-1.0", "-1.0", "1 of 2"],
        ["mujoco", "5mo", "0", "", "", "1", "+2.0", "+2.0", "1 of 1"],
        ["mujoco", "9mo", "2", "-2.5", "-45.0", "0", "", "", "0 of 1"],
        ["mujoco", "11mo", "0", "", "", "1", "+0.5", "+0.5", "1 of 1"],
        ["mujoco", "other", "1", "+7.5", "+7.5", "0", "", "", "no SD"],
        ["pybullet", "other", "1", "-5.0", "-5.0", "0", "", "", "no SD"]]
    assert "`(2 m)`: this worst is a 2 m drop (Table 9)" in md
    assert list(hz.columns) == ["engine", "N", "median [%]", "worst [%]", "worst case", "calibrations"]
    assert hz.values.tolist() == [["mujoco", "3", "+0.3", "+1.2", "P14M_aluminium_30cm max_compression_mm", "2"],
                                  ["pybullet", "2", "+0.0", "+0.0", "my_case peak_accel_g", "1"]]
    # no Table 9 worst: no mark and no footnote
    rep = _dep_rep()
    rep.loc[rep.table == "Table 9", "gravity_vs_test_pct"] = 1.0
    md2 = engines_vs_hertz.at_a_glance_md(rep, None)
    assert "(2 m)" not in md2 and len(_md_tables(md2)) == 1


def test_glance_percent_never_prints_minus_zero():
    """Bug: round(v, 2) or no + 0.0 (-0.04 shown as "-0.0"); NaN blank."""
    assert engines_vs_hertz._pct(-0.04) == "+0.0" and engines_vs_hertz._pct(0.04) == "+0.0"
    assert engines_vs_hertz._pct(-0.06) == "-0.1" and engines_vs_hertz._pct(12.34) == "+12.3"
    assert engines_vs_hertz._pct(NAN) == "" and engines_vs_hertz._pct(math.inf) == ""


# ----------------------------------------------------------------------------- untuned_defaults.analyse
MS = 1e-3


def _hic_brute(t, a, window_s=0.015):
    """HIC = max over sample pairs (t2 - t1 <= 15 ms) of (t2 - t1) [trapezoid mean of a]^2.5."""
    best = 0.0
    for i in range(len(t)):
        for j in range(i + 1, len(t)):
            w = t[j] - t[i]
            if w > window_s * (1 + 1e-9):
                break
            integral = sum(0.5 * (a[n] + a[n + 1]) * (t[n + 1] - t[n]) for n in range(i, j))
            best = max(best, w * (max(integral, 0.0) / w) ** 2.5)
    return best


def _states(t_ms, x_mm, a_g, m):
    return {"t_s": np.asarray(t_ms, float) * MS, "x_m": np.asarray(x_mm, float) * MS,
            "force_N": np.asarray(a_g, float) * G * m}


def test_default_contact_analysis_by_hand():
    """1 ms samples, touchdown at t = 0 (x = 0 there), out of contact between 4 ms (x = 1 mm) and 5 ms
    (x = -3 mm): the linear crossing is 4 + 1/4 = 4.25 ms. A force sample before touchdown (500 g,
    t < 0) is not the peak and not in HIC. Bugs: the touchdown sample counted as lift-off (>= for >),
    the crossing from the wrong pair, the force before touchdown kept, F/m not divided by g, mm/ms
    factors, through-the-plane with >= (a compression equal to the radius)."""
    m = 2.0
    t = [-2, -1, 0, 1, 2, 3, 4, 5, 6]
    x = [-2, -1, 0, 3, 5, 4, 1, -3, -6]
    a = [0, 500, 0, 20, 60, 40, 10, 0, 0]
    r = untuned_defaults.analyse(_states(t, x, a, m), m, 0.004)
    assert r["peak_accel_g"] == pytest.approx(60.0, rel=1e-12)
    assert r["pulse_width_ms"] == pytest.approx(4.25, rel=1e-12)
    assert r["max_compression_mm"] == pytest.approx(5.0, rel=1e-12)
    assert r["hic15"] == pytest.approx(_hic_brute(np.array(t[2:]) * MS, a[2:]), rel=1e-12)
    assert r["rebound"] is True and r["through_the_plane"] is True
    assert untuned_defaults.analyse(_states(t, x, a, m), m, 0.005)["through_the_plane"] is False
    assert untuned_defaults.analyse(_states(t, x, a, m), m, 0.006)["through_the_plane"] is False


def test_default_contact_lift_off_on_a_zero_sample_and_no_rebound():
    """x exactly 0 after contact counts as out (x <= 0): the pulse ends at that sample (5 ms), not at
    the first negative one (6 ms). A head that never leaves: NaN pulse, no rebound. Bug: < for <=."""
    m = 1.5
    t = [-1, 0, 1, 2, 3, 4, 5, 6, 7]
    x = [-1, 0, 2, 4, 3, 1, 0, 0, -1]
    a = [0, 0, 30, 80, 50, 20, 0, 0, 0]
    r = untuned_defaults.analyse(_states(t, x, a, m), m, 0.05)
    assert r["pulse_width_ms"] == pytest.approx(5.0, rel=1e-12) and r["rebound"] is True
    assert r["peak_accel_g"] == pytest.approx(80.0, rel=1e-12) and r["max_compression_mm"] == pytest.approx(4.0)
    stuck = untuned_defaults.analyse(_states(t, [-1, 0, 2, 4, 3, 2, 2, 2, 2], a, m), m, 0.05)
    assert math.isnan(stuck["pulse_width_ms"]) and stuck["rebound"] is False
    assert stuck["through_the_plane"] is False and stuck["max_compression_mm"] == pytest.approx(4.0)


def test_default_contact_rigid_peak_on_the_touchdown_sample():
    """A rigid default contact (PyBullet's) can put its largest force on the touchdown sample t = 0
    itself: it is in the contact (t >= 0). Bug: t > 0 for t >= 0 (the peak and HIC lose that sample)."""
    m = 1.0
    t = [-2, -1, 0, 1, 2, 3]
    x = [-2, -1, 0, 0.5, 0.25, -0.25]
    a = [0, 0, 300, 100, 10, 0]
    r = untuned_defaults.analyse(_states(t, x, a, m), m, 0.05)
    assert r["peak_accel_g"] == pytest.approx(300.0, rel=1e-12)
    assert r["hic15"] == pytest.approx(_hic_brute(np.array(t[2:]) * MS, a[2:]), rel=1e-12)
    assert r["pulse_width_ms"] == pytest.approx(2.5, rel=1e-12) and r["max_compression_mm"] == pytest.approx(0.5)


# ----------------------------------------------------------------------------- untuned_defaults._signed, summary
def test_untuned_signed_median_and_worst():
    """Finite values only (inf and NaN out), median and signed worst formatted +.1f, blanks for none.
    Bugs: isfinite dropped (inf the worst), the sign dropped, mean for median."""
    assert untuned_defaults._signed(pd.Series([math.inf, -3.0, 2.0, NAN])) == ("-0.5", "-3.0")
    assert untuned_defaults._signed(pd.Series([1.0, 2.0, 10.0])) == ("+2.0", "+10.0")
    assert untuned_defaults._signed(pd.Series([-0.04, 0.01])) == ("+0.0", "+0.0")
    assert untuned_defaults._signed(pd.Series([NAN, -math.inf])) == ("", "")
    assert untuned_defaults._signed(pd.Series([], dtype=float)) == ("", "")


def _untuned_df() -> pd.DataFrame:
    rows = []
    for eng, case, vals, reb in (
            ("pybullet", "c1", (10.0, NAN, 5.0, 100.0), False),
            ("pybullet", "c2", (-20.0, NAN, -4.0, 300.0), False),
            ("pybullet", "c3", (30.0, 2.0, 1.0, -50.0), True),
            ("mujoco", "c1", (-1.0, -2.0, 0.5, 3.0), True),
            ("mujoco", "c2", (2.0, 4.0, -0.25, -6.0), False)):
        r = {"case": case, "engine": eng, "rebound": reb}
        for (q, _), v in zip(untuned_defaults.METRICS, vals):
            r[f"{q}_default_dep_pct"] = v
        rows.append(r)
    return pd.DataFrame(rows)


def _tuned() -> pd.DataFrame:
    return pd.DataFrame([
        ("mujoco", PK, "c1", 0.5), ("mujoco", PK, "c2", -1.5), ("mujoco", PW, "c1", 0.25),
        ("mujoco", PK, "c9", 50.0),                      # a case the defaults did not run
        ("pybullet", PK, "c1", 7.0), ("pybullet", PK, "c3", -9.0), ("pybullet", "hic15", "c2", 2.0),
        ("opensim", PK, "c1", -70.0),                    # another engine
    ], columns=["engine", "metric", "case", "diff_pct"])


def test_untuned_summary_by_hand():
    """Engines in order of appearance; per metric its own column; "no rebound" on the pulse row only;
    tuned rows of the same engine, metric and cases only. Bugs: the wrong metric's column, the
    rebound count inverted, the tuned rows of another engine or case, the engines sorted."""
    s = untuned_defaults.summary(_untuned_df(), _tuned())
    assert list(s.columns) == ["engine", "metric", "scenarios", "default: median [%]", "default: worst [%]",
                               "default: no rebound", "tuned: median [%]", "tuned: worst [%]"]
    assert s.values.tolist() == [
        ["pybullet", "peak", "3", "+10.0", "+30.0", "", "-1.0", "-9.0"],
        ["pybullet", "pulse", "3", "+2.0", "+2.0", "2 of 3", "", ""],
        ["pybullet", "compression", "3", "+1.0", "+5.0", "", "", ""],
        ["pybullet", "HIC15", "3", "+100.0", "+300.0", "", "+2.0", "+2.0"],
        ["mujoco", "peak", "2", "+0.5", "+2.0", "", "-0.5", "-1.5"],
        ["mujoco", "pulse", "2", "+1.0", "+4.0", "1 of 2", "+0.2", "+0.2"],
        ["mujoco", "compression", "2", "+0.1", "+0.5", "", "", ""],
        ["mujoco", "HIC15", "2", "-1.5", "-6.0", "", "", ""]]
    none = untuned_defaults.summary(_untuned_df(), None)
    assert (none["tuned: median [%]"] == "").all() and (none["tuned: worst [%]"] == "").all()
    assert none["default: worst [%]"].tolist() == s["default: worst [%]"].tolist()


# ----------------------------------------------------------------------------- pasted_urdf._beside
class _Ctx:
    def __init__(self, rows):
        self.rows = rows

    def get(self, section, key=None):
        assert (section, key) == ("engines_vs_hertz", "rows")
        return self.rows


def _urdf_df() -> pd.DataFrame:
    r = {"case": ["c1", "c2", "c3"], "group": ["g/al", "g/al", "h/al"],
         "urdf_contactStiffness_N_per_m": [1000.0, 1000.0, 2000.0]}
    for i, (q, _) in enumerate(pasted_urdf.METRICS):
        r[f"{q}_urdf_dep_pct"] = [-10.0 - i, 5.0 + i, 0.5 * i]
    return pd.DataFrame(r)


def test_beside_puts_the_pybullet_hertz_rows_next_to_the_urdf():
    """Bugs: another engine's rows, the test-mean rows for the Hertz ones, a metric's column from
    another metric, the case mapping lost (c3 has no pybullet row: blank)."""
    eng = []
    for i, (q, _) in enumerate(pasted_urdf.METRICS):
        eng += [("c1", "pybullet", q, "hertz", 1.0 + i), ("c2", "pybullet", q, "hertz", -2.0 - i),
                ("c1", "mujoco", q, "hertz", 40.0), ("c1", "pybullet", q, "test (Table 5)", 60.0)]
    eng = pd.DataFrame(eng, columns=["case", "engine", "metric", "reference_kind", "diff_pct"])
    out = pasted_urdf._beside(_Ctx(eng), _urdf_df())
    cols = ["case", "group", "urdf_contactStiffness_N_per_m"]
    for lab in ("peak", "pulse", "compression", "HIC15"):
        cols += [f"{lab} URDF [%]", f"{lab} pybullet row [%]"]
    assert list(out.columns) == cols
    assert out.case.tolist() == ["c1", "c2", "c3"] and out.urdf_contactStiffness_N_per_m.tolist() == [1000.0, 1000.0,
                                                                                                      2000.0]
    for i, lab in enumerate(("peak", "pulse", "compression", "HIC15")):
        assert out[f"{lab} URDF [%]"].tolist() == [-10.0 - i, 5.0 + i, 0.5 * i]
        got = out[f"{lab} pybullet row [%]"].tolist()
        assert got[:2] == [1.0 + i, -2.0 - i] and math.isnan(got[2])
    for rows in (None, eng.iloc[:0]):
        bare = pasted_urdf._beside(_Ctx(rows), _urdf_df())
        assert not any("pybullet row" in c for c in bare.columns) and len(bare.columns) == 7


# ----------------------------------------------------------------------------- pasted_urdf.compute
def _hic_pairs(t, a, window_s=0.015):
    """HIC over every sample pair (t2 - t1 <= 15 ms), trapezoid integral (numpy per start sample)."""
    cum = np.concatenate([[0.0], np.cumsum(0.5 * (a[1:] + a[:-1]) * np.diff(t))])
    best = 0.0
    for i in range(len(t) - 1):
        j = np.arange(i + 1, len(t))
        w = t[j] - t[i]
        keep = w <= window_s * (1 + 1e-12)
        if keep.any():
            best = max(best, float(np.max(w[keep] * (np.clip(cum[j[keep]] - cum[i], 0, None) / w[keep]) ** 2.5)))
    return best


def _hertz_with_gravity_and_hic(m, k, v0) -> dict:
    """m x'' = m g - k x^1.5 by the test's own DOP853 solution: d from the energy balance, the pulse
    twice the peak time, and HIC15 over windows centred on the peak (the pulse is symmetric and
    unimodal, so the best window is too): int a dt over [tpk - w/2, tpk + w/2] = g w + 2 v(tpk - w/2)."""
    from scipy import optimize
    from scipy.integrate import solve_ivp
    d = optimize.brentq(lambda d: 0.4 * k / m * d ** 2.5 - G * d - 0.5 * v0 ** 2, 1e-12, 1.0, xtol=1e-16, rtol=1e-15)

    def top(t, y):
        return y[1]
    top.terminal, top.direction = True, -1
    s = solve_ivp(lambda t, y: [y[1], G - k / m * max(y[0], 0.0) ** 1.5], (0, 1), [0.0, v0], method="DOP853",
                  rtol=1e-12, atol=1e-15, events=top, dense_output=True)
    tpk = float(s.t_events[0][0])

    def hic_w(w):
        return w * ((G * w + 2 * s.sol(tpk - w / 2)[1]) / (w * G)) ** 2.5
    w_max = min(0.015, 2 * tpk)
    r = optimize.minimize_scalar(lambda w: -hic_w(w), bounds=(1e-5, w_max), method="bounded",
                                 options={"xatol": 1e-12})
    return {"peak_accel_g": k * d ** 1.5 / m / G, "pulse_width_ms": 2 * tpk * 1e3, "max_compression_mm": d * 1e3,
            "hic15": max(-r.fun, hic_w(w_max))}


def _pybullet_drop(m, R, v0, dt, K) -> dict:
    """The test's own PyBullet drop of a sphere with one constant contactStiffness K (contactDamping 0,
    restitution 0), stepped from touchdown at v0: peak of -dv/dt + g (g), pulse to the interpolated
    x = 0 crossing, max penetration, HIC15 over the per-step accelerations."""
    t, x, a = pybullet_sphere_steps(m, R, v0, dt, K, g=G)
    a = a / G
    i1 = int(np.flatnonzero(x > 0)[-1])
    t_out = t[i1] + dt * x[i1] / (x[i1] - x[i1 + 1])
    return {"peak_accel_g": float(a.max()), "pulse_width_ms": t_out * 1e3, "max_compression_mm": float(x.max()) * 1e3,
            "hic15": _hic_pairs(t, a)}


def test_pasted_urdf_compute_against_the_tests_own_pybullet_loop_and_hertz():
    """The quick run's four scenarios: each row's URDF metrics are the test's own PyBullet drop with the
    row's constant K (measured agreement 2e-16), its Hertz metrics the test's ODE (1e-11), the
    departures (URDF - Hertz) / Hertz; the neonate's one K over its two heights. Bugs: the departure's
    base swapped, the Hertz column from the URDF run, the damping column from K, quick ignored."""
    require("pybullet")
    df = pasted_urdf.compute(True, None)
    assert df.case.tolist() == ["aprica_steel_base", "neonate_aluminium_15cm", "neonate_aluminium_30cm",
                                "P14M_aluminium_30cm"]
    assert df.group.tolist() == ["aprica/steel", "neonate/aluminium", "neonate/aluminium", "P14M/aluminium"]
    assert df.heights_m.tolist() == ["0.376", "0.15 0.3", "0.15 0.3", "0.3"]
    assert df.urdf_contactDamping_N_s_per_m.tolist() == [0.0] * 4
    K = df.urdf_contactStiffness_N_per_m
    assert K.iloc[1] == K.iloc[2] and K.nunique() == 3 and (K > 0).all()
    one = pasted_urdf.compute(True, ["9mo"])              # the subjects narrow the quick set
    assert one.case.tolist() == ["P14M_aluminium_30cm"] and one.urdf_contactStiffness_N_per_m.tolist() == [K.iloc[3]]
    for r in df.itertuples():
        s = registry.scenario(r.case)
        hz = _hertz_with_gravity_and_hic(s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps)
        pb = _pybullet_drop(s.mass_kg, s.head.radius_m, s.v0_mps, 1e-4, r.urdf_contactStiffness_N_per_m)
        for q, _ in pasted_urdf.METRICS:
            assert getattr(r, f"{q}_hertz") == pytest.approx(hz[q], rel=1e-9), (r.case, q)
            assert getattr(r, f"{q}_urdf") == pytest.approx(pb[q], rel=1e-9), (r.case, q)
            assert getattr(r, f"{q}_urdf_dep_pct") == pytest.approx(100 * (pb[q] - hz[q]) / hz[q], abs=1e-6), \
                (r.case, q)


# ----------------------------------------------------------------------------- summary_table
SUMMARY_COLUMNS = ["case", "engine", "metric", "value", "reference", "reference_kind", "diff_pct"]


def test_summary_from_reproduction_by_hand():
    """Both Hertz variants (hertz = ours_gravity, hertz_eq1 = ours_eq1) against the paper's value and the
    test mean, the direction in the reference kind, blanks skipped, duplicates once. Bugs: the variants'
    columns swapped, the base of the % swapped, the direction dropped, a NaN reference kept, the test
    kind of Li's rows lost."""
    cols = ["scenario", "direction", "quantity", "table", "paper_model", "test_mean", "test_kind", "ours_gravity",
            "ours_eq1"]
    rep = pd.DataFrame([
        ("s1", "all", PK, "Table 5", 100.0, 80.0, "test", 110.0, 105.0),
        ("s1", "vertex", PK, "Table 12", 100.0, 125.0, "test", 110.0, 105.0),
        ("s2", "all", PK, "Table 11", 50.0, 40.0, "li2013_fe", 60.0, 45.0),
        ("s3", "all", PW, "Table 3", 8.0, NAN, "test", 9.0, 8.4),
        ("s4", "all", PK, "Table 10", NAN, 50.0, NAN, 55.0, 52.0),
        ("s1", "all", PK, "Table 5", 999.0, 999.0, "test", 1.0, 1.0),                 # a repeated row
        ("s1", "all", PK, "Table 12, vertex", 1.0, 1.0, "test", 2.0, 2.0),            # the same kinds as row 2
    ], columns=cols)
    got = summary_table.summary_from_reproduction(rep)
    assert list(got.columns) == SUMMARY_COLUMNS
    want = [
        ("s1", "hertz", PK, 110.0, 100.0, "paper_model (Table 5)", 10.0),
        ("s1", "hertz", PK, 110.0, 80.0, "test (Table 5)", 37.5),
        ("s1", "hertz_eq1", PK, 105.0, 100.0, "paper_model (Table 5)", 5.0),
        ("s1", "hertz_eq1", PK, 105.0, 80.0, "test (Table 5)", 31.25),
        ("s1", "hertz", PK, 110.0, 100.0, "paper_model (Table 12, vertex)", 10.0),
        ("s1", "hertz", PK, 110.0, 125.0, "test (Table 12, vertex)", -12.0),
        ("s1", "hertz_eq1", PK, 105.0, 100.0, "paper_model (Table 12, vertex)", 5.0),
        ("s1", "hertz_eq1", PK, 105.0, 125.0, "test (Table 12, vertex)", -16.0),
        ("s2", "hertz", PK, 60.0, 50.0, "paper_model (Table 11)", 20.0),
        ("s2", "hertz", PK, 60.0, 40.0, "li2013_fe (Table 11)", 50.0),
        ("s2", "hertz_eq1", PK, 45.0, 50.0, "paper_model (Table 11)", -10.0),
        ("s2", "hertz_eq1", PK, 45.0, 40.0, "li2013_fe (Table 11)", 12.5),
        ("s3", "hertz", PW, 9.0, 8.0, "paper_model (Table 3)", 12.5),
        ("s3", "hertz_eq1", PW, 8.4, 8.0, "paper_model (Table 3)", 5.0),
        ("s4", "hertz", PK, 55.0, 50.0, "test (Table 10)", 10.0),
        ("s4", "hertz_eq1", PK, 52.0, 50.0, "test (Table 10)", 4.0)]
    assert [tuple(r[:6]) for r in got.itertuples(index=False)] == [w[:6] for w in want]
    np.testing.assert_allclose(got.diff_pct, [w[6] for w in want], rtol=1e-12, atol=1e-12)


def test_console_summary_by_hand():
    """Per engine (by name): all its rows, worst |departure| from Hertz over peak, pulse and
    compression only; hertz_eq1's rows and its median |diff| from the paper's values. Bugs: the
    signed max (0.5 for 2.5), hic15 or a test-mean row in the worst, the median over the test rows,
    the median of signed values."""
    eng = pd.DataFrame([       # the worst is the peak for mujoco, the pulse for pybullet, compression for opensim
        ("pybullet", PK, "hertz", 0.25), ("pybullet", PW, "hertz", -1.25), ("pybullet", MC, "hertz", -0.75),
        ("pybullet", "curve_rms_pct", "hertz", 9.0),
        ("mujoco", PK, "hertz", -2.5), ("mujoco", PW, "hertz", 1.0), ("mujoco", MC, "hertz", 0.5),
        ("mujoco", "hic15", "hertz", -30.0), ("mujoco", PK, "test (Table 5)", 40.0),
        ("opensim", MC, "hertz", 0.625), ("opensim", PK, "hertz", -0.125), ("opensim", PW, "hertz", 0.5),
    ], columns=["engine", "metric", "reference_kind", "diff_pct"])
    summ = pd.DataFrame([
        ("hertz_eq1", "paper_model (Table 5)", 1.0), ("hertz_eq1", "paper_model (Table 12, vertex)", -3.0),
        ("hertz_eq1", "paper_model (Table 2)", 2.0), ("hertz_eq1", "test (Table 5)", 50.0),
        ("hertz", "paper_model (Table 5)", 100.0),
    ], columns=["engine", "reference_kind", "diff_pct"])
    head = "engine      rows  worst|dev from Hertz| %  (peak, pulse, compression)"
    assert summary_table.console_summary(summ, eng) == "\n".join([
        head,
        "mujoco         5     2.500",
        "opensim        3     0.625",
        "pybullet       4     1.250",
        "hertz_eq1      4  vs paper model: median |diff| 2.000 %"])
    assert summary_table.console_summary(summ, None) == head + "\nhertz_eq1      4  vs paper model: median |diff| 2.000 %"


# ----------------------------------------------------------------------------- gravity_during_contact
def _grav_rep() -> pd.DataFrame:
    cols = ["scenario", "quantity", "ours_eq1", "ours_gravity", "paper_model", "gravity_effect_pct", "better_variant",
            "table"]
    return pd.DataFrame([
        ("a", PK, 10.0, 11.0, 10.5, 10.0, "eq1", "Table 5"),
        ("a", PW, 1.0, 1.1, 1.0, 10.0, "eq1", "Table 5"),
        ("b", PW, 2.0, 2.1, 2.1, 5.0, "gravity", "Table 6"),     # no peak row: not in the table
        ("a", PK, 10.0, 11.0, 10.5, 10.0, "gravity", "Table 12"),  # the scenario's second peak row
        ("c", PK, 20.0, 20.2, NAN, 1.0, "", "Table 10"),
        ("d", PK, 30.0, 30.3, 30.3, 1.0, "gravity", "Table 7"),
    ], columns=cols)


def test_peak_rows_one_per_scenario_first_peak_row():
    """Bugs: the pulse rows taken, the last row per scenario kept, a column dropped."""
    got = gravity_during_contact.peak_rows(_grav_rep())
    assert list(got.columns) == ["scenario", "ours_eq1", "ours_gravity", "paper_model", "gravity_effect_pct",
                                 "better_variant"]
    assert got.scenario.tolist() == ["a", "c", "d"] and got.better_variant.tolist() == ["eq1", "", "gravity"]
    assert got.ours_gravity.tolist() == [11.0, 20.2, 30.3]


def test_closer_counts_each_side_and_blanks_out():
    """(eq1, gravity) counted each on its own, blanks left out, 0 for a side with none. Bugs: the pair
    swapped, the blank counted, 1 as the default."""
    rep = _grav_rep()
    assert gravity_during_contact.closer_counts(rep) == (2, 3)
    assert gravity_during_contact.closer_counts(gravity_during_contact.peak_rows(rep)) == (1, 1)
    only_eq1 = pd.DataFrame({"better_variant": ["eq1", "", "eq1", "eq1"]})
    assert gravity_during_contact.closer_counts(only_eq1) == (3, 0)
    assert gravity_during_contact.closer_counts(pd.DataFrame({"better_variant": ["gravity", "x"]})) == (0, 1)
    got = gravity_during_contact.closer_counts(only_eq1)
    assert all(type(v) is int for v in got)


# ----------------------------------------------------------------------------- engine_runs
def test_in_corridor_both_ends_and_past_them():
    """Inclusive at both ends, False just past either, NA without a finite SD. Bugs: < for <=, the
    bounds swapped, ``or`` for ``and`` (every value "inside"), NaN SD read as a corridor."""
    ic = engine_runs.in_corridor
    for v in (10.0, 8.0, 12.0, 9.5, 11.999):
        assert ic(v, 10.0, 2.0) is True, v
    for v in (7.999, 12.001, -10.0, 100.0):
        assert ic(v, 10.0, 2.0) is False, v
    assert ic(5.0, 5.0, 0.0) is True and ic(5.0001, 5.0, 0.0) is False
    for sd in (None, NAN, math.inf):
        assert ic(10.0, 10.0, sd) is pd.NA, sd
    assert ic(np.float64(12.0), np.float64(10.0), np.float64(2.0)) is True


def test_calibration_groups_of_the_registry():
    """The registry's scenes grouped by hand: each aluminium subject over its three heights, each
    dummy variant alone (one head name, five k), P12M on concrete and on hard foam over four
    heights each. Bug: the key without k (the dummy's variants merged) or without the surface."""
    scenes = registry.scenarios()
    groups = engine_runs.calibration_groups(scenes)
    got = sorted(sorted(s.name for s in members) for members in groups.values())
    want = [[n] for n in ("aprica_steel_base", "aprica_steel_E_plus25", "aprica_steel_E_minus25",
                          "aprica_steel_R_plus25", "aprica_steel_R_minus25")]
    want += [sorted(f"{r['name']}_aluminium_{cm}cm" for cm in (15, 30, 200))
             for r in _csv("subjects") if r["name"] != "aprica"]
    want += [sorted(f"P12M_{sf}_{cm}cm" for cm in (20, 30, 40, 60)) for sf in ("concrete", "hard_foam")]
    assert got == sorted(want)
    assert sum(len(m) for m in groups.values()) == len(scenes)
    # keys: (head, surface, k rounded to 1e-6 N/m^1.5, head mass), members in the given order
    for (head, surf, k, mass), members in groups.items():
        m0, k0, _ = _law(members[0].name)
        assert head == members[0].head.name and surf == members[0].surface.name
        assert k == pytest.approx(k0, rel=1e-12) and mass == m0
        assert [s.name for s in members] == [s.name for s in scenes if s in members]


def test_calibration_groups_split_on_mass_and_on_k_to_a_micro_unit():
    """Same head and surface: a different mass splits; k differing by 3e-7 (below the 1e-6 rounding)
    joins, by 1e-6 splits. Bugs: the mass left out of the key, round(k, 7) or round(k, 5)."""
    base = registry.scenario("P14M_aluminium_30cm")

    def with_k(k, mass=None):
        head = replace(base.head, stiffness_N_per_m1p5=k, mass_kg=mass or base.head.mass_kg)
        return replace(base, head=head)
    a, b = with_k(1000.0000001), with_k(1000.0000004)             # round(., 6) equal; round(., 7) not
    c, d = with_k(2000.000001), with_k(2000.000002)               # round(., 6) differ; round(., 5) equal
    e = with_k(1000.0000001, mass=base.head.mass_kg * 2)
    groups = engine_runs.calibration_groups([a, b, c, d, e])
    assert [len(m) for m in groups.values()] == [2, 1, 1, 1]
    assert list(groups.values())[0] == [a, b]
    assert [k[2] for k in groups] == [1000.0, 2000.000001, 2000.000002, 1000.0]
    assert [k[3] for k in groups] == [base.head.mass_kg] * 3 + [base.head.mass_kg * 2]
    assert {k[:2] for k in groups} == {("P14M", "aluminium")}


def test_select_scenarios_quick_full_and_by_subject():
    """--quick: the four documented quick scenarios; otherwise every registry scene (5 dummy, 10
    subjects x 3 heights, 2 soft surfaces x 4 heights = 43); subjects by any spelling or alias.
    Bugs: quick inverted, the subject filter not canonical, an empty list filtering everything."""
    quick = ["aprica_steel_base", "neonate_aluminium_15cm", "neonate_aluminium_30cm", "P14M_aluminium_30cm"]
    assert [s.name for s in engine_runs.select_scenarios(True, None)] == quick
    full = engine_runs.select_scenarios(False, None)
    assert len(full) == 5 + 10 * 3 + 2 * 4 == len({s.name for s in full})
    assert [s.name for s in engine_runs.select_scenarios(False, [])] == [s.name for s in full]
    assert [s.name for s in engine_runs.select_scenarios(True, ["Neonate"])] == quick[1:3]
    assert [s.name for s in engine_runs.select_scenarios(True, ["9mo"])] == ["P14M_aluminium_30cm"]
    p12 = [s.name for s in engine_runs.select_scenarios(False, ["5mo", "p15f"])]
    assert sorted(p12) == sorted([f"P12M_aluminium_{c}cm" for c in (15, 30, 200)]
                                 + [f"P12M_{sf}_{c}cm" for sf in ("concrete", "hard_foam") for c in (20, 30, 40, 60)]
                                 + [f"P15F_aluminium_{c}cm" for c in (15, 30, 200)])
    assert engine_runs.select_scenarios(True, ["P15F"]) == []
