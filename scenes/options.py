"""Command-line options every tool shares for the head, the surface and drop heights
(drop.py, export.py, check_model.py), and the scene they describe."""
from __future__ import annotations

import argparse
import math

from hertz_head_drop.scenes import registry
from hertz_head_drop.scenes.scene import DropScene, EngineSettings, Head, SceneError, Surface


def add_head_options(ap: argparse.ArgumentParser) -> None:
    """The head, surface and height options shared by drop.py and export.py."""
    ap.add_argument("--subject", help="a paper subject or age group, case-insensitive: "
                    + ", ".join(registry.subject_names()) + " (or give --mass --radius --modulus --poisson)")
    ap.add_argument("--mass", type=float, help="custom head: mass, kg (refused above "
                    f"{registry.MAX_PLAUSIBLE_HEAD_MASS_KG:g} kg: usually grams, e.g. 2159 for 2.159)")
    ap.add_argument("--radius", type=float, help="custom head: radius, m")
    ap.add_argument("--modulus", type=float, help="custom head: Young's modulus, Pa")
    ap.add_argument("--poisson", type=float, help="custom head: Poisson ratio, [0, 0.5)")
    ap.add_argument("--surface", default="aluminium",
                    help="struck surface, case-insensitive: " + ", ".join(registry.surface_names())
                    + " (default aluminium); or give --surface-modulus and --surface-poisson")
    ap.add_argument("--surface-modulus", type=float, help="custom flat surface: Young's modulus, Pa (e.g. foam 1.6e6)")
    ap.add_argument("--surface-poisson", type=float, help="custom flat surface: Poisson ratio, [0, 0.5)")
    ap.add_argument("--allow-high", action="store_true",
                    help=f"accept drop heights above {registry.MAX_PLAUSIBLE_HEIGHT_M:g} m (refused by default: "
                         "usually a unit slip, e.g. 30 for 0.3)")


def custom_surface(a) -> Surface | None:
    given = [v is not None for v in (a.surface_modulus, a.surface_poisson)]
    if not any(given):
        return None
    if not all(given):
        raise SceneError("a custom surface needs both --surface-modulus (Pa) and --surface-poisson")
    return Surface("custom_surface", a.surface_modulus, a.surface_poisson, math.inf)


def scene_from_args(a, height_m: float, settings: EngineSettings) -> DropScene:
    """The drop scene of the head/surface options at ``height_m`` (m)."""
    surf = custom_surface(a)
    registry.check_mass(a.mass)
    custom = [v is not None for v in (a.mass, a.radius, a.modulus, a.poisson)]
    if a.subject:
        if any(custom):
            raise SceneError("give either --subject or --mass/--radius/--modulus/--poisson, not both")
        if surf is None:
            return registry.drop(a.subject, a.surface, height_m, settings=settings)
        # the registry's k is for aluminium: on another surface Eq. 2 re-derives it from the materials
        head = registry.subject(a.subject, stiffness_from="materials")
        return DropScene(f"{head.name}_{surf.name}_{round(height_m * 100):d}cm", head, surf, height_m=height_m,
                         settings=settings)
    missing = [n for n, g in zip(("mass", "radius", "modulus", "poisson"), custom) if not g]
    if missing:
        raise SceneError(f"without --subject, give --{' --'.join(missing)}")
    head = Head("custom", a.mass, a.radius, a.modulus, a.poisson)
    return DropScene("custom", head, surf or registry.surface(a.surface), height_m=height_m, settings=settings)


def parse_heights(text: str, allow_high: bool, option: str) -> list[float]:
    try:
        hs = [float(h) for h in text.split(",") if h.strip()]
    except ValueError:
        raise SceneError(f"{option} {text!r}: give a comma list of heights in m, e.g. 0.15,0.3,2.0") from None
    if not hs or any(not (h > 0 and math.isfinite(h)) for h in hs):
        raise SceneError(f"{option} {text!r}: give one or more positive heights in m, e.g. 0.15,0.3,2.0")
    return [registry.check_height(h, allow_high, option) for h in hs]
