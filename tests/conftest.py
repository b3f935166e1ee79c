"""Shared fixtures."""
from __future__ import annotations

import pytest

from hertz_head_drop import engines
from hertz_head_drop.engines.base import EngineBackend


class _FakeBackend(EngineBackend):
    """An engine defined by one tuning function: (scenes, timestep_s) -> (engine, params)."""

    roles = ("simulate", "tune")

    def __init__(self, name, tune):
        self.name, self.runs, self._tune = name, (name,), tune

    def tune(self, run, scenes, timestep_s, restitution=None, damping_formula="exact", alpha_mode="per_speed"):
        return self._tune(scenes, timestep_s)


@pytest.fixture
def fake_engine(monkeypatch):
    """``fake_engine(name, tune)`` registers an engine for this test only (one registry entry,
    as a new engine folder would add)."""
    def register(name, tune):
        monkeypatch.setitem(engines.REGISTRY, name, _FakeBackend(name, tune))
    return register

