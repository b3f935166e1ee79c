"""Sample mutmut's mutants of the core modules and score them (issue 19).

Run inside a stage made by ``tools/mutation_stage.py`` (the mutants must exist: any
``mutmut run`` generates them, e.g. ``mutmut run 'hertz_head_drop.engines.metrics.x_hic__mutmut_1'``)::

    python tools/mutation_score.py names --offset 1      # the sample, one name per line
    mutmut run --max-children 2 $(python tools/mutation_score.py names --offset 1)
    python tools/mutation_score.py recheck --offset 1 --tests tests/test_fit_pybullet_mutants.py
    python tools/mutation_score.py score --offset 1      # the docs/development.md table (Markdown)

The sample is deterministic: within each module the mutants the core selection holds
(``mutation_stage.MUTANTS``) are sorted by name and every ``RATE[module]``-th is taken,
starting at ``--offset``. A full run of every mutant takes hours on 2 cores.

``recheck`` re-runs each surviving sampled mutant in a fresh process (``MUTANT_UNDER_TEST``,
the given test files, ``-x``) and records the verdict in ``recheck.json`` in the stage: mutmut
forks its workers from a process that has already run the tests, so a module-level cache (e.g.
PyBullet's Hertz reference cache) can hide a mutant that a fresh process catches.

Status follows mutmut (``mutmut.stats.status_by_exit_code``): a timeout or a segfault counts
as killed (the mutant broke the code); "no tests" counts as a survivor (no selected test
reaches the mutated function); "not checked" is reported and left out. Mutants listed in
``EQUIVALENT`` (judged equivalent: no input the code accepts tells them apart; the reason is
beside each) are left out of the score.
"""
from __future__ import annotations

import argparse
import collections
import fnmatch
import json
import shutil
import sys
from pathlib import Path

RATE = {"engines.hertz.reference": 3, "engines.metrics": 3, "engines.mujoco.fit": 8,
        "engines.pybullet.fit": 8, "compare.check_model": 1,
        # the modules issue 24 split out of the core ones keep their parent's rate
        "engines.mujoco.timestep_search": 8, "engines.pybullet.speed_law": 8, "engines.pybullet.restitution": 8,
        "engines.pybullet.scheduled": 8, "engines.pybullet.tune": 8, "compare.check_stages": 1,
        "compare.check_grade": 1}

