"""Export records (issue 27): every derived field of the MuJoCo and PyBullet export JSON (and
the numbers the MJCF/URDF files repeat) re-derived by the test from the primary fields:
the head's mass and radius from data/, the fitted parameters, the heights, g. The fits are
cut short (10 rollouts / evaluations): the derived fields do not depend on convergence."""
from __future__ import annotations

import json
import math
import xml.etree.ElementTree as ET

import numpy as np
import pytest

from hertz_head_drop.scenes import registry
from tests.helpers import require

G = 9.81
HEIGHTS = [0.15, 0.6]
ERR_KEYS = ("peak_accel_err_pct", "pulse_width_err_pct", "max_compression_err_pct")   # target_verdict's metrics


def _verdict_ok(v, rows, tol):
    worst = max((abs(r[k]), r["height_m"], k) for r in rows for k in ERR_KEYS)
    assert v == {"tol_pct": tol, "worst_err_pct": pytest.approx(worst[0], abs=0), "worst_at_height_m": worst[1],
                 "worst_metric": worst[2], "met": worst[0] <= tol}


def _head_ok(doc, subject):
    head = registry.subject(subject)
    assert (doc["mass_kg"], doc["radius_m"]) == (head.mass_kg, head.radius_m)
    # Eq. 2 from the record's own moduli (aluminium plate: flat, R = head radius); the table's k is
    # printed to 0.1 N/m^1.5, half a unit of which is 2.8e-7 of the neonate's k (measured 6.6e-8)
    inv = (1 - doc["head"]["poisson"] ** 2) / doc["head"]["modulus_Pa"] + \
        (1 - doc["surface_material"]["poisson"] ** 2) / doc["surface_material"]["modulus_Pa"]
    assert doc["contact_stiffness_N_per_m1.5"] == pytest.approx(4 / 3 / inv * math.sqrt(head.radius_m), rel=2.8e-7)


@pytest.fixture(scope="module")
def mujoco_export(tmp_path_factory):
    require("mujoco")
    from hertz_head_drop.engines.mujoco import export as me
    out = tmp_path_factory.mktemp("mj")
    rec = me.export("neonate", 1e-4, HEIGHTS, out, max_rollouts=10)
    return rec, json.loads((out / "mujoco_neonate.json").read_text()), out


@pytest.fixture(scope="module")
def pybullet_export(tmp_path_factory):
    require("pybullet")
    from hertz_head_drop.engines.pybullet import export as pe
    out = tmp_path_factory.mktemp("pb")
    pe.export("neonate", 1e-4, HEIGHTS, out, max_evaluations=10)
    return json.loads((out / "neonate_pybullet.json").read_text()), out


