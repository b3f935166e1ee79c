"""Typed, validated description of one drop: a sphere (the head) onto a surface.

Contact law (paper Eq. 1, 2, 2a, 2b):

    m x'' = -k x^(3/2),   k = 4/3 E* sqrt(R*)
    1/E* = (1 - nu_s^2)/E_s + (1 - nu_h^2)/E_h,   1/R* = 1/R_s + 1/R_h

All quantities are SI. Every constructor validates its fields and raises
:class:`SceneError` naming the field, the value and the valid range.
"""
from __future__ import annotations

import math
from dataclasses import dataclass, field, replace
from typing import Any, Mapping

from hertz_head_drop.errors import HHDError
from hertz_head_drop.scenes.defaults import DEFAULT_TIMESTEP_S

G_MPS2 = 9.81  # m/s^2, the paper's value (Eq. 4)


class SceneError(HHDError, ValueError):
    """A scene field is outside its valid range."""


def _positive(owner: str, name: str, value: float, fix: str = "", allow_inf: bool = False) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise SceneError(f"{owner}.{name} = {value!r} is not a number; it must be a finite number > 0") from None
    if math.isnan(v) or v <= 0.0 or (math.isinf(v) and not allow_inf):
        rng = "> 0 (inf allowed for a flat plate)" if allow_inf else "finite and > 0"
        raise SceneError(f"{owner}.{name} = {value!r} is out of range; it must be {rng}{fix}")
    return v


def _poisson(owner: str, value: float) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        raise SceneError(f"{owner}.poisson = {value!r} is not a number; valid range is [0, 0.5)") from None
    if not (0.0 <= v < 0.5):
        raise SceneError(f"{owner}.poisson = {value!r} is out of range; valid range is [0, 0.5) "
                         "(0.5 is incompressible and makes 1 - nu^2 degenerate for Hertz contact)")
    return v


@dataclass(frozen=True)
class Head:
    """The impacting sphere.

    mass_kg: head mass; radius_m: sphere radius; modulus_Pa: Young's modulus E_h;
    poisson: nu_h in [0, 0.5). ``stiffness_N_per_m1p5`` optionally fixes the
    Hertz contact stiffness k directly (e.g. the paper's stated k of an age group);
    when None, k follows from Eq. 2 and the surface.
    """

    name: str
    mass_kg: float
    radius_m: float
    modulus_Pa: float
    poisson: float
    stiffness_N_per_m1p5: float | None = None

    def __post_init__(self) -> None:
        o = f"Head({self.name!r})"
        object.__setattr__(self, "mass_kg", _positive(o, "mass_kg", self.mass_kg))
        object.__setattr__(self, "radius_m", _positive(o, "radius_m", self.radius_m))
        object.__setattr__(self, "modulus_Pa", _positive(o, "modulus_Pa", self.modulus_Pa))
        object.__setattr__(self, "poisson", _poisson(o, self.poisson))
        if self.stiffness_N_per_m1p5 is not None:
            object.__setattr__(self, "stiffness_N_per_m1p5",
                               _positive(o, "stiffness_N_per_m1p5", self.stiffness_N_per_m1p5))


@dataclass(frozen=True)
class Surface:
    """The struck body: modulus_Pa, poisson, radius_m (math.inf for a flat plate)."""

    name: str
    modulus_Pa: float
    poisson: float
    radius_m: float = math.inf

    def __post_init__(self) -> None:
        o = f"Surface({self.name!r})"
        object.__setattr__(self, "modulus_Pa", _positive(o, "modulus_Pa", self.modulus_Pa))
        object.__setattr__(self, "poisson", _poisson(o, self.poisson))
        object.__setattr__(self, "radius_m", _positive(o, "radius_m", self.radius_m, allow_inf=True))


# engine option names accepted in EngineSettings.options (by each engine's own names); an
# unknown key is refused rather than ignored, so a typo never silently falls back to a default
ENGINE_OPTIONS = {"solref": "mujoco", "solimp": "mujoco", "contactStiffness": "pybullet", "contactDamping": "pybullet"}


