"""Stage the package for mutmut and print (or run) the commands that mutation-test a module set.

    python tools/mutation_stage.py /tmp/hhd-mut                         # the core set (issue 19), one stage
    python tools/mutation_stage.py /tmp/hhd-mut --set extended          # issue 27: one stage per module
    python tools/mutation_stage.py /tmp/hhd-mut --modules engines/hertz/fast.py --run   # stage and run it
    python tools/mutation_stage.py /tmp/hhd-mut --set extended --run --every 10        # a 1/10 sample (CI)

mutmut names a mutant after the file's path, while the tests import the package as
``hertz_head_drop.*`` (pyproject maps the checkout's folders into it). A stage is therefore
the wheel's layout: ``hertz_head_drop/{engines,scenes,...}`` plus ``tests/`` and a
``pyproject.toml`` that holds only the mutmut configuration. Source files are never changed.

Core set (issue 19; ``--set core``, the default): the Hertz engine, the metrics, the MuJoCo and
PyBullet calibration and check_model's grading, in one stage sampled by ``tools/mutation_score.py``.

Extended set (issue 27; ``--set extended``, or ``--modules a.py,b.py``): the modules in
``MODULES``, each in its own stage ``DEST/<module>`` with only the tests that reach it, so that
one module's run is affordable on a shared 2-core machine and its wall time is its own.
``--run`` runs them one after the other (``nice -n 19 mutmut run --max-children 2``), records
each wall time in ``DEST/<module>/run.json`` and prints the table of
``tools/mutation_score.py modules``; ``--every N --offset I`` runs every N-th mutant only.
``--set all`` is both. mutmut runs, per mutant, only the selected tests that reach the
mutated function. Not run by ``.ci/run`` (too slow); the scores are in docs/development.md.
"""
from __future__ import annotations

import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = ("scenes", "engines", "calibration", "compare", "data")     # mapped into hertz_head_drop (pyproject)
# the core set (issue 19), at the modules the code moved to in issue 24's splits: the MuJoCo fit
# (fit.py plus its timestep search), the PyBullet calibration (fit, speed law, restitution, schedules,
# tune) and check_model's grading (Checker._grade in check_stages, _tolerances in check_grade)
SOURCES = ("hertz_head_drop/engines/hertz/reference.py", "hertz_head_drop/engines/metrics.py",
           "hertz_head_drop/engines/mujoco/fit.py", "hertz_head_drop/engines/mujoco/timestep_search.py",
           "hertz_head_drop/engines/pybullet/fit.py", "hertz_head_drop/engines/pybullet/speed_law.py",
           "hertz_head_drop/engines/pybullet/restitution.py", "hertz_head_drop/engines/pybullet/scheduled.py",
           "hertz_head_drop/engines/pybullet/tune.py",
           "hertz_head_drop/compare/check_stages.py", "hertz_head_drop/compare/check_grade.py")
# mutants actually run: whole modules, except check_model where only the grading is core
MUTANTS = ("hertz_head_drop.engines.hertz.reference.*", "hertz_head_drop.engines.metrics.*",
           "hertz_head_drop.engines.mujoco.fit.*", "hertz_head_drop.engines.mujoco.timestep_search.*",
           "hertz_head_drop.engines.pybullet.fit.*", "hertz_head_drop.engines.pybullet.speed_law.*",
           "hertz_head_drop.engines.pybullet.restitution.*", "hertz_head_drop.engines.pybullet.scheduled.*",
           "hertz_head_drop.engines.pybullet.tune.*",
           "hertz_head_drop.compare.check_stages.xǁCheckerǁ_grade__mutmut_*",
           "hertz_head_drop.compare.check_grade.x__tolerances__mutmut_*")
