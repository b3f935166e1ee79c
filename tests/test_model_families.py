"""issue 13: check_model on the shapes real robot and dummy models come in. Each case of the
issue is reproduced on a small fixture (tests/fixtures/) and is either graded right or refused
with exit 2 and one line naming the cause and the fix; the same paths run on third-party
models installed at test time (pybullet_data)."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from hertz_head_drop.compare import check_model as cm

FIX = Path(__file__).parent / "fixtures"


@pytest.fixture(scope="module")
def mujoco_params_9mo(tmp_path_factory):
    from hertz_head_drop.engines.mujoco.export import export
    rec = export("9mo", 1e-4, [0.15, 0.3], tmp_path_factory.mktemp("exp_mj"))
    return Path(rec["files"]["json"])


def _run(capsys, *args) -> tuple[int, str]:
    rc = cm.main([str(a) for a in args])
    err = capsys.readouterr().err.strip()
    return rc, err


def _one_line_exit2(rc, err, *words):
    assert rc == 2, err
    assert len(err.splitlines()) == 1, err
    for w in words:
        assert w in err, (w, err)


# --- 1. massless collision geoms ---------------------------------------------------------
def test_massless_head_geom_refused_then_rescued_by_mass(tmp_path, capsys):
    rc, err = _run(capsys, FIX / "massless_helmet.xml", "--geom", "helmet", "--subject", "9mo", "--heights", "0.3",
                   "--out", tmp_path / "a")
    _one_line_exit2(rc, err, "'helmet'", "no mass", "--mass", "1.5 kg")
    rc, err = _run(capsys, FIX / "massless_helmet.xml", "--geom", "helmet", "--subject", "9mo", "--heights", "0.3",
                   "--mass", "1.5", "--out", tmp_path / "b")
    assert rc in (0, 1), err
    rec = json.loads((tmp_path / "b" / "check.json").read_text())
    assert rec["head_mass_kg"] == 1.5 and rec["mass_source"] == "--mass"
    # a solid sphere of radius 0.08 m: I = 2/5 m r^2, scaled to --mass
    assert rec["inertia_kg_m2"] == pytest.approx([0.4 * 1.5 * 0.08 ** 2] * 3, rel=1e-6)


# --- 2. heads that collide only through a <pair> -------------------------------------------
def test_pair_only_head_is_graded_with_the_pairs_parameters(tmp_path, capsys):
    rc, err = _run(capsys, FIX / "pair_head.xml", "--geom", "head_g", "--subject", "9mo", "--heights", "0.3",
                   "--out", tmp_path / "a")
    assert rc in (0, 1), err
    rec = json.loads((tmp_path / "a" / "check.json").read_text())
    assert rec["head_contact"]["pair"] == "head_floor"
    assert rec["head_contact"]["solref"] == pytest.approx([0.004, 1.0])
    assert any("<pair> 'head_floor'" in n for n in rec["notes"])
    rows = pd.read_csv(tmp_path / "a" / "check.csv")
    # the pair's stiff contact (solref 0.004) is what was dropped: far stiffer than Hertz, not MuJoCo's default
    pk = rows[(rows.metric == "max_compression_mm")].model.iloc[0]
    assert pk < 6.0


def test_apply_patches_the_pair_that_overrides_the_geom(tmp_path, mujoco_params_9mo):
    import mujoco
    rec = cm.check(FIX / "pair_head.xml", "9mo", geom="head_g", apply=str(mujoco_params_9mo), out=tmp_path / "o",
                   heights_m=(0.3,))
    assert rec["applied"]["pairs"] == ["head_floor"]
    m = mujoco.MjModel.from_xml_path(rec["applied"]["file"])
    assert m.pair_solref[0] == pytest.approx(rec["applied"]["solref"], rel=1e-5)   # to_xml keeps 6 digits
    assert m.pair_solimp[0] == pytest.approx(rec["applied"]["solimp"], rel=1e-5)
    rows = pd.read_csv(tmp_path / "o" / "check.csv")
    d = rows[(rows.stage == "applied") & rows.metric.isin(cm.GRADED)]
    assert d["pass"].astype(bool).all(), d[["metric", "departure_pct"]]


def test_whole_model_keeps_a_pair_only_head_colliding(tmp_path):
    rec = cm.check(FIX / "pair_head.xml", "9mo", body="head", whole_model=True, out=tmp_path / "o", heights_m=(0.3,))
    (r,) = rec["whole_model"]["per_height"]
    assert r["max_head_contacts"] == 1 and r["reference_max_head_contacts"] == 1
    assert any("<pair> with the model's floor re-made" in n for n in rec["notes"])


# --- 3. unnamed geoms and bodies ---------------------------------------------------------------
def test_unnamed_geoms_and_bodies_by_the_reports_names(tmp_path, capsys):
    for sel in (("--geom", "geom2"), ("--body", "body2")):
        rc, err = _run(capsys, FIX / "unnamed_geoms.xml", *sel, "--subject", "9mo", "--heights", "0.3",
                       "--out", tmp_path / sel[1])
        assert rc in (0, 1), err
        rec = json.loads((tmp_path / sel[1] / "check.json").read_text())
        assert rec["head_mass_kg"] == pytest.approx(2.1594)
    rc, err = _run(capsys, FIX / "unnamed_geoms.xml", "--geom", "geom7", "--subject", "9mo", "--out", tmp_path / "x")
    _one_line_exit2(rc, err, "geom7", "geom0, geom1, geom2")


# --- 4. implausible masses -----------------------------------------------------------------
def test_density_mass_far_from_the_bodys_inertial_is_warned(tmp_path):
    src = (FIX / "massless_helmet.xml").read_text().replace(' mass="0" density="0"', "").replace('size="0.08"', 'size="0.1"')
    path = tmp_path / "dense.xml"
    path.write_text(src)
    rec = cm.check(path, "9mo", geom="helmet", out=tmp_path / "o", heights_m=(0.3,))
    # a 0.1 m sphere at the default density 1000: 4.19 kg against the body's 1.5 kg inertial
    assert rec["head_mass_kg"] == pytest.approx(4 / 3 * math.pi * 0.1 ** 3 * 1000, rel=1e-9)
    assert any("implausible head mass" in n and "mass_kg=1.5" in n for n in rec["notes"])


def test_head_mass_far_from_the_age_group_is_warned(tmp_path):
    rec = cm.check(FIX / "massless_helmet.xml", "9mo", geom="helmet", mass_kg=11.0, out=tmp_path / "o",
                   heights_m=(0.3,))
    assert any("implausible head mass for this comparison" in n for n in rec["notes"])


# --- 5. second strikes and tilt -------------------------------------------------------------
def test_second_strike_is_cut_off_and_named(tmp_path):
    rec = cm.check(FIX / "chin_strike.xml", "9mo", body="head", out=tmp_path / "o", heights_m=(0.3,))
    (fit,) = rec["force_law_fits"]
    assert math.isfinite(fit["second_strike_ms"])
    note = next(n for n in rec["notes"] if "second strike" in n)
    assert "not graded" in note
    rows = pd.read_csv(tmp_path / "o" / "check.csv")
    pulse = rows[rows.metric == "pulse_width_ms"].model.iloc[0]
    assert pulse < fit["second_strike_ms"]          # the graded pulse ends before the second strike


def test_large_tilt_is_flagged(tmp_path):
    src = (FIX / "chin_strike.xml").read_text().replace("0.0052 0.0052 0.0052", "0.002 0.002 0.002")
    path = tmp_path / "light.xml"
    path.write_text(src)
    rec = cm.check(path, "9mo", body="head", out=tmp_path / "o", heights_m=(0.3,))
    (fit,) = rec["force_law_fits"]
    assert fit["tilt_over_limit"] and fit["max_tilt_deg"] > cm.TILT_LIMIT_DEG
    assert any(f"limit {cm.TILT_LIMIT_DEG:g} deg" in n for n in rec["notes"])
    # a centred sphere does not turn: no flag
    rec = cm.check(FIX / "pair_head.xml", "9mo", geom="head_g", out=tmp_path / "p", heights_m=(0.3,))
    assert not rec["force_law_fits"][0]["tilt_over_limit"]


# --- 6. package:// meshes ---------------------------------------------------------------------
@pytest.fixture(scope="module")
def pybullet_params_9mo(tmp_path_factory):
    from hertz_head_drop.engines.pybullet.export import export
    rec = export("9mo", 1e-4, [0.3], tmp_path_factory.mktemp("exp_pb"))
    return Path(rec["files"]["json"])


def test_package_paths_need_a_root_then_load_and_patch(tmp_path, capsys, pybullet_params_9mo, monkeypatch):
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    urdf = tmp_path / "robot.urdf"   # away from its package: nothing to find by walking up
    urdf.write_text((FIX / "ros_ws" / "package_robot.urdf").read_text())
    base = ("--body", "head", "--subject", "9mo", "--heights", "0.3")
    for eng in ("pybullet", "mujoco"):
        rc, err = _run(capsys, urdf, "--engine", eng, *base, "--out", tmp_path / f"no_{eng}")
        _one_line_exit2(rc, err, "package:// fixture_pkg", "--package-root", "ROS_PACKAGE_PATH")
    rc, err = _run(capsys, urdf, "--engine", "pybullet", *base, "--package-root", FIX / "ros_ws",
                   "--apply", pybullet_params_9mo, "--out", tmp_path / "pb")
    assert rc in (0, 1), err
    rec = json.loads((tmp_path / "pb" / "check.json").read_text())
    patched = Path(rec["applied"]["file"])
    assert "package://" not in patched.read_text()
    rows = pd.read_csv(tmp_path / "pb" / "check.csv")
    assert set(rows.stage) == {"as_given", "applied"}      # the patched URDF loaded and was dropped
    monkeypatch.setenv("ROS_PACKAGE_PATH", str(FIX / "ros_ws"))
    rc, err = _run(capsys, urdf, *base, "--out", tmp_path / "mj")
    assert rc in (0, 1), err


# --- impact site (issue 12, item 4) --------------------------------------------------------------
def test_impact_site_turns_the_head_and_both_stages_strike_it(tmp_path, capsys):
    # an ellipsoid head, semi-axes x 0.09 (forehead-occiput), y 0.07, z 0.06: the crown and the
    # forehead have different curvatures, measured where each strikes
    path = tmp_path / "ell.xml"
    path.write_text('<mujoco><worldbody><geom type="plane" size="5 5 .1"/><body name="torso" pos="0 0 1">'
                    '<freejoint/><geom type="box" size="0.05 0.05 0.05" mass="3"/><body name="head" pos="0 0 0.15">'
                    '<joint type="ball"/><geom name="skull" type="ellipsoid" size="0.09 0.07 0.06" mass="2"/>'
                    '</body></body></worldbody></mujoco>')
    recs = {}
    for site in ("crown", "forehead", "0,0,1"):
        recs[site] = cm.check(path, "9mo", body="head", impact_site=site, whole_model=True, out=tmp_path / site.replace(",", "_"),
                              heights_m=(0.3,))
    c, f = recs["crown"]["geometry"], recs["forehead"]["geometry"]
    # ellipsoid pole curvature c/a^2: crown (c = 0.06) radii a^2/c = 0.135, b^2/c = 0.0817 m;
    # forehead (pole along x, 0.09) radii 0.07^2/0.09, 0.06^2/0.09
    assert sorted(c["principal_radii_m"]) == pytest.approx(sorted([0.09 ** 2 / 0.06, 0.07 ** 2 / 0.06]), rel=1e-9)
    assert sorted(f["principal_radii_m"]) == pytest.approx(sorted([0.07 ** 2 / 0.09, 0.06 ** 2 / 0.09]), rel=1e-9)
    assert recs["crown"]["impact_site"]["site"] == "crown"
    assert recs["0,0,1"]["geometry"]["principal_radii_m"] == pytest.approx(c["principal_radii_m"])
    assert "impact site **forehead**" in (tmp_path / "forehead" / "report.md").read_text()
    # the whole model is turned so the crown strikes: it falls head down (crown first), the torso above
    w = recs["crown"]["whole_model"]
    assert w["rotation_deg"] == pytest.approx(180.0, abs=1e-6)
    assert not w["per_height"][0]["other_geom_contact"]
    rc, err = _run(capsys, path, "--body", "head", "--subject", "9mo", "--impact-site", "nose", "--out", tmp_path / "x")
    _one_line_exit2(rc, err, "'nose'", "crown", "x,y,z")


# --- 11. wording ---------------------------------------------------------------------------------
def test_file_kinds_get_one_line_errors(tmp_path, capsys):
    import pybullet_data
    (tmp_path / "m.xml.gz").write_bytes(b"\x1f\x8b")
    (tmp_path / "m.mjb").write_bytes(b"\0")
    cases = [(FIX, "is a directory", "give the MJCF or URDF file inside it"),
             (tmp_path / "m.xml.gz", "gzip", "decompress"),
             (tmp_path / "m.mjb", "compiled MuJoCo binary", "MJCF (.xml)"),
             (Path(pybullet_data.getDataPath()) / "mjcf" / "humanoid_symmetric.xml", "PyBullet-dialect MJCF",
              "define the missing asset")]
    for path, *words in cases:
        rc, err = _run(capsys, path, "--body", "head", "--subject", "9mo", "--out", tmp_path / "o")
        _one_line_exit2(rc, err, *words)


def test_no_rebound_note_names_a_followable_option(tmp_path):
    rec = cm.check(FIX / "unnamed_geoms.xml", "9mo", geom="geom2", out=tmp_path / "o", heights_m=(0.3,))
    note = next(n for n in rec["notes"] if "did not rebound" in n)
    assert "duration_s=" in note and "EngineSettings" not in note


# --- 8. rigid contacts ---------------------------------------------------------------------------
def test_rigid_contact_peak_is_named_a_timestep_artefact(tmp_path):
    rec = cm.check(FIX / "rigid_head.urdf", "9mo", body="head", engine="pybullet", out=tmp_path / "o", heights_m=(0.3,))
    note = next(n for n in rec["notes"] if "contact is rigid" in n)
    assert "set by the timestep" in note and "v0/dt" in note
    rows = pd.read_csv(tmp_path / "o" / "check.csv")
    pk = rows[rows.metric == "peak_accel_g"].model.iloc[0]
    v0 = math.sqrt(2 * 9.81 * 0.3)
    assert pk == pytest.approx(v0 / 1e-4 / 9.81, rel=0.05)       # the peak is v0/dt: nothing of the head
    # a compliant contact gets no such note
    rec = cm.check(FIX / "pair_head.xml", "9mo", geom="head_g", out=tmp_path / "p", heights_m=(0.3,))
    assert not any("contact is rigid" in n for n in rec["notes"])


# --- 9. concave fits -----------------------------------------------------------------------------
def test_concave_fit_gives_no_finite_gaussian_radius():
    from hertz_head_drop.engines.head_geometry import radii_from_curvatures
    assert radii_from_curvatures(-5.0, -5.0) == (math.inf, math.inf)
    assert radii_from_curvatures(10.0, -2.0)[1] == math.inf
    assert radii_from_curvatures(10.0, 10.0) == pytest.approx((0.1, 0.1))


# --- 10. figures -----------------------------------------------------------------------------------
def test_figures_clip_label_per_panel_and_full_trace(tmp_path, monkeypatch):
    from hertz_head_drop import io
    from hertz_head_drop.compare.check_figures import write_figures
    from hertz_head_drop.engines.base import Trajectory
    from hertz_head_drop.engines.hertz import HertzEngine
    ref = HertzEngine(contact_gravity=True).simulate(cm.reference_scene("9mo", "aluminium", 0.3, 2.1594, 1e-4))
    # a model trace with the Hertz acceleration but 4x its force, and a pulse twice as long
    t = np.concatenate([ref.t_s, ref.t_s[-1] + ref.t_s[1:] - ref.t_s[0]])
    a = np.concatenate([ref.a_mps2, ref.a_mps2[1:]])
    tr = Trajectory(t_s=t, x_m=np.concatenate([ref.x_m, ref.x_m[1:]]), v_mps=np.concatenate([ref.v_mps, ref.v_mps[1:]]),
                    a_mps2=a, force_N=4 * a * 2.1594, mass_kg=2.1594, engine="mujoco", scene="x",
                    contact_gravity=True)
    figs = {}
    monkeypatch.setattr(io, "save_figure", lambda path, fig: figs.__setitem__(Path(path).name, fig))
    write_figures(tmp_path, {"whole_model": {"traces": {0.3: (tr, ref)}}}, "head")
    acc = [tx.get_text() for tx in figs["check_accel.png"].axes[0].get_legend().get_texts()]
    frc = [tx.get_text() for tx in figs["check_force_compression.png"].axes[0].get_legend().get_texts()]
    assert not any("clipped" in s for s in acc) and any("clipped" in s for s in frc)
    line = figs["check_accel.png"].axes[0].get_lines()[1]
    assert line.get_xdata().max() >= tr.t_s[-1] * 1e3 * 0.99     # the trace is not cut mid-pulse


# --- third-party models installed at test time (pybullet_data) ------------------------------------
def test_pybullet_data_r2d2_fused_child_rigid_contact_and_fused_root(tmp_path, capsys):
    import pybullet_data
    r2d2 = Path(pybullet_data.getDataPath()) / "r2d2.urdf"
    rec = cm.check(r2d2, "9mo", body="head", out=tmp_path / "mj", heights_m=(0.3,))
    assert "fused its fixed-joint child link(s) box" in rec["mass_source"]
    assert any("implausible head mass" in n for n in rec["notes"])
    pb = cm.check(r2d2, "9mo", body="head", engine="pybullet", out=tmp_path / "pb", heights_m=(0.3,))
    assert pb["head_mass_kg"] < rec["head_mass_kg"]          # PyBullet keeps the fixed child apart
    assert any("contact is rigid" in n for n in pb["notes"])
    rc, err = _run(capsys, r2d2, "--body", "head", "--subject", "9mo", "--whole-model", "--out", tmp_path / "w")
    _one_line_exit2(rc, err, "'base_link'", "into the world", "floating")
