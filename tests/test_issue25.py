"""Issue 25: every number (and every message) a user reads is right."""
from __future__ import annotations

import json

import pytest

import hertz_head_drop as hhd
from hertz_head_drop.calibration import export as export_cli


# 1. a library message names the API's argument, the command names its flag
@pytest.mark.parametrize("engine,existing", [("mujoco", "mujoco_neonate.json"), ("pybullet", "neonate_pybullet.json"),
                                             ("opensim", "opensim_neonate.json")])
def test_api_export_refusal_names_the_argument_not_a_flag(tmp_path, engine, existing, capsys):
    pytest.importorskip(engine)
    (tmp_path / existing).write_text("{}")          # an earlier export's file; refused before any calibration
    with pytest.raises(FileExistsError) as e:
        hhd.export(engine, "neonate", tmp_path, heights_m=(0.3,))
    msg = str(e.value)
    assert "force=True" in msg and "--force" not in msg and "--out" not in msg
    rc = export_cli.main(["--engine", engine, "--subject", "neonate", "--heights", "0.3", "--out", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc == 2 and "pass --force" in err and "force=True" not in err