R, M = "hertz_head_drop.engines.hertz.reference.", "hertz_head_drop.engines.metrics."
J, P = "hertz_head_drop.engines.mujoco.fit.", "hertz_head_drop.engines.pybullet.fit."
C = "hertz_head_drop.compare.check_model."
PR, PS = "hertz_head_drop.engines.pybullet.restitution.", "hertz_head_drop.engines.pybullet.scheduled."
EQUIVALENT = {  # name: why no input the code accepts tells the mutant apart (names hold for the code as committed)
    R + "x__check_inputs__mutmut_5": "asarray without dtype=float: every numeric input gives the same floats downstream",
    R + "x__gravity_dmax__mutmut_16": "lower bracket (1.25 v0^2/km) * 0.4 instead of ** 0.4: still below the root, same root",
    R + "x__gravity_dmax__mutmut_27": "hi = 1.5 m instead of growing: the root of any physical head is below 1.5 m, same root",
    R + "x__gravity_dmax__mutmut_40": "brentq's default rtol is 4 eps, the value the code passes",
    R + "x__gravity_dmax__mutmut_46": "maxiter 501 for 500: Brent converges in < 20 iterations",
    R + "x__gravity_time_to_peak__mutmut_48": "quad epsabs: the first Gauss-Jacobi pass is exact (bit-identical result, measured)",
    R + "x__gravity_time_to_peak__mutmut_50": "quad limit: the first Gauss-Jacobi pass is exact (bit-identical result, measured)",
    R + "x__gravity_time_to_peak__mutmut_59": "quad epsrel 1.0: the first Gauss-Jacobi pass is exact (bit-identical result, measured)",
    R + "x_history__mutmut_11": "asarray without dtype=float: integer times give the same floats downstream",
    R + "x_history__mutmut_66": "clip floor of 1 - w dropped: betaincinv of a clipped fraction keeps w <= 1",
    R + "x_history__mutmut_131": "clip floor of x dropped: x >= 0 inside contact, and a is overwritten by 0 outside",
    R + "x_history_gravity__mutmut_103": "t >= tau for t > tau: at t = tau both branches give x = 0, v = -v0, a = 0",
    R + "x_history_gravity__mutmut_160": "before & after (never true) for before | after: outside contact x < 0, so k max(x, 0)^1.5 = 0 anyway",
    R + "x_history_gravity__mutmut_166": "clip floor of x dropped: x >= 0 inside contact, and a is overwritten by 0 outside",
    M + "x_hic__mutmut_14": "asarray without dtype=float: float input",
    M + "x_hic__mutmut_33": "one more leading zero sample searched: a window starting on a = 0 is never optimal",
    M + "x_hic__mutmut_82": "block size: only how the pairs are chunked",
    M + "x_hic__mutmut_107": "a longer span: the extra pairs are masked invalid (work only)",
    M + "x_hic__mutmut_137": "placeholder dt of masked pairs: masked out",
    M + "x__hic_loop__mutmut_14": "asarray without dtype=float: float input",
    M + "x_cfc_filter__mutmut_86": "asarray without dtype=float: float input",
    R + "x_history_gravity__mutmut_63": "asarray without dtype=float: integer times give the same floats downstream",
    R + "x_history_gravity__mutmut_69": "clip floor of s dropped: before contact x, v, a are overwritten by free flight",
    R + "x_history_gravity__mutmut_88": "y / (+-1) for y * (+-1)",
    R + "x_history_gravity__mutmut_96": "t < t_half for t <= t_half: v(t_half) = 0 (to the integration error), either sign",
    M + "x__hic_loop__mutmut_6": "asarray without dtype=float: float input",
    M + "x__hic_loop__mutmut_16": "asarray without dtype=float: float input",
    M + "x_hic__mutmut_6": "asarray without dtype=float: float input",
    M + "x_hic__mutmut_43": "one more trailing zero sample searched: a window ending on a = 0 is never optimal",
    M + "x_hic__mutmut_84": "block size: only how the pairs are chunked",
    M + "x_hic__mutmut_117": "the span also holds j = i0: that pair is masked invalid (work only)",
    M + "x_cfc_filter__mutmut_88": "asarray without dtype=float: float input",
    M + "x_curve_rms_pct__mutmut_20": "left fill: the queried times start at the trace's own touchdown, inside the trace",
    M + "x_curve_rms_pct__mutmut_29": "left fill: the queried times start at the trace's own touchdown, inside the trace",
    M + "x_metrics__mutmut_47": "peak >= 0 for > 0: a zero peak has t10 = t90, so the jerk stays NaN either way",
    C + "xǁCheckerǁ_grade__mutmut_146": "tol_pct None instead of NaN: the rows' only reader is a DataFrame, where None is NaN",
    J + "x__least_squares__mutmut_92": "least_squares' default method is 'trf', the value passed",
    J + "x_max_timestep_within__mutmut_19": "asarray without dtype=float: every grid value goes through float(dt)",
    J + "x_max_timestep_within__mutmut_26": "check_timestep=None is falsy like False (the engine tests `if self.check_timestep`)",
    J + "x_tuned__mutmut_26": "one height passed as [h] instead of None: calibrate then uses the same single height",
    J + "xǁ_Problemǁ__init____mutmut_2": "nthread default: calibrate always passes nthread",
    J + "xǁ_Problemǁresiduals__mutmut_48": "left fill: the queried times start at the trace's own touchdown, inside the trace",
    J + "xǁ_Problemǁrun__mutmut_36": "warn None for 0: the engine only tests `or warn`, both falsy",
    P + "x__fit_root__mutmut_38": "expo >= 0 for > 0: expo is +-0.5",
    P + "x__fit_root__mutmut_67": "brentq maxiter (default 100): each iteration is one counted evaluation after the bracket's "
                                   "two, so a budget up to 100 stops it first, and Brent ends in < 100 iterations at xtol 1e-9",
    P + "x_tradeoff__mutmut_4": "surface names are case-insensitive in the registry",
    P + "x_tuned__mutmut_39": "criterion dropped: calibrate's default is the same curve_lsq",
    P + "x_tuned__mutmut_82": "params key: calibrate's params always hold contactDamping (its C, 0 here)",
    # offset-2 sample
    R + "x__check_inputs__mutmut_3": "asarray with dtype=None: every numeric input gives the same floats downstream",
    R + "x__gravity_dmax__mutmut_22": "lower bracket (...) ** 1.4: still below the root (d < 1 m), same root",
    R + "x__gravity_dmax__mutmut_25": "fun(hi) <= 0: differs only when hi is the root exactly, then brentq returns it",
    R + "x__gravity_dmax__mutmut_41": "brentq maxiter 100 for 500: Brent needs < 60 here (bisection bound at 4 eps)",
    R + "x__gravity_time_to_peak__mutmut_49": "quad epsrel: the first Gauss-Jacobi pass is exact (bit-identical result, measured)",
    R + "x_history__mutmut_13": "asarray without dtype=float: integer times give the same floats downstream",
    R + "x_history__mutmut_42": "clip floor of s/t_half dropped: only before contact, where x, v, a are overwritten",
    R + "x_history__mutmut_86": "t >= tau for t > tau: at t = tau both branches give x = 0, v = -v0, a = 0",
    R + "x_history__mutmut_105": "np.where(None, ...) is 'never before': the contact formula also gives v0 before contact",
    R + "x_history__mutmut_119": "np.where(None, ...) for the contact mask: k max(x, 0)^1.5 is 0 outside contact anyway",
    R + "x_history_gravity__mutmut_61": "asarray with dtype=None: integer times give the same floats downstream",
    R + "x_history_gravity__mutmut_80": "t < t_half for t <= t_half: at t = t_half both give s = t_half",
    R + "x_history_gravity__mutmut_101": "t <= 0 for t < 0: at t = 0 free flight and contact both give x = 0, v = v0",
    M + "x_metrics__mutmut_20": "contact-window fuzz > for >=: differs only for a sample exactly 1e-12 s before contact",
    M + "x_metrics__mutmut_23": "contact-window fuzz < for <=: differs only for a sample exactly 1e-12 s after contact",
    J + "x__least_squares__mutmut_29": "c <= best for c < best: costs tie only on identical points",
    J + "x_scene_for__mutmut_24": "the surface modulus: the head's k is given, so it enters nothing the scene is used for",
    J + "xǁ_Problemǁresiduals__mutmut_49": "right fill: the rollouts run past the reference contact",
    P + "x__bounded_log_fit__mutmut_11": "scipy lower-cases the method name",
    P + "x__fit_root__mutmut_32": "log 4 / (+-1) for log 4 * (+-1)",
    P + "x__fit_root__mutmut_46": "fa / fb > 0 for fa * fb > 0: same sign test (neither is 0 there)",
    PR + "x_calibrate_dissipative__mutmut_159": "asarray with dtype=None: q is already a float array",
    # the core re-run of 2026-12-18 (offset 1), at the split modules' own numbers
    PR + "x_calibrate_dissipative__mutmut_58": "asarray without dtype=float: every q (least_squares' x, q0, a cached "
                                               "key) is already a float64 array",
    PR + "x_calibrate_dissipative__mutmut_120": "least_squares max_nfev: row()'s budget counts the Jacobian's points too "
                                                "(scipy's nfev does not, trf), so it always raises first",
    PR + "x_calibrate_dissipative__mutmut_128": "least_squares max_nfev dropped: row()'s budget counts the Jacobian's "
                                                "points too (scipy's nfev does not, trf), so it always raises first",
    PS + "x_scheduled__mutmut_4": "surface names are case-insensitive in the registry, and the record does not "
                                  "carry the name given",
    J + "x__least_squares__mutmut_84": "least_squares max_nfev dropped: evaluate()'s rollout budget counts the "
                                       "Jacobian's rollouts too (scipy's nfev does not), so it always raises first",
    J + "xǁ_Problemǁresiduals__mutmut_54": "right fill: the rollouts run past the reference contact",
    # the core re-run of 2026-12-18, offset 2 (an unseen sample of the same code)
    P + "x_scenes_for__mutmut_2": "surface names are case-insensitive in the registry (the scene holds the "
                                  "registry's own surface)",
    J + "x__fast_metrics__mutmut_65": "the peak taken over one more sample after the separation, where the "
                                      "contact force has already fallen to ~0, far below the peak",
    P + "x_tuned__mutmut_76": "contact_damping dropped: the fit's C is 0, the engine's default",
    P + "x_tuned__mutmut_83": "params key: calibrate's params always hold contactDamping (its C, 0 here)",
}
if __package__:        # the extended set's equivalents (issue 27), one module per file's reasons
    from tools.mutation_equivalents import EXTENDED
