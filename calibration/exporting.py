"""The export job: calibrate an engine's contact to a head's Hertz law and write the files users
paste into their models, as a result object (:class:`ExportResult`).

:func:`export` is ``hertz_head_drop.export``; the command ``export`` (calibration/export.py)
parses its options, calls it and prints :meth:`ExportResult.lines`. ``protocol=NAME`` exports
for a certification drop (data/protocols.csv): the Hertz k whose exact elastic peak (gravity
kept) is the middle of the protocol's peak corridor for a head of ``mass_kg``, tuned over the
protocol's heights on its surface (:func:`protocol_scene`).
"""
from __future__ import annotations

import math
import warnings
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Sequence

from hertz_head_drop.scenes import DropScene, EngineSettings, Head, SceneError, registry
from hertz_head_drop.scenes.defaults import DEFAULT_TIMESTEP_S

DEFAULT_HEIGHTS_M = (0.15, 0.3, 2.0)
DEFAULT_PROTOCOL_RADIUS_M = 0.08   # m; the collision sphere of a protocol export (k is fixed, so not the law)
DEFAULT_PROTOCOL_POISSON = 0.45    # only to record a head modulus that gives the fixed k on the protocol's surface
# every error an engine's record grades (OpenSim also grades time to peak): the console lists each
# one present, so the worst it states is the worst of the values it lists
_ERR_KEYS = ("peak_accel_err_pct", "pulse_width_err_pct", "max_compression_err_pct", "time_to_peak_err_pct")
_SHORT = {"peak_accel_err_pct": "peak", "pulse_width_err_pct": "pulse width", "max_compression_err_pct": "compression",
          "time_to_peak_err_pct": "time to peak"}


@dataclass
class ExportResult:
    """What an export wrote. ``record`` is the JSON written (``files`` lists the paths;
    ``protocol`` the protocol and corridor of a protocol export); ``strain_notes`` one line per
    height whose Hertz compression passes the small-strain range."""

    record: dict[str, Any]
    strain_notes: list[str] = field(default_factory=list)

    @property
    def converged(self) -> bool | None:
        return self.record.get("converged", (self.record.get("calibration") or {}).get("converged"))

    @property
    def success(self) -> bool:
        """False when the calibration did not converge (the files are written, with ``converged: false``)."""
        return self.converged is not False

    @property
    def status(self) -> str:
        return "written" if self.success else "not converged"

    @property
    def message(self) -> str:
        """The optimiser's message (why it stopped), on one line."""
        msg = self.record.get("message") or (self.record.get("calibration") or {}).get("message", "")
        return " ".join(str(msg).split())

    @property
    def params(self) -> dict[str, Any]:
        return self.record.get("parameters") or self.record.get("engine_parameters") or {}

    @property
    def achieved(self) -> list[dict]:
        """The achieved errors per height."""
        return self.record.get("achieved", [])

    @property
    def files(self) -> dict[str, str]:
        return self.record.get("files", {})

    def to_dict(self) -> dict[str, Any]:
        return dict(self.record)

    def lines(self) -> list[str]:
        """The console lines: the protocol's k, the verdict and worst error per height, the files."""
        proto = self.record.get("protocol")
        head = [] if proto is None else [
            f"protocol {proto['name']}: k {proto['k_mid_N_per_m1p5']:.6g} N/m^1.5 for the corridor's "
            f"middle, m {proto['mass_kg']:g} kg ({proto['k_rule']})"]
        return head + headline(self.record) + ["files: " + ", ".join(str(p) for p in self.files.values())]


def headline(res: dict) -> list[str]:
    """Console lines: the verdict against the tolerance and the worst error per height, against
    the reference the contact was graded on (Hertz, or Hunt–Crossley for a damped export)."""
    lines = []
    ref = "Hunt-Crossley" if res.get("restitution") else "Hertz"
    for label, ach_key, tgt_key in (("exported contact", "achieved", "meets_target"),
                                    ("speed law K = c v0^p", "achieved_speed_law", "meets_target_speed_law")):
        ach, tgt = res.get(ach_key), res.get(tgt_key)
        if not ach or not tgt:
            continue
        verdict = "meets the target" if tgt["met"] else "does NOT meet the target"
        graded = [(abs(a[k]), a["height_m"], k) for a in ach for k in _ERR_KEYS if k in a]
        w = max(graded) if graded else None
        where = f", {_SHORT[w[2]]} at {w[1]:g} m" if w and math.isclose(w[0], tgt["worst_err_pct"], rel_tol=1e-9) else ""
        lines.append(f"{res['engine']} {label} for {res['subject']} at dt {res['timestep_s']:g} s: {verdict} "
                     f"(worst |error| vs {ref} {tgt['worst_err_pct']:.2f} %{where}, tolerance {tgt['tol_pct']:g} %)")
        for a in ach:
            worst = max((k for k in _ERR_KEYS if k in a), key=lambda k: abs(a[k]))
            lines.append(f"  {a['height_m']:>5g} m: worst {_SHORT[worst]} {a[worst]:+.2f} %   ("
                         + ", ".join(f"{_SHORT[k]} {a[k]:+.2f} %" for k in _ERR_KEYS if k in a) + ")"
                         + (f"; e {a['rebound_velocity_ratio']:.3f} vs {a['reference_restitution']:.3f}"
                            if "rebound_velocity_ratio" in a and "reference_restitution" in a else ""))
    rest = res.get("restitution") if isinstance(res.get("restitution"), dict) else {}
    if rest.get("alpha"):    # what the shown e rests on (issue 25: said wherever e is shown)
        lines.append(f"restitution: {rest['alpha']}")
    if res.get("single_height_note"):
        lines.append(f"note: {res['single_height_note']}")
    return lines


