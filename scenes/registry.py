"""Registry of the paper's subjects, surfaces and drop scenarios.

Subjects and surfaces are read from ``data/subjects.csv`` and ``data/surfaces.csv``
(each value carries its provenance there). Scenarios are the paper's studies, tagged by
study and table: the Aprica dummy on steel (Table 2), its +-25 % sensitivity cases
(Tables 3-4), every age group and subject at 15 cm, 30 cm and 2 m on aluminium
(Tables 5-9), and the 5-month head on concrete and hard foam (Table 11).
"""
from __future__ import annotations

import csv
import math
from dataclasses import replace
from functools import lru_cache
from importlib import resources
from pathlib import Path

from hertz_head_drop.scenes.scene import DropScene, EngineSettings, Head, SceneError, Surface

# the package's data (data/ in a checkout, hertz_head_drop/data in an installed wheel)
DATA_DIR = Path(str(resources.files("hertz_head_drop.data")))


def data_file(name: str) -> Path:
    """Path of one of the package's data files (``data/NAME``)."""
    return DATA_DIR / name

# command-line aliases: the paper's age-group names for its single-subject groups
ALIASES = {"5mo": "P12M", "6mo": "P12M", "9mo": "P14M", "11mo": "P15F"}
GROUPS = ("neonate", "5mo", "9mo", "11mo")
NEONATES = ("P03M", "P05F", "P06M", "P07M", "P08M", "P13F")
INFANT_HEIGHTS_M = (0.15, 0.30, 2.0)
SOFT_SURFACE_HEIGHTS_M = (0.20, 0.30, 0.40, 0.60)  # Table 11
APRICA_HEIGHT_M = 0.376                             # Methods 2, Table 2
SENSITIVITY = 0.25                                  # +-25 % on E and R (Tables 3-4)

# Plausibility limits, checked by every command that takes a drop height.
# 3 m is 1.5x the tallest drop the paper's law was fitted or checked on (2 m, Table 9)
# and covers falls from furniture, stairs and a carer's arms; a height above it is far
# more often a unit slip (--height 30 meaning cm gives a 30 m drop) than a real case.
MAX_PLAUSIBLE_HEIGHT_M = 3.0
# A head mass given on a command line above this is refused: it is almost surely grams
# (--mass 2159 for a 2.159 kg head). 50 kg is 11x the heaviest head in data/ (Hybrid III
# 50th male, 4.54 kg) and 5x the heaviest effective mass measured for a head-first fall of a
# whole infant body (MIMo, 10.27 kg; see calibrating at m_eff), while any head the suite
# models written in grams is >= 534 (the neonate's 0.534 kg).
MAX_PLAUSIBLE_HEAD_MASS_KG = 50.0
# Hertz's law is a small-strain result (contact radius a = sqrt(R d) << R, half-space).
# Compression tests of elastomer spheres (Tatara 1991, J. Eng. Mater. Technol. 113) follow
# Hertz up to about 10 % of the diameter, i.e. 20 % of the radius (a/R = 0.45), and stiffen
# beyond it; a Hertz number past that compression is an extrapolation.
SMALL_STRAIN_LIMIT = 0.20                           # max compression / head radius


class ImplausibleHeightError(SceneError):
    """A drop height above MAX_PLAUSIBLE_HEIGHT_M without an explicit override."""


def _given(option: str, value: str) -> str:
    """``option`` given ``value``: an API keyword as ``heights_m=2`` (a command words it as its
    flag, hertz_head_drop/flags.py), a label such as ``protocol heights`` as ``protocol heights 2``."""
    return f"{option}={value}" if option.isidentifier() else f"{option} {value}"


def check_height(height_m: float, allow_high: bool = False, option: str = "height_m") -> float:
    """``height_m`` (m) unchanged, or :class:`ImplausibleHeightError` when it exceeds
    :data:`MAX_PLAUSIBLE_HEIGHT_M` and ``allow_high`` is False (the message names the
    value, the limit and the fix)."""
    h = float(height_m)
    if h > MAX_PLAUSIBLE_HEIGHT_M and not allow_high:
        raise ImplausibleHeightError(
            f"{_given(option, f'{h:g}')} m is above the plausible limit of {MAX_PLAUSIBLE_HEIGHT_M:g} m for an "
            f"infant head drop (heights are in metres: 30 cm is {_given(option, '0.3')}); pass allow_high=True to "
            "run it anyway")
    return h


