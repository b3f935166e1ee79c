"""Command-line wording (issue 14): bad_inputs.py --help prints help instead of running the
table; a too-coarse timestep on the command line is named as --timestep."""
from __future__ import annotations

import pytest

from hertz_head_drop.compare import bad_inputs, drop
from hertz_head_drop.calibration import export
from hertz_head_drop.engines import TimestepTooCoarseError


def test_bad_inputs_help_prints_help_not_the_table(capsys, monkeypatch):
    ran = []
    monkeypatch.setattr(bad_inputs, "table", lambda: ran.append(1) or "| area |")
    with pytest.raises(SystemExit) as e:
        bad_inputs.main(["--help"])
    assert e.value.code == 0 and not ran
    out = capsys.readouterr().out
    assert "usage:" in out and "--write-readme" not in out and "| area |" not in out   # a developer tool now (tools/docs_tables.py)
    assert bad_inputs.main([]) == 0 and ran == [1]          # no argument: the table, as before
    assert "| area |" in capsys.readouterr().out
    with pytest.raises(SystemExit) as e:                     # a misspelt option is refused, not ignored
        bad_inputs.main(["--nope"])
    assert e.value.code == 2


@pytest.mark.parametrize("engine", ["mujoco", "pybullet"])
def test_coarse_timestep_on_the_command_line_names_the_option(engine, capsys):
    assert drop.main(["--engine", engine, "--subject", "neonate", "--height", "0.3", "--timestep", "2e-3"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.count("\n") == 0, err                         # one line
    assert "Fix: use --timestep 0.000" in err and "or less" in err and "EngineSettings" not in err


def test_coarse_timestep_in_export_names_the_option(tmp_path, capsys):
    rc = export.main(["--engine", "pybullet", "--subject", "neonate", "--timestep", "5e-3", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc == 2 and "Fix: use --timestep 0.000904 or less" in err and "EngineSettings" not in err


def test_api_error_keeps_naming_engine_settings():
    from hertz_head_drop.scenes import registry
    from hertz_head_drop.engines import get_engine
    scene = registry.scenario("neonate_aluminium_30cm").with_settings(timestep_s=2e-3)
    with pytest.raises(TimestepTooCoarseError, match=r"EngineSettings\(timestep_s <= 0.00084\)") as e:
        get_engine("mujoco", solref=(-1e4, 0)).simulate(scene)
    assert e.value.for_command_line().endswith("Fix: use --timestep 0.00084 or less (e.g. --timestep 1e-4).")
