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


# 2. an XML comment states the command by its options, and they rebuild the command line
def _xml_comments(path):
    """Every comment of an XML file, read by a real XML parser (expat without namespace
    processing: OpenSim's element names contain '::'); a '--' inside a comment fails here."""
    import xml.parsers.expat
    found = []
    parser = xml.parsers.expat.ParserCreate()
    parser.CommentHandler = found.append
    parser.Parse(path.read_bytes(), True)
    return found


def _argv_from_comment(comment):
    import re
    m = re.search(r" by (\S+) with options (.*?) \(name=value is", comment)
    assert m, comment
    argv = []
    for opt in m.group(2).split():
        name, _, value = opt.partition("=")
        argv += [f"--{name}"] + ([value] if value else [])
    return m.group(1), argv


@pytest.mark.parametrize("engine", ["mujoco", "pybullet"])
def test_xml_comments_state_the_command_that_was_run(tmp_path, engine, capsys):
    pytest.importorskip(engine)
    argv = ["--engine", engine, "--subject", "neonate", "--heights", "0.3", "--max-evaluations", "5",
            "--out", str(tmp_path), "--force"]
    export_cli.main(argv)
    capsys.readouterr()
    xml_files = sorted(p for p in tmp_path.iterdir() if p.suffix in (".xml", ".urdf"))
    assert xml_files
    for path in xml_files:
        found = [c for c in _xml_comments(path) if " with options " in c]
        assert found, path.name
        for c in found:
            assert "- -" not in c
            prog, rebuilt = _argv_from_comment(c)
            assert prog == "calibration/export.py" and rebuilt == argv, path.name


# 3. a head mass in grams is refused (the bound is the registry's constant)
def test_protocol_export_refuses_a_mass_in_grams(tmp_path, capsys):
    from hertz_head_drop.scenes import registry
    m = registry.MAX_PLAUSIBLE_HEAD_MASS_KG * 1.01
    rc = export_cli.main(["--engine", "mujoco", "--protocol", "hybrid3_50m", "--mass", f"{m:g}", "--out", str(tmp_path)])
    err = capsys.readouterr().err.strip().splitlines()
    assert rc == 2 and len(err) == 1 and f"--mass {m:g} kg" in err[0] and f"--mass {m / 1000:g}" in err[0]
    assert not any(tmp_path.iterdir())


# 4. a closed stdout (``--json | head``) ends a command quietly
@pytest.mark.parametrize("cmd", [
    ["{bin}", "drop", "--subject", "neonate", "--height", "0.3", "--json"],
    ["{python}", "{root}/compare/drop.py", "--subject", "neonate", "--height", "0.3", "--json"],
    ["{bin}", "drop", "--help"],
    ["{bin}", "--help"],
])
def test_closed_stdout_ends_the_command_quietly(cmd, tmp_path):
    import os
    import shutil
    import subprocess
    import sys
    from pathlib import Path
    from hertz_head_drop import io
    exe = shutil.which("hertz-head-drop", path=str(Path(sys.executable).parent))
    if exe is None and cmd[0] == "{bin}":
        pytest.skip("hertz-head-drop is not installed next to this interpreter")
    root = Path(__file__).resolve().parents[1]
    args = [a.format(bin=exe, python=sys.executable, root=root) for a in cmd]
    r, w = os.pipe()
    os.close(r)                                   # the reader has gone before the first byte is written
    try:
        p = subprocess.run(args, stdout=w, stderr=subprocess.PIPE, text=True, cwd=tmp_path, timeout=120,
                           env={**os.environ, "MPLBACKEND": "Agg"})
    finally:
        os.close(w)
    assert "Traceback" not in p.stderr and "BrokenPipe" not in p.stderr and "Exception ignored" not in p.stderr, p.stderr
    # our own output: EXIT_BROKEN_PIPE; argparse's own --help swallows the write error and exits 0
    argparse_help = cmd[1:] == ["drop", "--help"]
    assert p.returncode in ((0, io.EXIT_BROKEN_PIPE) if argparse_help else (io.EXIT_BROKEN_PIPE,)), p.returncode


