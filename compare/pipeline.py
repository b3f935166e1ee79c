"""The run_all pipeline: the report sections of ``compare.sections``, each step isolated so that
one failure never loses the others.

Every section found there is run when the engine it needs is in the run. Their worker jobs
(each engine run's calibrations and drops, each engine's calibration targets, the whole-body
falls) are independent of one another and of the Hertz steps, so with ``workers > 1`` they
start on worker processes while this process runs the sections in ``run_order`` (the
reproduction and the Hertz figures first, then collecting the jobs). Results are collected,
files written and steps recorded in that fixed order, so the outputs do not depend on the
number of workers (tested byte for byte; only the measured wall times differ). The report
places each section's text by its ``report_order``.
"""
from __future__ import annotations

import multiprocessing
import os
import sys
import time
import traceback
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

from hertz_head_drop import engines as engine_registry
from hertz_head_drop import io
from hertz_head_drop.scenes import SceneError
from hertz_head_drop.compare import engine_runs, html_report, report, sections

# every file a run writes (relative to --out; fnmatch patterns): the report and the manifest, then each
# section's outputs. An earlier run's copies are removed when a run starts, so none of them can pass for
# this run's (tests/test_stale_outputs.py checks that a run writes nothing outside this list)
RUN_OUTPUTS = ("manifest.json", "report.md", "report.html") + tuple(o for s_ in sections.sections() for o in s_.outputs)


def _progress(enabled: bool, msg: str) -> None:
    if enabled:
        print(msg, file=sys.stderr, flush=True)


def default_workers() -> int:
    """Worker processes for the engine steps: the machine's cores, at most 2 (more engines than
    that rarely run, and the main process keeps working on the Hertz steps)."""
    return max(1, min(2, os.cpu_count() or 1))


def run(out: Path, quick: bool = False, engines=None, subjects=None, progress: bool = True,
        workers: int | None = None, restitution: float | None = None, damping_formula: str = "exact",
        wording=None) -> "RunResult":
    """Every step of run_all into ``out``; ``manifest.json`` (written last) lists this run's files.

    ``workers``: processes for the engine steps (default :func:`default_workers`; 1 runs
    everything in this process). The outputs are the same for any number of workers.

    ``restitution`` e < 1 (with ``damping_formula``): the engine runs are tuned to, and
    compared with, the dissipative Hunt–Crossley reference (:func:`engine_runs.run_engine`);
    the paper reproduction stays elastic (the paper's law). None or 1: the elastic run,
    every output unchanged.

    An earlier run's outputs (its manifest first, then every file of :data:`RUN_OUTPUTS` and
    every file its manifest lists) are deleted when the run starts: a run killed part-way
    never leaves a directory that looks complete, and no stale ``report.*`` or
    ``summary.csv`` can pass for this run's. Other files in ``out`` are left alone.

    ``wording`` (default: as the API words it, ``quick=True``) rewords the report's text
    (``run_all`` passes ``hertz_head_drop.flags.for_command_line``: ``--quick``).
    """
    out = Path(out)
    remove_earlier_outputs(out)
    workers = default_workers() if workers is None else int(workers)
    if workers < 1:
        raise SceneError(f"run_all: workers = {workers}; use workers >= 1")
    diss = engine_runs.dissipation(restitution, damping_formula)
    if diss:   # a published closed form: the engines are tuned to another e than the one asked
        import warnings
        from hertz_head_drop.engines.hertz.dissipative import DampingFormulaWarning, formula_note
        note = formula_note(engine_runs.select_scenarios(quick, subjects), diss["restitution"], diss["damping_formula"])
        if note:
            warnings.warn(note, DampingFormulaWarning, stacklevel=2)
    with io.recording() as written:
        status = _run(out, quick, engines, subjects, progress, workers, diss, wording)
        files = sorted({str(p.relative_to(out)) for p in written if p.is_relative_to(out)})
    status_file = {k: v for k, v in status.items() if k != "console_summary"}
    io.write_json(out / "manifest.json", dict(status_file, provenance=status.get("provenance"), files=files))  # last: its presence means the run finished
    status["files"] = files
    return RunResult(status)


