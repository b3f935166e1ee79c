"""Rule 5 end to end: the API raises a bad input in its own keywords (``body=NAME``,
``mass_kg=...``); the command prints the same line with its options (``--body NAME``,
``--mass``), byte for byte the documented command-line text."""
from __future__ import annotations

import pytest

import hertz_head_drop as hhd
from hertz_head_drop import cli
from hertz_head_drop.compare.check_api import CheckError
from hertz_head_drop.flags import for_command_line
from hertz_head_drop.scenes.registry import ImplausibleMassError


@pytest.fixture(scope="module")
def humanoid() -> str:
    pybullet_data = pytest.importorskip("pybullet_data")
    from pathlib import Path
    return str(Path(pybullet_data.getDataPath()) / "mjcf" / "humanoid.xml")


def _cli_error(capsys, argv) -> str:
    assert cli.main(argv) == 2
    return capsys.readouterr().err.strip()


def test_heights_not_a_list(humanoid, tmp_path, capsys):
    with pytest.raises(CheckError) as e:
        hhd.check_model(humanoid, "9mo", geom="head", heights_m="0.3;0.15", out=tmp_path / "a")
    assert str(e.value) == "check_model: heights_m='0.3;0.15' must be comma-separated heights in m, e.g. 0.15,0.30"
    line = _cli_error(capsys, ["check-model", humanoid, "--geom", "head", "--subject", "9mo", "--heights", "0.3;0.15",
                               "--out", str(tmp_path / "b")])
    assert line == "check_model: --heights '0.3;0.15' must be comma-separated heights in m, e.g. 0.15,0.30"
    assert line == for_command_line(str(e.value))


def test_a_mass_in_grams(humanoid, tmp_path, capsys):
    with pytest.raises(ImplausibleMassError) as e:
        hhd.check_model(humanoid, "9mo", geom="head", mass_kg=2159, out=tmp_path / "a")
    assert str(e.value).startswith("mass_kg=2159 kg is above the plausible limit")
    assert str(e.value).endswith("(masses are in kg: 2159 g is mass_kg=2.159)")
    line = _cli_error(capsys, ["check-model", humanoid, "--geom", "head", "--subject", "9mo", "--mass", "2159",
                               "--out", str(tmp_path / "b")])
    assert line.startswith("check_model: --mass 2159 kg is above the plausible limit")
    assert line.endswith("(masses are in kg: 2159 g is --mass 2.159)")


def test_pybullet_takes_a_body(humanoid, tmp_path, capsys):
    urdf = tmp_path / "h.urdf"
    urdf.write_text('<robot name="r"><link name="head"/></robot>')
    with pytest.raises(CheckError) as e:
        hhd.check_model(str(urdf), "9mo", geom="head", engine="pybullet", out=tmp_path / "a")
    assert str(e.value) == "check_model: engine=pybullet takes body=LINK (the head link); geom=... is MuJoCo only"
    line = _cli_error(capsys, ["check-model", str(urdf), "--geom", "head", "--engine", "pybullet", "--subject", "9mo",
                               "--out", str(tmp_path / "b")])
    assert line == "check_model: --engine pybullet takes --body LINK (the head link); --geom is MuJoCo only"


def test_a_height_in_centimetres(tmp_path, capsys):
    with pytest.raises(Exception) as e:
        hhd.check_model("m.xml", "9mo", geom="head", heights_m=[30], allow_high=False, out=tmp_path / "a")
    assert "heights_m=30 m is above" in str(e.value) and "pass allow_high=True to run it anyway" in str(e.value)
    line = _cli_error(capsys, ["check-model", "m.xml", "--geom", "head", "--subject", "9mo", "--heights", "30",
                               "--out", str(tmp_path / "b")])
    assert "--heights 30 m is above" in line and line.endswith("(heights are in metres: 30 cm is --heights 0.3); "
                                                               "pass --allow-high to run it anyway")


def test_a_protocol_sets_the_surface(tmp_path, capsys):
    with pytest.raises(CheckError) as e:
        hhd.check_model("m.xml", body="head", protocol="hybrid3_50m", surface="concrete", out=tmp_path / "a")
    assert str(e.value).endswith("sets the drop heights and surface; drop surface=concrete")
    line = _cli_error(capsys, ["check-model", "m.xml", "--body", "head", "--protocol", "hybrid3_50m", "--surface",
                               "concrete", "--out", str(tmp_path / "b")])
    assert line == "check_model: --protocol hybrid3_50m sets the drop heights and surface; drop --surface concrete"
