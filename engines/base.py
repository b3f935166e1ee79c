"""The common trajectory record and the two interfaces every engine folder implements.

* :class:`Engine`: one configured simulator; ``engine.simulate(scene)`` takes a
  :class:`scenes.DropScene` and returns a :class:`Trajectory`.
* :class:`EngineBackend`: everything the suite asks of one engine (its folder
  ``engines/<name>/`` exports one instance as ``BACKEND``): build an engine, tune its
  contact to a scene's Hertz law, export the tuned parameters, read them back, isolate
  and drop the head of a user's model, patch a user's model. Outside its folder no module
  imports the simulator or branches on the engine's name; adding an engine is adding one
  folder plus one line in :data:`engines.REGISTRY`.

Sign convention (all engines): ``x_m`` is the head's compression (penetration into
the surface, > 0 in contact, < 0 is the gap before touchdown or after rebound);
``v_mps = dx/dt`` (> 0 while compressing); ``force_N`` is the surface's normal contact
force on the head (>= 0); ``a_mps2 = force_N / mass_kg`` is what a head-mounted
accelerometer reads (contact force only, gravity excluded). ``t_s`` is time since
first contact (negative before it).
"""
from __future__ import annotations

import re

from dataclasses import dataclass, field
import functools
import importlib.util
import math
from typing import Any, Callable, Protocol, Sequence, runtime_checkable

import numpy as np

from hertz_head_drop.errors import HHDError
from hertz_head_drop.scenes import DropScene

GAP_M = 1e-3                    # start gap between the head and the plane in the engine scenes, m

MIN_STEPS_PER_PULSE = 20        # fewer time steps than this cannot resolve a Hertz impact pulse
STEPS_AFTER_REBOUND = 10        # steps a drop keeps running once the head has left the plane


class EngineError(HHDError, RuntimeError):
    """An engine could not produce a valid trajectory (NaN, tunnelling, no contact...)."""


class TimestepTooCoarseError(EngineError, ValueError):
    """The timestep cannot resolve the impact pulse."""

    def for_command_line(self, flag: str = "--timestep") -> str:
        """The message with its fix worded for a command line (``--timestep DT``) instead of
        the API's ``EngineSettings(timestep_s=...)``."""
        msg = str(self)
        m = re.search(r"timestep_s <= ?([0-9][0-9.eE+-]*[0-9])", msg)
        head = msg.split(" Fix:")[0]
        limit = f"{flag} {m.group(1)} or less (e.g. {flag} 1e-4)" if m else f"a smaller {flag} (e.g. {flag} 1e-4)"
        return f"{head} Fix: use {limit}."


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


def require_steps(pulse_s: float, timestep_s: float, who: str, what: str, fix: str | None = None) -> None:
    """The timestep-resolution rule, in one place (issue 24, rule 2): raise
    :class:`TimestepTooCoarseError` when ``pulse_s / timestep_s < MIN_STEPS_PER_PULSE``.

    ``who`` starts the message (the caller: "mujoco", "check_model"), ``what`` names the pulse
    ("scene 'x'", "at 0.3 m"); ``fix`` replaces the default fix sentence (worded for the API:
    ``EngineSettings(timestep_s <= LIMIT)``); the limit is ``pulse_s / MIN_STEPS_PER_PULSE``.
    """
    steps = pulse_s / timestep_s
    if steps < MIN_STEPS_PER_PULSE:
        limit = pulse_s / MIN_STEPS_PER_PULSE
        raise TimestepTooCoarseError(
            f"{who}: timestep {timestep_s:.3g} s gives only {steps:.1f} steps over the analytic Hertz pulse width "
            f"{pulse_s * 1e3:.3f} ms {what}; at least {MIN_STEPS_PER_PULSE} are needed. "
            + (fix or f"Fix: use EngineSettings(timestep_s <= {limit:.3g}) (e.g. 1e-4 s)."))


def require_resolution(scene: DropScene, who: str) -> float:
    """Raise TimestepTooCoarseError when the scene's timestep gives fewer than MIN_STEPS_PER_PULSE
    steps over its exact Hertz pulse (gravity during contact); returns the pulse width, s."""
    from hertz_head_drop.engines.hertz.reference import pulse_and_compression
    tau, _ = pulse_and_compression(scene.mass_kg, scene.stiffness_N_per_m1p5, scene.v0_mps, scene.gravity_mps2)
    require_steps(tau, scene.settings.timestep_s, who, f"of scene {scene.name!r}")
    return tau


def scene_heights(scenes) -> list[float]:
    """The distinct drop heights of ``scenes``, m, ascending (rounded to 1e-9 m)."""
    return sorted({round(s.drop_height_m, 9) for s in scenes})


