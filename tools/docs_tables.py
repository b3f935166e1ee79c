"""Developer tool: write the generated tables into the documentation (never shipped: nothing
in the installed package writes a documentation file).

    python tools/docs_tables.py bad-inputs            # docs/commands.md, between the bad-inputs markers
    python tools/docs_tables.py bench [BENCH_JSON]    # docs/results.md, from a bench record
                                                      # (default results/bench/bench.json of hertz-head-drop bench)

tests/test_bad_inputs.py checks the bad-inputs table against the messages written in the test,
so a changed message must be changed there too.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
COMMANDS_DOC = ROOT / "docs" / "commands.md"
RESULTS_DOC = ROOT / "docs" / "results.md"
BENCH_MARKERS = ("<!-- bench:start -->", "<!-- bench:end -->")


def replace_block(path: Path, start: str, end: str, table: str) -> None:
    """Put ``table`` between the markers ``start`` and ``end`` of ``path``."""
    text = path.read_text()
    if start not in text or end not in text:
        raise SystemExit(f"docs_tables: {path} has no {start} ... {end} markers")
    head, rest = text.split(start, 1)
    path.write_text(head + start + "\n" + table + "\n" + end + rest.split(end, 1)[1])


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(prog="tools/docs_tables.py", description=__doc__,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="table", required=True)
    sub.add_parser("bad-inputs", help="the bad-input table into docs/commands.md")
    b = sub.add_parser("bench", help="the benchmark table into docs/results.md")
    b.add_argument("record", nargs="?", type=Path, default=ROOT / "results" / "bench" / "bench.json")
    a = ap.parse_args(argv)
    if a.table == "bad-inputs":
        from hertz_head_drop.compare import bad_inputs
        replace_block(COMMANDS_DOC, bad_inputs.START, bad_inputs.END, bad_inputs.table())
        print(f"docs_tables: wrote the bad-input table ({len(bad_inputs.CASES)} cases) into {COMMANDS_DOC}")
    else:
        from hertz_head_drop.compare import bench
        doc = json.loads(a.record.read_text())
        if doc.get("smoke"):
            raise SystemExit(f"docs_tables: {a.record} is a --smoke run; its numbers are not the benchmark's")
        replace_block(RESULTS_DOC, *BENCH_MARKERS, bench.readme_table(doc))
        print(f"docs_tables: wrote the benchmark table from {a.record} into {RESULTS_DOC}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
