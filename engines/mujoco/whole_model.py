"""MuJoCo ``--whole-model``: the user's whole model freed and posed to fall head first.

:func:`prepare_whole_model` returns a :class:`WholeModel` (compiled model, start pose, the
head's body and geoms); :mod:`engines.mujoco.whole_drop` drops it. Lengths m, masses kg.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from hertz_head_drop.engines.base import GAP_M
from hertz_head_drop.engines.head_geometry import lowest_point, mat_to_quat
from hertz_head_drop.engines.mujoco.model_file import _add_pair, _mj, _urdf_root_link, add_default_plane, load_mujoco_spec
from hertz_head_drop.engines.user_model import CheckError, IsolatedHead, _one_line, rotation_onto

WHOLE_MODEL_FLOOR = "check_whole_model_floor"


@dataclass
class WholeModel:
    """The user's full MuJoCo model, ready to drop with the head leading."""

    model: Any
    head_body_id: int
    head_body: str
    root_body: str
    root_id: int
    head_geoms: list[int]
    floor_id: int
    qpos_start: np.ndarray          # head-leading pose, lowest head point at z = gap
    free_dof: int                   # qvel address of the root free joint
    head_point_local: np.ndarray    # the measured point (head COM) in the head body frame
    head_mass_kg: float             # the isolated head's mass (IsolatedHead.mass_kg)
    head_body_mass_kg: float        # mass of the body owning the head geoms
    total_mass_kg: float            # the whole model (root subtree)
    rotation_deg: float
    gap_m: float
    notes: list[str] = field(default_factory=list)


def _name_geoms(spec, head: IsolatedHead) -> list[str]:
    """Name the head geoms (to find them after recompiling) and every other unnamed geom by its
    index in the user's model (a floor added to the world would shift every later index by one)."""
    head_names = []
    for k, r in enumerate(head.records):
        sg = spec.geom(r["name"]) if r["named"] else spec.geoms[r["id"]]
        if not r["named"]:
            sg.name = f"check_head_geom{k}"
        head_names.append(sg.name)
    for i, sg in enumerate(spec.geoms):
        if not sg.name:
            sg.name = f"geom#{i}"
    return head_names


def _free_root(spec, model, head: IsolatedHead, root: int, notes: list[str]) -> str:
    """The root body free to fall: a free joint added if it has no joint; its name."""
    mujoco = _mj()
    sroot = spec.bodies[root]
    root_name = sroot.name or f"body{root}"
    jtypes = [int(model.jnt_type[j]) for j in range(model.njnt) if int(model.jnt_bodyid[j]) == root]
    if jtypes and jtypes != [int(mujoco.mjtJoint.mjJNT_FREE)] and head.model_path.suffix.lower() == ".urdf":
        fused = _urdf_root_link(head.model_path)
        raise CheckError(f"check_model: whole_model=True: MuJoCo's URDF reader fused the URDF root link {fused!r} into the "
                         f"world (a URDF root has no floating joint), so body {root_name!r} hangs from the world by its "
                         f"joint and the model cannot fall as a whole; join {fused!r} to a dummy root link by a joint of "
                         "type floating, or convert the model to MJCF with a <freejoint/> in its root body")
    if jtypes and jtypes != [int(mujoco.mjtJoint.mjJNT_FREE)]:
        raise CheckError(f"check_model: whole_model=True: the root body {root_name!r} has its own non-free joints "
                         f"({len(jtypes)}); it needs a free joint or none (one is then added)")
    if not jtypes:
        sroot.add_freejoint(name="check_whole_model_free")
        notes.append(f"whole_model: the root body {root_name!r} had no free joint; one was added")
    return root_name


