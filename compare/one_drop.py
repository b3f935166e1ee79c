"""One drop for a user's own case, as a result object: the record ``drop --json`` prints.

:func:`drop` simulates ``scene`` with the exact Hertz reference (gravity during contact by
default; ``contact_gravity=False`` is the paper's Eq. 1 as printed) or with a tuned engine
(calibrated to the scene's Hertz law at its timestep over the report's heights, or read from an
exported parameter file), and returns a :class:`DropRecord`: the metrics (units in the keys), the
Hertz value and the error of each compared metric, the calibration it used and every warning.
The command ``drop`` (compare/drop.py) parses its options, calls it and prints the record.
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any, Callable, Sequence

from hertz_head_drop import engines
from hertz_head_drop.calibration import params_file
from hertz_head_drop.engines.base import calibration_target_note
from hertz_head_drop.engines.hertz import HertzEngine
from hertz_head_drop.engines.hertz.dissipative import formula_note
from hertz_head_drop.engines.hertz.fast import scene_metrics
from hertz_head_drop.engines.metrics import curve_rms_pct, metrics
from hertz_head_drop.scenes import DropScene, registry

COMPARED = ("peak_accel_g", "pulse_width_ms", "max_compression_mm", "time_to_peak_ms", "peak_force_N", "hic15")
NAN_NOTE = {"hic15": "HIC15 is undefined (nan) when the pulse gives no finite window",
            "loading_jerk_g_per_ms": "jerk is undefined (nan) when the loading phase has too few samples"}


@dataclass
class DropRecord:
    """One drop's record. ``record`` is what ``drop --json`` prints (an ordered dict: scene,
    calibration, metrics, ``hertz`` and ``err_pct_vs_hertz`` of a tuned engine, ``warnings``);
    ``warnings`` the one-line warnings in the order they arose."""

    record: dict[str, Any]
    warnings: list[str] = field(default_factory=list)

    @property
    def success(self) -> bool:
        """True: the drop ran (a bad input raises instead)."""
        return True

    @property
    def status(self) -> str:
        """``ok``, or ``warned`` when any warning was given."""
        return "warned" if self.warnings else "ok"

    @property
    def message(self) -> str:
        return "; ".join(self.warnings)

    @property
    def params(self) -> dict[str, Any]:
        """The engine parameters the drop used ({} for the Hertz reference)."""
        return self.record.get("parameters", {})

    @property
    def achieved(self) -> dict[str, float]:
        """The error (%) of each compared metric against Hertz ({} for the Hertz reference)."""
        return self.record.get("err_pct_vs_hertz", {})

    def to_dict(self) -> dict[str, Any]:
        return dict(self.record)

    def table(self) -> str:
        """The record as the console table: one line per value, then, for a tuned engine, each
        compared metric beside its Hertz value and the error (%)."""
        out = self.record
        lines = [f"{k:>28}: {v:.6g}" if isinstance(v, float) else f"{k:>28}: {v}"
                 for k, v in out.items() if k not in ("hertz", "err_pct_vs_hertz", "warnings")]
        if "hertz" in out:
            lines.append(f"\n{'metric':>28}  {out['engine']:>12}  {'hertz':>12}  {'error %':>8}")
            lines += [f"{q:>28}  {out[q]:12.6g}  {out['hertz'][q]:12.6g}  {out['err_pct_vs_hertz'][q]:+8.2f}"
                      for q in COMPARED]
        return "\n".join(lines)


def report_heights(scene: DropScene) -> list[float]:
    """The heights the report calibrates ``scene``'s Hertz law over (its registry group:
    same head, surface, k and mass); for a head the registry does not hold, the infant
    heights 0.15, 0.30 and 2.0 m. The scene's own height is added when it lies outside."""
    key = (scene.head.name, scene.surface.name, round(scene.stiffness_N_per_m1p5, 6), scene.head.mass_kg)
    hs = sorted({s.drop_height_m for s in registry.scenarios()
                 if (s.head.name, s.surface.name, round(s.stiffness_N_per_m1p5, 6), s.head.mass_kg) == key})
    hs = hs or list(registry.INFANT_HEIGHTS_M)
    h = scene.drop_height_m
    if not (min(hs) <= h <= max(hs)):
        hs = sorted(set(hs) | {h})
    return hs


class _Notes:
    """The record's warnings, each also handed to ``on_warning`` as it arises."""

    def __init__(self, out: dict, on_warning: Callable[[str], None] | None):
        self.out, self.on_warning, self.all = out, on_warning, []

    def __call__(self, msg: str) -> None:
        self.out.setdefault("warnings", []).append(msg)
        self.all.append(msg)
        if self.on_warning is not None:
            self.on_warning(msg)


def _from_file(engine: str, path: Path, scene: DropScene, out: dict, warn: _Notes):
    """(engine, params) of an exported parameter file, its warnings said."""
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        doc = params_file.load(path, engine=engine)
    for w in caught:
        warn(str(w.message))
    for note in params_file.extrapolation_notes(doc, scene):
        warn(f"{path}: {note}")
    out["calibration"] = f"from {path} (tuned at heights {doc.get('heights_m')} m, dt {doc.get('timestep_s')} s)"
    return params_file.engine_for(doc, scene)


