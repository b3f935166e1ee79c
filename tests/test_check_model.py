"""compare/check_model.py: a user's own MJCF/URDF head, drop-tested and graded against Hertz."""
from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from tests.helpers import require

from hertz_head_drop.compare import check_model as cm
from hertz_head_drop.engines.mujoco.isolate import isolate_mujoco
from hertz_head_drop.engines.pybullet.user_model import isolate_pybullet

pybullet_data = require("pybullet_data")
DATA = Path(pybullet_data.getDataPath())
HUMANOID_MJCF = DATA / "mjcf" / "humanoid.xml"
HUMANOID_URDF = DATA / "humanoid" / "humanoid.urdf"
GRADED3 = ("peak_accel_g", "pulse_width_ms", "max_compression_mm")


@pytest.fixture(scope="module")
def mujoco_params(tmp_path_factory):
    from hertz_head_drop.engines.mujoco.export import export
    out = tmp_path_factory.mktemp("exp_mj")
    rec = export("9mo", 1e-4, [0.15, 0.3], out)
    return Path(rec["files"]["json"])


@pytest.fixture(scope="module")
def pybullet_params(tmp_path_factory):
    from hertz_head_drop.engines.pybullet.export import export
    out = tmp_path_factory.mktemp("exp_pb")
    rec = export("9mo", 1e-4, [0.3], out)
    return Path(rec["files"]["json"])


def _dep(rows: pd.DataFrame, stage: str, metric: str) -> np.ndarray:
    d = rows[(rows.stage == stage) & (rows.metric == metric)]
    return d.departure_pct.to_numpy()


def m_diag_on(path) -> bool:
    import mujoco
    return bool(mujoco.MjModel.from_xml_path(str(path)).opt.enableflags & mujoco.mjtEnableBit.mjENBL_DIAGEXACT)


def test_mjcf_head_geom_fails_as_given_and_passes_after_apply(tmp_path, mujoco_params):
    out = tmp_path / "mj"
    rc = cm.main([str(HUMANOID_MJCF), "--geom", "head", "--subject", "9mo", "--heights", "0.15,0.3",
                  "--apply", str(mujoco_params), "--out", str(out), "--isolated-only"])
    assert rc == 0
    rows = pd.read_csv(out / "check.csv")
    rec = json.loads((out / "check.json").read_text())
    # the head geom alone: a 0.09 m sphere of density 1000 (the humanoid's default)
    assert rec["head_mass_kg"] == pytest.approx(4 / 3 * math.pi * 0.09 ** 3 * 1000, rel=1e-9)
    assert rec["geometry"]["effective_radius_m"] == pytest.approx(0.09)
    assert rec["geometry"]["is_sphere"]
    assert rec["reference"]["mass_kg"] == rec["head_mass_kg"]
    # MuJoCo's default-style contact of the humanoid is nowhere near Hertz ...
    assert np.all(np.abs(_dep(rows, "as_given", "peak_accel_g")) > 20)
    assert not rows[(rows.stage == "as_given") & rows.metric.isin(cm.GRADED)]["pass"].astype(bool).all()
    # ... the exported 9-month contact, rescaled to this head's mass, is within the tolerance
    for q in GRADED3:
        assert np.all(np.abs(_dep(rows, "applied", q)) <= 5.0), q
    assert np.all(np.abs(_dep(rows, "applied", "hic15")) <= 10.0)
    patched = out / "humanoid_patched.xml"
    assert patched.is_file() and rec["applied"]["file"] == str(patched)
    p = json.loads(mujoco_params.read_text())
    # re-calibrated at the effective mass of the isolated head's contact (its own mass: a sphere,
    # contact under its centre), close to the S m/m' rescaling it replaces
    assert rec["applied"]["effective_mass_kg"] == pytest.approx(rec["head_mass_kg"], rel=1e-9)
    S = rec["applied"]["solref"][0]
    assert S == pytest.approx(p["solref"][0] * p["mass_kg"] / rec["head_mass_kg"], rel=0.15)
    assert m_diag_on(patched)
    # the patched file is a real model: MuJoCo compiles it and the head geom carries the params
    import mujoco
    m = mujoco.MjModel.from_xml_path(str(patched))
    g = m.geom("head")
    assert g.solref[0] == pytest.approx(S, rel=1e-5) and int(g.priority[0]) >= 1 and int(g.condim[0]) == 1
    # the contact holds only at its tuned timestep: the patched model carries it, and the report says
    # the model's own 0.002 s cannot resolve the pulse
    assert m.opt.timestep == pytest.approx(p["timestep_s"]) and rec["model_timestep_s"] == pytest.approx(0.002)
    assert any("own timestep 0.002 s gives only" in n for n in rec["notes"])
    assert (out / "report.md").read_text().count("PASS") >= 1
    assert (out / "figures" / "check_accel.png").stat().st_size > 0
    assert (out / "figures" / "check_force_compression.png").stat().st_size > 0
    for c in ("stage", "height_m", "metric", "model", "hertz", "departure_pct", "corridor_low", "corridor_high",
              "inside_corridor", "tol_pct", "pass"):
        assert c in rows.columns


