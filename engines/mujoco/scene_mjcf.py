"""The MuJoCo drop scene, one template (issue 24, rule 3): MJCF text that the simulation
compiles (:func:`engines.mujoco.drop.build_spec`) and the export writes as the stand-alone drop
scene file (``engines.mujoco.export``), so the two cannot drift apart.

Scene: options (timestep, gravity, integrator, solver, cone), a default class holding the head
geom's contact (sphere, condim, priority 1, solref, solimp), a plane (``floor``) with the
scene's condim, a free body ``head`` of mass m with solid-sphere inertia 2/5 m R^2 whose centre
is R + gap above the plane, a touch sensor on a site enclosing the sphere, and one keyframe per
height: moving down at ``sqrt(2 g h - 2 g gap)``, i.e. touching down at v0 = sqrt(2 g h).
Lengths m, masses kg, times s. Every number is written with ``repr`` (it reads back exactly).
"""
from __future__ import annotations

import math
from typing import Sequence

import mujoco

from hertz_head_drop.engines.base import GAP_M
from hertz_head_drop.scenes.scene import DropScene, SceneError

# EngineSettings' names (any case) -> MJCF's keywords (the XML reader is case-sensitive)
INTEGRATORS = {"euler": "Euler", "rk4": "RK4", "implicit": "implicit", "implicitfast": "implicitfast"}
SOLVERS = {"newton": "Newton", "cg": "CG", "pgs": "PGS"}
CONES = {"elliptic": "elliptic", "pyramidal": "pyramidal"}
if hasattr(mujoco.mjtIntegrator, "mjINT_DISCRETE"):
    INTEGRATORS["discrete"] = "discrete"


def mjcf_keyword(table: dict, value: str, field: str) -> str:
    """The MJCF keyword for an EngineSettings value; SceneError naming the valid ones."""
    try:
        return table[str(value).lower()]
    except KeyError:
        raise SceneError(f"EngineSettings.{field} = {value!r} is not a MuJoCo {field}; "
                         f"valid: {', '.join(table)}") from None


def _f(v: float) -> str:
    return repr(float(v) + 0.0)  # + 0.0 turns -0.0 into 0.0 (same value, no "-0.0" in the files)


def _vec(vs) -> str:
    return " ".join(_f(v) for v in vs)


def class_name(subject: str) -> str:
    return f"infant_head_{subject}"


def default_class_xml(cls: str, radius_m: float, condim: int, solref, solimp, margin: float = 0.0,
                      indent: str = "    ") -> str:
    """The head geom's default class: its shape and contact."""
    extra = f' margin="{_f(margin)}"' if margin else ""
    return (f'{indent}<default class="{cls}">\n'
            f'{indent}  <geom type="sphere" size="{_f(radius_m)}" condim="{condim}" priority="1" '
            f'solref="{_vec(solref)}" solimp="{_vec(solimp)}"{extra}/>\n'
            f'{indent}</default>\n')


def _keyframes(heights_m: Sequence[float], centre_z_m: float, gravity_mps2: float, gap_m: float) -> str:
    if not heights_m:
        return ""
    keys = []
    for h in heights_m:
        v = math.sqrt(2 * gravity_mps2 * h - 2 * gravity_mps2 * gap_m)
        keys.append(f'    <key name="h{h:g}m" qpos="0 0 {_f(centre_z_m)} 1 0 0 0" qvel="0 0 {_f(-v)} 0 0 0"/>')
    return "  <keyframe>\n" + "\n".join(keys) + "\n  </keyframe>\n"


def drop_mjcf(scene: DropScene, solref, solimp, margin: float = 0.0, gap_m: float = GAP_M,
              model_name: str | None = None, heights_m: Sequence[float] = (), status: str = "") -> str:
    """The drop scene as MJCF text (module docstring); ``model_name`` defaults to
    ``drop_<scene name>``; ``heights_m`` the keyframes (none: no ``<keyframe>``); ``status`` a
    line for the comment (the export's verdict and provenance)."""
    st = scene.settings
    m, R, g = scene.mass_kg, scene.head.radius_m, scene.gravity_mps2
    I = 0.4 * m * R * R
    cls, subject = class_name(scene.head.name), scene.head.name
    integ = mjcf_keyword(INTEGRATORS, st.integrator, "integrator")
    solver, cone = mjcf_keyword(SOLVERS, st.solver, "solver"), mjcf_keyword(CONES, st.cone, "cone")
    return f"""<mujoco model="{model_name or f'drop_{scene.name}'}">
  <!-- stand-alone drop: {subject} head onto a rigid plane; keyframes start 1 mm above the plane
       moving down at sqrt(v0^2 - 2 g gap) so the head touches down at v0 = sqrt(2 g h).
       {status} -->
  <option timestep="{_f(st.timestep_s)}" gravity="0 0 {_f(-g)}" integrator="{integ}"
          solver="{solver}" cone="{cone}"/>
  <default>
{default_class_xml(cls, R, st.condim, solref, solimp, margin)}  </default>
  <worldbody>
    <geom name="floor" type="plane" size="1 1 0.1" condim="{st.condim}"/>
    <body name="head" pos="0 0 {_f(R + gap_m)}">
      <freejoint name="free"/>
      <inertial pos="0 0 0" mass="{_f(m)}" diaginertia="{_f(I)} {_f(I)} {_f(I)}"/>
      <geom name="head_geom" class="{cls}" mass="{_f(m)}"/>
      <site name="touch" type="sphere" size="{_f(1.5 * R)}"/>
    </body>
  </worldbody>
  <sensor>
    <touch name="normal_force" site="touch"/>
  </sensor>
{_keyframes(heights_m, R + gap_m, g, gap_m)}</mujoco>
"""
