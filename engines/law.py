"""The calibrated infant law a head contact is held to, engine-independent."""
from __future__ import annotations


def law_stiffness(subject: str, surface: str = "aluminium") -> float:
    """k (N/m^1.5) of an age group's calibrated law on a surface (``scenes.registry.drop``;
    off aluminium k is re-derived from the materials, Eq. 2). Raises ValueError naming the
    valid names for an unknown subject or surface."""
    from hertz_head_drop.scenes import registry
    from hertz_head_drop.scenes.scene import SceneError
    try:
        return float(registry.drop(registry.canonical_subject(subject), registry.surface(surface).name,
                                   0.3).stiffness_N_per_m1p5)
    except SceneError as e:
        raise ValueError(str(e)) from None
