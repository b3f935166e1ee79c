"""The Hertz contact law at a head in a user's own MuJoCo model, whatever is attached to it.

Three tools (none of them knows the head's mass):

* :func:`effective_mass`: the mass the head-floor contact sees,
  ``m_eff = 1 / (n^T J M^-1 J^T n)`` with J the translational Jacobian of the contact point
  on the head body (``mj_jac``), M the joint-space mass matrix (``mj_solveM``) and n the
  floor normal (MuJoCo's ``efc_diagApprox`` with ``diagexact``; mujoco#2630).
* :class:`HertzForce`: the *exact* force-law contact, the in-engine reference. The native
  head-floor contact is switched off (``<exclude>`` of the head body and the world) and
  ``F = k x^1.5 (1 + alpha xdot)`` (Hunt-Crossley form; alpha = 0: elastic Hertz) is applied
  at the head's deepest point along the floor normal through ``qfrc_applied``
  (``mj_applyFT``). x is the penetration ``-mj_geomDistance`` of the deepest head geom.
* :class:`MassScaledContact`: the native (soft-constraint) contact kept on F = k x^1.5 while
  the effective mass changes. Why it is needed: with ``diagexact`` MuJoCo's normal force is
  ``m_eff d(x) (K d(x) x + B xdot + g)`` (``engines.mujoco.drop``), i.e. proportional to the
  effective mass; a solref calibrated on a free sphere of mass m_c therefore gives
  ``F m_eff / m_c``. Before each step the helper recomputes m_eff and sets
  ``S' = S (m_c/m_eff) lam^0.5``, ``D' = D (m_c/m_eff)``, solimp width ``w' = w lam`` with
  ``lam = (m_eff/m_c)^0.4``: the Hertz compression scales as m^0.4 at a given speed, so the
  width keeps the compression range the solimp shape was fitted over, and with a
  sqrt-like impedance (d/dmax)^2 ~ c (x/w)^0.5 the force c S m_c x^1.5 / sqrt(w) is unchanged.

Several head-floor contacts (mesh, box, capsule on its side): each MuJoCo contact carries
the full solref, so the head's total stiffness grows with the contact count.
:class:`MassScaledContact` divides S by the number of active head-floor contacts found in the
previous step (``share_contacts=True``), and :func:`contact_count` records them.
"""
from __future__ import annotations

import math
from typing import Sequence

import numpy as np

import mujoco

DISTMAX_M = 0.05            # geom distances are searched this far; farther means "no contact near"
NORMAL = np.array([0.0, 0.0, 1.0])


def _jac_point(model, data, body: int, point) -> np.ndarray:
    jacp = np.zeros((3, model.nv))
    mujoco.mj_jac(model, data, jacp, None, np.asarray(point, float), int(body))
    return jacp


def effective_mass(model, data, body: int, point, normal=NORMAL) -> float:
    """Effective mass (kg) along ``normal`` at ``point`` (world, m) of ``body``:
    ``1 / (n^T J M^-1 J^T n)``. Needs ``mj_forward`` (or kinematics + comPos + crb + factorM)
    at the configuration of interest."""
    n = np.asarray(normal, float)
    Jn = n @ _jac_point(model, data, body, point)          # (nv,)
    y = np.zeros((1, model.nv))
    mujoco.mj_solveM(model, data, y, Jn[None, :])
    inv = float(Jn @ y[0])
    return 1.0 / inv if inv > 0 else math.inf


def contact_point_mass(model, data, body: int, geoms: Sequence[int], floor: int) -> tuple[np.ndarray, float]:
    """(the deepest head point, world m; the effective mass there, kg) at ``data``'s configuration
    (runs the kinematics, composite inertia and mass-matrix factorisation it needs)."""
    mujoco.mj_kinematics(model, data)
    mujoco.mj_comPos(model, data)
    mujoco.mj_crb(model, data)
    mujoco.mj_factorM(model, data)
    _, p, _ = deepest_point(model, data, geoms, floor)
    return p, effective_mass(model, data, body, p)


def deepest_point(model, data, geoms: Sequence[int], floor: int) -> tuple[float, np.ndarray, int]:
    """(signed distance m, < 0 in penetration; the head point nearest the floor; its geom)."""
    best = (math.inf, np.zeros(3), -1)
    ft = np.zeros(6)
    for g in geoms:
        dist = mujoco.mj_geomDistance(model, data, int(g), int(floor), DISTMAX_M, ft)
        if dist < best[0]:
            best = (float(dist), ft[:3].copy(), int(g))
    if best[2] < 0:
        return math.inf, best[1], -1
    return best


def contact_count(model, data, geoms: Sequence[int], floor: int) -> int:
    """Active head-floor contacts (MuJoCo's ``data.contact`` after a step)."""
    gs = set(int(g) for g in geoms)
    n = 0
    for c in range(data.ncon):
        con = data.contact[c]
        if (con.geom1 == floor and con.geom2 in gs) or (con.geom2 == floor and con.geom1 in gs):
            n += 1
    return n


