"""Mutation-found gaps in calibration/params_file.py (issue 27 item 1): each extrapolation note word
for word and at the edges of its tolerance (heights 1e-9 relative, timestep 1e-9, mass 1e-6), the
warning that carries it, and the reader's messages for a missing file, bad JSON and a foreign engine."""
from __future__ import annotations

import json
import warnings

import pytest

from hertz_head_drop.calibration import params_file as pf
from hertz_head_drop.scenes import registry
from hertz_head_drop.scenes.scene import EngineSettings
from tests.helpers import require


def _scene(h=0.3, dt=1e-4):
    return registry.drop("9mo", "aluminium", h, settings=EngineSettings(timestep_s=dt))


def _doc(**kw):
    s = _scene()
    d = {"heights_m": [0.15, 0.3, 0.6], "timestep_s": 1e-4, "mass_kg": s.mass_kg, "surface": "aluminium"}
    d.update(kw)
    return d


def test_heights_inside_at_the_edges_and_outside_word_for_word():
    assert pf.extrapolation_notes(_doc(), _scene(0.6 * (1 + 5e-10))) == []
    assert pf.extrapolation_notes(_doc(), _scene(0.15 * (1 - 5e-10))) == []
    assert pf.extrapolation_notes(_doc(), _scene(1.0)) == [
        "height 1 m lies outside the file's tuned heights (0.15-0.6 m); its achieved errors do not cover it: "
        "re-export with heights_m=... including it"]
    assert len(pf.extrapolation_notes(_doc(), _scene(0.6 * (1 + 3e-9)))) == 1
    assert len(pf.extrapolation_notes(_doc(), _scene(0.15 * (1 - 3e-9)))) == 1


def test_a_one_height_file_covers_that_height_only():
    one = _doc(heights_m=[0.3, 0.3])
    assert pf.extrapolation_notes(one, _scene(0.3 * (1 + 5e-10))) == []
    assert pf.extrapolation_notes(one, _scene(0.31)) == [
        "height 0.31 m lies outside the file's tuned heights (0.3 m only); its achieved errors do not cover it: "
        "re-export with heights_m=... including it"]
    assert pf.extrapolation_notes(_doc(heights_m=[]), _scene(1.7)) == []


def test_timestep_mass_and_surface_notes_word_for_word_and_their_tolerances():
    s = _scene()
    assert pf.extrapolation_notes(_doc(timestep_s=1e-4 * (1 + 5e-10)), s) == []
    assert pf.extrapolation_notes(_doc(timestep_s=2e-4), s) == [
        "timestep 0.0001 s differs from the file's tuned timestep 0.0002 s; the contact law holds only there: "
        "use timestep_s=0.0002 or re-export at 0.0001"]
    assert pf.extrapolation_notes(_doc(mass_kg=s.mass_kg * (1 + 5e-7)), s) == []
    assert pf.extrapolation_notes(_doc(mass_kg=2.0), s) == [
        f"head mass {s.mass_kg:g} kg differs from the file's 2 kg (the engine's mass rule is applied, but the fit "
        "was not made at this mass)"]
    assert len(pf.extrapolation_notes(_doc(mass_kg=s.mass_kg * (1 + 3e-6)), s)) == 1
    assert pf.extrapolation_notes(_doc(surface="concrete"), s) == ["surface 'aluminium' differs from the file's 'concrete'"]
    assert pf.extrapolation_notes({"heights_m": None}, s) == []        # nothing recorded: nothing to compare


def test_warn_extrapolation_issues_each_note_with_the_file_name():
    s = _scene(1.0)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        notes = pf.warn_extrapolation(_doc(surface="concrete"), s, "p.json")
    assert len(notes) == 2 and [str(x.message) for x in w] == [f"p.json: {n}" for n in notes]
    assert all(x.category is pf.ExtrapolationWarning for x in w)
    with warnings.catch_warnings(record=True) as w:
        warnings.simplefilter("always")
        pf.warn_extrapolation(_doc(surface="concrete"), _scene())
    assert str(w[0].message) == "parameter file: surface 'aluminium' differs from the file's 'concrete'"


def test_reader_messages(tmp_path):
    with pytest.raises(pf.ParamsFileError) as e:
        pf.load(tmp_path / "none.json")
    assert str(e.value).startswith(f"parameter file {str(tmp_path / 'none.json')!r} not found; ")
    bad = tmp_path / "bad.json"
    bad.write_text('{"engine": "mujoco",\n "mass_kg": }')
    with pytest.raises(pf.ParamsFileError) as e:
        pf.load(bad)
    assert str(e.value).startswith(f"{bad}: not valid JSON (line 2, column 13: Expecting value); ")
    other = tmp_path / "other.json"
    other.write_text(json.dumps({"engine": "bullet3"}))
    with pytest.raises(pf.ParamsFileError) as e:
        pf.load(other)
    assert str(e.value) == (f"{other}: 'engine' is 'bullet3', expected one of {', '.join(pf.exporting_engines())}; "
                            "is this a file written by calibration/export.py?")
    assert "mujoco" in pf.exporting_engines() and "pybullet" in pf.exporting_engines()


