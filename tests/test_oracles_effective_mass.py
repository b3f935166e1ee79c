"""The isolated head's strike effective mass (issue 27) against MuJoCo's own mass matrix: the
test builds the free head (COM offset, principal axes turned, body turned to the drop pose)
as MJCF and takes m_eff = 1 / (J M^-1 J^T) with J the vertical row of the contact point's
Jacobian (mj_jac, mj_solveM) at the lowest point of the sphere (its centre minus R in z)."""
from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from tests.helpers import require

mujoco = require("mujoco")

from hertz_head_drop.engines.head_geometry import Shape  # noqa: E402
from hertz_head_drop.engines.user_model import IsolatedHead  # noqa: E402


def _wxyz(rot: Rotation) -> str:
    x, y, z, w = rot.as_quat()
    return " ".join(repr(float(v)) for v in (w, x, y, z))


@pytest.mark.parametrize("seed", [7, 8, 9])
def test_strike_effective_mass_against_mujocos_mass_matrix(seed):
    rng = np.random.default_rng(seed)
    mass, R = 1.3, 0.06
    inertia = np.array([4e-3, 6e-3, 9e-3]) * (1 + 0.3 * rng.random(3))
    ipos = rng.uniform(-0.03, 0.03, 3)                 # the COM off the sphere's centre
    centre = rng.uniform(-0.02, 0.02, 3)
    iq = Rotation.random(random_state=seed)            # principal axes in the body frame
    body = Rotation.random(random_state=50 + seed)     # the drop pose
    xml = f"""<mujoco><option gravity="0 0 0"/><worldbody><body name="h" pos="0 0 1" quat="{_wxyz(body)}">
<freejoint/><inertial pos="{' '.join((repr(float(v)) for v in ipos))}" quat="{_wxyz(iq)}" mass="{mass!r}"
 diaginertia="{' '.join((repr(float(v)) for v in inertia))}"/>
<geom type="sphere" size="{R!r}" pos="{' '.join((repr(float(v)) for v in centre))}" contype="0" conaffinity="0" mass="0"/>
</body></worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    p = d.geom_xpos[0] - np.array([0, 0, R])           # the sphere's lowest point in the world
    jp, jr = np.zeros((3, m.nv)), np.zeros((3, m.nv))
    mujoco.mj_jac(m, d, jp, jr, p, 1)
    Jz = jp[2:3]
    x = np.zeros((1, m.nv))
    mujoco.mj_solveM(m, d, x, Jz)
    want = 1.0 / float((Jz @ x.T)[0, 0])
    q = iq.as_quat()
    head = IsolatedHead(engine="mujoco", model_path=None, selector="body", name="h", mass_kg=mass, mass_source="test",
                        inertia_diag=inertia, ipos=ipos, iquat=np.array([q[3], q[0], q[1], q[2]]),
                        shapes=[Shape("sphere", centre, np.eye(3), radius_m=R)], drop_rot=body.as_matrix(), contact={})
    assert want < 0.97 * mass                          # the strike is off the COM: the head turns
    # both are rigid-body algebra in double precision: measured 1e-15
    assert head.strike_effective_mass_kg() == pytest.approx(want, rel=1e-12)
