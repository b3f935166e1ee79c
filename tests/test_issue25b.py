"""Issue 25, second round: each item's behaviour, measured (protocol verdict line, Hybrid II
export refusal, report tables and marks, the MuJoCo damped calibration's convergence in drop)."""
from __future__ import annotations

import math

import pytest

from hertz_head_drop.calibration import export as export_cli
from hertz_head_drop.calibration import protocols as CP
from tests.helpers import require


# -- 1. protocols: the final verdict line names what was not graded ------------------------
@pytest.mark.parametrize("extra", [[], ["--subject", "aprica"]])
def test_protocol_final_verdict_line_says_not_graded(tmp_path, capsys, extra):
    require("mujoco")
    from hertz_head_drop.compare import check_model as cm
    from tests.test_protocols import linear_head
    model = linear_head(tmp_path / "m.xml", 4.54, 250, 0.376)
    rc = cm.main([str(model), "--body", "head", "--protocol", "hybrid3_50m", *extra, "--out", str(tmp_path / "o")])
    last = capsys.readouterr().out.strip().splitlines()[-1]
    assert last.startswith("check_model: ")
    assert "on the graded rules; not graded: lateral_component" in last, last
    assert rc == (0 if not extra else 1)   # the linear spring passes the protocol, not the Aprica law


# -- 2. Hybrid II: no elastic Hertz head meets the duration rule; export refuses ------------
def test_hertz_time_above_level_is_the_sampled_exact_pulse():
    from hertz_head_drop.compare.protocols import hertz_trace
    for peak in (210.0, 260.0):
        k = CP.k_for_peak(4.54, peak, 0.254)
        t, a = hertz_trace(4.54, k, 0.254, 1e-7)
        sampled_ms = (a >= 100).sum() * 1e-7 * 1e3
        assert CP.hertz_time_at_or_above_ms(4.54, k, 0.254, 100) == pytest.approx(sampled_ms, abs=2e-4)


def test_hybrid2_duration_rule_is_out_of_reach_at_any_mass():
    p = CP.get("hybrid2_50m")
    rows = [CP.duration_rule_reach(p, m)[0] for m in (1.0, 4.54, 10.0)]
    for r in rows:
        assert not r["reachable"]
        assert r["duration_min_ms"] == pytest.approx(2.04, abs=0.005)
        assert r["duration_max_ms"] == pytest.approx(2.28, abs=0.005)
    assert CP.duration_rule_reach(CP.get("hybrid3_50m"), 4.54) is None


def test_export_refuses_hybrid2_in_one_line(tmp_path, capsys):
    rc = export_cli.main(["--engine", "mujoco", "--protocol", "hybrid2_50m", "--mass", "4.54", "--out",
                          str(tmp_path / "x")])
    err = capsys.readouterr().err
    assert rc == 2 and len(err.strip().splitlines()) == 1, err
    assert "duration rule" in err and "2.04-2.28 ms" in err and "0.9-1.5 ms" in err
    assert not (tmp_path / "x").exists() or not any((tmp_path / "x").iterdir())
