"""Issue 25 leftovers and issue 24 rules 4-5 for the commands other than check_model: the export's
provenance records what was run, a damped export is graded against Hunt-Crossley and says so,
``export(protocol=...)`` is the API's and its JSON is written once from the result, the drop
record is the API's, and the documentation and data cite what a reader can find."""
from __future__ import annotations

import json
import re
import subprocess
import sys
from pathlib import Path

import pytest

import hertz_head_drop as hhd
from hertz_head_drop.calibration import export as export_cli

ROOT = Path(__file__).resolve().parents[1]
OPENSIM_9MO = ["--engine", "opensim", "--subject", "9mo", "--heights", "0.3"]


def _command(out: Path) -> str:
    return json.loads(next(out.glob("*.json")).read_text())["provenance"]["command"]


# --- the provenance command is what was run --------------------------------------------------------
def test_api_export_records_the_api_call(tmp_path):
    pytest.importorskip("opensim")
    res = hhd.export("opensim", "9mo", tmp_path, heights_m=(0.3,))
    cmd = _command(tmp_path)
    assert cmd == f"hertz_head_drop.export('opensim', '9mo', '{tmp_path}', heights_m=(0.3,)) (API)", cmd
    assert res.record["provenance"]["command"] == cmd


def test_console_export_records_the_console_command(tmp_path):
    pytest.importorskip("opensim")
    from hertz_head_drop import cli
    assert cli.main(["export", *OPENSIM_9MO, "--out", str(tmp_path)]) == 0
    assert _command(tmp_path) == f"hertz-head-drop export {' '.join(OPENSIM_9MO)} --out {tmp_path}"


