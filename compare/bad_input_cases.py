"""The bad inputs the suite is known to refuse (:data:`CASES`), each run for real
(:func:`run_case`: an API call that must raise the named exception, or a command-line tool
called in-process that must exit with the named code), and the Markdown table of what each gives
(:func:`table`). The command is compare/bad_inputs.py; tests/test_bad_inputs.py holds the
expected message of every case, written by hand.
"""
from __future__ import annotations

import contextlib
import dataclasses
import io as _io
import math
import re
import sys
import tempfile
from pathlib import Path
from importlib import import_module
from typing import Callable

START, END = "<!-- bad-inputs:start -->", "<!-- bad-inputs:end -->"   # the table's markers in docs/commands.md


@dataclasses.dataclass(frozen=True)
class Case:
    """area, what is wrong, the input, expected error (exception name or 'exit N'), a
    fragment the message must contain (names the value or the fix), and the call."""
    area: str
    what: str
    given: str
    expect: str
    mentions: str
    call: Callable[[Path], object]


def _scene(**head):
    from hertz_head_drop.scenes import registry
    s = registry.drop("neonate", "aluminium", 0.30)
    return dataclasses.replace(s, head=dataclasses.replace(s.head, **head)) if head else s


def _registry():
    from hertz_head_drop.scenes import registry
    return registry


def _head(**kw):
    from hertz_head_drop.scenes import Head
    args = dict(name="h", mass_kg=0.5, radius_m=0.05, modulus_Pa=0.5e6, poisson=0.45) | kw
    return Head(**args)


def _surface(**kw):
    from hertz_head_drop.scenes import Surface
    return Surface(**(dict(name="s", modulus_Pa=70e9, poisson=0.33) | kw))


def _settings(**kw):
    from hertz_head_drop.scenes import EngineSettings
    return EngineSettings(**kw)


def _mujoco(scene, **kw):
    from hertz_head_drop.engines import get_engine
    return get_engine("mujoco", **kw).simulate(scene)


def _pybullet(scene, **kw):
    from hertz_head_drop.engines import get_engine
    with get_engine("pybullet", **kw) as e:
        return e.simulate(scene)


def _cli(module: str, argv: list[str]):
    """Run a tool's main(argv) in-process; returns ('exit N', last stderr line)."""
    import importlib
    main = importlib.import_module(module).main
    err, out = _io.StringIO(), _io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(out):
        try:
            rc = main(argv)
        except SystemExit as e:  # argparse
            if isinstance(e.code, str):
                print(e.code, file=sys.stderr)
                rc = 1
            else:
                rc = e.code
    raw = err.getvalue()
    lines = [ln for ln in raw.splitlines() if ln.strip()]
    return _CliResult(f"exit {rc}", lines[-1] if lines else "", raw)


@dataclasses.dataclass
class _CliResult:
    kind: str
    message: str
    stderr: str = ""     # everything the tool wrote to stderr, unfiltered (tests check it is one line)


def _write(tmp: Path, name: str, content: str | bytes) -> Path:
    p = tmp / name
    p.write_bytes(content if isinstance(content, bytes) else content.encode())
    return p


# a valid .osim with a head body and no contact geometry (written by hand: compare/ imports no simulator)
OSIM_NO_CONTACT = ('<?xml version="1.0" encoding="UTF-8" ?><OpenSimDocument Version="40000"><Model name="nohead">'
                   '<BodySet name="bodyset"><objects><Body name="head"><mass>1</mass><mass_center>0 0 0</mass_center>'
                   '<inertia>0.001 0.001 0.001 0 0 0</inertia></Body></objects></BodySet></Model></OpenSimDocument>')


def _humanoid(kind: str) -> str:
    from hertz_head_drop.engines import example_model
    return str(example_model(f"humanoid_{kind}"))


def _nan_trajectory(_):
    import numpy as np
    from hertz_head_drop.engines.metrics import metrics
    from hertz_head_drop.engines.hertz import HertzEngine
    tr = HertzEngine().simulate(_scene())
    x = tr.x_m.copy()
    x[5] = np.nan
    return metrics(dataclasses.replace(tr, x_m=x))


def _params(content):
    def call(tmp):
        from hertz_head_drop.calibration import params_file
        return params_file.load(_write(tmp, "params.json", content) if content is not None else tmp / "missing.json")
    return call


