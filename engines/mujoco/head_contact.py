"""``HeadContact``: keep the head-floor force of a user's own MuJoCo model on the infant law in
any fall, whatever the body's configuration.

Why it is needed (``shared/notes/contact-facts.md``, "Contact in a whole model"): MuJoCo's
soft-constraint normal force is ``f = (aref - a0) / (A + R)``, proportional to the effective
mass the contact sees, ``m_eff = 1 / (n^T J M^-1 J^T n)``. A solref tuned for one impact holds
for one m_eff only; in MIMo m_eff at the head is 10.27 kg head-first and 2.37 kg sitting back,
and it changes during one pulse (10.3 -> 7.6 kg). So no static ``<default>`` class is right in
every fall. Two ways to keep the law per step:

* ``mode="applied"`` (default): the native contact between the head and the floor is switched
  off and ``F = k x^1.5 (1 + alpha xdot)`` (Hunt-Crossley; alpha = 0 elastic Hertz) is applied
  each step at the deepest head point along the floor normal (``mj_applyFT`` into
  ``qfrc_applied``; :class:`engines.mujoco.hertz_contact.HertzForce`). Exact by construction,
  no effective mass needed, no constraint-solver gap (a constraint contact can be inactive
  while penetrating: MIMo's standing backward fall, 0.7 ms at 2.2 mm).
* ``mode="scaled"``: the native contact kept, its solref/solimp (an export calibrated on a free
  sphere of mass m_c) rescaled before each step for the m_eff at the deepest head point
  (:class:`engines.mujoco.hertz_contact.MassScaledContact`). Turns ``diagexact`` on, a global
  option that changes every other contact of the model (MIMo's own head contact: +10 %).

The head is the head body's whole subtree: every collision geom of the body and of the bodies
below it (eyes, ears, a helmet).

Switching the head-floor contact off on a compiled model (``applied``): MuJoCo collides two
geoms when ``(contype1 & conaffinity2) || (contype2 & conaffinity1)``. The floor gets a bit no
geom uses as its only conaffinity (contype 0), and every non-head geom that collided with the
floor gets that bit in its contype: non-head/floor pairs still collide, head/floor pairs do not,
and no other pair changes (the new bit is in no other geom's conaffinity). Explicit ``<pair>``s
between a head geom and the floor are switched off by a margin of -1 m (a contact is made only
below the margin).

Usage (the model's own loop, one line changed)::

    hc = hhd.HeadContact(model, body="head", subject="11mo")
    while data.time < 1.0:
        hc.step(data)                 # one mj_step with the head-floor force on the law
        print(data.time, hc.force(data))
"""
from __future__ import annotations

import json
import math
import re
from pathlib import Path
from typing import Sequence

import numpy as np

import mujoco

from hertz_head_drop.engines.mujoco.hertz_contact import HertzForce, MassScaledContact, contact_point_mass
from hertz_head_drop.errors import HHDError

MODES = ("applied", "scaled")
PAIR_OFF_MARGIN_M = -1.0


class HeadContactError(HHDError, ValueError):
    """A HeadContact cannot be built for this model (names the value and the fix)."""


def _name(model, objtype, i: int, prefix: str) -> str:
    return mujoco.mj_id2name(model, objtype, int(i)) or f"{prefix}#{int(i)}"


def geom_label(model, g: int) -> str:
    """The user's own name of a geom, or its index in the user's model as ``geom#<id>``."""
    return _name(model, mujoco.mjtObj.mjOBJ_GEOM, g, "geom")


def subtree_bodies(model, body: int) -> list[int]:
    """``body`` and every body below it (MuJoCo orders a parent before its children)."""
    out = [int(body)]
    for b in range(int(body) + 1, model.nbody):
        if int(model.body_parentid[b]) in out:
            out.append(b)
    return out


def _in_pair(model, g: int) -> bool:
    return bool(model.npair) and bool(np.any((model.pair_geom1 == g) | (model.pair_geom2 == g)))


def collides(model, g: int) -> bool:
    """A geom takes part in contacts: contype or conaffinity set, or named in a ``<pair>``."""
    return bool(model.geom_contype[g] or model.geom_conaffinity[g]) or _in_pair(model, g)


def head_geoms(model, body: int) -> list[int]:
    """Every collision geom of the head body's subtree (the head contact)."""
    bodies = set(subtree_bodies(model, body))
    return [g for g in range(model.ngeom) if int(model.geom_bodyid[g]) in bodies and collides(model, g)]


