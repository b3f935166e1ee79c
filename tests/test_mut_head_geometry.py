"""Mutation-found gaps in engines/head_geometry.py (issue 27 item 1): quaternion conversions and the
tilt against scipy's Rotation, the radii of two curvatures by hand, lowest_point's record for shapes
whose answer is known in closed form (sphere, ellipsoid pole, box face and edge, cylinder upright and
lying, capsule), a mesh's quadric fit on vertices sampled from a sphere, and the touching tolerance."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from hertz_head_drop.engines.head_geometry import (Shape, lowest_point, lowest_point_body, mat_to_quat, quat_to_mat,
                                                   radii_from_curvatures, tilt_deg)


def _wxyz(r):
    x, y, z, w = r.as_quat()
    return np.array([w, x, y, z])


@pytest.mark.parametrize("seed", range(5))
def test_quaternions_and_tilt_against_scipy(seed):
    r = Rotation.random(random_state=seed)
    q = _wxyz(r) * 2.5                                   # not unit: normalised by quat_to_mat
    assert quat_to_mat(q) == pytest.approx(r.as_matrix(), abs=1e-12)
    q2 = mat_to_quat(r.as_matrix())
    assert abs(float(q2 @ _wxyz(r))) == pytest.approx(1.0, abs=1e-12)       # the same rotation (q or -q)
    assert np.linalg.norm(q2) == pytest.approx(1.0, abs=1e-12)
    r0 = Rotation.random(random_state=seed + 10)
    want = math.degrees((r * r0.inv()).magnitude())
    assert tilt_deg(_wxyz(r), _wxyz(r0)) == pytest.approx(want, abs=1e-7)


def test_mat_to_quat_near_180_degrees():
    for axis in np.eye(3):
        R = Rotation.from_rotvec(math.pi * axis).as_matrix()
        q = mat_to_quat(R)
        assert quat_to_mat(q) == pytest.approx(R, abs=1e-12)


def test_radii_from_curvatures_by_hand():
    assert radii_from_curvatures(10.0, 40.0) == pytest.approx((2 / 50, 1 / 20), rel=1e-15)
    assert radii_from_curvatures(0.0, 0.0) == (math.inf, math.inf)            # flat
    assert radii_from_curvatures(math.inf, math.inf) == (0.0, 0.0)            # an edge or corner
    assert radii_from_curvatures(10.0, 0.0) == (0.2, math.inf)                # a line contact: no Gaussian radius
    assert radii_from_curvatures(-10.0, 30.0) == (0.1, math.inf)              # saddle
    assert radii_from_curvatures(-10.0, -30.0) == (math.inf, math.inf)        # concave


def test_lowest_point_records_in_closed_form():
    s = lowest_point([Shape("sphere", np.array([0, 0, 0.02]), np.eye(3), radius_m=0.05, name="skull")])
    assert s["z_lowest_m"] == pytest.approx(-0.03, abs=1e-15) and s["touching"] == ["skull"] and s["is_sphere"]
    assert s["principal_radii_m"] == pytest.approx([0.05, 0.05]) and s["effective_radius_m"] == pytest.approx(0.05)
    assert s["gaussian_radius_m"] == pytest.approx(0.05) and s["equal_principal_curvatures"] and s["n_touching"] == 1
    # ellipsoid pole: semi-axes a, b, c: radii of curvature a^2/c and b^2/c at the pole (0, 0, -c)
    e = lowest_point([Shape("ellipsoid", np.zeros(3), np.eye(3), semi_axes_m=np.array([0.08, 0.06, 0.05]))])
    assert e["z_lowest_m"] == pytest.approx(-0.05, rel=1e-12)
    assert sorted(e["principal_radii_m"]) == pytest.approx(sorted([0.06 ** 2 / 0.05, 0.08 ** 2 / 0.05]), rel=1e-12)
    assert e["gaussian_radius_m"] == pytest.approx(0.06 * 0.08 / 0.05, rel=1e-12) and not e["is_sphere"]
    assert not e["equal_principal_curvatures"]
    box = lowest_point([Shape("box", np.zeros(3), np.eye(3), half_extents_m=np.array([0.1, 0.2, 0.3]))])
    assert box["z_lowest_m"] == pytest.approx(-0.3) and box["effective_radius_m"] == math.inf
    tilt = Rotation.from_euler("x", 45, degrees=True).as_matrix()
    edge = lowest_point([Shape("box", np.zeros(3), np.eye(3), half_extents_m=np.array([0.1, 0.2, 0.3]))], tilt)
    assert edge["z_lowest_m"] == pytest.approx(-(0.2 + 0.3) / math.sqrt(2), rel=1e-12)
    assert edge["effective_radius_m"] == 0.0 and edge["gaussian_radius_m"] == 0.0
    up = lowest_point([Shape("cylinder", np.zeros(3), np.eye(3), radius_m=0.04, half_length_m=0.1)])
    assert up["z_lowest_m"] == pytest.approx(-0.1) and up["effective_radius_m"] == math.inf
    lying = Rotation.from_euler("y", 90, degrees=True).as_matrix()
    cyl = lowest_point([Shape("cylinder", np.zeros(3), lying, radius_m=0.04, half_length_m=0.1)])
    assert cyl["z_lowest_m"] == pytest.approx(-0.04, abs=1e-15) and cyl["principal_radii_m"] == [0.04, math.inf]
    cap = lowest_point([Shape("capsule", np.zeros(3), np.eye(3), radius_m=0.04, half_length_m=0.1)], tilt)
    assert cap["z_lowest_m"] == pytest.approx(-0.1 / math.sqrt(2) - 0.04, rel=1e-12)
    assert cap["principal_radii_m"] == pytest.approx([0.04, 0.04])


def test_the_touching_tolerance_and_the_lowest_of_several():
    a = Shape("sphere", np.array([0.0, 0, 0.0]), np.eye(3), radius_m=0.05, name="a")
    b = Shape("sphere", np.array([0.1, 0, 0.0]), np.eye(3), radius_m=0.05, name="b")
    c = Shape("sphere", np.array([0.2, 0, -0.01]), np.eye(3), radius_m=0.05, name="c")
    both = lowest_point([a, b])
    assert both["touching"] == ["a", "b"] and both["n_touching"] == 2 and not both["is_sphere"]
    low = lowest_point([a, b, c])
    assert low["touching"] == ["c"] and low["z_lowest_m"] == pytest.approx(-0.06)


def test_mesh_curvature_of_a_sampled_sphere():
    """Vertices on a sphere of radius 0.1 m: the quadric fit at the lowest vertex gives 1/R twice."""
    rng = np.random.default_rng(3)
    v = rng.normal(size=(4000, 3))
    v = 0.1 * v / np.linalg.norm(v, axis=1)[:, None]
    v = np.vstack([v, [[0, 0, -0.1]]])
    m = lowest_point([Shape("mesh", np.zeros(3), np.eye(3), vertices_m=v)])
    assert m["z_lowest_m"] == pytest.approx(-0.1, abs=1e-15)
    assert m["principal_curvatures_per_m"] == pytest.approx([10.0, 10.0], rel=2e-2)
    few = lowest_point([Shape("mesh", np.zeros(3), np.eye(3), vertices_m=v[:4])])
    assert all(math.isnan(k) for k in few["principal_curvatures_per_m"])
    assert few["curvature_note"] == "mesh: too few vertices for a quadric fit"


@pytest.mark.parametrize("axis", ["x", "y", "z"])
@pytest.mark.parametrize("angle_deg", [150.0, 179.0, 180.0])
def test_mat_to_quat_on_every_branch(axis, angle_deg):
    """Half-turns and near-half-turns about each axis have a negative trace, so each of the three
    branches on the largest diagonal element is taken; a tilt to a small extra turn about another
    axis gives the scipy magnitude of the relative rotation, the reference quaternion not unit."""
    r = Rotation.from_euler(axis, angle_deg, degrees=True) * Rotation.from_euler("xyz", [3.0, -2.0, 1.0], degrees=True)
    q = mat_to_quat(r.as_matrix())
    assert abs(float(q @ _wxyz(r))) == pytest.approx(1.0, abs=1e-12)
    assert np.linalg.norm(q) == pytest.approx(1.0, abs=1e-14)
    r1 = r * Rotation.from_euler("y" if axis != "y" else "z", 7.0, degrees=True)
    assert tilt_deg(_wxyz(r1), 3.0 * q) == pytest.approx(7.0, abs=1e-9)


def test_a_box_face_down_touches_at_the_face_centre_and_a_capsule_lies_on_a_line():
    box = Shape(kind="box", pos_m=np.zeros(3), rot=np.eye(3), half_extents_m=(0.05, 0.06, 0.07))
    p = lowest_point_body([box], np.eye(3))
    assert p == pytest.approx([0.0, 0.0, -0.07], abs=1e-15)
    lying = Rotation.from_euler("y", 90, degrees=True).as_matrix()
    cap = Shape(kind="capsule", pos_m=np.zeros(3), rot=np.eye(3), radius_m=0.04, half_length_m=0.05)
    rec = lowest_point([cap], lying)
    assert rec["z_lowest_m"] == pytest.approx(-0.04, abs=1e-15)
    assert rec["principal_curvatures_per_m"] == pytest.approx([1 / 0.04, 0.0], rel=1e-15)
    assert rec["principal_radii_m"] == [pytest.approx(0.04, rel=1e-15), math.inf]
    assert rec["effective_radius_m"] == pytest.approx(0.08, rel=1e-15) and rec["gaussian_radius_m"] == math.inf
    assert rec["curvature_note"] == "capsule lying: line contact"


def test_a_box_on_its_edge_is_an_edge_contact():
    """Turned 45 degrees about x, the box rests on an edge: lowest z = -(b + c)/sqrt(2), infinite
    curvatures, zero radii, and the note says edge/corner (a face down says face)."""
    box = Shape(kind="box", pos_m=np.zeros(3), rot=np.eye(3), half_extents_m=(0.05, 0.06, 0.07))
    rec = lowest_point([box], Rotation.from_euler("x", 45, degrees=True).as_matrix())
    assert rec["z_lowest_m"] == pytest.approx(-(0.06 + 0.07) / math.sqrt(2), rel=1e-14)
    assert rec["curvature_note"] == "box edge/corner" and rec["principal_curvatures_per_m"] == [math.inf, math.inf]
    assert lowest_point([box])["curvature_note"] == "box face"


# ---- survivors of an unseen 1/10 sample (offset 5) of 2026-12-18 ----------------------------------
def _saddle():
    """A mesh patch z = (x^2 - y^2) / (5 cm) on |x| <= 5 cm, 0 <= y <= 5 cm: lowest at its y = 5 cm
    edge, where it curves up along x (k = +40 /m) and down along y (k = -40 /m)."""
    x, y = np.meshgrid(np.linspace(-1, 1, 21), np.linspace(0, 1, 11))
    v = np.c_[x.ravel(), y.ravel(), (x ** 2 - y ** 2).ravel()] * 0.05
    return Shape(kind="mesh", pos_m=np.zeros(3), rot=np.eye(3), vertices_m=v, name="saddle")


def test_a_saddle_shaped_lowest_point_is_no_convex_contact():
    r = lowest_point([_saddle()])
    k1, k2 = r["principal_curvatures_per_m"]
    assert (k1, k2) == (pytest.approx(40.0, rel=1e-9), pytest.approx(-40.0, rel=1e-9))
    assert r["curvature_note"] == ("mesh: quadric fit to the 40 vertices nearest the lowest; the fitted surface is "
                                   "concave or saddle-shaped there (a negative curvature): not a convex Hertz point "
                                   "contact, so its radii are reported as inf")
    assert r["effective_radius_m"] == math.inf and r["gaussian_radius_m"] == math.inf


def test_a_mesh_and_an_upright_cylinder_touch_at_their_lowest_face_centres():
    """A cube mesh (10 cm, centre 1 cm up) touches with its lowest face: the mean of its four lowest
    vertices; an upright cylinder with its flat end: the end's centre (no radial direction)."""
    cube = np.array([[i, j, k] for i in (-1, 1) for j in (-1, 1) for k in (-1, 1)], float) * 0.05
    mesh = Shape(kind="mesh", pos_m=np.array([0.0, 0.0, 0.01]), rot=np.eye(3), vertices_m=cube)
    np.testing.assert_allclose(lowest_point_body([mesh], np.eye(3)), [0.0, 0.0, -0.04], atol=1e-15)
    cyl = Shape(kind="cylinder", pos_m=np.zeros(3), rot=np.eye(3), radius_m=0.04, half_length_m=0.06)
    np.testing.assert_allclose(lowest_point_body([cyl], np.eye(3)), [0.0, 0.0, -0.06], atol=1e-15)


@pytest.mark.parametrize("deg, note", [(90, "cylinder lying: line contact"), (30, "cylinder rim edge"),
                                       (0, "cylinder upright: flat face")])
def test_a_cylinders_contact_is_named(deg, note):
    R = Rotation.from_euler("x", deg, degrees=True).as_matrix()
    assert lowest_point([Shape(kind="cylinder", pos_m=np.zeros(3), rot=R, radius_m=0.04,
                               half_length_m=0.06)])["curvature_note"] == note


def test_radii_of_a_gentle_curvature():
    """k1 = k2 = 0.5 /m (radius 2 m, flatter than 1 /m^2 in k1 k2): both radii 2 m."""
    assert radii_from_curvatures(0.5, 0.5) == (2.0, 2.0)
    assert radii_from_curvatures(0.5, 2.0) == (pytest.approx(0.8, rel=1e-15), pytest.approx(1.0, rel=1e-15))