def test_mjcf_body_takes_all_its_collision_geoms_and_its_own_mass(tmp_path):
    import mujoco
    head = isolate_mujoco(HUMANOID_MJCF, body="torso")
    m = mujoco.MjModel.from_xml_path(str(HUMANOID_MJCF))
    assert head.mass_kg == pytest.approx(float(m.body("torso").mass[0]))
    assert sorted(s.name for s in head.shapes) == ["head", "torso1", "uwaist"]
    geo = head.geometry()
    # upright torso: the uwaist capsule (r 0.06, lying along y) is lowest -> a line contact
    assert geo["touching"] == ["uwaist"]
    assert geo["z_lowest_m"] == pytest.approx(-0.18)
    assert math.isinf(geo["gaussian_radius_m"]) and geo["effective_radius_m"] == pytest.approx(0.12)
    rec = cm.check(HUMANOID_MJCF, "neonate", body="torso", heights_m=[0.15], out=tmp_path)
    assert rec["head_mass_kg"] == pytest.approx(head.mass_kg) and not rec["passed"]


def test_urdf_neck_link_in_pybullet(tmp_path, pybullet_params):
    head = isolate_pybullet(HUMANOID_URDF, body="neck")
    assert head.mass_kg == pytest.approx(2.0)
    assert head.shapes[0].kind == "sphere" and head.shapes[0].radius_m == pytest.approx(0.41)
    out = tmp_path / "pb"
    rc = cm.main([str(HUMANOID_URDF), "--engine", "pybullet", "--body", "neck", "--subject", "9mo",
                  "--heights", "0.3", "--apply", str(pybullet_params), "--out", str(out)])
    assert rc in (0, 1)
    rows = pd.read_csv(out / "check.csv")
    rec = json.loads((out / "check.json").read_text())
    # Bullet's default rigid contact: an impulsive spike, far above Hertz
    assert _dep(rows, "as_given", "peak_accel_g")[0] > 100
    # the exported linear K (rescaled (m'/m)^0.2 to 2 kg) reproduces the export's own achieved errors
    p = json.loads(pybullet_params.read_text())
    ach = p["achieved"][0]
    for q, key in (("peak_accel_g", "peak_accel_err_pct"), ("pulse_width_ms", "pulse_width_err_pct"),
                   ("max_compression_mm", "max_compression_err_pct")):
        assert _dep(rows, "applied", q)[0] == pytest.approx(ach[key], abs=1.0), q
    assert abs(_dep(rows, "applied", "peak_accel_g")[0]) < abs(_dep(rows, "as_given", "peak_accel_g")[0]) / 10
    patched = out / "humanoid_patched.urdf"
    txt = patched.read_text()
    assert "<stiffness value=" in txt and rec["applied"]["contactStiffness"] == pytest.approx(
        p["engine_parameters"]["contactStiffness"] * (2.0 / p["mass_kg"]) ** 0.2)
    assert (out / "humanoid_changeDynamics.json").is_file()


SHAPED = """<mujoco model="shaped">
  <worldbody>
    <body name="egg" pos="0 0 1"><freejoint/>
      <geom name="egg" type="ellipsoid" size="0.06 0.06 0.08" density="1000"/></body>
    <body name="pill" pos="1 0 1"><freejoint/>
      <geom name="pill" type="capsule" size="0.05 0.04" quat="0.7071068 0.7071068 0 0" density="1000"/></body>
    <body name="ghost" pos="2 0 1"><freejoint/>
      <geom name="ghost" type="sphere" size="0.05" contype="0" conaffinity="0"/></body>
  </worldbody>
</mujoco>
"""


@pytest.fixture()
def shaped(tmp_path):
    p = tmp_path / "shaped.xml"
    p.write_text(SHAPED)
    return p


