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

ENGINES = ("mujoco", "pybullet")
_EXPORT_HINT = "re-export it with: python calibration/export.py --engine {engine} --subject GROUP --out DIR"


class ParamsFileError(ValueError):
    """An exported parameter file that cannot be used (message says why and what to do)."""


class EngineVersionWarning(UserWarning):
    """The installed engine version differs from the one the parameters were tuned with."""


def installed_version(engine: str) -> str:
    if engine == "mujoco":
        import mujoco
        return mujoco.__version__
    from engines.pybullet_drop import pybullet_version
    return pybullet_version()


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

    engine: the engine the caller will use ('mujoco' or 'pybullet'); None accepts either.
    Required: mujoco -- ``solref`` (2), ``solimp`` (5), ``mass_kg``; pybullet --
    ``engine_parameters.contactStiffness``, ``engine_parameters.contactDamping``, ``mass_kg``.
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
    if not isinstance(doc, dict) or doc.get("engine") not in ENGINES:
        got = doc.get("engine") if isinstance(doc, dict) else type(doc).__name__
        raise ParamsFileError(f"{file}: 'engine' is {got!r}, expected one of {', '.join(ENGINES)}; "
                              "is this a file written by calibration/export.py?")
    eng = doc["engine"]
    if engine is not None and eng != engine:
        raise ParamsFileError(f"{file}: parameters are for {eng}, not {engine}; export {engine} parameters with: "
                              f"python calibration/export.py --engine {engine} ...")
    _number(doc, "mass_kg", file, eng)
    if eng == "mujoco":
        ref, imp = _number(doc, "solref", file, eng), _number(doc, "solimp", file, eng)
        if len(ref) != 2 or len(imp) != 5:
            raise ParamsFileError(f"{file}: solref needs 2 numbers and solimp 5, got {len(ref)} and {len(imp)}; "
                                  + _EXPORT_HINT.format(engine=eng))
    else:
        _number(doc, "engine_parameters.contactStiffness", file, eng)
        _number(doc, "engine_parameters.contactDamping", file, eng)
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


def scaled_solref(doc: dict[str, Any], mass_kg: float) -> tuple[float, float]:
    """MuJoCo solref for a head of ``mass_kg`` (negative solref is per unit mass: S' = S m/m')."""
    S, D = (float(v) for v in doc["solref"])
    if S >= 0:  # (timeconst, dampratio) form is mass-independent
        return S, D
    f = float(doc["mass_kg"]) / float(mass_kg)
    return S * f, D * f


def engine_for(doc: dict[str, Any], scene) -> tuple[Any, dict[str, Any]]:
    """An engine that runs ``scene`` with the file's parameters, and the parameters used.

    MuJoCo: solref rescaled to the scene's head mass (:func:`scaled_solref`), solimp as
    exported. PyBullet: contactStiffness from the exported speed law K = c v0^p at the
    scene's impact speed when the file has one, else the exported constant; contactDamping
    as exported (PyBullet's K is N/m, not per unit mass: a different head mass is not
    rescaled, and ``mass_matches`` says so).
    """
    m_file = float(doc["mass_kg"])
    used: dict[str, Any] = {"params_engine_version": doc.get("engine_version"),
                            "params_timestep_s": doc.get("timestep_s"), "params_mass_kg": m_file,
                            "mass_matches": math.isclose(m_file, scene.mass_kg, rel_tol=1e-6)}
    if doc["engine"] == "mujoco":
        from engines.mujoco_drop import MujocoEngine
        solref = scaled_solref(doc, scene.mass_kg)
        solimp = tuple(float(v) for v in doc["solimp"])
        used.update(solref=list(solref), solimp=list(solimp))
        return MujocoEngine(solref=solref, solimp=solimp), used
    from engines.pybullet_drop import PybulletEngine
    ep = doc["engine_parameters"]
    law = doc.get("stiffness_law")
    if law and all(k in law for k in ("c", "p")):
        K = float(law["c"]) * scene.v0_mps ** float(law["p"])
        used["stiffness_source"] = law.get("law", "speed law")
    else:
        K = float(ep["contactStiffness"])
        used["stiffness_source"] = "constant contactStiffness"
    used.update(contactStiffness=K, contactDamping=float(ep["contactDamping"]))
    return PybulletEngine(contact_stiffness=K, contact_damping=float(ep["contactDamping"]),
                          lateral_friction=float(ep.get("lateralFriction", 0.5))), used
