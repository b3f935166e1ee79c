"""Every bad input the suite is known to refuse, and the error it gives.

    hertz-head-drop bad-inputs                # print the table (Markdown); = python compare/bad_inputs.py

Each case is run for real: an API call that must raise the named exception, or a
command-line tool (called in-process) that must exit with the named code. The table in
docs/commands.md is this module's output, written there by the developer tool
``python tools/docs_tables.py bad-inputs`` (nothing shipped writes a documentation file);
tests/test_bad_inputs.py holds the expected message of every case, written by hand, and checks
both the messages the code gives and the documented table against it (so a wrong message is
not simply written back into the docs), and that each command writes exactly one line to stderr.
"""
from __future__ import annotations

import sys

# the cases and the table, also reachable as compare.bad_inputs' names (tests and tools/docs_tables.py)
from hertz_head_drop.compare.bad_input_cases import CASES, END, START, Case, _clean, doc_block, run_case, table  # noqa: F401


def main(argv=None) -> int:
    import argparse
    ap = argparse.ArgumentParser(description=__doc__, allow_abbrev=False,
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.parse_args(argv)
    print(table())
    return 0


if __name__ == "__main__":
    from hertz_head_drop import io
    sys.exit(io.run_command(main))  # Ctrl-C: one line, exit 130
