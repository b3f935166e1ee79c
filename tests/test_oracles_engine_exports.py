"""Independent oracles for the OpenSim and damped PyBullet exports (issue 27, item 2): every
derived field re-derived from the primary ones.

* OpenSim export: Simbody's HuntCrossley stiffness s = 2^1.5 E_c, E_c = 3 k / (4 sqrt(R)),
  alpha = 1.5 c, the c per height from the test's own Hunt-Crossley ODE (:func:`hc_e`,
  :func:`own_alpha`), the file's c the median height's; the .osim re-read, and Simbody's own
  force on it.
* The damped PyBullet export (``export_damped``): alpha per speed and the constant alpha (the
  median height's) from the test's ODE and from Hunt-Crossley's closed form 1.5 (1 - e) / v0, the
  speed laws through the per-height fits, the constant contact K, C from those laws at the
  median impact speed.
"""
from __future__ import annotations

import json
import math
import re
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from hertz_head_drop.scenes import EngineSettings, registry
from tests.helpers import require
from tests.test_oracles_engine_patches import _force_params, _simbody_force_N

G = 9.81
DT = 1e-4


# --- OpenSim export ----------------------------------------------------------------------------
OS_HEIGHTS = [0.3, 2.0, 0.15]          # unsorted: the median height is not the middle entry


@pytest.fixture(scope="module")
def opensim_exports(tmp_path_factory):
    require("opensim")
    from hertz_head_drop.engines.opensim.export import export
    out = {}
    for label, kw in (("elastic", {}), ("per_speed", {"restitution": 0.75}),
                      ("constant", {"restitution": 0.75, "alpha_mode": "constant"})):
        d = tmp_path_factory.mktemp(f"os_{label}")
        rec = export("9mo", DT, OS_HEIGHTS, d, **kw)
        out[label] = (rec, json.loads(Path(rec["files"]["json"]).read_text()), Path(rec["files"]["osim"]).read_text())
    return out


def hc_e(m, k, v0, alpha, g=G) -> float:
    """Restitution of the test's own Hunt-Crossley ODE m x'' = m g - k x^1.5 (1 + alpha xdot) from
    touchdown at v0 to x = 0 again (DOP853, rtol 1e-11: within 1e-10 of the shared helper's
    ``hunt_crossley_ode``, 100 times faster)."""
    from scipy.integrate import solve_ivp

    def f(t, y):
        return [y[1], g - k * max(y[0], 0.0) ** 1.5 * (1 + alpha * y[1]) / m]

    def out(t, y):
        return y[0] if t > 0 else 1.0
    out.terminal, out.direction = True, -1
    s = solve_ivp(f, (0, 1), [0.0, v0], method="DOP853", events=out, rtol=1e-11, atol=1e-14)
    return -float(s.y_events[0][0][1]) / v0


def own_alpha(scene, e=0.75, v0=None) -> float:
    """alpha (s/m) whose rebound in :func:`hc_e` is ``e`` at ``v0`` (default the scene's): Brent."""
    from scipy import optimize
    m, k, v = scene.mass_kg, scene.stiffness_N_per_m1p5, v0 or scene.v0_mps
    return optimize.brentq(lambda a: hc_e(m, k, v, a, scene.gravity_mps2) - e, 0.0, 15 * (1 - e) / v, xtol=1e-13,
                           rtol=1e-11)


