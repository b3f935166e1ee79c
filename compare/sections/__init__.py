"""Report sections, one module each, found by the pipeline (``compare.pipeline``).

A section module defines ``SECTION``, a :class:`Section`. The pipeline finds every one
(``pkgutil``); the run's output list (``pipeline.RUN_OUTPUTS``), the steps it runs and records
(the manifest's ``steps``, the report's *Run status*) and the report's order all come from them.
A new study is one new module here; no other file changes.

A section says:

* ``outputs``: the files it writes (fnmatch patterns relative to ``--out``);
* ``jobs(spec)``: work started on worker processes when the run starts, ``[(step, fn, args)]``
  with ``fn`` a module-level function (picklable); ``spec`` is the run's :class:`Spec`;
* ``run(ctx)``: what the main process does, in ``run_order`` (lower first): its steps through
  ``ctx.step(name, fn)`` (timed, recorded, a failure never loses the other steps) and
  ``ctx.collect(step)`` (a worker job's result, recorded as that step), its files; it returns the
  section's result, which later sections read as ``ctx.results[name]``;
* ``markdown(ctx)`` its report text, placed by ``report_order``; ``glance(ctx)`` its lines under
  *At a glance*; ``console(ctx)`` the lines run_all prints at the end; ``failed_cases(ctx)`` the cases
  that failed inside its steps (summed into the manifest's ``failed_cases``);
* ``engine``: the engine it needs (it runs when that engine is in the run and installed);
  ``elastic_only``: left out of a dissipative (``--restitution``) run;
* ``job_cost_s``: a rough wall time of one of its jobs, a scheduling hint only (the longest jobs
  start first; outputs do not depend on it).

:func:`worker_section` builds the common case, one job computed on a worker then written, from
``compute(quick)``, ``write(out, result)``, ``markdown(result)`` and ``glance(result)``.
"""
from __future__ import annotations

import importlib
import pkgutil
from dataclasses import dataclass, field
from typing import Any, Callable


def _nothing(*_args) -> list:
    return []


@dataclass(frozen=True)
class Spec:
    """What a worker job may know of the run (picklable)."""
    quick: bool = False
    engines: tuple[str, ...] = ()
    subjects: tuple[str, ...] | None = None
    progress: bool = False
    dissipation: dict = field(default_factory=dict)


@dataclass(frozen=True)
class Section:
    name: str
    title: str
    outputs: tuple[str, ...] = ()
    report_order: int | None = None      # where its text goes (None: it writes none of its own)
    run_order: int | None = None         # when the main process runs it (None: text only)
    run: Callable[[Any], Any] | None = None
    jobs: Callable[[Spec], list] = _nothing
    markdown: Callable[[Any], list[str]] = _nothing
    glance: Callable[[Any], list[str]] = _nothing
    console: Callable[[Any], list[str]] = _nothing
    failed_cases: Callable[[Any], int] = lambda ctx: 0   # cases that failed inside its steps (the manifest's count)
    engine: str = ""                     # the engine the section needs in the run (its backend must be available)
    elastic_only: bool = False
    job_cost_s: float = 0.0

    def available(self, engine_list, dissipative: bool = False) -> bool:
        if dissipative and self.elastic_only:
            return False
        if not self.engine:
            return True
        from hertz_head_drop import engines
        return self.engine in engine_list and engines.backend(self.engine).available()


def worker_section(name: str, title: str, outputs: tuple[str, ...], compute: Callable[[bool], Any],
                   write: Callable[[Any, Any], None], markdown: Callable[[Any], list[str]],
                   glance: Callable[[Any], list[str]], *, report_order: int, run_order: int, engine: str = "",
                   job_cost_s: float = 0.0) -> Section:
    """A section computed by one worker job (step ``section:<name>``) and written by the main
    process (step ``write:<name>``, so the manifest lists its files); its text only when both
    succeeded."""
    job = f"section:{name}"

    def run(ctx):
        res = ctx.collect(job)
        if res is None or ctx.step(f"write:{name}", lambda: write(ctx.out, res) or True) is None:
            return None
        return res

    def text(of):
        return lambda ctx: of(ctx.results[name]) if ctx.results.get(name) is not None else []
    return Section(name, title, outputs, report_order=report_order, run_order=run_order, run=run,
                   jobs=lambda spec: [(job, compute, (spec.quick,))], markdown=text(markdown), glance=text(glance),
                   engine=engine, elastic_only=True, job_cost_s=job_cost_s)


def by_name(name: str) -> Section:
    return next(s for s in sections() if s.name == name)


def sections() -> list[Section]:
    """Every section module of this package, in module-name order."""
    out = []
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name):
        mod = importlib.import_module(f"{__name__}.{info.name}")
        if isinstance(getattr(mod, "SECTION", None), Section):
            out.append(mod.SECTION)
    return out


def in_run_order(secs) -> list[Section]:
    return sorted((s for s in secs if s.run is not None), key=lambda s: s.run_order)


def in_report_order(secs) -> list[Section]:
    return sorted((s for s in secs if s.report_order is not None), key=lambda s: s.report_order)
