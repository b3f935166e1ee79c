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


# -- 3. the report ---------------------------------------------------------------------------
@pytest.fixture(scope="module")
def hertz_report(tmp_path_factory):
    from hertz_head_drop.compare.pipeline import run
    out = tmp_path_factory.mktemp("run25b")
    run(out, engines=["hertz"], progress=False)
    return out


def test_params_table_cells_hold_no_raw_records_or_timings():
    from hertz_head_drop.compare.sections.engine_parameters import params_md
    achieved = [{"height_m": h, "opensim": {"peak_accel_g": 119.30969349762469},
                 "hertz": {"peak_accel_g": 119.30962670721486}, "peak_accel_err_pct": 5.598e-05}
                for h in (0.15, 0.3, 0.6, 1.0, 2.0)]
    md = params_md([{"engine": "opensim", "group": "P14M_aluminium", "worst_err_pct": 0.00799,
                     "heights_m": [0.15, 0.3], "achieved": achieved, "fit_wall_s": 0.136,
                     "settings_tried": [{"accuracy": 0.001, "samples_per_pulse": 1100}]}])
    table = [line for line in md.splitlines() if line.startswith("|")]
    assert "{" not in "\n".join(table) and "wall_s" not in "\n".join(table)
    assert max(len(c) for line in table for c in line.split("|")) < 40
    assert "0.00799" in table[2] and "[0.15, 0.3]" in table[2]
    assert "`achieved`" in md and "`settings_tried`" in md and "engine_parameters.json" in md


def test_html_report_has_a_table_of_contents_linking_every_section(tmp_path):
    import re
    from hertz_head_drop.compare.html_report import markdown_to_html
    md = "# Report\n\nintro\n\n## At a glance\n\ntext\n\n### sub\n\n## Run status\n\n## At a glance\n"
    page = markdown_to_html(md, tmp_path)
    nav = re.search(r'<nav class="toc">(.*?)</nav>', page, re.S)
    assert nav and page.index("<h1>") < page.index('<nav class="toc">') < page.index("<h2")
    links = re.findall(r'href="#([^"]+)"', nav.group(1))
    ids = re.findall(r'<h2 id="([^"]+)"', page)
    assert links == ids == ["at-a-glance", "run-status", "at-a-glance-2"]


def test_run_all_report_marks_the_2m_worst_and_explains_the_sd_count(hertz_report):
    import pandas as pd
    md = (hertz_report / "report.md").read_text()
    glance = md.split("## At a glance", 1)[1].split("\n## ", 1)[0]
    rep = pd.read_csv(hertz_report / "reproduction.csv")
    t9 = rep[(rep.table == "Table 9") & (rep.test_kind == "test") & (rep.quantity == "peak_accel_g")]
    worst_2m = {f"{v:+.1f}" for v in t9.gravity_vs_test_pct}
    rows = [r for r in glance.splitlines() if r.startswith("| hertz |")]
    marked = [r for r in rows if "(2 m)" in r]
    assert marked and all(any(w + " (2 m)" in r for w in worst_2m) for r in marked)
    assert "| hertz | neonate |" in glance and "(2 m)" not in [r for r in rows if "neonate" in r][0]
    assert "heads fractured" in glance.split("| engine |")[-1]           # the footnote below the table
    above = glance.split("| engine |")[0]
    assert "inside mean +- 1 SD" in above and "k of n" in above and "no SD" in above
    html = (hertz_report / "report.html").read_text()
    assert '<nav class="toc">' in html and 'href="#at-a-glance"' in html


def test_summary_csv_says_the_impact_direction_one_way(hertz_report):
    import pandas as pd
    s = pd.read_csv(hertz_report / "summary.csv")
    assert not s.case.str.contains(":").any()
    d = s[s.reference_kind.str.contains("vertex")]
    assert len(d) and set(d.reference_kind) >= {"test (Table 13, vertex)"}
    assert not s.duplicated(["case", "engine", "metric", "reference_kind"]).any()


def test_mujoco_targets_report_grades_no_wall_time(monkeypatch):
    require("mujoco")
    import pandas as pd
    from hertz_head_drop.engines.mujoco import targets
    rows = [{"subject": "neonate", "mode": m, "height_m": 0.3, "metric": "calibration_rollouts", "mujoco_value": 20,
             "hertz_value": math.nan, "err_pct": math.nan, "rollouts": 20, "wall_s": 5.0, "solref": (1, 2),
             "solimp": (1, 2), "target_pct": 100, "pass": True, "converged": True}
            for m in ("single_height", "multi_height")]
    monkeypatch.setattr(targets, "benchmark_rows", lambda: pd.DataFrame(rows))
    monkeypatch.setattr(targets, "calibrate", lambda scene: None)
    monkeypatch.setattr(targets, "max_timestep_within", lambda cal, tol_pct: {
        "max_timestep_s": 1e-4, "max_timestep_all_metrics_s": 1e-4, "limited_by_grid": False})
    rep = targets.report()
    text = "\n".join(b if isinstance(b, str) else b.to_string() for b in rep.blocks)
    assert "NO:" not in text                        # 20 rollouts is within the budget; 5 s is only a timing
    assert "this machine" in text and "not a result" in text
    cost = [b for b in rep.blocks if not isinstance(b, str) and "max_rollouts" in b.columns][0]
    assert list(cost.within_rollout_budget) == ["yes", "yes"]


# -- 4. damping: drop and the API say when the calibration used missed its target ------------
def test_drop_says_the_damped_mujoco_calibration_missed_its_target(capsys):
    require("mujoco")
    import json
    from hertz_head_drop.compare import drop
    rc = drop.main(["--engine", "mujoco", "--subject", "9mo", "--height", "0.3", "--restitution", "0.75", "--json"])
    cap = capsys.readouterr()
    out = json.loads(cap.out)
    p = out["parameters"]
    assert rc == 0 and p["converged"] is False and p["worst_err_pct"] > p["tol_pct"]   # measured: 3.2 % > 2 %
    lines = [w for w in cap.err.splitlines() if "did not meet its target" in w]
    assert len(lines) == 1, cap.err
    assert "converged: false" in lines[0] and f"worst error {p['worst_err_pct']:.3g} %" in lines[0]
    assert "(0.15, 0.3, 2 m)" in lines[0] and f"tolerance {p['tol_pct']:g} %" in lines[0]
    assert any("did not meet its target" in w for w in out["warnings"])
    # the elastic calibration meets its target: nothing said
    assert drop.main(["--engine", "mujoco", "--subject", "9mo", "--height", "0.3"]) == 0
    assert "did not meet its target" not in capsys.readouterr().err


def test_api_calibration_says_when_it_missed_its_target(monkeypatch):
    import hertz_head_drop as hhd
    from hertz_head_drop import engines
    scenes = [hhd.drop_scene("9mo", height_m=h) for h in (0.15, 2.0)]
    backend = engines.backend("hertz")
    monkeypatch.setattr(type(backend), "tune", lambda self, name, group, dt: (
        None, {"converged": False, "worst_err_pct": 3.21, "tol_pct": 2.0}), raising=False)
    monkeypatch.setattr(engines, "backend", lambda name: backend)
    with pytest.warns(hhd.CalibrationTargetWarning, match=r"converged: false\): worst error 3.21 % at its tuned "
                                                          r"heights \(0.15, 2 m\), tolerance 2 %"):
        cal = hhd.calibrate(scenes, engine="hertz")
    assert "3.21 %" in cal.target_note
    cal.params.update(converged=True)
    assert cal.target_note is None