@pytest.mark.parametrize("label", ["elastic", "per_speed", "constant"])
def test_opensim_export_record_re_derived_from_its_primary_fields(opensim_exports, label):
    from hertz_head_drop.engines.base import GAP_M
    _, doc, text = opensim_exports[label]
    scenes = [registry.drop("9mo", "aluminium", h) for h in OS_HEIGHTS]
    m, R, k = doc["mass_kg"], doc["radius_m"], doc["contact_stiffness_N_per_m1.5"]
    assert (m, R, k) == (scenes[0].mass_kg, scenes[0].head.radius_m, scenes[0].stiffness_N_per_m1p5)
    ep = doc["engine_parameters"]
    assert ep["k_N_per_m1p5"] == k
    assert (ep["static_friction"], ep["dynamic_friction"], ep["viscous_friction"]) == (0.0, 0.0, 0.0)
    assert (doc["engine"], doc["subject"], doc["surface"], doc["mode"]) == ("opensim", scenes[0].head.name, "aluminium",
                                                                        "native_hertz")
    assert doc["heights_m"] == OS_HEIGHTS and doc["timestep_s"] == DT and doc["integrator"]["max_step_s"] == DT
    assert doc["reference"].startswith("Hertz with gravity" if label == "elastic" else "Hunt-Crossley with gravity")
    if label != "elastic":
        assert "restitution 0.75 by exact, engines.hertz.dissipative" in doc["reference"]
    assert doc["contact_modulus_Pa"] == pytest.approx(3 * k / (4 * math.sqrt(R)), rel=1e-15)
    assert ep["stiffness"] == pytest.approx(2 ** 1.5 * doc["contact_modulus_Pa"], rel=1e-15)
    # every error is the engine's metric against the reference's, in percent; the verdict is theirs
    rows = doc["achieved"]
    assert [r["height_m"] for r in rows] == OS_HEIGHTS
    for r in rows:
        for q in ("peak_accel_g", "pulse_width_ms", "max_compression_mm", "time_to_peak_ms"):
            assert r[q.rsplit("_", 1)[0] + "_err_pct"] == pytest.approx((r["opensim"][q] / r["hertz"][q] - 1) * 100,
                                                                        rel=1e-12, abs=1e-12)
    worst = max(abs(v) for r in rows for key, v in r.items() if key.endswith("_err_pct"))
    assert doc["worst_err_pct"] == round(worst, 5) and doc["meets_target"]["worst_err_pct"] == worst
    ok = worst <= 0.1 and all(abs(r.get("restitution_err", 0.0)) <= 0.02 for r in rows)
    assert doc["meets_target"]["met"] == ok and doc["meets_target"]["tol_pct"] == 0.1
    # the .osim file holds k as Simbody's stiffness and the file's c, and starts the first height's drop
    s_file, c_in_file = _force_params(text, "head_floor_contact")
    assert s_file == pytest.approx(ep["stiffness"], rel=1e-15) and c_in_file == ep["dissipation"]
    assert 4 / 3 * s_file / 2 ** 1.5 * math.sqrt(R) == pytest.approx(k, rel=1e-14)
    # and Simbody, on the written file, exerts the law with alpha = 1.5 c
    osim_path = Path(opensim_exports[label][0]["files"]["osim"])
    for x, xdot in ((0.003, 0.0), (0.003, 1.5)):
        got = _simbody_force_N(osim_path, x, xdot, coord="drop_y", y0=R, force="head_floor_contact")
        assert got == pytest.approx(k * x ** 1.5 * (1 + 1.5 * ep["dissipation"] * xdot), rel=1e-12)
    coord = re.search(r'<Coordinate name="drop_y">(.*?)</Coordinate>', text, re.S).group(1)
    assert float(re.search(r"<default_value>(.*?)</default_value>", coord).group(1)) == pytest.approx(R + GAP_M,
                                                                                                   rel=1e-15)
    v_start = float(re.search(r"<default_speed_value>(.*?)</default_speed_value>", coord).group(1))
    assert v_start ** 2 + 2 * G * GAP_M == pytest.approx(2 * G * OS_HEIGHTS[0], rel=1e-12) and v_start < 0
    assert float(re.search(r"<mass>(.*?)</mass>", text).group(1)) == m
    assert text.split("\n")[1].startswith(f"<!-- hertz-head-drop: {scenes[0].head.name} on aluminium, OpenSim "
                                          f"HuntCrossleyForce with the Hertz k = {k:.6g} N/m^1.5")
    assert float(re.search(r"<radius>(.*?)</radius>", text).group(1)) == R
    if label == "elastic":
        assert ep["dissipation"] == 0.0 and doc["restitution"] is None
        return
    rs = doc["restitution"]
    assert (rs["target"], rs["damping_formula"], rs["alpha_mode"]) == (0.75, "exact", label)
    own = [own_alpha(s) / 1.5 for s in scenes]             # c per height from the test's ODE (measured 1e-10)
    if label == "constant":
        v_mid = sorted(scenes, key=lambda s: s.v0_mps)[1]
        c_mid = own[scenes.index(v_mid)]
        assert rs["alpha_height_m"] == v_mid.drop_height_m == 0.3 and rs["alpha_v0_mps"] == v_mid.v0_mps
        assert rs["alpha_s_per_m"] == pytest.approx(1.5 * c_mid, rel=1e-9)
        own = [c_mid] * 3
    for row, want in zip(rs["c_per_height"], own):
        assert row["c"] == pytest.approx(want, rel=1e-9)
    # the file's one c is the median height's (0.3 m): the middle of the sorted c's
    assert rs["dissipation_c_in_file"] == ep["dissipation"] == sorted(r["c"] for r in rs["c_per_height"])[1]
    assert ep["dissipation"] == pytest.approx(own[OS_HEIGHTS.index(0.3)], rel=1e-9)
    assert rs["alpha_in_file_s_per_m"] == 1.5 * ep["dissipation"]
    for r in rows:
        assert r["restitution_err"] == r["rebound_velocity_ratio"] - r["reference_restitution"]
    assert doc["meets_target"]["worst_restitution_err"] == max(abs(r["restitution_err"]) for r in rows)
    assert doc["meets_target"]["restitution_tol"] == 0.02
    # the reference's e: the target at every height (per speed), or the law's e with the file's alpha (constant)
    refs = [r["reference_restitution"] for r in rows]
    if label == "per_speed":
        assert refs == pytest.approx([0.75] * 3, abs=1e-9)
    else:
        want = [hc_e(s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps, rs["alpha_s_per_m"]) for s in scenes]
        assert refs == pytest.approx(want, abs=1e-8)
        assert refs[2] > 0.8 > 0.75 > refs[1]               # e falls with the impact speed


