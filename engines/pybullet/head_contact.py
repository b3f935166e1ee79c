"""``PyBulletHeadContact``: keep a head link's contact with the floor on the infant law in a
user's own PyBullet world, whatever is attached to the head.

PyBullet's contactStiffness is a spring in force units (``F = K x_{n+1}``, backward Euler;
``shared/notes/contact-facts.md``), so unlike MuJoCo no effective mass enters; but a constant K
is a linear spring and cannot follow Hertz (a pasted URDF errs up to -27 %). Two per-step ways:

* ``mode="scheduled"`` (default): the native contact kept, its contactStiffness set before each
  step so that ``F ~= k x^1.5`` (:class:`engines.pybullet.hertz_contact.HertzStiffness`;
  measured on a head on a torso: F/(k x^1.5) = 1.0000);
* ``mode="applied"``: the native head-floor pair filtered out and ``F = k x^1.5 (1 + alpha
  xdot)`` applied at the deepest point (:class:`engines.pybullet.hertz_contact.HertzForce`).

Usage::

    hc = PyBulletHeadContact(p, body, link=head_link, plane=plane_id, subject="11mo", timestep_s=1e-4)
    for _ in range(n):
        hc.step()                    # p.stepSimulation() with the law kept
        F = hc.force()

The world needs ``numSubSteps 0`` and ``contactSlop 0`` at ``timestep_s`` (set by ``configure``).
"""
from __future__ import annotations

from hertz_head_drop.engines.law import law_stiffness
from hertz_head_drop.scenes.defaults import DEFAULT_TIMESTEP_S
from hertz_head_drop.engines.pybullet.hertz_contact import HertzForce, HertzStiffness

MODES = ("scheduled", "applied")


class PyBulletHeadContact:
    """The head link's floor contact held to the law (module docstring)."""

    def __init__(self, p, body: int, link: int, plane: int, subject: str = "11mo", surface: str = "aluminium",
                 timestep_s: float = DEFAULT_TIMESTEP_S, mode: str = "scheduled", k_N_per_m1p5: float | None = None,
                 alpha_s_per_m: float = 0.0, physicsClientId: int = 0, configure: bool = True):
        if mode not in MODES:
            raise ValueError(f"PyBulletHeadContact mode {mode!r}; give one of {', '.join(MODES)}")
        self.p, self.cid, self.mode = p, int(physicsClientId), mode
        self.k = float(k_N_per_m1p5 if k_N_per_m1p5 is not None else law_stiffness(subject, surface))
        self.dt = float(timestep_s)
        if configure:   # the schedule holds only without sub-steps and slop, at this timestep
            p.setPhysicsEngineParameter(fixedTimeStep=self.dt, numSubSteps=0, contactSlop=0.0,
                                        physicsClientId=self.cid)
        if mode == "scheduled":
            self._law = HertzStiffness(p, self.cid, body, link, plane, self.k, self.dt)
        else:
            self._law = HertzForce(p, self.cid, body, link, plane, self.k, alpha_s_per_m)
        self.body, self.link, self.plane = body, link, plane

    def step(self, n: int = 1) -> None:
        for _ in range(int(n)):
            if self.mode == "scheduled":
                self._law.update()
            else:
                self._law.apply()
            self.p.stepSimulation(physicsClientId=self.cid)

    def force(self) -> float:
        """The last head-floor normal force, N (the native contacts' sum, or the applied law)."""
        if self.mode == "applied":
            return float(self._law.force_N)
        pts = self.p.getContactPoints(self.body, self.plane, linkIndexA=self.link, physicsClientId=self.cid)
        return float(sum(c[9] for c in pts))