def _tuned(engine: str, scene: DropScene, heights_m, out: dict, warn: _Notes, diss: dict):
    """(engine, params, scenes tuned over) of a calibration over ``heights_m`` (None: the report's)."""
    backend = engines.backend(engine)
    hs = list(heights_m) if heights_m else report_heights(scene)
    members = [replace(scene, height_m=h, name=f"{scene.name}@{h:g}m") for h in hs]
    dt = scene.settings.timestep_s
    eng, params = backend.tune(engine, members, dt, **diss)
    kind = "single-height" if len(hs) == 1 else "multi-height"
    same = "" if heights_m else " (the report's calibration for this case)"
    out["calibration"] = f"{kind} fit over {', '.join(f'{h:g}' for h in hs)} m at dt {dt:g} s{same}"
    target = calibration_target_note(engine, params, hs)
    if target:
        warn(target)
    note = getattr(backend, "single_height_note", "")
    if len(hs) == 1 and note:
        warn(note)
    if not (min(hs) <= scene.drop_height_m <= max(hs)):
        warn(f"height {scene.drop_height_m:g} m lies outside the calibration heights")
    return eng, params, members


def _dissipation(out: dict, rec: dict, engine: str) -> None:
    """The dissipative reference's restitution, alpha and compression at separation."""
    out.update(requested_restitution=rec["requested_restitution"], damping_formula=rec["damping_formula"],
               coefficient_of_restitution=rec["coefficient_of_restitution"] if engine == "hertz"
               else out["rebound_velocity_ratio"],
               damping_alpha_s_per_m=rec["damping_alpha_s_per_m"],
               residual_compression_mm=rec["residual_compression_mm"])
    if engine != "hertz":
        out["reference_coefficient_of_restitution"] = rec["coefficient_of_restitution"]


def drop(scene: DropScene, engine: str = "hertz", *, contact_gravity: bool = True, params_path: Path | None = None,
         calibrate_heights_m: Sequence[float] | None = None, custom: bool = False, restitution: float | None = None,
         damping_formula: str = "exact", formula_fix: str = "damping_formula='exact'",
         on_warning: Callable[[str], None] | None = None) -> DropRecord:
    """Drop ``scene`` with ``engine`` and compare it with Hertz (see the module docstring).

    ``params_path``: an exported parameter JSON to simulate with instead of tuning;
    ``calibrate_heights_m``: heights (m) to tune over instead of the report's; ``custom``: the
    head is the user's (recorded as subject ``custom``); ``restitution`` (None or 1: elastic)
    makes the reference the Hunt–Crossley law F = k x^1.5 (1 + alpha xdot) with alpha from
    ``damping_formula``; ``formula_fix`` names the fix in the closed-form warning;
    ``on_warning`` receives each warning line as it arises."""
    diss = {} if restitution is None or restitution == 1.0 else {"restitution": float(restitution),
                                                                 "damping_formula": damping_formula}
    out: dict[str, Any] = {}
    warn = _Notes(out, on_warning)
    ref = HertzEngine(contact_gravity=contact_gravity, **diss).simulate(scene)
    out.update({"engine": engine, "scene": scene.name, "subject": "custom" if custom else scene.head.name,
                "surface": scene.surface.name, "height_m": scene.drop_height_m,
                "contact_velocity_mps": scene.v0_mps, "mass_kg": scene.mass_kg,
                "contact_stiffness_N_per_m1.5": scene.stiffness_N_per_m1p5, "contact_gravity": contact_gravity})
    members = [scene]
    if engine == "hertz":
        tr, params = ref, {}
    else:
        if params_path is not None:
            eng, params = _from_file(engine, params_path, scene, out, warn)
        else:
            eng, params, members = _tuned(engine, scene, calibrate_heights_m, out, warn, diss)
        tr = eng.simulate(scene)
    if diss:   # a published closed form gives another e than the one asked: say so, with the fix
        note = formula_note(members, diss["restitution"], diss["damping_formula"], fix=formula_fix)
        if note:
            warn(note)
    _compare(out, tr, ref, scene, engine, contact_gravity, diss, params, warn)
    return DropRecord(out, warn.all)


def _compare(out, tr, ref, scene, engine, gravity, diss, params, warn) -> None:
    # the Hertz values are the closed forms (engines.hertz.fast), as run_all and sweep use:
    # sampling the history misses the HIC15 optimum (-0.04 % when the 15 ms window binds)
    exact = {} if diss else scene_metrics(scene, contact_gravity=gravity)
    m = metrics(tr)
    if engine == "hertz":
        m.update(exact)
    out.update(m)
    if diss:
        _dissipation(out, ref.info["dissipation"], engine)
    if engine != "hertz":
        mh = {**metrics(ref), **exact}
        out["timestep_s"] = scene.settings.timestep_s
        out["hertz"] = {q: mh[q] for q in COMPARED}
        out["err_pct_vs_hertz"] = {q: (m[q] / mh[q] - 1) * 100 if mh[q] else float("nan") for q in COMPARED}
        out["curve_rms_pct_vs_hertz"] = curve_rms_pct(tr, ref)
        out["parameters"] = params
        basis = (params.get("restitution") or {}) if isinstance(params.get("restitution"), dict) else {}
        if diss and basis.get("alpha"):   # what the shown e rests on (issue 25), not only inside the parameters
            out["restitution_basis"] = basis["alpha"]
    note = registry.strain_note(m["max_compression_mm"] * 1e-3, scene.head.radius_m)
    if note:
        warn(note)
    for q, why in NAN_NOTE.items():
        if q in m and isinstance(m[q], float) and math.isnan(m[q]):
            out.setdefault("nan_reasons", {})[q] = why
