"""Mutation-found gaps in engines/pybullet/export.py (issue 27 item 1): an export with a given
contactDamping C (its speed-law rows re-run with that C), the record's surface and plane, and the
restitution-1 path (C solved for e = 1, its record). Fits cut short as in
test_oracles_export_records.py (the records do not depend on convergence). Oracle: the test's own
PyBullet loop (tests/helpers) at the record's own K(v0) and C, and PyBullet's own rebound."""
from __future__ import annotations

import json

import pytest

from tests.helpers import require

require("pybullet")

from hertz_head_drop.engines.pybullet import export as pe  # noqa: E402
from hertz_head_drop.engines.pybullet import fit as pf  # noqa: E402
from hertz_head_drop.engines.pybullet.speed_law import stiffness_for_speed  # noqa: E402
from hertz_head_drop.scenes import registry  # noqa: E402

HEIGHTS = [0.15, 0.6]


@pytest.fixture(scope="module")
def damped_c(tmp_path_factory):
    out = tmp_path_factory.mktemp("pbc")
    pe.export("neonate", 1e-4, HEIGHTS, out, max_evaluations=10, contact_damping=40.0)
    return json.loads((out / "neonate_pybullet.json").read_text())


def test_a_given_damping_is_in_the_speed_law_rows(damped_c):
    """The law's achieved rows are the drops at K(v0) of the law *and* the given C: re-run here with C."""
    doc = damped_c
    law, rows = doc["stiffness_law"], doc["achieved_speed_law"]
    for h, row in zip(HEIGHTS, rows):
        s = registry.drop("neonate", "aluminium", h)
        (again,) = pf.evaluate_params(s, [h], 1e-4, stiffness_for_speed(law, s.v0_mps), 40.0)
        assert row["peak_accel_err_pct"] == pytest.approx(again["peak_accel_err_pct"], abs=1e-9)
    assert doc["surface"] == "aluminium"
    assert doc["plane"] == {"contactStiffness": pe.PLANE_STIFFNESS, "contactDamping": 0.0, "lateralFriction": 1.0}
    assert doc["engine_parameters"]["contactDamping"] == 40.0 and doc["restitution"] is None


def test_restitution_one_is_the_elastic_export(tmp_path, damped_c):
    """export(restitution=1.0) is the elastic export, as the command's --restitution 1 (before: it tried
    to solve contactDamping for e = 1 and raised a ValueError, since PyBullet's numerical damping
    alone gives e < 1 at C = 0)."""
    one, none = tmp_path / "one", tmp_path / "none"
    pe.export("neonate", 1e-4, HEIGHTS, one, max_evaluations=10, restitution=1.0)
    pe.export("neonate", 1e-4, HEIGHTS, none, max_evaluations=10)
    a, b = (json.loads((d / "neonate_pybullet.json").read_text()) for d in (one, none))
    assert a["restitution"] is None and a["engine_parameters"] == b["engine_parameters"]
    assert a["achieved"] == b["achieved"] and a["stiffness_law"] == b["stiffness_law"]


def test_the_records_settings_and_tail_fields(damped_c, tmp_path_factory):
    """The fields a user pastes or reads (fresh 1/10 sample of 2026-12-18): the head's changeDynamics
    values (rigid head: no restitution, no damping of its motion), the start, the fit's message and
    the written files, each under its documented name and pointing at the files written."""
    from pathlib import Path
    doc = damped_c
    assert doc["engine_parameters"] == {"contactStiffness": doc["engine_parameters"]["contactStiffness"],
                                        "contactDamping": 40.0, "lateralFriction": 0.5, "restitution": 0.0,
                                        "linearDamping": 0.0, "angularDamping": 0.0}
    assert doc["start"] == "touchdown: centre at z = R with vz = -v0 (v0 = sqrt(2 g h))"
    assert isinstance(doc["message"], str) and doc["message"]
    assert set(doc["files"]) == {"urdf", "json", "snippet"}
    files = {k: Path(v) for k, v in doc["files"].items()}
    assert files["json"].name == "neonate_pybullet.json" and files["urdf"].suffix == ".urdf"
    assert all(p.is_file() for p in files.values())
    assert json.loads(files["json"].read_text()) == doc
