"""Export tuned contact parameters for a subject, or for a head and surface of your own.

    python calibration/export.py --engine mujoco --subject 9mo --timestep 1e-4 --heights 0.15,0.3,2.0 --out DIR
    python calibration/export.py --engine mujoco --mass 0.6 --radius 0.05 --modulus 0.5e6 --poisson 0.46 \\
        --surface-modulus 1.6e6 --surface-poisson 0.3 --out DIR

MuJoCo: an MJCF <default> class snippet (with the <option timestep> it was tuned at), a
stand-alone drop-scene MJCF and a JSON. PyBullet: a URDF with a <contact> block, a
changeDynamics snippet and a JSON. The JSON records the Hertz k it was tuned to, the
settings, the achieved errors per height, ``converged`` (the optimiser stopped normally)
apart from ``meets_target`` (the errors are within the stated tolerance) and the
provenance; every file's comment repeats the achieved errors. The console shows the
worst error per height. Existing files are not replaced without ``--force``.
``--protocol NAME --mass KG`` (data/protocols.csv) exports for a certification drop: the Hertz k
whose exact elastic peak (gravity kept) is the middle of the protocol's peak corridor for a head
of that mass, tuned over the protocol's heights on its surface (``--radius`` sets the collision
sphere, default 0.08 m; with k fixed it does not change the law).
``--restitution E [--damping-formula F]`` tunes stiffness and damping together to the
dissipative Hunt–Crossley reference; the JSON then carries the damping and the achieved
restitution per height.
Exit 0: files written; 1: the calibration did not converge (files written, with
``converged: false``); 2: bad input.
"""
from __future__ import annotations

import argparse
import json
import math
import sys
import warnings
from pathlib import Path


from hertz_head_drop.calibration.params_file import exporting_engines  # noqa: E402
from hertz_head_drop import io  # noqa: E402
from hertz_head_drop.engines import TimestepTooCoarseError  # noqa: E402
from hertz_head_drop.engines.hertz.dissipative import DampingFormulaWarning  # noqa: E402
from hertz_head_drop.engines.export_text import ExportExistsError  # noqa: E402
from hertz_head_drop.scenes import EngineSettings, SceneError, registry  # noqa: E402
from hertz_head_drop.scenes.options import add_head_options, parse_heights, scene_from_args  # noqa: E402
from hertz_head_drop.calibration.restitution_args import (add_restitution_args, check_restitution_args,  # noqa: E402
                                                          dissipation_kwargs)

DEFAULT_HEIGHTS = "0.15,0.3,2.0"
DEFAULT_PROTOCOL_RADIUS_M = 0.08   # m; the collision sphere of a --protocol export (k is fixed, so not the law)
DEFAULT_PROTOCOL_POISSON = 0.45    # only to record a head modulus that gives the fixed k on the protocol's surface
# every error an engine's record grades (OpenSim also grades time to peak): the console lists each
# one present, so the worst it states is the worst of the values it lists
_ERR_KEYS = ("peak_accel_err_pct", "pulse_width_err_pct", "max_compression_err_pct", "time_to_peak_err_pct")
_SHORT = {"peak_accel_err_pct": "peak", "pulse_width_err_pct": "pulse width", "max_compression_err_pct": "compression",
          "time_to_peak_err_pct": "time to peak"}