class ImplausibleMassError(SceneError):
    """A command-line head mass above MAX_PLAUSIBLE_HEAD_MASS_KG (a mass in grams, most likely)."""


def check_mass(mass_kg: float | None, option: str = "mass_kg") -> float | None:
    """``mass_kg`` unchanged (None stays None), or :class:`ImplausibleMassError` above
    :data:`MAX_PLAUSIBLE_HEAD_MASS_KG` (the message names the value and the fix)."""
    if mass_kg is None or not float(mass_kg) > MAX_PLAUSIBLE_HEAD_MASS_KG:
        return mass_kg
    m = float(mass_kg)
    raise ImplausibleMassError(
        f"{_given(option, f'{m:g}')} kg is above the plausible limit of {MAX_PLAUSIBLE_HEAD_MASS_KG:g} kg for a "
        f"head (masses are in kg: {m:g} g is {_given(option, f'{m / 1000:g}')})")


def strain_note(max_compression_m: float, radius_m: float) -> str | None:
    """A one-line warning when compression / radius passes :data:`SMALL_STRAIN_LIMIT`, else None."""
    ratio = float(max_compression_m) / float(radius_m)
    if not ratio > SMALL_STRAIN_LIMIT:
        return None
    return (f"compression {max_compression_m * 1e3:.1f} mm is {ratio * 100:.0f} % of the head radius "
            f"{radius_m * 1e3:.1f} mm, past Hertz's small-strain range ({SMALL_STRAIN_LIMIT * 100:.0f} %): "
            "the law is extrapolated here")


@lru_cache(maxsize=None)
def table(name: str):
    """The one reader of the paper's data tables as frames: ``data/<name>.csv`` as a pandas
    DataFrame (pandas parses each number as Python's ``float`` does: checked for every value of
    ``infant_drop_tests.csv``). Used by the report (``compare.reproduce.load``) and the protocols'
    infant corridors, so that each table has one reader."""
    import pandas as pd
    return pd.read_csv(data_file(f"{name}.csv"))


def _subject_rows() -> dict[str, dict[str, str]]:
    with open(data_file("subjects.csv"), newline="") as f:
        return {r["name"]: r for r in csv.DictReader(f)}


@lru_cache(maxsize=None)
def _surface_rows() -> dict[str, dict[str, str]]:
    with open(data_file("surfaces.csv"), newline="") as f:
        return {r["name"]: r for r in csv.DictReader(f)}


def subject_names() -> list[str]:
    return list(_subject_rows()) + list(ALIASES)


def canonical_subject(name: str) -> str:
    """The subjects.csv name of a subject or alias, matched case-insensitively
    (``Neonate``, ``p14m`` and ``9MO`` are accepted)."""
    by_lower = {n.lower(): n for n in _subject_rows()}
    by_lower.update({a.lower(): t for a, t in ALIASES.items()})
    found = by_lower.get(str(name).strip().lower())
    if found is None:
        raise SceneError(f"unknown subject {name!r}; valid subjects: {', '.join(subject_names())}")
    return found


def subject_record(name: str) -> dict[str, str]:
    """The subjects.csv row (values with provenance) of a subject or alias."""
    return dict(_subject_rows()[canonical_subject(name)])


def subject(name: str, stiffness_from: str = "table") -> Head:
    """Head of a subject. ``stiffness_from='table'`` fixes k to subjects.csv's value
    (when it has one); ``'materials'`` lets Eq. 2 derive k from E, R and the surface."""
    r = subject_record(name)
    k = r["stiffness_N_per_m1.5"]
    fixed = float(k) if (k and stiffness_from == "table") else None
    if stiffness_from not in ("table", "materials"):
        raise SceneError(f"stiffness_from = {stiffness_from!r}; valid: 'table', 'materials'")
    return Head(name=r["name"], mass_kg=float(r["mass_kg"]), radius_m=float(r["radius_m"]),
                modulus_Pa=float(r["modulus_Pa"]), poisson=float(r["poisson"]),
                stiffness_N_per_m1p5=fixed)


