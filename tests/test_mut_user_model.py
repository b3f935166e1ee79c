"""Mutation-found gaps in engines/user_model.py's geometry (issue 27 item 1): --impact-site parsing
and its message, the minimal rotation (checked by its defining properties: it maps d onto t, is a
proper rotation, turns by acos(d.t) about an axis normal to both; antiparallel: 180 deg about the
documented axis), the turn's record, and the strike effective mass against a hand-built case."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from hertz_head_drop.engines.head_geometry import Shape
from hertz_head_drop.engines.user_model import CheckError, IsolatedHead, impact_direction, rotation_onto, turn_to_site

MSG = ("check_model: impact_site={!r}; give one of crown, forehead, occiput, left, right, underside or a direction "
       "in the head frame as x,y,z (e.g. 0,0,1 for the crown; +x forehead, +y left, +z crown)")


def test_named_sites_follow_the_head_frame_convention():
    # +x forehead, +y left, +z crown (the message's own convention)
    want = {"crown": (0, 0, 1), "forehead": (1, 0, 0), "occiput": (-1, 0, 0), "left": (0, 1, 0), "right": (0, -1, 0),
            "underside": (0, 0, -1)}
    for name, d in want.items():
        got_name, got = impact_direction(f"  {name.upper()} ")
        assert got_name == name and got.tolist() == list(map(float, d))


def test_a_direction_is_normalised_and_named_by_its_components():
    name, d = impact_direction("1, 2, 2")
    assert d.tolist() == pytest.approx([1 / 3, 2 / 3, 2 / 3], rel=1e-15)
    assert name == "direction 0.3333, 0.6667, 0.6667"


@pytest.mark.parametrize("bad", ["0,0,0", "1,2", "1,2,3,4", "a,b,c", "nan,0,1", "inf,0,0", ""])
def test_a_bad_site_is_refused_in_one_line(bad):
    with pytest.raises(CheckError) as e:
        impact_direction(bad)
    assert str(e.value) == MSG.format(bad)


def _check_rotation(R, d, t):
    d, t = np.asarray(d, float) / np.linalg.norm(d), np.asarray(t, float) / np.linalg.norm(t)
    assert R @ d == pytest.approx(t, abs=1e-12)
    assert R.T @ R == pytest.approx(np.eye(3), abs=1e-12) and np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)
    rv = Rotation.from_matrix(R).as_rotvec()
    angle = math.acos(max(-1.0, min(1.0, float(d @ t))))
    assert np.linalg.norm(rv) == pytest.approx(angle, abs=1e-9)          # minimal: the angle between them
    if angle > 1e-6:
        assert rv @ d == pytest.approx(0.0, abs=1e-9) and rv @ t == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("seed", range(6))
def test_rotation_onto_is_the_minimal_rotation(seed):
    rng = np.random.default_rng(seed)
    d, t = rng.normal(size=3) * 3, rng.normal(size=3) * 0.2          # not unit: the function normalises
    _check_rotation(rotation_onto(d, t), d, t)


def test_parallel_and_antiparallel_vectors():
    assert rotation_onto([0, 0, 2], [0, 0, 5]).tolist() == np.eye(3).tolist()
    for d, axis in (([1.0, 0, 0], [0, 1.0, 0]), ([0, 0, 1.0], [1.0, 0, 0]), ([0.95, 0.3122, 0], [0, 1.0, 0]),
                    ([0.5, 0.5, math.sqrt(0.5)], [1.0, 0, 0])):
        d = np.asarray(d) / np.linalg.norm(d)
        R = rotation_onto(d, -d)
        assert R @ d == pytest.approx(-d, abs=1e-12)
        assert np.linalg.det(R) == pytest.approx(1.0, abs=1e-12)
        e = np.asarray(axis)                      # the first of x, y not along d, made normal to d
        u = (e - (e @ d) * d) / np.linalg.norm(e - (e @ d) * d)
        assert R @ u == pytest.approx(u, abs=1e-12)                  # 180 deg about u


def _head(rot):
    return IsolatedHead(engine="mujoco", model_path=None, selector="body", name="head", mass_kg=1.0, mass_source="test",
                        inertia_diag=np.ones(3), ipos=np.zeros(3), iquat=np.array([1.0, 0, 0, 0]),
                        shapes=[Shape("sphere", np.zeros(3), np.eye(3), radius_m=0.05)], drop_rot=rot, contact={})


def test_turn_to_site_points_the_site_down_and_records_the_turn():
    R0 = Rotation.from_euler("xyz", [20, -35, 50], degrees=True).as_matrix()
    h = turn_to_site(_head(R0.copy()), "forehead")
    assert h.drop_rot @ np.array([1.0, 0, 0]) == pytest.approx([0, 0, -1.0], abs=1e-12)
    want = math.degrees(math.acos(float(R0 @ np.array([1.0, 0, 0]) @ np.array([0, 0, -1.0]))))
    assert h.site == {"site": "forehead", "direction_head_frame": [1.0, 0.0, 0.0],
                      "turn_from_reference_pose_deg": pytest.approx(want, abs=1e-9)}
    same = _head(R0.copy())
    assert turn_to_site(same, None).drop_rot.tolist() == R0.tolist() and same.site == {}


def test_strike_effective_mass_by_hand():
    """A 2 kg point-inertia head, COM at the origin, a sphere of radius 0.1 m centred 0.06 m forward:
    the lowest point is r = (0.06, 0, -0.1); n = z; r x n = (0, -0.06, 0); I_yy = 0.01 kg m^2:
    m_eff = 1 / (1/2 + 0.06^2 / 0.01) = 1 / 0.86."""
    h = _head(np.eye(3))
    h.mass_kg, h.inertia_diag = 2.0, np.array([0.02, 0.01, 0.03])
    h.shapes = [Shape("sphere", np.array([0.06, 0, 0]), np.eye(3), radius_m=0.1)]
    assert h.strike_effective_mass_kg() == pytest.approx(1 / 0.86, rel=1e-12)
    h.ipos = np.array([0.06, 0, 0])              # centred under the COM: the full mass
    assert h.strike_effective_mass_kg() == pytest.approx(2.0, rel=1e-12)