def protocol_scene(name: str, mass_kg: float, subject: str | None = None, radius_m: float | None = None,
                   poisson: float | None = None, timestep_s: float = DEFAULT_TIMESTEP_S, allow_high: bool = False,
                   label: str = "protocol heights"):
    """(scene, heights_m, record) of protocol ``name`` for a head of ``mass_kg`` (kg) whose Hertz k
    is the corridor's middle (calibration/protocols.py), on the protocol's surface; ``radius_m``
    sets the collision sphere (default 0.08 m; with k fixed it does not change the law)."""
    from hertz_head_drop.calibration import protocols
    from hertz_head_drop.scenes.scene import head_modulus_from_effective
    p = protocols.get(name)
    registry.check_mass(mass_kg)
    heights = [registry.check_height(h, allow_high, label) for h in p.heights_m]
    miss = [r for r in (protocols.duration_rule_reach(p, mass_kg, subject=subject) or []) if not r["reachable"]]
    if miss:   # a contact tuned to the corridor would fail the protocol's duration rule by construction
        r = miss[0]
        raise SceneError(
            f"--protocol {p.name}: no elastic Hertz head meets its duration rule (>= {p.duration_level_g:g} g for "
            f"{p.duration_min_ms:g}-{p.duration_max_ms:g} ms): inside the {r['corridor_low_g']:g}-"
            f"{r['corridor_high_g']:g} g corridor at {r['height_m']:g} m the exact pulse stays >= "
            f"{p.duration_level_g:g} g for {r['duration_min_ms']:.2f}-{r['duration_max_ms']:.2f} ms for any mass "
            "and k (peak and shape depend on k/m only), so an export would fail the protocol; grade a model with "
            f"check-model --protocol {p.name}, or export for another protocol (check-model --protocol list)")
    k, rows = protocols.corridor_middle_k(p, mass_kg, subject=subject)
    radius = radius_m if radius_m is not None else DEFAULT_PROTOCOL_RADIUS_M
    nu = poisson if poisson is not None else DEFAULT_PROTOCOL_POISSON
    surf = registry.surface(p.surface)
    e_star = 0.75 * k / math.sqrt(radius)   # Eq. 2 solved for E*: k = 4/3 E* sqrt(R) on a flat surface
    head = Head(f"{p.name}_mid", mass_kg, radius, head_modulus_from_effective(e_star, nu, surf.modulus_Pa,
                                                                            surf.poisson), nu,
                stiffness_N_per_m1p5=k)
    scene = DropScene(f"{p.name}_mid_{round(heights[0] * 1000):d}mm", head, surf, height_m=heights[0],
                      settings=EngineSettings(timestep_s=timestep_s))
    rec = {"name": p.name, "regulation": p.regulation, "mass_kg": mass_kg, "k_mid_N_per_m1p5": k,
           "k_rule": "the corridor's middle" if len(rows) == 1 else "geometric mean of each height's corridor-middle k",
           "radius_m": radius, "E_star_Pa": e_star, "per_height": rows, "subject": subject}
    return scene, heights, rec


def api_call(engine, subject, out_dir, **kw) -> str:
    """The provenance command of an API export: the call as written, keywords that differ from
    the defaults only, then ``(API)``."""
    name = subject.name if isinstance(subject, DropScene) else subject
    args = ", ".join([repr(engine), repr(name), repr(str(out_dir))]
                     + [f"{k}={v!r}" for k, v in kw.items() if v not in (None, False)])
    return f"hertz_head_drop.export({args}) (API)"


def _scene_at(subject, height_m: float) -> DropScene:
    """``subject`` (a DropScene, or a registry name on aluminium) dropped from ``height_m`` (m)."""
    if isinstance(subject, DropScene):
        return subject.with_(height_m=float(height_m), contact_velocity_mps=None)
    return registry.drop(subject, "aluminium", float(height_m))


