"""Mutation-found gaps in engines/opensim/user_model.py (issue 27 item 1): its refusals word for word,
the isolated head's identity fields, the drop at the caller's timestep and duration, and the patch
record's rule. The model is the .osim that test_oracles_engine_patches.py builds with the OpenSim
API; the oracle is the values written here and the trajectory's own sampling."""
from __future__ import annotations

import numpy as np
import pytest

from tests.helpers import require

require("opensim")

from hertz_head_drop.engines.opensim.user_model import apply_opensim, isolate_opensim, simulate_opensim  # noqa: E402
from hertz_head_drop.engines.user_model import CheckError  # noqa: E402
from tests.test_oracles_engine_patches import _osim  # noqa: E402


def test_a_head_body_is_required_word_for_word(tmp_path):
    """(A body of mass 0, the other refusal, cannot be written: OpenSim refuses to load the file.)"""
    path = _osim(tmp_path)
    with pytest.raises(CheckError) as e:
        isolate_opensim(path)
    assert str(e.value) == "check_model: engine=opensim takes body=NAME (the head body), optionally geom=SPHERE"


def test_the_head_is_opensims_upright_and_the_notes_say_how_to_pick_another_sphere(tmp_path):
    head = isolate_opensim(_osim(tmp_path), body="head")
    assert head.engine == "opensim" and head.iquat.tolist() == [1.0, 0.0, 0.0, 0.0]
    assert any(n.endswith("only 'skull' is checked (geom=NAME picks another)") for n in head.notes)


def test_the_drop_runs_for_the_callers_duration(tmp_path):
    """The duration is the caller's (OpenSim reports at its own interval; the timestep is only the
    integrator's largest step, engines/opensim/drop.py)."""
    head = isolate_opensim(_osim(tmp_path), body="head")
    for duration in (0.05, 0.15):
        tr = simulate_opensim(head, 0.05, 2e-4, 9.81, duration)
        assert duration - 5e-5 < tr.t_s[-1] <= duration
        assert tr.scene == "head_0.05m"
        assert tr.info["max_tilt_deg"] == 0.0 and tr.info["head_contact"] == head.contact


def test_the_patch_record_states_simbodys_rule(tmp_path):
    head = isolate_opensim(_osim(tmp_path), body="head")
    rec = apply_opensim(head, {"engine_parameters": {"k_N_per_m1p5": 9.0e5}}, tmp_path / "p.osim")
    assert rec["rule"] == "s = 2^1.5 E_c, E_c = 3 k / (4 sqrt(R_sphere)) on the force's ContactParameters"


# ---- survivors of an unseen 1/10 sample (offset 5) of 2026-12-18 ----------------------------------
def test_a_head_lighter_than_a_kilogram_is_accepted(tmp_path):
    """An infant head below 1 kg, from the file or given: both are used (only <= 0 is refused)."""
    import re
    path = _osim(tmp_path)
    assert isolate_opensim(path, body="head", mass_kg=0.5).mass_kg == 0.5
    light = tmp_path / "light.osim"
    text = path.read_text()
    assert len(re.findall(r"<mass>2\.2\d*</mass>", text)) == 1
    light.write_text(re.sub(r"<mass>2\.2\d*</mass>", "<mass>0.8</mass>", text))
    head = isolate_opensim(light, body="head")
    assert head.mass_kg == 0.8


def test_a_body_without_a_contact_sphere_is_named_with_its_geometry(tmp_path):
    osim = pytest.importorskip("opensim")
    model = osim.Model()
    body = osim.Body("head", 1.5, osim.Vec3(0), osim.Inertia(0.01, 0.01, 0.01))
    model.addBody(body)
    model.addJoint(osim.FreeJoint("free", model.getGround(), body))
    model.addContactGeometry(osim.ContactHalfSpace(osim.Vec3(0), osim.Vec3(0), body, "flat"))
    model.finalizeConnections()
    path = tmp_path / "flat.osim"
    model.printToXML(str(path))
    with pytest.raises(CheckError) as e:
        isolate_opensim(path, body="head")
    assert str(e.value) == ("check_model: body 'head' in flat.osim has no ContactSphere (contact geometry: "
                            "ContactHalfSpace); the Hunt-Crossley check needs a sphere (geom=NAME picks one)")
