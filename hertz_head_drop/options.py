"""The commands' options (the command layer: only the commands import argparse).

``add_head_options`` declares the head, surface and height options of drop, export and
check_model; the scene they describe is built and validated by :mod:`scenes.options`
(``scene_from_args``, ``parse_heights``), which knows nothing of argparse.
"""
from __future__ import annotations

import argparse
from pathlib import Path

from hertz_head_drop import engines, io
from hertz_head_drop.calibration.params_file import exporting_engines
from hertz_head_drop.calibration.restitution_args import add_restitution_args
from hertz_head_drop.scenes import registry
from hertz_head_drop.scenes.defaults import DEFAULT_TIMESTEP_S


def add_head_options(ap: argparse.ArgumentParser) -> None:
    """The head, surface and height options shared by drop.py and export.py."""
    ap.add_argument("--subject", help="a paper subject or age group, case-insensitive: "
                    + ", ".join(registry.subject_names()) + " (or give --mass --radius --modulus --poisson)")
    ap.add_argument("--mass", type=float, help="custom head: mass, kg (refused above "
                    f"{registry.MAX_PLAUSIBLE_HEAD_MASS_KG:g} kg: usually grams, e.g. 2159 for 2.159)")
    ap.add_argument("--radius", type=float, help="custom head: radius, m")
    ap.add_argument("--modulus", type=float, help="custom head: Young's modulus, Pa")
    ap.add_argument("--poisson", type=float, help="custom head: Poisson ratio, [0, 0.5)")
    ap.add_argument("--surface", default="aluminium",
                    help="struck surface, case-insensitive: " + ", ".join(registry.surface_names())
                    + " (default aluminium); or give --surface-modulus and --surface-poisson")
    ap.add_argument("--surface-modulus", type=float, help="custom flat surface: Young's modulus, Pa (e.g. foam 1.6e6)")
    ap.add_argument("--surface-poisson", type=float, help="custom flat surface: Poisson ratio, [0, 0.5)")
    ap.add_argument("--allow-high", action="store_true",
                    help=f"accept drop heights above {registry.MAX_PLAUSIBLE_HEIGHT_M:g} m (refused by default: "
                         "usually a unit slip, e.g. 30 for 0.3)")


def parser(doc: str, **kw) -> argparse.ArgumentParser:
    """A command's parser with its module docstring as the description, kept as written."""
    return argparse.ArgumentParser(description=doc, formatter_class=argparse.RawDescriptionHelpFormatter, **kw)


def command_line(default_prog: str, argv) -> list[str]:
    """The command line that was run, for a provenance record: the console command
    (``hertz-head-drop export``, which cli.py puts in ``sys.argv[0]``) or the script
    (``default_prog``, e.g. ``calibration/export.py``), then the options (``argv``, default the
    process's own)."""
    import sys
    prog = sys.argv[0] if sys.argv and sys.argv[0].startswith("hertz-head-drop ") else default_prog
    return [prog, *(sys.argv[1:] if argv is None else argv)]


def drop_parser(doc: str) -> argparse.ArgumentParser:
    """The options of ``drop`` (compare/drop.py)."""
    ap = parser(doc)
    ap.add_argument("--engine", default="hertz", type=str.lower, choices=engines.run_names(),
                    help="hertz (exact reference, default) or a tuned engine")
    add_head_options(ap)
    ap.add_argument("--height", type=float, default=0.30, help="drop height, m (default 0.30)")
    ap.add_argument("--timestep", type=float, default=DEFAULT_TIMESTEP_S, help="engine timestep, s (default 1e-4)")
    ap.add_argument("--no-contact-gravity", action="store_true", help="paper Eq. 1: no gravity during contact")
    ap.add_argument("--params", type=Path, default=None,
                    help="an exported parameter JSON (calibration/export.py): simulate with it instead of tuning")
    ap.add_argument("--calibrate-heights", default=None, help="comma list of heights, m, to calibrate a tuned "
                    "engine over (default: the report's heights for this subject and surface)")
    ap.add_argument("--json", action="store_true", help="print one JSON object instead of a table")
    add_restitution_args(ap)
    io.add_verbose_flag(ap)
    return ap


def export_parser(doc: str) -> argparse.ArgumentParser:
    """The options of ``export`` (calibration/export.py)."""
    ap = parser(doc)
    ap.add_argument("--engine", required=True, type=str.lower, choices=sorted(exporting_engines()),
                    help="the engine whose contact parameters are exported")
    add_head_options(ap)
    ap.add_argument("--timestep", type=float, default=DEFAULT_TIMESTEP_S,
                    help="engine timestep the contact is tuned at, s (default 1e-4)")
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
    ap.add_argument("--alpha-mode", default="per_speed", type=lambda s: s.lower().replace("-", "_"),
                    choices=("per_speed", "constant"),
                    help="with --restitution: per_speed (default) re-derives alpha at each height, so e is the "
                         "target there by construction; constant keeps one alpha (the material's), and e then "
                         "falls with impact speed (OpenSim and PyBullet)")
    io.add_verbose_flag(ap)
    return ap