else:
    from mutation_equivalents import EXTENDED
EQUIVALENT.update(EXTENDED)


def _moved(equivalent: dict[str, str]) -> tuple[dict[str, str], list[str]]:
    """The core set's equivalents were classified before issue 24 split its modules (check_model's
    grading now in check_stages/check_grade, PyBullet's fit in fit/speed_law/restitution/scheduled/
    tune, MuJoCo's in fit/timestep_search). Each name is moved to the module that defines its
    function today (found by parsing the core sources); a name whose function no longer exists
    (split into parts) is returned apart, to be classified again on the next core run. The mutant
    numbers are the pre-split ones: a function whose body changed renumbers its mutants, so the
    next core run must re-check them (docs/development.md).

    A function is looked up in its own package only: MuJoCo's and PyBullet's fits both define
    ``calibrate`` and ``tuned``, and a PyBullet equivalent must not land on MuJoCo's mutant of the
    same number (it did until 2026-12-18: six PyBullet reasons were filed under ``mujoco.fit``)."""
    import ast
    root = Path(__file__).resolve().parents[1]
    where: dict[tuple[str, str], str] = {}
    for src in mutation_stage_sources():
        dotted = src[:-3].replace("/", ".")
        package = dotted.rpartition(".")[0]
        tree = ast.parse((root / src.removeprefix("hertz_head_drop/")).read_text())
        for node in tree.body:
            if isinstance(node, ast.FunctionDef):
                where.setdefault((package, f"x_{node.name}"), dotted)
            elif isinstance(node, ast.ClassDef):
                for sub in node.body:
                    if isinstance(sub, ast.FunctionDef):
                        where.setdefault((package, f"x\u01c1{node.name}\u01c1{sub.name}"), dotted)
    out, stale = {}, []
    for name, why in equivalent.items():
        if not name.startswith((R, M, J, P, C)):
            out[name] = why                                  # an extended-set name, classified after the split
            continue
        module, _, mutant = name.rpartition(".")
        key = (module.rpartition(".")[0], mutant.split("__mutmut_")[0])
        if key in where:
            out[f"{where[key]}.{mutant}"] = why
        else:
            stale.append(name)
    return out, stale


