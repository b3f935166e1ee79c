"""check_model() as an API call (issue 24, rules 2, 4, 5): it returns a result object, every
output file is written once from it (nothing re-reads its own output), ``protocol`` is a
parameter of the call, and the timestep rule is ``engines.base.require_steps``."""
import json
import math
from pathlib import Path

import pandas as pd
import pytest

from tests.helpers import require

require("mujoco")

import hertz_head_drop as hhd  # noqa: E402
from hertz_head_drop import io  # noqa: E402
from hertz_head_drop.compare import check_model as cm  # noqa: E402
from hertz_head_drop.compare import protocols as P  # noqa: E402
from hertz_head_drop.compare.check_result import CheckResult  # noqa: E402
from hertz_head_drop.engines.base import MIN_STEPS_PER_PULSE, TimestepTooCoarseError  # noqa: E402
from hertz_head_drop.engines.hertz import peaks_gravity  # noqa: E402
from hertz_head_drop.scenes import G_MPS2, registry  # noqa: E402

MASS_KG = 1.2


def sphere_head(path: Path, mass_kg: float = MASS_KG, radius_m: float = 0.06) -> Path:
    """A free sphere head with MuJoCo's default contact."""
    path.write_text(f'<mujoco><worldbody><geom name="floor" type="plane" size="5 5 .1"/><body name="head" '
                    f'pos="0 0 1"><freejoint/><geom name="head_g" type="sphere" size="{radius_m}" mass="{mass_kg}"/>'
                    '</body></worldbody></mujoco>')
    return path


@pytest.fixture
def writes(monkeypatch, tmp_path):
    """Every file the check writes (path -> times written); reading one of its own CSVs back (a
    CSV under tmp_path) fails the test (the data tables it looks up are read as usual)."""
    seen = {}
    real = io.write_text

    def count(path, text):
        seen[Path(path).name] = seen.get(Path(path).name, 0) + 1
        return real(path, text)
    monkeypatch.setattr(io, "write_text", count)
    monkeypatch.setattr(io, "save_figure", lambda path, fig: seen.__setitem__(Path(path).name,
                                                                             seen.get(Path(path).name, 0) + 1))

    real_read = pd.read_csv

    def no_read(path, *a, **k):
        assert not Path(path).resolve().is_relative_to(tmp_path.resolve()), f"the check read {path} back"
        return real_read(path, *a, **k)
    monkeypatch.setattr(pd, "read_csv", no_read)
    return seen


def test_check_model_returns_a_result_and_writes_each_file_once(tmp_path, writes):
    res = hhd.check_model(sphere_head(tmp_path / "s.xml"), "9mo", body="head", heights_m=[0.3], isolated_only=True,
                          out=tmp_path / "o")
    assert isinstance(res, CheckResult)
    assert writes == {"check.csv": 1, "check.json": 1, "report.md": 1, "check_accel.png": 1,
                      "check_force_compression.png": 1}
    text = (tmp_path / "o" / "check.json").read_text()
    assert text == json.dumps(res.to_dict(), indent=2, default=io._json_default) + "\n"   # written from the result
    # success is the graded metrics of the verdict stage, as check.csv says
    rows = res.rows[(res.rows.stage == "as_given") & res.rows.metric.isin(cm.GRADED)]
    assert len(rows) == 4 and res.success == bool(rows["pass"].astype(bool).all()) == res["passed"]
    assert res.status == ("PASS" if res.success else "FAIL") == res.message
    assert res.params["heights_m"] == [0.3] and res.params["subject"] == "P14M" and res.params["engine"] == "mujoco"
    got = {(a["stage"], a["metric"]): a for a in res.achieved}
    peak = rows[rows.metric == "peak_accel_g"].iloc[0]
    assert got[("as_given", "peak_accel_g")]["model"] == peak.model
    assert got[("as_given", "peak_accel_g")]["departure_pct"] == pytest.approx((peak.model / peak.hertz - 1) * 100,
                                                                              rel=1e-12)


