"""The certification drop protocols of data/protocols.csv as typed records, and the Hertz
stiffness their peak corridors admit (used by calibration/export.py --protocol and by
compare/protocols.py, which grades drops against them).

An elastic head of mass m dropped from h with gravity during contact (m x'' = m g - k x^1.5,
engines.hertz) has a peak contact acceleration a(k/m, v0) that grows with k, so a corridor
[low, high] g maps to one interval of k (root finding on the closed form); the corridor's
middle is the k whose exact peak is (low + high) / 2.
"""
from __future__ import annotations

import csv
import math
from dataclasses import dataclass, field

from scipy import integrate, optimize

from hertz_head_drop.engines.hertz import peaks_gravity
from hertz_head_drop.scenes import G_MPS2, SceneError, registry

PROTOCOLS_CSV = "protocols.csv"
K_BRACKET_N_PER_M1P5 = (1.0, 1e13)   # search interval of k, N/m^1.5


class ProtocolError(SceneError):
    """Unknown protocol or an input the protocol cannot use (one line, with the fix)."""


def _f(s: str) -> float | None:
    return float(s) if str(s).strip() not in ("", "nan") else None


@dataclass(frozen=True)
class Protocol:
    """One certification drop (SI; accelerations in g, times in ms as the CFR states them)."""

    name: str
    title: str
    regulation: str
    dummy: str
    heights_m: tuple[float, ...]
    height_tol_m: float | None
    surface: str
    sites: tuple[str, ...]
    peak_low_g: float | None
    peak_high_g: float | None
    unimodal: bool
    ringing_max_frac: float | None
    offaxis_axis: str
    offaxis_max_g: float | None
    duration_level_g: float | None
    duration_min_ms: float | None
    duration_max_ms: float | None
    cfc: float
    head_mass_kg: float | None
    sources: dict = field(default_factory=dict)
    note: str = ""

    @property
    def uses_subject_corridor(self) -> bool:
        """The corridor is an infant age group's test mean +- 1 SD (needs --subject)."""
        return self.peak_low_g is None

    def corridor(self, height_m: float, subject: str | None = None) -> tuple[float, float, str]:
        """(low, high, source) of the peak resultant, g, at ``height_m``."""
        if not self.uses_subject_corridor:
            return self.peak_low_g, self.peak_high_g, f"{self.regulation}: {self.peak_low_g:g}-{self.peak_high_g:g} g"
        if subject is None:
            raise ProtocolError(f"protocol={self.name}: the corridor is an age group's (test mean +- 1 SD); "
                                f"give subject=... ({', '.join(registry.GROUPS)})")
        return infant_corridor(subject, height_m)


def infant_corridor(subject: str, height_m: float) -> tuple[float, float, str]:
    """The all-direction infant test mean +- 1 SD of the peak acceleration (data/infant_drop_tests.csv)."""
    want = registry.canonical_subject(subject)
    d = registry.table("infant_drop_tests")        # the table's one reader (the report reads it there too)
    for r in d[(d.kind == "test") & (d.direction == "all") & (d.quantity == "peak_accel_g")].itertuples():
        if math.isclose(float(r.height_m), height_m) and not math.isnan(r.sd) \
                and registry.canonical_subject(r.subject) == want:
            m, sd = float(r.mean), float(r.sd)
            return m - sd, m + sd, f"{r.table}: {want} test {m:g} +- {sd:g} g"
    raise ProtocolError(f"no infant corridor for subject {subject!r} at {height_m:g} m (the paper prints no SD "
                        "there); use subject=neonate, or a protocol with a stated corridor")


def load() -> dict[str, Protocol]:
    """Every protocol of data/protocols.csv by name."""
    out = {}
    with open(registry.data_file(PROTOCOLS_CSV), newline="") as f:
        for r in csv.DictReader(f):
            out[r["name"]] = Protocol(
                name=r["name"], title=r["title"], regulation=r["regulation"], dummy=r["dummy"],
                heights_m=tuple(float(h) for h in r["heights_m"].split(";")), height_tol_m=_f(r["height_tol_m"]),
                surface=r["surface"], sites=tuple(r["site"].split(";")),
                peak_low_g=_f(r["peak_low_g"]), peak_high_g=_f(r["peak_high_g"]),
                unimodal=r["unimodal"].strip().lower() == "true", ringing_max_frac=_f(r["ringing_max_frac"]),
                offaxis_axis=r["offaxis_axis"], offaxis_max_g=_f(r["offaxis_max_g"]),
                duration_level_g=_f(r["duration_level_g"]), duration_min_ms=_f(r["duration_min_ms"]),
                duration_max_ms=_f(r["duration_max_ms"]), cfc=float(r["cfc"]), head_mass_kg=_f(r["head_mass_kg"]),
                sources={k[:-len("_source")]: v for k, v in r.items() if k.endswith("_source")}, note=r["note"])
    return out


def get(name: str) -> Protocol:
    protos = load()
    key = str(name).strip().lower().replace("-", "_")
    if key not in protos:
        raise ProtocolError(f"unknown protocol={name!r}; valid: {', '.join(protos)} (or protocol=list)")
    return protos[key]