HINT = "re-export it with: python calibration/export.py --engine {} --subject GROUP --out DIR"


def test_reader_messages_end_with_the_export_hint_for_the_right_engine(tmp_path):
    with pytest.raises(pf.ParamsFileError) as e:
        pf.load(tmp_path / "none.json")
    assert str(e.value) == f"parameter file {str(tmp_path / 'none.json')!r} not found; " + HINT.format("mujoco")
    with pytest.raises(pf.ParamsFileError) as e:
        pf.load(tmp_path / "none.json", engine="pybullet")
    assert str(e.value).endswith("; " + HINT.format("pybullet"))
    binary = tmp_path / "b.json"
    binary.write_bytes(b"\xff\xfe\x00\x81")
    with pytest.raises(pf.ParamsFileError) as e:
        pf.load(binary)
    assert str(e.value) == f"{binary}: not a text (JSON) file; " + HINT.format("mujoco")
    bad = tmp_path / "bad.json"
    bad.write_text("{")
    with pytest.raises(pf.ParamsFileError) as e:
        pf.load(bad)
    assert str(e.value).endswith("; " + HINT.format("mujoco"))
    short = tmp_path / "short.json"
    short.write_text(json.dumps({"engine": "mujoco", "mass_kg": 1.2, "solref": [0.01, 1.0], "solimp": [0.9, 0.95]}))
    with pytest.raises(pf.ParamsFileError) as e:
        pf.load(short)
    assert str(e.value) == (f"{short}: solref needs 2 numbers and solimp 5, got 2 and 2; " + HINT.format("mujoco"))


def test_the_version_warnings_word_for_word(tmp_path):
    ok = {"engine": "mujoco", "mass_kg": 1.2, "solref": [0.01, 1.0], "solimp": [0.9, 0.95, 0.001, 0.5, 2.0]}
    have = pf.installed_version("mujoco")
    f = tmp_path / "old.json"
    f.write_text(json.dumps(dict(ok, engine_version="0.0.1")))
    with pytest.warns(pf.EngineVersionWarning) as w:
        pf.load(f)
    assert str(w[0].message) == (f"{f}: tuned with mujoco 0.0.1, installed mujoco is {have}; the contact law may "
                                 f"differ. Re-check with python compare/drop.py --engine mujoco --params {f} (its "
                                 "errors vs Hertz), or re-export")
    g = tmp_path / "none.json"
    g.write_text(json.dumps(ok))
    with pytest.warns(pf.EngineVersionWarning) as w:
        pf.load(g)
    assert str(w[0].message) == (f"{g}: no engine_version recorded; cannot tell whether mujoco {have} reproduces it. "
                                 "Verify with python compare/drop.py --params FILE")


def test_engine_for_keeps_the_exported_solimp_and_takes_the_scenes_mass():
    require("mujoco")
    doc = {"engine": "mujoco", "mass_kg": 1.2, "solref": [0.01, 1.0], "solimp": [0.9, 0.95, 0.001, 0.5, 2.0]}
    eng, used = pf.engine_for(doc, _scene())
    assert used["solimp"] == [0.9, 0.95, 0.001, 0.5, 2.0]
    assert eng is not None


def test_a_nested_number_is_read_by_its_dotted_path(tmp_path):
    """_number follows a dotted path through nested objects (the engine_parameters block)."""
    doc = {"engine_parameters": {"contactStiffness": 2.5e5, "solref": [-0.01, -2.0]}}
    f = tmp_path / "p.json"
    assert pf._number(doc, "engine_parameters.contactStiffness", f, "pybullet") == 2.5e5
    with pytest.raises(pf.ParamsFileError, match=r"missing 'engine_parameters\.contactDamping' for a pybullet"):
        pf._number(doc, "engine_parameters.contactDamping", f, "pybullet")


@pytest.mark.parametrize("h0", [0.3, 2.0])
def test_a_one_height_file_holds_at_that_height_to_one_part_in_a_billion(h0):
    """A file tuned at one height covers that height only, to 1e-9 (of the height, or of 1 m below
    1 m): 0.5e-9 off is the same height, 1.5e-9 off is another (a note)."""
    doc = {"heights_m": [h0], "timestep_s": 1e-4, "mass_kg": None, "surface": None}
    unit = max(1.0, h0)

    def notes(h):
        s = registry.drop("neonate", "aluminium", h, settings=EngineSettings(timestep_s=1e-4))
        return pf.extrapolation_notes(doc, s)
    assert notes(h0 + 0.5e-9 * unit) == [] and notes(h0 - 0.5e-9 * unit) == []
    (n,) = notes(h0 + 1.5e-9 * unit)
    assert n.startswith(f"height {h0 + 1.5e-9 * unit:g} m lies outside the file's tuned heights ({h0:g} m only)")
