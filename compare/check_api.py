"""Check your own model (the library part of ``compare/check_model.py``): :func:`check` drops
the head of an MJCF, URDF or OpenSim model, grades it against the Hertz law of an infant age
group (and, with ``protocol``, a certification drop's own limits), and returns a
:class:`CheckResult` from which every output is written once (:func:`write_outputs`):
check.csv, check.json, report.md, the figures, own_falls.csv and protocol.csv. The patched
models of ``apply`` are inputs of the stages that re-check them and are written while they run.

The stages (compare/check_stages.py): the isolated head as given, the patched head
(``apply``), the whole model falling head first (``whole_model``) and the user's own falls
(``scenarios``, compare/own_fall.py). Grading: |departure from the reference| <= tolerance on
peak acceleration, pulse width, compression (``tol_pct``) and HIC15 (``hic_tol_pct``).

The head (the named body with all its collision geoms, or the named geom alone) is taken out of
the model as a free rigid body with its own mass, inertia and collision geometry and dropped
without rotation from each height (the isolated-head protocol dummy heads are certified with).
The reference is the age group's calibrated Hertz law (its k, on the surface as
``scenes.registry.drop`` gives it) with the *model head's* mass, gravity kept during contact.
``apply`` patches exported contact parameters (calibration/export.py) into the model, writes the
patched file next to the report and re-runs the check on it. A MuJoCo head attached to a body is
also graded, by default, in the whole model falling head first from each height onto the
model's own floor (scenario ``drop:lead:H``); ``scenarios`` grades falls of the user's own
(drop:SITE:H, topple:DIR[:DEG], keyframe:NAME, state:FILE.json) against the exact force law in
the same model and fall, and ``isolated_only`` keeps the isolated test alone. ``whole_model``
(MuJoCo) drops the whole model with the head leading on a plane of its own and grades its native
head contact against the exact force-law contact (F = k x^1.5 applied each step) in the same
model, with the effective mass at the contact; with ``apply`` a second patched model is written
for that impact (``*_patched_whole.xml``). This stage is part of the verdict.

``protocol`` (compare/protocols.py, data/protocols.csv) adds a certification drop: the
protocol's heights and surface, SAE J211 CFC 1000, the peak resultant corridor,
unimodality/ringing, the duration rule and, where the head is struck at ``impact_site``, the
off-axis (lateral or X) component in the head frame; a rule the run cannot grade is "not graded"
with its reason, and the verdict names it. With ``subject`` the age-group check runs too (on the
protocol's heights and surface) and both verdicts count.
"""
from __future__ import annotations

import math
from pathlib import Path

import pandas as pd

from hertz_head_drop import engines, io
from hertz_head_drop.compare import check_figures
from hertz_head_drop.compare.check_grade import (DEFAULT_HEIGHTS_M, ECCENTRIC_LIMIT, GRADED, load_params,
                                                 model_engines, reference_scene)
from hertz_head_drop.compare.check_report import _reference_law, report_md
from hertz_head_drop.compare.check_result import CheckResult
from hertz_head_drop.compare.check_stages import Checker
from hertz_head_drop.engines.base import MIN_STEPS_PER_PULSE, TimestepTooCoarseError, require_steps
from hertz_head_drop.engines.hertz import pulse_and_compression
from hertz_head_drop.engines.user_model import CheckError
from hertz_head_drop.scenes import G_MPS2, SceneError, registry
from hertz_head_drop.scenes.defaults import DEFAULT_TIMESTEP_S


def protocol_list() -> str:
    """The certification protocols and their sources (data/protocols.csv), one block each."""
    from hertz_head_drop.compare import protocols
    return protocols.list_text()


