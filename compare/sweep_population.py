"""The sweep's population and its rows: which drops a sweep of ``n`` makes, and the metrics of each.

The population is deterministic: drop height log-uniform in [0.15, 2.0] m and head modulus a
factor in [0.75, 1.25] (the paper's +-25 % sensitivity range, Tables 3-4) of each age group's E,
from a fixed-seed generator, drop k drawn from the same place of the stream for every ``n`` (the
first 5 drops of ``n = 8`` are the drops of ``n = 5``); the k of every head is re-derived from its
materials (Eq. 2: k = 4/3 E* sqrt(R), 1/E* = (1-nu_s^2)/E_s + (1-nu_h^2)/E_h). The rows of
``hertz`` are the vectorised exact closed forms (:mod:`engines.hertz.fast`); any other engine's
come from its ``simulate_many``. :mod:`compare.sweeping` runs them chunk by chunk.
"""
from __future__ import annotations

from concurrent.futures import ProcessPoolExecutor
from dataclasses import replace

import numpy as np
import pandas as pd

from hertz_head_drop.errors import HHDError
from hertz_head_drop.scenes import G_MPS2, EngineSettings, registry
from hertz_head_drop.scenes.defaults import DEFAULT_TIMESTEP_S


class SweepError(HHDError, ValueError):
    """A bad sweep setting (size, workers, chunk, engine, a Dask cluster that cannot be reached)."""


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
        raise SweepError(f"sweep: n = {n} drops; use n >= 1")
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


def scenes_for(part: dict, start: int, surface: str = "aluminium", timestep_s: float = DEFAULT_TIMESTEP_S) -> list:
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


def population(n: int, seed: int = 0, surface: str = "aluminium", timestep_s: float = DEFAULT_TIMESTEP_S) -> list:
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
               timestep_s: float = DEFAULT_TIMESTEP_S, nthread: int = 1) -> pd.DataFrame:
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
        raise SweepError(f"sweep: engine {engine!r}; use one of {', '.join(valid)}")
    if workers < 1:
        raise SweepError(f"sweep: workers = {workers}; use workers >= 1")


def run_sweep(scenes: list, engine: str = "hertz", workers: int = 1, nthread: int = 1) -> pd.DataFrame:
    """Metrics of every scene (one row each, in order) on ``workers`` processes."""
    _check(engine, workers)
    if workers == 1 or len(scenes) < 2:
        return _scenes_frame(engine, scenes, nthread)
    chunks = [list(c) for c in np.array_split(np.array(scenes, dtype=object), workers) if len(c)]
    with ProcessPoolExecutor(max_workers=workers) as ex:
        parts = list(ex.map(_scenes_frame, [engine] * len(chunks), chunks, [nthread] * len(chunks)))
    return pd.concat(parts, ignore_index=True)
