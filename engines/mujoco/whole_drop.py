"""MuJoCo ``--whole-model``: drop the whole model head first, then analyse the head's impact.

Engines step, the physics analyses: :func:`step_whole` returns :class:`WholeStates`, per-step
arrays of what the engine did; :func:`contact_time`, :func:`effective_mass_record` and
:func:`head_trajectory` derive the first impact, the effective-mass record and the head's
trajectory from them; :func:`simulate_whole_mujoco` composes the two. SI units.
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from hertz_head_drop.engines.base import STEPS_AFTER_REBOUND, EngineError, Trajectory
from hertz_head_drop.engines.head_geometry import tilt_deg
from hertz_head_drop.engines.metrics import _crossing
from hertz_head_drop.engines.mujoco.model_file import _mj
from hertz_head_drop.engines.mujoco.whole_model import WholeModel
from hertz_head_drop.engines.user_model import CheckError


@dataclass
class WholeStates:
    """Per-step states of a whole-model drop (SI). Index i is the state before step i+1, paired
    with the contact forces computed from it (the step from state i to state i+1)."""

    t_s: np.ndarray
    z_m: np.ndarray                 # the head's COM point (world z)
    vz_mps: np.ndarray              # its vertical velocity (mj_jac times qvel)
    force_N: np.ndarray             # head-plane normal force, vertical component
    other_force_N: np.ndarray       # every other geom's plane force, summed
    tilt_deg: np.ndarray            # head body rotation from its start orientation
    vz_com_mps: np.ndarray          # the whole model's COM vertical velocity
    pen_m: np.ndarray               # -mj_geomDistance of the deepest head geom (> 0 inside the plane)
    n_head_contacts: np.ndarray     # head-plane contacts (the reference: 1 while its force acts)
    other_max_N: dict               # largest force of each other geom that touched the plane
    other_t_s: list                 # the times (s) another geom pressed on the plane
    z_touch_m: float                # z of the head point at touchdown (start minus the gap)
    rebounded: bool
    timestep_s: float
    v0_mps: float
    reference: bool                 # the exact force law k x^1.5 (True) or the native contact


def _start(wm: WholeModel, height_m: float, g: float):
    """MjData at the head-leading start pose, falling at sqrt(v0^2 - 2 g gap); (data, v0, v2)."""
    mujoco = _mj()
    d = mujoco.MjData(wm.model)
    d.qpos[:] = wm.qpos_start
    v0 = math.sqrt(2 * g * height_m)
    v2 = v0 * v0 - 2 * g * wm.gap_m
    if v2 <= 0:
        raise CheckError(f"check_model: drop height {height_m} m is below the start gap {wm.gap_m} m")
    d.qvel[:] = 0.0
    d.qvel[wm.free_dof + 2] = -math.sqrt(v2)
    return d, v0, v2


def _head_point(m, d, wm: WholeModel, jacp) -> tuple[float, float]:
    """(z, vz) of the head's COM point on its body (kinematics and comPos run here)."""
    mujoco = _mj()
    mujoco.mj_kinematics(m, d)
    mujoco.mj_comPos(m, d)
    p = d.xpos[wm.head_body_id] + d.xmat[wm.head_body_id].reshape(3, 3) @ wm.head_point_local
    mujoco.mj_jac(m, d, jacp, None, p, wm.head_body_id)
    return p[2], float(jacp[2] @ d.qvel)


def _plane_forces(m, d, wm: WholeModel, f6, other: dict, other_t: list, t_i: float) -> tuple[float, float, int]:
    """(head force, other geoms' force, head contacts) on the plane after a step: the vertical
    component of each contact's mj_contactForce normal; other geoms' forces logged by name."""
    mujoco = _mj()
    fl, head = wm.floor_id, set(wm.head_geoms)
    f, fo, nc = 0.0, 0.0, 0
    for c in range(d.ncon):
        con = d.contact[c]
        if fl not in (con.geom1, con.geom2):
            continue
        o = con.geom2 if con.geom1 == fl else con.geom1
        mujoco.mj_contactForce(m, d, c, f6)
        fn = abs(f6[0]) * abs(con.frame[2])
        if o in head:
            f += fn
            nc += 1
        elif fn > 0:
            fo += fn
            nm = mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_GEOM, o) or f"geom{o}"
            other[nm] = max(other.get(nm, 0.0), fn)
            other_t.append(t_i)
    return f, fo, nc


