"""Where a damped engine's Hunt–Crossley alpha comes from when a restitution e is asked (issue 25).

Hunt & Crossley's law ``F = k x^1.5 (1 + alpha xdot)`` with one constant alpha gives a
coefficient of restitution that falls with the impact speed (``e ~ 1 - 2/3 alpha v0`` for small
``alpha v0``, Hunt & Crossley 1975): alpha is the material's constant, e is not. An engine
asked for "e = 0.75" can therefore do one of two things (``alpha_mode``):

* ``"per_speed"``: re-derive alpha from e for every impact speed (``alpha_for(m, k, v0, e)``,
  as the dissipative reference of :mod:`.dissipative` does). The achieved e is the target at
  every height by construction, and alpha is not one material constant;
* ``"constant"``: one alpha, the one that gives e at a reference impact speed (the median
  tuned height's), kept at every speed: the physics of one material. e then varies with the
  impact speed as the law predicts (the reference is the same law with the same alpha).

The default stays ``"per_speed"`` (what the suite always did); every output that shows e says
which mode produced it (:func:`alpha_statement`).
"""
from __future__ import annotations

from hertz_head_drop.engines.hertz.dissipative import DissipativeHertzEngine, alpha_for
from hertz_head_drop.scenes import DropScene, SceneError

ALPHA_MODES = ("per_speed", "constant")
DEFAULT_ALPHA_MODE = "per_speed"


def check_alpha_mode(alpha_mode: str) -> str:
    """The mode's canonical name ("per-speed" is accepted for "per_speed"); SceneError otherwise."""
    mode = str(alpha_mode).strip().lower().replace("-", "_")
    if mode not in ALPHA_MODES:
        raise SceneError(f"alpha mode {alpha_mode!r} is unknown; use 'constant' (one Hunt-Crossley alpha, e varies "
                         "with the impact speed) or 'per_speed' (alpha re-derived per impact speed, e the target)")
    return mode


def check_alpha(alpha_mode: str, alpha_v0_mps: float | None) -> str:
    """The mode's canonical name; the constant mode needs its reference impact speed (m/s)."""
    mode = check_alpha_mode(alpha_mode)
    if mode == "constant" and alpha_v0_mps is None:
        raise SceneError("alpha mode 'constant' needs the impact speed at which alpha gives the restitution: "
                         "pass alpha_v0_mps=... (m/s)")
    return mode


def alpha_of(scene: DropScene, restitution: float, damping_formula: str = "exact", alpha_mode: str = "per_speed",
             alpha_v0_mps: float | None = None, k_N_per_m1p5: float | None = None) -> float:
    """alpha (s/m) for ``scene``: from e at the scene's own impact speed (``per_speed``), or at the
    fixed reference speed ``alpha_v0_mps`` (``constant``: the same alpha at every height for one
    head). ``k_N_per_m1p5`` replaces the scene's contact stiffness (gravity during contact kept)."""
    mode = check_alpha(alpha_mode, alpha_v0_mps)
    k = scene.stiffness_N_per_m1p5 if k_N_per_m1p5 is None else k_N_per_m1p5
    v0 = scene.v0_mps if mode == "per_speed" else float(alpha_v0_mps)
    return alpha_for(scene.mass_kg, k, v0, restitution, damping_formula, scene.gravity_mps2)


def constant_alpha(scenes, restitution: float, damping_formula: str = "exact") -> tuple[float, DropScene]:
    """(alpha s/m, scene) of the constant mode for a group of tuned ``scenes``: the median of their
    per-speed alphas (the upper middle one for an even count), i.e. the alpha that gives e at the
    median tuned height, and the first scene it belongs to."""
    alphas = [alpha_of(s, restitution, damping_formula) for s in scenes]
    alpha = sorted(alphas)[len(alphas) // 2]
    return alpha, next(s for s, a in zip(scenes, alphas) if a == alpha)


class ConstantAlphaReference:
    """The Hunt–Crossley reference with one alpha for every impact (gravity during contact):
    ``simulate(scene)`` is :class:`DissipativeHertzEngine` with ``alpha_of(scene, ...)`` at the
    fixed speed, so that an engine run in the constant mode is compared with the same law."""

    def __init__(self, restitution: float, damping_formula: str, alpha_v0_mps: float):
        self.restitution, self.damping_formula, self.alpha_v0_mps = restitution, damping_formula, float(alpha_v0_mps)
        self.name = "hertz_dissipative"

    def alpha(self, scene: DropScene) -> float:
        return alpha_of(scene, self.restitution, self.damping_formula, "constant", self.alpha_v0_mps)

    def simulate(self, scene: DropScene):
        return DissipativeHertzEngine(alpha_s_per_m=self.alpha(scene), contact_gravity=True).simulate(scene)


def alpha_statement(alpha_mode: str, restitution: float, alpha_s_per_m: float | None = None,
                    height_m: float | None = None) -> str:
    """What the shown e rests on, in one sentence (said wherever e is shown)."""
    if check_alpha_mode(alpha_mode) == "per_speed":
        return f"alpha re-derived per impact speed: e = {restitution:g} is the target by construction at every height"
    at = f" at {height_m:g} m" if height_m is not None else ""
    return (f"constant alpha = {alpha_s_per_m:.6g} s/m (e = {restitution:g}{at}): e depends on impact speed, "
            "as Hunt-Crossley predicts")
