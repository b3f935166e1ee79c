"""Dissipative Hertz reference: the Hunt–Crossley law for a sphere striking a half-space.

Law (Hunt & Crossley 1975, Eq. for the "damped Hertz" contact)::

    F = k x^(3/2) (1 + alpha xdot),   m x'' = m g_c - F,   x(0) = 0,  x'(0) = v0

with ``g_c = g`` when gravity acts during contact and 0 for the paper's Eq. 1 form.
Contact ends at x = 0. F cannot reach 0 earlier, with x > 0: ``u = 1 + alpha xdot`` obeys
``u' = alpha g_c - (alpha k / m) x^(3/2) u`` and starts at ``1 + alpha v0 > 0``, so at u = 0 its
slope is ``alpha g_c >= 0`` and u never crosses 0 (with g_c = 0, ``u(t) = u(0) exp(-(alpha k / m)
int_0^t x^(3/2) dt)`` exactly; ``tests/test_dissipation.py`` checks that identity on the
solution). The residual compression at separation is therefore 0, and the force needs no
separate end event. The coefficient of restitution is ``e = -xdot(t_sep) / v0``.

alpha (s/m) from a requested e (``damping_formula``):

* ``hunt_crossley``       alpha = 3 (1 - e) / (2 v0)        (Hunt & Crossley 1975)
* ``lankarani_nikravesh`` alpha = 3 (1 - e^2) / (4 v0)      (Lankarani & Nikravesh 1990)
* ``flores``              alpha = 8 (1 - e) / (5 e v0)      (Flores et al. 2011)
* ``exact``               alpha solved (Brent) so that the achieved e equals the request.

The published relations are approximations; :func:`solve` reports the achieved e.
Integration: DOP853 at rtol 1e-12 (as the elastic reference with gravity), with exact
events for the force peak (dF/dt = 0), the maximum compression (xdot = 0) and the end of
contact; with alpha = 0 it reproduces :mod:`.reference` to ~1e-10.

OpenSim/Simbody ``HuntCrossleyForce`` is ``f = k x^1.5 (1 + 1.5 c xdot)``: alpha = 1.5 c.
"""
from __future__ import annotations

import math
from dataclasses import dataclass
from functools import lru_cache

import numpy as np
from scipy import integrate, optimize

from hertz_head_drop.engines.base import Trajectory
from hertz_head_drop.scenes import DropScene, SceneError

FORMULAS = ("exact", "hunt_crossley", "lankarani_nikravesh", "flores")
RTOL = 1e-12
E_XTOL = 1e-12          # tolerance on the achieved restitution of the exact option


def _check_e(e: float) -> float:
    try:
        e = float(e)
    except (TypeError, ValueError):
        raise SceneError(f"restitution {e!r} is not a number; give a coefficient of restitution in (0, 1]") from None
    if not (0.0 < e <= 1.0):
        raise SceneError(f"restitution {e!r} is out of range; give a coefficient of restitution in (0, 1] "
                         "(1 = elastic, the Aprica head is about 0.75)")
    return e


def published_alpha(e: float, v0_mps: float, formula: str) -> float:
    """alpha (s/m) of a published restitution relation (module docstring)."""
    e, v0 = _check_e(e), float(v0_mps)
    if formula == "hunt_crossley":
        return 1.5 * (1.0 - e) / v0
    if formula == "lankarani_nikravesh":
        return 0.75 * (1.0 - e * e) / v0
    if formula == "flores":
        return 1.6 * (1.0 - e) / (e * v0)
    raise SceneError(f"damping formula {formula!r} has no closed form; valid: {', '.join(FORMULAS[1:])} "
                     "(or 'exact', solved by exact_alpha)")