def list_text() -> str:
    """The protocols, their set-up and limits, and the source of each number."""
    L = []
    for p in load().values():
        lim = (f"peak {p.peak_low_g:g}-{p.peak_high_g:g} g" if not p.uses_subject_corridor else
               "peak: the age group's corridor (test mean +- 1 SD)")
        if p.unimodal:
            lim += "; unimodal"
        if p.ringing_max_frac is not None:
            lim += f"; ringing < {p.ringing_max_frac * 100:g} % of peak"
        if p.duration_level_g is not None:
            lim += f"; >= {p.duration_level_g:g} g for {p.duration_min_ms:g}-{p.duration_max_ms:g} ms"
        if p.offaxis_max_g is not None:
            lim += f"; {p.offaxis_axis} <= {p.offaxis_max_g:g} g"
        tol = f" +- {p.height_tol_m * 1e3:g} mm" if p.height_tol_m else ""
        L += [f"{p.name}: {p.title} ({p.regulation})",
              f"  drop {', '.join(f'{h:g}' for h in p.heights_m)} m{tol} onto {p.surface}, site {', '.join(p.sites)}, "
              f"CFC {p.cfc:g}; {lim}"]
        L += [f"  source {k}: {v}" for k, v in p.sources.items()]
        L += [f"  not checked: {p.note}", ""]
    return "\n".join(L)


def _v0(height_m: float) -> float:
    return math.sqrt(2 * G_MPS2 * height_m)


def hertz_peak_g(mass_kg: float, k: float, height_m: float) -> float:
    """Exact peak contact acceleration (g) of the elastic Hertz drop with gravity."""
    return float(peaks_gravity(mass_kg, k, _v0(height_m), G_MPS2).peak_accel_mps2) / G_MPS2


def k_for_peak(mass_kg: float, peak_g: float, height_m: float) -> float:
    """The k (N/m^1.5) whose exact elastic peak (gravity kept) is ``peak_g`` at ``height_m``."""
    f = lambda lk: hertz_peak_g(mass_kg, math.exp(lk), height_m) - peak_g  # noqa: E731
    lo, hi = (math.log(b) for b in K_BRACKET_N_PER_M1P5)
    return math.exp(optimize.brentq(f, lo, hi, xtol=1e-12, rtol=1e-12))


def hertz_time_at_or_above_ms(mass_kg: float, k: float, height_m: float, level_g: float) -> float:
    """Exact time (ms) the elastic Hertz drop's contact acceleration k x^1.5 / m (gravity kept)
    lies at or above ``level_g``: twice the time from compression x_L = (m level / k)^(2/3) to the
    maximum d, t = int dx / v(x) with v^2 = v0^2 + 2 g x - (4/5)(k/m) x^2.5 (x = d - u^2 removes
    the endpoint singularity). Unfiltered."""
    km, v0 = k / mass_kg, _v0(height_m)
    d = float(peaks_gravity(mass_kg, k, v0, G_MPS2).max_compression_m)
    x_l = (level_g * G_MPS2 / km) ** (2.0 / 3.0)
    if x_l >= d:
        return 0.0
    v2 = lambda x: v0 * v0 + 2 * G_MPS2 * x - 0.8 * km * x ** 2.5  # noqa: E731
    slope = 2 * km * d ** 1.5 - 2 * G_MPS2   # v^2 ~ slope u^2 near the maximum

    def f(u):
        return 2 * u / math.sqrt(max(v2(d - u * u), 1e-300)) if u > 0 else 2 / math.sqrt(slope)
    half, _ = integrate.quad(f, 0.0, math.sqrt(d - x_l), epsabs=0.0, epsrel=1e-10, limit=200)
    return 2e3 * half


def duration_rule_reach(p: Protocol, mass_kg: float = 1.0, subject: str | None = None) -> list[dict] | None:
    """Whether an elastic Hertz head inside the protocol's peak corridor can meet its duration
    rule: per height, the exact time at or above the level (ms) at the corridor's low and high
    ends and the smallest and largest over the corridor (k/m only decides peak and shape, so the
    mass does not change the answer); None when the protocol has no duration rule."""
    if p.duration_level_g is None:
        return None
    rows = []
    for h in p.heights_m:
        lo, hi, _ = p.corridor(h, subject)
        durs = [hertz_time_at_or_above_ms(mass_kg, k_for_peak(mass_kg, a, h), h, p.duration_level_g)
                for a in [lo + (hi - lo) * i / 20 for i in range(21)]]
        rows.append({"height_m": h, "corridor_low_g": lo, "corridor_high_g": hi,
                     "duration_at_low_ms": durs[0], "duration_at_high_ms": durs[-1],
                     "duration_min_ms": min(durs), "duration_max_ms": max(durs),
                     "reachable": bool(max(durs) >= p.duration_min_ms and min(durs) <= p.duration_max_ms)})
    return rows


def corridor_middle_k(p: Protocol, mass_kg: float, subject: str | None = None) -> tuple[float, list[dict]]:
    """k (N/m^1.5) for the corridor's middle at every height (geometric mean over heights when
    there are several) and, per height, the corridor and its k range."""
    if not (mass_kg and mass_kg > 0 and math.isfinite(mass_kg)):
        raise ProtocolError(f"mass_kg={mass_kg!r}: give the head's mass in kg (> 0), e.g. mass_kg=4.54")
    rows = []
    for h in p.heights_m:
        lo, hi, src = p.corridor(h, subject)
        rows.append({"height_m": h, "corridor_low_g": lo, "corridor_high_g": hi, "corridor_source": src,
                     "k_low_N_per_m1p5": k_for_peak(mass_kg, lo, h), "k_high_N_per_m1p5": k_for_peak(mass_kg, hi, h),
                     "k_mid_N_per_m1p5": k_for_peak(mass_kg, 0.5 * (lo + hi), h)})
    k = math.exp(sum(math.log(r["k_mid_N_per_m1p5"]) for r in rows) / len(rows))
    return k, rows