def export(engine: str, subject, out_dir, timestep_s: float = 1e-4, heights_m=(0.15, 0.3, 2.0),
           max_evaluations: int | None = None, force: bool = False, argv=None, restitution: float | None = None,
           damping_formula: str = "exact") -> dict:
    """Calibrate ``engine`` for ``subject`` (a registry name, or a DropScene for a custom
    head or surface) at ``timestep_s`` (s) over ``heights_m`` (m) and write the files users
    paste into their models into ``out_dir``; returns the JSON record (its ``files`` lists
    the paths). ``max_evaluations``: the calibration budget (MuJoCo rollouts, default 100;
    PyBullet objective evaluations). ``force``: replace existing files (default: refuse,
    ExportExistsError, a FileExistsError). ``argv``: the command line recorded in the provenance. ``restitution``
    (None or 1: elastic) makes the target the Hunt–Crossley reference, alpha by
    ``damping_formula``."""
    from hertz_head_drop import engines
    from hertz_head_drop.engines.base import require_resolution
    from hertz_head_drop.engines.hertz.dissipative import DampingFormulaWarning, formula_note
    from hertz_head_drop.scenes import DropScene
    scenes = []
    for h in heights_m:   # a contact tuned where the pulse is not resolved would be a timestep artefact
        sc = (subject.with_(height_m=float(h), contact_velocity_mps=None) if isinstance(subject, DropScene)
              else registry.drop(subject, "aluminium", float(h)))
        require_resolution(sc.with_settings(timestep_s=float(timestep_s)), f"export {engine}")
        scenes.append(sc)
    diss = {} if restitution is None or restitution == 1.0 else {"restitution": float(restitution),
                                                                 "damping_formula": damping_formula}
    note = formula_note(scenes, restitution, damping_formula) if diss else None
    if note:   # a published closed form: the contact is tuned to another e than the one asked
        warnings.warn(note, DampingFormulaWarning, stacklevel=2)
    return engines.backend(engine).export(subject, timestep_s, heights_m, out_dir, max_evaluations=max_evaluations,
                                          force=force, argv=argv, **diss)


