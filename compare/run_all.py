"""Run everything available and write the results.

    python compare/run_all.py [--out DIR] [--quick] [--engines NAME,...] [--subjects ...]
                              [--restitution E [--damping-formula F]] [--verbose]

Writes (atomically) ``summary.csv`` (tidy: case, engine, metric, value, reference,
reference_kind, diff_pct; an impact direction other than all is in reference_kind, as in
"test (Table 13, vertex)"), ``reproduction.csv``, ``model_building.csv``,
``engine_rows.csv`` (every engine row vs Hertz, the infant corridors of Tables 5-9 and
12-15 and Li et al.'s FE values), ``report.md``, the self-contained ``report.html``,
``figures/*.png`` and, last, ``manifest.json`` (status of every step).
Exit code 0 when every case succeeded, 1 otherwise (all other results still written).

``--restitution E`` tunes every engine to the dissipative Hunt–Crossley reference
(F = k x^1.5 (1 + alpha xdot), alpha from ``--damping-formula``) and compares it with that
reference; the paper reproduction stays elastic. Without it every output is the elastic one.
"""
from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path



from hertz_head_drop import engines, io  # noqa: E402
from hertz_head_drop.calibration.restitution_args import (add_restitution_args, check_restitution_args,  # noqa: E402
                                                          dissipation_kwargs)
from hertz_head_drop.compare.pipeline import run  # noqa: E402
from hertz_head_drop.errors import HHDError  # noqa: E402
from hertz_head_drop.scenes import SceneError, registry  # noqa: E402
from hertz_head_drop.flags import for_command_line  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="results", type=Path, help="output directory (default: results/)")
    ap.add_argument("--quick", action="store_true", help="a reduced set for a first look")
    from hertz_head_drop.compare import engine_runs
    ap.add_argument("--engines", default=None,
                    help=f"comma list (default: every run whose simulator is installed, here "
                         f"{','.join(engine_runs.available())}; valid: {','.join(engines.run_names())})")
    ap.add_argument("--subjects", default=None, help="comma list of subjects for the engine runs")
    ap.add_argument("--no-progress", action="store_true", help="no progress lines on stderr")
    add_restitution_args(ap)
    ap.add_argument("--workers", type=int, default=None,
                    help="processes for the engine steps (default: min(2, cores)); outputs do not depend on it")
    io.add_verbose_flag(ap)
    args = ap.parse_args(argv)
    io.set_verbose(args.verbose)
    engine_list = [e.strip() for e in args.engines.split(",") if e.strip()] if args.engines else None
    subjects = [x.strip() for x in args.subjects.split(",") if x.strip()] if args.subjects else None
    try:  # bad names fail here, before any work, with the valid choices
        for e in engine_list or ():
            if e not in ("hertz_eq1", *engines.run_names()):
                raise SceneError(f"unknown engine {e!r} in --engines; valid: {', '.join(engines.run_names())}")
            if e != "hertz_eq1":   # asked for by name: a missing simulator is one line, exit 2 (rule 8)
                engines.backend(e).require()
        for x in subjects or ():
            registry.canonical_subject(x)
        if args.workers is not None and args.workers < 1:
            raise SceneError(f"--workers {args.workers}; use --workers >= 1")
        check_restitution_args(args)
        out = io.check_writable(args.out)
    except HHDError as e:
        print(f"run_all: error: {for_command_line(str(e))}", file=sys.stderr)
        return 2
    diss = dissipation_kwargs(args)
    if diss:   # a published closed form gives another e than the one asked: say so, with the fix
        from hertz_head_drop.compare import engine_runs
        from hertz_head_drop.engines.hertz.dissipative import formula_note
        note = formula_note(engine_runs.select_scenarios(args.quick, subjects), diss["restitution"],
                            diss["damping_formula"], fix="--damping-formula exact")
        if note:
            print(f"run_all: warning: {note}", file=sys.stderr)
    t0 = time.perf_counter()
    import warnings
    from hertz_head_drop.engines.hertz.dissipative import DampingFormulaWarning
    with warnings.catch_warnings():   # said above in the command's words
        warnings.simplefilter("ignore", DampingFormulaWarning)
        status = run(out, wording=for_command_line, quick=args.quick, engines=engine_list, subjects=subjects, progress=not args.no_progress,
                     workers=args.workers, **dissipation_kwargs(args))
    failed = [s for s in status["steps"] if s["status"] != "ok"]
    print(f"\nresults in {out}/ ({time.perf_counter() - t0:.1f} s): report.html, report.md, summary.csv, figures/")
    if status.get("console_summary") is not None:
        print(status["console_summary"])
    for s in status.get("skipped_engines", []):
        print(f"skipped engine {s['engine']}: {s['reason']}", file=sys.stderr)
    for s in failed:
        print(f"FAILED: {s['step']}: {s.get('error', '')}", file=sys.stderr)
    return 1 if failed else 0


if __name__ == "__main__":
    from hertz_head_drop import io as _hhd_io
    sys.exit(_hhd_io.run_command(main))  # Ctrl-C: one line, exit 130
