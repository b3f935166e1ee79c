"""Report section "Engine calibration targets (measured)": each engine's own benchmark of its
calibration against its targets (the backend's ``targets()``, one worker job per engine; not in
``--quick``); ``targets_<engine>.csv``."""
from __future__ import annotations

from hertz_head_drop import engines as engine_registry
from hertz_head_drop import io
from hertz_head_drop.compare.report import md_table
from hertz_head_drop.compare.sections import Section


def target_backends(engine_list, quick: bool) -> list[str]:
    """The run's engines that offer calibration targets (none in a quick run)."""
    if quick:
        return []
    return [b.name for b in (engine_registry.backend(n) for n in engine_list if n in engine_registry.REGISTRY)
            if b.offers("targets")]


def targets_job(backend_name):
    return engine_registry.backend(backend_name).targets()


def jobs(spec) -> list:
    return [(f"targets:{b}", targets_job, (b,)) for b in target_backends(spec.engines, spec.quick)]


def run(ctx) -> str:
    md = []
    for b in target_backends(ctx.engines, ctx.quick):
        r = ctx.collect(f"targets:{b}")
        if r is not None:  # each block a paragraph or a table
            for fname, df in r.csv.items():
                io.write_csv(ctx.out / fname, df)
            md += [x for blk in r.blocks for x in ((blk if isinstance(blk, str) else md_table(blk)), "")]
    return "\n".join(md)


def markdown(ctx) -> list[str]:
    md = ctx.get("calibration_targets")
    return ["## Engine calibration targets (measured)", "", md, ""] if md else []


SECTION = Section("calibration_targets", "Engine calibration targets (measured)", ("targets_*.csv",), report_order=30,
                  run_order=80, run=run, jobs=jobs, markdown=markdown, job_cost_s=6.0)
