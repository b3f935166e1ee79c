"""Running a sweep: its rows computed chunk by chunk on this process, on worker processes or on
a Dask ``distributed`` cluster, and streamed to the CSV in population order (the output does not
depend on how it was computed; memory stays bounded by a few chunks). The population and the rows
are :mod:`compare.sweep_population`'s; the command is compare/sweep.py.
"""
from __future__ import annotations

import os
import resource
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import pandas as pd

from hertz_head_drop.compare.sweep_population import (CHUNK, COLUMNS, FLOAT_FORMAT, ROW_METRICS, SweepError, _check,
                                                _chunk_csv, _part, chunk_rows, population_arrays)
from hertz_head_drop.scenes.defaults import DEFAULT_TIMESTEP_S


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
            raise SweepError('sweep: dask=True needs the optional extra; install it with pip install '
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
                raise SweepError(f"sweep: cannot reach the Dask scheduler at {address!r} ({type(e).__name__}: {e}); "
                                 "start one with `dask scheduler` or use dask=True alone for a local cluster") from None
        self.window = 4 * max(1, len(self.client.scheduler_info().get("workers", {})) or workers)

    def submit(self, fn, *args):
        return self.client.submit(fn, *args, pure=False)

    def close(self):
        self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def stream_sweep(n: int, engine: str = "hertz", seed: int = 0, workers: int = 1, nthread: int = 1,
                 out: Path | None = None, dask: str | None | bool = False, chunk: int = CHUNK,
                 keep: bool = False) -> "SweepResult":
    """Run a sweep of ``n`` drops chunk by chunk; write the CSV (atomically) when ``out``.

    Returns counts, wall time, the peak resident memory of this process and of its
    largest child (MiB), a summary frame, and the rows themselves when ``keep``.
    """
    _check(engine, workers)
    if chunk < 1:
        raise SweepError(f"sweep: chunk = {chunk}; use chunk >= 1")
    pop = population_arrays(n, seed)
    tasks = ((engine, _part(pop, a, a + chunk), a, "aluminium", DEFAULT_TIMESTEP_S, nthread) for a in range(0, n, chunk))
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
    return SweepResult({"n_drops": n, "rows": n_rows, "failed": n_failed, "engine": engine, "wall_s": wall,
                        "peak_rss_mib": peak_rss_mib(), "summary": summary,
                        "frame": pd.concat(kept, ignore_index=True) if keep else None})


class SweepResult(dict):
    """What a sweep returns (rule 4 of docs/architecture.md): the counts, wall time (s), peak
    memory (MiB), the summary frame (and the rows when ``keep``), with the result object's names
    of the API's other jobs; still the dict the command reads."""

    @property
    def success(self) -> bool:
        """Every drop gave a row of numbers (no NaN row)."""
        return self["failed"] == 0 and self["rows"] == self["n_drops"]

    @property
    def status(self) -> str:
        return "complete" if self.success else "some drops failed"

    @property
    def message(self) -> str:
        return f"{self['rows']} drops with {self['engine']}" + (f", {self['failed']} failed (NaN rows)"
                                                               if self["failed"] else "")

    @property
    def params(self) -> dict:
        return {"n_drops": self["n_drops"], "engine": self["engine"]}

    @property
    def achieved(self) -> dict:
        return {"rows": self["rows"], "failed": self["failed"], "summary": self["summary"]}

    def to_dict(self) -> dict:
        """JSON-ready: the summary frame as {metric: {mean, min, max}}, without the rows."""
        d = {k: v for k, v in self.items() if k not in ("summary", "frame")}
        return {**d, "summary": self["summary"].to_dict(orient="index")}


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
