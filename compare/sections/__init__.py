"""Report sections, one module each, found by the pipeline (``compare.pipeline``).

A section module defines ``SECTION``, a :class:`Section`: its name, the files it writes (fnmatch
patterns relative to ``--out``, added to the run's output list), ``compute(quick)`` returning a
picklable result (run on a worker process beside the engines; it writes nothing),
``write(out, result)`` (its files, written by the main process so the manifest lists them),
``markdown(result)`` (its report section) and ``glance(result)`` (its lines under *At a glance*).
``engine`` names the engine it needs: it runs when that engine is in the run and installed.
A new section is one new module here; no other file changes. (The report's older sections still
live in ``compare.pipeline.build_markdown``; they move here one by one.)
"""
from __future__ import annotations

import importlib
import pkgutil
from dataclasses import dataclass
from typing import Any, Callable


@dataclass(frozen=True)
class Section:
    name: str
    title: str
    outputs: tuple[str, ...]
    compute: Callable[[bool], Any]
    write: Callable[[Any, Any], None]
    markdown: Callable[[Any], list[str]]
    glance: Callable[[Any], list[str]]
    engine: str = ""            # the engine the section needs in the run (its backend must be available)

    def available(self, engine_list) -> bool:
        if not self.engine:
            return True
        from hertz_head_drop import engines
        return self.engine in engine_list and engines.backend(self.engine).available()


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
