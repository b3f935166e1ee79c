"""Rule 4: run_all, like every job, returns a result object (success, status, message, params,
achieved, to_dict()), and its to_dict() is the manifest's status."""
from __future__ import annotations

import json

import pytest

import hertz_head_drop as hhd
from hertz_head_drop.errors import HHDError


def test_run_all_returns_a_result_object_that_is_its_manifest(tmp_path):
    res = hhd.run_all(tmp_path / "r", quick=True, engines=["hertz"], progress=False, workers=1)
    assert res.success is True and res.status == "complete" and res.message == "every step ran"
    assert res.params["quick"] is True and res.achieved["failed_cases"] == 0
    assert "report.md" in res.achieved["files"]
    manifest = json.loads((tmp_path / "r" / "manifest.json").read_text())
    d = res.to_dict()
    assert manifest["steps"] == d["steps"] and manifest["files"] == d["files"]


def test_run_all_bad_workers_is_a_suite_error(tmp_path):
    with pytest.raises(HHDError, match=r"workers = 0; use workers >= 1"):
        hhd.run_all(tmp_path / "r", quick=True, engines=["hertz"], progress=False, workers=0)


def test_a_sweep_returns_a_result_object():
    import math
    from hertz_head_drop.compare.sweeping import stream_sweep
    res = stream_sweep(50, "hertz", seed=3, chunk=20)
    assert res.success and res.status == "complete" and res.message == "50 drops with hertz"
    assert res.params == {"n_drops": 50, "engine": "hertz"} and res.achieved["rows"] == 50
    d = res.to_dict()
    json.dumps(d)                                   # JSON-ready
    peak = d["summary"]["peak_accel_g"]
    assert peak["min"] <= peak["mean"] <= peak["max"] and math.isfinite(peak["mean"])
