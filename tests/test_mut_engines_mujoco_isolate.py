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


LIGHT = """<mujoco><worldbody><geom name="floor" type="plane" size="1 1 .1"/>
<body name="skull" pos="0 0 0.3"><freejoint/>
<inertial pos="0.01 0 0" mass="0.5" diaginertia="0.001 0.002 0.003"/>
<geom name="s" type="sphere" size="0.05" density="1050"/></body></worldbody></mujoco>"""


def test_a_light_heads_given_mass_scales_its_own_inertia(tmp_path):
    """A 0.5 kg head (below 1 kg) with an explicit <inertial>: mass_kg=1.0 doubles the model's own
    inertia and keeps its COM (not the sphere's uniform-density inertia at its centre)."""
    p = tmp_path / "light.xml"
    p.write_text(LIGHT)
    head = isolate_mujoco(p, body="skull", mass_kg=1.0)
    assert head.mass_kg == 1.0
    assert sorted(head.inertia_diag.tolist()) == pytest.approx([0.002, 0.004, 0.006], rel=1e-9)
    assert head.ipos.tolist() == pytest.approx([0.01, 0.0, 0.0], abs=1e-12)


def test_a_geoms_density_mass_near_its_light_bodys_is_not_flagged(tmp_path):
    """geom=s alone: 1050 kg/m^3 x 4/3 pi 0.05^3 = 0.550 kg against its 0.5 kg body, a ratio of 1.1:
    no implausible-mass note (the ratio is to the body's mass, whatever its size)."""
    p = tmp_path / "light.xml"
    p.write_text(LIGHT)
    head = isolate_mujoco(p, geom="s")
    assert head.mass_kg == pytest.approx(1050 * 4 / 3 * math.pi * 0.05 ** 3, rel=1e-9)
    assert not any("implausible head mass" in n for n in head.notes)


def test_a_drop_without_a_rebound_runs_for_the_gap_fall_and_the_duration_and_names_its_start(head):
    """(Unseen-sample survivors, 2026-12-18.) A duration shorter than the contact (1 ms of a ~10 ms
    pulse): no rebound, so the drop runs the gap's free fall, t_gap = (sqrt(v2 + 2 g gap) - sqrt(v2)) / g,
    plus the duration, one sample per step; the record names the touchdown height."""
    h, g, dt, gap = 0.3, 9.81, 1e-5, 0.001
    tr = simulate_mujoco(head, h, dt, g, 0.001, gap_m=gap)
    v2 = 2 * g * h - 2 * g * gap
    t_gap = (math.sqrt(v2 + 2 * g * gap) - math.sqrt(v2)) / g
    assert not tr.info["rebounded"]
    assert len(tr.t_s) == int(math.ceil((t_gap + 0.001) / dt)) + 1
    assert tr.info["z_touch_m"] == pytest.approx(0.07, rel=1e-9)
