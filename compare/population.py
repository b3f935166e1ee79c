"""Population study: a seeded Monte-Carlo over head modulus, radius and mass per age group,
giving the predicted corridor (mean +- SD) of the exact Hertz response (gravity during
contact) beside the infant test corridors of Tables 5-8 and 12.

Inputs per age group (the registry's group head: modulus E, radius R, mass m):

* modulus: the paper's own +-SD. The group moduli come from the mean test pulse width
  (Appendix, Eq. A-1 ... A-5a) and the Discussion proposes "mean test pulse width +- SD as
  input" to get a range of moduli. With tau = C (m^2 / (v k^2))^(1/5) (Eq. 4) at fixed m
  and v, k ~ tau^(-5/2), and on a plate far stiffer than the head E_head ~ k, so
  E = E_group (tau / tau_mean)^(-5/2) with tau ~ Normal(tau_mean, SD) of the 30 cm pulse
  width the group's modulus was fitted to (Table 6: 16.38 +- 3.88 ms; Table 8: 12.66 +-
  0.99, 13.64 +- 0.69, 9.22 +- 1.84 ms), clipped to +-TAU_CLIP_SD SD (assumption: a
  pulse 3 SD short would make the neonate head 20x stiffer than its mean);
* radius: not given with an SD in the paper. Assumed Normal(R, RADIUS_CV R): infant head
  circumference has an SD of about 1.2-1.3 cm on means of 34-46 cm over the first year
  (WHO child growth standards), i.e. about 3 %;
* mass: not given with an SD. Assumed m (R / R_group)^3 (same tissue density) times a
  lognormal factor of MASS_RESIDUAL_CV (assumption).

k then follows from Eq. 2 on the surface for every draw; peak acceleration, pulse width
and HIC15 from :func:`engines.hertz.fast.hertz_metrics` (exact, vectorised).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pandas as pd

from hertz_head_drop import io
from hertz_head_drop.compare.reproduce import infant_tests
from hertz_head_drop.engines.hertz.fast import hertz_metrics
from hertz_head_drop.scenes import G_MPS2, registry

SEED = 17
N_DRAWS = 20_000                  # per group; the mean's standard error is SD / 141
GROUPS = ("neonate", "5mo", "9mo", "11mo")
SURFACES = ("aluminium", "concrete")
HEIGHTS_M = (0.15, 0.30, 2.0)
TAU_30CM_MS = {"neonate": (16.38, 3.88, "Table 6"), "5mo": (12.66, 0.99, "Table 8"),
               "9mo": (13.64, 0.69, "Table 8"), "11mo": (9.22, 1.84, "Table 8")}
TAU_CLIP_SD = 2.0
RADIUS_CV = 0.03
MASS_RESIDUAL_CV = 0.05
QUANTITIES = ("peak_accel_g", "pulse_width_ms", "hic15")


@dataclass(frozen=True)
class Draws:
    modulus_Pa: np.ndarray
    radius_m: np.ndarray
    mass_kg: np.ndarray
    poisson: float


def draws(group: str, n: int = N_DRAWS, seed: int = SEED) -> Draws:
    """The seeded head population of one age group (module docstring)."""
    head = registry.subject(group)
    rng = np.random.default_rng([seed, GROUPS.index(group)])
    tau_mean, tau_sd, _ = TAU_30CM_MS[group]
    z = np.clip(rng.standard_normal(n), -TAU_CLIP_SD, TAU_CLIP_SD)
    E = head.modulus_Pa * ((tau_mean + tau_sd * z) / tau_mean) ** -2.5
    R = head.radius_m * (1 + RADIUS_CV * rng.standard_normal(n))
    m = head.mass_kg * (R / head.radius_m) ** 3 * np.exp(MASS_RESIDUAL_CV * rng.standard_normal(n))
    return Draws(E, R, m, head.poisson)


def _test_corridors() -> pd.DataFrame:
    d = infant_tests()
    t = d[d.sd.notna()].copy()
    t["grp"] = t.group
    return t


def study(n: int = N_DRAWS, seed: int = SEED) -> pd.DataFrame:
    """One row per group x surface x height x quantity (x impact direction where Table 12
    has one): predicted mean and SD, and the test corridor where the paper has one."""
    tests = _test_corridors()
    rows = []
    for group in GROUPS:
        dr = draws(group, n, seed)
        for surface in SURFACES:
            s = registry.surface(surface)
            e_star = 1.0 / ((1 - s.poisson ** 2) / s.modulus_Pa + (1 - dr.poisson ** 2) / dr.modulus_Pa)  # Eq. 2a
            k = 4.0 / 3.0 * e_star * np.sqrt(1.0 / (1.0 / dr.radius_m + 1.0 / s.radius_m))           # Eq. 2, 2b
            for h in HEIGHTS_M:
                r = hertz_metrics(dr.mass_kg, k, np.sqrt(2 * G_MPS2 * h), G_MPS2)
                for q in QUANTITIES:
                    base = {"group": group, "surface": surface, "height_m": h, "quantity": q,
                            "pred_mean": float(np.mean(r[q])), "pred_sd": float(np.std(r[q], ddof=1)),
                            "pred_p5": float(np.percentile(r[q], 5)), "pred_p95": float(np.percentile(r[q], 95)),
                            "n_draws": n}
                    refs = tests[(tests.grp == group) & np.isclose(tests.height_m, h) & (tests.quantity == q)] \
                        if surface == "aluminium" else tests.iloc[:0]
                    if not len(refs):
                        rows.append(dict(base, table="", direction="", test_mean=np.nan, test_sd=np.nan))
                    for _, t in refs.iterrows():
                        rows.append(dict(base, table=t.table, direction=t.direction, test_mean=t["mean"],
                                         test_sd=t.sd))
    df = pd.DataFrame(rows)
    lo, hi = df.pred_mean - df.pred_sd, df.pred_mean + df.pred_sd
    tlo, thi = df.test_mean - df.test_sd, df.test_mean + df.test_sd
    has = df.test_mean.notna()
    df["pred_mean_in_test_corridor"] = pd.Series(pd.NA, index=df.index, dtype="boolean")
    df.loc[has, "pred_mean_in_test_corridor"] = ((df.pred_mean >= tlo) & (df.pred_mean <= thi))[has]
    df["corridors_overlap"] = pd.Series(pd.NA, index=df.index, dtype="boolean")
    df.loc[has, "corridors_overlap"] = ((lo <= thi) & (tlo <= hi))[has]
    return df


def figure(out_dir, df: pd.DataFrame) -> None:
    """Predicted corridor (mean +- SD, 5-95 % whiskers) against the test corridors, aluminium."""
    import matplotlib.pyplot as plt
    d = df[(df.surface == "aluminium") & (df.height_m < 1.0)]
    fig, axs = plt.subplots(1, 2, figsize=(11, 4))
    for ax, q, label in ((axs[0], "peak_accel_g", "peak acceleration [g]"), (axs[1], "pulse_width_ms", "pulse width [ms]")):
        dq = d[(d.quantity == q) & (d.direction.isin(["all", ""]))].drop_duplicates(["group", "height_m"])
        xs = np.arange(len(dq))
        ax.errorbar(xs - 0.1, dq.pred_mean, yerr=dq.pred_sd, fmt="o", color="C0", capsize=4,
                    label="Hertz population: mean +- SD")
        ax.vlines(xs - 0.1, dq.pred_p5, dq.pred_p95, color="C0", alpha=0.35, lw=6, label="5-95 %")
        ax.errorbar(xs + 0.1, dq.test_mean, yerr=dq.test_sd, fmt="s", color="C3", capsize=4,
                    label="test: mean +- SD (Tables 5-8)")
        ax.set_xticks(xs, [f"{g}\n{h * 100:.0f} cm" for g, h in zip(dq.group, dq.height_m)], fontsize=8)
        ax.set(ylabel=label)
        ax.grid(alpha=0.3)
    fig.suptitle("Monte-Carlo over head modulus, radius and mass (aluminium plate)", fontsize=10)
    fig.tight_layout()
    axs[0].legend(fontsize=7, loc="upper left", bbox_to_anchor=(0.0, -0.14), ncol=3, frameon=False)  # off the data
    io.save_figure(out_dir / "figures" / "population_corridors.png", fig)


def report_md(df: pd.DataFrame) -> list[str]:
    """The report section (Markdown lines)."""
    from hertz_head_drop.compare.report import md_table
    c = df[df.test_mean.notna()]
    n_in = int(c.pred_mean_in_test_corridor.astype(bool).sum())
    n_ov = int(c.corridors_overlap.astype(bool).sum())
    taus = "; ".join(f"{g} {m} +- {s} ms ({t})" for g, (m, s, t) in TAU_30CM_MS.items())
    L = ["## Population study (Monte-Carlo over modulus, radius and mass)", "",
         f"{int(df.n_draws.iloc[0])} seeded draws per age group (seed {SEED}), exact Hertz with gravity during contact. "
         f"Modulus from the paper's pulse width +- SD (Discussion; E ~ tau^-2.5 from Eq. 4), clipped at "
         f"+-{TAU_CLIP_SD:g} SD: {taus}. Assumed (the paper gives no SD): radius SD {RADIUS_CV * 100:.0f} % "
         f"(WHO head-circumference SD), mass m (R/R_mean)^3 times a {MASS_RESIDUAL_CV * 100:.0f} % lognormal factor.",
         "",
         f"Predicted mean inside the test corridor (mean +- 1 SD): {n_in} of {len(c)} rows; predicted and test "
         f"corridors overlap: {n_ov} of {len(c)}.", ""]
    cols = ["group", "surface", "height_m", "quantity", "direction", "table", "pred_mean", "pred_sd", "pred_p5",
            "pred_p95", "test_mean", "test_sd", "pred_mean_in_test_corridor", "corridors_overlap"]
    L += [md_table(c[cols].round(3)), "",
          "Predictions without a test corridor (other surfaces, 2 m) are in `population.csv`.", "",
          "![population corridors](figures/population_corridors.png)", ""]
    return L
