"""hertz-head-drop: does my physics-engine dummy reproduce how an infant's head responds
when it is dropped?

The package maps the repository's folders into one namespace (``pyproject.toml``):
``hertz_head_drop.scenes``, ``.engines``, ``.calibration``, ``.compare`` and ``.data``.
This folder itself holds only the front door: the public API (:mod:`.api`, re-exported
here), the console command (:mod:`.cli`) and atomic output writing (:mod:`.io`).

    >>> import hertz_head_drop as hhd
    >>> scene = hhd.drop_scene("neonate", "aluminium", height_m=0.30)
    >>> round(hhd.hertz(scene).metrics["peak_accel_g"], 1)
    56.1
"""
from __future__ import annotations

__version__ = "0.2.0"

# The package is found one way: installed. ``pip install -e .`` maps the checkout's folders
# (scenes/, engines/, ...) into this namespace (pyproject.toml's package-dir), so the checkout's
# scripts (``python compare/run_all.py``) run its own code; a wheel has them inside this folder.

_API = ("drop_scene", "hertz", "simulate", "calibrate", "drop", "export", "check_model", "run_all", "metrics", "example_model",
        "DropResult", "DropRecord", "ExportResult", "Calibration", "CalibrationRangeWarning", "CalibrationTargetWarning", "DropScene", "Head", "Surface", "EngineSettings",
        "HeadContact", "check_fall")


def __getattr__(name: str):  # the API is imported on first use: importing a subpackage stays cheap
    if name in _API:
        from hertz_head_drop import api
        return getattr(api, name)
    raise AttributeError(f"module 'hertz_head_drop' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + list(_API))


__all__ = list(_API)
