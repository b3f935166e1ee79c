"""The common trajectory record and the engine interface.

Every engine takes a :class:`scenes.DropScene` and returns a :class:`Trajectory`
(``engine.simulate(scene)``); adding an engine is adding one module that defines a
class with ``name`` and ``simulate`` and registering it in :mod:`engines`.

Sign convention (all engines): ``x_m`` is the head's compression (penetration into
the surface, > 0 in contact, < 0 is the gap before touchdown or after rebound);
``v_mps = dx/dt`` (> 0 while compressing); ``force_N`` is the surface's normal contact
force on the head (>= 0); ``a_mps2 = force_N / mass_kg`` is what a head-mounted
accelerometer reads (contact force only, gravity excluded). ``t_s`` is time since
first contact (negative before it).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Protocol, runtime_checkable

import numpy as np

from scenes import DropScene


MIN_STEPS_PER_PULSE = 20        # fewer time steps than this cannot resolve a Hertz impact pulse
STEPS_AFTER_REBOUND = 10        # steps a drop keeps running once the head has left the plane


class EngineError(RuntimeError):
    """An engine could not produce a valid trajectory (NaN, tunnelling, no contact...)."""


class TimestepTooCoarseError(EngineError, ValueError):
    """The timestep cannot resolve the impact pulse."""


@dataclass(frozen=True)
class Trajectory:
    """One drop's time history (SI), plus provenance.

    Attributes
    ----------
    t_s, x_m, v_mps, a_mps2, force_N : 1-D float arrays of equal length.
    mass_kg : head mass used for a = F/m.
    engine : engine name ("hertz", "hertz_gravity", "mujoco", "pybullet", ...).
    scene : name of the scene simulated.
    contact_gravity : whether gravity acted during contact.
    info : engine-specific facts (parameters used, exact peaks, counts, versions).
    """

    t_s: np.ndarray
    x_m: np.ndarray
    v_mps: np.ndarray
    a_mps2: np.ndarray
    force_N: np.ndarray
    mass_kg: float
    engine: str
    scene: str
    contact_gravity: bool
    info: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n = len(self.t_s)
        for name in ("x_m", "v_mps", "a_mps2", "force_N"):
            arr = getattr(self, name)
            if len(arr) != n:
                raise EngineError(f"Trajectory.{name} has {len(arr)} samples, t_s has {n}")
        if n < 3:
            raise EngineError(f"Trajectory from {self.engine!r} for {self.scene!r} has only {n} samples")
        for name in ("t_s", "x_m", "v_mps", "a_mps2", "force_N"):
            if not np.all(np.isfinite(getattr(self, name))):
                raise EngineError(
                    f"engine {self.engine!r} returned non-finite {name} for scene {self.scene!r}; "
                    "reduce the timestep or check the contact parameters")


@runtime_checkable
class Engine(Protocol):
    """What every engine provides."""

    name: str

    def simulate(self, scene: DropScene) -> Trajectory:  # pragma: no cover - protocol
        ...