def mutation_stage_sources() -> tuple[str, ...]:
    try:
        from tools.mutation_stage import SOURCES
    except ImportError:          # run as a script from tools/
        from mutation_stage import SOURCES
    return SOURCES


EQUIVALENT, STALE_EQUIVALENTS = _moved(EQUIVALENT)

KILLED = {"killed", "timeout", "segfault"}
# re-check verdicts that are not re-run: a kill (or a wall-clock timeout, a kill too) stays one; a
# survivor is run again, since tests written after it may kill it
RECHECK_FINAL = {"killed", "timeout"}
# mutmut 3.8's exit-code meanings (mutmut.stats.status_by_exit_code), copied so that the module table
# can be read (and tested) without mutmut installed; tests/test_mutation_tools.py compares them when it is
STATUS = {1: "killed", 3: "killed", 0: "survived", 5: "no tests", 33: "no tests", 2: "check was interrupted by user",
          None: "not checked", 34: "skipped", 35: "suspicious", 36: "timeout", 37: "caught by type check",
          -24: "timeout", 24: "timeout", 152: "timeout", 255: "timeout", -11: "segfault", -9: "segfault"}


# mutmut's hash of each function's source (hash_by_function_name in the stage's .meta files) at the stage
# where its equivalents were read: a mutant number only means the same mutant in the same function body
LOCK = Path(__file__).with_name("mutation_equivalents.lock.json")


def stage_hashes(stage: Path) -> dict[str, str]:
    """{module.function: mutmut's hash of its source} of every function mutated in the stage."""
    out = {}
    root = stage / "mutants"
    for f in root.rglob("*.py.meta"):
        mod = f.relative_to(root).as_posix()[:-len(".py.meta")].replace("/", ".")
        for fn, h in json.loads(f.read_text()).get("hash_by_function_name", {}).items():
            out[f"{mod}.{fn}"] = h
    return out


def equivalents_here(stage: Path) -> tuple[set[str], list[str], list[str]]:
    """(equivalents that hold in the stage, stale ones, unlocked ones). A listed equivalent holds when
    its function's source is the one it was read on (``LOCK``); after an edit its number may name
    another mutant (issue 24's splits moved six core reasons onto mutants they did not describe), so a
    stale one counts by its verdict and is listed until its diff is read again and re-locked
    (``lock``). A function not in the lock (classified before it existed) is taken as listed and
    reported."""
    hashes = stage_hashes(stage)
    lock = json.loads(LOCK.read_text()) if LOCK.exists() else {}
    ok, stale, unlocked = set(), [], []
    for name in EQUIVALENT:
        fn = name.split("__mutmut_")[0]
        if fn not in hashes:
            continue                                    # not a function of this stage
        if fn not in lock:
            ok.add(name)
            unlocked.append(name)
        elif lock[fn] == hashes[fn]:
            ok.add(name)
        else:
            stale.append(name)
    return ok, sorted(stale), sorted(unlocked)