def calibration_target_note(engine_name: str, params: dict, heights_m: Sequence[float]) -> str | None:
    """One line when a calibration did not meet its target (``converged`` or ``meets_target``
    false in ``params``): whether it converged and its worst error at the heights it was tuned
    over, against its tolerance; None when it met it (or does not say)."""
    if params.get("converged") is not False and params.get("meets_target") is not False:
        return None
    hs = sorted({float(h) for h in heights_m})
    where = f"{hs[0]:g} m" if len(hs) == 1 else f"{', '.join(f'{h:g}' for h in hs)} m"
    worst, tol = params.get("worst_err_pct"), params.get("tol_pct")
    rest = (params.get("restitution") or {}) if isinstance(params.get("restitution"), dict) else {}
    return (f"{engine_name}: the calibration used did not meet its target (converged: "
            f"{str(params.get('converged')).lower()}): worst error "
            + (f"{float(worst):.3g} %" if worst is not None else "not recorded") + f" at its tuned heights ({where})"
            + (f", tolerance {float(tol):g} %" if tol is not None else "")
            + (f"; worst restitution error {float(rest['worst_restitution_err']):.3g}"
               if rest.get("worst_restitution_err") is not None else "")
            + "; results at other heights can be worse")


def tune_record(eng, params: dict, scenes, tol_pct: float, restitution: float | None = None,
                damping_formula: str = "exact") -> tuple[Any, dict]:
    """A tune's ``(engine, params)`` completed with the tune role's keys (``engines/roles.py``):
    ``tol_pct`` (the engine's stated target, when its fit does not record one), ``worst_err_pct``
    (re-measured here when the fit records none: the worst |relative error| of peak, pulse width
    and compression over ``scenes`` against the exact law, Hertz or Hunt–Crossley at
    ``restitution``, rounded to 1e-3 %) and ``meets_target`` = worst <= tol, which is what a
    claim of meeting the target rests on (``converged`` is the fit's own stopping test)."""
    params = dict(params)
    params.setdefault("tol_pct", float(tol_pct))
    if params.get("worst_err_pct") is None:
        if restitution is not None:     # a damped fit measures against its own (alpha-mode) reference
            raise EngineError(f"{params.get('engine')}: a damped tune must record its worst_err_pct")
        from hertz_head_drop.engines.hertz.reference import HertzEngine
        from hertz_head_drop.engines.metrics import metrics
        ref = HertzEngine(contact_gravity=True, restitution=restitution, damping_formula=damping_formula)
        worst = 0.0
        for s in scenes:
            m, mh = metrics(eng.simulate(s)), metrics(ref.simulate(s))
            worst = max([worst] + [abs(m[q] / mh[q] - 1) * 100 for q in ("peak_accel_g", "pulse_width_ms",
                                                                          "max_compression_mm")])
        params["worst_err_pct"] = round(worst, 3)
    params["meets_target"] = bool(float(params["worst_err_pct"]) <= float(params["tol_pct"]))
    return eng, params


def params_used(doc: dict, scene) -> dict:
    """Provenance recorded when an exported file drives a scene: the file's engine version,
    timestep and mass, and whether that mass is the scene's."""
    m_file = float(doc["mass_kg"])
    return {"params_engine_version": doc.get("engine_version"),
            "params_timestep_s": doc.get("timestep_s"), "params_mass_kg": m_file,
            "mass_matches": math.isclose(m_file, scene.mass_kg, rel_tol=1e-6)}


class UnknownEngineError(EngineError, ValueError):
    """An engine or run name that no registered engine provides (the message lists them)."""


class NotSupported(EngineError, ValueError):
    """The engine does not offer this call (the message names what to use instead)."""


class EngineUnavailable(EngineError):
    """The engine's simulator is not installed (an optional engine: OpenSim has no wheel on
    macOS/ARM or Python 3.14). The message names the engine and the fix."""


# the calls that need the simulator: on a backend whose simulator is missing, each raises
# EngineUnavailable (one line) before it imports anything, instead of an ImportError traceback
SIMULATOR_CALLS = ("engine", "simulate_many", "tune", "targets", "export", "engine_for_params", "isolate",
                   "simulate_head", "apply", "apply_whole", "prepare_whole", "simulate_whole", "bench_pair",
                   "bench_calibration")


def _requires_simulator(call):
    @functools.wraps(call)
    def checked(self, *args, **kwargs):
        self.require()
        return call(self, *args, **kwargs)
    return checked


@dataclass
class TargetsReport:
    """An engine's calibration-target tables for the run_all report.

    csv: file name -> tidy frame, written next to the report; blocks: the report section,
    in order, each a Markdown string or a frame (rendered as a table by the report).
    """

    csv: dict[str, Any]
    blocks: list[Any]


