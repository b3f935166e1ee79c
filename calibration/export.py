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

import json
import sys

from hertz_head_drop import io
from hertz_head_drop.calibration.exporting import export
from hertz_head_drop.calibration.restitution_args import check_restitution_args
from hertz_head_drop.errors import HHDError
from hertz_head_drop.options import command_line, export_parser
from hertz_head_drop.scenes import EngineSettings, SceneError
from hertz_head_drop.scenes.options import parse_heights, scene_from_args
from hertz_head_drop.flags import for_command_line


def _check(a) -> None:
    """Option values and combinations refused before any work, worded as flags."""
    check_restitution_args(a)
    if not a.timestep > 0:
        raise SceneError(f"--timestep {a.timestep!r}: must be > 0 s, e.g. 1e-4")
    if a.max_evaluations is not None and a.max_evaluations < 1:
        raise SceneError(f"--max-evaluations {a.max_evaluations}: give a budget >= 1 (default: the engine's)")
    if not a.protocol:
        return
    from hertz_head_drop.calibration import protocols
    p = protocols.get(a.protocol)
    given = [n for n in ("subject", "modulus", "surface_modulus", "surface_poisson") if getattr(a, n) is not None
             and (n != "subject" or not p.uses_subject_corridor)]
    if given:
        raise SceneError(f"--protocol {p.name} sets the head's k and the surface; drop --{given[0].replace('_', '-')}")
    if a.heights is not None:
        raise SceneError(f"--protocol {p.name} sets the heights ({', '.join(f'{h:g}' for h in p.heights_m)} m); drop --heights")
    if a.mass is None:
        raise SceneError(f"--protocol {p.name} needs --mass KG (the head's mass"
                         + (f"; the protocol's nominal head is {p.head_mass_kg:g} kg)" if p.head_mass_kg else ")"))


def _run(a, argv):
    _check(a)
    heights = None if a.protocol else parse_heights(a.heights or "0.15,0.3,2.0", a.allow_high, "--heights")
    subject = a.subject if a.protocol else scene_from_args(a, heights[0], EngineSettings(timestep_s=a.timestep))
    return export(a.engine, subject, io.check_writable(a.out), timestep_s=a.timestep, heights_m=heights,
                  max_evaluations=a.max_evaluations, force=a.force, argv=command_line("calibration/export.py", argv),
                  restitution=a.restitution, damping_formula=a.damping_formula, protocol=a.protocol, mass_kg=a.mass,
                  radius_m=a.radius, poisson=a.poisson, allow_high=a.allow_high, formula_fix="--damping-formula exact",
                  alpha_mode=a.alpha_mode,
                  on_warning=lambda msg: print(f"warning: {msg}", file=sys.stderr))


def main(argv=None) -> int:
    a = export_parser(__doc__).parse_args(argv)
    io.set_verbose(a.verbose)
    try:
        res = _run(a, argv)
    except HHDError as e:
        print(f"error: {e.for_command_line() if hasattr(e, 'for_command_line') else for_command_line(str(e))}",
              file=sys.stderr)
        return 2
    print(json.dumps(res.record, indent=2, default=str) if a.json else "\n".join(res.lines()))
    for note in res.strain_notes:
        print(f"warning: {note}", file=sys.stderr)
    if not res.success:  # files are written (with converged: false) so the miss can be inspected
        print(f"export: calibration did NOT converge ({res.message}); the files record "
              "converged: false and the achieved errors. Fix: raise --max-evaluations, or check the "
              "timestep resolves the impact (see the report's timestep table)", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(io.run_command(main))
