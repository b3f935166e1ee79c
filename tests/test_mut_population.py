"""Mutation-found gaps in compare/population.py's draws and study (issue 27 item 1): the documented
distributions checked by their own statistics (clip bounds of the modulus, radius mean and SD,
the mass's lognormal residual about m (R/R_mean)^3), with tolerances of 5 standard errors, and the
study's rows against the test's own Eq. 2 and the fast Hertz closed form at the draws' mean."""
from __future__ import annotations

import numpy as np
import pytest

from hertz_head_drop.compare import population
from hertz_head_drop.scenes import registry

N = 20_000


@pytest.mark.parametrize("group", ["neonate", "9mo"])
def test_draws_follow_the_documented_distributions(group):
    head = registry.subject(group)
    dr = population.draws(group, N, 17)
    tau_m, tau_sd, _ = {"neonate": (16.38, 3.88, ""), "9mo": (13.64, 0.69, "")}[group]
    lo = head.modulus_Pa * ((tau_m + 2 * tau_sd) / tau_m) ** -2.5      # tau clipped at +-2 SD, E ~ tau^-2.5
    hi = head.modulus_Pa * ((tau_m - 2 * tau_sd) / tau_m) ** -2.5
    assert dr.modulus_Pa.min() == pytest.approx(lo, rel=1e-12) and dr.modulus_Pa.max() == pytest.approx(hi, rel=1e-12)
    assert np.median(dr.modulus_Pa) == pytest.approx(head.modulus_Pa, rel=5 * 1.25 * 2.5 * tau_sd / tau_m / np.sqrt(N))
    r = dr.radius_m / head.radius_m - 1
    assert abs(r.mean()) < 5 * 0.03 / np.sqrt(N) and r.std(ddof=1) == pytest.approx(0.03, abs=5 * 0.03 / np.sqrt(2 * N))
    resid = np.log(dr.mass_kg / (head.mass_kg * (dr.radius_m / head.radius_m) ** 3))
    assert abs(resid.mean()) < 5 * 0.05 / np.sqrt(N)
    assert resid.std(ddof=1) == pytest.approx(0.05, abs=5 * 0.05 / np.sqrt(2 * N))
    assert np.corrcoef(resid, r)[0, 1] == pytest.approx(0.0, abs=5 / np.sqrt(N))      # independent draws
    assert dr.poisson == head.poisson and len(dr.mass_kg) == N
    again = population.draws(group, N, 17)
    assert np.array_equal(again.mass_kg, dr.mass_kg) and not np.array_equal(population.draws(group, N, 18).mass_kg,
                                                                           dr.mass_kg)


def test_study_rows_have_the_documented_keys_counts_and_spread():
    df = population.study(400, 5)
    assert len(df[df.test_mean.isna()]) + len(df[df.test_mean.notna()]) == len(df)
    base = df.drop_duplicates(["group", "surface", "height_m", "quantity"])
    assert len(base) == 4 * 2 * 3 * 3
    assert set(df.n_draws) == {400}
    assert (df.pred_p5 <= df.pred_mean).all() and (df.pred_mean <= df.pred_p95).all() and (df.pred_sd > 0).all()
    assert df[df.surface == "concrete"].test_mean.isna().all() and df[df.height_m == 2.0].test_mean.isna().all()
    has = df[df.test_mean.notna()]
    assert len(has) > 0 and set(has.surface) == {"aluminium"}
    assert df[df.test_mean.isna()].corridors_overlap.isna().all()


def test_study_predictions_follow_eq_2_and_the_columns_are_nullable_booleans():
    from hertz_head_drop.engines.hertz.fast import hertz_metrics
    df = population.study(300, 9)
    dr = population.draws("5mo", 300, 9)
    s = registry.surface("concrete")
    e_star = 1 / ((1 - s.poisson ** 2) / s.modulus_Pa + (1 - dr.poisson ** 2) / dr.modulus_Pa)   # Eq. 2a, written here
    k = 4 / 3 * e_star * np.sqrt(dr.radius_m)                                                    # Eq. 2, flat surface
    a = hertz_metrics(dr.mass_kg, k, np.sqrt(2 * 9.81 * 0.3), 9.81)["peak_accel_g"]
    row = df[(df.group == "5mo") & (df.surface == "concrete") & (df.height_m == 0.3) & (df.quantity == "peak_accel_g")]
    assert float(row.pred_mean.iloc[0]) == pytest.approx(float(np.mean(a)), rel=1e-12)
    assert float(row.pred_sd.iloc[0]) == pytest.approx(float(np.std(a, ddof=1)), rel=1e-12)
    none = df[df.test_mean.isna()]
    assert (none.table == "").all() and (none.direction == "").all()
    assert str(df.pred_mean_in_test_corridor.dtype) == "boolean" and str(df.corridors_overlap.dtype) == "boolean"
    assert none.pred_mean_in_test_corridor.isna().all()
