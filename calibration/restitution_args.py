"""The shared ``--restitution`` / ``--damping-formula`` command-line options.

Used by compare/drop.py, calibration/export.py, compare/check_model.py and
compare/run_all.py. ``--restitution E`` (coefficient of restitution, (0, 1]) selects the
dissipative Hunt–Crossley reference ``F = k x^1.5 (1 + alpha xdot)``
(engines/hertz/dissipative.py); ``--damping-formula`` says how alpha follows from E
(default ``exact``: solved so that the achieved restitution equals E). Without
``--restitution`` (or with 1) every output is the elastic one, unchanged.
"""
from __future__ import annotations

from hertz_head_drop.engines.hertz.dissipative import FORMULAS
from hertz_head_drop.scenes import SceneError


def add_restitution_args(ap) -> None:
    ap.add_argument("--restitution", type=float, default=None, metavar="E",
                    help="coefficient of restitution in (0, 1] of a dissipative Hunt-Crossley reference "
                         "(default: elastic Hertz; the Aprica head is about 0.75)")
    ap.add_argument("--damping-formula", default="exact", choices=FORMULAS,
                    help="how the damping alpha follows from --restitution (default exact: the achieved "
                         "restitution equals E; the published relations are approximations)")


def check_restitution_args(a) -> None:
    """Raise SceneError (a ValueError; one line, value and fix) for a bad --restitution."""
    e = a.restitution
    if e is not None and not (0.0 < e <= 1.0):
        raise SceneError(f"--restitution {e!r} is out of range; give a coefficient of restitution in (0, 1], "
                         "e.g. 0.75 (1 = elastic)")


def dissipation_kwargs(a) -> dict:
    """{} for an elastic run (so elastic calls stay exactly as before), else the two options."""
    if a.restitution is None or a.restitution == 1.0:
        return {}
    return {"restitution": float(a.restitution), "damping_formula": a.damping_formula}
