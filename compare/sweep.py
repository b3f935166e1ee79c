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
import resource
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace
from pathlib import Path


import numpy as np  # noqa: E402
import pandas as pd  # noqa: E402

from hertz_head_drop.scenes import G_MPS2, EngineSettings, registry  # noqa: E402

GROUPS = ("neonate", "5mo", "9mo", "11mo")
HEIGHT_RANGE_M = (0.15, 2.0)
MODULUS_FACTOR_RANGE = (0.75, 1.25)
ROW_METRICS = ("peak_accel_g", "pulse_width_ms", "max_compression_mm", "hic15")
COLUMNS = ("case", "engine", "head", "height_m", "modulus_Pa") + ROW_METRICS
CHUNK = 20_000            # drops per task: a few MB of rows, and enough tasks to balance 2 workers
FLOAT_FORMAT = "%.10g"    # as hertz_head_drop.io.write_csv


def sweep_engines() -> list[str]:
    """``hertz`` and every installed engine that builds a default simulator."""
    from hertz_head_drop import engines
    return ["hertz"] + [b.name for b in engines.backends(available_only=True)
                        if b.name != "hertz" and b.offers("engine")]


def population_arrays(n: int, seed: int = 0) -> dict[str, np.ndarray]:
    """The drawn population: height_m, modulus factor and group index of each drop."""
    if n < 1:
        raise ValueError(f"sweep: n = {n} drops; use n >= 1")
    # drop k takes draws 3k, 3k+1, 3k+2 of one stream (rows of an (n, 3) block, C order), so drop
    # k is the same head at the same height for every n: the population is prefix-stable in n
    u = np.random.default_rng(seed).random((n, 3))
    lo, hi = np.log(HEIGHT_RANGE_M)
    heights = np.exp(lo + (hi - lo) * u[:, 0])                       # log-uniform
    f_lo, f_hi = MODULUS_FACTOR_RANGE
    factors = f_lo + (f_hi - f_lo) * u[:, 1]
    groups = np.minimum((u[:, 2] * len(GROUPS)).astype(np.int64), len(GROUPS) - 1)
    return {"height_m": heights, "factor": factors, "group": groups}


def _case_names(start: int, stop: int) -> list[str]:
    return [f"sweep{i:05d}" for i in range(start, stop)]


def _part(pop: dict, start: int, stop: int) -> dict:
    """Drops start..stop-1 of a population (copies: a task carries only its own rows)."""
    return {k: v[start:stop].copy() for k, v in pop.items()}


def scenes_for(part: dict, start: int, surface: str = "aluminium", timestep_s: float = 1e-4) -> list:
    """DropScenes of the drops of ``part``, the first being drop number ``start``."""
    settings = EngineSettings(timestep_s=timestep_s)
    out = []
    for j in range(len(part["group"])):
        base = registry.subject(GROUPS[int(part["group"][j])])
        head = replace(base, modulus_Pa=base.modulus_Pa * float(part["factor"][j]), stiffness_N_per_m1p5=None)
        s = registry.drop(GROUPS[int(part["group"][j])], surface, float(part["height_m"][j]), settings=settings,
                          name=f"sweep{start + j:05d}")
        out.append(replace(s, head=head))
    return out


def population(n: int, seed: int = 0, surface: str = "aluminium", timestep_s: float = 1e-4) -> list:
    """``n`` drop scenes (see module docstring); the same n and seed give the same scenes."""
    return scenes_for(population_arrays(n, seed), 0, surface, timestep_s)


def _hertz_frame(names, heads, m, k, v0, g, heights, moduli) -> pd.DataFrame:
    from hertz_head_drop.engines.hertz.fast import hertz_metrics
    r = hertz_metrics(m, k, v0, g)
    return pd.DataFrame({"case": names, "engine": "hertz", "head": heads, "height_m": heights, "modulus_Pa": moduli,
                         **{q: r[q] for q in ROW_METRICS}}, columns=list(COLUMNS))


def _hertz_chunk(part: dict, start: int, surface: str) -> pd.DataFrame:
    """Rows of ``part`` by the vectorised exact Hertz metrics (no scene objects)."""
    surf = registry.surface(surface)
    heads = [registry.subject(g) for g in GROUPS]
    gi = part["group"]
    stop = start + len(gi)
    sel = lambda attr: np.array([getattr(h, attr) for h in heads])[gi]
    E = sel("modulus_Pa") * part["factor"]
    nu, R, m = sel("poisson"), sel("radius_m"), sel("mass_kg")
    e_star = 1.0 / ((1 - surf.poisson ** 2) / surf.modulus_Pa + (1 - nu ** 2) / E)   # Eq. 2a
    r_star = 1.0 / (1.0 / R + 1.0 / surf.radius_m)                                    # Eq. 2b
    k = 4.0 / 3.0 * e_star * np.sqrt(r_star)                                          # Eq. 2
    h = part["height_m"]
    g = G_MPS2   # registry.drop scenes use the default gravity, in flight and in contact
    return _hertz_frame(_case_names(start, stop), np.array([hd.name for hd in heads])[gi], m, k,
                        np.sqrt(2 * g * h), g, h, E)


