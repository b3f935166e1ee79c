"""The record of a MuJoCo calibration against Hertz (``engines.mujoco.fit.calibrate`` returns it;
``export`` writes it): the parameters by their MuJoCo names, the settings they hold at, the
achieved errors and the fit's own bookkeeping. SI units; errors in percent."""
from __future__ import annotations

import json
from dataclasses import asdict, dataclass
from typing import Any

import mujoco

from hertz_head_drop.engines.metrics import worst_err_pct


@dataclass
class MujocoCalibration:
    """Result of a MuJoCo calibration against Hertz (with gravity during contact)."""

    subject: str
    solref: tuple
    solimp: tuple
    mass_kg: float
    radius_m: float
    stiffness_N_per_m1p5: float
    timestep_s: float
    integrator: str
    solver: str
    cone: str
    condim: int
    heights_m: list
    mode: str
    rollouts: int
    simulations: int
    wall_s: float
    converged: bool
    achieved: list
    tol_pct: float
    optimizer_status: int = 0
    message: str = ""
    start_solref: tuple = ()
    start_solimp: tuple = ()
    restitution: dict | None = None
    mujoco_version: str = mujoco.__version__
    surface: str = "aluminium"

    def params(self) -> dict[str, Any]:
        """Engine parameters by their MuJoCo names."""
        return {"solref": [float(v) for v in self.solref], "solimp": [float(v) for v in self.solimp],
                "condim": int(self.condim), "cone": self.cone, "integrator": self.integrator,
                "solver": self.solver, "timestep": float(self.timestep_s), "priority": 1}

    def params_for_mass(self, mass_kg: float) -> dict[str, Any]:
        """solref for a body of another (effective) mass with the same contact force:
        F = m (d/dmax)^2 S x  =>  S' = S m / m' (and D' = D m / m')."""
        f = self.mass_kg / float(mass_kg)
        p = self.params()
        p["solref"] = [self.solref[0] * f, self.solref[1] * f]
        p["mass_kg"] = float(mass_kg)
        return p

    def worst_err_pct(self) -> float:
        return worst_err_pct(self.achieved)

    def to_dict(self) -> dict[str, Any]:
        d = asdict(self)
        d["solref"], d["solimp"] = list(self.solref), list(self.solimp)
        d["start_solref"], d["start_solimp"] = list(self.start_solref), list(self.start_solimp)
        return d

    def to_json(self, **kw) -> str:
        return json.dumps(self.to_dict(), indent=kw.pop("indent", 2), **kw)
