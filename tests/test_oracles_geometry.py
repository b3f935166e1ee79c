"""Independent oracles for the user-model geometry (issue 27): the lowest point of an
ellipsoid, capsule, cylinder and box against brute force over a densely sampled surface, and
the impact-site turn against rotations built by scipy.spatial.transform.Rotation."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from hertz_head_drop.engines.head_geometry import Shape, lowest_point, lowest_point_body
from hertz_head_drop.engines.user_model import IMPACT_SITES, IsolatedHead, turn_to_site

N_TH, N_PH = 361, 720   # angular grid of the brute force: spacing d = pi/360 = 8.7 mm/m
DOWN = np.array([0.0, 0.0, -1.0])


def _sphere_dirs(n_th=N_TH, n_ph=N_PH):
    th = np.linspace(0, np.pi, n_th)
    ph = np.linspace(0, 2 * np.pi, n_ph, endpoint=False)
    T, P = np.meshgrid(th, ph, indexing="ij")
    return np.stack([np.sin(T) * np.cos(P), np.sin(T) * np.sin(P), np.cos(T)], axis=-1).reshape(-1, 3)


def _surface_samples(s: Shape) -> np.ndarray:
    """Points densely covering the shape's surface (or a superset lying on it), shape frame."""
    if s.kind == "ellipsoid":
        return _sphere_dirs() * np.asarray(s.semi_axes_m)
    if s.kind == "sphere":
        return _sphere_dirs() * s.radius_m
    if s.kind == "capsule":   # Minkowski sum of the axis segment and a sphere: its lowest point is on the surface
        t = np.linspace(-s.half_length_m, s.half_length_m, 41)   # the ends included: the lowest point is over one
        u = _sphere_dirs(181, 360) * s.radius_m
        return (u[None, :, :] + np.stack([0 * t, 0 * t, t], -1)[:, None, :]).reshape(-1, 3)
    if s.kind == "cylinder":  # both rims and faces
        ph = np.linspace(0, 2 * np.pi, 20000, endpoint=False)
        rim = np.stack([s.radius_m * np.cos(ph), s.radius_m * np.sin(ph), np.zeros_like(ph)], -1)
        return np.concatenate([rim + [0, 0, s.half_length_m], rim - [0, 0, s.half_length_m]])
    if s.kind == "box":       # a grid over every face, corners included
        h = np.asarray(s.half_extents_m)
        g = np.linspace(-1, 1, 41)
        A, B = np.meshgrid(g, g, indexing="ij")
        pts = []
        for ax in range(3):
            o = [i for i in range(3) if i != ax]
            for sgn in (-1, 1):
                p = np.zeros((A.size, 3))
                p[:, ax] = sgn
                p[:, o[0]], p[:, o[1]] = A.ravel(), B.ravel()
                pts.append(p * h)
        return np.concatenate(pts)
    raise ValueError(s.kind)


def _brute(s: Shape, Rb: np.ndarray) -> tuple[float, np.ndarray]:
    """(lowest world z relative to the body origin, that point in the body frame), by sampling."""
    pb = (s.rot @ _surface_samples(s).T).T + np.asarray(s.pos_m)
    z = (Rb @ pb.T).T[:, 2]
    i = int(np.argmin(z))
    return float(z[i]), pb[i]


def _shapes(seed):
    r = Rotation.random(random_state=seed).as_matrix()
    pos = np.array([0.01, -0.02, 0.03])
    return [Shape("ellipsoid", pos, r, semi_axes_m=(0.07, 0.05, 0.04)), Shape("sphere", pos, r, radius_m=0.06),
            Shape("capsule", pos, r, radius_m=0.03, half_length_m=0.05),
            Shape("cylinder", pos, r, radius_m=0.04, half_length_m=0.03),
            Shape("box", pos, r, half_extents_m=(0.06, 0.04, 0.025))]


@pytest.mark.parametrize("seed", [1, 2, 3])
@pytest.mark.parametrize("kind", ["sphere", "ellipsoid", "capsule", "cylinder", "box"])
def test_lowest_point_against_brute_force_over_the_sampled_surface(kind, seed):
    s = next(x for x in _shapes(seed) if x.kind == kind)
    Rb = Rotation.random(random_state=100 + seed).as_matrix()
    z_bf, p_bf = _brute(s, Rb)
    # tolerances from the sampling: near a smooth minimum the sampled z is above the true one by
    # at most (largest semi-axis) (grid step)^2 / 2 (7e-5 rad^2 x 0.07 m = 2.7e-6 m for the
    # ellipsoid); corners (box) and the cylinder's rim at 20000 points are sampled to < 1e-7 m
    tol_z = 3e-6
    geo = lowest_point([s], Rb)
    assert geo["z_lowest_m"] <= z_bf + 1e-12                   # no sampled surface point lies lower
    assert geo["z_lowest_m"] == pytest.approx(z_bf, abs=tol_z)
    p = lowest_point_body([s], Rb)
    assert float((Rb @ p)[2]) == pytest.approx(z_bf, abs=tol_z)
    # the point itself: the sampled minimiser is within the grid's reach of it (the grid step
    # times the largest radius of curvature, ~ 2 pi / 720 x 0.07^2/0.04 m = 1.1 mm; a corner exactly)
    assert np.linalg.norm(p - p_bf) <= (1.5e-3 if kind in ("sphere", "ellipsoid", "capsule") else 1e-4)


def _head(Rb0):
    return IsolatedHead(engine="mujoco", model_path=None, selector="body", name="head", mass_kg=1.0,
                        mass_source="test", inertia_diag=np.ones(3), ipos=np.zeros(3), iquat=np.array([1.0, 0, 0, 0]),
                        shapes=[Shape("sphere", np.zeros(3), np.eye(3), radius_m=0.05)], drop_rot=Rb0.copy(),
                        contact={})


@pytest.mark.parametrize("seed", [4, 5, 6])
@pytest.mark.parametrize("site", ["crown", "forehead", "left", "0.3,-0.5,0.8"])
def test_impact_site_turn_against_scipy_rotations(site, seed):
    rot0 = Rotation.random(random_state=seed)
    d = np.asarray(IMPACT_SITES[site], float) if site in IMPACT_SITES else np.array([0.3, -0.5, 0.8]) / math.sqrt(0.98)
    head = turn_to_site(_head(rot0.as_matrix()), site)
    R1 = head.drop_rot
    # the site's head-frame direction, taken to the world by the turned pose, points straight down
    assert Rotation.from_matrix(R1).apply(d) == pytest.approx(DOWN, abs=1e-12)
    # the turn is the minimal one: its angle is the angle between the site's world direction in the
    # reference pose (scipy applies rot0) and "down", its axis perpendicular to both
    w0 = rot0.apply(d)
    turn = Rotation.from_matrix(R1) * rot0.inv()
    want = math.degrees(math.acos(np.clip(np.dot(w0, DOWN), -1, 1)))
    assert math.degrees(turn.magnitude()) == pytest.approx(want, abs=1e-9)
    assert head.site["turn_from_reference_pose_deg"] == pytest.approx(want, abs=1e-9)
    ax = turn.as_rotvec()
    if np.linalg.norm(ax) > 1e-9:
        assert abs(np.dot(ax, w0)) < 1e-9 and abs(np.dot(ax, DOWN)) < 1e-9
    # and the lowest point of the turned head is the site's point of the sphere: r d in the body frame
    assert lowest_point_body(head.shapes, R1) == pytest.approx(0.05 * d, abs=1e-12)