def test_worst_at_takes_the_largest_magnitude_and_names_it():
    from hertz_head_drop.engines.opensim.export import worst_at
    rows = [{"height_m": 0.15, "peak_accel_err_pct": 0.02, "pulse_width_err_pct": -0.03, "restitution_err": -0.9},
            {"height_m": 2.0, "time_to_peak_err_pct": -0.05, "max_compression_err_pct": 0.04}]
    assert worst_at(rows) == (0.05, "time to peak", 2.0)
    rows[0]["pulse_width_err_pct"] = -0.07
    assert worst_at(rows) == (0.07, "pulse width", 0.15)


def test_dissipation_and_start_notes_say_the_numbers():
    require("opensim")
    from hertz_head_drop.engines.base import GAP_M
    from hertz_head_drop.engines.opensim.export import dissipation_note, start_note
    assert dissipation_note(0.0, None, "exact") == "Dissipation 0: elastic, restitution 1 at every impact speed."
    scenes = [registry.drop("9mo", "aluminium", h) for h in (0.15, 2.0)]
    rows = [{"rebound_velocity_ratio": 0.8123}, {"rebound_velocity_ratio": 0.6012}]
    c = 0.1277
    text = dissipation_note(c, 0.75, "hunt_crossley", 0.3, rows, scenes, alpha="constant alpha = 0.19 s/m")
    assert text == (f"Dissipation c = 0.1277 s/m (alpha = 1.5 c = {1.5 * c:.6g} s/m): the c for restitution 0.75 "
                    "(hunt_crossley) at the median tuned height (0.3 m). Hunt-Crossley with a constant c gives a "
                    "restitution that depends on the impact speed (alpha v0 sets it): this file gives e = 0.812 at "
                    f"0.15 m (v0 {scenes[0].v0_mps:.3g} m/s); 0.601 at 2 m (v0 {scenes[1].v0_mps:.3g} m/s). Graded "
                    "against the Hunt-Crossley reference with constant alpha = 0.19 s/m.")
    assert "0.19155" in text and "(v0 1.72 m/s)" in text and "(v0 6.26 m/s)" in text
    assert dissipation_note(c, 0.75, "exact", rows=rows) == dissipation_note(c, 0.75, "exact")   # rows need scenes
    bare = dissipation_note(c, 0.75, "exact")
    assert bare.endswith("(alpha v0 sets it).") and "median tuned height." in bare
    v_start = math.sqrt(scenes[0].v0_mps ** 2 - 2 * G * GAP_M)
    assert f"default speed -{v_start:.4g} m/s" in start_note(scenes) and "from 0.15 m" in start_note(scenes)
    assert f"{v_start:.4g}" == "1.71" and "R + 1 mm" in start_note(scenes)