def resolve_geoms(model, body: int, geoms) -> list[int]:
    """Explicit head geoms (names, or indices of the user's model), each on ``body``."""
    out = []
    for g in ([geoms] if isinstance(geoms, (str, int, np.integer)) else list(geoms)):
        gid = int(g) if isinstance(g, (int, np.integer)) else mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, str(g))
        if not 0 <= gid < model.ngeom:
            raise HeadContactError(f"head geom {g!r} is not in the model; name one of its geoms")
        if int(model.geom_bodyid[gid]) != int(body):
            raise HeadContactError(f"head geom {g!r} is not on the head body; name a geom of that body")
        out.append(gid)
    return out


def find_body(model, body: str | int) -> int:
    if isinstance(body, (int, np.integer)):
        if not 0 < int(body) < model.nbody:
            raise HeadContactError(f"head body index {body} is not a body of this model (1..{model.nbody - 1})")
        return int(body)
    bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, str(body))
    idx = re.fullmatch(r"body#?(\d+)", str(body))
    if bid < 0 and idx and 0 < int(idx.group(1)) < model.nbody:   # an unnamed body by its index in the user's model
        bid = int(idx.group(1))
    if bid < 0:
        names = [n for n in (mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b) for b in range(1, model.nbody)) if n]
        raise HeadContactError(f"head body {body!r} is not in the model; give one of: {', '.join(names[:40])}")
    return bid


def find_floor(model, floor: str | int | None = None) -> int:
    """The floor geom: ``floor`` (a name or index), else the model's only colliding world plane
    (or the one named floor/ground among several)."""
    if floor is not None:
        if isinstance(floor, (int, np.integer)):
            gid = int(floor)
            if not 0 <= gid < model.ngeom:
                raise HeadContactError(f"floor geom index {floor} is not a geom of this model (0..{model.ngeom - 1})")
        else:
            gid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, str(floor))
            if gid < 0:
                raise HeadContactError(f"floor geom {floor!r} is not in the model; name one of its world geoms")
        if int(model.geom_bodyid[gid]) != 0:
            raise HeadContactError(f"floor geom {floor!r} belongs to body "
                                   f"{_name(model, mujoco.mjtObj.mjOBJ_BODY, model.geom_bodyid[gid], 'body')!r}, "
                                   "not to the world; give a world geom (the ground)")
        return gid
    planes = [g for g in range(model.ngeom) if int(model.geom_bodyid[g]) == 0
              and int(model.geom_type[g]) == int(mujoco.mjtGeom.mjGEOM_PLANE) and collides(model, g)]
    if len(planes) == 1:
        return planes[0]
    named = [g for g in planes if (mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g) or "").lower()
             in ("floor", "ground")]
    if len(named) == 1:
        return named[0]
    if not planes:
        raise HeadContactError("the model has no colliding world plane to fall on; add a floor plane to the model "
                               "or name the ground geom (floor=NAME)")
    raise HeadContactError("the model has several world planes (" + ", ".join(geom_label(model, g) for g in planes)
                           + "); name the one the head strikes (floor=NAME)")


def switch_off_head_floor(model, geoms: Sequence[int], floor: int) -> list[str]:
    """Stop native contacts between ``geoms`` and ``floor`` only (module docstring); returns notes."""
    heads = set(int(g) for g in geoms)
    used = 0
    for arr in (model.geom_contype, model.geom_conaffinity):
        for v in arr:
            used |= int(v)
    free = [b for b in range(32) if not used >> b & 1]
    if not free:
        raise HeadContactError("every contype/conaffinity bit of the model is in use; free one so the head-floor "
                               "contact can be switched off, or use mode='scaled'")
    bit = 1 << free[0]
    ct_f, ca_f = int(model.geom_contype[floor]), int(model.geom_conaffinity[floor])
    for g in range(model.ngeom):
        if g == floor or g in heads or int(model.geom_bodyid[g]) == 0:
            continue
        if (ct_f & int(model.geom_conaffinity[g])) or (int(model.geom_contype[g]) & ca_f):
            model.geom_contype[g] = int(model.geom_contype[g]) | bit
    model.geom_contype[floor] = 0
    model.geom_conaffinity[floor] = bit
    notes = []
    for p in range(model.npair):
        pair = {int(model.pair_geom1[p]), int(model.pair_geom2[p])}
        if floor in pair and pair & heads:
            model.pair_margin[p] = PAIR_OFF_MARGIN_M
            notes.append(f"the explicit <pair> {_name(model, mujoco.mjtObj.mjOBJ_PAIR, p, 'pair')} between the head "
                         "and the floor is switched off (margin -1 m)")
    return notes


def law_stiffness(subject: str, surface: str) -> float:
    """k (N/m^1.5) of an age group's law on a surface (:func:`engines.law.law_stiffness`)."""
    from hertz_head_drop.engines.law import law_stiffness as k_of
    try:
        return k_of(subject, surface)
    except ValueError as e:
        raise HeadContactError(str(e)) from None


