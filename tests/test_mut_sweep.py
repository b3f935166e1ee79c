"""Mutation-found gaps in compare/sweep.py's population draws (issue 27 item 1): the stream contract
written in population_arrays' comment (drop k takes draws 3k, 3k+1, 3k+2 of one default_rng(seed)
stream), the inverse-CDF transforms it implies (log-uniform height on [0.15, 2] m, uniform modulus
factor on [0.75, 1.25], four equally likely groups), prefix stability, and the bad-n message."""
from __future__ import annotations

import numpy as np
import pytest

from hertz_head_drop.compare import sweep


def test_each_drop_is_three_draws_of_one_stream_through_the_inverse_cdfs():
    n, seed = 1000, 7
    u = np.random.default_rng(seed).random(3 * n)          # the same stream, drawn flat
    pop = sweep.population_arrays(n, seed)
    h = 0.15 * (2.0 / 0.15) ** u[0::3]                       # log-uniform: h = h_lo (h_hi/h_lo)^u
    assert pop["height_m"] == pytest.approx(h, rel=1e-13)
    assert pop["factor"] == pytest.approx(0.75 + 0.5 * u[1::3], rel=1e-15)
    assert list(pop["group"]) == [min(int(x * 4), 3) for x in u[2::3]]
    assert pop["group"].dtype.kind == "i"
    assert pop["height_m"].min() >= 0.15 and pop["height_m"].max() <= 2.0


def test_the_population_is_prefix_stable_in_n():
    a, b = sweep.population_arrays(5, 3), sweep.population_arrays(50, 3)
    for q in ("height_m", "factor", "group"):
        assert np.array_equal(a[q], b[q][:5]), q
    assert not np.array_equal(sweep.population_arrays(5, 4)["height_m"], a["height_m"])
    assert np.array_equal(sweep.population_arrays(5)["height_m"], sweep.population_arrays(5, 0)["height_m"])


def test_one_drop_is_allowed_and_none_is_refused():
    assert len(sweep.population_arrays(1)["height_m"]) == 1
    with pytest.raises(ValueError) as e:
        sweep.population_arrays(0)
    assert str(e.value) == "sweep: n = 0 drops; use n >= 1"


def test_a_population_of_one_drop_is_drawn():
    """n = 1 is the smallest population (n >= 1): one drop, the first of every larger population."""
    from hertz_head_drop.compare.sweep_population import population_arrays
    one, five = population_arrays(1, seed=4), population_arrays(5, seed=4)
    for k, v in one.items():
        assert len(v) == 1 and v[0] == five[k][0], k