CASES: list[Case] = [
    # --- scene fields ---------------------------------------------------------------------------
    Case("scene", "negative head mass", "Head(mass_kg=-0.5)", "SceneError", "mass_kg = -0.5", lambda t: _head(mass_kg=-0.5)),
    Case("scene", "head mass not a number", "Head(mass_kg=nan)", "SceneError", "mass_kg = nan", lambda t: _head(mass_kg=math.nan)),
    Case("scene", "zero head radius", "Head(radius_m=0)", "SceneError", "radius_m = 0", lambda t: _head(radius_m=0.0)),
    Case("scene", "negative head modulus", "Head(modulus_Pa=-1e6)", "SceneError", "modulus_Pa = -1000000.0",
         lambda t: _head(modulus_Pa=-1e6)),
    Case("scene", "Poisson ratio 0.5 (incompressible: E* undefined)", "Head(poisson=0.5)", "SceneError", "[0, 0.5)",
         lambda t: _head(poisson=0.5)),
    Case("scene", "negative Poisson ratio", "Head(poisson=-0.1)", "SceneError", "poisson = -0.1", lambda t: _head(poisson=-0.1)),
    Case("scene", "negative contact stiffness", "Head(stiffness_N_per_m1p5=-1)", "SceneError", "stiffness_N_per_m1p5",
         lambda t: _head(stiffness_N_per_m1p5=-1.0)),
    Case("scene", "zero surface modulus", "Surface(modulus_Pa=0)", "SceneError", "modulus_Pa = 0", lambda t: _surface(modulus_Pa=0.0)),
    Case("scene", "surface Poisson ratio > 0.5", "Surface(poisson=0.7)", "SceneError", "poisson = 0.7", lambda t: _surface(poisson=0.7)),
    Case("scene", "negative surface radius", "Surface(radius_m=-1)", "SceneError", "radius_m = -1", lambda t: _surface(radius_m=-1.0)),
    Case("scene", "negative drop height", "registry.drop('neonate', height_m=-0.3)", "SceneError", "height_m = -0.3",
         lambda t: _registry().drop("neonate", "aluminium", -0.3)),
    Case("scene", "height and contact velocity both given", "DropScene(height_m=0.3, contact_velocity_mps=2)", "SceneError",
         "exactly one", lambda t: dataclasses.replace(_scene(), contact_velocity_mps=2.0)),
    Case("scene", "negative contact velocity", "DropScene(contact_velocity_mps=-2)", "SceneError", "contact_velocity_mps = -2",
         lambda t: dataclasses.replace(_scene(), height_m=None, contact_velocity_mps=-2.0)),
    Case("scene", "gravity not positive", "DropScene(gravity_mps2=-9.81)", "SceneError", "gravity_mps2 = -9.81",
         lambda t: dataclasses.replace(_scene(), gravity_mps2=-9.81)),
    Case("scene", "zero timestep", "EngineSettings(timestep_s=0)", "SceneError", "timestep_s = 0", lambda t: _settings(timestep_s=0.0)),
    Case("scene", "negative duration", "EngineSettings(duration_s=-1)", "SceneError", "duration_s = -1",
         lambda t: _settings(duration_s=-1.0)),
    Case("scene", "invalid contact dimensionality", "EngineSettings(condim=2)", "SceneError", "condim = 2",
         lambda t: _settings(condim=2)),
    Case("scene", "misspelt engine option", "EngineSettings(options={'contactStifness': 2e4})", "SceneError",
         "unknown key(s) 'contactStifness'", lambda t: _settings(options={"contactStifness": 2e4})),
    Case("scene", "integrator MuJoCo does not have", "EngineSettings(integrator='verlet') on mujoco", "SceneError",
         "valid: euler", lambda t: _mujoco(_scene().with_settings(integrator="verlet"))),
    Case("scene", "solver MuJoCo does not have", "EngineSettings(solver='lbfgs') on mujoco", "SceneError", "valid: newton",
         lambda t: _mujoco(_scene().with_settings(solver="lbfgs"))),
    Case("scene", "friction cone MuJoCo does not have", "EngineSettings(cone='round') on mujoco", "SceneError",
         "valid: elliptic", lambda t: _mujoco(_scene().with_settings(cone="round"))),
    Case("scene", "head mass in grams on the command line", "drop.py --mass 2159 --radius 0.05 ...", "exit 2",
         "--mass 2.159", lambda t: _cli("hertz_head_drop.compare.drop", [
             "--mass", "2159", "--radius", "0.05", "--modulus", "0.5e6", "--poisson", "0.45", "--height", "0.3"])),
    Case("scene", "negative mass to the Hertz solution", "hertz.peaks(m=-1, k, v0)", "SceneError", "mass_kg",
         lambda t: import_module("hertz_head_drop.engines.hertz").peaks(-1.0, 1e5, 2.0)),
    # --- names ----------------------------------------------------------------------------------
    Case("names", "unknown subject", "registry.subject('7mo')", "SceneError", "valid subjects: aprica, neonate",
         lambda t: _registry().subject("7mo")),
    Case("names", "unknown surface", "registry.surface('ice')", "SceneError", "unknown surface 'ice'",
         lambda t: _registry().surface("ice")),
    Case("names", "unknown scenario", "registry.scenario('nope')", "SceneError", "unknown scenario 'nope'",
         lambda t: _registry().scenario("nope")),
    Case("names", "unknown engine", "engines.get_engine('bullet')", "UnknownEngineError", "available: hertz",
         lambda t: import_module("hertz_head_drop.engines").get_engine("bullet")),
    Case("names", "unknown engine on the command line", "run_all.py --engines hertz,mujocco", "exit 2", "unknown engine 'mujocco'",
         lambda t: _cli("hertz_head_drop.compare.run_all", ["--engines", "hertz,mujocco", "--out", str(t / "r")])),
    Case("names", "unknown subject on the command line", "drop.py --subject 7mo", "exit 2", "unknown subject '7mo'",
         lambda t: _cli("hertz_head_drop.compare.drop", ["--subject", "7mo"])),
    Case("names", "fall scenario not understood", "check_model.py humanoid.xml --scenario topple:up", "exit 2",
         "direction 'up'", lambda t: _cli("hertz_head_drop.compare.check_model", [
             _humanoid("mjcf"), "--geom", "head", "--subject", "9mo", "--scenario", "topple:up", "--out", str(t / "c")])),
    Case("names", "keyframe not in the user's model", "check_model.py humanoid.xml --scenario keyframe:sit", "exit 2",
         "keyframe 'sit'", lambda t: _cli("hertz_head_drop.compare.check_model", [
             _humanoid("mjcf"), "--geom", "head", "--subject", "9mo", "--scenario", "keyframe:sit", "--out",
             str(t / "c")])),
    Case("names", "body not in the user's model", "check_model.py humanoid.xml --body hed", "exit 2", "bodies: ",
         lambda t: _cli("hertz_head_drop.compare.check_model", [_humanoid("mjcf"), "--body", "hed", "--subject", "9mo", "--out", str(t / "c")])),
    # --- engines --------------------------------------------------------------------------------
    Case("engine", "timestep too coarse for the impact (MuJoCo)", "mujoco, timestep_s=2e-3", "TimestepTooCoarseError",
         "timestep_s <= ", lambda t: _mujoco(_scene().with_settings(timestep_s=2e-3))),
    Case("engine", "timestep too coarse for the impact (PyBullet default 1/240 s)", "pybullet, timestep_s=1/240",
         "TimestepTooCoarseError", "timestep_s <= ", lambda t: _pybullet(_scene().with_settings(timestep_s=1 / 240),
                                                                         contact_stiffness=2e4)),
    Case("engine", "parameters not finite", "mujoco solref=(nan, 0)", "EngineError", "finite",
         lambda t: _mujoco(_scene(), solref=(math.nan, 0.0))),
    Case("engine", "engine returns NaN (absurdly stiff contact)", "mujoco solref=(-1e16, 0)", "EngineError", "non-finite",
         lambda t: _mujoco(_scene(), solref=(-1e16, 0.0), solimp=(0.9, 0.95, 0.001, 0.5, 2.0))),
    Case("engine", "head tunnels through the plate (MuJoCo)", "mujoco solref=(-1e-3, 0)", "EngineError", "tunnelled",
         lambda t: _mujoco(_scene().with_settings(duration_s=0.2), solref=(-1e-3, 0.0), solimp=(0.1, 0.5, 0.01, 0.001, 2.0))),
    Case("engine", "head tunnels through the plate (PyBullet)", "pybullet contactStiffness=1", "EngineError", "tunnelled",
         lambda t: _pybullet(_scene(), contact_stiffness=1.0)),
    Case("engine", "PyBullet without a contact stiffness", "PybulletEngine()", "EngineError", "no contactStiffness",
         lambda t: _pybullet(_scene())),
    Case("engine", "trajectory with NaN handed to the metrics", "metrics(x_m with a NaN)", "EngineError", "non-finite x_m",
         _nan_trajectory),
    # --- calibration ------------------------------------------------------------------------------
    Case("calibration", "calibration does not converge in its budget", "export.py --engine mujoco --subject aprica --max-evaluations 3",
         "exit 1", "did NOT converge", lambda t: _cli("hertz_head_drop.calibration.export", [
             "--engine", "mujoco", "--subject", "aprica", "--surface", "steel", "--heights", "0.376", "--max-evaluations", "3",
             "--out", str(t / "e")])),   # aprica: inside Hertz's small-strain range, so no warning line
    Case("calibration", "calibration budget below 1", "export.py --max-evaluations 0", "exit 2", "--max-evaluations 0",
         lambda t: _cli("hertz_head_drop.calibration.export", ["--engine", "mujoco", "--subject", "neonate", "--max-evaluations", "0",
                                               "--out", str(t / "e0")])),
    # --- files ----------------------------------------------------------------------------------
    Case("files", "parameter file missing", "params_file.load('missing.json')", "ParamsFileError", "not found", _params(None)),
    Case("files", "parameter file truncated", "params_file.load(<half a JSON>)", "ParamsFileError", "not valid JSON (line 1",
         _params('{"engine": "mujoco", "solref": [-1')),
    Case("files", "parameter file is binary", "params_file.load(<PNG bytes>)", "ParamsFileError", "not a text",
         _params(b"\x89PNG\r\n\x1a\n\x00\xff")),
    Case("files", "parameter file lacks a value", "params_file.load(<no solref>)", "ParamsFileError", "missing 'solref'",
         _params('{"engine": "mujoco", "mass_kg": 1, "solimp": [0.2, 0.5, 0.1, 0.001, 6]}')),
    Case("files", "parameter file for another engine", "drop.py --engine pybullet --params <mujoco JSON>", "exit 2",
         "parameters are for mujoco, not pybullet", lambda t: _cli("hertz_head_drop.compare.drop", [
             "--engine", "pybullet", "--subject", "neonate", "--params",
             str(_write(t, "mj.json", '{"engine": "mujoco", "mass_kg": 1, "solref": [-1, 0], '
                                      '"solimp": [0.2, 0.5, 0.1, 0.001, 6]}'))])),
    Case("files", "model file missing", "check_model.py nothere.xml", "exit 2", "nothere.xml",
         lambda t: _cli("hertz_head_drop.compare.check_model", [str(t / "nothere.xml"), "--body", "head", "--subject", "9mo", "--out", str(t / "c")])),
    Case("files", "model fails to compile", "check_model.py <MJCF whose mesh is missing>", "exit 2", "compile",
         lambda t: _cli("hertz_head_drop.compare.check_model", [str(_write(t, "broken.xml", '<mujoco><worldbody><body name="b"><geom type="mesh" '
                                                           'mesh="missing"/></body></worldbody></mujoco>')),
                                                "--body", "b", "--subject", "9mo", "--out", str(t / "c")])),
    Case("files", "model file is not XML", "check_model.py <text file>", "exit 2", "check_model:",
         lambda t: _cli("hertz_head_drop.compare.check_model", [str(_write(t, "junk.xml", "this is not a model {")), "--body", "b",
                                                "--subject", "9mo", "--out", str(t / "c")])),
    Case("files", "OpenSim model file is not an OpenSim model", "check_model.py junk.osim --engine opensim", "exit 2",
         "not a valid OpenSim", lambda t: _cli("hertz_head_drop.compare.check_model", [
             str(_write(t, "junk.osim", "junk")), "--engine", "opensim", "--body", "head", "--subject", "9mo",
             "--out", str(t / "c")])),
    Case("files", "OpenSim head body without a ContactSphere", "check_model.py <.osim head with no contact>", "exit 2",
         "ContactSphere", lambda t: _cli("hertz_head_drop.compare.check_model", [
             str(_write(t, "nohead.osim", OSIM_NO_CONTACT)), "--engine", "opensim", "--body", "head", "--subject", "9mo",
             "--out", str(t / "c")])),
    Case("files", "MJCF given to the OpenSim engine", "check_model.py model.xml --engine opensim", "exit 2",
         "--engine mujoco", lambda t: _cli("hertz_head_drop.compare.check_model", [
             str(_write(t, "model.xml", "<mujoco/>")), "--engine", "opensim", "--body", "head", "--subject", "9mo",
             "--out", str(t / "c")])),
    Case("files", "head body without collision geometry", "check_model.py --body <visual-only body>", "exit 2", "collision",
         lambda t: _cli("hertz_head_drop.compare.check_model", [str(_write(t, "ghost.xml", '<mujoco><worldbody><body name="ghost"><freejoint/>'
                                                           '<geom name="g" type="sphere" size="0.05" contype="0" conaffinity="0"/>'
                                                           '</body></worldbody></mujoco>')),
                                                "--body", "ghost", "--subject", "9mo", "--out", str(t / "c")])),
    # --- outputs --------------------------------------------------------------------------------
    Case("output", "output directory not writable (run_all)", "run_all.py --out /proc/nope", "exit 2", "not writable",
         lambda t: _cli("hertz_head_drop.compare.run_all", ["--out", "/proc/nope", "--engines", "hertz"])),
    Case("output", "output directory not writable (export)", "export.py --out /proc/nope", "exit 2", "not writable",
         lambda t: _cli("hertz_head_drop.calibration.export", ["--engine", "mujoco", "--subject", "neonate", "--out", "/proc/nope"])),
    Case("output", "output directory not writable (bench)", "bench.py --out /proc/nope", "exit 2", "not writable",
         lambda t: _cli("hertz_head_drop.compare.bench", ["--out", "/proc/nope", "--smoke"])),
    Case("output", "output directory not writable (check_model)", "check_model.py --out /proc/nope", "exit 2", "not writable",
         lambda t: _cli("hertz_head_drop.compare.check_model", [_humanoid("mjcf"), "--geom", "head", "--subject", "9mo", "--out", "/proc/nope"])),
    Case("output", "empty sweep", "sweep.population(0)", "SweepError", "n >= 1",
         lambda t: import_module("hertz_head_drop.compare.sweep").population(0)),
]


