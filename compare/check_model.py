"""Check your own model: drop-test the head of an MJCF, URDF or OpenSim model and grade it
against the Hertz law of an infant age group and the infant corridors (compare/check_api.py).

    python compare/check_model.py MODEL (--body NAME | --geom NAME) --subject GROUP [--engine mujoco|pybullet]
        [--heights 0.15,0.30] [--surface aluminium] [--apply PARAMS.json] [--out DIR] [--tol-pct 5]
        [--hic-tol-pct 10] [--timestep 1e-4] [--mass KG] [--whole-model] [--scenario drop:lead:H] [--isolated-only]
    python compare/check_model.py MODEL (--body NAME | --geom NAME) --protocol NAME [--subject GROUP]
    python compare/check_model.py --protocol list

Outputs in --out (default results/check_model/): check.csv, check.json, report.md, figures/, the patched model;
protocol.csv with --protocol. Exit code: 0 every graded metric passes, 1 some fail, 2 bad input.
"""
from __future__ import annotations

import argparse
import sys

from hertz_head_drop import flags, io
from hertz_head_drop.errors import HHDError
from hertz_head_drop.calibration.restitution_args import add_restitution_args, check_restitution_args
from hertz_head_drop.compare.check_api import check, protocol_list
from hertz_head_drop.compare.check_grade import (ECCENTRIC_LIMIT, GRADED, ROTATED_DEG, TILT_LIMIT_DEG,  # noqa: F401
                                                 first_impact, load_params, model_engines, reference_scene)
from hertz_head_drop.compare.check_report import console_lines
from hertz_head_drop.compare.check_stages import Checker  # noqa: F401 (the library's names, as before the split)
from hertz_head_drop.engines import TimestepTooCoarseError
from hertz_head_drop.engines.user_model import CheckError
from hertz_head_drop.scenes import registry


def _parser() -> argparse.ArgumentParser:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    add, sel = ap.add_argument, ap.add_mutually_exclusive_group(required=True)
    add("model", help="MJCF (.xml), URDF (.urdf) or OpenSim (.osim) file")
    sel.add_argument("--body", help="the head body (MuJoCo) or link (PyBullet)")
    sel.add_argument("--geom", help="the head geom (MuJoCo), e.g. a sphere geom of the torso body")
    add("--subject", help="age group or subject: neonate, 5mo, 9mo, 11mo, aprica, ... (required unless --protocol "
        "names a protocol with a stated corridor)")
    add("--engine", default="mujoco", choices=model_engines())
    add("--heights", help="drop heights, m, comma-separated (default 0.15,0.30)")
    add("--surface", help="struck surface (default aluminium)")
    add("--protocol", help="grade the head as a certification drop (compare/protocols.py, data/protocols.csv): sets "
        "the heights and surface; 'list' prints the protocols and sources")
    add("--apply", help="exported parameter JSON (calibration/export.py) to patch into the model")
    add("--out", default="results/check_model")
    add("--tol-pct", type=float, default=5.0, help="tolerance on peak, pulse width, compression, %%")
    add("--hic-tol-pct", type=float, default=10.0, help="tolerance on HIC15, %%")
    add("--timestep", type=float, help="s; default: the --apply JSON's, else 1e-4")
    add("--mass", type=float, help="head mass, kg, where the model gives the head none of its own")
    add("--whole-model", action="store_true", help="also drop the whole model with the head leading (MuJoCo only), "
        "graded against the exact force-law contact in the same model")
    add("--allow-high", action="store_true", help=f"accept --heights above {registry.MAX_PLAUSIBLE_HEIGHT_M:g} m "
        "(refused by default: usually a unit slip)")
    add("--impact-site", help="the point of the head that strikes: crown, forehead, occiput, left, right, underside, "
        "or a direction x,y,z in the head body's frame (+x forehead, +y left, +z crown); default: the lowest point")
    add("--package-root", action="append", help="directory holding ROS packages (or a package) for package:// paths "
        "in a URDF; repeatable; $ROS_PACKAGE_PATH is searched after it")
    add("--duration", type=float, help="s simulated after touchdown (default: 10 Hertz pulses, >= 0.1 s)")
    add("--scenario", action="append", help="grade the whole model in a fall of its own (MuJoCo; repeatable): "
        "drop:SITE:H, topple:back|forward|left|right[:DEG], keyframe:NAME, state:FILE.json")
    add("--isolated-only", action="store_true", help="grade the isolated head only (by default a MuJoCo head "
        "attached to a body is also graded in the whole model falling head-first from each height)")
    add("--floor", help="the model's floor geom for --scenario (default: its only world plane)")
    add("--keyframe", help="the pose --scenario topple/drop starts from (default: the reference pose)")
    add_restitution_args(ap)
    io.add_verbose_flag(ap)
    return ap


def _error_line(e: BaseException) -> str:
    """A bad input's one stderr line: a CheckError as written, a timestep for --timestep, else prefixed."""
    return flags.for_command_line(e.for_command_line() if isinstance(e, TimestepTooCoarseError) else str(e)
                            if isinstance(e, CheckError) else f"check_model: {' '.join(str(e).split())}")


def main(argv=None) -> int:
    args = list(sys.argv[1:] if argv is None else argv)
    if "--protocol=list" in args or any(x == "--protocol" and args[i + 1:i + 2] == ["list"] for i, x in enumerate(args)):
        print(protocol_list())
        return 0
    a = _parser().parse_args(argv)
    io.set_verbose(a.verbose)
    try:
        check_restitution_args(a)
        res = check(a.model, a.subject, body=a.body, geom=a.geom, engine=a.engine, heights_m=a.heights,
                    surface=a.surface, apply=a.apply, out=a.out, tol_pct=a.tol_pct, hic_tol_pct=a.hic_tol_pct,
                    timestep_s=a.timestep, mass_kg=a.mass, whole_model=a.whole_model, restitution=a.restitution,
                    damping_formula=a.damping_formula, impact_site=a.impact_site, package_roots=a.package_root,
                    duration_s=a.duration, scenarios=a.scenario, floor=a.floor, keyframe=a.keyframe,
                    isolated_only=a.isolated_only, protocol=a.protocol, allow_high=a.allow_high, wording=flags.for_command_line)
    except HHDError as e:   # a user's bad input; anything else is a bug and keeps its traceback (rule 8)
        print(_error_line(e), file=sys.stderr)
        return 2
    print("\n".join(map(flags.for_command_line, console_lines(res))))
    return 0 if res.success else 1


if __name__ == "__main__":
    sys.exit(io.run_command(main))