def test_mujoco_export_derived_fields(mujoco_export):
    _, doc, out = mujoco_export
    m = doc["mass_kg"]
    _head_ok(doc, "neonate")
    S, D = doc["solref"]
    ms = doc["mass_scaling"]
    assert ms["solref_per_unit_mass_kg"] == [S * m, D * m]          # solref x mass, exactly
    assert ms["holds_for_mass_kg"] == m and ms["built_for_m_eff_kg"] == m
    assert ms["m_eff_range_within_2pct_kg"] == pytest.approx([0.98 * m, 1.02 * m], rel=1e-15)
    assert doc["parameters"]["solref"] == doc["solref"] and doc["parameters"]["solimp"] == doc["solimp"]
    assert doc["parameters"]["default_class"] == "infant_head_neonate"
    assert doc["heights_m"] == HEIGHTS and doc["timestep_s"] == 1e-4 and doc["mode"] == "multi_height"
    _verdict_ok(doc["meets_target"], doc["achieved"], 2.0)
    for a in doc["achieved"]:   # each error is the engine's metric against Hertz's, in percent
        for q, key in (("peak_accel_g", "peak_accel_err_pct"), ("pulse_width_ms", "pulse_width_err_pct"),
                       ("max_compression_mm", "max_compression_err_pct")):
            assert a[key] == pytest.approx((a["mujoco"][q] / a["hertz"][q] - 1) * 100, rel=1e-9, abs=1e-12)
    # the files repeat the record: class parameters, mass, solid-sphere inertia, keyframes
    drop = ET.parse(out / "mujoco_neonate_drop.xml").getroot()
    g = drop.find("default/default/geom")
    assert [float(v) for v in g.get("solref").split()] == doc["solref"]
    assert [float(v) for v in g.get("solimp").split()] == doc["solimp"]
    assert float(g.get("size")) == doc["radius_m"]
    inert = drop.find("worldbody/body/inertial")
    R = doc["radius_m"]
    assert float(inert.get("mass")) == m
    assert [float(v) for v in inert.get("diaginertia").split()] == pytest.approx([0.4 * m * R * R] * 3, rel=1e-15)
    gap = 1e-3
    for h, key in zip(HEIGHTS, drop.findall("keyframe/key")):
        assert key.get("name") == f"h{h:g}m"
        qpos = [float(v) for v in key.get("qpos").split()]
        qvel = [float(v) for v in key.get("qvel").split()]
        assert qpos[2] == pytest.approx(R + gap, rel=1e-15)
        # free fall over the 1 mm gap ends at v0 = sqrt(2 g h): v_start^2 + 2 g gap = v0^2
        assert qvel[2] ** 2 + 2 * G * gap == pytest.approx(2 * G * h, rel=1e-12) and qvel[2] < 0
    cls = ET.parse(out / "mujoco_neonate_default.xml").getroot()
    assert float(cls.find("option").get("timestep")) == doc["timestep_s"]
    assert [float(v) for v in cls.find("default/default/geom").get("solref").split()] == doc["solref"]


def test_pybullet_export_derived_fields(pybullet_export):
    doc, out = pybullet_export
    m, R = doc["mass_kg"], doc["radius_m"]
    _head_ok(doc, "neonate")
    assert doc["impact_speeds_mps"] == pytest.approx([math.sqrt(2 * G * h) for h in HEIGHTS], rel=1e-15)
    assert doc["physics_engine_parameters"]["fixedTimeStep"] == doc["timestep_s"] == 1e-4
    assert doc["physics_engine_parameters"]["gravity"] == [0.0, 0.0, -G]
    _verdict_ok(doc["meets_target"], doc["achieved"], 2.0)
    _verdict_ok(doc["meets_target_speed_law"], doc["achieved_speed_law"], 2.0)
    law = doc["stiffness_law"]
    fits = law["fits"]
    assert [f["height_m"] for f in fits] == HEIGHTS
    assert [f["v0_mps"] for f in fits] == pytest.approx([math.sqrt(2 * G * h) for h in HEIGHTS], rel=1e-15)
    # K = c v0^p through the per-speed fits: two heights, two points, so the law is exact (up to
    # the log-space least squares' rounding) and its stated deviation is that of c v0^p / K - 1
    dev = max(abs(law["c"] * f["v0_mps"] ** law["p"] / f["contactStiffness"] - 1) for f in fits) * 100
    assert dev < 1e-9 and law["max_law_deviation_pct"] == pytest.approx(dev, abs=1e-9)
    p_two = math.log(fits[1]["contactStiffness"] / fits[0]["contactStiffness"]) / \
        math.log(fits[1]["v0_mps"] / fits[0]["v0_mps"])
    assert law["p"] == pytest.approx(p_two, rel=1e-9)
    # the URDF repeats K, C, friction, mass and the solid-sphere inertia
    link = ET.parse(out / "neonate_pybullet_head.urdf").getroot().find("link")
    ep = doc["engine_parameters"]
    assert float(link.find("contact/stiffness").get("value")) == ep["contactStiffness"]
    assert float(link.find("contact/damping").get("value")) == ep["contactDamping"]
    assert float(link.find("contact/lateral_friction").get("value")) == ep["lateralFriction"]
    assert float(link.find("inertial/mass").get("value")) == m
    I = 0.4 * m * R * R
    ine = link.find("inertial/inertia")
    assert [float(ine.get(k)) for k in ("ixx", "iyy", "izz")] == pytest.approx([I] * 3, rel=1e-15)
    assert float(link.find("visual/geometry/sphere").get("radius")) == R
    assert np.isfinite(ep["contactStiffness"]) and ep["contactStiffness"] > 0
