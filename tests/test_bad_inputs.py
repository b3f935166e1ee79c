"""Every bad input in compare/bad_inputs.py gives the error written down here, and the table in
docs/commands.md shows exactly these expectations.

The expected messages are written in this file (reviewed by hand: each names the bad value and
the fix), not taken from the code: a wrong message fails here even after
``python tools/docs_tables.py bad-inputs`` copies it into docs/commands.md. Command-line cases
must write exactly one line to stderr (checked on the unfiltered stderr, and for a few
commands in a separate process, where C-level output would show too)."""
import subprocess
import sys
from pathlib import Path

import pytest

from hertz_head_drop.compare import bad_inputs
from tests.helpers import require

ROOT = Path(__file__).resolve().parents[1]
DOC = ROOT / "docs" / "commands.md"

EXPECTED = {  # what: (error, message as docs/commands.md shows it; <tmp> is the temporary directory)
    'negative head mass':
        ('SceneError', "Head('h').mass_kg = -0.5 is out of range; it must be finite and > 0"),
    'head mass not a number':
        ('SceneError', "Head('h').mass_kg = nan is out of range; it must be finite and > 0"),
    'zero head radius':
        ('SceneError', "Head('h').radius_m = 0.0 is out of range; it must be finite and > 0"),
    'negative head modulus':
        ('SceneError', "Head('h').modulus_Pa = -1000000.0 is out of range; it must be finite and > 0"),
    'Poisson ratio 0.5 (incompressible: E* undefined)':
        ('SceneError', "Head('h').poisson = 0.5 is out of range; valid range is [0, 0.5) (0.5 is incompressible and makes 1 - nu^2 degenerate for Hertz contact)"),
    'negative Poisson ratio':
        ('SceneError', "Head('h').poisson = -0.1 is out of range; valid range is [0, 0.5) (0.5 is incompressible and makes 1 - nu^2 degenerate for Hertz contact)"),
    'negative contact stiffness':
        ('SceneError', "Head('h').stiffness_N_per_m1p5 = -1.0 is out of range; it must be finite and > 0"),
    'zero surface modulus':
        ('SceneError', "Surface('s').modulus_Pa = 0.0 is out of range; it must be finite and > 0"),
    'surface Poisson ratio > 0.5':
        ('SceneError', "Surface('s').poisson = 0.7 is out of range; valid range is [0, 0.5) (0.5 is incompressible and makes 1 - nu^2 degenerate for Hertz contact)"),
    'negative surface radius':
        ('SceneError', "Surface('s').radius_m = -1.0 is out of range; it must be > 0 (inf allowed for a flat plate)"),
    'negative drop height':
        ('SceneError', "DropScene('neonate_aluminium_-30cm').height_m = -0.3 is out of range; it must be finite and > 0"),
    'height and contact velocity both given':
        ('SceneError', "DropScene('neonate_aluminium_30cm'): give exactly one of height_m or contact_velocity_mps (got height_m=0.3, contact_velocity_mps=2.0)"),
    'negative contact velocity':
        ('SceneError', "DropScene('neonate_aluminium_30cm').contact_velocity_mps = -2.0 is out of range; it must be finite and > 0"),
    'gravity not positive':
        ('SceneError', "DropScene('neonate_aluminium_30cm').gravity_mps2 = -9.81 is out of range; it must be finite and > 0"),
    'zero timestep':
        ('SceneError', 'EngineSettings.timestep_s = 0.0 is out of range; it must be finite and > 0; use e.g. 1e-4 s (these impacts last 5-20 ms)'),
    'negative duration':
        ('SceneError', 'EngineSettings.duration_s = -1.0 is out of range; it must be finite and > 0'),
    'invalid contact dimensionality':
        ('SceneError', 'EngineSettings.condim = 2; valid values are 1, 3, 4, 6'),
    'misspelt engine option':
        ('SceneError', "EngineSettings.options has unknown key(s) 'contactStifness'; valid: solref (mujoco), solimp (mujoco), contactStiffness (pybullet), contactDamping (pybullet)"),
    'integrator MuJoCo does not have':
        ('SceneError', "EngineSettings.integrator = 'verlet' is not a MuJoCo integrator; valid: euler, rk4, implicit, implicitfast, discrete"),
    'solver MuJoCo does not have':
        ('SceneError', "EngineSettings.solver = 'lbfgs' is not a MuJoCo solver; valid: newton, cg, pgs"),
    'friction cone MuJoCo does not have':
        ('SceneError', "EngineSettings.cone = 'round' is not a MuJoCo cone; valid: elliptic, pyramidal"),
    'fall scenario not understood':   # the message's "|" read as "/" (bad_inputs._clean, for the Markdown table)
        ('exit 2', "check_model: scenario 'topple:up': direction 'up' is not one of back, forward, left, right; give "
                   "drop:SITE:H (e.g. drop:lead:0.3), topple:DIR[:DEG] (DIR back, forward, left or right), "
                   "keyframe:NAME or state:FILE.json"),
    "keyframe not in the user's model":
        ('exit 2', "check_model: scenario 'keyframe:sit': keyframe 'sit' is not in the model; its keyframes: none "
                   "(add a <key> or use drop: or topple:)"),
    'head mass in grams on the command line':
        ('exit 2', 'error: --mass 2159 kg is above the plausible limit of 50 kg for a head (masses are in kg: 2159 g is --mass 2.159)'),
    'negative mass to the Hertz solution':
        ('SceneError', 'hertz: mass_kg must be finite and > 0, got [-1.0]'),
    'unknown subject':
        ('SceneError', "unknown subject '7mo'; valid subjects: aprica, neonate, P03M, P05F, P06M, P07M, P08M, P13F, P12M, P14M, P15F, 5mo, 6mo, 9mo, 11mo"),
    'unknown surface':
        ('SceneError', "unknown surface 'ice'; valid surfaces: steel, steel_2p1GPa, aluminium, concrete, hard_foam"),
    'unknown scenario':
        ('SceneError', "unknown scenario 'nope'; see scenes.registry.scenario_names()"),
    'unknown engine':
        ('UnknownEngineError', "unknown engine 'bullet'; available: hertz, mujoco, pybullet, pybullet_scheduled, opensim"),
    'unknown engine on the command line':
        ('exit 2', "run_all: error: unknown engine 'mujocco' in --engines; valid: hertz, mujoco, pybullet, pybullet_scheduled, opensim"),
    'unknown subject on the command line':
        ('exit 2', "error: unknown subject '7mo'; valid subjects: aprica, neonate, P03M, P05F, P06M, P07M, P08M, P13F, P12M, P14M, P15F, 5mo, 6mo, 9mo, 11mo"),
    "body not in the user's model":
        ('exit 2', "check_model: no body 'hed' in humanoid.xml; bodies: torso, lwaist, pelvis, right_thigh, right_shin, right_foot, left_thigh, left_shin, left_foot, right_upper_arm, right_lower_arm, left_upper_arm, left_lower_arm"),
    'timestep too coarse for the impact (MuJoCo)':
        ('TimestepTooCoarseError', "mujoco: timestep 0.002 s gives only 8.4 steps over the analytic Hertz pulse width 16.796 ms of scene 'neonate_aluminium_30cm'; at least 20 are needed. Fix: use EngineSettings(timestep_s <= 0.00084) (e.g. 1e-4 s)."),
    'timestep too coarse for the impact (PyBullet default 1/240 s)':
        ('TimestepTooCoarseError', "pybullet: timestep 0.00417 s gives only 4.0 steps over the analytic Hertz pulse width 16.796 ms of scene 'neonate_aluminium_30cm'; at least 20 are needed. Fix: use timestep_s <= 0.00084 s (e.g. 1e-4 s), i.e. EngineSettings(timestep_s=...) / p.setPhysicsEngineParameter(fixedTimeStep=...)"),
    'parameters not finite':
        ('EngineError', 'mujoco: solref must be 2 finite numbers and solimp 5, got (nan, 0.0), (0.226, 0.5, 0.062636020046828, 0.001, 6.17)'),
    'engine returns NaN (absurdly stiff contact)':
        ('EngineError', "mujoco: simulation of 'neonate_aluminium_30cm' went non-finite (or MuJoCo reset it after a bad acceleration); solref/solimp too stiff for dt=0.0001 s?"),
    'head tunnels through the plate (MuJoCo)':
        ('EngineError', "mujoco: the head tunnelled into the plane in 'neonate_aluminium_30cm': penetration 51.61 mm >= radius 51.4 mm at t=21.20 ms; the contact is far too soft (solref S or solimp) for this impact"),
    'head tunnels through the plate (PyBullet)':
        ('EngineError', "pybullet: the head tunnelled into the plane in scene 'neonate_aluminium_30cm' (penetration 51.54 mm > radius 51.4 mm at t = 20.40 ms); contactStiffness 1 N/m is far too small for this impact"),
    'PyBullet without a contact stiffness':
        ('EngineError', "pybullet: no contactStiffness; pass contact_stiffness=..., settings.options['contactStiffness'] or schedule='hertz'"),
    'trajectory with NaN handed to the metrics':
        ('EngineError', "engine 'hertz' returned non-finite x_m for scene 'neonate_aluminium_30cm'; reduce the timestep or check the contact parameters"),
    'calibration does not converge in its budget':
        ('exit 1', "export: calibration did NOT converge (least_squares status 0 (rollout budget 3 exhausted; best point so far returned); worst /err/ 0.649 % vs tolerance 1.0 %); the files record converged: false and the achieved errors. Fix: raise --max-evaluations, or check the timestep resolves the impact (see the report's timestep table)"),
    'calibration budget below 1':
        ('exit 2', "error: --max-evaluations 0: give a budget >= 1 (default: the engine's)"),
    'parameter file missing':
        ('ParamsFileError', "parameter file '<tmp>/missing.json' not found; re-export it with: python calibration/export.py --engine mujoco --subject GROUP --out DIR"),
    'parameter file truncated':
        ('ParamsFileError', "<tmp>/params.json: not valid JSON (line 1, column 35: Expecting ',' delimiter); re-export it with: python calibration/export.py --engine mujoco --subject GROUP --out DIR"),
    'parameter file is binary':
        ('ParamsFileError', '<tmp>/params.json: not a text (JSON) file; re-export it with: python calibration/export.py --engine mujoco --subject GROUP --out DIR'),
    'parameter file lacks a value':
        ('ParamsFileError', "<tmp>/params.json: missing 'solref' for a mujoco parameter file; re-export it with: python calibration/export.py --engine mujoco --subject GROUP --out DIR"),
    'parameter file for another engine':
        ('exit 2', 'error: <tmp>/mj.json: parameters are for mujoco, not pybullet; export pybullet parameters with: python calibration/export.py --engine pybullet ...'),
    'model file missing':
        ('exit 2', "check_model: no such model file '<tmp>/nothere.xml'; give the path to an MJCF (.xml) or URDF file"),
    'model fails to compile':
        ('exit 2', "check_model: broken.xml failed to compile in MuJoCo: Error: mesh 'missing' not found in geom 0 Element name '', id 0, line 1; this looks like PyBullet-dialect MJCF (PyBullet's loadMJCF ignores undefined references, MuJoCo does not): define the missing asset, or convert the model to URDF and use --engine pybullet"),
    'model file is not XML':
        ('exit 2', 'check_model: MuJoCo could not parse junk.xml: XML parse error 8: Error=XML_ERROR_PARSING_TEXT ErrorID=8 (0x8) Line number=1'),
    'OpenSim model file is not an OpenSim model':
        ('exit 2', "check_model: OpenSim could not load junk.osim: not a valid OpenSim (.osim) model (OpenSim: Xml::Element::getAs(): The given Node was not an Element; it is a NoNode); save the model from OpenSim or check the file"),
    'OpenSim head body without a ContactSphere':
        ('exit 2', "check_model: body 'head' in nohead.osim has no ContactSphere (contact geometry: none); the Hunt-Crossley check needs a sphere (--geom NAME picks one)"),
    'MJCF given to the OpenSim engine':
        ('exit 2', "check_model: --engine opensim reads .osim models, not model.xml; use --engine mujoco for MJCF or --engine pybullet for URDF"),
    'head body without collision geometry':
        ('exit 2', "check_model: body 'ghost' in ghost.xml has no collision geometry (1 geoms, none with contype/conaffinity != 0 or in a <pair> with a world geom); name the body or geom that collides"),
    'output directory not writable (run_all)':
        ('exit 2', "run_all: error: output directory '/proc/nope' is not writable (No such file or directory); choose another with --out DIR"),
    'output directory not writable (export)':
        ('exit 2', "error: output directory '/proc/nope' is not writable (No such file or directory); choose another with --out DIR"),
    'output directory not writable (bench)':
        ('exit 2', "bench: error: output directory '/proc/nope' is not writable (No such file or directory); choose another with --out DIR"),
    'output directory not writable (check_model)':
        ('exit 2', "check_model: output directory '/proc/nope' is not writable (No such file or directory); choose another with --out DIR"),
    'empty sweep':
        ('SweepError', 'sweep: n = 0 drops; use n >= 1'),
}


