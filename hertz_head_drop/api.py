"""The public Python API: the calls the command-line tools are built on.

    import hertz_head_drop as hhd
    scene = hhd.drop_scene("9mo", "aluminium", height_m=0.30, timestep_s=1e-4)
    ref = hhd.hertz(scene)                            # exact Hertz response (gravity during contact)
    cal = hhd.calibrate(scene, engine="mujoco")       # engine contact tuned to that law at the timestep
    run = cal.simulate(scene)                         # a DropResult: trajectory + metrics
    rec = hhd.export("mujoco", "9mo", "results/export", heights_m=(0.15, 0.3))   # an ExportResult
    row = hhd.drop(scene, engine="mujoco")            # a DropRecord: what `drop --json` prints
    chk = hhd.check_model("my_dummy.xml", "9mo", geom="head", out="results/check")   # a CheckResult
    hc = hhd.HeadContact(model, body="head", subject="11mo")   # your own MuJoCo loop: hc.step(data)
    fall = hhd.check_fall("mimo.xml", "head", "topple:back")    # your own fall, graded in the same model

Units are SI throughout (m, kg, s, Pa, N); metrics carry their unit in their name
(``peak_accel_g``, ``pulse_width_ms``, ...; :data:`engines.metrics.METRIC_UNITS`).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

from hertz_head_drop import engines
from hertz_head_drop.scenes.defaults import DEFAULT_TIMESTEP_S
from hertz_head_drop.calibration.exporting import ExportResult, export
from hertz_head_drop.compare.check_api import check as check_model
from hertz_head_drop.compare.check_result import CheckResult
from hertz_head_drop.compare.one_drop import DropRecord, drop
from hertz_head_drop.compare.pipeline import run as run_all
from hertz_head_drop.engines import example_model
from hertz_head_drop.engines.base import Engine, Trajectory, calibration_target_note
from hertz_head_drop.engines.metrics import metrics
from hertz_head_drop.scenes import DropScene, EngineSettings, Head, Surface, registry

__all__ = ["drop_scene", "hertz", "simulate", "calibrate", "drop", "export", "check_model", "run_all", "metrics", "example_model",
           "DropResult", "DropRecord", "ExportResult", "Calibration", "CheckResult", "CalibrationRangeWarning",
           "CalibrationTargetWarning", "DropScene", "Head", "Surface", "EngineSettings", "HeadContact", "check_fall"]


def __getattr__(name: str):   # MuJoCo-only names, imported on first use
    if name == "HeadContact":
        from hertz_head_drop.engines.mujoco.head_contact import HeadContact
        return HeadContact
    if name == "check_fall":
        from hertz_head_drop.compare.own_fall import check_fall
        return check_fall
    raise AttributeError(f"module 'hertz_head_drop.api' has no attribute {name!r}")


@dataclass(frozen=True)
class DropResult:
    """One drop: the trajectory (SI arrays) and its metrics (units in the keys).

    Attributes
    ----------
    trajectory : :class:`engines.base.Trajectory` (t_s, x_m, v_mps, a_mps2, force_N).
    metrics : peak_accel_g, pulse_width_ms, max_compression_mm, time_to_peak_ms,
        peak_force_N, hic15, loading_jerk_g_per_ms, ... (:func:`engines.metrics.metrics`).
    engine : the engine (run) name.
    """

    trajectory: Trajectory
    metrics: dict[str, float]
    engine: str


class CalibrationRangeWarning(UserWarning):
    """A calibration is used at a drop height outside the heights it was tuned over."""


class CalibrationTargetWarning(UserWarning):
    """A calibration did not meet its target (did not converge) at the heights it was tuned over."""


@dataclass
class Calibration:
    """An engine's contact tuned to the Hertz law of a group of scenes.

    Attributes
    ----------
    engine_name : the run name (``mujoco``, ``pybullet``, ``pybullet_scheduled``, ...).
    engine : the tuned :class:`engines.base.Engine`.
    params : the tuned parameters by the engine's own names, with ``converged`` and the
        worst error against Hertz over the tuned heights (``worst_err_pct``).
    heights_m : the drop heights (m) it was tuned over; ``worst_err_pct`` holds only there,
        and :meth:`simulate` warns (:class:`CalibrationRangeWarning`) outside their range.
    """

    engine_name: str
    engine: Engine
    params: dict[str, Any] = field(default_factory=dict)
    heights_m: tuple[float, ...] = ()

    def simulate(self, scene: DropScene) -> DropResult:
        note = self.height_note(scene)
        if note:
            import warnings
            warnings.warn(note, CalibrationRangeWarning, stacklevel=2)
        tr = self.engine.simulate(scene)
        return DropResult(tr, metrics(tr), self.engine_name)

    @property
    def target_note(self) -> str | None:
        """One line when this calibration did not meet its target: whether it converged and its
        worst error at :attr:`heights_m` against its tolerance; None when it met it."""
        return calibration_target_note(self.engine_name, self.params, self.heights_m)

    def height_note(self, scene: DropScene) -> str | None:
        """Why ``scene``'s drop height lies outside :attr:`heights_m` (one line), or None."""
        if not self.heights_m:
            return None
        h, lo, hi = float(scene.drop_height_m), min(self.heights_m), max(self.heights_m)
        if lo * (1 - 1e-9) <= h <= hi * (1 + 1e-9):
            return None
        where = f"{lo:g} m only" if len(set(self.heights_m)) == 1 else f"{lo:g}-{hi:g} m"
        drift = getattr(engines.backend(self.engine_name), "single_height_note", "") if len(set(self.heights_m)) == 1 else ""
        return (f"{self.engine_name}: drop height {h:g} m lies outside the calibrated heights ({where}); "
                f"worst_err_pct {self.params.get('worst_err_pct', float('nan')):.3g} holds only there"
                + (f" ({drift})" if drift else "")
                + f": calibrate over heights including {h:g} m, e.g. hhd.calibrate([scene_at_{lo:g}m, scene_at_{h:g}m])")


