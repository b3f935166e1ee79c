"""The benchmark's measurements: each ``bench_*`` function measures one section and returns its
rows (timings are medians on a possibly noisy machine: reported, never asserted);
:func:`run_benchmark` runs them all (one failing section never loses the others) and returns
the record ``bench.json`` holds. The command is compare/bench.py, its tables
:mod:`compare.bench_table`.
"""
from __future__ import annotations

import os
import platform
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd

from hertz_head_drop import engines as engine_registry
from hertz_head_drop.scenes import G_MPS2, EngineSettings, registry
from hertz_head_drop.scenes.defaults import DEFAULT_TIMESTEP_S

ROOT = Path(__file__).resolve().parents[1]
TARGETS = {"run_all_full_s": 12.0, "run_all_quick_s": 15.0, "per_drop_ratio_mujoco": 1.15,
           "per_drop_ratio_pybullet": 1.3, "per_drop_ratio_opensim": 1.15, "test_suite_s": 180.0,
           "hertz_fast_per_case_us": 50.0, "sweep_hertz_1e6_s": 10.0, "sweep_hertz_1e6_peak_mib": 1024.0,
           "sweep_mujoco_cost_ratio": 2.0, "head_contact_step_ratio": 2.0}
PER_DROP_SCENES = ("aprica_steel_base", "neonate_aluminium_30cm", "P14M_aluminium_200cm")
EULER_DT_S = 1e-6


def _median_time(fn, repeats: int) -> float:
    fn()  # warm-up (imports, caches)
    ts = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


# --- run_all ---------------------------------------------------------------------------------
def _child_peak_mib() -> float:
    """Largest resident set of any finished child so far (MiB): a run's peak when it is the
    biggest process yet (each run is measured in a fresh child, reported as the max so far)."""
    return round(resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss / 1024, 1)


def bench_run_all(quick_only: bool = False) -> list[dict]:
    rows = []
    plan = [("quick", ["--quick"]), ("full, 1 worker", ["--workers", "1"]), ("full", [])]
    for label, extra in plan:
        if quick_only and label != "quick":
            continue
        with tempfile.TemporaryDirectory() as d:
            t0 = time.perf_counter()
            r = subprocess.run([sys.executable, str(ROOT / "compare" / "run_all.py"), "--out", d, "--no-progress", *extra],
                               capture_output=True, text=True, cwd=ROOT)
            wall = time.perf_counter() - t0
        target = TARGETS.get(f"run_all_{label}_s", float("nan"))
        rows.append({"run": label, "wall_s": round(wall, 2), "exit_code": r.returncode, "target_s": target,
                     "within_target": bool(wall <= target and r.returncode == 0),
                     "largest_process_peak_mib_so_far": _child_peak_mib()})
    return rows


# --- per drop: suite vs bare loop ---------------------------------------------------------------
def bench_per_drop(repeats: int = 15) -> list[dict]:
    rows = []
    for b in engine_registry.backends(available_only=True):
        if not b.offers("bench_pair"):
            continue
        for name in PER_DROP_SCENES:
            scene = registry.scenario(name).with_settings(timestep_s=DEFAULT_TIMESTEP_S)
            suite, bare, n, close = b.bench_pair(scene)
            ts_suite, ts_bare = [], []
            suite(), bare()
            for _ in range(repeats):  # interleaved, so drifts of the machine hit both alike
                t0 = time.perf_counter(); suite(); ts_suite.append(time.perf_counter() - t0)
                t0 = time.perf_counter(); bare(); ts_bare.append(time.perf_counter() - t0)
            if close:
                close()
            s, bt = float(np.median(ts_suite)), float(np.median(ts_bare))
            target = TARGETS.get(f"per_drop_ratio_{b.name}", float("nan"))
            rows.append({"engine": b.name, "scene": name, "steps": n, "suite_ms": round(s * 1e3, 3),
                         "bare_loop_ms": round(bt * 1e3, 3), "ratio": round(s / bt, 3), "target_ratio": target,
                         "within_target": bool(s / bt <= target)})
    return rows