def test_every_case_has_an_expectation():
    assert sorted(EXPECTED) == sorted(c.what for c in bad_inputs.CASES)
    assert len({c.what for c in bad_inputs.CASES}) == len(bad_inputs.CASES)


@pytest.mark.parametrize("case", bad_inputs.CASES, ids=lambda c: f"{c.area}:{c.what}")
def test_bad_input_gives_the_expected_error(case, tmp_path):
    if "opensim" in (case.given + case.what).lower():   # an optional engine: skipped with the reason unless required
        require("opensim")
    kind, msg, stderr = bad_inputs.run_case(case, tmp_path, raw=True)
    want_kind, want_msg = EXPECTED[case.what]
    assert kind == case.expect == want_kind, f"{case.given}: got {kind}: {msg}"
    assert "\n" not in msg and len(msg) < 400, msg
    assert bad_inputs._clean(msg, tmp_path) == want_msg
    if stderr is not None:      # a command: one line on stderr, nothing before it (no traceback, no warning)
        assert stderr.endswith("\n") and stderr.count("\n") == 1 and stderr.strip() == msg, repr(stderr)


# API cases whose error is still a plain builtin (none: engines.get_engine's unknown name is an
# UnknownEngineError, an HHDError and a ValueError)
NOT_YET_HHD: set[str] = set()


