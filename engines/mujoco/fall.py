"""The user's own fall in their own MuJoCo model: scenarios (initial states) and the rollout.

Engines step, the physics analyses (``compare.own_fall``): :func:`rollout` (``.fall_rollout``) returns the per-step
states of the head contact and nothing it derived.

Scenarios (``check-model --scenario``, repeatable):

* ``drop:SITE:H`` the whole model turned rigidly (minimal rotation about its centre of mass in
  its reference pose) so that SITE of the head leads (``crown``, ``forehead``, ``occiput``,
  ``left``, ``right``, ``underside``, or ``lead``: the line from the model's centre of mass to
  the head's), placed with the head's lowest point ``GAP_M`` above the floor, moving down at
  the speed of a fall from H metres (v = sqrt(2 g H) at touchdown);
* ``topple:DIR[:DEG]`` (DIR back|forward|left|right, DEG default 10): the model in its reference
  pose (or ``keyframe=``), its lowest point set on the floor, tilted DEG about that point
  towards DIR (the root body's +x is forward, +y left), released at rest;
* ``keyframe:NAME``: the model's own keyframe (qpos, qvel), as is;
* ``state:FILE.json``: ``{"qpos": [...], "qvel": [...]}`` (qvel optional: at rest).

The model's own floor, options and every other contact are kept. What the set-up changes is
listed in ``Fall.notes`` (a free joint added to a fixed root, the timestep, actuation off).
"""
from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

import mujoco

from hertz_head_drop.engines.head_geometry import mat_to_quat
from hertz_head_drop.engines.mujoco.head_contact import (HeadContactError, find_body, find_floor, geom_label,
                                                         head_geoms)
from hertz_head_drop.engines.mujoco.fall_rollout import FallStates, rollout  # noqa: F401  (the stepping, here too)
from hertz_head_drop.engines.mujoco.hertz_contact import deepest_point  # noqa: F401  (fall.deepest_point)

GAP_M = 1e-3                 # drop scenarios start the head this far above the floor
REST_GAP_M = 2e-4            # topple scenarios set the lowest point this far above the floor
TOPPLE_DEG = 10.0
DIRECTIONS = ("back", "forward", "left", "right")
SITES = ("lead", "crown", "forehead", "occiput", "left", "right", "underside")
MAX_FALL_S = 3.0             # a fall whose head has not touched by then is reported as no head strike


@dataclass
class Scenario:
    kind: str                 # drop | topple | keyframe | state
    text: str                 # as the user wrote it
    site: str = ""
    height_m: float = math.nan
    direction: str = ""
    tilt_deg: float = math.nan
    name: str = ""            # keyframe name or state file


def _number(text: str) -> float:
    """``text`` as a float, NaN when it is not a number (the caller names the value)."""
    try:
        return float(text)
    except ValueError:
        return math.nan


def parse_scenario(text: str) -> Scenario:
    """``drop:SITE:H`` | ``topple:DIR[:DEG]`` | ``keyframe:NAME`` | ``state:FILE.json``."""
    s = str(text).strip()
    kind, _, rest = s.partition(":")
    kind = kind.lower()
    usage = ("give drop:SITE:H (e.g. drop:lead:0.3), topple:DIR[:DEG] (DIR back, forward, left or right), "
             "keyframe:NAME or state:FILE.json")
    if kind == "drop":
        site, _, h = rest.partition(":")
        site = site.lower()
        if site not in SITES:
            raise HeadContactError(f"scenario {s!r}: site {site!r} is not one of {', '.join(SITES)}; {usage}")
        height = _number(h)
        if not (height > 0 and math.isfinite(height)):
            raise HeadContactError(f"scenario {s!r}: drop height {h!r} must be a number of metres > 0 "
                                   "(e.g. drop:lead:0.3)")
        return Scenario("drop", s, site=site, height_m=height)
    if kind == "topple":
        d, _, deg = rest.partition(":")
        d = d.lower()
        if d not in DIRECTIONS:
            raise HeadContactError(f"scenario {s!r}: direction {d!r} is not one of {', '.join(DIRECTIONS)}; {usage}")
        tilt = _number(deg) if deg else TOPPLE_DEG
        if not (0 <= tilt < 90):
            raise HeadContactError(f"scenario {s!r}: tilt {deg!r} must be degrees in [0, 90) (e.g. topple:back:10)")
        return Scenario("topple", s, direction=d, tilt_deg=tilt)
    if kind in ("keyframe", "state") and rest:
        return Scenario(kind, s, name=rest)
    raise HeadContactError(f"scenario {s!r} is not understood; {usage}")