# --- calibration ----------------------------------------------------------------------------------
CALIBRATION_CASES = (("aprica", "steel", (0.376,)), ("neonate", "aluminium", (0.30,)),
                     ("P14M", "aluminium", (0.15, 0.30, 2.0)))


def bench_calibration() -> list[dict]:
    rows = []
    st = EngineSettings(timestep_s=DEFAULT_TIMESTEP_S)
    for b in engine_registry.backends(available_only=True):
        if not b.offers("bench_calibration"):
            continue
        for subj, surf, heights in CALIBRATION_CASES:
            scene = registry.drop(subj, surf, heights[0], settings=st)
            rows.append({"engine": b.name, "subject": subj, "heights_m": str(list(heights)),
                         **b.bench_calibration(scene, heights)})
    return rows


# --- Hertz reference vs explicit Euler ---------------------------------------------------------------
def euler_eq1(m: float, k: float, v0: float, dt: float = EULER_DT_S) -> dict:
    """Explicit Euler of Eq. 1 (m x'' = -k x^1.5, x(0) = 0, x'(0) = v0), the paper's method.

    A plain loop, as a spreadsheet row per step: a_n = k x_n^1.5 / m, x += v dt, v -= a dt.
    Returns peak acceleration (g), pulse width (s), max compression (m), steps.
    """
    x, v, t, a_max, x_max, n = 0.0, v0, 0.0, 0.0, 0.0, 0
    km = k / m
    while True:
        a = km * x ** 1.5 if x > 0 else 0.0
        x_new = x + v * dt
        v -= a * dt
        t += dt
        n += 1
        a_max, x_max = max(a_max, a), max(x_max, x_new)
        if x_new <= 0.0 and n > 1:
            t_end = t - dt * x_new / (x_new - x)  # interpolated x = 0 crossing
            return {"peak_accel_g": a_max / G_MPS2,
                    "pulse_width_s": t_end, "max_compression_m": x_max, "steps": n}
        x = x_new


def bench_hertz_vs_euler(repeats: int = 5) -> list[dict]:
    from hertz_head_drop.engines.hertz import HertzEngine, peaks
    rows = []
    for name in ("aprica_steel_base", "neonate_aluminium_30cm", "P14M_aluminium_200cm"):
        s = registry.scenario(name)
        m, k, v0 = s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps
        exact = peaks(m, k, v0)
        t_peaks = _median_time(lambda: peaks(m, k, v0), 50)
        t_traj = _median_time(lambda: HertzEngine(contact_gravity=False).simulate(s), repeats)
        t_grav = _median_time(lambda: HertzEngine(contact_gravity=True).simulate(s), repeats)
        t0 = time.perf_counter()
        e = euler_eq1(m, k, v0)
        t_euler = time.perf_counter() - t0
        rows.append({
            "scene": name, "exact_peaks_ms": round(t_peaks * 1e3, 4), "exact_trajectory_ms": round(t_traj * 1e3, 3),
            "exact_with_gravity_trajectory_ms": round(t_grav * 1e3, 3), "euler_1e-6_ms": round(t_euler * 1e3, 2),
            "euler_steps": e["steps"], "euler_over_exact_peaks": round(t_euler / t_peaks, 1),
            "euler_over_exact_trajectory": round(t_euler / t_traj, 2),
            "euler_peak_err_pct": (e["peak_accel_g"] / float(exact.peak_accel_mps2 / G_MPS2) - 1) * 100,
            "euler_pulse_err_pct": (e["pulse_width_s"] / float(exact.pulse_width_s) - 1) * 100,
            "euler_compression_err_pct": (e["max_compression_m"] / float(exact.max_compression_m) - 1) * 100,
        })
    return rows


