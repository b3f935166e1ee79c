"""Mutation-found gap in engines/opensim/export.py (issue 27 item 1): a given DropScene exported at
other heights drops from each height (its own contact velocity is not carried over). Oracle:
v0 = sqrt(2 g h)."""
from __future__ import annotations

import dataclasses
import math

import pytest

from tests.helpers import require

require("opensim")

from hertz_head_drop.engines.opensim.export import _scenes  # noqa: E402
from hertz_head_drop.scenes import registry  # noqa: E402


def test_a_given_scene_drops_from_each_height():
    s = dataclasses.replace(registry.drop("9mo", "aluminium", 0.3), height_m=None, contact_velocity_mps=5.0)
    assert s.v0_mps == 5.0
    out = _scenes(s, [0.15, 0.6], 2e-4, "aluminium")
    assert [x.v0_mps for x in out] == [pytest.approx(math.sqrt(2 * s.gravity_mps2 * h), rel=1e-12) for h in (0.15, 0.6)]
    assert [x.settings.timestep_s for x in out] == [2e-4, 2e-4]