class HeadContact:
    """The head-floor contact of a user's MuJoCo model kept on ``F = k x^1.5 (1 + alpha xdot)``.

    Parameters
    ----------
    model : mujoco.MjModel
        The user's compiled model; changed in place as the console message says (``notes``).
    body : str or int
        The head body; its whole subtree's collision geoms make the head contact.
    subject, surface : the age group and surface whose calibrated k is used
        (``scenes.registry``), unless ``k_N_per_m1p5`` or ``params`` gives it.
    restitution : float or None
        None: elastic Hertz. e in (0, 1): Hunt-Crossley damping; alpha is solved per impact from
        the touchdown normal speed v0 and the effective mass there so that a free mass m_eff at
        v0 would rebound with e (``engines.hertz.dissipative.exact_alpha``), unless
        ``alpha_s_per_m`` fixes a constant alpha (a constant alpha gives a speed-dependent e).
    params : path or dict
        An export JSON (``calibration/export.py --engine mujoco``): its k, and for
        ``mode="scaled"`` its solref/solimp and calibration mass.
    mode : "applied" (exact force law, default) or "scaled" (native contact, per-step m_eff).
    floor : the floor geom (name or index); default the model's only world plane.
    geoms : the head geoms (names or indices) when the head is a geom of a larger body
        (``check-model --geom``); default every collision geom of the body's subtree.
    """

    def __init__(self, model, body: str | int = "head", subject: str = "11mo", surface: str = "aluminium",
                 restitution: float | None = None, params=None, mode: str = "applied", floor=None,
                 k_N_per_m1p5: float | None = None, alpha_s_per_m: float | None = None, geoms=None,
                 quiet: bool = False):
        if mode not in MODES:
            raise HeadContactError(f"HeadContact mode {mode!r}; give one of {', '.join(MODES)}")
        self.model, self.mode = model, mode
        self.body = find_body(model, body)
        self.geoms = head_geoms(model, self.body) if geoms is None else resolve_geoms(model, self.body, geoms)
        if not self.geoms:
            raise HeadContactError(f"head body {body!r} and the bodies below it have no collision geom; name the body "
                                   "that carries the head's collision sphere")
        self.floor = find_floor(model, floor)
        p = _read_params(params) if params is not None else None
        self.k = float(k_N_per_m1p5 if k_N_per_m1p5 is not None else
                       p["hertz_k_N_per_m1p5"] if p is not None and "hertz_k_N_per_m1p5" in p else
                       law_stiffness(subject, surface))
        if not (self.k > 0 and math.isfinite(self.k)):
            raise HeadContactError(f"stiffness k {self.k!r} N/m^1.5 must be > 0")
        if restitution is not None:
            from hertz_head_drop.engines.hertz.dissipative import _check_e
            try:
                restitution = _check_e(restitution)
            except ValueError as e:
                raise HeadContactError(str(e)) from None
        self.restitution = restitution
        self.alpha_fixed = alpha_s_per_m
        self.notes: list[str] = [f"head contact: geoms {', '.join(geom_label(model, g) for g in self.geoms)} "
                                 f"(the subtree of body {_name(model, mujoco.mjtObj.mjOBJ_BODY, self.body, 'body')!r}) "
                                 f"on floor {geom_label(model, self.floor)}, k = {self.k:.6g} N/m^1.5"]
        self._law = None
        self._scaled = None
        if mode == "applied":
            self._setup_applied(alpha_s_per_m, restitution)
        else:
            self._setup_scaled(p)
        self.m_eff_kg = math.nan
        self.alpha_s_per_m = float(alpha_s_per_m or 0.0)
        self.impact_speed_mps = math.nan
        if not quiet:
            for n in self.notes:
                print(f"HeadContact: {n}")

    def _setup_applied(self, alpha_s_per_m, restitution) -> None:
        """Mode 'applied': the native head-floor contact off, the law applied at the deepest point."""
        model = self.model
        self.notes += switch_off_head_floor(model, self.geoms, self.floor)
        self.notes.append("the native head-floor contact is switched off (contype/conaffinity bits); "
                          "F = k x^1.5 (1 + alpha xdot) is applied at the deepest head point each step")
        self._law = HertzForce(model, self.body, self.geoms, self.floor, self.k,
                               alpha_s_per_m if alpha_s_per_m is not None else 0.0)
        if restitution is not None:
            self._law.on_touch = self._impact_alpha

    def _setup_scaled(self, p) -> None:
        """Mode 'scaled': the export's solref/solimp rescaled for m_eff before each step (diagexact)."""
        model = self.model
        if p is None or "solref" not in p:
            raise HeadContactError("HeadContact mode 'scaled' needs params=EXPORT.json (a MuJoCo export: solref, "
                                   "solimp and the mass they were calibrated at)")
        pr = int(model.geom_priority[self.floor]) + 1
        low = [g for g in self.geoms if int(model.geom_priority[g]) < pr]
        for g in low:
            model.geom_priority[g] = pr
        if low:   # without it MuJoCo mixes the head's solref with the floor's (solmix) and the law is lost
            self.notes.append(f"priority {pr} given to the head geoms (above the floor's) so their solref/solimp "
                              "govern the head-floor contact")
        self._scaled = MassScaledContact(model, self.body, self.geoms, self.floor, p["solref"], p["solimp"],
                                         float(p["mass_kg"]))
        self.notes.append("diagexact is turned on (a global option: every contact of the model now uses the exact "
                          "effective mass); the head geoms' solref/solimp are rescaled for m_eff before each step")

    # -- the per-step work ------------------------------------------------------------------
    def _impact_alpha(self, data) -> None:
        """At a new touchdown: the normal speed and m_eff there, and alpha for the restitution."""
        m = self.model
        p, self.m_eff_kg = contact_point_mass(m, data, self.body, self.geoms, self.floor)
        jacp = np.zeros((3, m.nv))
        mujoco.mj_jac(m, data, jacp, None, p, self.body)
        self.impact_speed_mps = max(-float(jacp[2] @ data.qvel), 0.0)
        if self.restitution is not None and self.alpha_fixed is None and self.impact_speed_mps > 0:
            from hertz_head_drop.engines.hertz.dissipative import exact_alpha
            g = float(-m.opt.gravity[2])
            self.alpha_s_per_m = exact_alpha(round(self.m_eff_kg, 9), self.k, round(self.impact_speed_mps, 9),
                                             self.restitution, g)
            self._law.alpha = self.alpha_s_per_m

    def step(self, data, nstep: int = 1) -> None:
        """``nstep`` calls of ``mj_step`` with the head-floor force kept on the law."""
        for _ in range(int(nstep)):
            if self._law is not None:
                self._law.apply(data)     # a new touchdown calls _impact_alpha first (restitution)
            else:
                self.m_eff_kg = self._scaled.update(data)
            mujoco.mj_step(self.model, data)

    @property
    def law_geom(self) -> int:
        """The head geom the applied force acted on in the last step (the deepest)."""
        return int(self._law.geom) if self._law is not None else -1

    def force(self, data) -> float:
        """The last head-floor normal force, N (the applied law, or the native contacts' sum)."""
        if self._law is not None:
            return float(self._law.force_N)
        return native_head_force(self.model, data, self.geoms, self.floor)[0]

    def to_dict(self) -> dict:
        return {"mode": self.mode, "k_N_per_m1p5": self.k, "restitution": self.restitution,
                "head_geoms": [geom_label(self.model, g) for g in self.geoms],
                "floor": geom_label(self.model, self.floor), "notes": list(self.notes)}