@dataclass
class Fall:
    """The user's model set up for one scenario (``model`` is theirs, compiled, with ``notes``)."""

    model: object
    qpos: np.ndarray
    qvel: np.ndarray
    head_body: int
    head_geoms: list[int]
    floor: int
    scenario: Scenario
    notes: list[str] = field(default_factory=list)
    duration_s: float = MAX_FALL_S

    @property
    def head_geom_labels(self) -> list[str]:
        return [geom_label(self.model, g) for g in self.head_geoms]


def _root_of(model, body: int) -> int:
    r = int(body)
    while int(model.body_parentid[r]) != 0:
        r = int(model.body_parentid[r])
    return r


def _free_joint(model, root: int) -> int | None:
    for j in range(model.njnt):
        if int(model.jnt_bodyid[j]) == root and int(model.jnt_type[j]) == int(mujoco.mjtJoint.mjJNT_FREE):
            return j
    return None


def load(path, body: str, timestep_s: float | None, package_roots=None, floor=None,
         keyframe: str | None = None) -> tuple[object, list[str]]:
    """Compile the user's model for a fall: the root gets a free joint if it has none; the
    timestep is set when asked (said in the notes); actuators are passive. Returns (model, notes)."""
    from hertz_head_drop.engines.mujoco.model_file import load_mujoco_spec
    spec, model = load_mujoco_spec(Path(path), package_roots)
    notes = []
    bid = find_body(model, body)
    root = _root_of(model, bid)
    jts = [j for j in range(model.njnt) if int(model.jnt_bodyid[j]) == root]
    if not jts:
        spec.bodies[root].add_freejoint(name="hhd_fall_free")
        notes.append(f"the root body {spec.bodies[root].name or root!r} had no joint; a free joint was added so the "
                     "model can fall")
    elif _free_joint(model, root) is None:
        raise HeadContactError(f"the root body of the head ({spec.bodies[root].name or root!r}) hangs from the world "
                               "by a joint that is not free; the model cannot fall as a whole: give the root a "
                               "<freejoint/>")
    if timestep_s is not None and abs(float(spec.option.timestep) - float(timestep_s)) > 1e-15:
        notes.append(f"timestep {float(spec.option.timestep):g} s of the model set to {float(timestep_s):g} s "
                     "(the head pulse needs it)")
        spec.option.timestep = float(timestep_s)
    if model.nu:
        spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_ACTUATION)
        notes.append(f"{model.nu} actuator(s) passive (actuation disabled): the body falls limp")
    model = spec.compile()
    if floor is None and not _has_plane(model):
        from hertz_head_drop.engines.mujoco.model_file import add_default_plane
        add_default_plane(spec, ADDED_FLOOR)
        notes.append(f"the model has no floor plane: one was added ({ADDED_FLOOR!r}, MuJoCo's default contact "
                     "parameters, z = 0); floor=... names the model's own ground")
        model = spec.compile()
    find_floor(model, floor)     # a bad floor is refused before anything runs
    if keyframe is not None and mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, keyframe) < 0:
        keys = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_KEY, k) for k in range(model.nkey)]
        raise HeadContactError(f"keyframe {keyframe!r} is not in the model; its keyframes: "
                               + (", ".join(k or f"#{i}" for i, k in enumerate(keys)) or "none"))
    return model, notes


