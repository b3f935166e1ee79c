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

from pathlib import Path

__version__ = "0.2.0"

# In a checkout the layout's folders (scenes/, engines/, ...) sit beside this one; listing
# the checkout on the package path lets ``python compare/run_all.py`` run the checkout's own
# code without an install. An installed wheel has them inside this folder instead.
_CHECKOUT = Path(__file__).resolve().parent.parent
if (_CHECKOUT / "pyproject.toml").is_file() and (_CHECKOUT / "scenes" / "__init__.py").is_file():
    __path__.append(str(_CHECKOUT))

_API = ("drop_scene", "hertz", "simulate", "calibrate", "export", "check_model", "run_all", "metrics", "example_model",
        "DropResult", "Calibration", "CalibrationRangeWarning", "DropScene", "Head", "Surface", "EngineSettings")


def __getattr__(name: str):  # the API is imported on first use: importing a subpackage stays cheap
    if name in _API:
        from hertz_head_drop import api
        return getattr(api, name)
    raise AttributeError(f"module 'hertz_head_drop' has no attribute {name!r}")


def __dir__():
    return sorted(list(globals()) + list(_API))


__all__ = list(_API)
