"""Mutation-found gaps in engines/mujoco/isolate.py (issue 27 item 1): the isolated drop's touchdown
speed (the start gap's free fall, closed form), its record, the model's default solver and body name.
Oracle: sqrt(2 g h) and the values written here; MuJoCo's own compiled model."""
from __future__ import annotations

import math

import numpy as np
import pytest

from tests.helpers import require

mujoco = require("mujoco")

from hertz_head_drop.engines.mujoco.isolate import build_mujoco_drop, isolate_mujoco, simulate_mujoco  # noqa: E402

MODEL = """<mujoco><worldbody><geom name="floor" type="plane" size="1 1 .1"/>
<body name="skull" pos="0 0 0.3"><freejoint/><geom name="s" type="sphere" size="0.07" mass="1.2"/></body>
</worldbody></mujoco>"""


@pytest.fixture(scope="module")
def head(tmp_path_factory):
    p = tmp_path_factory.mktemp("iso") / "m.xml"
    p.write_text(MODEL)
    return isolate_mujoco(p, body="skull")


@pytest.mark.parametrize("gap_m", [0.001, 0.02])
def test_the_head_reaches_the_plane_at_the_drops_speed(head, gap_m):
    """From the start gap, the free fall brings the head to the plane at sqrt(2 g h): the speed at the
    first sample in contact, back-extrapolated by gravity to x = 0, within 1e-6 relative."""
    h, g, dt = 0.3, 9.81, 1e-5
    tr = simulate_mujoco(head, h, dt, g, 0.001, gap_m=gap_m)
    i = int(np.argmax(tr.x_m > 0))
    v_before = tr.v_mps[i - 1]                 # last free-flight sample (no contact force yet)
    x_before = tr.x_m[i - 1]                   # < 0: above the plane
    v_touch = math.sqrt(v_before ** 2 + 2 * g * (-x_before))
    assert v_touch == pytest.approx(math.sqrt(2 * g * h), rel=1e-6)
    assert tr.info["timestep_s"] == dt and tr.info["gap_m"] == gap_m and tr.contact_gravity is True


def test_the_drop_model_defaults_to_newton_and_names_the_head_body(head):
    model, _ = build_mujoco_drop(head, 1e-4, 9.81)
    assert model.opt.solver == mujoco.mjtSolver.mjSOL_NEWTON
    assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "head") == 1