TESTS = ("tests/test_hertz.py", "tests/test_metrics.py", "tests/test_claims_reference.py",
         "tests/test_claims_engines.py", "tests/test_claims_check_model.py", "tests/test_mujoco.py",
         "tests/test_pybullet.py", "tests/test_check_model.py", "tests/test_claims_paper.py",
         "tests/test_calibration_records.py", "tests/test_reference_edges.py", "tests/test_check_model_grade.py",
         "tests/test_fit_pybullet_mutants.py", "tests/test_fit_mujoco_mutants.py", "tests/test_dissipation.py",
         # the split PyBullet modules' constant-alpha paths and their 2026-12-18 survivors
         "tests/test_pybullet_alpha_mode.py", "tests/test_pybullet_calibration_mutants.py")
PYTEST_ARGS = ["-q", "-p", "no:cacheprovider", "-p", "no:xdist"]

# Extended set (issue 27): checkout path -> (functions mutated, or None for the whole module; the tests that
# reach it). Function patterns are mutmut's: x_NAME for a function, xǁCLASSǁNAME for a method. A test file
# tests/test_mut_<module stem>.py (or test_mut_<folder>_<stem>.py), written for that module's survivors,
# joins its selection when it exists.
MODULES: dict[str, tuple[tuple[str, ...] | None, tuple[str, ...]]] = {
    "engines/hertz/fast.py": (None, ("tests/test_oracles_fast_hertz.py", "tests/test_fast_hertz.py")),
    "engines/hertz/dissipative.py": (None, ("tests/test_dissipation.py", "tests/test_oracles_damped.py")),
    # grading and the Hertz reference (not check_protocol's engine wiring nor the report's text lines)
    "compare/protocols.py": (("x__uniform", "x__time_at_or_above", "x__rule", "x_grade_pulse", "x_hertz_trace",
                              "x_hertz_reference", "x_verdict_word"),
                             ("tests/test_oracles_protocols.py", "tests/test_protocols.py", "tests/test_issue25b.py",
                              "tests/test_protocols_offaxis.py")),
    # every rule and number (not list_text, the --protocol list text)
    "calibration/protocols.py": (("x__f", "xǁProtocolǁ", "x_infant_corridor", "x_load", "x_get", "x__v0",
                                  "x_hertz_peak_g", "x_k_for_peak", "x_hertz_time_at_or_above_ms",
                                  "x_duration_rule_reach", "x_corridor_middle_k"),
                                 ("tests/test_oracles_protocols.py", "tests/test_protocols.py", "tests/test_issue25b.py")),
    # (not test_derived_data.py: it reads data/ by the checkout's path, which a stage does not have)
    "calibration/paper_model.py": (None, ("tests/test_paper_model.py", "tests/test_claims_paper.py")),
    "calibration/params_file.py": (None, ("tests/test_params_file.py", "tests/test_oracles_params_warnings.py")),
    # the draws and the study's numbers and corridor tests (not the figure nor the report's text)
    "compare/population.py": (("x_draws", "x__test_corridors", "x_study"),
                              ("tests/test_population.py", "tests/test_oracles_studies.py")),
    # the sweep's population draws only (its runners and CLI are process plumbing, tested elsewhere)
    # test_mut_sweep.py was written for these draws when they were in compare/sweep.py (before issue 24)
    "compare/sweep_population.py": (("x_population_arrays",), ("tests/test_oracles_studies.py", "tests/test_mut_sweep.py")),
    # the geometry (not Shape.describe, a text line)
    "engines/head_geometry.py": (("x_quat_to_mat", "x_mat_to_quat", "x_tilt_deg", "x__shape_lowest",
                                  "x__mesh_curvature", "x_radii_from_curvatures", "x_lowest_point",
                                  "x_lowest_point_body"), ("tests/test_oracles_geometry.py", "tests/test_oracles_effective_mass.py",
                                        "tests/test_model_families.py")),
    # user-model geometry and effective mass (not the file and package-path handling)
    "engines/user_model.py": (("xǁIsolatedHeadǁ", "x_impact_direction", "x_rotation_onto", "x_turn_to_site"),
                              ("tests/test_oracles_geometry.py", "tests/test_oracles_effective_mass.py",
                               "tests/test_model_families.py")),
    # --- the engines' user-model and export code (issue 27, second run) ---
    "engines/mujoco/effective_mass.py": (None, ("tests/test_oracles_effective_mass.py", "tests/test_oracles_engine_models.py",
                                                "tests/test_user_contact.py",
                                                "tests/test_eccentric_strike.py", "tests/test_third_party_models.py")),
    # the whole-model recalibration and the patch's numbers (not the XML comment's text)
    "engines/mujoco/patch.py": (("x_calibrate_for_mass", "x__dissipation", "x__patch_geoms", "x__patch_options",
                                 "x_apply_mujoco"),
                                ("tests/test_oracles_mass_rescaling.py", "tests/test_user_contact.py",
                                 "tests/test_mujoco_damped_apply.py", "tests/test_damped_patches.py",
                                 "tests/test_third_party_models.py")),
    # the record's derived fields, the scene and its re-simulation (not the default-class text)
    "engines/mujoco/export.py": (("x__status", "x_scene_xml", "x_simulate_mjcf", "x__record"),
                                 ("tests/test_oracles_export_records.py", "tests/test_mujoco_scene_template.py",
                                  "tests/test_calibration_records.py", "tests/test_mujoco.py", "tests/test_export_guard.py")),
    "engines/mujoco/equivalent_sphere.py": (None, ("tests/test_oracles_engine_models.py", "tests/test_third_party_models.py",
                                                   "tests/test_user_contact.py",
                                                   "tests/test_oracles_effective_mass.py", "tests/test_model_families.py")),
    # the head's mass, inertia and drop scene (not the body/geom selection messages)
    "engines/mujoco/isolate.py": (("x__head_contact", "x__given_mass", "x__body_mass", "x__geom_mass",
                                   "x__geom_own_inertia", "x_build_mujoco_drop", "x_simulate_mujoco"),
                                  ("tests/test_oracles_engine_inertia.py", "tests/test_user_contact.py",
                                   "tests/test_oracles_effective_mass.py",
                                   "tests/test_model_families.py", "tests/test_third_party_models.py",
                                   "tests/test_check_model_api.py")),
    # the isolated head's drop, its stiffness rule and the patch (not the client and file loading)
    "engines/pybullet/user_model.py": (("x__shapes", "x__build_head", "x__rollout_head", "x_simulate_pybullet",
                                        "x_pybullet_stiffness", "x_apply_pybullet"),
                                       ("tests/test_oracles_engine_patches.py", "tests/test_user_contact.py",
                                        "tests/test_damped_patches.py",
                                        "tests/test_model_families.py", "tests/test_pybullet_head_contact.py",
                                        "tests/test_check_model.py")),
    "engines/pybullet/export.py": (("x__engine_settings", "x__speed_law", "x__record",
                                    "x__tail"),
                                   ("tests/test_oracles_export_records.py", "tests/test_pybullet.py",
                                    "tests/test_calibration_records.py", "tests/test_pybullet_scene_template.py",
                                    "tests/test_fit_pybullet_mutants.py")),
    "engines/pybullet/export_damped.py": (None, ("tests/test_oracles_engine_exports.py", "tests/test_pybullet_alpha_mode.py", "tests/test_damped_patches.py",
                                                 "tests/test_fit_pybullet_mutants.py", "tests/test_calibration_records.py")),
    "engines/pybullet/head_urdf.py": (("x_urdf_text",), ("tests/test_oracles_export_records.py",
                                                         "tests/test_pybullet_scene_template.py", "tests/test_pybullet.py")),
    "engines/opensim/user_model.py": (("x_isolate_opensim", "x_simulate_opensim", "x_apply_opensim"),
                                      ("tests/test_oracles_engine_patches.py", "tests/test_opensim.py",
                                       "tests/test_damped_patches.py")),
    # the file's contact, its record and notes (not the model loading)
    "engines/opensim/export.py": (("x_worst_at", "x_start_note", "x_dissipation_note", "x__scenes", "x__file_contact",
                                   "x__record", "x_write_osim"),
                                  ("tests/test_oracles_engine_exports.py", "tests/test_opensim.py",
                                   "tests/test_opensim_alpha_mode.py", "tests/test_issue25.py",
                                   "tests/test_calibration_records.py")),
    # --- the report's aggregations (issue 27, second run): the numbers and counts, not the text ---
    "compare/reproduce.py": (("x_pct", "x__rows_from", "x_reproduction_table", "x_table_average_check"),
                             ("tests/test_oracles_report.py", "tests/test_claims_paper.py", "tests/test_report_sections.py",
                              "tests/test_paper_model.py")),
    "compare/sections/engines_vs_hertz.py": (("x__age_group", "x__signed_worst", "x__test_departures"),
                                             ("tests/test_oracles_report.py", "tests/test_report_sections.py")),
    "compare/sections/untuned_defaults.py": (("x_analyse", "x__signed", "x_summary"),
                                             ("tests/test_oracles_report.py", "tests/test_report_baselines.py")),
    "compare/sections/pasted_urdf.py": (("x_compute", "x__beside", "x__signed_worst"),
                                          ("tests/test_oracles_report.py", "tests/test_report_baselines.py")),
    "compare/sections/summary_table.py": (("x_summary_from_reproduction",),
                                            ("tests/test_oracles_report.py", "tests/test_report_sections.py")),
    "compare/sections/gravity_during_contact.py": (("x_peak_rows", "x_closer_counts"),
                                                   ("tests/test_oracles_report.py", "tests/test_report_sections.py")),
    "compare/sections/whole_body_falls.py": (("x_compute",), ("tests/test_whole_body_falls.py",)),
}
# tests that run a checkout script by its path (compare/drop.py ...): the stage has no such path, and the
# script would import the installed package, not the stage's mutants, so they are left out
_BY_PATH = ("tests/test_opensim.py::test_drop_params_resimulates_an_exported_file",
            "tests/test_issue25.py::test_closed_stdout_ends_the_command_quietly")