def _engine_frame(engine: str, scenes: list, nthread: int = 1) -> pd.DataFrame:
    from hertz_head_drop import engines
    from hertz_head_drop.engines.metrics import metrics
    trs = engines.backend(engine).simulate_many(scenes, nthread=nthread, until_rebound=True)
    rows = []
    for s, tr in zip(scenes, trs):
        m = metrics(tr) if not isinstance(tr, Exception) else {q: np.nan for q in ROW_METRICS}
        rows.append({"case": s.name, "engine": engine, "head": s.head.name, "height_m": s.drop_height_m,
                     "modulus_Pa": s.head.modulus_Pa, **{q: m[q] for q in ROW_METRICS}})
    return pd.DataFrame(rows, columns=list(COLUMNS))


def chunk_rows(engine: str, part: dict, start: int, surface: str = "aluminium",
               timestep_s: float = 1e-4, nthread: int = 1) -> pd.DataFrame:
    """The rows of the drops of ``part`` (numbered from ``start``): one task of a sweep, on any worker."""
    if engine == "hertz":
        return _hertz_chunk(part, start, surface)
    return _engine_frame(engine, scenes_for(part, start, surface, timestep_s), nthread)


def _chunk_csv(*task) -> tuple[bytes, pd.DataFrame, int]:
    """(CSV text without header, per-metric count/sum/min/max, rows) of one task: formatted on
    the worker, so that the process writing the file only concatenates bytes."""
    df = chunk_rows(*task)
    return (df.to_csv(index=False, header=False, float_format=FLOAT_FORMAT).encode("utf-8"),
            df[list(ROW_METRICS)].agg(["count", "sum", "min", "max"]), len(df))


def _scenes_frame(engine: str, scenes: list, nthread: int) -> pd.DataFrame:
    if engine == "hertz":
        return _hertz_frame([s.name for s in scenes], [s.head.name for s in scenes],
                            np.array([s.mass_kg for s in scenes]), np.array([s.stiffness_N_per_m1p5 for s in scenes]),
                            np.array([s.v0_mps for s in scenes]), np.array([s.gravity_mps2 for s in scenes]),
                            np.array([s.drop_height_m for s in scenes]), np.array([s.head.modulus_Pa for s in scenes]))
    return _engine_frame(engine, scenes, nthread)


def _check(engine: str, workers: int) -> None:
    valid = sweep_engines()
    if engine not in valid:
        raise ValueError(f"sweep: engine {engine!r}; use one of {', '.join(valid)}")
    if workers < 1:
        raise ValueError(f"sweep: workers = {workers}; use workers >= 1")


def run_sweep(scenes: list, engine: str = "hertz", workers: int = 1, nthread: int = 1) -> pd.DataFrame:
    """Metrics of every scene (one row each, in order) on ``workers`` processes."""
    _check(engine, workers)
    if workers == 1 or len(scenes) < 2:
        return _scenes_frame(engine, scenes, nthread)
    chunks = [list(c) for c in np.array_split(np.array(scenes, dtype=object), workers) if len(c)]
    with ProcessPoolExecutor(max_workers=workers) as ex:
        parts = list(ex.map(_scenes_frame, [engine] * len(chunks), chunks, [nthread] * len(chunks)))
    return pd.concat(parts, ignore_index=True)


# --- streaming runner: processes or a Dask cluster ------------------------------------------------------
class _Serial:
    def map_ordered(self, fn, tasks):
        for t in tasks:
            yield fn(*t)

    def close(self):
        pass


class _Windowed:
    """Results in task order, with at most ``window`` tasks in flight (bounded memory)."""

    window = 1

    def submit(self, fn, *args):  # pragma: no cover - overridden
        raise NotImplementedError

    def map_ordered(self, fn, tasks):
        pending = []
        for t in tasks:
            pending.append(self.submit(fn, *t))
            if len(pending) >= self.window:
                yield pending.pop(0).result()
        for f in pending:
            yield f.result()


class _Processes(_Windowed):
    def __init__(self, workers: int):
        self.ex = ProcessPoolExecutor(max_workers=workers)
        self.window = 2 * workers   # at most 2 x workers chunks held in memory

    def submit(self, fn, *args):
        return self.ex.submit(fn, *args)

    def close(self):
        self.ex.shutdown()


