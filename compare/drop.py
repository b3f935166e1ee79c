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

import json
import sys

from hertz_head_drop import engines, io
from hertz_head_drop.calibration import params_file
from hertz_head_drop.calibration.restitution_args import check_restitution_args
from hertz_head_drop.compare.one_drop import drop
from hertz_head_drop.errors import HHDError
from hertz_head_drop.options import drop_parser
from hertz_head_drop.scenes import EngineSettings, SceneError, registry
from hertz_head_drop.scenes.options import parse_heights, scene_from_args
from hertz_head_drop.flags import for_command_line


def description() -> str:
    """The module docstring with the limits the code uses (registry constants, not copies)."""
    return (__doc__.replace("MAX_PLAUSIBLE_HEIGHT", f"{registry.MAX_PLAUSIBLE_HEIGHT_M:g}")
            .replace("SMALL_STRAIN", f"{registry.SMALL_STRAIN_LIMIT * 100:g}"))


def _check_combination(a) -> None:
    """Options that do not go together, refused before any work."""
    if a.engine == "hertz" and a.params is not None:
        raise SceneError(f"--params needs --engine {' or '.join(params_file.exporting_engines())} (the file's engine)")
    if a.engine != "hertz" and a.no_contact_gravity:
        raise SceneError(f"--no-contact-gravity applies to the hertz engine only; {a.engine} always has gravity")
    name = engines.backend(a.engine).name
    if a.params is not None and a.engine != name:
        raise SceneError(f"--params holds fixed contact parameters; use --engine {name} "
                         f"({a.engine} recomputes its contact every step and has none)")


def main(argv=None) -> int:
    a = drop_parser(description()).parse_args(argv)
    io.set_verbose(a.verbose)
    try:
        check_restitution_args(a)
        registry.check_height(a.height, a.allow_high, "--height")
        scene = scene_from_args(a, a.height, EngineSettings(timestep_s=a.timestep))
        _check_combination(a)
        hs = (parse_heights(a.calibrate_heights, a.allow_high, "--calibrate-heights")
              if a.calibrate_heights and a.params is None else None)
        res = drop(scene, a.engine, contact_gravity=not a.no_contact_gravity, params_path=a.params,
                   calibrate_heights_m=hs, custom=not a.subject, restitution=a.restitution,
                   damping_formula=a.damping_formula, formula_fix="--damping-formula exact",
                   on_warning=lambda msg: print(f"warning: {msg}", file=sys.stderr))
    except HHDError as e:
        print(f"error: {e.for_command_line() if hasattr(e, 'for_command_line') else for_command_line(str(e))}",
              file=sys.stderr)
        return 2
    print(json.dumps(res.record, default=str) if a.json else res.table())
    return 0


if __name__ == "__main__":
    sys.exit(io.run_command(main))
