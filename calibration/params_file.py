"""Read an exported parameter JSON (calibration/export.py) back, checked.

Every exported file names the engine and the engine version it was tuned with
(``engine``, ``engine_version``). A contact law tuned on one version may not hold on
another (MuJoCo's solver and PyBullet's contact model change between releases), so
:func:`load` warns (:class:`EngineVersionWarning`) when the installed version differs,
and refuses a file that is missing, not JSON, for another engine, or lacks the numbers
it needs, with a one-line :class:`ParamsFileError` naming the problem and the fix.
"""
from __future__ import annotations

import json
import math
import warnings
from pathlib import Path
from typing import Any

from hertz_head_drop import engines
from hertz_head_drop.errors import HHDError

_EXPORT_HINT = "re-export it with: python calibration/export.py --engine {engine} --subject GROUP --out DIR"


class ParamsFileError(HHDError, ValueError):
    """An exported parameter file that cannot be used (message says why and what to do)."""


class EngineVersionWarning(UserWarning):
    """The installed engine version differs from the one the parameters were tuned with."""


def exporting_engines() -> tuple[str, ...]:
    """The engines whose parameters can be exported and read back."""
    return tuple(b.name for b in engines.backends() if b.offers("export"))


def installed_version(engine: str) -> str:
    return engines.backend(engine).version()


def _number(doc: dict, path: str, file: Path, engine: str) -> float:
    cur: Any = doc
    for key in path.split("."):
        if not isinstance(cur, dict) or key not in cur:
            raise ParamsFileError(f"{file}: missing '{path}' for a {engine} parameter file; "
                                  + _EXPORT_HINT.format(engine=engine))
        cur = cur[key]
    vals = cur if isinstance(cur, list) else [cur]
    try:
        ok = all(math.isfinite(float(v)) for v in vals)
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise ParamsFileError(f"{file}: '{path}' = {cur!r} is not a finite number (list); "
                              + _EXPORT_HINT.format(engine=engine))
    return cur


def load(path: str | Path, engine: str | None = None) -> dict[str, Any]:
    """The exported parameters of ``path`` as a dict, validated; warns on a version change.

    engine: the engine the caller will use (e.g. 'mujoco'); None accepts any exporting engine.
    Required: ``mass_kg`` and the numbers the engine's backend checks
    (:meth:`EngineBackend.check_params`; e.g. MuJoCo ``solref`` (2) and ``solimp`` (5),
    PyBullet ``engine_parameters.contactStiffness`` and ``contactDamping``).
    """
    file = Path(path)
    if not file.is_file():
        raise ParamsFileError(f"parameter file {str(file)!r} not found; "
                              + _EXPORT_HINT.format(engine=engine or "mujoco"))
    try:
        doc = json.loads(file.read_text(encoding="utf-8"))
    except UnicodeDecodeError:
        raise ParamsFileError(f"{file}: not a text (JSON) file; " + _EXPORT_HINT.format(engine=engine or "mujoco")) from None
    except json.JSONDecodeError as e:
        raise ParamsFileError(f"{file}: not valid JSON (line {e.lineno}, column {e.colno}: {e.msg}); "
                              + _EXPORT_HINT.format(engine=engine or "mujoco")) from None
    known = exporting_engines()
    if not isinstance(doc, dict) or doc.get("engine") not in known:
        got = doc.get("engine") if isinstance(doc, dict) else type(doc).__name__
        raise ParamsFileError(f"{file}: 'engine' is {got!r}, expected one of {', '.join(known)}; "
                              "is this a file written by calibration/export.py?")
    eng = doc["engine"]
    if engine is not None and eng != engine:
        raise ParamsFileError(f"{file}: parameters are for {eng}, not {engine}; export {engine} parameters with: "
                              f"python calibration/export.py --engine {engine} ...")
    _number(doc, "mass_kg", file, eng)
    try:  # the engine's own numbers
        engines.backend(eng).check_params(doc, lambda key: _number(doc, key, file, eng))
    except ParamsFileError:
        raise
    except ValueError as e:
        raise ParamsFileError(f"{file}: {e}; " + _EXPORT_HINT.format(engine=eng)) from None
    tuned = doc.get("engine_version")
    have = installed_version(eng)
    if tuned is None:
        warnings.warn(f"{file}: no engine_version recorded; cannot tell whether {eng} {have} reproduces it. "
                      "Verify with python compare/drop.py --params FILE", EngineVersionWarning, stacklevel=2)
    elif str(tuned) != have:
        warnings.warn(f"{file}: tuned with {eng} {tuned}, installed {eng} is {have}; the contact law may differ. "
                      f"Re-check with python compare/drop.py --engine {eng} --params {file} (its errors vs Hertz), "
                      "or re-export", EngineVersionWarning, stacklevel=2)
    return doc


def engine_for(doc: dict[str, Any], scene) -> tuple[Any, dict[str, Any]]:
    """An engine that runs ``scene`` with the file's parameters, and the parameters used
    (the engine's :meth:`EngineBackend.engine_for_params`, e.g. MuJoCo rescales solref to
    the scene's head mass; PyBullet takes the exported speed law at the scene's speed)."""
    return engines.backend(doc["engine"]).engine_for_params(doc, scene)



class ExtrapolationWarning(UserWarning):
    """A parameter file used outside the heights, timestep, mass or surface it was tuned for."""


def extrapolation_notes(doc: dict[str, Any], scene) -> list[str]:
    """Why ``scene`` lies outside what the exported ``doc`` was tuned for, one line each
    (empty when it lies inside): a drop height outside the file's ``heights_m`` range (or,
    for a one-height file, any other height), another timestep, another head mass, another
    surface. The file's achieved errors hold only inside."""
    notes = []
    hs = [float(h) for h in doc.get("heights_m") or []]
    h = float(scene.drop_height_m)
    if hs:
        lo, hi = min(hs), max(hs)
        outside = (abs(h - lo) > 1e-9 * max(1.0, lo)) if len(set(hs)) == 1 else not (lo * (1 - 1e-9) <= h <= hi * (1 + 1e-9))
        if outside:
            where = f"{lo:g} m only" if len(set(hs)) == 1 else f"{lo:g}-{hi:g} m"
            notes.append(f"height {h:g} m lies outside the file's tuned heights ({where}); its achieved errors do "
                         "not cover it: re-export with heights_m=... including it")
    dt_file = doc.get("timestep_s")
    dt = float(scene.settings.timestep_s)
    if dt_file is not None and not math.isclose(float(dt_file), dt, rel_tol=1e-9):
        notes.append(f"timestep {dt:g} s differs from the file's tuned timestep {float(dt_file):g} s; the contact "
                     f"law holds only there: use timestep_s={float(dt_file):g} or re-export at {dt:g}")
    m_file = doc.get("mass_kg")
    if m_file is not None and not math.isclose(float(m_file), scene.mass_kg, rel_tol=1e-6):
        notes.append(f"head mass {scene.mass_kg:g} kg differs from the file's {float(m_file):g} kg (the engine's "
                     "mass rule is applied, but the fit was not made at this mass)")
    surf = doc.get("surface")
    if surf is not None and str(surf) != scene.surface.name:
        notes.append(f"surface {scene.surface.name!r} differs from the file's {surf!r}")
    return notes


def warn_extrapolation(doc: dict[str, Any], scene, file: str | Path = "parameter file") -> list[str]:
    """:func:`extrapolation_notes`, each also issued as an :class:`ExtrapolationWarning`."""
    notes = extrapolation_notes(doc, scene)
    for n in notes:
        warnings.warn(f"{file}: {n}", ExtrapolationWarning, stacklevel=2)
    return notes