ADDED_FLOOR = "hhd_added_floor"


def _has_plane(model) -> bool:
    from hertz_head_drop.engines.mujoco.head_contact import collides
    return any(int(model.geom_bodyid[g]) == 0 and int(model.geom_type[g]) == int(mujoco.mjtGeom.mjGEOM_PLANE)
               and collides(model, g) for g in range(model.ngeom))


def _pose(model, keyframe: str | None) -> tuple[np.ndarray, np.ndarray]:
    if keyframe is None:
        return model.qpos0.copy(), np.zeros(model.nv)
    k = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, keyframe)
    return model.key_qpos[k].copy(), model.key_qvel[k].copy()


def _colliding(model, floor: int) -> list[int]:
    from hertz_head_drop.engines.mujoco.head_contact import collides
    return [g for g in range(model.ngeom) if int(model.geom_bodyid[g]) != 0 and collides(model, g) and g != floor]


def _set_rigid(model, qpos, qa: int, R: np.ndarray, pivot: np.ndarray, data) -> np.ndarray:
    """qpos with the free root turned by R about the world point ``pivot``."""
    q = qpos.copy()
    data.qpos[:] = q
    mujoco.mj_kinematics(model, data)
    root = int(model.jnt_bodyid[[j for j in range(model.njnt) if model.jnt_qposadr[j] == qa][0]])
    p, Rr = data.xpos[root].copy(), data.xmat[root].reshape(3, 3).copy()
    q[qa:qa + 3] = pivot + R @ (p - pivot)
    q[qa + 3:qa + 7] = mat_to_quat(R @ Rr)
    return q


def _rot(axis, deg: float) -> np.ndarray:
    a = np.asarray(axis, float) / np.linalg.norm(axis)
    t = math.radians(deg)
    K = np.array([[0, -a[2], a[1]], [a[2], 0, -a[0]], [-a[1], a[0], 0]])
    return np.eye(3) + math.sin(t) * K + (1 - math.cos(t)) * K @ K


def _distance_to_floor(model, data, geoms, floor) -> float:
    return min(float(mujoco.mj_geomDistance(model, data, int(g), int(floor), 10.0, None)) for g in geoms)


def prepare(model, body: str, scenario: Scenario | str, floor=None, keyframe: str | None = None,
            gravity_mps2: float | None = None, geoms=None) -> Fall:
    """The initial state of one scenario in the user's compiled model (module docstring);
    ``geoms``: explicit head geoms (default: every collision geom of the body's subtree)."""
    from hertz_head_drop.engines.mujoco.head_contact import resolve_geoms
    sc = parse_scenario(scenario) if isinstance(scenario, str) else scenario
    bid = find_body(model, body)
    geoms = head_geoms(model, bid) if geoms is None else resolve_geoms(model, bid, geoms)
    if not geoms:
        raise HeadContactError(f"head body {body!r} and its subtree have no collision geom")
    fl = find_floor(model, floor)
    if sc.kind == "keyframe":
        return Fall(model, *_keyframe_state(model, sc), bid, geoms, fl, sc, [])
    if sc.kind == "state":
        return Fall(model, *_read_state(model, sc.name), bid, geoms, fl, sc, [])
    jf = _free_joint(model, _root_of(model, bid))
    if jf is None:
        raise HeadContactError(f"scenario {sc.text!r} moves the model as a whole; its root needs a free joint")
    qpos, _ = _pose(model, keyframe)
    if sc.kind == "drop":
        qpos, qvel, notes = _drop_state(model, sc, bid, geoms, fl, jf, qpos, gravity_mps2)
        return Fall(model, qpos, qvel, bid, geoms, fl, sc, notes, duration_s=1.0)
    qpos, notes = _topple_state(model, sc, bid, fl, jf, qpos, keyframe)
    return Fall(model, qpos, np.zeros(model.nv), bid, geoms, fl, sc, notes)