@pytest.mark.parametrize("case", [c for c in bad_inputs.CASES if not c.expect.startswith("exit ")],
                         ids=lambda c: f"{c.area}:{c.what}")
def test_every_api_bad_input_raises_an_hhd_error(case, tmp_path):
    """Rule 8 (issue 24): a user's bad input raises an HHDError (which the commands catch, one line,
    exit 2), keeping its builtin base (ValueError, RuntimeError, ...) for code that catches that.
    On main, hertz.peaks(m=-1) and sweep.population(0) raised plain ValueErrors."""
    from hertz_head_drop.errors import HHDError
    if "opensim" in (case.given + case.what).lower():
        require("opensim")
    with pytest.raises(Exception) as e:
        case.call(tmp_path)
    assert isinstance(e.value, HHDError) != (case.what in NOT_YET_HHD), (case.what, type(e.value).__mro__)
    assert isinstance(e.value, (ValueError, RuntimeError, OSError)), type(e.value).__mro__


def _readme_rows():
    rows = [[c.strip() for c in ln.strip().strip("|").split(" | ")]
            for ln in bad_inputs.doc_block(DOC.read_text()).splitlines()[2:]]
    assert all(len(r) == 5 for r in rows), [r for r in rows if len(r) != 5]
    return rows


def test_documented_table_matches_the_expectations():
    """Row by row: area, input, given, error and the full message as written in EXPECTED."""
    rows = _readme_rows()
    assert [r[:4] for r in rows] == [[c.area, c.what, f"`{c.given}`", c.expect] for c in bad_inputs.CASES]
    for r in rows:
        assert (r[3], r[4]) == EXPECTED[r[1]], r[1]


