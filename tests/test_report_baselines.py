"""Issue 25, the report's baselines: what a user who pastes the exported PyBullet URDF gets, beside
the report's tuned `pybullet` rows (which run the speed law, not the URDF)."""
from __future__ import annotations

import json

import pytest

from tests.helpers import require


@pytest.fixture(scope="module")
def p14m_urdf(tmp_path_factory):
    require("pybullet")
    from hertz_head_drop.compare.sections import pasted_urdf
    return pasted_urdf.compute(False, ["P14M"])


def test_pasted_urdf_rows_are_what_the_written_urdf_gives(p14m_urdf, tmp_path):
    """The independent value: `export --engine pybullet` writes the URDF and re-simulates the
    written file (its `urdf_check`); the section's constant K and departures must be those."""
    from hertz_head_drop import engines
    from hertz_head_drop.scenes.defaults import DEFAULT_TIMESTEP_S
    df = p14m_urdf
    heights = sorted({0.15, 0.3, 2.0})
    assert sorted(df.case) == sorted(f"P14M_aluminium_{round(h * 100)}cm" for h in heights)
    rec = engines.backend("pybullet").export("P14M", DEFAULT_TIMESTEP_S, heights, tmp_path / "exp")
    doc = json.loads(open(rec["files"]["json"]).read())
    K = doc["engine_parameters"]["contactStiffness"]
    assert df.urdf_contactStiffness_N_per_m.unique() == pytest.approx([K], rel=1e-9)
    by_h = {r["height_m"]: r for r in doc["urdf_check"]}
    for _, r in df.iterrows():
        h = {15: 0.15, 30: 0.3, 200: 2.0}[int(r.case.rsplit("_", 1)[1][:-2])]
        for q, e in (("peak_accel_g", "peak_accel_err_pct"), ("pulse_width_ms", "pulse_width_err_pct"),
                     ("max_compression_mm", "max_compression_err_pct")):
            assert r[f"{q}_urdf_dep_pct"] == pytest.approx(by_h[h][e], abs=0.01), (r.case, q)
    # the number: the pasted URDF errs by more than -26 % in peak at 2 m
    assert df.peak_accel_g_urdf_dep_pct.min() < -26.0


def test_pasted_urdf_section_stands_beside_the_speed_law_rows(p14m_urdf):
    """The report's `pybullet` rows (speed law) err less than the pasted URDF; the section shows
    both, from their own rows."""
    require("pybullet")
    from hertz_head_drop.compare import engine_runs
    from hertz_head_drop.compare.sections import by_name
    rows = engine_runs.run_engine("pybullet", subjects=["P14M"])["rows"]

    class Ctx:
        results = {"pasted_urdf": p14m_urdf, "engines_vs_hertz": {"rows": rows}}

        def get(self, s, k=None):
            r = self.results.get(s)
            return r if k is None or r is None else r.get(k)
    sec = by_name("pasted_urdf")
    md = "\n".join(sec.markdown(Ctx()))
    assert "## PyBullet as pasted: the exported URDF" in md
    line = next(ln for ln in md.splitlines() if ln.startswith("| P14M_aluminium_200cm"))
    cells = [c.strip() for c in line.strip("|").split("|")]
    speed = rows[(rows.case == "P14M_aluminium_200cm") & (rows.reference_kind == "hertz")
                 & (rows.metric == "peak_accel_g")].diff_pct.iloc[0]
    urdf = p14m_urdf.set_index("case").loc["P14M_aluminium_200cm", "peak_accel_g_urdf_dep_pct"]
    assert cells[3] == f"{urdf:+.2f}" and cells[4] == f"{speed:+.2f}"
    assert abs(urdf) > abs(speed) + 10          # the URDF is the worse of the two, by > 10 points
    glance = " ".join(sec.glance(Ctx()))
    assert f"peak {urdf:+.1f} %" in glance