def test_non_sphere_heads_report_their_effective_radius(tmp_path, shaped):
    rec = cm.check(shaped, "9mo", body="egg", heights_m=[0.15], out=tmp_path / "egg")
    g = rec["geometry"]
    # vertical semi-axis c = 0.08 under a = b = 0.06: R = a^2 / c
    assert g["effective_radius_m"] == pytest.approx(0.06 ** 2 / 0.08)
    assert not g["is_sphere"] and g["z_lowest_m"] == pytest.approx(-0.08)
    assert "not a sphere" in (tmp_path / "egg" / "report.md").read_text()
    rec = cm.check(shaped, "9mo", geom="pill", heights_m=[0.15], out=tmp_path / "pill")
    g = rec["geometry"]
    assert g["principal_radii_m"][0] == pytest.approx(0.05) and math.isinf(g["principal_radii_m"][1])
    assert g["effective_radius_m"] == pytest.approx(0.10) and not g["is_sphere"]
    assert rec["geometry"]["effective_radius_departure_pct"] == pytest.approx((0.10 / 0.07794 - 1) * 100)


def _run_bad(capsys, argv):
    rc = cm.main(argv)
    err = capsys.readouterr().err.strip().splitlines()
    return rc, err


def test_bad_inputs_give_one_line_errors(tmp_path, shaped, capsys):
    out = str(tmp_path / "o")
    rc, err = _run_bad(capsys, [str(tmp_path / "nope.xml"), "--body", "head", "--subject", "9mo", "--out", out])
    assert rc == 2 and len(err) == 1 and "no such model file" in err[0]
    rc, err = _run_bad(capsys, [str(HUMANOID_MJCF), "--body", "hed", "--subject", "9mo", "--out", out])
    assert rc == 2 and len(err) == 1 and "no body 'hed'" in err[0] and "torso" in err[0] and "lwaist" in err[0]
    rc, err = _run_bad(capsys, [str(shaped), "--body", "ghost", "--subject", "9mo", "--out", out])
    assert rc == 2 and len(err) == 1 and "no collision geometry" in err[0]
    broken = tmp_path / "broken.xml"
    broken.write_text('<mujoco><worldbody><body name="b"><geom type="mesh" mesh="missing"/></body></worldbody></mujoco>')
    rc, err = _run_bad(capsys, [str(broken), "--body", "b", "--subject", "9mo", "--out", out])
    assert rc == 2 and len(err) == 1 and "compile" in err[0] and "missing" in err[0]
    rc, err = _run_bad(capsys, [str(HUMANOID_URDF), "--engine", "pybullet", "--body", "nek", "--subject", "9mo",
                                "--out", out])
    assert rc == 2 and len(err) == 1 and "no link 'nek'" in err[0] and "neck" in err[0]
    rc, err = _run_bad(capsys, [str(HUMANOID_MJCF), "--geom", "head", "--subject", "9mo", "--timestep", "2e-3",
                                "--out", out])
    assert rc == 2 and len(err) == 1 and "--timestep" in err[0]


def _uv_sphere(r: float, n_lat: int = 24, n_lon: int = 48) -> np.ndarray:
    v = [(0.0, 0.0, r), (0.0, 0.0, -r)]
    for i in range(1, n_lat):
        th = math.pi * i / n_lat
        for j in range(n_lon):
            ph = 2 * math.pi * j / n_lon
            v.append((r * math.sin(th) * math.cos(ph), r * math.sin(th) * math.sin(ph), r * math.cos(th)))
    return np.array(v)


def test_mesh_head_radius_and_massless_body(tmp_path, capsys):
    verts = " ".join(f"{x:.9g}" for x in _uv_sphere(0.07).ravel())
    p = tmp_path / "mesh.xml"
    p.write_text(f'<mujoco><asset><mesh name="ball" vertex="{verts}"/></asset><worldbody>'
                 '<body name="mhead"><freejoint/><geom name="mhead" type="mesh" mesh="ball" density="1100"/>'
                 '<body name="visor" pos="0 0 0.3"><geom type="sphere" size="0.05" mass="0"/></body></body>'
                 '</worldbody></mujoco>')
    rec = cm.check(p, "9mo", geom="mhead", heights_m=[0.15], out=tmp_path / "m")
    g = rec["geometry"]
    assert g["shape"].startswith("mesh") and not g["is_sphere"]
    assert g["effective_radius_m"] == pytest.approx(0.07, rel=0.01)          # quadric fit near the pole
    assert g["equal_principal_curvatures"]
    assert rec["head_mass_kg"] == pytest.approx(4 / 3 * math.pi * 0.07 ** 3 * 1100, rel=0.02)  # polyhedron volume
    rc, err = _run_bad(capsys, [str(p), "--body", "visor", "--subject", "9mo", "--out", str(tmp_path / "v")])
    assert rc == 2 and len(err) == 1 and "--mass" in err[0]
    rec = cm.check(p, "9mo", body="visor", mass_kg=1.5, heights_m=[0.15], out=tmp_path / "v")
    assert rec["head_mass_kg"] == 1.5 and rec["mass_source"] == "--mass"