def surface_names() -> list[str]:
    return list(_surface_rows())


def canonical_surface(name: str) -> str:
    """The surfaces.csv name of a surface, case-insensitive; 'aluminum' is 'aluminium'."""
    rows = _surface_rows()
    key = str(name).strip().lower().replace("-", "_").replace(" ", "_")
    key = "aluminium" if key == "aluminum" else key
    found = {n.lower(): n for n in rows}.get(key)
    if found is None:
        raise SceneError(f"unknown surface {name!r}; valid surfaces: {', '.join(rows)}")
    return found


def surface(name: str) -> Surface:
    rows = _surface_rows()
    name = canonical_surface(name)
    r = rows[name]
    return Surface(name=name, modulus_Pa=float(r["modulus_Pa"]), poisson=float(r["poisson"]),
                   radius_m=math.inf if r["radius_m"] == "inf" else float(r["radius_m"]))


def drop(subject_name: str, surface_name: str = "aluminium", height_m: float = 0.30,
         settings: EngineSettings | None = None, tags: tuple[str, ...] = (), name: str | None = None) -> DropScene:
    """A drop scene for a registry subject. On a surface other than aluminium the
    head's k is re-derived from its materials (Eq. 2), as the paper did for Table 11."""
    surf = surface(surface_name)
    rigid_reference = surf.name == "aluminium"
    head = subject(subject_name, stiffness_from="table" if rigid_reference else "materials")
    name = name or f"{head.name}_{surf.name}_{round(height_m * 100):d}cm"
    return DropScene(name=name, head=head, surface=surf, height_m=height_m,
                     settings=settings or EngineSettings(), tags=tuple(tags))


def _build() -> dict[str, DropScene]:
    out: dict[str, DropScene] = {}

    def add(s: DropScene) -> None:
        out[s.name] = s

    base = drop("aprica", "steel", APRICA_HEIGHT_M, tags=("aprica", "dummy", "table2", "sensitivity_base"),
                name="aprica_steel_base")
    add(base)
    for sign, label in ((1, "plus25"), (-1, "minus25")):
        f = 1 + sign * SENSITIVITY
        add(replace(base, name=f"aprica_steel_E_{label}", tags=("aprica", "dummy", "sensitivity", "table3"),
                    head=replace(base.head, modulus_Pa=base.head.modulus_Pa * f)))
        add(replace(base, name=f"aprica_steel_R_{label}", tags=("aprica", "dummy", "sensitivity", "table4"),
                    head=replace(base.head, radius_m=base.head.radius_m * f)))
    for subj in ("neonate",) + NEONATES + ("P12M", "P14M", "P15F"):
        group = subject_record(subj)["group"]
        for h in INFANT_HEIGHTS_M:
            tags = ["infant", group, "aluminium", f"h{round(h * 100):d}cm"]
            if subj == "neonate" or subj in NEONATES:
                tags.append("neonate_individual" if subj in NEONATES else "group")
                if h < 1.0:
                    tags.append("table5" if h == 0.15 else "table6")
                    if subj == "neonate":
                        tags.append("table12")
            else:
                tags.append("group")
                tags.append({0.15: "table7", 0.30: "table8", 2.0: "table9"}[h])
                if h < 1.0:
                    tags.append({"P12M": "table13", "P14M": "table14", "P15F": "table15"}[subj])
            add(drop(subj, "aluminium", h, tags=tuple(tags)))
    for surf in ("concrete", "hard_foam"):
        for h in SOFT_SURFACE_HEIGHTS_M:
            add(drop("P12M", surf, h, tags=("soft_surface", "5mo", surf, "table11")))
    return out


@lru_cache(maxsize=None)
def _scenarios() -> dict[str, DropScene]:
    return _build()


def scenario_names(tag: str | None = None) -> list[str]:
    return [n for n, s in _scenarios().items() if tag is None or tag in s.tags]


def scenario(name: str) -> DropScene:
    try:
        return _scenarios()[name]
    except KeyError:
        raise SceneError(f"unknown scenario {name!r}; see scenes.registry.scenario_names()") from None


def scenarios(tag: str | None = None) -> list[DropScene]:
    return [s for s in _scenarios().values() if tag is None or tag in s.tags]