@dataclass(frozen=True)
class DissipativeImpact:
    """One solved Hunt–Crossley impact (SI).

    t_sep_s: contact duration (force > 0); x_sep_m: compression at separation, always 0
    (module docstring), kept for the drop record's ``residual_compression_mm``;
    v_sep_mps: xdot at separation (< 0); restitution: -v_sep / v0; peak_force_N,
    t_peak_s: force peak and its time; max_compression_m, t_max_compression_s;
    dissipated_J: integral of alpha k x^1.5 xdot^2 dt (by quadrature of the solution);
    ends_by: always "x=0" (the record's ``contact_ends_by``).
    """

    mass_kg: float
    stiffness_N_per_m1p5: float
    v0_mps: float
    alpha_s_per_m: float
    gravity_mps2: float
    t_sep_s: float
    x_sep_m: float
    v_sep_mps: float
    restitution: float
    peak_force_N: float
    t_peak_s: float
    max_compression_m: float
    t_max_compression_s: float
    dissipated_J: float
    ends_by: str
    sol: object = None

    @property
    def peak_accel_mps2(self) -> float:
        return self.peak_force_N / self.mass_kg

    def state(self, t_s):
        """(x, v) at times within [0, t_sep] (dense DOP853 output)."""
        y = self.sol(np.clip(np.asarray(t_s, float), 0.0, self.t_sep_s))
        return y[0], y[1]

    def force(self, x, v):
        """Hunt–Crossley force k x^1.5 (1 + alpha v), >= 0."""
        x = np.clip(np.asarray(x, float), 0.0, None)
        return np.clip(self.stiffness_N_per_m1p5 * x ** 1.5 * (1.0 + self.alpha_s_per_m * np.asarray(v, float)),
                       0.0, None)


def _check(m, k, v0, alpha, g):
    for name, val in (("mass_kg", m), ("stiffness_N_per_m1p5", k), ("v0_mps", v0)):
        if not (math.isfinite(val) and val > 0):
            raise SceneError(f"hertz: {name} must be finite and > 0, got {val!r}")
    if not (math.isfinite(alpha) and alpha >= 0):
        raise SceneError(f"hertz: damping alpha_s_per_m must be finite and >= 0, got {alpha!r}")
    if not (math.isfinite(g) and g >= 0):
        raise SceneError(f"hertz: gravity during contact must be finite and >= 0, got {g!r}")


@lru_cache(maxsize=2048)
def solve(m: float, k: float, v0: float, alpha: float, g: float = 9.81) -> DissipativeImpact:
    """Integrate one Hunt–Crossley impact (module docstring); ``g = 0`` is paper Eq. 1's form."""
    m, k, v0, alpha, g = (float(a) for a in (m, k, v0, alpha, g))
    _check(m, k, v0, alpha, g)
    km = k / m

    def rhs(_t, y):
        x, v = max(y[0], 0.0), y[1]
        return [v, g - km * x ** 1.5 * (1.0 + alpha * v)]

    def jerk(_t, y):  # dF/dt / k: 1.5 x^0.5 v (1 + alpha v) + x^1.5 alpha a; zero at the force peak
        x, v = max(y[0], 0.0), y[1]
        a = g - km * x ** 1.5 * (1.0 + alpha * v)
        return 1.5 * math.sqrt(x) * v * (1.0 + alpha * v) + x ** 1.5 * alpha * a

    def vel(_t, y):
        return y[1]

    def out_x(_t, y):
        return y[0]

    jerk.direction, vel.direction = -1, -1
    out_x.terminal, out_x.direction = True, -1
    # an upper bound on the duration: the elastic pulse grows with neither damping nor gravity
    # beyond a few times its own length
    d_el = (1.25 * m * v0 ** 2 / k) ** 0.4
    t_max = 50.0 * 2.9432 * d_el / v0
    sol = integrate.solve_ivp(rhs, (0.0, t_max), [0.0, v0], method="DOP853", rtol=RTOL,
                              atol=[1e-15 * d_el, 1e-13 * v0], dense_output=True,
                              events=[jerk, vel, out_x])
    if sol.status != 1:
        raise RuntimeError(f"hertz: the dissipative contact did not end within {t_max:.3g} s "
                           f"(alpha {alpha:g} s/m); {sol.message}")
    t_sep = float(sol.t_events[2][0])
    y_sep = sol.y_events[2][0]
    t_pk = float(sol.t_events[0][0])
    y_pk = sol.y_events[0][0]
    t_xm = float(sol.t_events[1][0])
    x_max = float(sol.y_events[1][0][0])
    f_pk = k * max(y_pk[0], 0.0) ** 1.5 * (1.0 + alpha * y_pk[1])

    def power(t):  # dissipated power alpha k x^1.5 v^2
        x, v = sol.sol(t)
        return alpha * k * max(x, 0.0) ** 1.5 * v * v

    diss = 0.0
    if alpha > 0:
        for a, b in ((0.0, t_pk), (t_pk, t_xm), (t_xm, t_sep)):
            if b > a:
                diss += integrate.quad(power, a, b, epsabs=0, epsrel=1e-11, limit=400)[0]
    return DissipativeImpact(m, k, v0, alpha, g, t_sep, 0.0, float(y_sep[1]), -float(y_sep[1]) / v0,
                             float(f_pk), t_pk, x_max, t_xm, diss, "x=0", sol.sol)