def step_whole(wm: WholeModel, height_m: float, gravity_mps2: float, duration_s: float,
               hertz_k: float | None = None, hertz_alpha_s_per_m: float = 0.0) -> WholeStates:
    """Step the drop (see :func:`simulate_whole_mujoco`) until ``STEPS_AFTER_REBOUND`` steps after
    the head leaves the plane, or ``duration_s`` after touchdown; returns the per-step states."""
    from hertz_head_drop.engines.mujoco.hertz_contact import HertzForce, deepest_point
    mujoco = _mj()
    m, g = wm.model, gravity_mps2
    dt = float(m.opt.timestep)
    d, v0, v2 = _start(wm, height_m, g)
    t_gap = (math.sqrt(v2 + 2 * g * wm.gap_m) - math.sqrt(v2)) / g
    n_max = int(math.ceil((t_gap + duration_s) / dt)) + 1
    t, z, vz, F, Fo, tilt, vc, pen = (np.zeros(n_max) for _ in range(8))
    ncon = np.zeros(n_max, int)
    jacp, f6 = np.zeros((3, m.nv)), np.zeros(6)
    other: dict[str, float] = {}
    other_t: list[float] = []
    n_used, left_at, z_touch = n_max, None, None
    law = (HertzForce(m, wm.head_body_id, wm.head_geoms, wm.floor_id, hertz_k, hertz_alpha_s_per_m)
           if hertz_k is not None else None)
    for i in range(n_max):
        if law is not None:
            law.apply(d)
        t[i] = d.time
        z[i], vz[i] = _head_point(m, d, wm, jacp)
        if z_touch is None:
            z_touch, q0 = z[0] - wm.gap_m, d.xquat[wm.head_body_id].copy()
        tilt[i] = tilt_deg(d.xquat[wm.head_body_id], q0)
        pen[i] = -deepest_point(m, d, wm.head_geoms, wm.floor_id)[0]
        mujoco.mj_comVel(m, d)
        mujoco.mj_subtreeVel(m, d)
        vc[i] = d.subtree_linvel[wm.root_id, 2]
        mujoco.mj_step(m, d)
        F[i], Fo[i], ncon[i] = _plane_forces(m, d, wm, f6, other, other_t, float(t[i]))
        if law is not None:
            F[i], ncon[i] = law.force_N, int(law.force_N > 0)
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            raise EngineError(f"mujoco: the whole-model drop from {height_m} m went non-finite at t={d.time:.4g} s")
        if left_at is None and i > 0 and not pen[i] > 0 and vz[i] > 0 and F[:i + 1].max() > 0 and F[i] == 0:
            left_at = i
        if left_at is not None and i >= left_at + STEPS_AFTER_REBOUND:
            n_used = i + 1
            break
    t, z, vz, F, Fo, tilt, vc, pen, ncon = (a_[:n_used] for a_ in (t, z, vz, F, Fo, tilt, vc, pen, ncon))
    return WholeStates(t, z, vz, F, Fo, tilt, vc, pen, ncon, other, other_t, float(z_touch), left_at is not None,
                       dt, v0, law is not None)


def compression(st: WholeStates, wm: WholeModel) -> np.ndarray:
    """The head's penetration x, m (> 0 inside the plane; -gap where no distance was found)."""
    return np.where(np.isfinite(st.pen_m), st.pen_m, -wm.gap_m)


def head_accel(st: WholeStates, g: float) -> np.ndarray:
    """``dvz/dt + g`` (what a head accelerometer reads), m/s^2: a forward difference, since the
    force at state i changes v_i to v_i+1."""
    a = np.zeros_like(st.t_s)
    a[:-1] = np.diff(st.vz_mps) / st.timestep_s + g
    a[-1] = a[-2]
    return a


def contact_time(st: WholeStates, wm: WholeModel) -> float:
    """The instant (s) the head's penetration first crosses 0 (linear interpolation)."""
    t, x = st.t_s, compression(st, wm)
    inside = x > 0
    if not inside.any():
        raise EngineError(f"mujoco: the whole model's head {wm.head_body!r} never reached the plane")
    i1 = int(np.argmax(inside))
    return _crossing(t, x, i1 - 1, i1) if i1 > 0 else t[0]


