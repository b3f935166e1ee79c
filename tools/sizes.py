"""Lines per module and per function, against the limits of docs/architecture.md (rule 10).

    python tools/sizes.py             # summary, modules over 400 lines, functions over 60
    python tools/sizes.py --all       # every module
    python tools/sizes.py --markdown  # the same summary as Markdown tables (docs/architecture.md)

Counts physical lines (``wc -l``) per module, and per function from its ``def`` line to its
last line (``ast`` ``end_lineno``), nested functions and methods counted on their own as well
as inside the function that holds them. Shipped code only (the package's folders); tests and
tools are listed apart in the summary.
"""
from __future__ import annotations

import argparse
import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SHIPPED = ("hertz_head_drop", "scenes", "engines", "calibration", "compare", "data")
MODULE_LIMIT, FUNCTION_LIMIT = 400, 60


def modules(folders=SHIPPED) -> list[Path]:
    return sorted(p for f in folders for p in (ROOT / f).rglob("*.py"))


def functions(path: Path) -> list[tuple[str, int]]:
    """(qualified name, lines) of every function and method in the module."""
    out = []

    def walk(node, prefix):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef)):
                out.append((prefix + child.name, child.end_lineno - child.lineno + 1))
                walk(child, prefix + child.name + ".")
            elif isinstance(child, ast.ClassDef):
                walk(child, prefix + child.name + ".")
    walk(ast.parse(path.read_text()), "")
    return out


def path_edits(path: Path) -> int:
    """Calls that edit the import path: ``sys.path.insert/append``, ``__path__.append``, ``__import__``."""
    n = 0
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Call):
            fn = ast.unparse(node.func)
            n += fn.startswith(("sys.path.", "__path__.")) or fn == "__import__"
    return n


def measure(folders=SHIPPED) -> dict:
    mods = {str(p.relative_to(ROOT)): len(p.read_text().splitlines()) for p in modules(folders)}
    funcs = {f"{p.relative_to(ROOT)}::{n}": k for p in modules(folders) for n, k in functions(p)}
    edits = {str(p.relative_to(ROOT)): path_edits(p) for p in modules(folders + ("tests", "tools"))}
    return {"modules": mods, "functions": funcs, "path_edits": {k: v for k, v in edits.items() if v}}


def report(m: dict, markdown: bool, every: bool) -> str:
    mods, funcs = m["modules"], m["functions"]
    big = sorted(((n, k) for n, k in mods.items() if k > MODULE_LIMIT), key=lambda t: -t[1])
    long = sorted(((n, k) for n, k in funcs.items() if k > FUNCTION_LIMIT), key=lambda t: -t[1])
    sizes = sorted(funcs.values())
    summary = [
        ("shipped modules", len(mods)), ("shipped lines", sum(mods.values())),
        (f"modules over {MODULE_LIMIT} lines", len(big)), ("largest module", f"{max(mods.values())} lines"),
        ("functions and methods", len(funcs)), (f"functions over {FUNCTION_LIMIT} lines", len(long)),
        ("median function", f"{sizes[len(sizes) // 2]} lines"), ("largest function", f"{sizes[-1]} lines"),
        ("sys.path / __path__ edits, __import__ calls (whole tree)", sum(m["path_edits"].values())),
    ]
    rows_mod = sorted(mods.items(), key=lambda t: -t[1]) if every else big
    if markdown:
        lines = ["| measure | value |", "|---|---|", *[f"| {a} | {b} |" for a, b in summary], "",
                 f"| module over {MODULE_LIMIT} lines | lines |" if not every else "| module | lines |", "|---|---|",
                 *[f"| `{n}` | {k} |" for n, k in rows_mod], "",
                 f"| function over {FUNCTION_LIMIT} lines | lines |", "|---|---|",
                 *[f"| `{n}` | {k} |" for n, k in long], "",
                 "| file with sys.path / __path__ edits | edits |", "|---|---|",
                 *[f"| `{n}` | {k} |" for n, k in sorted(m["path_edits"].items())]]
        return "\n".join(lines)
    w = max(len(n) for n in list(mods) + list(funcs))
    lines = [f"{a:<40} {b}" for a, b in summary] + [""]
    lines += [f"{'module' if every else f'modules over {MODULE_LIMIT}':<{w}} lines"] + [f"{n:<{w}} {k:5d}" for n, k in rows_mod]
    lines += ["", f"{f'functions over {FUNCTION_LIMIT}':<{w}} lines"] + [f"{n:<{w}} {k:5d}" for n, k in long]
    lines += ["", "sys.path / __path__ edits"] + [f"  {n}: {k}" for n, k in sorted(m["path_edits"].items())]
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="tools/sizes.py", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--markdown", action="store_true", help="Markdown tables")
    ap.add_argument("--all", action="store_true", help="every module, not only those over the limit")
    a = ap.parse_args(argv)
    print(report(measure(), a.markdown, a.all))
    return 0


if __name__ == "__main__":
    sys.exit(main())
