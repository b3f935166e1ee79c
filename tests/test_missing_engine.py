"""A missing optional engine (issue 24): OpenSim has no wheel on macOS/ARM or Python 3.14.

Simulated here by blocking the module in a fresh process (``sys.modules['opensim'] = None``,
which makes ``import opensim`` fail as on such a platform): every command that names the
engine gives one stderr line naming it and the fix, exit 2, no traceback; the API raises
:class:`EngineUnavailable`, an ``HHDError``; and the OpenSim tests skip with the reason unless
``HHD_REQUIRE_ENGINES`` lists opensim."""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
BLOCK = "import sys; sys.modules['opensim'] = None\n"


def _without_opensim(code: str, cwd: Path, **env) -> subprocess.CompletedProcess:
    base = {k: v for k, v in os.environ.items() if k not in ("HHD_REQUIRE_ENGINES", "PYTHONPATH")}
    return subprocess.run([sys.executable, "-c", BLOCK + code], capture_output=True, text=True, cwd=cwd,
                          env={**base, "MPLBACKEND": "Agg", **env}, timeout=600)


def _command(args: list[str], cwd: Path) -> subprocess.CompletedProcess:
    return _without_opensim(f"from hertz_head_drop import cli, io\nsys.exit(io.run_command(cli.main, {args!r}))", cwd)


@pytest.mark.parametrize("args", [
    ["drop", "--engine", "opensim", "--subject", "9mo", "--height", "0.3"],
    ["check-model", "model.osim", "--engine", "opensim", "--body", "head", "--subject", "9mo", "--out", "c"],
    ["export", "--engine", "opensim", "--subject", "9mo", "--out", "e"],
    ["run-all", "--quick", "--engines", "hertz,opensim", "--out", "r", "--no-progress"],
], ids=["drop", "check-model", "export", "run-all"])
def test_command_names_the_missing_engine_in_one_line(args, tmp_path):
    (tmp_path / "model.osim").write_text("<OpenSimDocument/>")
    r = _command(args, tmp_path)
    assert r.returncode == 2, (r.returncode, r.stderr[-2000:])
    assert r.stderr.count("\n") == 1 and "Traceback" not in r.stderr, r.stderr
    line = r.stderr.strip()
    assert "'opensim'" in line and "not available" in line and "pip install opensim" in line, line
    assert "another engine: hertz, mujoco, pybullet" in line, line


def test_api_raises_engine_unavailable(tmp_path):
    r = _without_opensim(
        "import hertz_head_drop as hhd\n"
        "from hertz_head_drop.errors import HHDError\n"
        "from hertz_head_drop.engines import EngineUnavailable, backend\n"
        "assert not backend('opensim').available()\n"
        "try:\n"
        "    hhd.simulate(hhd.drop_scene('9mo', 'aluminium', height_m=0.3), 'opensim')\n"
        "except EngineUnavailable as e:\n"
        "    assert isinstance(e, HHDError), type(e).__mro__\n"
        "    print('raised:', e)\n", tmp_path)
    assert r.returncode == 0 and "raised: engine 'opensim'" in r.stdout, r.stdout + r.stderr[-2000:]


def _pytest_without_opensim(tmp_path, **env):
    tests = ["tests/test_opensim.py", "tests/test_bad_inputs.py::test_bad_input_gives_the_expected_error"]
    code = ("import pytest\nsys.exit(pytest.main(['-q', '-p', 'no:cacheprovider', '-p', 'no:xdist', '-rs', "
            f"'-k', 'opensim or OpenSim', *{tests!r}]))")
    return _without_opensim(code, ROOT, **env)


def test_opensim_tests_skip_with_the_reason_unless_required(tmp_path):
    r = _pytest_without_opensim(tmp_path)
    assert r.returncode == 0, r.stdout[-3000:]
    assert " skipped" in r.stdout and "failed" not in r.stdout, r.stdout[-3000:]
    assert "opensim not installed (set HHD_REQUIRE_ENGINES to fail instead)" in r.stdout, r.stdout[-3000:]
    req = _pytest_without_opensim(tmp_path, HHD_REQUIRE_ENGINES="opensim")
    assert req.returncode != 0 and "opensim is required" in req.stdout, req.stdout[-3000:]   # a failure, not a skip