@pytest.mark.parametrize("argv,prefix", [
    (["compare/drop.py", "--subject", "7mo"], "error: unknown subject '7mo'"),
    (["compare/drop.py", "--mass", "2159", "--radius", "0.05", "--modulus", "0.5e6", "--poisson", "0.45"],
     "error: --mass 2159 kg is above the plausible limit"),
    (["compare/run_all.py", "--engines", "hertz,mujocco", "--out", "{tmp}/r"], "run_all: error: unknown engine 'mujocco'"),
    (["calibration/export.py", "--engine", "mujoco", "--subject", "neonate", "--max-evaluations", "0", "--out", "{tmp}/e"],
     "error: --max-evaluations 0"),
    (["compare/check_model.py", "{tmp}/nothere.xml", "--body", "head", "--subject", "9mo", "--out", "{tmp}/c"],
     "check_model: no such model file"),
])
def test_command_bad_input_exit_2_and_one_stderr_line_in_a_fresh_process(argv, prefix, tmp_path):
    args = [a.replace("{tmp}", str(tmp_path)) for a in argv]
    r = subprocess.run([sys.executable, str(ROOT / args[0]), *args[1:]], capture_output=True, text=True, cwd=tmp_path)
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert r.stderr.count("\n") == 1 and r.stderr.startswith(prefix), repr(r.stderr)