class RoleMissing(NotSupported, AttributeError):
    """A call of a role the engine does not declare (an AttributeError too, so ``hasattr`` and
    ``getattr(b, call, None)`` answer False / None instead of raising)."""


class EngineBackend:
    """What one engine folder answers: the calls of the roles it declares (issue 24, rule 1).

    ``roles`` names them (``engines/roles.py``: simulate required; tune, export, user_model,
    whole_model, bench, bench_calib optional) and the subclass implements every call of each.
    There are no stubs: a call of an undeclared role is looked up here and raises
    :class:`NotSupported` naming the engine (``offers(call_or_role)`` tells in advance).
    Simulator modules are imported inside the calls, so that a missing simulator breaks only
    its own engine; ``tests/test_engine_contract.py`` checks every registered engine.
    """

    name: str = ""                     # registry name (``--engine NAME``)
    label: str = ""                    # display name ("MuJoCo")
    simulator: str | None = None       # import name of the simulator package; None: pure Python
    roles: tuple[str, ...] = ("simulate",)   # the roles this engine has (engines/roles.py)
    runs: tuple[str, ...] = ()         # tuned run names this engine provides (run_all, drop.py --engine)
    model_files: str = ""              # what check_model reads, e.g. "MJCF (.xml)"
    params_hint: str = ""              # how exported parameters are used, for messages
    reports_model_options: bool = False   # check_model's record lists the model's solver options
    apply_sets_timestep: bool = False     # a model patched by apply() carries the tuned timestep
    unavailable_reason: str = ""       # why available() is False, with the fix (for run_all's report)

    def __init_subclass__(cls, **kw):
        super().__init_subclass__(**kw)
        for call in SIMULATOR_CALLS:      # an engine's own calls check for its simulator first
            if call in cls.__dict__:
                setattr(cls, call, _requires_simulator(cls.__dict__[call]))

    def __getattr__(self, call: str):
        # only reached when the attribute is not defined: a role call the engine lacks
        from hertz_head_drop.engines.roles import ROLE_OF, ROLES
        role = ROLE_OF.get(call)
        if role is None:
            raise AttributeError(f"{type(self).__name__!s} has no attribute {call!r}")
        raise RoleMissing(ROLES[role].missing.format(engine=self.name, role=role))

    def offers(self, what: str) -> bool:
        """True when this engine has role ``what``, or the role that call ``what`` belongs to."""
        from hertz_head_drop.engines.roles import ROLE_OF, ROLES
        role = what if what in ROLES else ROLE_OF.get(what)
        return role in self.roles

    @property
    def whole_model(self) -> bool:
        """check_model --whole-model is supported (the whole_model role)."""
        return "whole_model" in self.roles

    # -- availability ----------------------------------------------------------------------
    def available(self) -> bool:
        """True when the simulator imports (checked without importing it)."""
        if self.simulator is None:
            return True
        try:
            return importlib.util.find_spec(self.simulator) is not None
        except (ImportError, ValueError):   # a broken or blocked install counts as missing
            return False

    def require(self) -> None:
        """Nothing when the simulator is installed; else :class:`EngineUnavailable` naming the
        engine and the fix."""
        if not self.available():
            reason = self.unavailable_reason or f"the {self.simulator} package is not installed: pip install {self.simulator}"
            others = ", ".join(n for n in _installed_engines() if n != self.name)
            raise EngineUnavailable(f"engine {self.name!r} ({self.label or self.name}) is not available: {reason}"
                                    + (f"; or use another engine: {others}" if others else ""))

    # -- generic answers every engine has (not roles) ------------------------------------
    def simulate_many(self, scenes: Sequence[DropScene], nthread: int = 1, until_rebound: bool = False) -> list:
        """Trajectory (or the EngineError / ValueError raised) of every scene, in order, with
        the default engine. ``until_rebound`` lets an engine stop a drop once every metric is
        decided (just after rebound); ``nthread`` is the engine's own native threads. Default:
        one ``engine().simulate`` per scene; engines with a batched path override it."""
        eng, out = self.engine(), []
        for s in scenes:
            try:
                out.append(eng.simulate(s))
            except (EngineError, ValueError) as e:
                out.append(e)
        return out

    def example_models(self) -> dict[str, Any]:
        """Third-party model files that come with the engine's package: name -> path."""
        return {}

    def report_notes(self) -> list[str]:
        """Sentences the check_model report adds about this engine's set-up."""
        return []


def _installed_engines() -> list[str]:
    from hertz_head_drop import engines
    return [b.name for b in engines.backends(available_only=True)]
