"""Population sweeps: many drops (heights x head moduli), on cores, threads or a cluster.

    python compare/sweep.py --n 1000000 --engine hertz --out sweep.csv
    python compare/sweep.py --n 10000 --engine mujoco --workers 2 --out sweep.csv
    python compare/sweep.py --n 1000000 --engine mujoco --dask tcp://scheduler:8786 --out sweep.csv

The population is deterministic: drop height log-uniform in [0.15, 2.0] m and head
modulus a factor in [0.75, 1.25] (the paper's +-25 % sensitivity range, Tables 3-4) of
each age group's E, from a fixed-seed generator, drop k drawn from the same place of the
stream for every ``--n`` (the first 5 drops of ``--n 8`` are the drops of ``--n 5``); the k of every head is re-derived from
its materials (Eq. 2: k = 4/3 E* sqrt(R), 1/E* = (1-nu_s^2)/E_s + (1-nu_h^2)/E_h).
Engines: ``hertz`` (the exact reference with gravity during contact, by the vectorised
closed forms of :mod:`engines.hertz.fast`) and every engine with a default simulator,
e.g. ``mujoco`` with the closed-form start map of each scene (uncalibrated; run_all is
where engines are tuned), through the engine's ``simulate_many`` (MuJoCo: many drops per
``mujoco.rollout`` call, on native threads).

Rows are computed in chunks of ``--chunk`` drops, on ``--workers`` processes or on a Dask
``distributed`` cluster (``--dask`` starts a local one, ``--dask tcp://HOST:PORT`` uses
an existing one), and streamed to the CSV in population order: the output does not depend
on how it was computed (tested), and memory stays bounded by a few chunks.
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

from hertz_head_drop import io
from hertz_head_drop.errors import HHDError
# the library, also reachable as compare.sweep's names (tests and tools import them from here)
from hertz_head_drop.compare.sweep_population import (CHUNK, COLUMNS, GROUPS, HEIGHT_RANGE_M, MODULUS_FACTOR_RANGE,  # noqa: F401
                                                ROW_METRICS, SweepError, chunk_rows, population, population_arrays,
                                                run_sweep, scenes_for, sweep_engines)
from hertz_head_drop.compare.sweeping import peak_rss_mib, stream_sweep, timed_sweep  # noqa: F401
from hertz_head_drop.flags import for_command_line


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--n", type=int, default=100)
    ap.add_argument("--engine", default="hertz", help="hertz (default) or an installed engine, e.g. mujoco")
    ap.add_argument("--workers", type=int, default=min(2, os.cpu_count() or 1),
                    help="worker processes (or Dask workers of a local cluster)")
    ap.add_argument("--threads", type=int, default=1, help="native simulator threads per worker (MuJoCo rollout)")
    ap.add_argument("--chunk", type=int, default=CHUNK, help=f"drops per task (default {CHUNK})")
    ap.add_argument("--dask", nargs="?", const=True, default=False, metavar="tcp://HOST:PORT",
                    help="run on Dask distributed: a local cluster, or the scheduler at this address")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=None, help="CSV path (default: print a summary only)")
    io.add_verbose_flag(ap)
    a = ap.parse_args(argv)
    io.set_verbose(a.verbose)
    try:
        if a.threads < 1:
            raise SweepError(f"sweep: threads = {a.threads}; use threads >= 1")
        if a.out is not None:
            io.check_writable(a.out.parent if str(a.out.parent) else Path("."))
        r = stream_sweep(a.n, a.engine, a.seed, a.workers, a.threads, a.out, a.dask, a.chunk)
    except HHDError as e:
        print(f"sweep: error: {for_command_line(str(e))}", file=sys.stderr)
        return 2
    print(r["summary"].to_string())
    how = f"Dask ({a.dask if isinstance(a.dask, str) else 'local cluster'})" if a.dask is not False \
        else f"{a.workers} worker(s)"
    print(f"{r['rows']} drops with {a.engine} on {how} in {r['wall_s']:.2f} s; peak memory "
          f"{r['peak_rss_mib']['self']:.0f} MiB (largest child process {r['peak_rss_mib']['largest_child']:.0f} MiB)"
          + (f"; {r['failed']} drop(s) failed (NaN rows)" if r["failed"] else "")
          + (f"; wrote {a.out}" if a.out else ""))
    return 0


if __name__ == "__main__":
    sys.exit(io.run_command(main))  # Ctrl-C: one line, exit 130
