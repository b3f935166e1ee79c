"""Parameter-file extrapolation warnings (issue 27): each note is present for a scene that
differs from the file in that one respect AND absent for the scene the file was tuned for.
The file's fields are written by the test from the scene's own primary values (the paper's
masses, the registry's surfaces), never read from an export."""
from __future__ import annotations

import warnings

import pytest

from hertz_head_drop.calibration import params_file as pf
from hertz_head_drop.scenes import registry
from hertz_head_drop.scenes.scene import EngineSettings

def _scene(subject="neonate", surface="aluminium", h=0.3, dt=1e-4):
    return registry.drop(subject, surface, h, settings=EngineSettings(timestep_s=dt))


def _doc(scene, heights=(0.3,)):
    return {"engine": "mujoco", "heights_m": list(heights), "timestep_s": scene.settings.timestep_s,
            "mass_kg": scene.mass_kg, "surface": scene.surface.name}


def test_the_matching_scene_gets_no_note_and_no_warning():
    s = _scene()
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert pf.warn_extrapolation(_doc(s), s) == []
    # inside a multi-height file's range (ends included), silent too
    for h in (0.15, 0.4, 2.0):
        assert pf.extrapolation_notes(_doc(s, (0.15, 0.6, 2.0)), _scene(h=h)) == []


def test_another_head_mass_is_noted_and_the_same_mass_is_not():
    s9, s0 = _scene("9mo"), _scene("neonate")
    assert s9.mass_kg != pytest.approx(s0.mass_kg, rel=1e-3)          # the paper's groups differ in mass
    notes = pf.extrapolation_notes(_doc(s0), s9)
    assert len(notes) == 1 and notes[0].startswith(f"head mass {s9.mass_kg:g} kg differs from the file's "
                                                   f"{s0.mass_kg:g} kg")
    # the same head (9mo file, 9mo scene) is silent; a mass within 1e-6 relative is the same head
    assert pf.extrapolation_notes(_doc(s9), s9) == []
    doc = dict(_doc(s9), mass_kg=s9.mass_kg * (1 + 1e-7))
    assert pf.extrapolation_notes(doc, s9) == []
    doc = dict(_doc(s9), mass_kg=s9.mass_kg * (1 + 1e-4))
    assert [n for n in pf.extrapolation_notes(doc, s9) if n.startswith("head mass")]


def test_another_timestep_height_and_surface_are_each_noted_alone():
    s = _scene()
    n = pf.extrapolation_notes(_doc(s), _scene(dt=5e-5))
    assert len(n) == 1 and n[0].startswith("timestep 5e-05 s differs from the file's tuned timestep 0.0001 s")
    n = pf.extrapolation_notes(_doc(s), _scene(h=0.6))
    assert len(n) == 1 and n[0].startswith("height 0.6 m lies outside the file's tuned heights (0.3 m only)")
    n = pf.extrapolation_notes(_doc(s, (0.15, 0.6)), _scene(h=1.0))
    assert len(n) == 1 and n[0].startswith("height 1 m lies outside the file's tuned heights (0.15-0.6 m)")
    n = pf.extrapolation_notes(_doc(s, (0.15, 0.6)), _scene(h=0.1))
    assert len(n) == 1 and "0.15-0.6 m" in n[0]
    other = _scene(surface="steel")
    n = pf.extrapolation_notes(_doc(s), other)
    # steel: the k changes with the surface but not the mass, so only the surface is noted
    assert n == ["surface 'steel' differs from the file's 'aluminium'"]
    with pytest.warns(pf.ExtrapolationWarning, match="surface 'steel'"):
        pf.warn_extrapolation(_doc(s), other, "f.json")
