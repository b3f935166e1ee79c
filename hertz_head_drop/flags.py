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
}

_NAMES = "|".join(sorted(map(re.escape, OPTIONS), key=len, reverse=True))
# a keyword not inside a call or an attribute: not after a word character, '.', '(', ',' or ', '
_FLAG_TRUE = re.compile(rf"(?<![\w.(,])(?<!, )({_NAMES})=True\b")
_WITH_VALUE = re.compile(rf"(?<![\w.(,])(?<!, )({_NAMES})=(?=[^\s=])")


def for_command_line(text: str) -> str:
    """``text`` with each free-standing ``keyword=True`` as its flag and ``keyword=VALUE`` as
    ``--option VALUE``: ``"pass mass_kg=2.159 (kg)"`` -> ``"pass --mass 2.159 (kg)"``."""
    text = _FLAG_TRUE.sub(lambda m: OPTIONS[m.group(1)], text)
    return _WITH_VALUE.sub(lambda m: OPTIONS[m.group(1)] + " ", text)