def _stop_other_collisions(spec, model, root: int, notes: list[str]) -> None:
    """Everything that is not the head's own tree stops colliding (the plane below is the only floor)."""
    mujoco = _mj()
    off = [g for g in spec.worldbody.geoms if g.contype or g.conaffinity]
    for g in off:
        g.contype, g.conaffinity = 0, 0
    if off:
        notes.append("whole_model: the model's own world geoms stop colliding ("
                     + ", ".join(g.name or "unnamed" for g in off) + "); the drop uses its own plane")
    others = [b for i, b in enumerate(spec.bodies) if i > 0 and model.body_parentid[i] == 0 and i != root]
    for b in others:
        for g in b.find_all(mujoco.mjtObj.mjOBJ_GEOM):
            g.contype, g.conaffinity = 0, 0
    if others:
        notes.append("whole_model: other top-level bodies kept but not colliding: "
                     + ", ".join(b.name or "unnamed" for b in others))


def _remake_pairs(spec, head_names: list[str], reference: bool, notes: list[str]) -> None:
    """Pairs with the model's (now silent) world geoms deleted; the head's own pair with the
    model's floor re-made with the drop's plane (none for the force-law reference)."""
    off_names = {g.name for g in spec.worldbody.geoms if g.name}   # pairs count even with contype 0
    remake = []
    for p in list(spec.pairs):
        if p.geomname1 in off_names or p.geomname2 in off_names:
            own = p.geomname2 if p.geomname1 in off_names else p.geomname1
            if own in head_names:   # the head's own pair with the model's floor: re-made with the drop's plane
                remake.append((own, {"condim": p.condim, "solref": list(p.solref), "solimp": list(p.solimp),
                                     "solreffriction": list(p.solreffriction), "friction": list(p.friction),
                                     "margin": p.margin, "gap": p.gap}))
            spec.delete(p)
    if not reference:   # (an <exclude> does not stop an explicit pair: the reference gets none)
        for own, pr in remake:
            _add_pair(spec, own, WHOLE_MODEL_FLOOR, pr)
    if remake:
        notes.append("whole_model: the head's <pair> with the model's floor re-made with the drop's plane ("
                     + ", ".join(o for o, _ in remake) + ")" + (" (left out of the force-law reference)"
                                                                 if reference else ""))


def _drop_scene(spec, model, bid: int, timestep_s: float, gravity_mps2: float, reference: bool,
                notes: list[str]) -> None:
    """The drop's plane, timestep and gravity; the head-floor contact excluded for the reference;
    actuators passive."""
    mujoco = _mj()
    add_default_plane(spec, WHOLE_MODEL_FLOOR)   # MuJoCo's built-in geom defaults, as the isolated drop's plane
    spec.option.timestep = float(timestep_s)
    spec.option.gravity = [0.0, 0.0, -gravity_mps2]
    if reference:
        from hertz_head_drop.engines.mujoco.hertz_contact import exclude_head_floor
        exclude_head_floor(spec, spec.bodies[bid].name or _name_body(spec.bodies[bid], bid))
    if model.nu:
        spec.option.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_ACTUATION)
        notes.append(f"whole_model: {model.nu} actuator(s) passive (actuation disabled: no motor force, no servo bias)")


def _limit_note(m, notes: list[str]) -> None:
    """Note joints outside their range in qpos0 (their limits act from the start)."""
    mujoco = _mj()
    lim = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, j) or f"joint{j}" for j in range(m.njnt)
           if m.jnt_limited[j] and m.jnt_type[j] in (2, 3)
           and not (m.jnt_range[j, 0] <= m.qpos0[m.jnt_qposadr[j]] <= m.jnt_range[j, 1])]
    if lim:
        notes.append("whole_model: joint(s) outside their range in the reference pose qpos0 (their limits act from "
                     "the start): " + ", ".join(lim))