def exclude_head_floor(spec, head_body: str) -> None:
    """Switch off the native contact between the head body and the world (the floor)."""
    spec.add_exclude(bodyname1="world", bodyname2=head_body)


class HertzForce:
    """The exact Hertz force F = k x^1.5 (1 + alpha xdot), N, between head geoms and the floor,
    applied through ``data.qfrc_applied`` (the native pair must be excluded: :func:`exclude_head_floor`).

    Call :meth:`apply` before every ``mj_step``; it replaces its own previous contribution
    and leaves the rest of ``qfrc_applied`` alone. ``force_N``, ``x_m`` are the last values.
    ``on_touch(data)``, if set, is called at a new touchdown (x > 0 after x <= 0), before the
    force is computed, so that it may set ``alpha`` for that impact.
    """

    def __init__(self, model, body: int, geoms: Sequence[int], floor: int, k_N_per_m1p5: float,
                 alpha_s_per_m: float = 0.0):
        self.model, self.body, self.geoms, self.floor = model, int(body), [int(g) for g in geoms], int(floor)
        self.k, self.alpha = float(k_N_per_m1p5), float(alpha_s_per_m)
        self._mine = np.zeros(model.nv)
        self.force_N = 0.0
        self.x_m = 0.0
        self.geom = -1              # the head geom the force acts on (the deepest)
        self.on_touch = None

    def apply(self, data) -> float:
        m = self.model
        mujoco.mj_kinematics(m, data)
        mujoco.mj_comPos(m, data)
        data.qfrc_applied -= self._mine
        self._mine[:] = 0.0
        dist, p, self.geom = deepest_point(m, data, self.geoms, self.floor)
        x = -dist if math.isfinite(dist) else 0.0
        f = 0.0
        if x > 0 and self.x_m <= 0 and self.on_touch is not None:
            self.on_touch(data)
        if x > 0:
            xdot = -float(NORMAL @ (_jac_point(m, data, self.body, p) @ data.qvel))
            f = max(self.k * x ** 1.5 * (1.0 + self.alpha * xdot), 0.0)
            mujoco.mj_applyFT(m, data, f * NORMAL, np.zeros(3), p, self.body, self._mine)
            data.qfrc_applied += self._mine
        self.force_N, self.x_m = f, x
        return f


def scaled_contact(solref, solimp, m_cal_kg: float, m_eff_kg: float, n_contacts: int = 1):
    """solref/solimp calibrated on a free sphere of mass ``m_cal_kg``, re-scaled for a
    contact that sees ``m_eff_kg`` (``diagexact`` on) and is shared by ``n_contacts``:
    S' = S (m_c/m_eff) lam^0.5 / n, D' = D (m_c/m_eff) / n, width' = w lam, lam = (m_eff/m_c)^0.4."""
    S, D = -float(solref[0]), -float(solref[1])
    if float(solref[0]) >= 0:
        raise ValueError(f"solref {list(solref)} is in (timeconst, dampratio) form; the mass scaling needs (-S, -D)")
    r = float(m_cal_kg) / float(m_eff_kg)
    lam = r ** -0.4
    n = max(int(n_contacts), 1)
    imp = [float(v) for v in solimp]
    imp[2] *= lam
    return [-S * r * math.sqrt(lam) / n, -D * r / n], imp


class MassScaledContact:
    """Keep a free-sphere calibration (solref, solimp at mass ``m_cal_kg``) on F = k x^1.5 in a
    user's model: call :meth:`update` before every ``mj_step``. Turns ``diagexact`` on
    (a global option: every contact in the model then uses the exact effective mass)."""

    def __init__(self, model, body: int, geoms: Sequence[int], floor: int, solref, solimp, m_cal_kg: float,
                 share_contacts: bool = True):
        self.model, self.body, self.geoms, self.floor = model, int(body), [int(g) for g in geoms], int(floor)
        self.solref, self.solimp, self.m_cal = list(solref), list(solimp), float(m_cal_kg)
        self.share = bool(share_contacts)
        model.opt.enableflags |= int(mujoco.mjtEnableBit.mjENBL_DIAGEXACT)
        self.m_eff_kg = math.nan
        self.n_contacts = 1

    def update(self, data) -> float:
        m = self.model
        p, self.m_eff_kg = contact_point_mass(m, data, self.body, self.geoms, self.floor)
        if self.share:
            self.n_contacts = max(contact_count(m, data, self.geoms, self.floor), 1)
        ref, imp = scaled_contact(self.solref, self.solimp, self.m_cal, self.m_eff_kg, self.n_contacts)
        for g in self.geoms:
            m.geom_solref[g] = ref
            m.geom_solimp[g] = imp
        return self.m_eff_kg
