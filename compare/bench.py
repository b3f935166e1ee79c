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
import sys
from pathlib import Path

from hertz_head_drop import io
from hertz_head_drop.compare.bench_table import markdown, readme_table  # noqa: F401 (readme_table: tools/docs_tables.py)
from hertz_head_drop.compare.benchmark import ROOT, run_benchmark
from hertz_head_drop.errors import HHDError
from hertz_head_drop.flags import for_command_line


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
    except HHDError as e:
        print(f"bench: error: {for_command_line(str(e))}", file=sys.stderr)
        return 2
    doc = run_benchmark(a.smoke, a.skip_run_all, a.with_tests,
                        progress=lambda name: print(f"[bench] {name} ...", file=sys.stderr, flush=True))
    md = for_command_line(markdown(doc))
    io.write_json(a.out / "bench.json", doc)
    io.write_text(a.out / "bench.md", md + "\n")
    print(md)
    print(f"bench: {doc['bench_wall_s']} s; wrote {a.out / 'bench.json'}", file=sys.stderr)
    return 1 if doc["failed_sections"] else 0


if __name__ == "__main__":
    sys.exit(io.run_command(main))