DESELECT = {"calibration/params_file.py": ("tests/test_params_file.py::test_drop_cli_resimulates_the_file",),
            "engines/opensim/user_model.py": _BY_PATH, "engines/opensim/export.py": _BY_PATH}
SETS = {"core": (), "extended": tuple(MODULES), "all": tuple(MODULES)}
ENV = {"HHD_REQUIRE_ENGINES": "mujoco,pybullet", "MPLBACKEND": "Agg"}


# mutmut 3.8 kills a mutant's test run at ceil((t + timeout_constant) * timeout_multiplier * 2) s of CPU,
# t the selected tests' recorded durations, which leave out fixture set-up; with its default constant of
# 1 s a test whose module fixture runs an export or a report (seconds of set-up, ~0 s recorded) hit the
# limit unmutated and was counted "timeout" (= killed). 60 s puts the limit at >= 360 s of CPU.
TIMEOUT_CONSTANT_S = 60.0


def _config(sources, tests) -> str:
    return (f"[tool.mutmut]\nsource_paths = {list(sources)!r}\nalso_copy = [\"hertz_head_drop\", \"tests\"]\n"
            f"pytest_add_cli_args_test_selection = {list(tests)!r}\npytest_add_cli_args = {PYTEST_ARGS!r}\n"
            f"timeout_multiplier = 3.0\ntimeout_constant = {TIMEOUT_CONSTANT_S!r}\n")


