"""The golden outputs: a full run_all, a MuJoCo export and five check_model runs give the same
files, byte for byte (timings, provenance and the output path masked), as recorded in
``tests/golden/`` by ``python tools/golden.py write``.

Why: the code is being restructured (issue 24) and no number a user reads may move with it. A
deliberate change of output re-records the digests in the commit that makes it."""
from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from tests.helpers import require

ROOT = Path(__file__).resolve().parents[1]


def test_outputs_match_the_golden_digests():
    require("mujoco")
    require("pybullet")
    require("opensim")
    r = subprocess.run([sys.executable, str(ROOT / "tools" / "golden.py"), "check"], capture_output=True, text=True,
                       timeout=900)
    assert r.returncode == 0, r.stdout[-3000:] + r.stderr[-3000:]
    assert "files identical" in r.stdout