def test_the_force_element_file_repeats_the_osim_force(opensim_exports):
    rec, doc, text = opensim_exports["per_speed"]
    xml = Path(rec["files"]["force_xml"]).read_text()
    assert xml.count("<HuntCrossleyForce name=") == 1
    assert _force_params(xml, "head_floor_contact") == _force_params(text, "head_floor_contact")
    assert f"k = {doc['contact_stiffness_N_per_m1.5']:.6g} N/m^1.5 for a {doc['radius_m']:g} m sphere" in xml


# --- PyBullet damped export --------------------------------------------------------------------
PB_HEIGHTS = (0.15, 0.6, 0.3)          # unsorted: the median speed is the last entry's


def _pb_scenes():
    return [registry.drop("neonate", "aluminium", h, settings=EngineSettings(timestep_s=DT)) for h in PB_HEIGHTS]


@pytest.mark.parametrize("formula", ["exact", "hunt_crossley"])
def test_damped_alpha_modes_against_the_tests_ode_and_the_closed_form(formula):
    require("pybullet")
    from hertz_head_drop.engines.pybullet.export_damped import _alpha
    scenes = _pb_scenes()
    assert _alpha(scenes, 0.75, formula, "per-speed") == {
        "alpha_mode": "per_speed",
        "alpha": "alpha re-derived per impact speed: e = 0.75 is the target by construction at every height"}
    got = _alpha(scenes, 0.75, formula, "constant")
    mid = scenes[2]                                        # 0.3 m: the median impact speed
    want = 1.5 * (1 - 0.75) / mid.v0_mps if formula == "hunt_crossley" else own_alpha(mid)
    assert got["alpha_s_per_m"] == pytest.approx(want, rel=1e-12 if formula == "hunt_crossley" else 1e-9)
    assert (got["alpha_mode"], got["alpha_height_m"], got["alpha_v0_mps"]) == ("constant", 0.3, mid.v0_mps)
    assert got["alpha"] == (f"constant alpha = {got['alpha_s_per_m']:.6g} s/m (e = 0.75 at 0.3 m): e depends on "
                            "impact speed, as Hunt-Crossley predicts")


@pytest.fixture(scope="module")
def damped_exports(tmp_path_factory):
    require("pybullet")
    from hertz_head_drop.engines.pybullet.export import export
    out = {}
    for mode in ("per_speed", "constant"):
        d = tmp_path_factory.mktemp(f"pbd_{mode}")
        rec = export("neonate", DT, PB_HEIGHTS, d, restitution=0.75, alpha_mode=mode)
        out[mode] = json.loads(Path(rec["files"]["json"]).read_text()), Path(rec["files"]["urdf"])
    return out


