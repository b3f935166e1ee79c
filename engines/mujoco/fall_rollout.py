"""Stepping a fall (``engines.mujoco.fall``) and recording the head contact's states.

Engines step, the physics analyses: :func:`rollout` returns :class:`FallStates`, per-step arrays of
what the engine did, and nothing derived from them (``compare.own_fall.analyse`` does that).
"""
from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

import mujoco

from hertz_head_drop.engines.mujoco.head_contact import (HeadContactError, geom_label, native_head_force,
                                                         subtree_bodies)
from hertz_head_drop.engines.mujoco.hertz_contact import deepest_point, effective_mass

AFTER_PULSE_S = 0.005        # the rollout goes on this long after the head's first force pulse ends
NEAR_M = 0.01                # m_eff is recorded while the head is this close to the floor


def _root_of(model, body: int) -> int:
    r = int(body)
    while int(model.body_parentid[r]) != 0:
        r = int(model.body_parentid[r])
    return r


@dataclass
class FallStates:
    """Per-step states of the head contact (SI). Index i is the state before step i+1."""

    t_s: np.ndarray
    head_z_m: np.ndarray            # the head body's centre of mass (world z)
    head_vz_mps: np.ndarray         # its vertical velocity
    x_m: np.ndarray                 # penetration of the deepest head geom (> 0 inside the floor)
    force_N: np.ndarray             # head-floor normal force over the step
    geom_force_N: np.ndarray        # (n, n_head_geoms): each head geom's share
    other_force_N: np.ndarray       # every other geom's floor force
    m_eff_kg: np.ndarray            # effective mass at the deepest head point (NaN out of contact)
    gravity_mps2: float
    timestep_s: float
    head_geoms: list[str]
    contact: str
    head_mass_kg: float
    subtree_mass_kg: float
    total_mass_kg: float


def rollout(fall, contact=None, duration_s: float | None = None) -> FallStates:
    """Step the fall from its initial state until ``AFTER_PULSE_S`` after the head's first force
    pulse ends (or ``duration_s``): ``contact`` None steps the model's own contact with
    ``mj_step``; a :class:`HeadContact` built on ``fall.model`` steps through ``contact.step``."""
    m = fall.model
    d = mujoco.MjData(m)
    d.qpos[:] = fall.qpos
    d.qvel[:] = fall.qvel
    dt = float(m.opt.timestep)
    g = float(-m.opt.gravity[2])
    n_max = int(math.ceil(float(duration_s or fall.duration_s) / dt)) + 1
    hid = fall.head_body
    geoms = fall.head_geoms
    cols = {gg: i for i, gg in enumerate(geoms)}
    t, z, vz, x, F, Fo, me = (np.full(n_max, np.nan) for _ in range(7))
    Fg = np.zeros((n_max, len(geoms)))
    jac = np.zeros((3, m.nv))
    started, ended_at, n_used = False, None, n_max
    for i in range(n_max):
        mujoco.mj_kinematics(m, d)
        mujoco.mj_comPos(m, d)
        mujoco.mj_jac(m, d, jac, None, d.xipos[hid], hid)
        t[i], z[i], vz[i] = d.time, d.xipos[hid][2], float(jac[2] @ d.qvel)
        dist, p, _ = deepest_point(m, d, geoms, fall.floor)
        x[i] = -dist if math.isfinite(dist) else -np.inf
        if x[i] > -NEAR_M:   # near or in contact (a geom margin makes force before touch): the effective mass there
            mujoco.mj_crb(m, d)
            mujoco.mj_factorM(m, d)
            me[i] = effective_mass(m, d, hid, p)
        if contact is None:
            mujoco.mj_step(m, d)
            f, per, fo = native_head_force(m, d, geoms, fall.floor)
        else:
            contact.step(d)
            f = contact.force(d)
            _, per, fo = native_head_force(m, d, geoms, fall.floor)
            if contact.mode == "applied":   # the law acts at the deepest geom
                per = {contact.law_geom: f} if f > 0 else {}
            else:
                f = sum(per.values())
        F[i], Fo[i] = f, fo
        for gg, v in per.items():
            Fg[i, cols[gg]] += v
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            raise HeadContactError(f"the fall {fall.scenario.text!r} went non-finite at t = {d.time:.4g} s")
        if f > 0:
            started = True
        elif started and ended_at is None:
            ended_at = i
        if ended_at is not None and (i - ended_at) * dt >= AFTER_PULSE_S:
            n_used = i + 1
            break
    sl = slice(0, n_used)
    root = _root_of(m, hid)
    sub = sum(float(m.body_mass[b]) for b in subtree_bodies(m, hid))
    return FallStates(t[sl], z[sl], vz[sl], x[sl], F[sl], Fg[sl], Fo[sl], me[sl], g, dt,
                      [geom_label(m, gg) for gg in geoms],
                      "native (the model's own contact)" if contact is None else f"HeadContact {contact.mode}",
                      float(m.body_mass[hid]), sub, float(m.body_subtreemass[root]))