def native_head_force(model, data, geoms: Sequence[int], floor: int) -> tuple[float, dict[int, float], float]:
    """(total normal force of head-floor contacts N, per head geom N, other geoms' floor force N)
    from ``mj_contactForce`` (contact frame row 0 is the normal)."""
    heads = set(int(g) for g in geoms)
    f6 = np.zeros(6)
    per: dict[int, float] = {}
    other = 0.0
    for c in range(data.ncon):
        con = data.contact[c]
        if floor not in (con.geom1, con.geom2):
            continue
        o = int(con.geom2 if con.geom1 == floor else con.geom1)
        mujoco.mj_contactForce(model, data, c, f6)
        fn = abs(float(f6[0]))
        if o in heads:
            per[o] = per.get(o, 0.0) + fn
        else:
            other += fn
    return float(sum(per.values())), per, other


def _read_params(params) -> dict:
    """An export record (dict or JSON path): k, solref, solimp, mass_kg (the export's keys)."""
    if isinstance(params, dict):
        rec = params
    else:
        path = Path(params)
        try:
            rec = json.loads(path.read_text())
        except (OSError, ValueError) as e:
            raise HeadContactError(f"params file {str(path)!r} cannot be read as an export JSON ({e}); give the .json "
                                   "that calibration/export.py wrote") from None
    if "contact_stiffness_N_per_m1.5" not in rec or "mass_kg" not in rec:
        raise HeadContactError("params: not a MuJoCo export record (no contact_stiffness_N_per_m1.5 / mass_kg); give "
                               "the .json that calibration/export.py --engine mujoco wrote")
    out = {"hertz_k_N_per_m1p5": float(rec["contact_stiffness_N_per_m1.5"]), "mass_kg": float(rec["mass_kg"])}
    for key in ("solref", "solimp", "timestep_s", "subject", "restitution"):
        if key in rec:
            out[key] = rec[key]
    return out