def parse_heights(heights_m, allow_high: bool = True):
    """The drop heights, m: a sequence, a comma-separated string ("0.15,0.30") or None (the
    default); each above ``registry.MAX_PLAUSIBLE_HEIGHT_M`` refused unless ``allow_high``."""
    if isinstance(heights_m, str):
        try:
            heights_m = [float(v) for v in heights_m.split(",") if v.strip()]
        except ValueError:
            raise CheckError(f"check_model: heights_m={heights_m!r} must be comma-separated heights in m, "
                             "e.g. 0.15,0.30") from None
    for h in heights_m or ():
        registry.check_height(h, allow_high, "heights_m")
    return heights_m


def resolve_protocol(protocol: str | None, subject: str | None, heights_m, surface: str | None):
    """(the Protocol or None, heights m, surface): a protocol sets the heights and surface."""
    if protocol is None:
        if subject is None:
            raise CheckError("check_model: subject=... is required (e.g. subject=9mo), unless protocol=NAME is given")
        return None, (DEFAULT_HEIGHTS_M if heights_m is None else heights_m), surface or "aluminium"
    from hertz_head_drop.compare import protocols
    try:
        p = protocols.get(protocol)
    except protocols.ProtocolError as e:
        raise CheckError(f"check_model: {e}") from None
    given = ",".join(f"{h:g}" for h in heights_m) if heights_m is not None else None
    for opt, val in (("heights_m", given), ("surface", surface)):
        if val is not None:
            raise CheckError(f"check_model: protocol={p.name} sets the drop heights and surface; drop {opt}={val}")
    if p.uses_subject_corridor and subject is None:
        raise CheckError(f"check_model: protocol={p.name} grades against an age group's corridor; give subject=... "
                         "(neonate, 5mo, 9mo, 11mo)")
    return p, list(p.heights_m), p.surface


def protocol_grade(p, model_path, body, geom, engine: str, timestep_s, mass_kg, subject, impact_site=None) -> dict:
    """The protocol's certification drop of the isolated head (compare/protocols.py), graded; struck
    at ``impact_site`` when given (its off-axis component then graded in the head frame)."""
    from hertz_head_drop.compare import protocols
    dt = timestep_s if timestep_s is not None else DEFAULT_TIMESTEP_S
    if not (dt > 0 and math.isfinite(dt)):
        raise CheckError(f"check_model: timestep_s={timestep_s!r} must be > 0 s (e.g. 1e-4)")
    try:
        return protocols.check_protocol(p, model_path, body, geom, engine, dt, mass_kg=mass_kg, subject=subject,
                                        impact_site=impact_site)[0]
    except protocols.ProtocolError as e:
        raise CheckError(f"check_model: {e}") from None


def _protocol_only(p, model_path, body, geom, engine, timestep_s, mass_kg, out, impact_site,
                   **age_group) -> CheckResult:
    """``protocol`` without ``subject``: only the protocol's own grading (no infant Hertz law)."""
    for opt, val in age_group.items():
        if val:
            raise CheckError(f"check_model: {opt}=... grades against an age group's law; "
                             "give subject=... with it")
    out = io.check_writable(Path(out))
    prec = protocol_grade(p, model_path, body, geom, engine, timestep_s, mass_kg, None, impact_site)
    return CheckResult({"passed": prec["passed"], "protocol": prec}, out, protocol=prec, protocol_only=True)