def lock(stages: list[Path]) -> dict[str, str]:
    """Record, for every listed equivalent found in the stages, its function's hash there (later stages
    win): run it only after reading each one's diff there (``equivalents``)."""
    out = json.loads(LOCK.read_text()) if LOCK.exists() else {}
    for st in stages:
        hashes = stage_hashes(st)
        for name in EQUIVALENT:
            fn = name.split("__mutmut_")[0]
            if fn in hashes:
                out[fn] = hashes[fn]
    tmp = LOCK.with_suffix(".tmp")
    tmp.write_text(json.dumps(dict(sorted(out.items())), indent=1, ensure_ascii=False) + "\n")
    tmp.replace(LOCK)
    return out


def _module(key: str) -> str:
    return key.replace("hertz_head_drop.", "").split(".x")[0]


def all_mutants(stage: Path) -> dict[str, object]:
    """{mutant name: exit code or None} of every generated mutant in the stage's selection (a module
    stage's ``selection.json``, else the core selection)."""
    if (stage / "selection.json").exists():
        MUTANTS = json.loads((stage / "selection.json").read_text())["mutants"]
    elif __package__:                    # imported as tools.mutation_score (the tests)
        from tools.mutation_stage import MUTANTS
    else:                                # run as a script: tools/ is the script's directory
        from mutation_stage import MUTANTS
    out = {}
    for f in sorted((stage / "mutants").rglob("*.meta")):
        for k, v in json.loads(f.read_text())["exit_code_by_key"].items():
            if any(fnmatch.fnmatchcase(k, pat) for pat in MUTANTS):
                out[k] = v
    return out


def sample(names, offset: int, every: int | None = None) -> list[str]:
    """Every ``RATE[module]``-th (or every ``every``-th) mutant of each module, in name order, from ``offset``."""
    by_mod = collections.defaultdict(list)
    for k in sorted(names):
        by_mod[_module(k)].append(k)
    out = []
    for mod, keys in sorted(by_mod.items()):
        r = every or RATE[mod]
        out += keys[offset % r::r]
    return out


def _survivors(stage: Path, offset: int) -> list[str]:
    from mutmut.stats import status_by_exit_code
    codes = all_mutants(stage)
    return [k for k in sample(codes, offset) if status_by_exit_code[codes[k]] in ("survived", "no tests", "suspicious")
            and k not in EQUIVALENT]


def timeouts(stage: Path) -> list[str]:
    """The sampled mutants of a module stage that mutmut recorded as timeouts (its CPU limit)."""
    codes = all_mutants(stage)
    run = json.loads((stage / "run.json").read_text()) if (stage / "run.json").exists() else {}
    return [k for k in sample(codes, run.get("offset", 0), run.get("every", 1)) if STATUS.get(codes[k]) == "timeout"]


def recheck(stage: Path, offset: int, tests: list[str], only: str | None = None, one_process: bool = False,
            timeouts_limit_s: float | None = None) -> dict:
    """Re-run a stage's survivors (or, with ``timeouts_limit_s``, its timeouts, each in a fresh process
    stopped after that many seconds of wall time: "timeout" then, a hang or a slowdown the tests show;
    "survived" when the tests pass) against the checkout's current tests; results in recheck.json."""
    import os
    path = stage / "recheck.json"
    done = json.loads(path.read_text()) if path.exists() else {}
    env = dict(os.environ, MPLBACKEND="Agg")
    if (stage / "selection.json").exists():     # a module stage: its survivors, its (refreshed) tests by default
        if __package__:
            from tools.mutation_stage import DESELECT, selection
        else:
            from mutation_stage import DESELECT, selection
        names = timeouts(stage) if timeouts_limit_s else [s.split()[0] for s in module_counts(stage)[1]]
        src = json.loads((stage / "selection.json").read_text())["source"]
        if timeouts_limit_s:    # mutmut's own verdict without its CPU limit: the stage's tests as mutmut ran them
            tests = tests or [t for t in json.loads((stage / "selection.json").read_text())["tests"]
                              if (stage / "mutants" / t).exists()]
        else:
            tests = tests or selection(src.removeprefix("hertz_head_drop/"))["tests"]   # test_mut_ files added since
            root = Path(__file__).resolve().parents[1]
            for t in tests:     # tests written after the run for its survivors: the checkout's current files
                if (root / t).exists():
                    shutil.copy2(root / t, stage / "mutants" / t)
        # the tests mutmut deselected there (a checkout script run by path; a stage has none)
        tests = tests + [a for t in DESELECT.get(src.removeprefix("hertz_head_drop/"), ()) for a in ("--deselect", t)]
    else:
        names = _survivors(stage, offset)
    _baseline(stage, tests, env)
    names = [k for k in names if not (only and only not in k)]
    if one_process and not timeouts_limit_s:
        return _recheck_here(stage, names, tests, done, path)
    for k in names:
        if done.get(k) in RECHECK_FINAL:    # a survivor is re-checked: new tests may kill it
            continue
        r = _pytest_in_stage(stage, tests, env, k, timeouts_limit_s)
        done[k] = "timeout" if r is None else _verdict(r.returncode)
        print(done[k], k, flush=True)
        tmp = path.with_suffix(".tmp")
        tmp.write_text(json.dumps(done, indent=1, sort_keys=True))
        tmp.replace(path)
    return done


