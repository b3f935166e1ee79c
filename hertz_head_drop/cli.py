"""The console command: ``hertz-head-drop SUBCOMMAND [options]``.

Each subcommand is one of the suite's tools, with the same options and output as its
script in a checkout (``hertz-head-drop drop ...`` is ``python compare/drop.py ...``):

    drop         one drop (compare/drop.py)
    run-all      everything, with the report (compare/run_all.py)
    export       tuned contact parameters for your model (calibration/export.py)
    check-model  drop-test the head of your own model (compare/check_model.py)
    sweep        a population of drops (compare/sweep.py)
    bench        the benchmark (compare/bench.py)
    bad-inputs   the bad-input table (compare/bad_inputs.py)

``hertz-head-drop SUBCOMMAND --help`` lists a tool's options.
"""
from __future__ import annotations

import importlib
import sys

COMMANDS = {  # subcommand -> module with main(argv) -> exit code
    "drop": "hertz_head_drop.compare.drop",
    "run-all": "hertz_head_drop.compare.run_all",
    "export": "hertz_head_drop.calibration.export",
    "check-model": "hertz_head_drop.compare.check_model",
    "sweep": "hertz_head_drop.compare.sweep",
    "bench": "hertz_head_drop.compare.bench",
    "bad-inputs": "hertz_head_drop.compare.bad_inputs",
}


def main(argv=None) -> int:
    """The command's exit code (a closed stdout or Ctrl-C: :func:`io.run_command`)."""
    from hertz_head_drop import io
    return io.run_command(_dispatch, list(sys.argv[1:] if argv is None else argv))


def _dispatch(argv) -> int:
    if not argv or argv[0] in ("-h", "--help"):
        print(__doc__.strip())
        return 0 if argv else 2
    if argv[0] in ("-V", "--version"):
        from hertz_head_drop import __version__
        print(f"hertz-head-drop {__version__}")
        return 0
    cmd, rest = argv[0], argv[1:]
    if cmd not in COMMANDS:
        print(f"hertz-head-drop: unknown command {cmd!r}; valid: {', '.join(COMMANDS)} "
              "(hertz-head-drop --help)", file=sys.stderr)
        return 2
    # the subcommand runs as its own program "hertz-head-drop CMD": argparse names it so in its
    # usage and error lines (prog is the basename of sys.argv[0]) and the provenance records it
    saved = sys.argv
    sys.argv = [f"hertz-head-drop {cmd}", *rest]
    try:
        return importlib.import_module(COMMANDS[cmd]).main(rest)
    finally:
        sys.argv = saved


if __name__ == "__main__":
    from hertz_head_drop import io
    sys.exit(io.run_command(main))