class RunResult(dict):
    """What a run_all returns (rule 4 of docs/architecture.md): the run's status, the same dict
    the manifest holds (``steps``, ``engines``, ``skipped_engines``, ``failed_cases``, ``files``,
    ...), with the result object's names of the API's other jobs."""

    @property
    def success(self) -> bool:
        """Every step ran (``ok``) and no engine case failed."""
        return all(s["status"] == "ok" for s in self["steps"]) and not self.get("failed_cases")

    @property
    def status(self) -> str:
        return "complete" if self.success else "failed steps or cases"

    @property
    def message(self) -> str:
        bad = [s["step"] for s in self["steps"] if s["status"] != "ok"]
        return ("every step ran" if not bad else f"{len(bad)} step(s) failed: {', '.join(bad)}") + \
            (f"; {self['failed_cases']} engine case(s) failed" if self.get("failed_cases") else "")

    @property
    def params(self) -> dict:
        return {k: self.get(k) for k in ("quick", "engines", "subjects", "engine_reference") if k in self}

    @property
    def achieved(self) -> dict:
        return {"steps": self["steps"], "failed_cases": self.get("failed_cases", 0), "files": self.get("files", [])}

    def to_dict(self) -> dict:
        return dict(self)


def remove_earlier_outputs(out: Path) -> list[str]:
    """Delete what an earlier run wrote into ``out`` (manifest first); returns the removed
    paths, relative to ``out``. Only run_all's own file names are touched."""
    import fnmatch
    import json
    out = Path(out)
    listed: list[str] = []
    try:
        listed = [str(f) for f in json.loads((out / "manifest.json").read_text()).get("files", [])]
    except (OSError, ValueError, AttributeError):  # no manifest (first run, or a killed one) or not ours
        pass
    io.remove(out / "manifest.json")
    removed = ["manifest.json"] if listed else []
    candidates = [p for d in (out, out / "figures") if d.is_dir() for p in d.iterdir() if p.is_file()]
    for p in candidates:
        rel = p.relative_to(out).as_posix()
        if rel in listed or any(fnmatch.fnmatchcase(rel, pat) for pat in RUN_OUTPUTS):
            io.remove(p)
            removed.append(rel)
    return removed


def _timed(fn, *args):
    """Run one step's work: ("ok", result, wall_s) or ("failed", error, traceback, wall_s).
    Module-level, so that a worker process can run it."""
    t0 = time.perf_counter()
    try:
        return ("ok", fn(*args), round(time.perf_counter() - t0, 3))
    except Exception as e:  # one failing step never loses the others
        return ("failed", f"{type(e).__name__}: {e}", traceback.format_exc(limit=5), round(time.perf_counter() - t0, 3))


class _Jobs:
    """Engine steps started up front on worker processes (or run at collection time when
    there is one worker); collected by name, in the order the caller asks for them."""

    def __init__(self, jobs: list, workers: int, progress: bool):
        self.jobs = {name: (fn, args) for name, fn, args in jobs}
        self.progress = progress
        self.pool = self.futures = None
        if workers > 1 and len(jobs) > 0:
            ctx = multiprocessing.get_context("fork") if "fork" in multiprocessing.get_all_start_methods() else None
            self.pool = ProcessPoolExecutor(max_workers=min(workers, len(jobs)), mp_context=ctx)
            self.futures = {}
            for name, fn, args in jobs:
                _progress(progress, f"[run_all] {name} ... (worker process)")
                self.futures[name] = self.pool.submit(_timed, fn, *args)

    def result(self, name):
        if self.futures is None:
            _progress(self.progress, f"[run_all] {name} ...")
            return _timed(*((self.jobs[name][0],) + tuple(self.jobs[name][1])))
        try:
            return self.futures[name].result()
        except Exception as e:  # a worker that died (killed, out of memory) fails only its step
            return ("failed", f"{type(e).__name__}: {e}", traceback.format_exc(limit=5), float("nan"))

    def close(self):
        if self.pool is not None:
            self.pool.shutdown(cancel_futures=True)


