"""Benchmark: what the suite costs on this machine, measured in one run.

    python compare/bench.py [--out results/bench] [--smoke] [--skip-run-all] [--with-tests]

Writes ``bench.json`` (every number, with the machine and package versions) and
``bench.md`` (the tables), atomically, and prints the tables. Measures:

- ``run_all``: wall time of ``compare/run_all.py`` full and ``--quick`` (fresh
  subprocesses, so imports are counted, as a user sees them);
- ``per_drop``: one drop through the suite's engine (``engine.simulate(scene)``: model
  build, timestep guard, stepping, trajectory record) against a bare loop of the
  engine's own API doing the same drop (build the same model, step, read z and force);
  ratio of medians over repeated, interleaved runs;
- ``calibration``: rollouts (MuJoCo parameter sets simulated) or simulations (PyBullet)
  and wall time per calibration;
- ``hertz_vs_euler``: the exact Hertz reference per case (Eq. 1 closed form and the
  with-gravity solution) against explicit Euler at dt = 1e-6 s as the paper did (Methods:
  "Euler's method ... time step of 0.000001 s"), cost ratio and Euler's error;
- ``sweep``: 10 / 100 / 1000 drops of a population (compare/sweep.py) on 1 and 2 worker
  processes, with the CPU time / wall ratio (cores actually used);
- ``hertz_fast``: the exact metrics per case by the closed forms (engines/hertz/fast.py,
  vectorised over 1e5 cases) against the sampled 2001-point trajectory plus metrics, and
  the closed-form HIC against the brute-force HIC over every pair of 8001 samples;
- ``sweep_hertz_large``: ``sweep.py --engine hertz --n 1000000`` as a user runs it (fresh
  process, CSV written), wall time and peak resident memory;
- ``sweep_mujoco``: 1000 MuJoCo drops, the per-drop loop the sweep used before
  (``engine.simulate`` + metrics per drop) against the batched rollout on 1 process x 1 or
  2 native threads and on 2 processes; rows compared;
- ``dask``: the same Hertz sweep through a local Dask ``distributed`` cluster of 2
  workers against 2 worker processes (when the optional extra is installed);
- ``run_all``: also ``--workers 1`` against the default 2, and the peak memory of each run.

``python tools/docs_tables.py bench`` (a developer tool) writes the table of this run's
``bench.json`` into docs/results.md (between the ``bench:start`` / ``bench:end`` markers).

Timings are medians on a possibly noisy machine: they are reported, never asserted.
"""
from __future__ import annotations

import argparse
import os
import platform
import re
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from hertz_head_drop import engines as engine_registry  # noqa: E402
from hertz_head_drop import io  # noqa: E402
from hertz_head_drop.compare.report import md_table  # noqa: E402
from hertz_head_drop.scenes.defaults import DEFAULT_TIMESTEP_S
from hertz_head_drop.scenes import G_MPS2, EngineSettings, registry  # noqa: E402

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
    from hertz_head_drop.compare.sweep import timed_sweep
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
    from hertz_head_drop.compare.sweep import population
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
    from hertz_head_drop.compare.sweep import ROW_METRICS, population, stream_sweep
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
    from hertz_head_drop.compare.sweep import stream_sweep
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


def _get(doc, section, pred=lambda r: True):
    rows = [r for r in doc["sections"].get(section, []) if "error" not in r and "skipped" not in r and pred(r)]
    return rows[0] if rows else None