def _keyframe_state(model, sc: Scenario) -> tuple[np.ndarray, np.ndarray]:
    kid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, sc.name)
    if kid < 0:
        keys = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_KEY, k) or f"#{k}" for k in range(model.nkey)]
        raise HeadContactError(f"scenario {sc.text!r}: keyframe {sc.name!r} is not in the model; its keyframes: "
                               + (", ".join(keys) if keys else "none (add a <key> or use drop: or topple:)"))
    return model.key_qpos[kid].copy(), model.key_qvel[kid].copy()


def _drop_state(model, sc: Scenario, bid: int, geoms, fl: int, jf: int, qpos, gravity_mps2):
    """``drop:SITE:H``: turned rigidly about the centre of mass so SITE leads, the head GAP_M above
    the floor, moving down so it touches at sqrt(2 g H). Returns (qpos, qvel, notes)."""
    from hertz_head_drop.engines.user_model import impact_direction, rotation_onto
    qa, va = int(model.jnt_qposadr[jf]), int(model.jnt_dofadr[jf])
    root = _root_of(model, bid)
    d = mujoco.MjData(model)
    d.qpos[:] = qpos
    mujoco.mj_forward(model, d)
    notes = []
    down = np.array([0.0, 0.0, -1.0])
    if sc.site == "lead":
        dvec = d.xipos[bid] - d.subtree_com[root]
        if np.linalg.norm(dvec) < 1e-9:
            R = np.eye(3)
            notes.append("the head's centre is the model's centre of mass: dropped in its pose, not turned")
        else:
            R = rotation_onto(dvec, down)
    else:
        R = rotation_onto(d.xmat[bid].reshape(3, 3) @ impact_direction(sc.site)[1], down)
    qpos = _set_rigid(model, qpos, qa, R, d.subtree_com[root].copy(), d)
    d.qpos[:] = qpos
    mujoco.mj_forward(model, d)
    qpos[qa + 2] -= _distance_to_floor(model, d, geoms, fl) - GAP_M      # the head's lowest point GAP_M up
    d.qpos[:] = qpos
    mujoco.mj_forward(model, d)
    low_other = min((_distance_to_floor(model, d, [g], fl) for g in _colliding(model, fl) if g not in geoms),
                    default=math.inf)
    if low_other < GAP_M:
        notes.append(f"with {sc.site} leading another part is at {low_other * 1e3:.1f} mm from the floor, below the "
                     "head: it may land first")
    g = float(gravity_mps2 if gravity_mps2 is not None else -model.opt.gravity[2])
    v2 = 2 * g * sc.height_m - 2 * g * GAP_M
    if v2 <= 0:
        raise HeadContactError(f"scenario {sc.text!r}: the height must exceed the {GAP_M * 1e3:g} mm start gap")
    qvel = np.zeros(model.nv)
    qvel[va + 2] = -math.sqrt(v2)
    turn = math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(R) - 1) / 2))))
    notes.append(f"turned {turn:.1f} deg rigidly so the head's {sc.site} leads, falling from {sc.height_m:g} m")
    return qpos, qvel, notes


