"""Report section "Hertz's small-strain range": the largest Hertz compression of every scenario
against the head radius and the suite's small-strain limit (``registry.SMALL_STRAIN_LIMIT``)."""
from __future__ import annotations

import pandas as pd

from hertz_head_drop.compare.report import md_table
from hertz_head_drop.compare.sections import Section
from hertz_head_drop.scenes import registry


def strain_table() -> pd.DataFrame:
    """Max Hertz compression / head radius per scenario, largest first."""
    from hertz_head_drop.engines.hertz import HertzEngine
    rows = []
    for s in registry.scenarios():
        d = HertzEngine().peaks(s).max_compression_m
        rows.append({"scenario": s.name, "max_compression_mm": round(d * 1e3, 2), "radius_mm": round(s.head.radius_m * 1e3, 2),
                     "compression_over_radius_pct": round(d / s.head.radius_m * 100, 1)})
    return pd.DataFrame(rows).sort_values("compression_over_radius_pct", ascending=False)


def strain_md() -> list[str]:
    df = strain_table()
    lim = registry.SMALL_STRAIN_LIMIT * 100
    over = df[df.compression_over_radius_pct > lim]
    top = df.iloc[0]
    neo2 = df[df.scenario.str.endswith("_200cm") & df.scenario.map(
        lambda n: registry.subject_record(registry.scenario(n).head.name)["group"] == "neonate")]
    span = (f"{neo2.compression_over_radius_pct.min():.0f}-{neo2.compression_over_radius_pct.max():.0f} %"
            if len(neo2) else "n/a")
    return ["## Hertz's small-strain range", "",
            f"Hertz's law assumes small strain; this suite warns past a compression of {lim:.0f} % of the head radius "
            "(elastomer spheres follow Hertz up to about 10 % of the diameter, Tatara 1991). "
            f"{len(over)} of {len(df)} scenarios pass it; the largest is {top.scenario} at "
            f"{top.compression_over_radius_pct:.1f} % ({top.max_compression_mm:.1f} mm on a {top.radius_mm:.1f} mm "
            f"radius): the soft neonate heads at 2 m reach {span} of their radius, far outside the range the law "
            "was derived for, so their numbers (the paper's and every engine's) are extrapolations.", "",
            md_table(over.head(40)), ""]


def markdown(ctx) -> list[str]:
    # (shown with the reproduction, whose scenarios these are)
    return strain_md() if ctx.get("paper_reproduction") is not None else []


SECTION = Section("small_strain", "Hertz's small-strain range", report_order=100, markdown=markdown)