def _inputs(engine, whole_model, subject, surface, heights_m, tol_pct, hic_tol_pct, apply, timestep_s):
    """The checked inputs (in the order they are refused): (backend, subject, heights, params, dt)."""
    checkable = model_engines()
    if engine not in checkable:
        raise CheckError(f"check_model: engine={engine!r}; valid: {', '.join(checkable)}")
    backend = engines.backend(engine)
    if whole_model and not backend.whole_model:
        whole = [engines.backend(n) for n in checkable if engines.backend(n).whole_model]
        raise CheckError(f"check_model: whole_model=True is {', '.join(b.label for b in whole) or 'no engine'} only "
                         "(it drops the whole model through the engine's own model loader); use "
                         + " or ".join(f"engine={b.name}" for b in whole))
    try:
        subject_c = registry.canonical_subject(subject)
        registry.surface(surface)
    except SceneError as e:
        raise CheckError(f"check_model: {e}") from None
    heights = [float(h) for h in heights_m]
    if not heights or any(not (h > 0 and math.isfinite(h)) for h in heights):
        raise CheckError(f"check_model: heights_m={heights_m!r} must be drop heights > 0 in m, e.g. 0.15,0.30")
    for t in (tol_pct, hic_tol_pct):
        if not (t > 0 and math.isfinite(t)):
            raise CheckError(f"check_model: tolerance {t!r} must be a percentage > 0")
    params = load_params(apply, engine, subject) if apply else None
    dt = float(timestep_s) if timestep_s is not None else float(
        (params or {}).get("timestep_s") or DEFAULT_TIMESTEP_S)
    if not (dt > 0 and math.isfinite(dt)):
        raise CheckError(f"check_model: timestep_s={timestep_s!r} must be > 0 s (e.g. 1e-4)")
    return backend, subject_c, heights, params, dt


def _check_later_inputs(duration_s, impact_site) -> None:
    if duration_s is not None and not (duration_s > 0 and math.isfinite(duration_s)):
        raise CheckError(f"check_model: duration_s={duration_s!r} must be > 0 s (e.g. 0.3)")
    if impact_site is not None:
        from hertz_head_drop.engines.user_model import impact_direction
        impact_direction(impact_site)   # bad input refused before anything runs


def _head_notes(head, subject_c: str, m_strike: float) -> None:
    """Notes on the isolated head: an off-centre strike (``m_strike``: the free head's effective
    mass at the struck point, kg), an implausible mass for the age group."""
    if m_strike < ECCENTRIC_LIMIT * head.mass_kg:
        head.notes.append(
            f"off-centre strike: the lowest point is not under the head's centre of mass, so the free head's "
            f"effective mass there is {m_strike:.4g} kg = {m_strike / head.mass_kg:.2f} of its {head.mass_kg:.4g} kg "
            f"(limit {ECCENTRIC_LIMIT:g}); the head turns about the contact while the reference is a centred Hertz "
            "strike of the full mass, so the departures mix the contact law with that rotation "
            "(impact_site=... picks a strike under the centre of mass)")
    subj_head = registry.subject(subject_c)
    from hertz_head_drop.engines.user_model import MASS_PLAUSIBLE_FACTOR
    if abs(math.log(head.mass_kg / subj_head.mass_kg)) > math.log(MASS_PLAUSIBLE_FACTOR):
        head.notes.append(f"implausible head mass for this comparison: {head.mass_kg:.4g} kg ({head.mass_source}) is "
                          f"{head.mass_kg / subj_head.mass_kg:.2g} x the {subject_c} head's {subj_head.mass_kg:.4g} kg "
                          f"(warned beyond {MASS_PLAUSIBLE_FACTOR:g} x either way); check the mass, or pass mass_kg=KG")


def _model_timestep_note(head, ck: Checker, subject_c: str, heights, dt: float, patches_timestep: bool) -> None:
    """A note when the model's own timestep cannot resolve the shortest Hertz pulse here (the
    resolution rule, engines.base.require_steps): the check ran at ``dt`` instead."""
    dt_model = head.options.get("timestep")
    if not dt_model:
        return
    scenes = [reference_scene(subject_c, ck.surface, h, head.mass_kg, dt) for h in heights]
    pulse_s = min(pulse_and_compression(s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps, s.gravity_mps2)[0]
                  for s in scenes)  # cached: the as_given run computed the same pulses
    try:
        require_steps(pulse_s, float(dt_model), "check_model", "of the model's own timestep")
    except TimestepTooCoarseError:
        head.notes.append(
            f"the model's own timestep {float(dt_model):g} s gives only {pulse_s / float(dt_model):.1f} steps over "
            f"the shortest Hertz pulse here ({pulse_s * 1e3:.2f} ms); at least {MIN_STEPS_PER_PULSE} are needed, so "
            f"at its own timestep no contact parameters can reproduce the infant pulse. This check ran at "
            f"{dt:g} s; set the model's timestep <= {pulse_s / MIN_STEPS_PER_PULSE:.2g} s"
            + (" (the patched model written with apply=... has it)" if patches_timestep else ""))