def headline(res: dict) -> list[str]:
    """Console lines: the verdict against the tolerance and the worst error per height."""
    lines = []
    for label, ach_key, tgt_key in (("exported contact", "achieved", "meets_target"),
                                    ("speed law K = c v0^p", "achieved_speed_law", "meets_target_speed_law")):
        ach, tgt = res.get(ach_key), res.get(tgt_key)
        if not ach or not tgt:
            continue
        verdict = "meets the target" if tgt["met"] else "does NOT meet the target"
        graded = [(abs(a[k]), a["height_m"], k) for a in ach for k in _ERR_KEYS if k in a]
        w = max(graded) if graded else None
        where = f", {_SHORT[w[2]]} at {w[1]:g} m" if w and math.isclose(w[0], tgt["worst_err_pct"], rel_tol=1e-9) else ""
        lines.append(f"{res['engine']} {label} for {res['subject']} at dt {res['timestep_s']:g} s: {verdict} "
                     f"(worst |error| vs Hertz {tgt['worst_err_pct']:.2f} %{where}, tolerance {tgt['tol_pct']:g} %)")
        for a in ach:
            worst = max((k for k in _ERR_KEYS if k in a), key=lambda k: abs(a[k]))
            lines.append(f"  {a['height_m']:>5g} m: worst {_SHORT[worst]} {a[worst]:+.2f} %   ("
                         + ", ".join(f"{_SHORT[k]} {a[k]:+.2f} %" for k in _ERR_KEYS if k in a) + ")")
    if res.get("single_height_note"):
        lines.append(f"note: {res['single_height_note']}")
    return lines


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--engine", required=True, type=str.lower, choices=sorted(exporting_engines()),
                    help="the engine whose contact parameters are exported")
    add_head_options(ap)
    ap.add_argument("--timestep", type=float, default=1e-4, help="engine timestep the contact is tuned at, s (default 1e-4)")
    ap.add_argument("--heights", help="comma list of drop heights to tune over, m (default 0.15,0.3,2.0; "
                    "with --protocol: the protocol's)")
    ap.add_argument("--protocol", help="export for the middle of a certification protocol's peak corridor "
                    "(needs --mass; see compare/check_model.py --protocol list)")
    ap.add_argument("--out", type=Path, default=Path("results/export"), help="output directory (default results/export)")
    ap.add_argument("--force", action="store_true", help="overwrite files an earlier export wrote to --out")
    ap.add_argument("--max-evaluations", type=int, default=None,
                    help="calibration budget (MuJoCo rollouts, default 100; PyBullet objective evaluations)")
    ap.add_argument("--json", action="store_true", help="print the whole JSON record on stdout")
    add_restitution_args(ap)
    io.add_verbose_flag(ap)
    a = ap.parse_args(argv)
    io.set_verbose(a.verbose)
    try:
        check_restitution_args(a)
        if not a.timestep > 0:
            raise SceneError(f"--timestep {a.timestep!r}: must be > 0 s, e.g. 1e-4")
        if a.max_evaluations is not None and a.max_evaluations < 1:
            raise SceneError(f"--max-evaluations {a.max_evaluations}: give a budget >= 1 (default: the engine's)")
        if a.protocol:
            scene, heights, proto_rec = protocol_scene(a)
        else:
            heights = parse_heights(a.heights or DEFAULT_HEIGHTS, a.allow_high, "--heights")
            scene, proto_rec = scene_from_args(a, heights[0], EngineSettings(timestep_s=a.timestep)), None
        out = io.check_writable(a.out)
        _formula_warning(a, scene, heights)
        with warnings.catch_warnings():   # said above in the command's words (--damping-formula exact)
            warnings.simplefilter("ignore", DampingFormulaWarning)
            res = export(a.engine, scene, out, timestep_s=a.timestep, heights_m=heights,
                         max_evaluations=a.max_evaluations, force=a.force,
                         argv=["calibration/export.py", *(argv or sys.argv[1:])], **dissipation_kwargs(a))
        if proto_rec is not None:  # the JSON says which protocol and corridor the k is for
            res["protocol"] = proto_rec
            if res.get("files", {}).get("json"):
                io.write_json(Path(res["files"]["json"]), {**json.loads(Path(res["files"]["json"]).read_text()),
                                                           "protocol": proto_rec})
    except (SceneError, ValueError, RuntimeError, OSError) as e:
        msg = e.for_command_line() if isinstance(e, (TimestepTooCoarseError, ExportExistsError)) else e
        print(f"error: {msg}", file=sys.stderr)
        return 2
    if a.json:
        print(json.dumps(res, indent=2, default=str))
    else:
        if proto_rec is not None:
            print(f"protocol {proto_rec['name']}: k {proto_rec['k_mid_N_per_m1p5']:.6g} N/m^1.5 for the corridor's "
                  f"middle, m {proto_rec['mass_kg']:g} kg ({proto_rec['k_rule']})")
        print("\n".join(headline(res)))
        print("files: " + ", ".join(str(p) for p in res.get("files", {}).values()))
    _strain_warnings(res, scene)
    converged = res.get("converged", (res.get("calibration") or {}).get("converged"))
    if converged is False:  # files are written (with converged: false) so the miss can be inspected
        msg = res.get("message") or (res.get("calibration") or {}).get("message", "")
        print(f"export: calibration did NOT converge ({' '.join(str(msg).split())}); the files record "
              "converged: false and the achieved errors. Fix: raise --max-evaluations, or check the "
              "timestep resolves the impact (see the report's timestep table)", file=sys.stderr)
        return 1
    return 0


