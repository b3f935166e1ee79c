"""The scene the shared head, surface and height options describe (drop.py, export.py,
check_model.py), validated; the options themselves are declared in the command layer
(``hertz_head_drop/options.py``, the only layer that imports argparse)."""
from __future__ import annotations

import math

from hertz_head_drop.scenes import registry
from hertz_head_drop.scenes.scene import DropScene, EngineSettings, Head, SceneError, Surface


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