# 5. the OpenSim export: the console's worst is the worst of the values it lists; the .osim says
#    what it is tuned for
def _listed_errors(console: str) -> list[float]:
    import re
    vals = []
    for line in console.splitlines():
        if line.startswith("  ") and " m: worst " in line:
            inner = line.split("(", 1)[1].rsplit(")", 1)[0]
            vals += [abs(float(v)) for v in re.findall(r"([+-]\d+\.\d+) %", inner)]
    return vals


def test_opensim_export_worst_is_the_worst_listed_and_osim_says_what_it_is_tuned_for(tmp_path, capsys):
    import math
    import re
    pytest.importorskip("opensim")
    from hertz_head_drop.scenes import registry
    assert export_cli.main(["--engine", "opensim", "--subject", "9mo", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    rec = json.loads((tmp_path / "opensim_P14M.json").read_text())
    stated = float(re.search(r"worst \|error\| vs Hertz (\d+\.\d+) %", out).group(1))
    listed = _listed_errors(out)
    assert len(listed) == 4 * len(rec["heights_m"])                   # peak, pulse, compression, time to peak
    assert stated == pytest.approx(max(listed), abs=0.006)             # both printed to 2 decimals
    assert rec["meets_target"]["worst_err_pct"] == pytest.approx(
        max(abs(v) for a in rec["achieved"] for k, v in a.items() if k.endswith("_err_pct")))
    osim = (tmp_path / "opensim_P14M_drop.osim").read_text()
    comments = _xml_comments(tmp_path / "opensim_P14M_drop.osim")
    tuned = next(c for c in comments if "hertz-head-drop" in c)
    v0 = registry.drop("9mo", "aluminium", rec["heights_m"][0]).v0_mps
    assert f"v0 = {v0:.4g} m/s" in tuned and f"from {rec['heights_m'][0]:g} m" in tuned
    assert "elastic, restitution 1" in tuned and osim.startswith("<?xml")
    assert math.isclose(float(re.search(r"reference (\S+) %", tuned).group(1)), rec["meets_target"]["worst_err_pct"],
                        rel_tol=1e-2)


def test_opensim_dissipative_osim_states_the_speed_dependent_restitution(tmp_path, capsys):
    import re
    pytest.importorskip("opensim")
    assert export_cli.main(["--engine", "opensim", "--subject", "9mo", "--restitution", "0.75",
                            "--out", str(tmp_path)]) in (0, 1)
    capsys.readouterr()
    rec = json.loads((tmp_path / "opensim_P14M.json").read_text())
    for name in ("opensim_P14M_drop.osim", "opensim_P14M_force.xml"):
        text = next(c for c in _xml_comments(tmp_path / name) if "hertz-head-drop" in c)
        assert "constant c gives a restitution that depends on the impact speed" in text
        es = [float(v) for v in re.findall(r"(\d\.\d{3}) at \d", text)]
        assert es == [round(a["rebound_velocity_ratio"], 3) for a in rec["achieved"]]
        assert max(es) - min(es) > 0.1                                   # 0.806 at 0.15 m to 0.539 at 2 m
    # the written model still loads and re-simulates (the comment does not break OpenSim's reader)
    from hertz_head_drop.engines.opensim.export import load_model
    assert load_model(tmp_path / "opensim_P14M_drop.osim")[1]["dissipation"] == pytest.approx(
        rec["engine_parameters"]["dissipation"])


# 6. help texts say what the code does
def _help(argv, capsys) -> str:
    from hertz_head_drop import cli
    with pytest.raises(SystemExit) as e:
        cli.main(argv)
    assert e.value.code == 0
    return capsys.readouterr().out


def test_drop_help_states_the_limits_the_code_uses(capsys):
    from hertz_head_drop.scenes import registry
    text = " ".join(_help(["drop", "--help"], capsys).split())
    assert f"small-strain range ({registry.SMALL_STRAIN_LIMIT * 100:g} % of the radius)" in text
    assert f"plausible limit ({registry.MAX_PLAUSIBLE_HEIGHT_M:g} m)" in text
    # the strain warning really fires past that fraction (and the help's number is that one)
    m = registry.SMALL_STRAIN_LIMIT
    assert registry.strain_note(m * 1.01 * 0.05, 0.05) and not registry.strain_note(m * 0.99 * 0.05, 0.05)
    assert not any(ln.strip() == "given timestep." for ln in _help(["drop", "--help"], capsys).splitlines())


def test_run_all_help_lists_the_default_engines_the_run_uses(capsys):
    from hertz_head_drop.compare import engine_runs
    text = " ".join(_help(["run-all", "--help"], capsys).split())
    assert f"here {','.join(engine_runs.available())};" in text
    assert "all available: hertz,mujoco,pybullet)" not in text


@pytest.mark.parametrize("cmd", ["drop", "run-all", "export", "check-model", "sweep", "bench", "bad-inputs"])
def test_usage_names_the_subcommand(cmd, capsys):
    from hertz_head_drop import cli
    assert cmd in cli.COMMANDS
    assert _help([cmd, "--help"], capsys).startswith(f"usage: hertz-head-drop {cmd} ")


# 7. a protocol's source is a document a reader can find
def test_protocol_sources_cite_documents_not_the_tracker_or_a_machine_path():
    import csv
    import re
    from hertz_head_drop.scenes.registry import data_file
    with open(data_file("protocols.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    assert rows
    for r in rows:
        for col, v in r.items():
            if not (col.endswith("_source") or col == "note"):
                continue
            assert not re.search(r"\bissue\b", v, re.I), (r["name"], col, v)
            assert not v.strip().startswith("/"), (r["name"], col, v)
            assert not re.search(r"(^|[\s,(])/(work|home|tmp|Users)/", v), (r["name"], col, v)
    cfr = [r for r in rows if r["regulation"].startswith("49 CFR")]
    assert cfr and all("not verified against the CFR text" in r["cfc_source"] for r in cfr)


# 8. a published damping formula that misses the asked e is warned about (and exact is not)
def _achieved_e(subject, surface, h, e, formula):
    from hertz_head_drop.engines.hertz.dissipative import DissipativeHertzEngine
    from hertz_head_drop.scenes import registry
    return DissipativeHertzEngine(restitution=e, damping_formula=formula).impact(
        registry.drop(subject, surface, h)).restitution


@pytest.mark.parametrize("formula", ["hunt_crossley", "lankarani_nikravesh", "exact"])
def test_drop_warns_when_the_damping_formula_misses_the_asked_restitution(formula, capsys):
    from hertz_head_drop.compare import drop
    assert drop.main(["--subject", "aprica", "--surface", "steel", "--height", "0.376", "--restitution", "0.5",
                      "--damping-formula", formula, "--json"]) == 0
    cap = capsys.readouterr()
    got = json.loads(cap.out)["coefficient_of_restitution"]
    lines = [ln for ln in cap.err.splitlines() if "damping formula" in ln]
    if formula == "exact":
        assert got == pytest.approx(0.5, abs=1e-9) and not lines
        return
    want = _achieved_e("aprica", "steel", 0.376, 0.5, formula)        # 0.655 (HC), 0.719 (LN)
    assert abs(want - 0.5) > 0.1 and got == pytest.approx(want)
    assert len(lines) == 1 and f"e = {want:.3f} at 0.376 m" in lines[0]
    assert "--damping-formula exact gives e = 0.5" in lines[0] and lines[0].startswith("warning: ")


@pytest.mark.parametrize("formula", ["hunt_crossley", "exact"])
def test_api_export_warns_for_a_closed_form_damping_formula(formula, tmp_path):
    import warnings
    pytest.importorskip("opensim")
    from hertz_head_drop.engines.hertz.dissipative import DampingFormulaWarning
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        hhd.export("opensim", "aprica", tmp_path, heights_m=(0.3,), restitution=0.5, damping_formula=formula)
    ours = [w for w in caught if issubclass(w.category, DampingFormulaWarning)]
    if formula == "exact":
        assert not ours
        return
    want = _achieved_e("aprica", "aluminium", 0.3, 0.5, formula)
    assert len(ours) == 1
    msg = str(ours[0].message)
    assert f"e = {want:.3f} at 0.3 m" in msg and "damping_formula='exact' gives e = 0.5" in msg and "--" not in msg


@pytest.mark.parametrize("formula", ["hunt_crossley", "exact"])
def test_export_and_run_all_commands_warn_for_a_closed_form(formula, tmp_path, capsys, monkeypatch):
    pytest.importorskip("opensim")
    from hertz_head_drop.compare import run_all
    rc = export_cli.main(["--engine", "opensim", "--subject", "aprica", "--heights", "0.3", "--restitution", "0.5",
                          "--damping-formula", formula, "--out", str(tmp_path / "e")])
    err = capsys.readouterr().err
    assert rc in (0, 1)
    assert ("warning: damping formula hunt_crossley gives restitution e = " in err) == (formula != "exact")
    assert "damping_formula='exact'" not in err and "DampingFormulaWarning" not in err
    monkeypatch.setattr(run_all, "run", lambda *a, **k: {"steps": []})   # the warning comes before any work
    assert run_all.main(["--quick", "--restitution", "0.5", "--damping-formula", formula,
                         "--out", str(tmp_path / "r")]) == 0
    err = capsys.readouterr().err
    assert ("run_all: warning: damping formula hunt_crossley gives restitution e = " in err) == (formula != "exact")


# 9. a calibration used outside its heights warns, and carries the heights it was tuned over
def test_api_calibration_carries_its_heights_and_warns_outside_them():
    import warnings
    pytest.importorskip("mujoco")
    at = {h: hhd.drop_scene("9mo", "aluminium", height_m=h) for h in (0.15, 0.3, 2.0)}
    cal = hhd.calibrate(at[0.3], engine="mujoco")
    assert cal.heights_m == (0.3,)
    with warnings.catch_warnings():
        warnings.simplefilter("error", hhd.CalibrationRangeWarning)
        inside = cal.simulate(at[0.3])                              # its own height: no warning
    with pytest.warns(hhd.CalibrationRangeWarning, match=r"2 m lies outside the calibrated heights \(0.3 m only\)"):
        far = cal.simulate(at[2.0])
    err = {h: (r.metrics["peak_accel_g"] / hhd.hertz(at[h]).metrics["peak_accel_g"] - 1) * 100
           for h, r in ((0.3, inside), (2.0, far))}
    assert abs(err[0.3]) < 1.0 and abs(err[2.0]) > 5.0               # why it warns: about -11 % at 2 m
    wide = hhd.calibrate([at[0.15], at[2.0]], engine="mujoco")
    assert wide.heights_m == (0.15, 2.0)
    with warnings.catch_warnings():
        warnings.simplefilter("error", hhd.CalibrationRangeWarning)
        wide.simulate(at[0.3])                                      # inside the tuned range: no warning


# 10. sweep populations are prefix-stable in n
@pytest.mark.parametrize("seed", [0, 3])
def test_sweep_case_k_is_the_same_head_for_every_n(seed):
    from hertz_head_drop.compare import sweep
    small, big = sweep.population(5, seed=seed), sweep.population(8, seed=seed)
    assert [s.name for s in small] == [s.name for s in big[:5]]
    assert small == big[:5]                                     # same head (mass, radius, E, nu), height, surface
    a5, a8 = sweep.population_arrays(5, seed), sweep.population_arrays(8, seed)
    for key in a5:
        assert (a5[key] == a8[key][:5]).all(), key
    assert len({s.head.name for s in sweep.population(400, seed=seed)}) == len(sweep.GROUPS)   # every group drawn


# 11. drop's Hertz values are the exact closed forms run_all and sweep use
@pytest.mark.parametrize("engine,extra", [("hertz", []), ("hertz", ["--no-contact-gravity"]), ("mujoco", [])])
def test_drop_hertz_hic15_is_the_exact_value(engine, extra, capsys):
    from hertz_head_drop.compare import drop, engine_runs
    from hertz_head_drop.engines.hertz.fast import scene_metrics
    from hertz_head_drop.scenes import registry
    if engine != "hertz":
        pytest.importorskip(engine)
    # neonate at 0.3 m: the 16.8 ms pulse is longer than the 15 ms window, which binds
    assert drop.main(["--engine", engine, "--subject", "neonate", "--height", "0.3", "--json", *extra]) == 0
    out = json.loads(capsys.readouterr().out)
    scene = registry.drop("neonate", "aluminium", 0.3)
    exact = scene_metrics(scene, contact_gravity=not extra)
    assert exact["pulse_width_ms"] > 15.0
    got = out["hic15"] if engine == "hertz" else out["hertz"]["hic15"]
    assert got == pytest.approx(exact["hic15"], rel=1e-12)
    if not extra:
        assert got == pytest.approx(engine_runs.reference_metrics(scene)["hic15"], rel=1e-12)   # run_all's value