CONFIG = _config(SOURCES, TESTS)


def _copy(dest: Path) -> Path:
    dest = Path(dest)
    if dest.exists():
        shutil.rmtree(dest)
    pkg = dest / "hertz_head_drop"
    shutil.copytree(ROOT / "hertz_head_drop", pkg, ignore=shutil.ignore_patterns("__pycache__"))
    for f in FOLDERS:
        shutil.copytree(ROOT / f, pkg / f, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "tests", dest / "tests", ignore=shutil.ignore_patterns("__pycache__"))
    return dest


def stage(dest: Path) -> Path:
    """The core set's stage (issue 19)."""
    d = _copy(dest)
    (d / "pyproject.toml").write_text(CONFIG)
    return d


def module_name(path: str) -> str:
    """``engines/hertz/fast.py`` -> ``engines.hertz.fast`` (the stage's folder name too)."""
    return path[:-3].replace("/", ".")


def function_patterns(dotted: str, funcs) -> list[str]:
    """mutmut name patterns of these functions (``xǁCLASSǁ`` alone: every method of the class)."""
    return [f"{dotted}.{f}*__mutmut_*" if f.endswith("ǁ") else f"{dotted}.{f}__mutmut_*" for f in funcs]


def selection(path: str) -> dict:
    """The module's stage: its source, mutant patterns and tests (the test_mut_ file if it exists)."""
    if path not in MODULES:
        raise KeyError(f"{path!r} is not in MODULES; known: {', '.join(MODULES)}")
    funcs, tests = MODULES[path]
    dotted = "hertz_head_drop." + module_name(path)
    pats = [f"{dotted}.*"] if funcs is None else function_patterns(dotted, funcs)
    extra = [f"tests/test_mut_{Path(path).stem}.py", f"tests/test_mut_{path[:-3].replace('/', '_')}.py"]
    tests = list(tests) + [t for t in extra if (ROOT / t).exists() and t not in tests]
    return {"module": module_name(path), "source": f"hertz_head_drop/{path}", "mutants": pats, "tests": tests}


