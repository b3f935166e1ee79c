"""The whole-model patch's damping rescaling (issue 27): ``calibrate_for_mass`` re-fits S on a
free sphere of the effective mass and rescales the exported damping D so that the contact's
damping force in newtons is the exported one (the export's mass rule: F = m (d/dmax)^2 S x +
m (d/dmax) D xdot + m d g, so D' = D m / m_eff). The oracle is MuJoCo itself, in the test's
own models: dF/dxdot at one penetration, from mj_contactForce, divided by the impedance ratio
d/dmax that MuJoCo reports for that constraint (efc_KBIP)."""
from __future__ import annotations

import numpy as np
import pytest

from tests.helpers import require

mujoco = require("mujoco")

from hertz_head_drop.engines.mujoco.patch import calibrate_for_mass  # noqa: E402
from hertz_head_drop.scenes import registry  # noqa: E402

SOLREF = [-80630.985155, -58.71221]          # a damped 9mo class (the report's e = 0.75 fit, rounded)
SOLIMP = [0.176741, 0.5, 0.118205, 0.001, 10.6812]


def _damping_N_s_per_m(mass, solref, solimp, R, x=0.008):
    """(dF/dxdot) / (d/dmax) of the normal contact force of a free sphere at penetration x."""
    I = 0.4 * mass * R * R
    m = mujoco.MjModel.from_xml_string(f"""<mujoco><option timestep="0.0001" gravity="0 0 0"/><worldbody>
<geom type="plane" size="1 1 .1" condim="1"/><body pos="0 0 {R - x!r}"><freejoint/>
<inertial pos="0 0 0" mass="{mass!r}" diaginertia="{I!r} {I!r} {I!r}"/>
<geom type="sphere" size="{R!r}" condim="1" priority="1" solref="{solref[0]!r} {solref[1]!r}"
 solimp="{' '.join(map(repr, solimp))}"/></body></worldbody></mujoco>""")
    d = mujoco.MjData(m)
    f = []
    for xdot in (1.0, 2.0):          # penetration rate: the sphere moving down
        mujoco.mj_resetData(m, d)
        d.qvel[2] = -xdot
        mujoco.mj_forward(m, d)
        assert d.ncon == 1
        out = np.zeros(6)
        mujoco.mj_contactForce(m, d, 0, out)
        f.append(out[0])
        imp = float(d.efc_KBIP[0, 2])
    return (f[1] - f[0]) / (2.0 - 1.0) / (imp / solimp[1])


def test_patched_damping_keeps_the_exported_damping_force():
    s = registry.drop("9mo", "aluminium", 0.3)
    m, R = s.mass_kg, s.head.radius_m
    params = {"subject": "9mo", "surface": "aluminium", "timestep_s": 1e-4, "heights_m": [0.3], "mass_kg": m,
              "contact_stiffness_N_per_m1.5": s.stiffness_N_per_m1p5, "solref": SOLREF, "solimp": SOLIMP,
              "parameters": {"condim": 1, "cone": "elliptic", "integrator": "implicitfast", "solver": "Newton"}}
    exported = _damping_N_s_per_m(m, SOLREF, SOLIMP, R)
    # MuJoCo's damping, per unit of d/dmax, is m |D| (contact facts: B = D/dmax, force m d B xdot):
    # measured 1e-16 here and 1e-15 for the patched contact below
    assert exported == pytest.approx(m * abs(SOLREF[1]), rel=1e-12)
    for m_eff in (0.6 * m, 1.5 * m):
        p = calibrate_for_mass(params, m_eff)
        patched = _damping_N_s_per_m(m_eff, p["solref"], p["solimp"], R)
        assert patched == pytest.approx(exported, rel=1e-12)