# --- sweeps ------------------------------------------------------------------------------------------
def bench_sweep(sizes=(10, 100, 1000), engines=("hertz", "mujoco")) -> list[dict]:
    from hertz_head_drop.compare.sweeping import timed_sweep
    rows = []
    for engine in engines:
        for n in sizes:
            one = timed_sweep(n, engine, 1)
            two = timed_sweep(n, engine, 2)
            for r in (one, two):
                rows.append({k: (round(v, 4) if isinstance(v, float) else v) for k, v in r.items()} |
                            {"speedup_vs_1_worker": round(one["wall_s"] / r["wall_s"], 3)})
    return rows


def bench_hertz_fast(n_vector: int = 100_000, n_sampled: int = 20) -> list[dict]:
    """Per-case cost of the closed-form metrics vs the sampled trajectory + metrics."""
    from hertz_head_drop.compare.sweep_population import population
    from hertz_head_drop.engines.hertz import HertzEngine
    from hertz_head_drop.engines.hertz.fast import hertz_metrics, scene_metrics
    from hertz_head_drop.engines.metrics import metrics
    rng = np.random.default_rng(0)
    m, k, v0 = rng.uniform(0.5, 2.2, n_vector), rng.uniform(1e5, 2.2e6, n_vector), rng.uniform(1.7, 6.3, n_vector)
    rows = []
    for g in (0.0, G_MPS2):
        t_fast = _median_time(lambda: hertz_metrics(m, k, v0, g), 3) / n_vector
        scenes = population(n_sampled)
        eng = HertzEngine(contact_gravity=g > 0)
        t_sampled = _median_time(lambda: [metrics(eng.simulate(s)) for s in scenes], 1) / n_sampled
        rows.append({"contact_gravity": g > 0, "cases": n_vector, "fast_per_case_us": round(t_fast * 1e6, 3),
                     "sampled_per_case_ms": round(t_sampled * 1e3, 2), "cost_ratio": round(t_sampled / t_fast, 0),
                     "target_us": TARGETS["hertz_fast_per_case_us"],
                     "within_target": bool(t_fast * 1e6 <= TARGETS["hertz_fast_per_case_us"])})
    worst = 0.0
    for name in PER_DROP_SCENES:
        s = registry.scenario(name)
        for cg in (False, True):
            brute = metrics(HertzEngine(contact_gravity=cg, n_samples=8001).simulate(s))["hic15"]
            worst = max(worst, abs(scene_metrics(s, cg)["hic15"] / brute - 1))
    for r in rows:
        r["hic15_vs_brute_force_8001_max_rel"] = float(f"{worst:.3g}")
    return rows


def _run_sweep_cli(args: list[str]) -> dict:
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, str(ROOT / "compare" / "sweep.py"), *args], capture_output=True, text=True,
                       cwd=ROOT)
    wall = time.perf_counter() - t0
    m = re.search(r"peak memory (\d+) MiB \(largest child process (\d+) MiB\)", r.stdout)
    main_mib, worker_mib = (int(m.group(1)), int(m.group(2))) if m else (float("nan"), float("nan"))
    return {"wall_s": round(wall, 2), "exit_code": r.returncode, "main_peak_mib": main_mib,
            "largest_worker_peak_mib": worker_mib, "stderr": r.stderr.strip()[-200:]}


def bench_sweep_hertz_large(n: int = 1_000_000) -> list[dict]:
    rows = []
    with tempfile.TemporaryDirectory() as d:
        for workers in (1, 2):
            r = _run_sweep_cli(["--engine", "hertz", "--n", str(n), "--workers", str(workers),
                                "--out", str(Path(d) / f"s{workers}.csv")])
            # every process at its own peak at once: an upper bound of the sweep's total memory
            total = r["main_peak_mib"] + (workers if workers > 1 else 0) * r["largest_worker_peak_mib"]
            rows.append({"n_drops": n, "workers": workers, **{k: v for k, v in r.items() if k != "stderr"},
                         "total_peak_mib_upper_bound": total, "target_s": TARGETS["sweep_hertz_1e6_s"],
                         "target_mib": TARGETS["sweep_hertz_1e6_peak_mib"],
                         "within_target": bool(r["exit_code"] == 0 and r["wall_s"] <= TARGETS["sweep_hertz_1e6_s"]
                                               and total <= TARGETS["sweep_hertz_1e6_peak_mib"])})
        same = (Path(d) / "s1.csv").read_bytes() == (Path(d) / "s2.csv").read_bytes()
    for r in rows:
        r["csv_identical_1_vs_2_workers"] = same
    return rows


