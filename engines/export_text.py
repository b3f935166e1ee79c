"""Text shared by every engine's export: achieved-error lines, the meets-target verdict,
file names, the overwrite guard and XML-safe comments (no simulator imported)."""
from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from hertz_head_drop.errors import HHDError
from hertz_head_drop.scenes.scene import DropScene

_ERR_KEYS = ("peak_accel_err_pct", "pulse_width_err_pct", "max_compression_err_pct")
_SHORT = {"peak_accel_err_pct": "peak", "pulse_width_err_pct": "pulse", "max_compression_err_pct": "compression"}


def xml_comment(text: str) -> str:
    """``text`` made safe inside an XML comment (which may not contain '--')."""
    while "--" in text:
        text = text.replace("--", "- -")
    return text


def achieved_line(achieved: list[dict]) -> str:
    """'0.15 m: peak -0.8 %, pulse +0.4 %, compression -0.2 %; ...' (errors vs Hertz)."""
    return "; ".join(f"{a['height_m']:g} m: " + ", ".join(f"{_SHORT[k]} {a[k]:+.2f} %" for k in _ERR_KEYS if k in a)
                     for a in achieved)


def target_verdict(achieved: list[dict], tol_pct: float) -> dict[str, Any]:
    """The worst |error| (%) over heights and peak/pulse/compression, against ``tol_pct``."""
    worst = max(((abs(a[k]), a["height_m"], k) for a in achieved for k in _ERR_KEYS if k in a), default=(math.nan, None, None))
    return {"tol_pct": float(tol_pct), "worst_err_pct": float(worst[0]), "worst_at_height_m": worst[1],
            "worst_metric": worst[2], "met": bool(worst[0] <= tol_pct)}


class ExportExistsError(HHDError, FileExistsError):
    """An export would replace files an earlier export wrote. The message names the API's
    ``force=True`` / ``out_dir``; a command words the fix as its ``--force`` / ``--out``
    (``hertz_head_drop.flags.for_command_line``)."""

    def __init__(self, what: str):
        self.what = what
        super().__init__(f"{what}; pass force=True to overwrite it, or choose another out_dir=...")


def refuse_overwrite(paths: dict[str, Path], force: bool) -> None:
    """:class:`ExportExistsError` (a FileExistsError) when any of ``paths`` exists and not
    ``force`` (names the file and, from the old JSON, the heights and timestep it was tuned at)."""
    if force:
        return
    existing = [p for p in paths.values() if p.exists()]
    if not existing:
        return
    what = ""
    try:
        old = json.loads(paths["json"].read_text())
        what = f" (tuned at heights {old.get('heights_m')} m, timestep {old.get('timestep_s')} s)"
    except (OSError, ValueError):
        pass
    raise ExportExistsError(f"{existing[0]} already exists{what}")


def file_stem(engine: str, scene: DropScene) -> str:
    """``mujoco_<head>`` on aluminium (the paper's plate), ``mujoco_<head>_<surface>`` elsewhere."""
    return f"{engine}_{scene.head.name}" + ("" if scene.surface.name == "aluminium" else f"_{scene.surface.name}")