@pytest.mark.parametrize("mode", ["per_speed", "constant"])
def test_damped_pybullet_record_re_derived_from_its_primary_fields(damped_exports, mode):
    doc, urdf = damped_exports[mode]
    scenes = _pb_scenes()
    m, R = doc["mass_kg"], doc["radius_m"]
    assert (m, R, doc["contact_stiffness_N_per_m1.5"]) == (scenes[0].mass_kg, scenes[0].head.radius_m,
                                                            scenes[0].stiffness_N_per_m1p5)
    v = [math.sqrt(2 * G * h) for h in PB_HEIGHTS]
    assert doc["impact_speeds_mps"] == pytest.approx(v, rel=1e-15) and doc["heights_m"] == list(PB_HEIGHTS)
    assert doc["timestep_s"] == DT and doc["mode"] == "dissipative" and doc["surface"] == "aluminium"
    assert doc["physics_engine_parameters"]["fixedTimeStep"] == DT
    assert doc["physics_engine_parameters"]["gravity"] == [0.0, 0.0, -G]
    assert doc["engine_parameters"]["lateralFriction"] == 0.5 and doc["restitution"]["target"] == 0.75
    assert [f["v0_mps"] for f in doc["fits"]] == pytest.approx(v, rel=1e-15)
    # the speed laws: least squares in log-log through the per-height fits, and their stated deviation
    x = np.log(v)
    for law, key in ((doc["stiffness_law"], "contactStiffness"), (doc["damping_law"], "contactDamping")):
        y = np.log([f[key] for f in doc["fits"]])
        p = float(np.sum((x - x.mean()) * (y - y.mean())) / np.sum((x - x.mean()) ** 2))
        assert law["p"] == pytest.approx(p, rel=1e-9, abs=1e-12)
        assert math.log(law["c"]) == pytest.approx(y.mean() - p * x.mean(), rel=1e-9, abs=1e-12)
        dev = max(abs(law["c"] * vi ** law["p"] / f[key] - 1) for vi, f in zip(v, doc["fits"])) * 100
        assert law["max_law_deviation_pct"] == pytest.approx(dev, rel=1e-9)
    # the file's one contact: both laws at the median impact speed (the 0.3 m drop's)
    v_mid = sorted(v)[1]
    ep = doc["engine_parameters"]
    assert ep["contactStiffness"] == pytest.approx(doc["stiffness_law"]["c"] * v_mid ** doc["stiffness_law"]["p"],
                                                   rel=1e-12)
    assert ep["contactDamping"] == pytest.approx(doc["damping_law"]["c"] * v_mid ** doc["damping_law"]["p"], rel=1e-12)
    link = ET.parse(urdf).getroot().find("link")
    assert float(link.find("contact/stiffness").get("value")) == ep["contactStiffness"]
    assert float(link.find("contact/damping").get("value")) == ep["contactDamping"]
    assert float(link.find("inertial/mass").get("value")) == m
    assert float(link.find("inertial/inertia").get("ixx")) == pytest.approx(0.4 * m * R * R, rel=1e-15)
    # alpha per height: re-derived per speed from the test's ODE, or the constant (median height's) alpha
    rs = doc["restitution"]
    if mode == "per_speed":
        want_alpha = [own_alpha(s) for s in scenes]
        assert want_alpha[0] > want_alpha[2] > want_alpha[1]          # alpha falls with the impact speed
    else:
        want_alpha = [own_alpha(scenes[2])] * 3
        assert rs["alpha_s_per_m"] == pytest.approx(want_alpha[0], rel=1e-9) and rs["alpha_height_m"] == 0.3
    assert rs["damping_alpha_s_per_m"] == pytest.approx(want_alpha, rel=1e-9)
    refs = [hc_e(s.mass_kg, s.stiffness_N_per_m1p5, s.v0_mps, a) for s, a in zip(scenes, want_alpha)]
    assert rs["reference"] == pytest.approx(refs, abs=1e-8)
    if mode == "per_speed":
        assert refs == pytest.approx([0.75] * 3, abs=1e-9)
    rows = doc["achieved"]
    assert [r["height_m"] for r in rows] == list(PB_HEIGHTS)
    assert rs["reference"] == [r["reference_restitution"] for r in rows]
    assert rs["achieved"] == [r["rebound_velocity_ratio"] for r in rows]
    for r in rows:
        assert r["restitution_err"] == pytest.approx(r["rebound_velocity_ratio"] - r["reference_restitution"],
                                                     rel=1e-12, abs=1e-15)
    worst = max(abs(r[k]) for r in rows for k in ("peak_accel_err_pct", "pulse_width_err_pct",
                                                   "max_compression_err_pct"))
    worst_e = max(abs(r["restitution_err"]) for r in rows)
    assert doc["worst_err_pct"] == worst and doc["worst_restitution_err"] == worst_e
    met = worst <= 2.0 and worst_e <= 0.02
    assert doc["meets_target"] == {"met": met, "tol_pct": 2.0, "worst_err_pct": worst, "restitution_tol": 0.02,
                                   "worst_restitution_err": worst_e}
    assert doc["converged"] == met == rs["converged"]


