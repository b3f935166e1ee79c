"""One root error class (issue 24, rule 8): every user-facing error is an HHDError, and a command
turns an HHDError into one stderr line and exit 2 while any other exception keeps its traceback."""
from __future__ import annotations

import ast
from pathlib import Path

import pytest

from hertz_head_drop import io
from hertz_head_drop.errors import HHDError

ROOT = Path(__file__).resolve().parents[1]


def test_user_facing_errors_share_the_root_and_keep_their_bases():
    from hertz_head_drop.calibration.params_file import ParamsFileError
    from hertz_head_drop.calibration.protocols import ProtocolError
    from hertz_head_drop.engines import (EngineError, EngineUnavailable, NotSupported, TimestepTooCoarseError,
                                         UnknownEngineError)
    from hertz_head_drop.engines.user_model import CheckError
    from hertz_head_drop.scenes import SceneError
    from hertz_head_drop.scenes.registry import ImplausibleHeightError
    bases = {SceneError: ValueError, ImplausibleHeightError: ValueError, ProtocolError: ValueError,
             EngineError: RuntimeError, TimestepTooCoarseError: ValueError, NotSupported: ValueError,
             EngineUnavailable: RuntimeError, CheckError: ValueError, ParamsFileError: ValueError,
             io.OutputNotWritable: OSError, UnknownEngineError: ValueError}
    for cls, builtin in bases.items():
        assert issubclass(cls, HHDError) and issubclass(cls, builtin), cls


def test_an_unknown_engine_is_a_suite_error_naming_the_engines():
    from hertz_head_drop import engines
    with pytest.raises(HHDError, match=r"unknown engine 'bullet'; available: hertz, mujoco"):
        engines.backend("bullet")
    with pytest.raises(HHDError, match=r"unknown example model 'mimi'"):
        engines.example_model("mimi")


def test_errors_module_imports_nothing_of_the_suite():
    """So that every layer can import it without a cycle."""
    tree = ast.parse((ROOT / "hertz_head_drop" / "errors.py").read_text())
    mods = [n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)] + \
           [a.name for n in ast.walk(tree) if isinstance(n, ast.Import) for a in n.names]
    assert all(m == "__future__" for m in mods), mods


def test_a_command_turns_an_hhd_error_into_one_line_and_exit_2(capsys):
    def main(argv):
        raise HHDError("value 'x' is wrong;\n  use 'y'")
    assert io.run_command(main, []) == 2
    err = capsys.readouterr().err
    assert err == "error: value 'x' is wrong; use 'y'\n"


def test_any_other_exception_is_a_bug_and_keeps_its_traceback():
    def main(argv):
        raise ZeroDivisionError("a bug")
    with pytest.raises(ZeroDivisionError):
        io.run_command(main, [])