def protocol_scene(a):
    """(scene, heights, record) of --protocol NAME --mass KG: a head of that mass whose Hertz k is
    the corridor's middle (calibration/protocols.py), on the protocol's surface."""
    from hertz_head_drop.calibration import protocols
    from hertz_head_drop.scenes import DropScene, Head
    from hertz_head_drop.scenes.scene import head_modulus_from_effective
    p = protocols.get(a.protocol)
    given = [n for n in ("subject", "modulus", "surface_modulus", "surface_poisson") if getattr(a, n) is not None]
    if p.uses_subject_corridor:
        given = [n for n in given if n != "subject"]
    if given:
        raise SceneError(f"--protocol {p.name} sets the head's k and the surface; drop --{given[0].replace('_', '-')}")
    if a.heights is not None:
        raise SceneError(f"--protocol {p.name} sets the heights ({', '.join(f'{h:g}' for h in p.heights_m)} m); drop --heights")
    if a.mass is None:
        raise SceneError(f"--protocol {p.name} needs --mass KG (the head's mass"
                         + (f"; the protocol's nominal head is {p.head_mass_kg:g} kg)" if p.head_mass_kg else ")"))
    registry.check_mass(a.mass)
    heights = [registry.check_height(h, a.allow_high, "--protocol heights") for h in p.heights_m]
    miss = [r for r in (protocols.duration_rule_reach(p, a.mass, subject=a.subject) or []) if not r["reachable"]]
    if miss:   # a contact tuned to the corridor would fail the protocol's duration rule by construction
        r = miss[0]
        raise SceneError(
            f"--protocol {p.name}: no elastic Hertz head meets its duration rule (>= {p.duration_level_g:g} g for "
            f"{p.duration_min_ms:g}-{p.duration_max_ms:g} ms): inside the {r['corridor_low_g']:g}-"
            f"{r['corridor_high_g']:g} g corridor at {r['height_m']:g} m the exact pulse stays >= "
            f"{p.duration_level_g:g} g for {r['duration_min_ms']:.2f}-{r['duration_max_ms']:.2f} ms for any mass "
            "and k (peak and shape depend on k/m only), so an export would fail the protocol; grade a model with "
            f"check-model --protocol {p.name}, or export for another protocol (check-model --protocol list)")
    k, rows = protocols.corridor_middle_k(p, a.mass, subject=a.subject)
    radius = a.radius if a.radius is not None else DEFAULT_PROTOCOL_RADIUS_M
    poisson = a.poisson if a.poisson is not None else DEFAULT_PROTOCOL_POISSON
    surf = registry.surface(p.surface)
    e_star = 0.75 * k / math.sqrt(radius)
    head = Head(f"{p.name}_mid", a.mass, radius, head_modulus_from_effective(e_star, poisson, surf.modulus_Pa,
                                                                            surf.poisson), poisson,
                stiffness_N_per_m1p5=k)
    scene = DropScene(f"{p.name}_mid_{round(heights[0] * 1000):d}mm", head, surf, height_m=heights[0],
                      settings=EngineSettings(timestep_s=a.timestep))
    rec = {"name": p.name, "regulation": p.regulation, "mass_kg": a.mass, "k_mid_N_per_m1p5": k,
           "k_rule": "the corridor's middle" if len(rows) == 1 else "geometric mean of each height's corridor-middle k",
           "radius_m": radius, "E_star_Pa": e_star, "per_height": rows, "subject": a.subject}
    return scene, heights, rec


def _formula_warning(a, scene, heights) -> None:
    """One stderr line when --damping-formula is a closed form whose achieved e is not --restitution."""
    from hertz_head_drop.engines.hertz.dissipative import formula_note
    diss = dissipation_kwargs(a)
    if diss:
        scenes = [scene.with_(height_m=float(h), contact_velocity_mps=None) for h in heights]
        note = formula_note(scenes, diss["restitution"], diss["damping_formula"], fix="--damping-formula exact")
        if note:
            print(f"warning: {note}", file=sys.stderr)


def _strain_warnings(res: dict, scene) -> None:
    """Warn for every exported height whose Hertz compression passes the small-strain range."""
    from hertz_head_drop.engines.hertz import HertzEngine
    for h in res.get("heights_m", []):
        s = scene.with_(height_m=float(h), contact_velocity_mps=None)
        note = registry.strain_note(HertzEngine().peaks(s).max_compression_m, s.head.radius_m)
        if note:
            print(f"warning: {h:g} m: {note}", file=sys.stderr)


if __name__ == "__main__":
    sys.exit(io.run_command(main))
