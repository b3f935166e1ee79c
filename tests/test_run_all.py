"""run_all end to end (Hertz only, fast), its atomic outputs and failure handling."""
import json
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pytest

from compare import engine_runs
from compare.pipeline import run

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def hertz_run(tmp_path_factory):
    out = tmp_path_factory.mktemp("run")
    status = run(out, engines=["hertz"], progress=False)
    return out, status


def test_outputs_and_content(hertz_run):
    out, status = hertz_run
    assert all(s["status"] == "ok" for s in status["steps"]), status["steps"]
    for f in ("summary.csv", "reproduction.csv", "report.md", "manifest.json", "figures/aprica_history.png",
              "figures/age_properties.png"):
        assert (out / f).exists(), f
    s = pd.read_csv(out / "summary.csv")
    assert list(s.columns) == ["case", "engine", "metric", "value", "reference", "reference_kind", "diff_pct"]
    row = s[(s.case == "aprica_steel_base") & (s.engine == "hertz_eq1") & (s.metric == "peak_accel_g")
            & s.reference_kind.str.startswith("paper_model")].iloc[0]
    assert row.value == pytest.approx(117.803, abs=1e-3) and row.reference == 119
    md = (out / "report.md").read_text()
    assert "## The paper's internal inconsistencies" in md and "Table 11" in md
    assert not list(out.glob(".*.tmp"))


def test_deterministic(hertz_run, tmp_path):
    out, _ = hertz_run
    run(tmp_path, engines=["hertz"], progress=False)
    assert (tmp_path / "summary.csv").read_bytes() == (out / "summary.csv").read_bytes()


def test_failing_engine_keeps_other_results(tmp_path, monkeypatch):
    def broken(scenes, dt):
        raise RuntimeError("engine exploded")
    monkeypatch.setitem(engine_runs.TUNERS, "broken", "tests.test_run_all:_broken")
    monkeypatch.setattr(sys.modules[__name__], "_broken", broken, raising=False)
    status = run(tmp_path, quick=True, engines=["hertz", "broken"], progress=False)
    assert any(s["status"] != "ok" for s in status["steps"])
    assert status["failed_cases"] > 0
    s = pd.read_csv(tmp_path / "summary.csv")
    assert (s.engine == "hertz").any()
    assert "engine exploded" in (tmp_path / "engine_failures.csv").read_text()


def _broken(scenes, dt):  # replaced in the test above
    raise RuntimeError("engine exploded")


def test_cli_exit_code_and_unwritable_out(tmp_path):
    r = subprocess.run([sys.executable, str(ROOT / "compare/run_all.py"), "--out", "/proc/nope", "--engines", "hertz"],
                       capture_output=True, text=True)
    assert r.returncode != 0 and "not writable" in r.stderr


def test_drop_cli_json():
    r = subprocess.run([sys.executable, str(ROOT / "compare/drop.py"), "--subject", "aprica", "--surface", "steel",
                        "--height", "0.376", "--json"], capture_output=True, text=True, check=True)
    d = json.loads(r.stdout)
    assert d["contact_gravity"] is True and d["peak_accel_g"] == pytest.approx(119.31, abs=0.01)
    r2 = subprocess.run([sys.executable, str(ROOT / "compare/drop.py"), "--subject", "aprica", "--surface", "steel",
                         "--height", "0.376", "--json", "--no-contact-gravity"], capture_output=True, text=True, check=True)
    assert json.loads(r2.stdout)["peak_accel_g"] == pytest.approx(117.80, abs=0.01)


@pytest.mark.parametrize("args,msg", [(["--subject", "P99X"], "unknown subject"),
                                      (["--mass", "-1", "--radius", "0.05", "--modulus", "1e6", "--poisson", "0.4"], "mass_kg"),
                                      (["--mass", "1", "--radius", "0.05", "--modulus", "1e6", "--poisson", "0.5"], "poisson"),
                                      (["--subject", "neonate", "--surface", "ice"], "unknown surface")])
def test_drop_cli_bad_input(args, msg):
    r = subprocess.run([sys.executable, str(ROOT / "compare/drop.py"), *args], capture_output=True, text=True)
    assert r.returncode == 2 and msg in r.stderr
