"""The PyBullet head's one template (issue 24, rule 3): the URDF text the export writes is the
model the engine simulates.

:func:`urdf_text` writes a solid-sphere head link (mass m, inertia ``2/5 m R^2`` about each axis,
the solid sphere's; collision and visual sphere of radius R; a ``<contact>`` block with
``stiffness`` K in N/m, ``damping`` C in N s/m, always explicit because PyBullet silently uses
damping 1.0 when only stiffness is given, and ``lateral_friction``). :func:`load_head` loads such
a text (or a user's URDF file) into a client the way both the engine
(:class:`engines.pybullet.drop.PybulletEngine`) and the export's re-check do: inertia from the
file, a free multibody base (not maximal coordinates), centre at ``z = R``.
"""
from __future__ import annotations

import os
import tempfile
from pathlib import Path

from hertz_head_drop.engines.export_text import xml_comment
from hertz_head_drop.engines.pybullet.quiet import silenced


def urdf_text(name: str, mass_kg: float, radius_m: float, stiffness: float, damping: float,
              lateral_friction: float, engine_version: str | None = None, status: str = "") -> str:
    """URDF of a solid-sphere head with an explicit <contact> block (the comment names the
    PyBullet version the contact was tuned with and ``status``: achieved errors, provenance)."""
    tuned = f" with PyBullet {engine_version}" if engine_version else ""
    tuned += f". {xml_comment(status)}" if status else ""
    I = 0.4 * mass_kg * radius_m ** 2
    r = repr(float(radius_m))
    return f"""<?xml version="1.0"?>
<!-- {name} head for PyBullet: solid sphere, one constant contactStiffness fitted to Hertz by least squares{tuned} (see the JSON). -->
<robot name="{name}_head">
  <link name="head">
    <contact>
      <lateral_friction value="{float(lateral_friction)!r}"/>
      <stiffness value="{float(stiffness)!r}"/>
      <damping value="{float(damping)!r}"/>
    </contact>
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="{float(mass_kg)!r}"/>
      <inertia ixx="{I!r}" ixy="0" ixz="0" iyy="{I!r}" iyz="0" izz="{I!r}"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="{r}"/></geometry>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><sphere radius="{r}"/></geometry>
    </collision>
  </link>
</robot>
"""


def load_head(p, cid: int, radius_m: float, urdf: str | Path | None = None, text: str | None = None) -> int:
    """Load the head from the URDF file ``urdf`` or from the URDF ``text`` (written to a temporary
    file, removed after loading: PyBullet loads URDF only from files) into client ``cid``, its
    centre at ``z = radius_m``, inertia from the file; returns the body id."""
    if (urdf is None) == (text is None):
        raise ValueError("load_head: give exactly one of urdf= (a path) or text= (URDF text)")
    path, tmp = (str(urdf), None) if urdf is not None else (None, None)
    if text is not None:
        fd, tmp = tempfile.mkstemp(suffix=".urdf", prefix="hhd_head_")
        with os.fdopen(fd, "w") as f:
            f.write(text)
        path = tmp
    try:
        with silenced():  # urdfdom / b3Warning lines
            return p.loadURDF(path, basePosition=[0, 0, radius_m], useFixedBase=False,
                              flags=p.URDF_USE_INERTIA_FROM_FILE, useMaximalCoordinates=False, physicsClientId=cid)
    finally:
        if tmp is not None:
            os.unlink(tmp)
