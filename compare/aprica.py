"""The Aprica rebound: elastic Hertz, the dissipative reference and the test (paper Table 2).

:func:`section` compares, for the Aprica dummy head (0.376 m onto steel, gravity during
contact), the elastic Hertz law, the Hunt–Crossley law F = k x^1.5 (1 + alpha xdot)
(engines/hertz/dissipative.py) at the test's restitution with every damping formula, and
the test values (Table 2 peak, pulse width and compression; restitution from Results 1.a).
It also fits k and alpha together to the test's peak, pulse width and restitution
(bounded least squares, scipy ``least_squares``) to show the best a Hunt–Crossley law can
do. Writes ``aprica_restitution.csv`` and returns the Markdown section.
"""
from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
from scipy import optimize

from hertz_head_drop import io
from hertz_head_drop.compare.reproduce import load
from hertz_head_drop.engines.hertz import peaks_gravity
from hertz_head_drop.engines.hertz.dissipative import FORMULAS, alpha_for, solve
from hertz_head_drop.scenes import G_MPS2, registry

QUANTITIES = ("peak_accel_g", "pulse_width_ms", "max_compression_mm", "restitution")


def test_values() -> dict[str, float]:
    """The Aprica test's peak (g), pulse width (ms), compression (mm) (Table 2) and restitution
    (Results 1.a): the one reader of the dummy's test values."""
    ap = load("aprica_dummy")
    sel = ap[(ap.kind == "test") & (ap.case == "base")]
    return {q: float(sel[sel.quantity == q].value.iloc[0]) for q in QUANTITIES}


def _row(label, m, k, v0, alpha, g) -> dict:
    s = solve(m, k, v0, alpha, g)
    return {"model": label, "stiffness_N_per_m1p5": k, "damping_alpha_s_per_m": alpha,
            "peak_accel_g": s.peak_accel_mps2 / G_MPS2, "pulse_width_ms": s.t_sep_s * 1e3,
            "max_compression_mm": s.max_compression_m * 1e3, "restitution": s.restitution,
            "residual_compression_mm": s.x_sep_m * 1e3}


def best_hunt_crossley(m: float, k0: float, v0: float, g: float, test: dict) -> dict:
    """k and alpha fitted to the test's peak, pulse width (relative errors) and restitution
    (absolute error), bounded least squares in (ln k, alpha); three targets, two parameters."""
    def res(q):
        r = _row("", m, math.exp(q[0]), v0, q[1], g)
        return np.array([r["peak_accel_g"] / test["peak_accel_g"] - 1, r["pulse_width_ms"] / test["pulse_width_ms"] - 1,
                         r["restitution"] - test["restitution"]])

    a0 = alpha_for(m, k0, v0, test["restitution"], "exact", g)
    fit = optimize.least_squares(res, [math.log(k0), a0], bounds=([math.log(k0) - 2, 0.0], [math.log(k0) + 2, 5.0]),
                                 xtol=1e-12, ftol=1e-12)
    return {**_row("Hunt-Crossley, k and alpha fitted to the test", m, math.exp(fit.x[0]), v0, fit.x[1], g),
            "fit_residuals": res(fit.x).tolist()}