def _stages(ck: Checker, backend, head, params, body, geom, mass_kg, out, heights, dt, whole_model):
    """The isolated head as given, patched (``params``) and the whole model: (runs, applied
    record, the whole model's patch record, the patched model path or None)."""
    runs = {"as_given": ck.run(head, "as_given")}
    _model_timestep_note(head, ck, ck.subject, heights, dt, params is not None and backend.apply_sets_timestep)
    applied = applied_whole = patched = None
    if params is not None:
        patched, applied, apply_notes = backend.apply(head, params, out, heights)
        head.notes.extend(apply_notes)
        runs["applied"] = ck.run(ck.isolate(patched, body, geom, mass_kg), "applied")
    if whole_model:
        whole_head = head
        if params is not None:   # a second patched model, built for the whole model's own impact
            patched_w, applied_whole, notes_w = backend.apply_whole(head, params, out, heights, dt, G_MPS2)
            head.notes.extend(notes_w)
            whole_head = ck.isolate(patched_w, body, geom, mass_kg)
        runs["whole_model"] = ck.run_whole(whole_head, "whole_model")
    return runs, applied, applied_whole, patched


def _falls(backend, engine, model_path, head, heights, subject_c, ck, dt, patched, apply, params, out,
           scenarios, floor, keyframe, restitution, package_roots, whole_model, isolated_only) -> list:
    """The user's own falls (compare/own_fall.py): the given ``scenarios``, or by default (a MuJoCo
    head attached to a body, no ``whole_model`` stage asked for) the head-first drops."""
    from hertz_head_drop.compare import own_fall
    if scenarios is None and not isolated_only and backend.whole_model and not whole_model:
        scenarios = own_fall.default_scenarios(model_path, head, heights, package_roots)
    if isolated_only or not scenarios:
        return []
    if not backend.whole_model:
        raise CheckError(f"check_model: scenarios=... steps the whole model, which engine={engine} cannot here; "
                         "use engine=mujoco with an MJCF model")
    return own_fall.scenario_stage(model_path, head.body_name, scenarios, subject_c, ck.surface, dt,
                                   patched=patched, params=apply, floor=floor, keyframe=keyframe,
                                   restitution=restitution, package_roots=package_roots,
                                   geoms=([r["name"] if r["named"] else r["id"] for r in head.records]
                                          if head.selector == "geom" else None),
                                   head=head, out=out, params_record=params)


