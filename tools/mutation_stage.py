"""Stage the package for mutmut and print the command that mutation-tests the core modules.

    python tools/mutation_stage.py /tmp/hhd-mut      # then run the printed commands (~15 min for the sample)

mutmut names a mutant after the file's path, while the tests import the package as
``hertz_head_drop.*`` (pyproject maps the checkout's folders into it). The stage is therefore
the wheel's layout: ``hertz_head_drop/{engines,scenes,...}`` plus ``tests/`` and a
``pyproject.toml`` that holds only the mutmut configuration. Source files are never changed.

Core modules (issue 19): the Hertz engine, the metrics, the MuJoCo and PyBullet calibration
and check_model's grading. mutmut runs, per mutant, only the selected tests that reach the
mutated function. Not run by CI (too slow); the score is reported in docs/development.md
("Development: tests and mutation score").
"""
from __future__ import annotations

import shutil
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FOLDERS = ("scenes", "engines", "calibration", "compare", "data")     # mapped into hertz_head_drop (pyproject)
SOURCES = ("hertz_head_drop/engines/hertz/reference.py", "hertz_head_drop/engines/metrics.py",
           "hertz_head_drop/engines/mujoco/fit.py", "hertz_head_drop/engines/pybullet/fit.py",
           "hertz_head_drop/compare/check_model.py")
# mutants actually run: whole modules, except check_model where only the grading is core
MUTANTS = ("hertz_head_drop.engines.hertz.reference.*", "hertz_head_drop.engines.metrics.*",
           "hertz_head_drop.engines.mujoco.fit.*", "hertz_head_drop.engines.pybullet.fit.*",
           "hertz_head_drop.compare.check_model.xǁCheckerǁ_grade__mutmut_*",
           "hertz_head_drop.compare.check_model.x__tolerances__mutmut_*")
TESTS = ("tests/test_hertz.py", "tests/test_metrics.py", "tests/test_claims_reference.py",
         "tests/test_claims_engines.py", "tests/test_claims_check_model.py", "tests/test_mujoco.py",
         "tests/test_pybullet.py", "tests/test_check_model.py", "tests/test_claims_paper.py",
         "tests/test_calibration_records.py", "tests/test_reference_edges.py", "tests/test_check_model_grade.py",
         "tests/test_fit_pybullet_mutants.py", "tests/test_fit_mujoco_mutants.py", "tests/test_dissipation.py")
CONFIG = f"""[tool.mutmut]
source_paths = {list(SOURCES)!r}
also_copy = ["hertz_head_drop", "tests"]
pytest_add_cli_args_test_selection = {list(TESTS)!r}
pytest_add_cli_args = ["-q", "-p", "no:cacheprovider", "-p", "no:xdist"]
timeout_multiplier = 3.0
"""


def stage(dest: Path) -> Path:
    dest = Path(dest)
    if dest.exists():
        shutil.rmtree(dest)
    pkg = dest / "hertz_head_drop"
    shutil.copytree(ROOT / "hertz_head_drop", pkg, ignore=shutil.ignore_patterns("__pycache__"))
    for f in FOLDERS:
        shutil.copytree(ROOT / f, pkg / f, ignore=shutil.ignore_patterns("__pycache__"))
    shutil.copytree(ROOT / "tests", dest / "tests", ignore=shutil.ignore_patterns("__pycache__"))
    (dest / "pyproject.toml").write_text(CONFIG)
    return dest


def main(argv=None) -> int:
    argv = list(sys.argv[1:] if argv is None else argv)
    if len(argv) != 1:
        print("usage: python tools/mutation_stage.py DEST_DIR", file=sys.stderr)
        return 2
    d = stage(Path(argv[0]))
    quoted = " ".join(f"'{m}'" for m in MUTANTS)
    env = "HHD_REQUIRE_ENGINES=mujoco,pybullet MPLBACKEND=Agg"
    score = ROOT / "tools" / "mutation_score.py"
    print(f"staged in {d}; now run:\n"
          f"  cd {d} && export {env}\n"
          f"  mutmut run --max-children 2 'hertz_head_drop.engines.metrics.x_hic__mutmut_1'   # makes every mutant\n"
          f"  mutmut run --max-children 2 $(python {score} names --offset 1)      # the sample (docs/development.md), ~15 min\n"
          f"  python {score} recheck --offset 1 --tests tests/test_fit_pybullet_mutants.py tests/test_dissipation.py\n"
          f"  python {score} score --offset 1\n"
          f"or every core mutant (hours on 2 cores):\n  mutmut run --max-children 2 {quoted}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