def run_case(case: Case, tmp: Path, raw: bool = False):
    """(error kind, message) the case actually produced; with ``raw``, also the unfiltered stderr
    of a command-line case (None for an API call). The message is the exception text, or the
    last stderr line of a command, exactly as produced (no whitespace folding)."""
    try:
        r = case.call(tmp)
    except Exception as e:
        out = (type(e).__name__, str(e))
        return (*out, None) if raw else out
    if isinstance(r, _CliResult):
        return (r.kind, r.message, r.stderr) if raw else (r.kind, r.message)
    return ("no error", "", None) if raw else ("no error", "")


def _clean(msg: str, tmp: Path) -> str:
    from hertz_head_drop.engines import example_model
    data = Path(example_model("humanoid_urdf")).parents[1]
    msg = msg.replace(str(tmp), "<tmp>").replace(str(data), "<pybullet_data>")
    msg = re.sub(r"/tmp/[^\s:'\"]*", "<tmp>", msg)
    return " ".join(msg.replace("|", "/").split())


def table() -> str:
    """The Markdown table of every case with the message it really gives."""
    lines = ["| area | bad input | given | error | message |", "|---|---|---|---|---|"]
    with tempfile.TemporaryDirectory() as d:
        tmp = Path(d)
        for c in CASES:
            kind, msg = run_case(c, tmp)
            lines.append(f"| {c.area} | {c.what} | `{c.given}` | {kind} | {_clean(msg, tmp)} |")
    return "\n".join(lines)


def doc_block(text: str) -> str:
    """The table between the bad-inputs markers of a documentation file's text."""
    if START not in text or END not in text:
        raise ValueError(f"no {START} ... {END} block")
    return text.split(START, 1)[1].split(END, 1)[0].strip()