def _record(model_path, engine, backend, head, geo, ck: Checker, heights, dt, runs, fits, passed, verdict_stages,
            applied, applied_whole, falls, out) -> dict:
    """check.json: what was checked, the head, the reference, the fits, the notes, the verdict."""
    subj_head = registry.subject(ck.subject)
    sc0 = reference_scene(ck.subject, ck.surface, heights[0], head.mass_kg, dt)
    E_star, r_eff = sc0.effective_modulus_Pa, geo["effective_radius_m"]
    k_geom = 4 / 3 * E_star * math.sqrt(r_eff) if (math.isfinite(r_eff) and r_eff > 0) else math.nan
    return {
        "model": str(model_path), "engine": engine, "selector": head.selector, "head": head.name,
        "subject": ck.subject, "surface": ck.surface, "heights_m": heights, "timestep_s": dt,
        "model_timestep_s": head.options.get("timestep"), "tolerance_pct": ck.tol, "passed": passed,
        "verdict_stage": verdict_stages[0], "verdict_stages": verdict_stages,
        "impact_site": head.site or {"site": "reference pose (no turn: the head's lowest point as it sits in the "
                                              "model)"},
        "head_mass_kg": head.mass_kg, "mass_source": head.mass_source, "subject_mass_kg": subj_head.mass_kg,
        "mass_governing": "the isolated head's own mass (isolated-head protocol); the Hertz reference uses it with "
                          "the age group's k",
        "inertia_kg_m2": head.inertia_diag.tolist(), "head_contact": head.contact,
        "model_options": head.options if backend.reports_model_options else {},
        "geometry": {**geo, "subject_radius_m": subj_head.radius_m,
                     "effective_radius_departure_pct": (r_eff / subj_head.radius_m - 1) * 100
                     if math.isfinite(r_eff) else math.inf},
        "reference": {"law": _reference_law(ck.hertz_kw),
                      "stiffness_N_per_m1p5": sc0.stiffness_N_per_m1p5, "mass_kg": head.mass_kg,
                      "stiffness_source": "age group's calibrated k (scenes.registry.drop on this surface)",
                      "effective_modulus_Pa": E_star,
                      "stiffness_from_model_radius_N_per_m1p5": k_geom},
        "force_law_fits": fits.to_dict("records"),
        "notes": head.notes + [n for run in runs.values() for n in run["notes"]],
        "applied": applied, "applied_whole": applied_whole, "figures": list(check_figures.FILES),
        "whole_model": runs["whole_model"]["whole"] if "whole_model" in runs else None,
        **({"own_falls": [r.to_dict() for r in falls]} if falls else {}),
        "files": {"csv": str(out / "check.csv"), "json": str(out / "check.json"), "report": str(out / "report.md"),
                  **({"own_falls_csv": str(out / "own_falls.csv")} if falls else {})},
    }


def check(model_path, subject: str | None = None, body: str | None = None, geom: str | None = None,
          engine: str = "mujoco", heights_m=None, surface: str | None = None, apply: str | None = None,
          out: str | Path = "results/check_model", tol_pct: float = 5.0, hic_tol_pct: float = 10.0,
          timestep_s: float | None = None, mass_kg: float | None = None, whole_model: bool = False,
          restitution: float | None = None, damping_formula: str = "exact", impact_site: str | None = None,
          package_roots=None, duration_s: float | None = None, scenarios=None, floor=None,
          keyframe: str | None = None, isolated_only: bool = False, protocol: str | None = None,
          allow_high: bool = True, write: bool = True, wording=None) -> CheckResult:
    """Run the check and (``write``) write every output from its result (:func:`write_outputs`).

    ``heights_m`` (default 0.15, 0.30 m; a sequence or a comma-separated string; above
    ``registry.MAX_PLAUSIBLE_HEIGHT_M`` refused unless ``allow_high``) and ``surface`` (default
    aluminium) are the drops;
    ``protocol`` (a name in data/protocols.csv) sets both and adds that certification drop's
    grading; without ``subject`` only the protocol is graded. The result's ``record["passed"]``
    is the verdict of the last isolated-head stage (the patched model when ``apply`` is given),
    the ``whole_model`` stage (against the force-law reference in the same model) and the own
    falls; :attr:`CheckResult.success` adds the protocol's graded rules. ``wording`` (default: as
    the API words it, ``pass mass_kg=KG``) rewords the notes in the written files
    (``check_model`` passes ``hertz_head_drop.flags.for_command_line``: ``pass --mass KG``)."""
    registry.check_mass(mass_kg)
    heights_m = parse_heights(heights_m, allow_high)
    p, heights_m, surface = resolve_protocol(protocol, subject, heights_m, surface)
    if p is not None and subject is None:
        res = _protocol_only(p, model_path, body, geom, engine, timestep_s, mass_kg, out, impact_site, apply=apply,
                             whole_model=whole_model, restitution=restitution)
        return write_outputs(res, model_path, wording) if write else res
    backend, subject_c, heights, params, dt = _inputs(engine, whole_model, subject, surface, heights_m, tol_pct,
                                                      hic_tol_pct, apply, timestep_s)
    out = io.check_writable(Path(out))
    _check_later_inputs(duration_s, impact_site)
    ck = Checker(engine, subject_c, registry.surface(surface).name, heights, dt, tol_pct, hic_tol_pct,
                 restitution=restitution, damping_formula=damping_formula, impact_site=impact_site,
                 package_roots=package_roots, duration_s=duration_s)
    head = ck.isolate(model_path, body, geom, mass_kg)
    geo = head.geometry()
    geo["strike_effective_mass_kg"] = head.strike_effective_mass_kg()
    _head_notes(head, subject_c, geo["strike_effective_mass_kg"])
    runs, applied, applied_whole, patched = _stages(ck, backend, head, params, body, geom, mass_kg, out, heights, dt,
                                                    whole_model)
    falls = _falls(backend, engine, model_path, head, heights, subject_c, ck, dt, patched, apply, params, out,
                   scenarios, floor, keyframe, restitution, package_roots, whole_model, isolated_only)
    rows = pd.DataFrame([r for run in runs.values() for r in run["rows"]])
    fits = pd.DataFrame([f for run in runs.values() for f in run["fits"]])
    verdict_stages = [[s for s in runs if s != "whole_model"][-1]] + (["whole_model"] if whole_model else [])
    passed = bool(rows[rows.stage.isin(verdict_stages) & rows.metric.isin(GRADED)]["pass"].astype(bool).all())
    if falls:
        from hertz_head_drop.compare import own_fall
        verdict_stages.append("own_falls")
        passed = passed and own_fall.verdict(falls) is not False
    record = _record(model_path, engine, backend, head, geo, ck, heights, dt, runs, fits, passed, verdict_stages,
                     applied, applied_whole, falls, out)
    prec = (protocol_grade(p, model_path, body, geom, engine, timestep_s, mass_kg, subject, impact_site)
            if p is not None else None)
    if prec is not None:   # check.json carries the protocol's grading beside the age group's
        record["protocol"] = prec
    res = CheckResult(record, out, rows, fits, runs, head.name, falls, prec)
    return write_outputs(res, model_path, wording) if write else res


