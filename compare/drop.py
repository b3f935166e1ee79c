"""One drop, for a user's own case.

    python compare/drop.py --engine hertz --subject neonate --surface aluminium --height 0.3 [--json]
    python compare/drop.py --mass 0.6 --radius 0.05 --modulus 0.5e6 --poisson 0.46 --height 0.3
    python compare/drop.py --engine mujoco --subject 9mo --height 0.3 --timestep 1e-4
    python compare/drop.py --engine mujoco --subject 9mo --height 0.3 --params results/export/mujoco_P14M.json

``--json`` prints exactly one JSON object on stdout. ``--no-contact-gravity`` gives the
paper's Eq. 1 (Hertz engine only; default: gravity on, as in a real drop).
Tuned engines (mujoco, pybullet) are first calibrated to the scene's Hertz law at the
given timestep, over the same heights as the report's row for that subject and surface
(``--calibrate-heights`` chooses others); the output names the calibration and gives the
Hertz value and the error of every metric. Heights above the plausible limit
(MAX_PLAUSIBLE_HEIGHT m) are refused unless ``--allow-high``; compression past Hertz's
small-strain range (SMALL_STRAIN % of the radius) is warned about.

``--restitution E [--damping-formula exact|hunt_crossley|lankarani_nikravesh|flores]``
makes the reference the dissipative Hunt–Crossley law F = k x^1.5 (1 + alpha xdot)
(engines/hertz/dissipative.py) and tunes the engines' damping to it as well; the output
then gains ``coefficient_of_restitution`` (achieved by the reference),
``damping_alpha_s_per_m`` and ``residual_compression_mm`` (at separation). Without it the
output is the elastic one, unchanged.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import warnings
from dataclasses import replace
from pathlib import Path


from hertz_head_drop.engines.metrics import curve_rms_pct, metrics  # noqa: E402
from hertz_head_drop import engines, io  # noqa: E402
from hertz_head_drop.calibration import params_file  # noqa: E402
from hertz_head_drop.engines import EngineError, TimestepTooCoarseError  # noqa: E402
from hertz_head_drop.engines.base import calibration_target_note  # noqa: E402
from hertz_head_drop.engines.hertz import HertzEngine  # noqa: E402
from hertz_head_drop.engines.hertz.dissipative import formula_note  # noqa: E402
from hertz_head_drop.engines.hertz.fast import scene_metrics  # noqa: E402
from hertz_head_drop.scenes import DropScene, EngineSettings, SceneError, registry  # noqa: E402
from hertz_head_drop.scenes.options import add_head_options, parse_heights, scene_from_args  # noqa: E402
from hertz_head_drop.calibration.restitution_args import (add_restitution_args, check_restitution_args,  # noqa: E402
                                                          dissipation_kwargs)

COMPARED = ("peak_accel_g", "pulse_width_ms", "max_compression_mm", "time_to_peak_ms", "peak_force_N", "hic15")
NAN_NOTE = {"hic15": "HIC15 is undefined (nan) when the pulse gives no finite window",
            "loading_jerk_g_per_ms": "jerk is undefined (nan) when the loading phase has too few samples"}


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


def _warn(msg: str, out: dict) -> None:
    out.setdefault("warnings", []).append(msg)
    print(f"warning: {msg}", file=sys.stderr)


def description() -> str:
    """The module docstring with the limits the code uses (registry constants, not copies)."""
    return (__doc__.replace("MAX_PLAUSIBLE_HEIGHT", f"{registry.MAX_PLAUSIBLE_HEIGHT_M:g}")
            .replace("SMALL_STRAIN", f"{registry.SMALL_STRAIN_LIMIT * 100:g}"))


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=description(), formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--engine", default="hertz", type=str.lower, choices=engines.run_names(),
                    help="hertz (exact reference, default) or a tuned engine")
    add_head_options(ap)
    ap.add_argument("--height", type=float, default=0.30, help="drop height, m (default 0.30)")
    ap.add_argument("--timestep", type=float, default=1e-4, help="engine timestep, s (default 1e-4)")
    ap.add_argument("--no-contact-gravity", action="store_true", help="paper Eq. 1: no gravity during contact")
    ap.add_argument("--params", type=Path, default=None,
                    help="an exported parameter JSON (calibration/export.py): simulate with it instead of tuning")
    ap.add_argument("--calibrate-heights", default=None,
                    help="comma list of heights, m, to calibrate a tuned engine over (default: the report's "
                         "heights for this subject and surface)")
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    add_restitution_args(ap)
    io.add_verbose_flag(ap)
    a = ap.parse_args(argv)
    io.set_verbose(a.verbose)
    out: dict = {}
    try:
        check_restitution_args(a)
        diss = dissipation_kwargs(a)
        registry.check_height(a.height, a.allow_high, "--height")
        scene = scene_from_args(a, a.height, EngineSettings(timestep_s=a.timestep))
        gravity = not a.no_contact_gravity
        ref = HertzEngine(contact_gravity=gravity, **diss).simulate(scene)
        out.update({"engine": a.engine, "scene": scene.name, "subject": scene.head.name if a.subject else "custom",
                    "surface": scene.surface.name, "height_m": scene.drop_height_m,
                    "contact_velocity_mps": scene.v0_mps, "mass_kg": scene.mass_kg,
                    "contact_stiffness_N_per_m1.5": scene.stiffness_N_per_m1p5, "contact_gravity": gravity})
        if a.engine == "hertz":
            if a.params is not None:
                raise SceneError(f"--params needs --engine {' or '.join(params_file.exporting_engines())} "
                                 "(the file's engine)")
            tr, params = ref, {}
        else:
            if not gravity:
                raise SceneError(f"--no-contact-gravity applies to the hertz engine only; {a.engine} always has gravity")
            backend = engines.backend(a.engine)
            if a.params is not None and a.engine != backend.name:
                raise SceneError(f"--params holds fixed contact parameters; use --engine {backend.name} "
                                 f"({a.engine} recomputes its contact every step and has none)")
            if a.params is not None:
                with warnings.catch_warnings(record=True) as caught:
                    warnings.simplefilter("always")
                    doc = params_file.load(a.params, engine=a.engine)
                for w in caught:
                    _warn(str(w.message), out)
                for note in params_file.extrapolation_notes(doc, scene):
                    _warn(f"{a.params}: {note}", out)
                engine, params = params_file.engine_for(doc, scene)
                out["calibration"] = (f"from {a.params} (tuned at heights {doc.get('heights_m')} m, "
                                      f"dt {doc.get('timestep_s')} s)")
            else:
                hs = (parse_heights(a.calibrate_heights, a.allow_high, "--calibrate-heights")
                      if a.calibrate_heights else report_heights(scene))
                members = [replace(scene, height_m=h, name=f"{scene.name}@{h:g}m") for h in hs]
                engine, params = backend.tune(a.engine, members, a.timestep, **diss)
                kind = "single-height" if len(hs) == 1 else "multi-height"
                same = "" if a.calibrate_heights else " (the report's calibration for this case)"
                out["calibration"] = f"{kind} fit over {', '.join(f'{h:g}' for h in hs)} m at dt {a.timestep:g} s{same}"
                target = calibration_target_note(a.engine, params, hs)
                if target:
                    _warn(target, out)
                note = getattr(backend, "single_height_note", "")
                if len(hs) == 1 and note:
                    _warn(note, out)
                if not (min(hs) <= scene.drop_height_m <= max(hs)):
                    _warn(f"height {scene.drop_height_m:g} m lies outside the calibration heights", out)
            tr = engine.simulate(scene)
        if diss:   # a published closed form gives another e than the one asked: say so, with the fix
            note = formula_note(members if a.engine != "hertz" and a.params is None else [scene],
                                diss["restitution"], diss["damping_formula"], fix="--damping-formula exact")
            if note:
                _warn(note, out)
    except TimestepTooCoarseError as e:
        print(f"error: {e.for_command_line()}", file=sys.stderr)
        return 2
    except (SceneError, EngineError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    # the Hertz values are the closed forms (engines.hertz.fast), as run_all and sweep use:
    # sampling the history misses the HIC15 optimum (-0.04 % when the 15 ms window binds)
    exact = {} if diss else scene_metrics(scene, contact_gravity=gravity)
    m = metrics(tr)
    if a.engine == "hertz":
        m.update(exact)
    out.update(m)
    if diss:   # the dissipative reference's restitution, alpha and compression at separation
        rec = ref.info["dissipation"]
        out.update(requested_restitution=rec["requested_restitution"], damping_formula=rec["damping_formula"],
                   coefficient_of_restitution=rec["coefficient_of_restitution"] if a.engine == "hertz"
                   else out["rebound_velocity_ratio"],
                   damping_alpha_s_per_m=rec["damping_alpha_s_per_m"],
                   residual_compression_mm=rec["residual_compression_mm"])
        if a.engine != "hertz":
            out["reference_coefficient_of_restitution"] = rec["coefficient_of_restitution"]
    if a.engine != "hertz":
        mh = {**metrics(ref), **exact}
        out["timestep_s"] = a.timestep
        out["hertz"] = {q: mh[q] for q in COMPARED}
        out["err_pct_vs_hertz"] = {q: (m[q] / mh[q] - 1) * 100 if mh[q] else float("nan") for q in COMPARED}
        out["curve_rms_pct_vs_hertz"] = curve_rms_pct(tr, ref)
        out["parameters"] = params
    note = registry.strain_note(m["max_compression_mm"] * 1e-3, scene.head.radius_m)
    if note:
        _warn(note, out)
    for q, why in NAN_NOTE.items():
        if q in m and isinstance(m[q], float) and math.isnan(m[q]):
            out.setdefault("nan_reasons", {})[q] = why
    if a.json:
        print(json.dumps(out, default=str))
        return 0
    for k, v in out.items():
        if k in ("hertz", "err_pct_vs_hertz", "warnings"):
            continue
        print(f"{k:>28}: {v:.6g}" if isinstance(v, float) else f"{k:>28}: {v}")
    if "hertz" in out:
        print(f"\n{'metric':>28}  {a.engine:>12}  {'hertz':>12}  {'error %':>8}")
        for q in COMPARED:
            print(f"{q:>28}  {m[q]:12.6g}  {out['hertz'][q]:12.6g}  {out['err_pct_vs_hertz'][q]:+8.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(io.run_command(main))
