"""Engines: each takes a DropScene and returns a Trajectory.

``get_engine(name, **kw)`` builds one by registry name; engine modules are imported
lazily so that a missing optional simulator does not break the others.
"""
from __future__ import annotations

import importlib

from engines.base import Engine, EngineError, TimestepTooCoarseError, Trajectory

# registry name -> (module, class). Adding an engine = one module + one line here.
_REGISTRY: dict[str, tuple[str, str]] = {
    "hertz": ("engines.hertz", "HertzEngine"),
    "mujoco": ("engines.mujoco_drop", "MujocoEngine"),
    "pybullet": ("engines.pybullet_drop", "PybulletEngine"),
}


def engine_names() -> list[str]:
    return list(_REGISTRY)


def get_engine(name: str, **kwargs) -> Engine:
    try:
        module, cls = _REGISTRY[name]
    except KeyError:
        raise ValueError(f"unknown engine {name!r}; available: {', '.join(_REGISTRY)}") from None
    return getattr(importlib.import_module(module), cls)(**kwargs)


__all__ = ["Engine", "EngineError", "TimestepTooCoarseError", "Trajectory", "engine_names", "get_engine"]