@pytest.mark.parametrize("mode", ["per_speed", "constant"])
def test_damped_pybullet_message_and_urdf_name(damped_exports, mode):
    """The record's message names the law a linear spring-damper cannot follow, and the URDF's robot
    is the head's (a mutation survivor of export_damped: the name and the message were unchecked)."""
    import xml.etree.ElementTree as ET
    doc, urdf = damped_exports[mode]
    assert doc["message"].endswith("; a linear spring-damper cannot follow k x^1.5 (1 + alpha xdot)")
    assert ET.fromstring(urdf.read_text().split("\n", 1)[1]).get("name") == f"{doc['subject']}_head"
    from hertz_head_drop.engines.pybullet.drop import pybullet_version
    assert f"with PyBullet {pybullet_version()}" in urdf.read_text()       # the version it was tuned with
    js = Path(doc["files"]["json"]).read_text()
    assert js == json.dumps(json.loads(js), indent=2, default=float) + "\n"   # the record as written: indent 2
    assert len(doc["fits"]) == len(PB_HEIGHTS)
    for f in doc["fits"]:        # each height's (K, C) fit, with the fit's own verdict
        assert set(f) == {"height_m", "v0_mps", "contactStiffness", "contactDamping", "converged"}
        assert isinstance(f["converged"], bool)


def test_opensim_two_heights_file_holds_the_upper_middle_c(tmp_path):
    """With two tuned heights the file's one c is the upper middle of the sorted per-height c's (the
    median rule of an even count, as the constant-alpha mode's median speed), here 0.15 m's."""
    require("opensim")
    from hertz_head_drop.engines.opensim.export import export
    rec = export("9mo", DT, [0.15, 0.6], tmp_path, restitution=0.75)
    doc = json.loads(Path(rec["files"]["json"]).read_text())
    cs = sorted(r["c"] for r in doc["restitution"]["c_per_height"])
    assert len(cs) == 2 and cs[0] < cs[1]
    assert doc["restitution"]["dissipation_c_in_file"] == doc["engine_parameters"]["dissipation"] == cs[1]


def test_the_damped_pybullet_records_simulation_count_is_the_drops_it_ran(tmp_path, monkeypatch):
    """The record's "simulations" is every PyBullet drop the export ran (the per-height (K, C) fits and
    the constant contact's rows), counted here on the engine itself."""
    require("pybullet")
    from hertz_head_drop.engines.pybullet import drop
    from hertz_head_drop.engines.pybullet.export import export
    n = [0]
    real = drop.PybulletEngine.simulate

    def counted(self, scene):
        n[0] += 1
        return real(self, scene)
    monkeypatch.setattr(drop.PybulletEngine, "simulate", counted)
    rec = export("neonate", DT, [0.15, 0.6], tmp_path, restitution=0.75)
    doc = json.loads(Path(rec["files"]["json"]).read_text())
    assert doc["simulations"] == n[0] > len(doc["achieved"])


def test_opensim_record_states_simbodys_rule_and_its_integrator(opensim_exports):
    """(Unseen-sample survivors, 2026-12-18.) The stiffness rule a user applies by hand, word for word,
    and the integrator block's fields (the max step is the export's timestep)."""
    for label in ("elastic", "per_speed"):
        _, doc, _ = opensim_exports[label]
        assert doc["engine_parameters"]["rule"] == (
            "set this stiffness on both the head's ContactSphere and the floor's ContactHalfSpace: Simbody combines "
            "E^(-2/3) = s1^(-2/3) + s2^(-2/3), so E_c = s / 2^1.5 and F = 4/3 E_c sqrt(R) x^1.5 = k x^1.5")
        assert set(doc["integrator"]) == {"method", "accuracy", "samples_per_pulse", "max_step_s"}
        assert doc["integrator"]["max_step_s"] == DT and doc["integrator"]["accuracy"] > 0