CACHE_DECORATOR = re.compile(r"^[ \t]*@(functools\.)?(lru_cache|cache)\b.*\n", re.M)


def uncached(text: str) -> str:
    """The source without its ``@lru_cache`` / ``@cache`` lines: mutmut 3.8 does not mutate a decorated
    function, and a cache filled before mutmut forks its workers would answer for the mutant. The cached
    functions here are pure (the cache is speed only), so the stage's copy computes the same values."""
    return CACHE_DECORATOR.sub("", text)


def stage_module(dest: Path, path: str, functions: list[str] | None = None) -> Path:
    """The module's stage ``dest/<module>``; ``functions`` (mutmut's x_NAME / xǁCLASSǁNAME) narrows the mutants."""
    sel = selection(path)
    if functions:
        dotted = "hertz_head_drop." + sel["module"]
        sel["mutants"] = function_patterns(dotted, functions)
    d = _copy(Path(dest) / sel["module"])
    src = d / sel["source"]
    src.write_text(uncached(src.read_text()))
    deselect = [a for t in DESELECT.get(path, ()) for a in ("--deselect", t)]
    (d / "pyproject.toml").write_text(_config([sel["source"]], sel["tests"] + deselect))
    (d / "selection.json").write_text(json.dumps(sel, indent=1))
    return d


def _mutmut(d: Path, names, log) -> int:
    cmd = ["nice", "-n", "19", str(Path(sys.executable).with_name("mutmut")), "run", "--max-children", "2", *names]
    return subprocess.run(cmd, cwd=d, env=dict(os.environ, **ENV), stdout=log, stderr=subprocess.STDOUT).returncode


def run_module(d: Path, every: int = 1, offset: int = 0) -> dict:
    """Run mutmut on the stage's mutants (every ``every``-th from ``offset``); record the wall time."""
    if __package__:
        from tools import mutation_score as ms
    else:
        import mutation_score as ms
    sel = json.loads((d / "selection.json").read_text())
    t0 = time.monotonic()
    with open(d / "mutmut.log", "ab") as log:
        if every == 1:
            rc = _mutmut(d, sel["mutants"], log)
        else:   # mutants must exist before they can be sampled: a first run makes every one (and runs one)
            seeds = [p.replace("__mutmut_*", "__mutmut_1") if p.endswith("__mutmut_*") else p[:-1] + "*__mutmut_1"
                     for p in sel["mutants"]]     # the first mutant of each function
            rc = _mutmut(d, seeds, log)
            names = ms.sample(ms.all_mutants(d), offset, every)
            rc = rc or _mutmut(d, names, log)
    rec = {"wall_s": round(time.monotonic() - t0, 1), "every": every, "offset": offset, "mutmut_exit": rc,
           "when": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()), "cores": os.cpu_count()}
    (d / "run.json").write_text(json.dumps(rec, indent=1))
    return rec