def _topple_state(model, sc: Scenario, bid: int, fl: int, jf: int, qpos, keyframe):
    """``topple:DIR:DEG``: set on the lowest point, tilted DEG towards DIR about it (the root's +x is
    forward, +y left), the lowest point REST_GAP_M above the floor. Returns (qpos, notes)."""
    qa = int(model.jnt_qposadr[jf])
    root = _root_of(model, bid)
    d = mujoco.MjData(model)
    every = _colliding(model, fl)
    d.qpos[:] = qpos
    mujoco.mj_forward(model, d)
    qpos[qa + 2] -= _distance_to_floor(model, d, every, fl) - REST_GAP_M
    d.qpos[:] = qpos
    mujoco.mj_forward(model, d)
    fwd = d.xmat[root].reshape(3, 3)[:, 0].copy()
    fwd[2] = 0.0
    fwd = fwd / np.linalg.norm(fwd) if np.linalg.norm(fwd) > 1e-9 else np.array([1.0, 0, 0])
    left = np.cross([0.0, 0.0, 1.0], fwd)
    towards = {"forward": fwd, "back": -fwd, "left": left, "right": -left}[sc.direction]
    axis = np.cross([0.0, 0.0, 1.0], towards)       # a positive turn about it moves the top towards DIR
    ft = np.zeros(6)
    pts = []
    for gg in every:                                # the pivot: the model's lowest point (its support)
        dist = mujoco.mj_geomDistance(model, d, int(gg), int(fl), 10.0, ft)
        pts.append((dist, ft[:3].copy()))
    qpos = _set_rigid(model, qpos, qa, _rot(axis, sc.tilt_deg), min(pts, key=lambda t: t[0])[1], d)
    d.qpos[:] = qpos
    mujoco.mj_forward(model, d)
    qpos[qa + 2] -= _distance_to_floor(model, d, every, fl) - REST_GAP_M
    return qpos, [f"set on its lowest point, tilted {sc.tilt_deg:g} deg {sc.direction} about it, released at rest"
                  + (f" (keyframe {keyframe!r})" if keyframe else " (reference pose qpos0)")]


def _read_state(model, path) -> tuple[np.ndarray, np.ndarray]:
    try:
        rec = json.loads(Path(path).read_text())
        qpos = np.asarray(rec["qpos"], float)
        qvel = np.asarray(rec.get("qvel", np.zeros(model.nv)), float)
    except (OSError, ValueError, KeyError, TypeError) as e:
        raise HeadContactError(f"state file {str(path)!r} cannot be read ({type(e).__name__}: {e}); give a JSON "
                               '{"qpos": [...], "qvel": [...]}') from None
    if qpos.shape != (model.nq,) or qvel.shape != (model.nv,):
        raise HeadContactError(f"state file {str(path)!r}: qpos has {qpos.size} values and qvel {qvel.size}; the model "
                               f"has nq {model.nq} and nv {model.nv}")
    return qpos, qvel


def built_for_kg(model) -> float | None:
    """The effective mass a patched file was built for (``hertz_head_drop_m_eff_kg``), if any."""
    i = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_NUMERIC, "hertz_head_drop_m_eff_kg")
    return float(model.numeric_data[model.numeric_adr[i]]) if i >= 0 else None


def head_radii_m(model_path, body: str, package_roots=None) -> dict[str, float]:
    """Radius (m) of each head sphere geom, by label (the other head geoms are not spheres)."""
    from hertz_head_drop.engines.mujoco.model_file import load_mujoco_spec
    _, m = load_mujoco_spec(Path(model_path), package_roots)
    return {geom_label(m, g): float(m.geom_size[g][0]) for g in head_geoms(m, find_body(m, body))
            if int(m.geom_type[g]) == int(mujoco.mjtGeom.mjGEOM_SPHERE)}


def attached_count(model_path, body: str, own_geoms=None, package_roots=None) -> int:
    """How many bodies besides the head's subtree fall with the head (0: a free head on its own);
    with ``own_geoms`` (a head selected as geoms), the body's other collision geoms count too."""
    from hertz_head_drop.engines.mujoco.head_contact import collides, subtree_bodies
    from hertz_head_drop.engines.mujoco.model_file import load_mujoco_spec
    _, m = load_mujoco_spec(Path(model_path), package_roots)
    bid = find_body(m, body)
    root = _root_of(m, bid)
    n = len(subtree_bodies(m, root)) - len(subtree_bodies(m, bid))
    if own_geoms is not None:
        sub = set(subtree_bodies(m, bid))
        n += sum(1 for g in range(m.ngeom) if int(m.geom_bodyid[g]) in sub and g not in set(own_geoms)
                 and collides(m, g))
    return n