def drop_scene(subject: str, surface: str = "aluminium", height_m: float = 0.30, timestep_s: float = DEFAULT_TIMESTEP_S,
               **settings) -> DropScene:
    """The drop of a registry subject (``neonate``, ``9mo``, ``aprica``, ``P14M``, ...) from
    ``height_m`` onto ``surface`` (steel, aluminium, concrete, hard_foam), with the engine
    ``timestep_s`` and any other :class:`EngineSettings` field. For a head of your own, build
    ``DropScene(name, Head(...), registry.surface(...), height_m=...)`` directly."""
    return registry.drop(subject, surface, height_m, settings=EngineSettings(timestep_s=timestep_s, **settings))


def hertz(scene: DropScene, contact_gravity: bool = True) -> DropResult:
    """The exact Hertz response ``m x'' = m g - k x^1.5`` (paper Eq. 1 with gravity kept
    during contact; ``contact_gravity=False`` is Eq. 1 as printed), k from Eq. 2."""
    return simulate(scene, "hertz", contact_gravity=contact_gravity)


def simulate(scene: DropScene, engine: str = "hertz", **engine_kwargs) -> DropResult:
    """Drop ``scene`` with engine ``engine`` configured by its own keyword arguments
    (e.g. ``solref=..., solimp=...`` for MuJoCo); untuned unless you pass parameters."""
    tr = engines.get_engine(engine, **engine_kwargs).simulate(scene)
    return DropResult(tr, metrics(tr), engine)


def calibrate(scenes: DropScene | Sequence[DropScene], engine: str = "mujoco",
              timestep_s: float | None = None) -> Calibration:
    """Tune ``engine``'s contact to the Hertz law of ``scenes`` (one law: same head and
    surface; several heights are fitted jointly) at ``timestep_s`` (default: the scenes')."""
    group = [scenes] if isinstance(scenes, DropScene) else list(scenes)
    if not group:
        raise ValueError("calibrate: give at least one scene")
    dt = float(timestep_s if timestep_s is not None else group[0].settings.timestep_s)
    eng, params = engines.backend(engine).tune(engine, group, dt)
    cal = Calibration(engine, eng, params, tuple(sorted({float(s.drop_height_m) for s in group})))
    if cal.target_note:
        import warnings
        warnings.warn(cal.target_note, CalibrationTargetWarning, stacklevel=2)
    return cal

