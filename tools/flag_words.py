"""Where library code words a message as a command-line ``--flag`` (rule 5 of docs/architecture.md).

    python tools/flag_words.py          # file: count and the flags, outside the command layer

A string constant (docstrings and comments aside) counts when it contains a ``--flag`` and a
space (a message, not an argv token such as ``"--porcelain"``)."""
from __future__ import annotations

import ast
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ("hertz_head_drop", "scenes", "engines", "calibration", "compare")
# the command layer: each command module (parse, one API call, print), the console entry, the shared
# command-line options and the API-keyword -> flag table (hertz_head_drop/flags.py)
COMMANDS = ("compare/drop.py", "compare/run_all.py", "compare/check_model.py", "compare/sweep.py",
            "compare/bench.py", "compare/bad_inputs.py", "calibration/export.py", "hertz_head_drop/cli.py")
# ... the bad-inputs command's case table (the exact command lines it runs), and the two helpers that
# take only the parsed command line: the shared --restitution options (declared with their help text,
# then checked) and the head/surface options' scene (an argparse namespace from drop.py / export.py)
COMMAND_LAYER = COMMANDS + ("hertz_head_drop/options.py", "hertz_head_drop/flags.py",
                            "compare/bad_input_cases.py", "calibration/restitution_args.py", "scenes/options.py")
FLAG = re.compile(r"(?<![\w-])--[a-z][a-z0-9-]+")
# a command name: a flag after one (with no sentence break between) is part of a command line the
# user is told to run ("re-export with: python calibration/export.py --engine X"), not a fix worded
# as a flag
COMMAND_NAME = re.compile(r"python\s+\S+\.py|hertz-head-drop\s+[a-z][\w-]*|\b[\w-]+\.py\b"
                          r"|(?<![\w-])(?:check-model|run-all|drop|export|sweep|bench)\b(?!-)")
SENTENCE_BREAK = re.compile(r"[;:.()]")


def in_command_line(text: str, start: int) -> bool:
    """True when the flag at ``start`` follows a command name with no ``; : . ( )`` between."""
    before = text[:start]
    ends = [m.end() for m in COMMAND_NAME.finditer(before)]
    return bool(ends) and not SENTENCE_BREAK.search(before[ends[-1]:])


def message_flags(text: str) -> list[str]:
    """The --flags of ``text`` that word a fix (not part of a command line)."""
    return [m.group() for m in FLAG.finditer(text) if not in_command_line(text, m.start())]


def docstring_ids(tree) -> set[int]:
    out = set()
    for n in ast.walk(tree):
        if isinstance(n, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)) and n.body \
                and isinstance(n.body[0], ast.Expr) and isinstance(n.body[0].value, ast.Constant):
            out.add(id(n.body[0].value))
    return out


def flag_words(path: Path) -> list[tuple[int, str]]:
    """(line, text) of every message constant of ``path`` that names a --flag."""
    tree = ast.parse(path.read_text(), str(path))
    docs = docstring_ids(tree)
    return [(n.lineno, n.value) for n in ast.walk(tree)
            if isinstance(n, ast.Constant) and isinstance(n.value, str) and id(n) not in docs
            and message_flags(n.value) and " " in n.value.strip()]


def survey(command_layer) -> dict[str, list[tuple[int, str]]]:
    out = {}
    for d in SHIPPED:
        for p in sorted((ROOT / d).rglob("*.py")):
            rel = str(p.relative_to(ROOT))
            if rel in command_layer:
                continue
            found = flag_words(p)
            if found:
                out[rel] = found
    return out


if __name__ == "__main__":
    s = survey(COMMAND_LAYER)
    for f, items in sorted(s.items(), key=lambda t: -len(t[1])):
        print(f"{len(items):3d} {f}: {sorted({m for _, t in items for m in message_flags(t)})}")
    print(sum(map(len, s.values())), "constants in", len(s), "modules")