def _head_leading_pose(m, d, head: IsolatedHead, bid: int, root: int, gap_m: float, notes: list[str]):
    """(qpos, rotation deg): the model turned rigidly about its COM (the minimal rotation taking the
    COM-to-head direction, or the impact site's, straight down) with the head's lowest point
    ``gap_m`` above the plane."""
    jfree = next(j for j in range(m.njnt) if int(m.jnt_bodyid[j]) == root)
    qa = int(m.jnt_qposadr[jfree])
    com = d.subtree_com[root].copy()
    Rh0 = d.xmat[bid].reshape(3, 3).copy()
    c_head = d.xpos[bid] + Rh0 @ head.ipos
    dvec = c_head - com
    if head.site:   # --impact-site: that point of the head strikes, the body turned to bring it down
        R = rotation_onto(Rh0 @ np.asarray(head.site["direction_head_frame"], float), np.array([0.0, 0.0, -1.0]))
        notes.append(f"whole_model: turned so that the impact site ({head.site['site']}) strikes, not head-leading "
                     "along the line from the centre of mass")
    elif np.linalg.norm(dvec) < 1e-9:
        # the head's centre is the whole model's (a free head): no head-leading direction, keep the pose
        R = np.eye(3)
        notes.append("whole_model: the head's centre is the whole model's centre of mass; dropped in its "
                     "reference pose")
    else:
        R = rotation_onto(dvec, np.array([0.0, 0.0, -1.0]))
    rot_deg = math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(R) - 1) / 2))))
    z_low = lowest_point(head.shapes, R @ Rh0)["z_lowest_m"]
    p_h = com + R @ (d.xpos[bid] - com)
    shift = np.array([-com[0], -com[1], gap_m - (p_h[2] + z_low)])
    qpos = m.qpos0.copy()
    qpos[qa:qa + 3] = com + R @ (d.xpos[root] - com) + shift
    qpos[qa + 3:qa + 7] = mat_to_quat(R @ d.xmat[root].reshape(3, 3))
    return qpos, rot_deg


def prepare_whole_model(head: IsolatedHead, timestep_s: float, gravity_mps2: float, gap_m: float = GAP_M,
                        reference: bool = False) -> WholeModel:
    """Load the user's whole model with MjSpec, free its root body (a free joint is added if
    it has none), turn it rigidly (minimal rotation about its COM in the reference pose qpos0)
    so that the direction from the whole model's COM to the head's COM points straight down,
    and place it with the head's lowest point ``gap_m`` above a plane like the isolated drop's.
    World geoms and other top-level bodies stop colliding; actuators are disabled.
    ``reference=True``: the native contact between the head body and the world is excluded,
    for the exact force-law reference (:class:`engines.mujoco.hertz_contact.HertzForce`)."""
    mujoco = _mj()
    if head.engine != "mujoco":
        raise CheckError("check_model: whole_model=True is MuJoCo only; use engine=mujoco with an MJCF model")
    spec, model = load_mujoco_spec(head.model_path)
    notes: list[str] = []
    bid = int(model.geom_bodyid[int(head.records[0]["id"])])
    if bid == 0:
        raise CheckError("check_model: whole_model=True: the head geoms belong to the world body; nothing can fall")
    root = bid
    while int(model.body_parentid[root]) != 0:
        root = int(model.body_parentid[root])
    bname = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, bid) or f"body{bid}"
    head_names = _name_geoms(spec, head)
    root_name = _free_root(spec, model, head, root, notes)
    _stop_other_collisions(spec, model, root, notes)
    _remake_pairs(spec, head_names, reference, notes)
    _drop_scene(spec, model, bid, timestep_s, gravity_mps2, reference, notes)
    try:
        m = spec.compile()
    except Exception as e:
        raise CheckError(f"check_model: whole_model=True: the freed model does not compile: {_one_line(e)}") from None
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    jfree = next(j for j in range(m.njnt) if int(m.jnt_bodyid[j]) == root)
    _limit_note(m, notes)
    qpos, rot_deg = _head_leading_pose(m, d, head, bid, root, gap_m, notes)
    floor_id = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, WHOLE_MODEL_FLOOR)
    gids = [mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, n) for n in head_names]
    return WholeModel(m, bid, bname, root_name, root, gids, floor_id, qpos, int(m.jnt_dofadr[jfree]),
                      np.asarray(head.ipos, float).copy(), head.mass_kg, float(m.body_mass[bid]),
                      float(m.body_subtreemass[root]), rot_deg, gap_m, notes)


def _name_body(sbody, bid: int) -> str:
    sbody.name = f"check_whole_model_body{bid}"
    return sbody.name