def _pytest_in_stage(stage: Path, tests: list[str], env: dict, mutant: str, limit_s: float | None = None):
    """pytest on ``tests`` in a fresh process in the stage with ``mutant`` active ("" for none): the
    CompletedProcess, or None when it ran past ``limit_s`` seconds of wall time."""
    import subprocess
    try:
        return subprocess.run([sys.executable, "-m", "pytest", "-x", "-q", "-p", "no:cacheprovider", "-p", "no:xdist",
                               *tests], cwd=stage / "mutants", env=dict(env, MUTANT_UNDER_TEST=mutant),
                              capture_output=True, text=True, timeout=limit_s)
    except subprocess.TimeoutExpired:
        return None


def _verdict(rc: int) -> str:
    return "killed" if rc == 1 else ("survived" if rc == 0 else f"exit {rc}")


def _baseline(stage: Path, tests: list[str], env: dict) -> None:
    """The tests must pass on the stage's unmutated code (MUTANT_UNDER_TEST empty), or every "killed"
    would be the tests' own failure: a test written for a fix made after the stage was copied fails
    there (found 2026-12-18: 27 OpenSim mutants "killed" by a PyBullet test of a later fix)."""
    r = _pytest_in_stage(stage, tests, env, "")
    if r.returncode != 0:
        last = (r.stdout.strip().splitlines() or ["?"])[-1]
        raise SystemExit(f"mutation_score: the tests fail on the stage's unmutated code ({last}); re-stage the "
                         f"module or pass --tests that hold for it")


def _recheck_here(stage: Path, names: list[str], tests: list[str], done: dict, path: Path) -> dict:
    """recheck in this one process (``--one-process``): mutmut's trampoline reads MUTANT_UNDER_TEST
    at every call, so one pytest session per mutant needs no new interpreter. Only for stages
    without module caches (a module stage drops its lru_cache lines; mutation_stage.uncached)."""
    import contextlib
    import io
    import os
    import pytest
    os.chdir(stage / "mutants")
    for k in names:
        if done.get(k) in RECHECK_FINAL:
            continue
        os.environ["MUTANT_UNDER_TEST"] = k
        with contextlib.redirect_stdout(io.StringIO()), contextlib.redirect_stderr(io.StringIO()):
            # pythonpath: the stage's mutated package first (pytest puts it on the path, not this code)
            rc = pytest.main(["-x", "-q", "-p", "no:cacheprovider", "-p", "no:xdist", "-o",
                              f"pythonpath={stage / 'mutants'}", *tests])
        done[k] = _verdict(rc)
        print(done[k], k, flush=True)
        path.write_text(json.dumps(done, indent=1, sort_keys=True))
    return done


