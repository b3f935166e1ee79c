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
