"""Issue 25, the report's baselines: what a user who pastes the exported PyBullet URDF gets, beside
the report's tuned `pybullet` rows (which run the speed law, not the URDF)."""
from __future__ import annotations

import json
import math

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


# -- the untuned baseline: each engine's default contact ------------------------------------
def _trace(t, x, f):
    import numpy as np
    return {"t_s": np.asarray(t, float), "x_m": np.asarray(x, float), "force_N": np.asarray(f, float)}


def test_default_contact_analysis_on_hand_built_traces():
    """Peak, compression, pulse and HIC15 of a half-sine contact of known width; a contact that
    never ends has no pulse width."""
    import numpy as np
    from hertz_head_drop.compare.sections.untuned_defaults import analyse
    from hertz_head_drop.scenes import G_MPS2
    m, tau, peak_g, dt = 2.0, 0.01, 50.0, 1e-5
    t = np.arange(-0.001, 0.02, dt)
    on = (t >= 0) & (t <= tau)
    a = np.where(on, peak_g * np.sin(np.pi * np.clip(t, 0, tau) / tau), 0.0)
    x = np.where(on, 0.004 * np.sin(np.pi * np.clip(t, 0, tau) / tau), -1e-3 * (t - tau))
    r = analyse(_trace(t, x, a * G_MPS2 * m), m, 0.05)
    assert r["peak_accel_g"] == pytest.approx(peak_g, rel=1e-6)
    assert r["pulse_width_ms"] == pytest.approx(tau * 1e3, abs=dt * 1e3)
    assert r["max_compression_mm"] == pytest.approx(4.0, rel=1e-6)
    # HIC of a half sine with the window free (10 ms < 15 ms): the closed-form optimum, within sampling
    from scipy import integrate, optimize

    def hic_of(w):
        t1 = (tau - w) / 2
        return w * (integrate.quad(lambda s: peak_g * np.sin(np.pi * s / tau), t1, t1 + w)[0] / w) ** 2.5
    best = -optimize.minimize_scalar(lambda w: -hic_of(w), bounds=(1e-4, tau), method="bounded").fun
    assert r["hic15"] == pytest.approx(best, rel=2e-3)
    assert r["rebound"] and not r["through_the_plane"]
    stuck = analyse(_trace(t, np.where(t >= 0, 1e-4, -1e-3), a * G_MPS2 * m), m, 0.05)
    assert math.isnan(stuck["pulse_width_ms"]) and not stuck["rebound"]


def test_mujoco_default_contact_is_mujocos_own():
    require("mujoco")
    from hertz_head_drop.engines.mujoco.targets import default_contact
    assert default_contact() == ((0.02, 1.0), (0.9, 0.95, 0.001, 0.5, 2.0))   # MuJoCo's documented defaults


def test_pybullet_default_contact_is_rigid_its_peak_goes_as_one_over_dt():
    """PyBullet's default contact removes the impact speed within about one step: its peak is
    near v0 / dt (stated in the report)."""
    require("pybullet")
    from hertz_head_drop.compare.sections.untuned_defaults import analyse
    from hertz_head_drop.engines.pybullet.targets import default_contact_states
    from hertz_head_drop.scenes import G_MPS2, registry
    s = registry.scenario("P14M_aluminium_30cm")
    peaks = {}
    for dt in (1e-4, 5e-5):
        sc = s.with_settings(timestep_s=dt)
        peaks[dt] = analyse(default_contact_states(sc), sc.mass_kg, sc.head.radius_m)["peak_accel_g"]
        assert peaks[dt] == pytest.approx(s.v0_mps / dt / G_MPS2, rel=0.1)
    assert peaks[5e-5] / peaks[1e-4] == pytest.approx(2.0, rel=0.05)


def test_opensim_has_no_default_contact_law():
    """The report says HuntCrossleyForce's stiffness and dissipation default to 0 (no force)."""
    require("opensim")
    import opensim
    f = opensim.HuntCrossleyForce()
    assert f.getStiffness() == 0.0 and f.getDissipation() == 0.0


def test_untuned_section_in_a_quick_run_beside_the_tuned_rows(tmp_path):
    """The quick run's report has the section; its medians and worsts are those of its CSV and
    of the tuned engine rows, recomputed here."""
    require("mujoco")
    require("pybullet")
    import numpy as np
    import pandas as pd
    from hertz_head_drop.compare.pipeline import run
    run(tmp_path, quick=True, engines=["hertz", "mujoco", "pybullet"], progress=False)
    d = pd.read_csv(tmp_path / "untuned_defaults.csv")
    rows = pd.read_csv(tmp_path / "engine_rows.csv")
    md = (tmp_path / "report.md").read_text()
    assert "## Untuned engines: each engine's default contact" in md
    assert set(d.engine) == {"mujoco", "pybullet"} and len(d) == 8
    for eng in ("mujoco", "pybullet"):
        x = d[d.engine == eng].peak_accel_g_default_dep_pct
        worst = x.loc[x.abs().idxmax()]
        t = rows[(rows.engine == eng) & (rows.reference_kind == "hertz") & (rows.metric == "peak_accel_g")].diff_pct
        line = next(ln for ln in md.splitlines() if ln.startswith(f"| {eng} | peak |"))
        cells = [c.strip() for c in line.strip("|").split("|")]
        assert cells[3:5] == [f"{np.median(x):+.1f}", f"{worst:+.1f}"], line
        assert cells[6] == f"{t.median():+.1f}" and abs(float(cells[4])) > 50 > abs(float(cells[6])), line
