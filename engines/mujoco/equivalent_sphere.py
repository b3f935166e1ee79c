"""The equivalent sphere ``--apply`` collides in place of a mesh or box head (MuJoCo).

A mesh or box touches a plane at several points, each contact with the full solref (they
couple: excess ~ n/(1+(n-1)d)); one sphere with the effective radius at the impact point
(engines.head_geometry: 1/mean curvature) gives one head-plane contact, the head's own law.
Lengths m.
"""
from __future__ import annotations

import math

import numpy as np

from hertz_head_drop.engines.head_geometry import lowest_point
from hertz_head_drop.engines.mujoco.model_file import _mj
from hertz_head_drop.engines.user_model import IsolatedHead


EQUIV_SPHERE = "hertz_head_drop_contact_sphere"


EQUIV_KINDS = ("mesh", "box")            # heads that touch a plane at several points


EQUIV_RADIUS_RANGE_M = (0.01, 0.5)       # a fitted radius outside this is not a head's; the subject's is used


def uses_equivalent_sphere(head: IsolatedHead) -> bool:
    """Whether ``--apply`` collides an equivalent sphere in place of the head's geoms."""
    return any(r["type"] in EQUIV_KINDS for r in head.records)


def equivalent_contact_point(head: IsolatedHead, strike_rot) -> np.ndarray:
    """Where (body frame, m) the equivalent sphere touches the plane at ``strike_rot``: the
    point its effective mass must be taken at (not the mesh's own lowest vertex)."""
    r, _, centre, up = _equivalent_geometry(head, strike_rot)
    return centre - r * up


def _equivalent_geometry(head: IsolatedHead, strike_rot) -> tuple[float, str, np.ndarray, np.ndarray]:
    """(radius m, where it came from, centre in the body frame m, body-frame up) of the sphere."""
    from hertz_head_drop.engines.head_geometry import lowest_point_body
    geo = lowest_point(head.shapes, strike_rot)
    r = float(geo["effective_radius_m"])
    lo, hi = EQUIV_RADIUS_RANGE_M
    why = "the effective radius at the impact point"
    p_low = lowest_point_body(head.shapes, strike_rot)
    up = np.asarray(strike_rot, float).T @ np.array([0.0, 0.0, 1.0])
    if math.isfinite(r) and lo <= r <= hi:
        centre = p_low + r * up
    else:
        # A flat face, edge or vertex: no curvature to take, and the point found (a vertex, or the
        # mean of a face's lowest vertices) is not where the face's contact force acts. The
        # stand-in sphere strikes under the centre of mass, at the lowest point's height (a face
        # landing flat pushes through the COM); at a corner off the COM it made an eccentric
        # impact the centred Hertz reference does not model (Menagerie g1 -24 %, op3 +17 % peak).
        com = np.asarray(head.ipos, float)
        r = 0.08
        centre = com + (float((p_low - com) @ up) + r) * up
        why = (f"0.08 m (the effective radius there, {float(geo['effective_radius_m']):.4g} m, is outside "
               f"{lo:g}-{hi:g} m: a flat face, edge or poor mesh fit), placed under the centre of mass at the "
               "lowest point's height")
    return r, why, centre, up


def _equivalent_sphere(head: IsolatedHead, spec, strike_rot) -> dict:
    """Add to the head body a sphere that touches the plane where the head does at the impact
    (head-body rotation ``strike_rot``), with the effective radius there
    (engines.head_geometry: 1/mean curvature), and take the head's mesh/box geoms out of
    collision: one head-plane contact, so the head's law is the contact's (a mesh or box makes
    several contacts, each with the full solref; they couple: excess ~ n/(1+(n-1)d))."""
    r, why, centre, _ = _equivalent_geometry(head, strike_rot)
    first = head.records[0]
    sbody = spec.bodies[int(_body_of(head))]
    g = sbody.add_geom()
    g.name = EQUIV_SPHERE
    g.type = _mj().mjtGeom.mjGEOM_SPHERE
    g.size = [r, 0, 0]
    g.pos = centre.tolist()
    g.mass = 0.0               # the head's mass and inertia stay the mesh's
    g.group = 3
    g.contype, g.conaffinity = first["contype"] or 1, first["conaffinity"] or 1
    g.friction = list(first["friction"])
    for rec in head.records:
        sg = spec.geom(rec["name"]) if rec["named"] else spec.geoms[rec["id"]]
        sg.contype, sg.conaffinity = 0, 0
    return {"geom": g, "radius_m": r, "radius_source": why, "centre_body_m": centre.tolist()}


def _body_of(head: IsolatedHead) -> int:
    return int(head.records[0]["body"])