def restitution_of(m: float, k: float, v0: float, alpha: float, g: float = 9.81) -> float:
    """Achieved coefficient of restitution of the law with damping ``alpha`` (s/m)."""
    return solve(m, k, v0, alpha, g).restitution


@lru_cache(maxsize=1024)
def exact_alpha(m: float, k: float, v0: float, e: float, g: float = 9.81) -> float:
    """alpha (s/m) whose achieved restitution equals ``e`` (Brent; |e error| < 1e-12).

    e(alpha) falls monotonically from the elastic value (1 without gravity) to 0; the
    bracket starts at the Flores et al. relation, accurate across e."""
    e = _check_e(e)
    e_el = restitution_of(m, k, v0, 0.0, g)
    if e >= e_el:
        if e - e_el > 1e-9:
            raise SceneError(f"restitution {e} exceeds the elastic law's {e_el:.9f}")
        return 0.0

    def f(a):
        try:
            return restitution_of(m, k, v0, a, g) - e
        except RuntimeError:  # so damped that the head settles on the surface: no rebound, e = 0
            return -e
    hi = published_alpha(e, v0, "flores") * 1.5
    while f(hi) > 0:
        hi *= 2.0
    return float(optimize.brentq(f, 0.0, hi, xtol=1e-14 / v0, rtol=1e-13, maxiter=200))


def alpha_for(m: float, k: float, v0: float, e: float, formula: str = "exact", g: float = 9.81) -> float:
    """alpha (s/m) for a requested restitution by ``formula`` (one of :data:`FORMULAS`)."""
    if formula not in FORMULAS:
        raise SceneError(f"damping formula {formula!r} is unknown; valid: {', '.join(FORMULAS)}")
    if formula == "exact":
        return exact_alpha(float(m), float(k), float(v0), _check_e(e), float(g))
    return published_alpha(e, v0, formula)


