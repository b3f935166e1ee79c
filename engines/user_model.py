"""A user's own model: the engine-free record of a head taken out of it.

Each engine folder implements isolating, dropping and patching a head
(``engines/<name>/user_model.py``, reached through :class:`engines.base.EngineBackend`);
this module holds what they share.

Protocol (as dummy heads are certified: the head removed and dropped on its own):

* the named body (``--body``: all its collision geoms, the body's own mass and inertia)
  or geom (``--geom``: that geom alone, with the mass MuJoCo gives it from its density or
  ``mass``) becomes a free rigid body with that mass, inertia and collision geometry, in
  the orientation it has in the model's reference pose (MuJoCo ``qpos0``; PyBullet as
  loaded), dropped without rotation onto a plane from each height;
* MuJoCo: a fresh ``MjSpec`` with a plane (MuJoCo default contact, priority 0) and a free
  body holding copies of the head geoms with their own solref/solimp/condim/priority/
  friction/margin, the model's own solver options; start 1 mm above the plane at
  ``sqrt(v0^2 - 2 g gap)``; the normal force is the sum of ``mj_contactForce`` over the
  head-plane contacts, paired with the state it was computed from (as in
  ``engines.mujoco.drop``);
* PyBullet (URDF): the link's collision shapes (``getCollisionShapeData``) and dynamics
  (``getDynamicsInfo``: mass, local inertia, contactStiffness/Damping) become a new
  multibody on a rigid plane; start at touchdown with ``vz = -v0``; acceleration from
  the base velocity per step (as in ``engines.pybullet.drop``).

Compression ``x`` is the vertical displacement of the body below its touchdown height
(the lowest point level with the plane); the maximum tilt during the drop is recorded.
"""
from __future__ import annotations

import math
import os
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from hertz_head_drop.engines.head_geometry import Shape, lowest_point
from hertz_head_drop.errors import HHDError


MASS_RATIO_WARN = 1.5        # a --geom mass from density x volume this far from its body's mass: warned
MASS_PLAUSIBLE_FACTOR = 3.0  # a head mass this far (either way) from the age group's head mass: warned


class CheckError(HHDError, ValueError):
    """Bad input for the model check (one line, names the value and the fix)."""


def _one_line(e: BaseException | str) -> str:
    return " ".join(str(e).split())


def _list(names: list[str], limit: int = 40) -> str:
    """Names for an error message: the first ``limit``, unnamed ones dropped."""
    names = [n for n in names if n]
    s = ", ".join(names[:limit])
    return s + (f", ... ({len(names)} in all)" if len(names) > limit else "") if names else "(none named)"


@dataclass
class IsolatedHead:
    """The head taken out of the user's model."""

    engine: str
    model_path: Path
    selector: str                 # "body" or "geom"
    name: str
    mass_kg: float
    mass_source: str
    inertia_diag: np.ndarray      # principal moments, kg m^2, about the COM
    ipos: np.ndarray              # COM in the body frame
    iquat: np.ndarray             # principal axes in the body frame (w x y z)
    shapes: list[Shape]
    drop_rot: np.ndarray          # body world rotation in the reference pose
    contact: dict[str, Any]       # the head's own contact parameters (engine names)
    options: dict[str, Any] = field(default_factory=dict)
    records: list[dict] = field(default_factory=list)   # engine geom records
    notes: list[str] = field(default_factory=list)
    body_name: str = ""           # the body/link that owns the head geoms
    body_mass_kg: float = float("nan")
    site: dict = field(default_factory=dict)   # the impact site (check_model --impact-site), if turned

    def geometry(self) -> dict:
        return lowest_point(self.shapes, self.drop_rot)

    def strike_effective_mass_kg(self) -> float:
        """Effective mass of the free rigid head at its lowest point along the vertical,
        m_eff = 1 / (1/m + (r x n)^T I^-1 (r x n)) (r: lowest point from the COM, n: the plane's
        normal, I: the inertia about the COM; all in the body frame). It equals m when the strike
        is centred under the COM; less when the head will turn about the contact."""
        from hertz_head_drop.engines.head_geometry import lowest_point_body, quat_to_mat
        Rb = np.asarray(self.drop_rot, float)
        r = lowest_point_body(self.shapes, Rb) - np.asarray(self.ipos, float)
        n = Rb.T @ np.array([0.0, 0.0, 1.0])
        Rq = quat_to_mat(self.iquat)
        inv_I = Rq @ np.diag(1.0 / np.maximum(np.asarray(self.inertia_diag, float), 1e-15)) @ Rq.T
        c = np.cross(r, n)
        return float(1.0 / (1.0 / self.mass_kg + c @ inv_I @ c))