def table() -> pd.DataFrame:
    """Rows: elastic Hertz, Hunt–Crossley at the test's e (each formula), the k-alpha fit, the test."""
    sc = registry.drop("aprica", "steel", registry.APRICA_HEIGHT_M)
    m, k, v0, g = sc.mass_kg, sc.stiffness_N_per_m1p5, sc.v0_mps, sc.gravity_mps2
    test = test_values()
    el = peaks_gravity(m, k, v0, g)
    rows = [{"model": "elastic Hertz (paper k)", "stiffness_N_per_m1p5": k, "damping_alpha_s_per_m": 0.0,
             "peak_accel_g": float(el.peak_accel_mps2) / G_MPS2, "pulse_width_ms": float(el.pulse_width_s) * 1e3,
             "max_compression_mm": float(el.max_compression_m) * 1e3, "restitution": 1.0,
             "residual_compression_mm": 0.0}]
    for f in FORMULAS:
        rows.append(_row(f"Hunt-Crossley (paper k), e = {test['restitution']:g} by {f}", m, k, v0,
                         alpha_for(m, k, v0, test["restitution"], f, g), g))
    best = best_hunt_crossley(m, k, v0, g, test)
    best.pop("fit_residuals")
    rows.append(best)
    rows.append({"model": "test (Table 2; e from Results 1.a)", **test})
    df = pd.DataFrame(rows)
    for q in QUANTITIES[:3]:
        df[f"{q}_vs_test_pct"] = 100 * (df[q] / test[q] - 1)
    df["restitution_vs_test"] = df["restitution"] - test["restitution"]
    return df


def section(out: Path) -> str:
    """Write ``aprica_restitution.csv`` into ``out`` and return the report's Markdown section."""
    df = table()
    io.write_csv(Path(out) / "aprica_restitution.csv", df)
    test = df.iloc[-1]
    hc = df[df.model.str.contains("by exact")].iloc[0]
    best = df[df.model.str.contains("fitted")].iloc[0]
    el = df.iloc[0]
    lines = ["#### The Aprica rebound (energy loss)", "",
             "Aprica dummy head, 0.376 m onto steel, gravity during contact. Hunt–Crossley law "
             "F = k x^1.5 (1 + alpha xdot); contact ends when F = 0. Test: Table 2 (peak, pulse width, compression) "
             "and the restitution of about 0.75 (Results 1.a).", "",
             "| model | k (N/m^1.5) | alpha (s/m) | peak (g) | pulse (ms) | compression (mm) | restitution |",
             "|---|---|---|---|---|---|---|"]
    for _, r in df.iterrows():
        fmt = lambda v, f: "" if (v is None or (isinstance(v, float) and math.isnan(v))) else format(v, f)
        lines.append(f"| {r.model} | {fmt(r.stiffness_N_per_m1p5, '.4g')} | {fmt(r.damping_alpha_s_per_m, '.4f')} | "
                     f"{r.peak_accel_g:.1f} | {r.pulse_width_ms:.2f} | {r.max_compression_mm:.2f} | {r.restitution:.3f} |")
    lines += ["",
              f"Damping moves the law away from the test: at e = {test.restitution:g} with the paper's k the peak "
              f"falls from {el.peak_accel_g:.1f} g to {hc.peak_accel_g:.1f} g ({hc.peak_accel_g_vs_test_pct:+.1f} % vs "
              f"the test's {test.peak_accel_g:g} g) and the pulse grows from {el.pulse_width_ms:.2f} ms to "
              f"{hc.pulse_width_ms:.2f} ms ({hc.pulse_width_ms_vs_test_pct:+.1f} % vs {test.pulse_width_ms:g} ms).",
              f"The best Hunt–Crossley law (k and alpha fitted to peak, pulse and restitution) gives "
              f"{best.peak_accel_g:.1f} g ({best.peak_accel_g_vs_test_pct:+.1f} %), {best.pulse_width_ms:.2f} ms "
              f"({best.pulse_width_ms_vs_test_pct:+.1f} %), e = {best.restitution:.3f} and a compression of "
              f"{best.max_compression_mm:.2f} mm ({best.max_compression_mm_vs_test_pct:+.1f} % vs {test.max_compression_mm:g} mm).",
              "", "What the data suggest: the test's pulse is shorter than any Hertz-type law gives at its peak and "
              "restitution, and its shape recovers after the pulse (Results 1.a); both point to viscoelastic "
              "behaviour (a rate-dependent modulus with delayed recovery), which no Hertz-type damper "
              "F = k x^1.5 (1 + alpha xdot) reproduces. Table: `aprica_restitution.csv`.", ""]
    return "\n".join(lines)
