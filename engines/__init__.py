"""Engines: the registry of engine folders and the common interfaces.

Each engine is one folder ``engines/<name>/`` exporting ``BACKEND``, an
:class:`~hertz_head_drop.engines.base.EngineBackend`. The rest of the suite reaches an
engine only through :func:`backend` / :func:`get_engine` and never imports a simulator
itself. Engine folders are imported lazily, so that a missing simulator does not break
the others.
"""
from __future__ import annotations

import importlib

from hertz_head_drop.engines.base import (Engine, EngineBackend, EngineError, EngineUnavailable, NotSupported,
                                          TargetsReport, TimestepTooCoarseError, Trajectory, UnknownEngineError)

# registry name -> engine folder. Adding an engine = one folder + one line here. A value may
# also be an EngineBackend instance (an engine defined at run time: tests, plug-ins).
REGISTRY: dict[str, str | EngineBackend] = {
    "hertz": "hertz_head_drop.engines.hertz",
    "mujoco": "hertz_head_drop.engines.mujoco",
    "pybullet": "hertz_head_drop.engines.pybullet",
    "opensim": "hertz_head_drop.engines.opensim",
}


def engine_names() -> list[str]:
    return list(REGISTRY)


def backend(name: str) -> EngineBackend:
    """The :class:`EngineBackend` of engine ``name``, or of the engine providing run ``name``."""
    if name not in REGISTRY:
        for eng in REGISTRY:
            b = backend(eng)
            if name in b.runs:
                return b
        raise UnknownEngineError(f"unknown engine {name!r}; available: {', '.join(run_names())}")
    where = REGISTRY[name]
    return where if isinstance(where, EngineBackend) else importlib.import_module(where).BACKEND


def backends(available_only: bool = False) -> list[EngineBackend]:
    out = [backend(n) for n in REGISTRY]
    return [b for b in out if b.available()] if available_only else out


def run_names() -> list[str]:
    """Every run name an engine provides: the engines and their tuned variants, registry order."""
    out: list[str] = []
    for n in REGISTRY:
        for r in (n,) + tuple(backend(n).runs):
            if r not in out:
                out.append(r)
    return out


def get_engine(name: str, **kwargs) -> Engine:
    """A configured :class:`Engine` of engine ``name`` (its own keyword arguments)."""
    return backend(name).engine(**kwargs)


def example_model(name: str):
    """Path of a third-party model file shipped with an engine's package (e.g.
    ``humanoid_urdf``, ``humanoid_mjcf`` from pybullet_data), to try check_model on."""
    found = {}
    for b in backends(available_only=True):
        found.update(b.example_models())
    if name not in found:
        raise UnknownEngineError(f"unknown example model {name!r}; available: {', '.join(found) or '(none installed)'}")
    return found[name]


__all__ = ["example_model", "Engine", "EngineBackend", "EngineError", "EngineUnavailable", "NotSupported", "REGISTRY", "TargetsReport",
           "TimestepTooCoarseError", "Trajectory", "UnknownEngineError", "backend", "backends", "engine_names", "get_engine", "run_names"]
