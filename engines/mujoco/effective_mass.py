"""Effective mass (kg) the head contact sees at touchdown: the isolated head and the whole
model (``1/(n^T J M^-1 J^T n)``, :func:`engines.mujoco.hertz_contact.effective_mass`)."""
from __future__ import annotations

import numpy as np

from hertz_head_drop.engines.mujoco.equivalent_sphere import equivalent_contact_point, uses_equivalent_sphere
from hertz_head_drop.engines.mujoco.isolate import build_mujoco_drop
from hertz_head_drop.engines.mujoco.model_file import _mj
from hertz_head_drop.engines.user_model import IsolatedHead
from hertz_head_drop.scenes.defaults import DEFAULT_TIMESTEP_S


def isolated_effective_mass(head: IsolatedHead) -> float:
    """Effective mass (kg) of the isolated head's contact with the plane at touchdown (its
    reference-pose orientation, lowest point on the plane): ``1/(n^T J M^-1 J^T n)``; the
    head's mass when the lowest point is straight below its centre of mass."""
    from hertz_head_drop.engines.mujoco.hertz_contact import deepest_point, effective_mass
    mujoco = _mj()
    model, _ = build_mujoco_drop(head, DEFAULT_TIMESTEP_S, 9.81, gap_m=0.0)   # (mj_forward: the timestep is unused)
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    _, p, _ = deepest_point(model, data, range(1, model.ngeom), 0)
    if uses_equivalent_sphere(head):   # --apply strikes the equivalent sphere: its contact point
        p = data.xpos[1] + data.xmat[1].reshape(3, 3) @ equivalent_contact_point(head, head.drop_rot)
    return effective_mass(model, data, 1, p)


def whole_strike_rot(wm) -> np.ndarray:
    """The head body's world rotation in the whole model's drop pose ``qpos_start``."""
    mujoco = _mj()
    d = mujoco.MjData(wm.model)
    d.qpos[:] = wm.qpos_start
    mujoco.mj_kinematics(wm.model, d)
    return d.xmat[wm.head_body_id].reshape(3, 3).copy()


def whole_effective_mass(wm, head: IsolatedHead | None = None) -> float:
    """Effective mass (kg) of the whole model's head contact at its touchdown pose ``qpos_start``
    (at the equivalent sphere's contact point when ``head`` is given and --apply uses one)."""
    from hertz_head_drop.engines.mujoco.hertz_contact import deepest_point, effective_mass
    mujoco = _mj()
    d = mujoco.MjData(wm.model)
    d.qpos[:] = wm.qpos_start
    mujoco.mj_forward(wm.model, d)
    _, p, g = deepest_point(wm.model, d, wm.head_geoms, wm.floor_id)
    b = int(wm.model.geom_bodyid[g])
    if head is not None and uses_equivalent_sphere(head):
        b = wm.head_body_id
        R = d.xmat[b].reshape(3, 3)
        p = d.xpos[b] + R @ equivalent_contact_point(head, R)
    return effective_mass(wm.model, d, b, p)