def readme_table(doc: dict) -> str:
    """The Performance table of docs/results.md, from one benchmark record (missing sections say so)."""
    def fmt(v, spec):
        return "not measured" if v is None else format(v, spec)
    L = ["| what | measured | target |", "|---|---|---|"]
    full, full1, quick = (_get(doc, "run_all", lambda r, x=x: r["run"] == x) for x in ("full", "full, 1 worker", "quick"))
    if full or quick:
        L.append(f"| `run_all.py` full (2 workers / 1 worker) / `--quick` | "
                 f"{fmt(full and full['wall_s'], '.1f')} s / {fmt(full1 and full1['wall_s'], '.1f')} s / "
                 f"{fmt(quick and quick['wall_s'], '.1f')} s | <= {TARGETS['run_all_full_s']:g} s full |")
        peak = max(r.get("largest_process_peak_mib_so_far", 0) for r in doc["sections"]["run_all"] if "error" not in r)
        L.append(f"| `run_all.py` peak memory (largest process) | {peak:.0f} MiB | |")
    for g in (False, True):
        r = _get(doc, "hertz_fast", lambda r, g=g: r["contact_gravity"] == g)
        if r:
            L.append(f"| exact Hertz metrics incl. HIC15 per case, {'gravity during contact' if g else 'Eq. 1'} | "
                     f"{r['fast_per_case_us']:.2f} us vs {r['sampled_per_case_ms']:.1f} ms sampled "
                     f"({r['cost_ratio']:.0f} x); HIC15 vs brute force {r['hic15_vs_brute_force_8001_max_rel']:.1e} rel | "
                     f"<= {TARGETS['hertz_fast_per_case_us']:g} us, 1e-6 |")
    for r in doc["sections"].get("sweep_hertz_large", []):
        if "error" in r:
            continue
        L.append(f"| `sweep.py --engine hertz --n {r['n_drops']}`, {r['workers']} worker(s) | {r['wall_s']:.1f} s, "
                 f"peak {r['main_peak_mib']} MiB main + {r['largest_worker_peak_mib']} MiB per worker | "
                 f"< {TARGETS['sweep_hertz_1e6_s']:g} s, < 1 GiB |")
    loop = _get(doc, "sweep_mujoco", lambda r: r["method"].startswith("per-drop"))
    for r in doc["sections"].get("sweep_mujoco", []):
        if "error" in r or r["method"].startswith("per-drop"):
            continue
        L.append(f"| MuJoCo sweep, {loop['n']} drops, batched rollout {r['processes']} proc x {r['threads']} thread | "
                 f"{r['cpu_per_drop_ms']:.2f} ms CPU ({r['per_drop_ms']:.2f} ms wall) per drop vs "
                 f"{loop['cpu_per_drop_ms']:.2f} ms before: {r['cost_ratio_cpu']:.2f} x cheaper; rows identical: "
                 f"{r['rows_identical']} | >= {TARGETS['sweep_mujoco_cost_ratio']:g} x |")
    dk = _get(doc, "dask")
    if dk:
        L.append(f"| Hertz sweep of {dk['n_drops']} drops, Dask local cluster (2 workers, incl. start) vs 2 processes | "
                 f"{dk['dask_local_2_workers_wall_s']:.1f} s vs {dk['processes_2_wall_s']:.1f} s; CSV identical: "
                 f"{dk['csv_identical']} | |")
    pd_rows = [r for r in doc["sections"].get("per_drop", []) if "error" not in r]
    for eng in sorted({r["engine"] for r in pd_rows}):
        rs = [r["ratio"] for r in pd_rows if r["engine"] == eng]
        L.append(f"| one drop through the suite vs a bare engine loop, {eng} | {min(rs):.2f}-{max(rs):.2f} x | "
                 f"<= {TARGETS.get('per_drop_ratio_' + eng, float('nan')):g} x |")
    cal = [r for r in doc["sections"].get("calibration", []) if "error" not in r]
    for eng in sorted({r["engine"] for r in cal}):
        rs = [r for r in cal if r["engine"] == eng]
        L.append(f"| {eng} calibration (" + ", ".join(f"{r['subject']} {r['heights_m']} m" for r in rs) + ") | "
                 + " / ".join(f"{r['evaluations']} {r['unit']}, {r['wall_s']:.2f} s" for r in rs) + " | |")
    eu = [r for r in doc["sections"].get("hertz_vs_euler", []) if "error" not in r]
    if eu:
        L.append(f"| exact Hertz peaks vs the paper's explicit Euler at 1e-6 s | "
                 f"{min(r['exact_peaks_ms'] for r in eu):.3f} ms vs {min(r['euler_1e-6_ms'] for r in eu):.1f}-"
                 f"{max(r['euler_1e-6_ms'] for r in eu):.1f} ms; Euler errs up to "
                 f"{max(abs(r['euler_peak_err_pct']) for r in eu):.2f} % in peak | |")
    tests = _get(doc, "tests")
    if tests:
        L.append(f"| `pytest -q` (serial) | {tests['wall_s']:.0f} s | < 3 min |")
    L.append(f"| machine | {doc['machine'].get('cpu_count')} cores, Python {doc['machine'].get('python')}, "
             f"load average at start {doc.get('load_average', 'n/a')} | |")
    return "\n".join(L)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="Benchmark the suite on this machine (writes bench.json, bench.md).")
    ap.add_argument("--out", type=Path, default=ROOT / "results" / "bench")
    ap.add_argument("--smoke", action="store_true", help="tiny sizes, quick run_all only: checks the benchmark runs")
    ap.add_argument("--skip-run-all", action="store_true")
    ap.add_argument("--with-tests", action="store_true", help="also time the test suite (pytest -q)")
    io.add_verbose_flag(ap)
    a = ap.parse_args(argv)
    io.set_verbose(a.verbose)
    try:
        io.check_writable(a.out)
    except OSError as e:
        print(f"bench: error: {e}", file=sys.stderr)
        return 2
    sections = {}
    load0 = " ".join(f"{x:.1f}" for x in os.getloadavg())   # other processes on the machine skew timings
    t_all = time.perf_counter()
    plan = [("per_drop", lambda: bench_per_drop(3 if a.smoke else 15)),
            ("calibration", bench_calibration),
            ("hertz_vs_euler", lambda: bench_hertz_vs_euler(2 if a.smoke else 5)),
            ("sweep", lambda: bench_sweep((2, 6) if a.smoke else (10, 100, 1000))),
            ("hertz_fast", lambda: bench_hertz_fast(2000 if a.smoke else 100_000, 3 if a.smoke else 20)),
            ("sweep_hertz_large", lambda: bench_sweep_hertz_large(5000 if a.smoke else 1_000_000)),
            ("sweep_mujoco", lambda: bench_sweep_mujoco(20 if a.smoke else 1000)),
            ("dask", lambda: bench_dask(5000 if a.smoke else 200_000)),
            ("head_contact", lambda: bench_head_contact(1 if a.smoke else 5, full_section=not a.smoke))]
    if not a.skip_run_all:
        plan.insert(0, ("run_all", lambda: bench_run_all(quick_only=a.smoke)))
    if a.with_tests:
        plan.append(("tests", bench_tests))
    failed = []
    for name, fn in plan:
        print(f"[bench] {name} ...", file=sys.stderr, flush=True)
        try:
            sections[name] = fn()
        except Exception as e:  # one failing section never loses the others
            sections[name] = [{"error": f"{type(e).__name__}: {e}"}]
            failed.append(name)
    doc = {"machine": machine(), "targets": TARGETS, "smoke": a.smoke, "sections": sections, "load_average": load0,
           "bench_wall_s": round(time.perf_counter() - t_all, 1), "failed_sections": failed}
    md = ["# hertz-head-drop benchmark", "", f"Machine: {doc['machine']}", ""]
    for name, rows in sections.items():
        md += [f"## {name}", "", md_table(pd.DataFrame(rows), ".4g"), ""]
    table = readme_table(doc)
    md += ["## Performance table (docs/results.md)", "", table, ""]
    io.write_json(a.out / "bench.json", doc)
    io.write_text(a.out / "bench.md", "\n".join(md) + "\n")
    print("\n".join(md))
    print(f"bench: {doc['bench_wall_s']} s; wrote {a.out / 'bench.json'}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    from hertz_head_drop import io as _hhd_io
    sys.exit(_hhd_io.run_command(main))  # Ctrl-C: one line, exit 130
