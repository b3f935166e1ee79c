"""The command layer's wording of the library's messages (issue 24, rule 5).

The library (scenes, engines, calibration, compare) words a fix with the API's keyword:
``pass allow_high=True to run it anyway``, ``give body=NAME or geom=NAME``. A command prints the
same sentence with its own options: ``pass --allow-high to run it anyway``, ``give --body NAME or
--geom NAME``. This table is the one place where an API keyword meets its command-line option;
:func:`for_command_line` applies it to an error line or a note before a command prints or writes
it. Only a keyword standing on its own is translated (not inside a call such as
``EngineSettings(timestep_s=...)``, which is Python the user types).
"""
from __future__ import annotations

import re

# API keyword -> command-line option (every command uses the same option for the same keyword)
OPTIONS: dict[str, str] = {
    "allow_high": "--allow-high",
    "height_m": "--height",
    "heights_m": "--heights",
    "mass_kg": "--mass",
    "force": "--force",
    "out_dir": "--out",
    "body": "--body",
    "geom": "--geom",
    "engine": "--engine",
    "timestep_s": "--timestep",
    "params": "--params",
    "impact_site": "--impact-site",
    "package_roots": "--package-root",
    "whole_model": "--whole-model",
    "restitution": "--restitution",
    "damping_formula": "--damping-formula",
    "subject": "--subject",
    "protocol": "--protocol",
    "scenarios": "--scenario",
    "floor": "--floor",
    "duration_s": "--duration",
    "apply": "--apply",
    "isolated_only": "--isolated-only",
    "quick": "--quick",
    "dask": "--dask",
    "surface": "--surface",
}

_NAMES = "|".join(sorted(map(re.escape, OPTIONS), key=len, reverse=True))
# a keyword not after a word character or '.' (an attribute, ``obj.mass_kg=1``) ...
_FLAG_TRUE = re.compile(rf"(?<![\w.])({_NAMES})=True\b")
_BARE = re.compile(rf"(?<![\w.])({_NAMES})=\.\.\.")
_WITH_VALUE = re.compile(rf"(?<![\w.])({_NAMES})=(?=[^\s=])")


def _in_call(text: str, at: int) -> bool:
    """... and not inside a call (Python the user types: ``EngineSettings(timestep_s=1e-4)``,
    ``hhd.export(..., force=True)``): an unclosed ``(`` before ``at`` that follows a name. A
    bracketed remark, ``(geom=NAME picks one)``, is text."""
    depth = 0
    for i in range(at - 1, -1, -1):
        if text[i] == ")":
            depth += 1
        elif text[i] == "(":
            if depth == 0:
                return i > 0 and (text[i - 1].isalnum() or text[i - 1] in "_.")
            depth -= 1
    return False


def _sub(pattern, text: str, option) -> str:
    return pattern.sub(lambda m: m.group(0) if _in_call(m.string, m.start()) else option(m.group(1)), text)


def for_command_line(text: str) -> str:
    """``text`` with each free-standing ``keyword=True`` as its flag and ``keyword=VALUE`` as
    ``--option VALUE``: ``"pass mass_kg=2.159 (kg)"`` -> ``"pass --mass 2.159 (kg)"``; a keyword
    named without a value (``keyword=...``) is the option alone: ``"give subject=..."`` ->
    ``"give --subject"``."""
    text = _sub(_FLAG_TRUE, text, OPTIONS.get)
    text = _sub(_BARE, text, OPTIONS.get)
    return _sub(_WITH_VALUE, text, lambda k: OPTIONS[k] + " ")
