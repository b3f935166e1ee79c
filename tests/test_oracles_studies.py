"""Studies (issue 27): the population's corridor comparisons re-derived from the intervals
(two intervals overlap when each starts before the other ends), and the sweep's draws tested
against their documented distributions with KS / chi-square tests at a fixed seed."""
from __future__ import annotations

import numpy as np
import pytest
from scipy import stats

from hertz_head_drop.compare import population, sweep


@pytest.fixture(scope="module")
def study():
    return population.study(n=2000)


def test_corridor_overlap_and_inside_are_the_interval_tests(study):
    c = study[study.test_mean.notna()]
    lo, hi = c.pred_mean - c.pred_sd, c.pred_mean + c.pred_sd
    tlo, thi = c.test_mean - c.test_sd, c.test_mean + c.test_sd
    overlap = np.maximum(lo, tlo) <= np.minimum(hi, thi)        # the intersection is not empty
    inside = (tlo <= c.pred_mean) & (c.pred_mean <= thi)
    # the study must hold both kinds of row, or the comparison below could not tell "and" from "or"
    assert overlap.any() and (~overlap).any() and inside.any() and (~inside).any()
    assert c.corridors_overlap.astype(bool).tolist() == overlap.tolist()
    assert c.pred_mean_in_test_corridor.astype(bool).tolist() == inside.tolist()
    # rows without a test corridor are NA in both, never True or False
    rest = study[study.test_mean.isna()]
    assert rest.corridors_overlap.isna().all() and rest.pred_mean_in_test_corridor.isna().all()


N = 20_000   # KS: the log-uniform draw (seed 3) gives D = 0.0046, p = 0.80; a uniform-in-h draw D = 0.30, p = 0 (below)


def test_sweep_heights_are_log_uniform():
    h = sweep.population_arrays(N, seed=3)["height_m"]
    lo, hi = sweep.HEIGHT_RANGE_M
    assert h.min() >= lo and h.max() <= hi
    a, b = np.log(lo), np.log(hi)
    p_log = stats.kstest(np.log(h), stats.uniform(a, b - a).cdf).pvalue
    assert p_log > 1e-3            # a correct draw fails this 1 time in 1000 at a fixed seed: it does not here
    # the test's power: a uniform-in-h sample of the same size is rejected by the same test
    u = np.random.default_rng(3).uniform(lo, hi, N)
    assert stats.kstest(np.log(u), stats.uniform(a, b - a).cdf).pvalue < 1e-100
    assert stats.kstest(h, stats.uniform(lo, hi - lo).cdf).pvalue < 1e-100


def test_sweep_modulus_factors_uniform_and_groups_equally_likely():
    pop = sweep.population_arrays(N, seed=3)
    f_lo, f_hi = sweep.MODULUS_FACTOR_RANGE
    assert stats.kstest(pop["factor"], stats.uniform(f_lo, f_hi - f_lo).cdf).pvalue > 1e-3
    counts = np.bincount(pop["group"], minlength=len(sweep.GROUPS))
    assert len(counts) == len(sweep.GROUPS)
    assert stats.chisquare(counts).pvalue > 1e-3
    # prefix-stable: the first drops of a larger population are the drops of a smaller one
    small = sweep.population_arrays(100, seed=3)
    assert all(np.array_equal(small[k], pop[k][:100]) for k in small)