def test_protocol_is_a_parameter_of_check_model(tmp_path, writes):
    """With a subject: the age-group check on the protocol's drop plus its grading, written once."""
    res = hhd.check_model(sphere_head(tmp_path / "s.xml", 4.54, 0.08), "aprica", body="head", protocol="hybrid3_50m",
                          isolated_only=True, out=tmp_path / "o")
    assert res.params["heights_m"] == [0.376] and res.params["surface"] == "steel" and res.params["protocol"]
    assert writes["check.json"] == 1 and writes["report.md"] == 1 and writes["protocol.csv"] == 1
    rec = json.loads((tmp_path / "o" / "check.json").read_text())
    assert rec["protocol"]["protocol"] == "hybrid3_50m" and "## Certification protocol" in (
        tmp_path / "o" / "report.md").read_text()
    assert res.success == (rec["passed"] and rec["protocol"]["passed"])
    assert res.message == P.verdict_word(res.protocol, res.success)
    assert any(a["stage"] == "protocol" and a["metric"] == "peak_resultant" for a in res.achieved)


def test_protocol_without_subject_grades_the_protocol_only(tmp_path, writes):
    res = hhd.check_model(sphere_head(tmp_path / "s.xml", 4.54, 0.08), body="head", protocol="hybrid3_50m",
                          out=tmp_path / "o")
    assert res.protocol_only and res.success == res.protocol["passed"]
    assert writes == {"protocol.csv": 1, "check.json": 1, "report.md": 1}
    assert json.loads((tmp_path / "o" / "check.json").read_text()) == {"passed": res.success,
                                                                       "protocol": json.loads(json.dumps(
                                                                           res.protocol, default=io._json_default))}


def _hertz_pulse_s(subject: str, height_m: float, mass_kg: float) -> float:
    """The exact Hertz pulse width (gravity during contact) of the age group's k with this mass."""
    sc = registry.drop(subject, "aluminium", height_m)
    return float(peaks_gravity(mass_kg, sc.stiffness_N_per_m1p5, math.sqrt(2 * G_MPS2 * height_m),
                               G_MPS2).pulse_width_s)


def test_timestep_rule_is_require_steps_at_its_boundary(tmp_path, capsys):
    """At least MIN_STEPS_PER_PULSE steps over the exact pulse: just coarser is refused (one line,
    the limit named, worded for --timestep on the command line), just finer runs."""
    model = sphere_head(tmp_path / "s.xml")
    limit = _hertz_pulse_s("9mo", 0.3, MASS_KG) / MIN_STEPS_PER_PULSE
    with pytest.raises(TimestepTooCoarseError, match=r"check_model: timestep .* at 0\.3 m; at least 20") as e:
        hhd.check_model(model, "9mo", body="head", heights_m=[0.3], timestep_s=limit * 1.001, isolated_only=True,
                        out=tmp_path / "o", write=False)
    assert f"timestep_s <= {limit:.3g} s" in str(e.value)
    hhd.check_model(model, "9mo", body="head", heights_m=[0.3], timestep_s=limit * 0.999, isolated_only=True,
                    duration_s=0.05, out=tmp_path / "o", write=False)
    rc = cm.main([str(model), "--body", "head", "--subject", "9mo", "--heights", "0.3", "--timestep",
                  repr(limit * 1.001), "--isolated-only", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and err[0].endswith(f"Fix: use --timestep {limit:.3g} or less (e.g. --timestep 1e-4).")


def test_protocol_timestep_rule_is_require_steps(tmp_path):
    p = P.get("hybrid3_50m")
    model = sphere_head(tmp_path / "s.xml", 4.54, 0.08)
    ref = P.hertz_reference(p, 4.54)
    limit = ref["per_height"][0]["pulse_width_mid_ms"] * 1e-3 / MIN_STEPS_PER_PULSE
    with pytest.raises(TimestepTooCoarseError, match="of the corridor's middle at 0.376 m"):
        P.check_protocol(p, model, "head", None, "mujoco", limit * 1.001)