class Context:
    """What a section's ``run``, ``markdown`` and ``glance`` see: the run's settings, the results of
    the sections run so far (``results``, by section name) and the steps recorded (``steps``)."""

    def __init__(self, out: Path, spec: sections.Spec, engine_list, subjects, skipped, jobs: _Jobs):
        self.out, self.quick, self.engines, self.subjects = out, spec.quick, engine_list, subjects
        self.dissipation, self.progress, self.skipped, self.jobs = spec.dissipation, spec.progress, skipped, jobs
        self.provenance = io.provenance()
        self.results: dict = {}
        self.steps: list[dict] = []

    def get(self, section: str, key: str | None = None):
        """A section's result (or one of its keys); None when it did not run or its step failed."""
        r = self.results.get(section)
        return r if key is None or r is None else r.get(key)

    def _record(self, name: str, res):
        if res[0] == "ok":
            self.steps.append({"step": name, "status": "ok", "wall_s": res[2]})
            return res[1]
        self.steps.append({"step": name, "status": "failed", "error": res[1], "traceback": res[2], "wall_s": res[3]})
        _progress(self.progress, f"[run_all] {name} FAILED: {res[1]}")
        return None

    def step(self, name: str, fn):
        """Run ``fn()`` as step ``name``: its result, or None when it failed (recorded either way)."""
        _progress(self.progress, f"[run_all] {name} ...")
        return self._record(name, _timed(fn))

    def collect(self, job: str):
        """A worker job's result, recorded as step ``job``; None when it failed."""
        return self._record(job, self.jobs.result(job))


def _run(out: Path, quick: bool, engines, subjects, progress: bool, workers: int = 1, diss=None,
         wording=None) -> dict:
    diss = diss or {}
    engine_list = engines if engines is not None else engine_runs.available()
    # engines left out because their simulator is missing: said in the report, not a failure
    skipped = [{"engine": b.name, "reason": b.unavailable_reason or f"{b.simulator} is not installed"}
               for b in engine_registry.backends() if not b.available()] if engines is None else []
    spec = sections.Spec(quick, tuple(engine_list), tuple(subjects) if subjects else None, progress, diss)
    secs = [s for s in sections.sections() if s.available(engine_list, dissipative=bool(diss))]
    ordered = sections.in_run_order(secs)
    # the longest jobs start first (a scheduling hint: the outputs do not depend on it)
    work = sorted(((s, j) for s in ordered for j in s.jobs(spec)), key=lambda sj: -sj[0].job_cost_s)
    jobs = _Jobs([j for _, j in work], workers, progress)
    try:
        ctx = Context(out, spec, engine_list, subjects, skipped, jobs)
        for s in ordered:
            ctx.results[s.name] = s.run(ctx)
        return _finish(ctx, secs, diss, wording or (lambda text: text))
    finally:
        jobs.close()


def _finish(ctx: Context, secs, diss, wording) -> dict:
    """The report (its own step, its text worded by ``wording``), and the run's status for the manifest."""
    console = "\n".join(line for s in secs for line in s.console(ctx))

    def write_report():
        md = wording(report.mark_missing_figures(report.build_markdown(ctx, sections.in_report_order(secs)), ctx.out))
        io.write_text(ctx.out / "report.md", md)
        io.write_text(ctx.out / "report.html", html_report.markdown_to_html(md, ctx.out, wording=wording))
    ctx.step("report", write_report)
    status = {"steps": ctx.steps, "quick": ctx.quick, "engines": ctx.engines, "skipped_engines": ctx.skipped,
              "subjects": ctx.subjects, "failed_cases": sum(s.failed_cases(ctx) for s in secs), "complete": True,
              "console_summary": console, "provenance": ctx.provenance}
    if diss:  # only a dissipative run says so: an elastic manifest keeps its keys
        status["engine_reference"] = dict(diss, law="Hunt-Crossley F = k x^1.5 (1 + alpha xdot), gravity during contact")
    return status