def test_script_export_records_the_script(tmp_path):
    pytest.importorskip("opensim")
    r = subprocess.run([sys.executable, str(ROOT / "calibration/export.py"), *OPENSIM_9MO, "--out", str(tmp_path)],
                       capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    assert _command(tmp_path) == f"calibration/export.py {' '.join(OPENSIM_9MO)} --out {tmp_path}"


# --- a damped export is graded against Hunt-Crossley, and says so -----------------------------------
def test_damped_export_headline_names_hunt_crossley(tmp_path, capsys):
    pytest.importorskip("opensim")
    assert export_cli.main([*OPENSIM_9MO, "--restitution", "0.75", "--out", str(tmp_path / "d")]) == 0
    damped = capsys.readouterr().out.splitlines()[0]
    doc = json.loads(next((tmp_path / "d").glob("*.json")).read_text())
    assert doc["restitution"]["target"] == 0.75         # the record is a damped one
    assert "vs Hunt-Crossley" in damped and "vs Hertz" not in damped, damped
    assert export_cli.main([*OPENSIM_9MO, "--out", str(tmp_path / "e")]) == 0
    elastic = capsys.readouterr().out.splitlines()[0]
    assert "vs Hertz" in elastic and "Hunt" not in elastic, elastic


def test_headline_reference_follows_the_record():
    from hertz_head_drop.calibration.exporting import headline
    ach = [{"height_m": 0.3, "peak_accel_err_pct": 0.5, "pulse_width_err_pct": -0.2}]
    rec = {"engine": "e", "subject": "s", "timestep_s": 1e-4, "achieved": ach,
           "meets_target": {"met": True, "worst_err_pct": 0.5, "tol_pct": 2.0}}
    assert "vs Hertz 0.50 %" in headline({**rec, "restitution": None})[0]
    assert "vs Hunt-Crossley 0.50 %" in headline({**rec, "restitution": {"target": 0.75}})[0]


# --- export(protocol=...) is the API's; the JSON is written once, from the result ----------------------
def test_api_export_takes_the_protocol(tmp_path):
    pytest.importorskip("opensim")
    res = hhd.export("opensim", None, tmp_path, protocol="hybrid3_50m", mass_kg=4.54)
    assert res.success and res.status == "written" and res.record["protocol"]["name"] == "hybrid3_50m"
    assert res.record["heights_m"] == [0.376] and res.achieved and res.to_dict() == res.record
    on_disk = json.loads(Path(res.files["json"]).read_text())
    assert on_disk == json.loads(json.dumps(res.record, default=float))
    from hertz_head_drop.scenes import SceneError
    with pytest.raises(SceneError, match="mass_kg"):
        hhd.export("opensim", None, tmp_path / "x", protocol="hybrid3_50m")


def test_protocol_export_command_does_not_reread_its_json(tmp_path, monkeypatch, capsys):
    """On main the command re-read the export JSON it had written and rewrote it with the protocol."""
    pytest.importorskip("opensim")
    real = Path.read_text

    def guarded(self, *a, **kw):
        if self.suffix == ".json" and tmp_path in self.parents:
            raise AssertionError(f"the export re-read its own output {self}")
        return real(self, *a, **kw)
    monkeypatch.setattr(Path, "read_text", guarded)
    assert export_cli.main(["--engine", "opensim", "--protocol", "hybrid3_50m", "--mass", "4.54",
                            "--out", str(tmp_path)]) == 0
    assert "protocol hybrid3_50m: k" in capsys.readouterr().out
    monkeypatch.setattr(Path, "read_text", real)
    assert json.loads(next(tmp_path.glob("*.json")).read_text())["protocol"]["mass_kg"] == 4.54


# --- the drop record is the API's -------------------------------------------------------------------
def test_drop_json_is_the_api_record(tmp_path):
    for subject, surface, h, status in (("aprica", "steel", 0.376, "ok"), ("neonate", "aluminium", 0.3, "warned")):
        res = hhd.drop(hhd.drop_scene(subject, surface, height_m=h))
        assert res.success and res.status == status and res.params == {} and res.achieved == {}
        assert res.warnings == res.record.get("warnings", []) and (status == "ok") == (not res.warnings)
        r = subprocess.run([sys.executable, str(ROOT / "compare/drop.py"), "--subject", subject, "--surface", surface,
                            "--height", str(h), "--json"], capture_output=True, text=True, timeout=300)
        assert r.returncode == 0, r.stderr
        assert json.loads(r.stdout) == json.loads(json.dumps(res.to_dict(), default=str))


# --- documentation and data cite what a reader can find ---------------------------------------------
def _paragraphs(text: str) -> list[str]:
    return [" ".join(p.split()) for p in re.split(r"\n\s*\n", text)]


def test_quick_damped_mujoco_figure_says_its_heights():
    """The 1.7 % damped MuJoCo figure is from --quick's drop heights only (the full 0.15-2 m fit
    does not converge, 3.2 %): the paragraph quoting it names those heights, taken here from the
    --quick scenes, and says no 2 m drop is among them."""
    from hertz_head_drop.compare.engine_runs import QUICK_SCENARIOS
    from hertz_head_drop.scenes import registry
    heights = sorted({registry.scenario(n).drop_height_m for n in QUICK_SCENARIOS})
    for doc in (ROOT / "README.md", ROOT / "docs" / "commands.md"):
        for p in _paragraphs(doc.read_text()):
            if re.search(r"MuJoCo 1\.7 %", p):
                assert all(f"{h:g}" in p for h in heights) and "no 2 m drop" in p, (doc.name, p)
                assert "3.2 %" not in p or "--quick` heights only" in p, (doc.name, p)


ABSOLUTE_PATH = re.compile(r"(?:^|[\s`'\"(=])(/(?:work|home|Users|tmp|mnt|opt|root|var|srv)/\S*|[A-Za-z]:\\\S+)")


def test_no_shipped_data_file_cites_a_machine_path():
    """A source is a document a reader can find (issue 25): the data README cited
    /work/shared/paper/... on main."""
    files = sorted((ROOT / "data").glob("*.csv")) + [ROOT / "data" / "README.md"]
    assert len(files) > 5
    bad = {f.name: m for f in files for m in ABSOLUTE_PATH.findall(f.read_text())}
    assert not bad, bad
    assert ABSOLUTE_PATH.search("source text `/work/shared/paper/x.md`")   # the pattern finds main's citation


# --- rule 5 (issue 24): only the command layer imports argparse, and a command is thin ---------------
COMMANDS = ("compare/drop.py", "compare/run_all.py", "compare/check_model.py", "compare/sweep.py", "compare/bench.py",
            "compare/bad_inputs.py", "calibration/export.py", "hertz_head_drop/cli.py", "hertz_head_drop/options.py")


def test_only_the_command_layer_imports_argparse():
    """On main scenes/options.py (the lowest layer) imported argparse."""
    import ast
    found = []
    for folder in ("scenes", "engines", "calibration", "compare", "hertz_head_drop", "data"):
        for f in sorted((ROOT / folder).rglob("*.py")):
            for node in ast.walk(ast.parse(f.read_text())):
                names = ([a.name for a in node.names] if isinstance(node, ast.Import)
                         else [node.module] if isinstance(node, ast.ImportFrom) and node.module else [])
                if "argparse" in names:
                    found.append(str(f.relative_to(ROOT)))
    assert found and set(found) <= set(COMMANDS), sorted(set(found) - set(COMMANDS))


@pytest.mark.parametrize("command", [c for c in COMMANDS if c not in ("compare/check_model.py",)])
def test_a_command_module_is_under_100_lines(command):
    """Rule 5: parse, one API call, print (check_model is another helper's, and not there yet)."""
    assert len((ROOT / command).read_text().splitlines()) < 100, command