def test_apply_and_engine_mismatches_are_bad_input(tmp_path, mujoco_params, capsys):
    out = str(tmp_path / "o")
    rc, err = _run_bad(capsys, [str(HUMANOID_MJCF), "--geom", "head", "--subject", "neonate", "--apply",
                                str(mujoco_params), "--out", out])
    assert rc == 2 and len(err) == 1 and "calibrated for subject 'P14M'" in err[0]
    rc, err = _run_bad(capsys, [str(HUMANOID_URDF), "--engine", "pybullet", "--body", "neck", "--subject", "9mo",
                                "--apply", str(mujoco_params), "--out", out])
    assert rc == 2 and len(err) == 1 and "parameters are for mujoco, not pybullet" in err[0]
    rc, err = _run_bad(capsys, [str(HUMANOID_MJCF), "--engine", "pybullet", "--body", "torso", "--subject", "9mo",
                                "--out", out])
    assert rc == 2 and len(err) == 1 and "--engine mujoco" in err[0]


def test_whole_model_head_leading_effective_mass(tmp_path):
    import mujoco
    out = tmp_path / "wm"
    rc = cm.main([str(HUMANOID_MJCF), "--geom", "head", "--whole-model", "--subject", "9mo", "--heights", "0.3",
                  "--out", str(out)])
    assert rc in (0, 1)
    rows = pd.read_csv(out / "check.csv")
    rec = json.loads((out / "check.json").read_text())
    wm = rows[rows.stage == "whole_model"]
    assert set(wm.metric) >= set(cm.GRADED) and set(wm.height_m) == {0.3}
    # the verdict covers the isolated head's as-given stage and the whole-model stage
    assert rec["verdict_stages"] == ["as_given", "whole_model"]
    both = rows[rows.stage.isin(["as_given", "whole_model"]) & rows.metric.isin(cm.GRADED)]
    assert rec["passed"] == bool(both["pass"].astype(bool).all())
    w = rec["whole_model"]
    assert w["head_body"] == "torso" and w["root_body"] == "torso"     # the head geom belongs to the torso body
    m_total = float(mujoco.MjModel.from_xml_path(str(HUMANOID_MJCF)).body_subtreemass[1])
    assert w["total_mass_kg"] == pytest.approx(m_total) and w["head_mass_kg"] == pytest.approx(rec["head_mass_kg"])
    (r,) = w["per_height"]
    # the impulse balances the whole model's momentum change (only the head touched): the force is measured right
    assert not r["other_geom_contact"]
    assert r["momentum_mass_kg"] == pytest.approx(m_total, rel=1e-3)
    # m_eff between the head's own mass and the whole mass: the head's velocity changed more than the COM's
    assert math.isfinite(r["m_eff_kg"]) and rec["head_mass_kg"] < r["m_eff_kg"] < m_total
    assert r["delta_v_mps"] > r["delta_v_com_mps"]
    assert r["governing_mass"] == "whole model"
    assert r["hertz_peak_accel_m_eff_g"] < r["hertz_peak_accel_head_mass_g"]
    txt = (out / "report.md").read_text()
    assert "## Whole model, head leading" in txt and "the whole model mass governs" in txt
    assert "It is part of the verdict" in txt and "had no free joint; one was added" in txt


def test_whole_model_is_mujoco_only(tmp_path, capsys):
    rc, err = _run_bad(capsys, [str(HUMANOID_URDF), "--engine", "pybullet", "--body", "neck", "--subject", "9mo",
                                "--whole-model", "--out", str(tmp_path / "o")])
    assert rc == 2 and len(err) == 1 and "--whole-model is MuJoCo only" in err[0]