def strain_notes(heights_m, scene) -> list[str]:
    """One line for every height whose Hertz compression passes the small-strain range."""
    from hertz_head_drop.engines.hertz import HertzEngine
    notes = []
    for h in heights_m:
        s = scene.with_(height_m=float(h), contact_velocity_mps=None)
        note = registry.strain_note(HertzEngine().peaks(s).max_compression_m, s.head.radius_m)
        if note:
            notes.append(f"{h:g} m: {note}")
    return notes


def export(engine: str, subject, out_dir, timestep_s: float = DEFAULT_TIMESTEP_S,
           heights_m: Sequence[float] | None = None, max_evaluations: int | None = None, force: bool = False,
           argv=None, restitution: float | None = None, damping_formula: str = "exact", protocol: str | None = None,
           mass_kg: float | None = None, radius_m: float | None = None, poisson: float | None = None,
           allow_high: bool = False, on_warning: Callable[[str], None] | None = None,
           formula_fix: str = "damping_formula='exact'", alpha_mode: str = "per_speed") -> ExportResult:
    """Calibrate ``engine`` for ``subject`` (a registry name, or a DropScene for a custom head or
    surface) at ``timestep_s`` (s) over ``heights_m`` (m; default 0.15, 0.3, 2.0) and write the
    files users paste into their models into ``out_dir``; returns an :class:`ExportResult` whose
    ``record`` is the JSON written. ``max_evaluations``: the calibration budget (MuJoCo rollouts,
    default 100; PyBullet objective evaluations). ``force``: replace existing files (default:
    refuse, ExportExistsError). ``argv``: the command line recorded in the provenance (default:
    this call, marked "(API)"). ``restitution`` (None or 1: elastic) makes the target the
    Hunt–Crossley reference, alpha by ``damping_formula``; a closed form whose achieved e is not
    ``restitution`` is warned about (``on_warning(line)``, else a DampingFormulaWarning).
    ``protocol``: export for that certification protocol's corridor middle for a head of
    ``mass_kg`` (kg) over the protocol's heights (:func:`protocol_scene`, with ``radius_m``,
    ``poisson`` and ``allow_high``; ``subject`` is then the protocol's subject or None); the JSON
    gains ``protocol``. ``alpha_mode`` (damped only, ``engines/hertz/alpha_mode.py``): ``per_speed``
    re-derives alpha at each height (e is the target there by construction) or ``constant`` keeps one
    alpha, the physics of one material, whose e falls with impact speed (OpenSim, PyBullet)."""
    from hertz_head_drop import engines, io
    from hertz_head_drop.engines.base import require_resolution
    from hertz_head_drop.engines.hertz.dissipative import DampingFormulaWarning, formula_note
    if argv is None:
        argv = [api_call(engine, subject, out_dir, timestep_s=None if timestep_s == DEFAULT_TIMESTEP_S else timestep_s,
                         heights_m=heights_m, max_evaluations=max_evaluations, force=force, restitution=restitution,
                         damping_formula=None if damping_formula == "exact" else damping_formula,
                         protocol=protocol, mass_kg=mass_kg)]
    proto = None
    if protocol is not None:
        if mass_kg is None:
            raise SceneError(f"export: protocol={protocol!r} needs mass_kg (the head's mass, kg)")
        subject, heights_m, proto = protocol_scene(protocol, mass_kg, subject if isinstance(subject, str) else None,
                                                   radius_m, poisson, timestep_s, allow_high)
    heights_m = list(DEFAULT_HEIGHTS_M if heights_m is None else heights_m)
    from hertz_head_drop.engines.hertz.alpha_mode import check_alpha_mode
    diss = {} if restitution is None or restitution == 1.0 else {"restitution": float(restitution),
                                                                 "damping_formula": damping_formula}
    if diss and check_alpha_mode(alpha_mode) != "per_speed":   # the default keeps the records as they were
        diss["alpha_mode"] = check_alpha_mode(alpha_mode)
    scenes = [_scene_at(subject, h) for h in heights_m]
    note = formula_note(scenes, restitution, damping_formula, fix=formula_fix) if diss else None
    if note and on_warning is not None:   # a published closed form: tuned to another e than the one asked
        on_warning(note)
    elif note:
        warnings.warn(note, DampingFormulaWarning, stacklevel=2)
    for sc in scenes:   # a contact tuned where the pulse is not resolved would be a timestep artefact
        require_resolution(sc.with_settings(timestep_s=float(timestep_s)), f"export {engine}")
    rec = engines.backend(engine).export(subject, timestep_s, heights_m, out_dir, max_evaluations=max_evaluations,
                                         force=force, argv=argv, **diss)
    if proto is not None:   # the JSON says which protocol and corridor the k is for
        rec["protocol"] = proto
        if rec.get("files", {}).get("json"):
            io.write_json(Path(rec["files"]["json"]), rec)
    return ExportResult(rec, strain_notes(rec.get("heights_m", []), scenes[0]))