def _print_core(d: Path, score: Path, env: str) -> None:
    """The commands that run the core set's sample in its stage ``d`` (docs/development.md)."""
    quoted = " ".join(f"'{m}'" for m in MUTANTS)
    print(f"core set staged in {d}; now run:\n"
          f"  cd {d} && export {env}\n"
          f"  mutmut run --max-children 2 'hertz_head_drop.engines.metrics.x_hic__mutmut_1'   # makes every mutant\n"
          f"  mutmut run --max-children 2 $(python {score} names --offset 1)      # the sample (docs/development.md), ~15 min\n"
          f"  python {score} recheck --offset 1 --tests tests/test_fit_pybullet_mutants.py tests/test_dissipation.py\n"
          f"  python {score} score --offset 1\n"
          f"or every core mutant (hours on 2 cores):\n  mutmut run --max-children 2 {quoted}")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0], allow_abbrev=False)
    ap.add_argument("dest", type=Path, help="the stage directory (replaced)")
    ap.add_argument("--set", choices=tuple(SETS), default=None, help="core (default), extended or all")
    ap.add_argument("--modules", help="comma-separated checkout paths from MODULES, e.g. engines/hertz/fast.py")
    ap.add_argument("--functions", help="with one module: only these functions' mutants (mutmut's names: "
                                        "x_NAME, xǁCLASSǁNAME), e.g. x__table,x__nodes_for")
    ap.add_argument("--run", action="store_true", help="extended: run mutmut on each module now (niced)")
    ap.add_argument("--every", type=int, default=1, help="with --run: every N-th mutant of each module")
    ap.add_argument("--offset", type=int, default=0, help="with --every: which residue (default 0)")
    a = ap.parse_args(argv)
    if a.set and a.modules:
        ap.error("give --set or --modules, not both")
    mods = [m.strip() for m in a.modules.split(",")] if a.modules else list(SETS[a.set or "core"])
    bad = [m for m in mods if m not in MODULES]
    if bad:
        print(f"mutation_stage: {bad[0]!r} is not a staged module; use one of: {', '.join(MODULES)}", file=sys.stderr)
        return 2
    if a.functions and len(mods) != 1:
        print("mutation_stage: --functions needs exactly one module (--modules PATH)", file=sys.stderr)
        return 2
    if a.every < 1:
        print(f"mutation_stage: --every {a.every}: give a positive integer", file=sys.stderr)
        return 2
    score = ROOT / "tools" / "mutation_score.py"
    env = " ".join(f"{k}={v}" for k, v in ENV.items())
    if a.set in ("core", "all") or (a.set is None and not a.modules):
        _print_core(stage(a.dest / "core" if a.set == "all" else a.dest), score, env)
    failed = []
    for m in mods:
        d = stage_module(a.dest, m, a.functions.split(",") if a.functions else None)
        sel = json.loads((d / "selection.json").read_text())
        if a.run:
            rec = run_module(d, a.every, a.offset)
            print(f"{sel['module']}: {rec['wall_s']:.0f} s (mutmut exit {rec['mutmut_exit']})", flush=True)
            if rec["mutmut_exit"]:
                failed.append(sel["module"])
        else:
            pats = " ".join(f"'{p}'" for p in sel["mutants"])
            print(f"{sel['module']} staged in {d}; run:  cd {d} && {env} nice -n 19 mutmut run --max-children 2 {pats}")
    if mods:
        print(f"score:  python {score} modules --stage {a.dest}")
        if a.run:
            if __package__:
                from tools import mutation_score as ms
            else:
                import mutation_score as ms
            table, worst = ms.modules_table(a.dest)
            print(table)
            if failed:
                print(f"mutation_stage: mutmut failed on {', '.join(failed)} (see mutmut.log in its stage)", file=sys.stderr)
            return 0 if worst >= 90.0 and not failed else 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
