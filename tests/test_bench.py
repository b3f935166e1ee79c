"""The benchmark and the sweep run, and what they compute is right (timings are not asserted)."""
import math

import pandas as pd
import pytest

from hertz_head_drop.compare import benchmark as bench, sweep


def test_euler_at_1e6_converges_to_the_exact_reference():
    rows = bench.bench_hertz_vs_euler(repeats=1)
    assert len(rows) == 3
    for r in rows:
        # explicit Euler at 1e-6 s is first order: its error must be small but not zero
        for k in ("euler_peak_err_pct", "euler_pulse_err_pct", "euler_compression_err_pct"):
            assert 0 < abs(r[k]) < 0.1, (r["scene"], k, r[k])
        assert r["euler_steps"] > 5000


def test_per_drop_comparison_runs_the_same_drop():
    rows = bench.bench_per_drop(repeats=1)
    from hertz_head_drop import engines
    assert {r["engine"] for r in rows} == {b.name for b in engines.backends(available_only=True) if b.offers("bench_pair")}
    assert {"mujoco", "pybullet"} <= {r["engine"] for r in rows}
    assert all(math.isfinite(r["ratio"]) and r["ratio"] > 0 and r["steps"] > 50 for r in rows)


def test_sweep_output_does_not_depend_on_workers():
    scenes = sweep.population(6, seed=3)
    assert [s.name for s in scenes] == [s.name for s in sweep.population(6, seed=3)]
    for engine in ("hertz", "mujoco"):
        a = sweep.run_sweep(scenes, engine, workers=1)
        b = sweep.run_sweep(scenes, engine, workers=2)
        pd.testing.assert_frame_equal(a, b)
        assert list(a.case) == [s.name for s in scenes]


def test_sweep_rejects_bad_sizes():
    with pytest.raises(ValueError, match="n >= 1"):
        sweep.population(0)
    with pytest.raises(ValueError, match="workers >= 1"):
        sweep.run_sweep(sweep.population(2), "hertz", workers=0)
    with pytest.raises(ValueError, match="use one of"):
        sweep.run_sweep(sweep.population(2), "bullet")