class _Dask(_Windowed):
    """Dask ``distributed``: a LocalCluster (address None) or an existing scheduler."""

    def __init__(self, address: str | None, workers: int):
        try:
            from distributed import Client, LocalCluster
        except ImportError:
            raise ValueError('sweep: --dask needs the optional extra; install it with pip install '
                             '"hertz-head-drop[dask]" (or pip install "dask[distributed]")') from None
        self.cluster = None
        if address in (None, "", "local"):
            self.cluster = LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                                        dashboard_address=None)
            self.client = Client(self.cluster)
        else:
            try:
                self.client = Client(address, timeout="20s")
            except (OSError, TimeoutError, ValueError) as e:
                raise ValueError(f"sweep: cannot reach the Dask scheduler at {address!r} ({type(e).__name__}: {e}); "
                                 "start one with `dask scheduler` or use --dask alone for a local cluster") from None
        self.window = 4 * max(1, len(self.client.scheduler_info().get("workers", {})) or workers)

    def submit(self, fn, *args):
        return self.client.submit(fn, *args, pure=False)

    def close(self):
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def stream_sweep(n: int, engine: str = "hertz", seed: int = 0, workers: int = 1, nthread: int = 1,
                 out: Path | None = None, dask: str | None | bool = False, chunk: int = CHUNK,
                 keep: bool = False) -> dict:
    """Run a sweep of ``n`` drops chunk by chunk; write the CSV (atomically) when ``out``.

    Returns counts, wall time, the peak resident memory of this process and of its
    largest child (MiB), a summary frame, and the rows themselves when ``keep``.
    """
    _check(engine, workers)
    if chunk < 1:
        raise ValueError(f"sweep: chunk = {chunk}; use chunk >= 1")
    pop = population_arrays(n, seed)
    tasks = ((engine, _part(pop, a, a + chunk), a, "aluminium", 1e-4, nthread) for a in range(0, n, chunk))
    t0 = time.perf_counter()
    runner = _Dask(None if dask is True else dask, workers) if dask is not False else \
        (_Processes(workers) if workers > 1 and n > chunk else _Serial())
    kept, stats, n_rows = [], [], 0
    try:
        fn = chunk_rows if keep else _chunk_csv
        header = (",".join(COLUMNS) + "\n").encode("utf-8")

        def parts():
            nonlocal n_rows
            for res in runner.map_ordered(fn, tasks):
                if keep:
                    kept.append(res)
                    res = (res.to_csv(index=False, header=False, float_format=FLOAT_FORMAT).encode("utf-8"),
                           res[list(ROW_METRICS)].agg(["count", "sum", "min", "max"]), len(res))
                text, st, rows = res
                n_rows += rows
                stats.append(st)
                yield text
        if out is not None:
            from hertz_head_drop import io

            def write(f):
                f.write(header)
                for text in parts():
                    f.write(text)
            io._atomic(Path(out), write)   # streamed into the temporary sibling, renamed when complete
        else:
            for _ in parts():
                pass
    finally:
        runner.close()
    wall = time.perf_counter() - t0
    s = pd.concat(stats, keys=range(len(stats)))
    summary = pd.DataFrame({"mean": s.xs("sum", level=1).sum() / s.xs("count", level=1).sum(),
                            "min": s.xs("min", level=1).min(), "max": s.xs("max", level=1).max()})
    n_failed = n_rows - int(s.xs("count", level=1)["peak_accel_g"].sum())
    return {"n_drops": n, "rows": n_rows, "failed": n_failed, "engine": engine, "wall_s": wall,
            "peak_rss_mib": peak_rss_mib(), "summary": summary,
            "frame": pd.concat(kept, ignore_index=True) if keep else None}


def peak_rss_mib() -> dict:
    """Peak resident set size (MiB) of this process and of its largest finished child."""
    self_kb = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    child_kb = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return {"self": round(self_kb / 1024, 1), "largest_child": round(child_kb / 1024, 1)}


def timed_sweep(n: int, engine: str, workers: int, seed: int = 0, nthread: int = 1) -> dict:
    """Wall and CPU time of one sweep; ``cores_used`` = CPU time / wall (children included)."""
    t0, c0 = time.perf_counter(), os.times()
    r = stream_sweep(n, engine, seed, workers, nthread, chunk=max(1, -(-n // (2 * workers))) if workers > 1 else n)
    wall = time.perf_counter() - t0
    c1 = os.times()
    cpu = (c1.user - c0.user) + (c1.system - c0.system) + (c1.children_user - c0.children_user) \
        + (c1.children_system - c0.children_system)
    return {"n_drops": n, "engine": engine, "workers": workers, "threads": nthread, "wall_s": wall, "cpu_s": cpu,
            "cores_used": cpu / wall if wall > 0 else float("nan"), "per_drop_ms": wall / n * 1e3,
            "cpu_per_drop_ms": cpu / n * 1e3, "rows": r["rows"]}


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
    from hertz_head_drop import io as _io
    _io.add_verbose_flag(ap)
    a = ap.parse_args(argv)
    _io.set_verbose(a.verbose)
    try:
        if a.threads < 1:
            raise ValueError(f"sweep: threads = {a.threads}; use threads >= 1")
        if a.out is not None:
            from hertz_head_drop import io
            io.check_writable(a.out.parent if str(a.out.parent) else Path("."))
        # through the package module, so that tasks pickle by reference (Dask workers import it)
        from hertz_head_drop.compare import sweep as pkg
        r = pkg.stream_sweep(a.n, a.engine, a.seed, a.workers, a.threads, a.out, a.dask, a.chunk)
    except (ValueError, OSError) as e:
        print(f"sweep: error: {e}", file=sys.stderr)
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
    from hertz_head_drop import io as _hhd_io
    sys.exit(_hhd_io.run_command(main))  # Ctrl-C: one line, exit 130
