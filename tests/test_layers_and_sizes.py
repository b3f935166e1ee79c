"""Rules 5 and 10 of docs/architecture.md, enforced over the whole tree: module and function
sizes, thin commands, argparse only in the command layer, and the import layering including
``tools/`` and ``tests/`` (nothing shipped imports them).

Sizes are physical lines, measured by ``tools/sizes.py`` (a function from its ``def`` to its last
line, nested functions counted on their own too)."""
from __future__ import annotations

import ast
from pathlib import Path

from tools import sizes
from tools.flag_words import COMMAND_LAYER, COMMANDS

ROOT = Path(__file__).resolve().parents[1]

COMMAND_LIMIT = 100


def _imports(path: Path) -> list[str]:
    out = []
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            out += [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            out.append(node.module)
    return out


def test_no_shipped_module_is_over_400_lines():
    m = sizes.measure()
    big = {n: k for n, k in m["modules"].items() if k > sizes.MODULE_LIMIT}
    assert not big, big


def test_no_shipped_function_is_over_60_lines():
    m = sizes.measure()
    long = {n: k for n, k in m["functions"].items() if k > sizes.FUNCTION_LIMIT}
    assert not long, long


def test_every_command_is_under_100_lines():
    long = {c: n for c in COMMANDS if (n := len((ROOT / c).read_text().splitlines())) >= COMMAND_LIMIT}
    assert not long, long


def test_only_the_command_layer_imports_argparse():
    bad = [str(p.relative_to(ROOT)) for p in sizes.modules()
           if "argparse" in _imports(p) and str(p.relative_to(ROOT)) not in COMMAND_LAYER]
    assert not bad, bad


def test_nothing_shipped_imports_the_tests_or_the_tools():
    bad = [f"{p.relative_to(ROOT)}: {m}" for p in sizes.modules() for m in _imports(p)
           if m.split(".")[0] in ("tests", "tools")]
    assert not bad, bad


def test_the_size_limits_can_fail():
    """The measure the limits rest on sees a long function and a long module (an oracle for the
    counter: a hand-written source of known size)."""
    import tempfile
    body = "def f():\n" + "    x = 1\n" * 70 + "    return x\n\n\nclass C:\n    def g(self):\n        return 2\n"
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "m.py"
        p.write_text(body)
        assert dict(sizes.functions(p)) == {"f": 72, "C.g": 2}
        assert len(p.read_text().splitlines()) == 77


def test_no_library_message_words_a_flag():
    """Rule 5: only the command layer words a fix as a ``--flag``; the library names the API
    keyword (``pass mass_kg=KG``) and a command rewords it (hertz_head_drop/flags.py). A flag
    after a command name (``re-export with: python calibration/export.py --engine X``) is part
    of a command line the user is told to run and is not counted (tools/flag_words.py)."""
    from tools.flag_words import survey
    assert survey(COMMAND_LAYER) == {}


def test_the_survey_counts_a_flagged_fix_and_not_a_command_line(tmp_path, monkeypatch):
    """tools/flag_words.py can fail: a fix worded as a flag counts; the same flag after a command
    name counts only once a sentence break separates them."""
    from tools import flag_words
    assert flag_words.message_flags("check the mass, or pass --mass KG") == ["--mass"]
    assert flag_words.message_flags("re-export with: python calibration/export.py --engine mujoco") == []
    assert flag_words.message_flags("run `hertz-head-drop check-model --body head`") == []
    assert flag_words.message_flags("a `run-all --quick` run") == []
    assert flag_words.message_flags("`run_all.py` full (2 workers) / `--quick`") == ["--quick"]
    assert flag_words.message_flags("see export.py; then pass --force to overwrite") == ["--force"]