def _console(args, cwd):
    """The installed console command in a fresh process, from a directory outside the checkout
    (so the checkout is not on sys.path: only the installed package is importable)."""
    import os
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    return subprocess.run([sys.executable, "-m", "hertz_head_drop", *args], capture_output=True, text=True,
                          cwd=cwd, env={**env, "MPLBACKEND": "Agg"}, timeout=600)


def test_bad_inputs_command_runs_from_an_install(tmp_path):
    """Every case is reached through the installed package: no row reports a missing top-level
    module (it said "No module named 'compare'" for the empty sweep from an install)."""
    r = _console(["bad-inputs"], tmp_path)
    assert r.returncode == 0, r.stderr[-2000:]
    rows = {ln.split(" | ")[1]: ln for ln in r.stdout.splitlines()[2:] if ln.startswith("| ")}
    assert "No module named" not in r.stdout, [ln for ln in rows.values() if "No module named" in ln]
    for what in ("negative mass to the Hertz solution", "unknown engine", "empty sweep"):
        kind = rows[what].split(" | ")[3]
        assert kind == EXPECTED[what][0], rows[what]


def test_no_shipped_command_writes_the_docs(tmp_path):
    """--write-readme is gone from the console command: refused (argparse's usage and error, exit 2),
    and neither the README nor docs/ of the checkout changes (it rewrote the checkout's README, exit 0)."""
    before = {p: p.read_bytes() for p in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]}
    r = _console(["bad-inputs", "--write-readme"], tmp_path)
    assert r.returncode == 2 and "unrecognized arguments: --write-readme" in r.stderr, (r.returncode, r.stderr)
    assert {p: p.read_bytes() for p in before} == before