def score(stage: Path, offset: int) -> str:
    from mutmut.stats import status_by_exit_code
    codes = all_mutants(stage)
    path = stage / "recheck.json"
    fresh = json.loads(path.read_text()) if path.exists() else {}
    rows = collections.defaultdict(collections.Counter)
    survivors = []
    equivalent, stale, unlocked = equivalents_here(stage)
    for k in sample(codes, offset):
        st = status_by_exit_code[codes[k]]
        st = "killed" if st in KILLED else st
        if st in ("survived", "no tests") and k in equivalent:
            st = "equivalent"
        elif st in ("survived", "no tests") and fresh.get(k) == "killed":
            st = "killed"
            rows[_module(k)]["killed in a fresh process"] += 1
        rows[_module(k)][st] += 1
        if st in ("survived", "no tests", "suspicious"):
            survivors.append(f"{k}  ({st})")
    lines = ["| module | rate | sampled | killed | of which in a fresh process | equivalent | survived | no tests | "
             "not run | score |", "|---|---|---|---|---|---|---|---|---|---|"]
    tot = collections.Counter()
    for mod, c in sorted(rows.items()):
        tot.update(c)
        lines.append(_row(f"`{mod}`", f"1/{RATE[mod]}", c))
    lines.append(_row("all", "", tot))
    return ("\n".join(lines) + "\n\nsurvivors:\n" + "\n".join(survivors) + _equivalence_notes(stale, unlocked))


def _equivalence_notes(stale: list[str], unlocked: list[str]) -> str:
    out = ""
    if stale:
        out += ("\n\nstale equivalents (their function changed since they were read; counted by their verdict "
                "until re-read and locked):\n" + "\n".join(stale))
    if unlocked:
        out += f"\n\n{len(unlocked)} equivalents of functions not in the lock (taken as listed)"
    return out


def _row(name, rate, c) -> str:
    live = c["killed"] + c["survived"] + c["no tests"] + c["suspicious"]
    pct = 100.0 * c["killed"] / live if live else float("nan")
    n = sum(v for k, v in c.items() if k != "killed in a fresh process")
    return (f"| {name} | {rate} | {n} | {c['killed']} | {c['killed in a fresh process']} | {c['equivalent']} | "
            f"{c['survived'] + c['suspicious']} | {c['no tests']} | {c['not checked']} | **{pct:.1f} %** |")


def module_counts(stage: Path) -> tuple[collections.Counter, list[str]]:
    """One module stage (``mutation_stage.py --set extended``): the status count of the mutants run
    (a ``--every`` sample if ``run.json`` says so) and the surviving names, equivalents left out."""
    codes = all_mutants(stage)
    run = json.loads((stage / "run.json").read_text()) if (stage / "run.json").exists() else {}
    names = sample(codes, run.get("offset", 0), run.get("every", 1))
    fresh = json.loads((stage / "recheck.json").read_text()) if (stage / "recheck.json").exists() else {}
    c, survivors = collections.Counter(), []
    equivalent, stale, _ = equivalents_here(stage)
    for k in names:
        st = STATUS.get(codes[k], "suspicious")
        if st == "timeout":      # mutmut's CPU limit; only a fresh re-check (recheck --timeouts) tells a hang
            if fresh.get(k) == "survived":      # ... from a test set-up the limit did not allow for
                st = "survived"
            elif fresh.get(k) not in ("killed", "timeout"):
                c["timeouts not re-checked"] += 1
        st = "killed" if st in KILLED else st
        if st in ("survived", "no tests") and k in equivalent:
            st = "equivalent"
        elif st in ("survived", "no tests") and fresh.get(k) == "killed":
            st = "killed"
            c["killed in a fresh process"] += 1
        c[st] += 1
        if st in ("survived", "no tests", "suspicious"):
            survivors.append(f"{k}  ({st}{'; a stale equivalent' if k in stale else ''})")
            c["stale equivalents"] += k in stale
    c["all"] = len(codes)
    return c, survivors


def _diff(stage: Path, name: str) -> str:
    """The mutant's changed lines (``mutmut show`` in the stage)."""
    import subprocess
    r = subprocess.run([str(Path(sys.executable).with_name("mutmut")), "show", name], cwd=stage,
                       capture_output=True, text=True)
    return "\n".join(ln for ln in r.stdout.splitlines() if ln[:1] in ("-", "+") and not ln.startswith(("---", "+++")))


def show_survivors(stage: Path) -> str:
    """Each surviving mutant of a module stage with its changed lines (``mutmut show``), to classify them."""
    return "\n".join(f"== {s}\n" + _diff(stage, s.split()[0]) for s in module_counts(stage)[1])


def show_equivalents(stage: Path) -> str:
    """Each listed equivalent generated in the stage, with its state (holds, stale, unlocked), its reason
    and its changed lines: what to read before ``lock``."""
    ok, stale, unlocked = equivalents_here(stage)
    out = []
    for name in sorted(ok | set(stale)):
        state = "stale" if name in stale else ("unlocked" if name in unlocked else "holds")
        out.append(f"== {name}  ({state}): {EQUIVALENT[name]}\n" + _diff(stage, name))
    return "\n".join(out)