def effective_mass_record(st: WholeStates, wm: WholeModel, g: float, t_c: float) -> dict:
    """The head's force pulse (first contact force to the first step without one) as masses:
    impulse / (change of the head's velocity, gravity's share taken out) over the pulse and
    over its loading phase (to the head's stop), F/a at the force peak, impulse over the whole
    model's COM velocity change; other geoms' contacts with the plane; times in ms from ``t_c``."""
    t, vz, F, Fo, vc, dt = st.t_s, st.vz_mps, st.force_N, st.other_force_N, st.vz_com_mps, st.timestep_s
    a = head_accel(st, g)
    j0 = int(np.argmax(F > 0)) if (F > 0).any() else 0
    after = np.flatnonzero(F[j0:] <= 0)
    j1 = j0 + int(after[0]) if len(after) else len(F) - 1
    impulse = float(np.sum(F[j0:j1]) * dt)
    dv = float(vz[j1] - vz[j0]) + g * (t[j1] - t[j0])     # gravity's share taken out: the accelerometer's change
    dv_com = float(vc[j1] - vc[j0]) + g * (t[j1] - t[j0])
    up = np.flatnonzero(vz[j0:] >= 0)   # loading phase: to the head's stop (its vertical velocity first >= 0)
    js = j0 + int(up[0]) if len(up) else j1
    imp_l = float(np.sum(F[j0:js]) * dt)
    dv_l = float(vz[js] - vz[j0]) + g * (t[js] - t[j0])
    ipk = int(np.argmax(F))
    t_lo, t_hi, other_t = t[j0], t[j1], st.other_t_s
    nmax = int(st.n_head_contacts.max(initial=0))
    return {"m_eff_kg": impulse / dv if dv > 0 else math.nan, "impulse_Ns": impulse, "delta_v_mps": dv,
            "pulse_start_ms": (t_lo - t_c) * 1e3, "pulse_end_ms": (t_hi - t_c) * 1e3, "head_separated": bool(len(after)),
            "delta_v_com_mps": dv_com,
            "mass_at_peak_force_kg": float(F[ipk] / a[ipk]) if a[ipk] > 0 else math.nan,   # F / a at the peak
            "momentum_mass_kg": impulse / dv_com if dv_com > 0 else math.nan,
            "m_eff_loading_kg": imp_l / dv_l if dv_l > 0 else math.nan, "impulse_loading_Ns": imp_l,
            "delta_v_loading_mps": dv_l, "head_stop_ms": (t[js] - t_c) * 1e3,
            "other_geom_contact": any(t_lo <= tt <= t_hi for tt in other_t), "other_geoms": sorted(st.other_max_N),
            "other_contact_first_ms": (min(other_t) - t_c) * 1e3 if other_t else math.nan,
            "other_force_max_N": float(Fo.max()) if len(Fo) else 0.0,
            "head_mass_kg": wm.head_mass_kg, "head_body_mass_kg": wm.head_body_mass_kg,
            "total_mass_kg": wm.total_mass_kg, "max_head_contacts": nmax,
            "contact": "exact force law k x^1.5 (reference)" if st.reference else "native (MuJoCo soft contact)"}


def head_trajectory(st: WholeStates, wm: WholeModel, g: float, t_c: float, height_m: float,
                    scene_name: str = "") -> Trajectory:
    """The head-contact Trajectory: t from ``t_c``, x = the head's penetration, v = -vz,
    a = the measured acceleration ``dvz/dt + g``, F = the head's contact force."""
    mujoco = _mj()
    ref = st.reference
    info = {"engine": "mujoco", "mujoco_version": mujoco.__version__, "timestep_s": st.timestep_s, "gap_m": wm.gap_m,
            "v0_mps": st.v0_mps, "z_touch_m": st.z_touch_m, "max_tilt_deg": float(st.tilt_deg.max()),
            "tilt_deg": st.tilt_deg.copy(), "rebounded": st.rebounded,
            "protocol": "whole model, head leading", "measured_body": wm.head_body,
            "force": ("F = k x^1.5 applied through qfrc_applied (exact force-law reference)" if ref
                      else "sum of mj_contactForce normal over head-plane contacts (vertical component)"),
            "compression": "the head's penetration, -mj_geomDistance of its deepest geom to the plane",
            "max_head_contacts": int(st.n_head_contacts.max(initial=0)),
            "acceleration": "d(vz)/dt + g of the head's COM point on its body (forward difference of mj_jac qvel)"}
    return Trajectory(t_s=st.t_s - t_c, x_m=compression(st, wm), v_mps=-st.vz_mps, a_mps2=head_accel(st, g),
                      force_N=st.force_N, mass_kg=wm.head_mass_kg, engine="mujoco",
                      scene=scene_name or f"{wm.head_body}_whole_{height_m:g}m", contact_gravity=True, info=info)


def simulate_whole_mujoco(wm: WholeModel, height_m: float, gravity_mps2: float, duration_s: float,
                          scene_name: str = "", hertz_k: float | None = None,
                          hertz_alpha_s_per_m: float = 0.0) -> tuple[Trajectory, dict]:
    """Drop the whole model, head leading, so the head touches down at v0 = sqrt(2 g h).

    Measured: the contact force on the head geoms (sum of mj_contactForce normal, vertical
    component, over head-plane contacts), the vertical position and velocity of the head's
    COM point on the body owning the head geoms (``mj_jac`` times qvel), its acceleration
    ``dvz/dt + g`` (what a head accelerometer reads), and any other geom's contact with the
    plane. Returns the head-contact Trajectory (a = measured acceleration, F = contact force,
    x = the head's penetration into the plane, ``-mj_geomDistance`` of its deepest geom) and a
    dict with the effective mass and the most head-plane contacts at once.

    ``hertz_k``: the exact force-law reference: the model must come from
    ``prepare_whole_model(..., reference=True)``; F = k x^1.5 is applied at the head's deepest
    point (:class:`engines.mujoco.hertz_contact.HertzForce`) instead of the native contact."""
    st = step_whole(wm, height_m, gravity_mps2, duration_s, hertz_k, hertz_alpha_s_per_m)
    t_c = contact_time(st, wm)
    eff = effective_mass_record(st, wm, gravity_mps2, t_c)
    return head_trajectory(st, wm, gravity_mps2, t_c, height_m, scene_name), eff