def bench_sweep_mujoco(n: int = 1000) -> list[dict]:
    """The per-drop loop the sweep used before batching against the batched rollout."""
    from hertz_head_drop.compare.sweep_population import ROW_METRICS, population
    from hertz_head_drop.compare.sweeping import stream_sweep
    from hertz_head_drop.engines.metrics import metrics
    scenes = population(n)
    eng = engine_registry.get_engine("mujoco")
    eng.simulate(scenes[0])
    t0, c0 = time.perf_counter(), os.times()
    legacy = [metrics(eng.simulate(s)) for s in scenes]
    loop_wall = time.perf_counter() - t0
    loop_cpu = sum(os.times()[:4]) - sum(c0[:4])
    rows = [{"method": "per-drop loop (before)", "n": n, "processes": 1, "threads": 1, "wall_s": round(loop_wall, 3),
             "cpu_s": round(loop_cpu, 3), "per_drop_ms": round(loop_wall / n * 1e3, 3),
             "cpu_per_drop_ms": round(loop_cpu / n * 1e3, 3), "cost_ratio_cpu": 1.0, "rows_identical": True}]
    for procs, threads in ((1, 1), (1, 2), (2, 1)):
        t0, c0 = time.perf_counter(), os.times()
        r = stream_sweep(n, "mujoco", workers=procs, nthread=threads, keep=True,
                         chunk=n if procs == 1 else -(-n // (2 * procs)))
        wall = time.perf_counter() - t0
        cpu = sum(os.times()[:4]) - sum(c0[:4])
        df = r["frame"]
        same = all(list(df[q]) == [m[q] for m in legacy] for q in ROW_METRICS)
        rows.append({"method": "batched rollout (sweep.py)", "n": n, "processes": procs, "threads": threads,
                     "wall_s": round(wall, 3), "cpu_s": round(cpu, 3), "per_drop_ms": round(wall / n * 1e3, 3),
                     "cpu_per_drop_ms": round(cpu / n * 1e3, 3), "cost_ratio_cpu": round(loop_cpu / cpu, 2),
                     "wall_ratio": round(loop_wall / wall, 2), "rows_identical": same,
                     "target_ratio": TARGETS["sweep_mujoco_cost_ratio"],
                     "within_target": bool(same and loop_cpu / cpu >= TARGETS["sweep_mujoco_cost_ratio"])})
    return rows


def bench_dask(n: int = 200_000) -> list[dict]:
    import importlib.util
    if importlib.util.find_spec("distributed") is None:
        return [{"skipped": 'optional extra not installed: pip install "hertz-head-drop[dask]"'}]
    from hertz_head_drop.compare.sweeping import stream_sweep
    with tempfile.TemporaryDirectory() as d:
        t0 = time.perf_counter()
        stream_sweep(n, "hertz", workers=2, out=Path(d) / "p.csv", chunk=20_000)
        t_proc = time.perf_counter() - t0
        t0 = time.perf_counter()
        stream_sweep(n, "hertz", workers=2, out=Path(d) / "d.csv", dask=True, chunk=20_000)
        t_dask = time.perf_counter() - t0
        same = (Path(d) / "p.csv").read_bytes() == (Path(d) / "d.csv").read_bytes()
    return [{"n_drops": n, "processes_2_wall_s": round(t_proc, 2), "dask_local_2_workers_wall_s": round(t_dask, 2),
             "dask_includes_cluster_start": True, "csv_identical": same}]


def bench_head_contact(repeats: int = 5, full_section: bool = True) -> list[dict]:
    """HeadContact's cost per step on MIMo against a bare mj_step (issue 23 target <= 2x), and the
    report section "Whole-body falls" (issue 26: --quick one fall, full three)."""
    if not engine_registry.backend("mujoco").available():
        return [{"error": "MuJoCo is not installed"}]
    from hertz_head_drop.compare.sections import whole_body_falls
    from hertz_head_drop.engines.mujoco.bench import head_contact_cost
    rows = []
    for scenario in ("drop:lead:0.3", "topple:back:10"):
        r = head_contact_cost(scenario, repeats)
        r["target_ratio"] = TARGETS["head_contact_step_ratio"]
        r["within_target"] = bool(r["ratio"] <= r["target_ratio"])
        rows.append(r)
    for quick in ((True, False) if full_section else (True,)):
        t0 = time.perf_counter()
        whole_body_falls.compute(quick)
        rows.append({"model": "MIMo", "scenario": "report section whole_body_falls" + (" --quick" if quick else ""),
                     "section_wall_s": round(time.perf_counter() - t0, 2)})
    return rows


def bench_tests() -> list[dict]:
    t0 = time.perf_counter()
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider"], capture_output=True, text=True,
                       cwd=ROOT, env={**os.environ, "MPLBACKEND": "Agg"})
    wall = time.perf_counter() - t0
    last = (r.stdout.strip().splitlines() or [""])[-1]
    return [{"command": "pytest -q", "wall_s": round(wall, 1), "exit_code": r.returncode, "result": last,
             "target_s": TARGETS["test_suite_s"], "within_target": bool(wall <= TARGETS["test_suite_s"] and r.returncode == 0)}]


def machine() -> dict:
    import scipy
    return {"python": platform.python_version(), "platform": platform.platform(), "cpu_count": os.cpu_count(),
            **{b.name: b.version() for b in engine_registry.backends(available_only=True) if b.simulator},
            "numpy": np.__version__, "scipy": scipy.__version__, "pandas": pd.__version__}


def run_benchmark(smoke: bool = False, skip_run_all: bool = False, with_tests: bool = False,
                  progress=None) -> dict:
    """Every section (``smoke``: tiny sizes and the quick run_all only), as the record bench.json
    holds: machine, targets, sections (rows; a failing section holds its error), load average at
    the start (other processes skew timings), wall time and the failed sections. ``progress``
    receives each section's name before it runs."""
    sections = {}
    load0 = " ".join(f"{x:.1f}" for x in os.getloadavg())
    t_all = time.perf_counter()
    plan = [("per_drop", lambda: bench_per_drop(3 if smoke else 15)),
            ("calibration", bench_calibration),
            ("hertz_vs_euler", lambda: bench_hertz_vs_euler(2 if smoke else 5)),
            ("sweep", lambda: bench_sweep((2, 6) if smoke else (10, 100, 1000))),
            ("hertz_fast", lambda: bench_hertz_fast(2000 if smoke else 100_000, 3 if smoke else 20)),
            ("sweep_hertz_large", lambda: bench_sweep_hertz_large(5000 if smoke else 1_000_000)),
            ("sweep_mujoco", lambda: bench_sweep_mujoco(20 if smoke else 1000)),
            ("dask", lambda: bench_dask(5000 if smoke else 200_000)),
            ("head_contact", lambda: bench_head_contact(1 if smoke else 5, full_section=not smoke))]
    if not skip_run_all:
        plan.insert(0, ("run_all", lambda: bench_run_all(quick_only=smoke)))
    if with_tests:
        plan.append(("tests", bench_tests))
    failed = []
    for name, fn in plan:
        if progress is not None:
            progress(name)
        try:
            sections[name] = fn()
        except Exception as e:  # one failing section never loses the others
            sections[name] = [{"error": f"{type(e).__name__}: {e}"}]
            failed.append(name)
    return {"machine": machine(), "targets": TARGETS, "smoke": smoke, "sections": sections, "load_average": load0,
            "bench_wall_s": round(time.perf_counter() - t_all, 1), "failed_sections": failed}
