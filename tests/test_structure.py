"""The package's structure: one namespace, one folder per engine, imports that run one way,
an installable wheel, the console command and the README's API example."""
from __future__ import annotations

import ast
import json
import re
import subprocess
import sys
import zipfile
from pathlib import Path

import numpy as np
import pytest

from tests.helpers import require

from hertz_head_drop import engines
from hertz_head_drop.engines.head_geometry import mat_to_quat

ROOT = Path(__file__).resolve().parents[1]
LAYERS = ("scenes", "engines", "calibration", "compare")     # lowest first
SIMULATORS = ("mujoco", "pybullet", "pybullet_data", "opensim")
ENGINE_DIRS = {Path("engines") / n for n in engines.REGISTRY}


def _modules():
    for layer in LAYERS + ("hertz_head_drop", "data"):
        for f in sorted((ROOT / layer).rglob("*.py")):
            yield f.relative_to(ROOT), ast.parse(f.read_text(), str(f))


def _imports(tree):
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            yield from (a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            yield node.module
            yield from (f"{node.module}.{a.name}" for a in node.names)


def test_scan_sees_the_engine_folders():  # the checks below would pass vacuously on an empty scan
    files = {str(f) for f, _ in _modules()}
    assert "engines/mujoco/drop.py" in files and "engines/pybullet/drop.py" in files and len(files) > 40


def test_no_simulator_import_outside_its_engine_folder():
    bad = []
    for f, tree in _modules():
        if any(f.is_relative_to(d) for d in ENGINE_DIRS):
            continue
        bad += [f"{f}: import {m}" for m in _imports(tree) if m.split(".")[0] in SIMULATORS]
    assert not bad, bad


def test_no_module_branches_on_an_engine_name_outside_its_folder():
    names = set(engines.run_names()) - {"hertz"}
    bad = []
    for f, tree in _modules():
        if any(f.is_relative_to(d) for d in ENGINE_DIRS):
            continue
        for node in ast.walk(tree):
            if isinstance(node, ast.Compare):
                consts = [n for n in [node.left, *node.comparators] for n in ast.walk(n)
                          if isinstance(n, ast.Constant) and n.value in names]
                bad += [f"{f}:{node.lineno} compares with {c.value!r}" for c in consts]
    assert not bad, bad


def test_imports_run_one_way():
    """scenes <- engines <- calibration <- compare: no layer imports one above it."""
    bad = []
    for f, tree in _modules():
        top = f.parts[0]
        if top not in LAYERS:
            continue
        above = LAYERS[LAYERS.index(top) + 1:]
        for m in _imports(tree):
            parts = m.split(".")
            if parts[0] == "hertz_head_drop" and len(parts) > 1 and parts[1] in above + ("api", "cli"):
                bad.append(f"{f}: {m}")
    assert not bad, bad


def test_one_way_to_find_code():
    """Rule 9 (docs/architecture.md): code is found as the installed package only. No sys.path or
    __path__ edits and no __import__ anywhere in the tree (shipped code, tests, tools)."""
    bad = []
    for f in sorted(p for d in LAYERS + ("hertz_head_drop", "data", "tests", "tools") for p in (ROOT / d).rglob("*.py")):
        for node in ast.walk(ast.parse(f.read_text(), str(f))):
            if not isinstance(node, ast.Call):
                continue
            fn = ast.unparse(node.func)
            if fn in ("sys.path.insert", "sys.path.append", "__path__.append", "__path__.insert", "__import__") \
                    or fn.startswith("sys.path.") or fn.startswith("__path__."):
                bad.append(f"{f.relative_to(ROOT)}:{node.lineno}: {fn}")
    assert not bad, bad


def test_every_registry_entry_is_a_backend_with_its_own_name():
    for name in engines.REGISTRY:
        b = engines.backend(name)
        assert isinstance(b, engines.EngineBackend) and b.name == name and b.label
    assert engines.run_names()[:3] == ["hertz", "mujoco", "pybullet"]
    with pytest.raises(ValueError, match="unknown engine 'bullet'"):
        engines.backend("bullet")


def test_a_call_an_engine_does_not_offer_names_the_engine():
    hz = engines.backend("hertz")
    assert not hz.offers("export") and engines.backend("mujoco").offers("export")
    with pytest.raises(engines.NotSupported, match="'hertz' has no export"):
        hz.export("neonate", 1e-4, [0.3], "unused")


def test_mat_to_quat_matches_mujoco():
    mujoco = require("mujoco")
    from scipy.spatial.transform import Rotation
    mats = list(Rotation.random(500, random_state=3).as_matrix()) + [np.eye(3), np.diag([1.0, -1, -1]),
                                                                      np.diag([-1.0, 1, -1]), np.diag([-1.0, -1, 1])]
    for R in mats:
        q = np.zeros(4)
        mujoco.mju_mat2Quat(q, R.ravel())
        np.testing.assert_allclose(mat_to_quat(R), q, atol=1e-15)


def test_wheel_holds_one_package_with_its_data(tmp_path):
    # build from a copy of the tracked files: an in-tree build/ left by an earlier build would
    # otherwise lend the wheel files the package list does not name
    import shutil
    src = tmp_path / "src"
    tracked = subprocess.run(["git", "-C", str(ROOT), "ls-files"], capture_output=True, text=True).stdout.split()
    if not tracked:   # not a git checkout: copy the tree without build outputs
        shutil.copytree(ROOT, src, ignore=shutil.ignore_patterns("build", ".git", "*.egg-info", "results", ".ci-venv"))
    for f in tracked:
        if (ROOT / f).is_file():
            (src / f).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(ROOT / f, src / f)
    r = subprocess.run([sys.executable, "-m", "pip", "wheel", str(src), "--no-deps",
                        "-q", "-w", str(tmp_path)], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    whl = next(tmp_path.glob("hertz_head_drop-*.whl"))
    names = zipfile.ZipFile(whl).namelist()
    tops = {n.split("/")[0] for n in names}
    assert {t for t in tops if not t.endswith(".dist-info")} == {"hertz_head_drop"}, tops
    for need in ("hertz_head_drop/data/subjects.csv", "hertz_head_drop/data/infant_drop_tests.csv",
                 "hertz_head_drop/engines/mujoco/drop.py", "hertz_head_drop/scenes/registry.py",
                 "hertz_head_drop/compare/run_all.py", "hertz_head_drop/calibration/export.py"):
        assert need in names
    assert not any(n.startswith("hertz_head_drop/tests/") for n in names)
    for module in engines.REGISTRY.values():   # every registered engine folder ships
        assert module.replace(".", "/") + "/__init__.py" in names, module


def _json_out(cmd):
    r = subprocess.run(cmd, capture_output=True, text=True, cwd="/")
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout)


def test_console_command_is_the_script():
    args = ["drop", "--subject", "aprica", "--surface", "steel", "--height", "0.376", "--json"]
    via_script = _json_out([sys.executable, str(ROOT / "compare/drop.py"), *args[1:]])
    via_module = _json_out([sys.executable, "-m", "hertz_head_drop", *args])
    assert via_script == via_module
    assert via_module["peak_accel_g"] == pytest.approx(119.3, abs=0.05)   # Aprica, gravity on (contact facts)
    r = subprocess.run([sys.executable, "-m", "hertz_head_drop", "nope"], capture_output=True, text=True)
    assert r.returncode == 2 and "unknown command 'nope'" in r.stderr and len(r.stderr.strip().splitlines()) == 1


def test_readme_api_example_runs(tmp_path, monkeypatch):
    text = (ROOT / "README.md").read_text()
    block = re.search(r"## Python API.*?```python\n(.*?)```", text, re.S).group(1)
    monkeypatch.chdir(tmp_path)
    ns: dict = {}
    exec(compile(block, "README.md", "exec"), ns)
    ref, cal, rec = ns["ref"], ns["cal"], ns["rec"]
    assert ref.metrics["peak_accel_g"] > 0 and cal.params["engine"] == "mujoco"
    assert abs(cal.simulate(ns["scene"]).metrics["peak_accel_g"] / ref.metrics["peak_accel_g"] - 1) < 0.01
    assert Path(rec.files["json"]).is_file() and (tmp_path / "results/check/report.md").is_file()


def test_package_docstring_example():
    import doctest
    import hertz_head_drop
    assert doctest.testmod(hertz_head_drop).failed == 0


# Rule 7 (docs/architecture.md): the default timestep has one home, scenes/defaults.py. These
# files still write the number out (they are being edited by issues 23 and 25); the list may
# only shrink: a new 1e-4 timestep literal anywhere else fails here.
TIMESTEP_LITERALS_LEFT = {"compare/check_model.py": 1}


def test_the_default_timestep_has_one_home():
    from hertz_head_drop.scenes import EngineSettings
    from hertz_head_drop.scenes.defaults import DEFAULT_TIMESTEP_S
    assert EngineSettings().timestep_s is DEFAULT_TIMESTEP_S
    found = {}
    for f, tree in _modules():
        lines = (ROOT / f).read_text().splitlines()
        for node in ast.walk(tree):
            if isinstance(node, ast.Constant) and node.value == 1e-4 and not isinstance(node.value, bool):
                line = lines[node.lineno - 1].lower()
                if "timestep" in line or "dt" in line:
                    found[str(f)] = found.get(str(f), 0) + 1
    assert found.pop("scenes/defaults.py") == 1
    assert all(found.get(f, 0) <= n for f, n in TIMESTEP_LITERALS_LEFT.items()), found
    assert set(found) <= set(TIMESTEP_LITERALS_LEFT), {f: n for f, n in found.items() if f not in TIMESTEP_LITERALS_LEFT}