def _stages(where: Path) -> list[Path]:
    return [where] if (where / "mutants").is_dir() else sorted(p.parent for p in where.glob("*/mutants"))


def modules_table(dest: Path) -> tuple[str, float]:
    """The per-module table of the module stages under ``dest`` (Markdown) and the worst score (%)."""
    lines = ["| module | mutants | sample | run | killed | of which in a fresh process | of which timeouts not re-checked | "
             "equivalent | survived (not equivalent) | no tests | not run | score | wall time |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    worst, tail = 100.0, []
    for st in sorted(p.parent for p in Path(dest).glob("*/selection.json")):
        c, surv = module_counts(st)
        run = json.loads((st / "run.json").read_text()) if (st / "run.json").exists() else {}
        live = c["killed"] + c["survived"] + c["no tests"] + c["suspicious"]
        pct = 100.0 * c["killed"] / live if live else float("nan")
        worst = min(worst, pct) if live else worst
        n = sum(v for k, v in c.items() if k not in ("all", "killed in a fresh process", "timeouts not re-checked"))
        wall = f"{run['wall_s'] / 60:.1f} min" if "wall_s" in run else "?"
        every = run.get("every", 1)
        lines.append(f"| `{st.name}` | {c['all']} | {'all' if every == 1 else f'1/{every}'} | {n - c['not checked']} | {c['killed']} | {c['killed in a fresh process']} | "
                     f"{c['timeouts not re-checked']} | {c['equivalent']} | {c['survived'] + c['suspicious']} | {c['no tests']} | {c['not checked']} | **{pct:.1f} %** | {wall} |")
        tail += surv
    return "\n".join(lines) + "\n\nsurvivors:\n" + "\n".join(tail), worst


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0], allow_abbrev=False)
    ap.add_argument("what", choices=("names", "recheck", "score", "modules", "survivors", "equivalents", "lock"),
                    help="modules: the table of the module stages under --stage (mutation_stage.py --set extended); "
                         "survivors: a module stage's surviving mutants with their diffs; equivalents: the listed "
                         "equivalents in the stage with their diffs and whether they still hold; lock: record the "
                         "stage's (or the module stages under it) function hashes for its equivalents, after reading them")
    ap.add_argument("--tests", nargs="+", default=[], help="recheck: the test files to run (paths in the stage)")
    ap.add_argument("--only", help="recheck: only mutants whose name contains this")
    ap.add_argument("--one-process", action="store_true", help="recheck a module stage in this one process "
                    "(one pytest session per mutant; much faster on a loaded machine)")
    ap.add_argument("--timeouts", type=float, metavar="LIMIT_S", help="recheck a module stage's timeouts instead, "
                    "each in a fresh process stopped after LIMIT_S seconds of wall time")
    ap.add_argument("--offset", type=int, default=0, help="which residue of the sample rate (default 0)")
    ap.add_argument("--stage", type=Path, default=Path("."), help="the stage directory (default: here)")
    a = ap.parse_args(argv)
    if a.what == "modules":
        if not list(a.stage.glob("*/selection.json")):
            print(f"mutation_score: no module stages in {a.stage.resolve()}; run tools/mutation_stage.py "
                  f"{a.stage} --set extended first", file=sys.stderr)
            return 2
        table, worst = modules_table(a.stage)
        print(table)
        return 0
    if a.what == "lock":
        stages = _stages(a.stage)
        if not stages:
            print(f"mutation_score: no stage at {a.stage.resolve()} (no mutants/ in it or under it)", file=sys.stderr)
            return 2
        n = len(lock(stages))
        print(f"mutation_score: {LOCK.name} holds {n} functions' hashes (from {len(stages)} stages)")
        return 0
    if not (a.stage / "mutants").is_dir():
        print(f"mutation_score: no mutants/ in {a.stage.resolve()}; run mutmut once in the stage first", file=sys.stderr)
        return 2
    if a.what == "survivors":
        print(show_survivors(a.stage))
    elif a.what == "equivalents":
        print(show_equivalents(a.stage))
    elif a.what == "names":
        print("\n".join(sample(all_mutants(a.stage), a.offset)))
    elif a.what == "recheck":
        if not a.tests and not (a.stage / "selection.json").exists():
            print("mutation_score: recheck needs --tests FILE...", file=sys.stderr)
            return 2
        recheck(a.stage.resolve(), a.offset, a.tests, a.only, a.one_process, a.timeouts)
    else:
        print(score(a.stage, a.offset))
    return 0


if __name__ == "__main__":
    sys.exit(main())