# ---------------------------------------------------------------------------------------
# Model files: what they are, and ROS package:// paths
# ---------------------------------------------------------------------------------------
PACKAGE_PATH_ENV = "ROS_PACKAGE_PATH"   # the usual ROS variable: package roots, os.pathsep-separated
_UNREADABLE = {".gz": "a gzip archive: decompress it first (gunzip) and give the .xml/.urdf inside",
               ".zip": "a zip archive: unpack it and give the .xml/.urdf inside",
               ".mjb": "a compiled MuJoCo binary: give the MJCF (.xml) it was compiled from (MjSpec cannot "
                       "read .mjb, and check_model edits the model)",
               ".sdf": "SDF, which neither MuJoCo nor check_model's PyBullet stage reads: convert it to URDF or MJCF",
               ".usd": "USD: convert it to MJCF or URDF"}


def check_model_file(path, engine_label: str) -> Path:
    """The model file as a Path, or a one-line CheckError naming what it is and the fix."""
    path = Path(path)
    if path.is_dir():
        inside = sorted(p.name for p in path.iterdir() if p.suffix.lower() in (".xml", ".urdf"))
        raise CheckError(f"check_model: {str(path)!r} is a directory, not a model file; give the MJCF or URDF "
                         "file inside it" + (f" (e.g. {', '.join(inside[:6])})" if inside else ""))
    if not path.is_file():
        raise CheckError(f"check_model: no such model file {str(path)!r}; give the path to an MJCF (.xml) or URDF file")
    why = _UNREADABLE.get(path.suffix.lower())
    if why:
        raise CheckError(f"check_model: {path.name} is {why}")
    return path


def package_roots(extra=None) -> list[Path]:
    """Directories searched for ``package://NAME/...``: ``extra`` (``--package-root``, a list or an
    os.pathsep-separated string) first, then ``$ROS_PACKAGE_PATH``."""
    roots: list[str] = []
    for src in ([extra] if isinstance(extra, (str, Path)) else list(extra or [])) + [os.environ.get(PACKAGE_PATH_ENV, "")]:
        roots += [r for r in str(src).split(os.pathsep) if r]
    return [Path(r).expanduser() for r in roots]


def _find_package(name: str, roots: list[Path], model_dir: Path) -> Path | None:
    """A package root ``NAME`` is a directory called NAME (or holding a package.xml naming NAME)
    in a root, or the root itself when it is called NAME; the model's own directory and its
    parents are tried last (a URDF inside its package: ``pkg/urdf/robot.urdf``)."""
    for r in roots:
        if r.name == name and r.is_dir():
            return r
        if (r / name).is_dir():
            return r / name
    for d in [model_dir, *model_dir.parents][:4]:
        if d.name == name:
            return d
        if (d / name).is_dir():
            return d / name
    return None


def resolve_packages(text: str, model_path: Path, roots=None) -> tuple[str, list[str]]:
    """URDF text with every ``package://NAME/rest`` and relative mesh filename made an absolute
    path. Returns (text, unresolved package names)."""
    model_dir = Path(model_path).resolve().parent
    rts = package_roots(roots)
    missing: list[str] = []

    def sub(m):
        name, rest = m.group(1), m.group(2)
        root = _find_package(name, rts, model_dir)
        if root is None:
            missing.append(name)
            return m.group(0)
        return str((root / rest).resolve())

    text = re.sub(r"package://([A-Za-z0-9_.\-]+)/([^\"'<>\s]*)", sub, text)
    text = re.sub(r"(<mesh\b[^>]*\bfilename\s*=\s*[\"'])(?!/|[a-zA-Z]:|\w+://)([^\"']+)",
                  lambda m: m.group(1) + str((model_dir / m.group(2)).resolve()), text)
    return text, sorted(set(missing))


def uses_packages(path: Path) -> bool:
    return Path(path).suffix.lower() == ".urdf" and b"package://" in Path(path).read_bytes()


