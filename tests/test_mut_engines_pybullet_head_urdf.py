"""Mutation-found gaps in engines/pybullet/head_urdf.py (issue 27 item 1): the comment's provenance
(the PyBullet version and the status line, both kept, '--' made safe) and every number of the URDF
read back by the test's own XML parser, the inertia re-derived as a solid sphere's 2/5 m r^2."""
from __future__ import annotations

import re
import xml.etree.ElementTree as ET

import pytest

from hertz_head_drop.engines.pybullet.head_urdf import urdf_text

ARGS = dict(name="9mo", mass_kg=1.2, radius_m=0.0675, stiffness=2.5e5, damping=31.0, lateral_friction=0.6)


def _comment(text: str) -> str:
    return re.search(r"<!-- (.*?) -->", text, re.S).group(1)


def test_the_comment_keeps_the_version_and_the_status():
    c = _comment(urdf_text(**ARGS, engine_version="3.2.7", status="peak -0.8 % -- from export"))
    assert c == ("9mo head for PyBullet: solid sphere, one constant contactStiffness fitted to Hertz by least "
                 "squares with PyBullet 3.2.7. peak -0.8 % - - from export (see the JSON).")


def test_without_version_or_status_the_comment_says_neither():
    assert _comment(urdf_text(**ARGS)) == ("9mo head for PyBullet: solid sphere, one constant contactStiffness "
                                           "fitted to Hertz by least squares (see the JSON).")
    assert _comment(urdf_text(**ARGS, status="tuned at dt 1e-4")).endswith("least squares. tuned at dt 1e-4 (see the JSON).")


def test_every_number_reads_back():
    root = ET.fromstring(urdf_text(**ARGS).split("\n", 1)[1])
    link = root.find("link")
    assert root.get("name") == "9mo_head"
    assert float(link.find("contact/stiffness").get("value")) == ARGS["stiffness"]
    assert float(link.find("contact/damping").get("value")) == ARGS["damping"]
    assert float(link.find("contact/lateral_friction").get("value")) == ARGS["lateral_friction"]
    assert float(link.find("inertial/mass").get("value")) == ARGS["mass_kg"]
    inertia = link.find("inertial/inertia")
    for k in ("ixx", "iyy", "izz"):
        assert float(inertia.get(k)) == pytest.approx(2 / 5 * 1.2 * 0.0675 ** 2, rel=1e-15)
    for k in ("ixy", "ixz", "iyz"):
        assert float(inertia.get(k)) == 0.0
    for tag in ("visual", "collision"):
        assert float(link.find(f"{tag}/geometry/sphere").get("radius")) == ARGS["radius_m"]
