"""The benchmark's tables: the Performance table of docs/results.md and bench.md, from one
benchmark record (:func:`compare.benchmark.run_benchmark`; missing sections say so)."""
from __future__ import annotations

import pandas as pd

from hertz_head_drop.compare.benchmark import TARGETS
from hertz_head_drop.compare.report import md_table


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
        L.append(f"| `run_all.py` full (2 workers / 1 worker) / `quick=True` | "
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


def markdown(doc: dict) -> str:
    """bench.md: every section's rows as a table, then the Performance table."""
    md = ["# hertz-head-drop benchmark", "", f"Machine: {doc['machine']}", ""]
    for name, rows in doc["sections"].items():
        md += [f"## {name}", "", md_table(pd.DataFrame(rows), ".4g"), ""]
    md += ["## Performance table (docs/results.md)", "", readme_table(doc), ""]
    return "\n".join(md)