class DissipativeHertzEngine:
    """The Hunt–Crossley reference as an engine (``simulate(scene) -> Trajectory``).

    restitution: requested e in (0, 1]; damping_formula: how alpha follows from it
    (:data:`FORMULAS`), or give ``alpha_s_per_m`` directly. The trajectory covers
    [0, t_sep], the contact (force peak and maximum compression sampled exactly; it ends
    at x = 0, module docstring); ``info["exact"]`` holds the event-located values and
    ``info["dissipation"]`` the achieved restitution, alpha and residual compression (0).
    """

    def __init__(self, restitution: float | None = None, damping_formula: str = "exact",
                 contact_gravity: bool = True, n_samples: int = 2001, alpha_s_per_m: float | None = None):
        if (restitution is None) == (alpha_s_per_m is None):
            raise SceneError("DissipativeHertzEngine: give exactly one of restitution or alpha_s_per_m")
        if damping_formula not in FORMULAS:
            raise SceneError(f"damping formula {damping_formula!r} is unknown; valid: {', '.join(FORMULAS)}")
        self.restitution = None if restitution is None else _check_e(restitution)
        self.damping_formula = damping_formula if alpha_s_per_m is None else "given"
        self.alpha_given = alpha_s_per_m
        self.contact_gravity = bool(contact_gravity)
        self.n_samples = int(n_samples) | 1
        self.name = "hertz_dissipative" if self.contact_gravity else "hertz_dissipative_eq1"

    def alpha(self, scene: DropScene) -> float:
        if self.alpha_given is not None:
            return float(self.alpha_given)
        g = scene.gravity_mps2 if self.contact_gravity else 0.0
        return alpha_for(scene.mass_kg, scene.stiffness_N_per_m1p5, scene.v0_mps, self.restitution,
                         self.damping_formula, g)

    def impact(self, scene: DropScene) -> DissipativeImpact:
        g = scene.gravity_mps2 if self.contact_gravity else 0.0
        return solve(scene.mass_kg, scene.stiffness_N_per_m1p5, scene.v0_mps, self.alpha(scene), g)

    def simulate(self, scene: DropScene) -> Trajectory:
        imp = self.impact(scene)
        m = imp.mass_kg
        # the force peak and the maximum compression are samples, so that sampled maxima are exact
        knots = (0.0, imp.t_peak_s, imp.t_max_compression_s, imp.t_sep_s)
        parts = [np.linspace(a, b, max(3, int(round(self.n_samples * (b - a) / imp.t_sep_s)) + 1))
                 for a, b in zip(knots[:-1], knots[1:])]
        t = np.concatenate([parts[0]] + [p[1:] for p in parts[1:]])
        x, v = imp.state(t)
        # the end is the x = 0 event itself; the dense output lands within ~1e-17 m of it
        x[0] = x[-1] = 0.0
        f = imp.force(x, v)
        return Trajectory(t_s=t, x_m=x, v_mps=v, a_mps2=f / m, force_N=f, mass_kg=m, engine=self.name,
                          scene=scene.name, contact_gravity=self.contact_gravity,
                          info={"stiffness_N_per_m1p5": imp.stiffness_N_per_m1p5, "v0_mps": imp.v0_mps,
                                "exact": {"max_compression_m": imp.max_compression_m,
                                          "peak_force_N": imp.peak_force_N,
                                          "peak_accel_mps2": imp.peak_accel_mps2,
                                          "pulse_width_s": imp.t_sep_s, "time_to_peak_s": imp.t_peak_s},
                                "dissipation": dissipation_record(imp, self.restitution, self.damping_formula)})


def dissipation_record(imp: DissipativeImpact, requested: float | None, formula: str) -> dict:
    """The fields a drop JSON gains (achieved e, alpha, residual compression), SI plus mm."""
    return {"coefficient_of_restitution": imp.restitution, "requested_restitution": requested,
            "damping_formula": formula, "damping_alpha_s_per_m": imp.alpha_s_per_m,
            "residual_compression_mm": imp.x_sep_m * 1e3, "contact_ends_by": imp.ends_by,
            "dissipated_energy_J": imp.dissipated_J}


class DampingFormulaWarning(UserWarning):
    """A published damping formula gives another restitution than the one asked for."""


def formula_restitutions(scenes, restitution: float, formula: str) -> list[tuple[DropScene, float]]:
    """(scene, achieved e) of the reference with gravity during contact (as every engine is tuned
    against) when ``formula``'s alpha is used for the asked ``restitution``."""
    out = []
    for s in scenes:
        m, k, v0, g = s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps, s.gravity_mps2
        out.append((s, restitution_of(m, k, v0, alpha_for(m, k, v0, restitution, formula, g), g)))
    return out


def formula_note(scenes, restitution: float | None, formula: str, fix: str = "damping_formula='exact'") -> str | None:
    """One line when ``formula`` (a published closed form) gives another e than the asked
    ``restitution`` on ``scenes`` (measured against the dissipative reference), naming ``fix``
    (the API's ``damping_formula='exact'``; a command passes ``--damping-formula exact``);
    None for ``exact``, an elastic run, or when the achieved e rounds to the asked one."""
    if restitution is None or float(restitution) == 1.0 or formula == "exact":
        return None
    got = formula_restitutions(list(scenes), float(restitution), formula)
    if not got or all(round(e, 3) == round(float(restitution), 3) for _, e in got):
        return None
    if len(got) <= 4:
        where = ", ".join(f"{e:.3f} at {s.drop_height_m:g} m" for s, e in got)
    else:
        es = [e for _, e in got]
        where = f"{min(es):.3f} to {max(es):.3f} over {len(got)} drops"
    return (f"damping formula {formula} gives restitution e = {where} (measured against the dissipative "
            f"Hunt-Crossley reference), not the {float(restitution):g} asked; {fix} gives e = {float(restitution):g}")