def read_urdf_resolved(path: Path, roots=None, for_mujoco: bool = True) -> str:
    """The URDF's text with package:// resolved; one-line CheckError naming the package and the fix
    when one cannot be found. ``for_mujoco``: MuJoCo's URDF reader strips mesh directories by
    default (compiler strippath), so the absolute paths are kept with strippath="false"."""
    text = Path(path).read_bytes().replace(b"\0", b"").decode("utf-8", errors="replace")
    text, missing = resolve_packages(text, path, roots)
    if missing:
        raise CheckError(f"check_model: {Path(path).name} refers to package:// {', '.join(missing)}, not found; "
                         f"give package_roots=DIR (the directory holding the package {missing[0]!r}, or the package "
                         f"itself) or set {PACKAGE_PATH_ENV}")
    if for_mujoco:
        text = re.sub(r"\bstrippath\s*=\s*[\"'][^\"']*[\"']", "", text)
        if re.search(r"<compiler\b", text):
            text = re.sub(r"<compiler\b", '<compiler strippath="false"', text, count=1)
        elif re.search(r"<mujoco\b[^>]*>", text):
            text = re.sub(r"(<mujoco\b[^>]*>)", r'\1<compiler strippath="false"/>', text, count=1)
        else:
            text = re.sub(r"(<robot\b[^>]*>)", r'\1<mujoco><compiler strippath="false"/></mujoco>', text, count=1)
    return text


# ---------------------------------------------------------------------------------------
# Impact site (check_model --impact-site)
# ---------------------------------------------------------------------------------------
# Head frame: the frame of the body (MuJoCo) or link inertial frame (PyBullet) that owns the
# head geoms, with the convention of most humanoid MJCF heads: +x forward (forehead), +y
# left, +z up (crown). A model whose head frame differs takes a direction "x,y,z" instead.
IMPACT_SITES = {"crown": (0.0, 0.0, 1.0), "forehead": (1.0, 0.0, 0.0), "occiput": (-1.0, 0.0, 0.0),
                "left": (0.0, 1.0, 0.0), "right": (0.0, -1.0, 0.0), "underside": (0.0, 0.0, -1.0)}


def impact_direction(site: str) -> tuple[str, np.ndarray]:
    """(name, unit direction in the head frame) of ``--impact-site``: a named site or "x,y,z"."""
    s = str(site).strip().lower()
    if s in IMPACT_SITES:
        return s, np.asarray(IMPACT_SITES[s], float)
    try:
        d = np.asarray([float(v) for v in s.split(",")], float)
    except ValueError:
        d = np.zeros(0)
    if d.shape != (3,) or not np.all(np.isfinite(d)) or np.linalg.norm(d) < 1e-12:
        raise CheckError(f"check_model: impact_site={site!r}; give one of {', '.join(IMPACT_SITES)} or a direction "
                         "in the head frame as x,y,z (e.g. 0,0,1 for the crown; +x forehead, +y left, +z crown)")
    d = d / np.linalg.norm(d)
    return f"direction {', '.join(f'{v:.4g}' for v in d)}", d


def rotation_onto(d, target) -> np.ndarray:
    """The minimal rotation taking unit vector ``d`` onto ``target`` (Rodrigues); antiparallel
    vectors turn by 180 deg about an axis perpendicular to ``d`` (the first of x, y that is not
    along it)."""
    d = np.asarray(d, float) / np.linalg.norm(d)
    t = np.asarray(target, float) / np.linalg.norm(target)
    c = float(np.dot(d, t))
    ax = np.cross(d, t)
    s = float(np.linalg.norm(ax))
    if s < 1e-12:
        if c > 0:
            return np.eye(3)
        e = np.array([1.0, 0, 0]) if abs(d[0]) < 0.9 else np.array([0, 1.0, 0])
        u = e - np.dot(e, d) * d
        u /= np.linalg.norm(u)
        return 2 * np.outer(u, u) - np.eye(3)
    k = ax / s
    K = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
    return np.eye(3) + s * K + (1 - c) * K @ K


def turn_to_site(head: IsolatedHead, site: str | None) -> IsolatedHead:
    """Turn the isolated head (minimal rotation from its reference-pose orientation) so that the
    impact site's direction points straight down; the lowest point and its curvature are then
    taken there (:meth:`IsolatedHead.geometry`). ``site`` None: the reference pose (no turn)."""
    if site is None:
        return head
    name, d = impact_direction(site)
    R = rotation_onto(head.drop_rot @ d, np.array([0.0, 0.0, -1.0]))
    head.drop_rot = R @ head.drop_rot
    turn = math.degrees(math.acos(max(-1.0, min(1.0, (np.trace(R) - 1) / 2))))
    head.site = {"site": name, "direction_head_frame": d.tolist(), "turn_from_reference_pose_deg": turn}
    return head