def _worded(obj, wording):
    """``obj`` (a JSON record) with each string passed through ``wording``."""
    if isinstance(obj, str):
        return wording(obj)
    if isinstance(obj, dict):
        return {k: _worded(v, wording) for k, v in obj.items()}
    if isinstance(obj, (list, tuple)):
        return type(obj)(_worded(v, wording) for v in obj)
    return obj


def write_outputs(res: CheckResult, model_path, wording=None) -> CheckResult:
    """Write the check's files from its result, each once, their notes worded by ``wording``
    (default: unchanged); returns the result."""
    wording = wording or (lambda text: text)
    out = res.out
    if res.protocol is not None:
        from hertz_head_drop.compare import protocols
        lines = protocols.report_lines(res.protocol)
        io.write_csv(out / "protocol.csv", protocols.rules_frame(res.protocol))
    if res.protocol_only:
        io.write_json(out / "check.json", _worded(res.record, wording))
        io.write_text(out / "report.md", wording(f"# Model check: `{Path(model_path).name}` against "
                                                 f"{res.protocol['protocol']}\n\n" + "\n".join(lines) + "\n"))
        return res
    check_figures.write_figures(out, res.runs, res.head_name)
    io.write_csv(out / "check.csv", res.rows)
    io.write_json(out / "check.json", _worded(res.record, wording))
    if res.falls:
        from hertz_head_drop.compare import own_fall
        io.write_csv(out / "own_falls.csv", pd.DataFrame(own_fall.rows(res.falls)))
    text = report_md(res.record, res.rows, res.fits, res.falls)
    if res.protocol is not None:
        text = text.rstrip("\n") + "\n\n" + "\n".join(lines) + "\n"
    io.write_text(out / "report.md", wording(text))
    return res