@dataclass(frozen=True)
class EngineSettings:
    """Simulation settings shared by the time-stepping engines.

    timestep_s: integration step; duration_s: simulated time after first contact
    (None: the engine picks ~3 analytic pulse widths); integrator/solver/cone/condim are
    MuJoCo names (ignored by engines that lack them); ``options`` holds engine-specific
    extras by the engine's own names (e.g. ``{"solref": (-S, -D)}``).
    """

    timestep_s: float = DEFAULT_TIMESTEP_S
    duration_s: float | None = None
    integrator: str = "implicitfast"
    solver: str = "Newton"
    cone: str = "elliptic"
    condim: int = 1
    options: Mapping[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        _positive("EngineSettings", "timestep_s", self.timestep_s,
                  "; use e.g. 1e-4 s (these impacts last 5-20 ms)")
        if self.duration_s is not None:
            _positive("EngineSettings", "duration_s", self.duration_s)
        if self.condim not in (1, 3, 4, 6):
            raise SceneError(f"EngineSettings.condim = {self.condim!r}; valid values are 1, 3, 4, 6")
        unknown = sorted(set(self.options or {}) - set(ENGINE_OPTIONS))
        if unknown:
            raise SceneError(f"EngineSettings.options has unknown key(s) {', '.join(map(repr, unknown))}; "
                             f"valid: {', '.join(f'{k} ({e})' for k, e in ENGINE_OPTIONS.items())}")


@dataclass(frozen=True)
class DropScene:
    """A head dropped onto a surface.

    Give exactly one of ``height_m`` (free fall, v0 = sqrt(2 g h), paper Eq. 4) or
    ``contact_velocity_mps``. ``tags`` are registry labels.
    """

    name: str
    head: Head
    surface: Surface
    height_m: float | None = None
    contact_velocity_mps: float | None = None
    settings: EngineSettings = field(default_factory=EngineSettings)
    tags: tuple[str, ...] = ()
    gravity_mps2: float = G_MPS2

    def __post_init__(self) -> None:
        o = f"DropScene({self.name!r})"
        if (self.height_m is None) == (self.contact_velocity_mps is None):
            raise SceneError(f"{o}: give exactly one of height_m or contact_velocity_mps "
                             f"(got height_m={self.height_m!r}, contact_velocity_mps={self.contact_velocity_mps!r})")
        if self.height_m is not None:
            object.__setattr__(self, "height_m", _positive(o, "height_m", self.height_m))
        else:
            object.__setattr__(self, "contact_velocity_mps",
                               _positive(o, "contact_velocity_mps", self.contact_velocity_mps))
        _positive(o, "gravity_mps2", self.gravity_mps2)
        object.__setattr__(self, "tags", tuple(self.tags))

    # --- derived quantities ---------------------------------------------------------
    @property
    def v0_mps(self) -> float:
        """Contact velocity, m/s (Eq. 4: v = sqrt(2 g h), air resistance neglected)."""
        if self.contact_velocity_mps is not None:
            return self.contact_velocity_mps
        return math.sqrt(2.0 * self.gravity_mps2 * self.height_m)

    @property
    def drop_height_m(self) -> float:
        """Free-fall height that gives v0 (h = v0^2 / 2 g)."""
        return self.height_m if self.height_m is not None else self.v0_mps ** 2 / (2 * self.gravity_mps2)

    @property
    def effective_modulus_Pa(self) -> float:
        """E* of Eq. 2a."""
        return effective_modulus(self.head.modulus_Pa, self.head.poisson,
                                 self.surface.modulus_Pa, self.surface.poisson)

    @property
    def effective_radius_m(self) -> float:
        """R* of Eq. 2b (= head radius on a flat plate)."""
        return 1.0 / (1.0 / self.head.radius_m + 1.0 / self.surface.radius_m)

    @property
    def stiffness_N_per_m1p5(self) -> float:
        """Hertz contact stiffness k, N/m^1.5 (Eq. 2), or the head's fixed k."""
        if self.head.stiffness_N_per_m1p5 is not None:
            return self.head.stiffness_N_per_m1p5
        return 4.0 / 3.0 * self.effective_modulus_Pa * math.sqrt(self.effective_radius_m)

    @property
    def mass_kg(self) -> float:
        return self.head.mass_kg

    def with_settings(self, **kw: Any) -> "DropScene":
        return replace(self, settings=replace(self.settings, **kw))

    def with_(self, **kw: Any) -> "DropScene":
        return replace(self, **kw)


def effective_modulus(E_head_Pa: float, nu_head: float, E_surf_Pa: float, nu_surf: float) -> float:
    """E* from Eq. 2a: 1/E* = (1-nu_s^2)/E_s + (1-nu_h^2)/E_h."""
    return 1.0 / ((1.0 - nu_surf ** 2) / E_surf_Pa + (1.0 - nu_head ** 2) / E_head_Pa)


def head_modulus_from_effective(E_star_Pa: float, nu_head: float, E_surf_Pa: float, nu_surf: float) -> float:
    """Invert Eq. 2a for E_h given E*."""
    inv = 1.0 / E_star_Pa - (1.0 - nu_surf ** 2) / E_surf_Pa
    if inv <= 0:
        raise SceneError(f"E* = {E_star_Pa!r} Pa is not below the surface's own limit; no head modulus gives it")
    return (1.0 - nu_head ** 2) / inv
