"""The exact Hertz reference as an engine (``--engine hertz``).

The closed forms and histories are in :mod:`.reference` (re-exported here); the backend
builds :class:`HertzEngine` and has nothing to tune, export or patch: it *is* the law the
other engines are tuned to.
"""
from __future__ import annotations

from hertz_head_drop.engines.base import EngineBackend
from hertz_head_drop.engines.hertz.reference import (BETA_COMPLETE, G0_MPS2, PULSE_COEF, PULSE_COEF_ABRATE,  # noqa: F401
                                                     PULSE_COEF_MKV, HertzEngine, HertzPeaks, history,
                                                     history_gravity, max_compression, peaks, peaks_gravity,
                                                     pulse_and_compression)
from hertz_head_drop.engines.hertz.dissipative import (FORMULAS as DAMPING_FORMULAS,  # noqa: F401
                                                       DissipativeHertzEngine, alpha_for, exact_alpha,
                                                       published_alpha, solve as solve_dissipative)


__all__ = ["BETA_COMPLETE", "G0_MPS2", "PULSE_COEF", "PULSE_COEF_ABRATE", "PULSE_COEF_MKV", "HertzEngine",
           "HertzPeaks", "history", "history_gravity", "max_compression", "peaks", "peaks_gravity",
           "pulse_and_compression", "DAMPING_FORMULAS", "DissipativeHertzEngine", "alpha_for", "exact_alpha",
           "published_alpha", "solve_dissipative", "BACKEND"]


class HertzBackend(EngineBackend):
    name = "hertz"
    label = "exact Hertz"
    simulator = None
    roles = ("simulate",)

    def version(self) -> str:
        from importlib.metadata import version
        return version("scipy")

    def engine(self, contact_gravity: bool = True, n_samples: int = 2001, restitution: float | None = None,
               damping_formula: str = "exact") -> HertzEngine:
        return HertzEngine(contact_gravity=contact_gravity, n_samples=n_samples, restitution=restitution,
                           damping_formula=damping_formula)


BACKEND = HertzBackend()
