"""The user's own fall (issue 23): HeadContact, the scenarios, the whole-subtree head contact and
the grading in the same fall, each against an independent value.

Oracles: the test's own ODE of m x'' = m g - k x^1.5 (1 + alpha xdot) (scipy, rtol 1e-12); the
effective mass from an impulse applied through MuJoCo's own dynamics (mj_step); MuJoCo's
collision rule re-evaluated by brute force over every geom pair; rotations measured from the
stepped model's own frames; hand-built trajectories for the grading.
"""
from __future__ import annotations

import json
import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from tests.helpers import hunt_crossley_ode, require

mujoco = require("mujoco")

from hertz_head_drop.compare import own_fall  # noqa: E402
from hertz_head_drop.engines.mujoco import fall as F  # noqa: E402
from hertz_head_drop.engines.mujoco.head_contact import (HeadContact, HeadContactError, head_geoms,  # noqa: E402
                                                         switch_off_head_floor)
from hertz_head_drop.engines.mujoco.hertz_contact import effective_mass  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
MIMO = ROOT / "scenes" / "mimo" / "mimo_scene.xml"
G = 9.81
M, R, K = 1.6106, 0.0741, 2.15e6       # the 11mo head (P15F) and its aluminium k


def _sphere_xml(dt: float, torso_kg: float | None = None, joint: str = "weld") -> str:
    torso = ""
    if torso_kg is not None:   # a torso above the head, joined rigidly (weld: no joint) or by a ball joint
        j = '<joint type="ball"/>' if joint == "ball" else ""
        torso = (f'<body name="torso" pos="0 0 0.25">{j}<geom type="box" size="0.08 0.06 0.1" mass="{torso_kg}" '
                 'contype="0" conaffinity="0"/></body>')
    return (f'<mujoco><option timestep="{dt}"/><worldbody><geom name="floor" type="plane" size="1 1 .1"/>'
            f'<body name="head" pos="0 0 {R + 0.01}"><freejoint/><geom name="skull" type="sphere" size="{R}" '
            f'mass="{M}"/>{torso}</body></worldbody></mujoco>')


def _ode(m: float, k: float, v0: float, alpha: float = 0.0) -> dict:
    return hunt_crossley_ode(m, k, v0, alpha, G)


def _drop(xml: str, h: float, **kw):
    model = mujoco.MjModel.from_xml_string(xml)
    fall = F.prepare(model, "head", f"drop:underside:{h}")
    hc = HeadContact(model, "head", k_N_per_m1p5=K, quiet=True, **kw)
    return model, hc, F.rollout(fall, hc)


# -- HeadContact (applied) against the test's own ODE --------------------------------------
@pytest.mark.parametrize("h", [0.15, 0.6])
def test_applied_head_contact_on_a_free_head_is_the_hertz_ode(h):
    _, _, st = _drop(_sphere_xml(1e-5), h)
    got = own_fall.analyse(st, K)
    ref = _ode(M, K, math.sqrt(2 * G * h))
    assert got["peak_accel_g"] == pytest.approx(ref["peak_accel_g"], rel=2e-4)
    assert got["max_compression_mm"] == pytest.approx(ref["max_compression_mm"], rel=2e-4)
    assert abs(got["pulse_width_ms"] - ref["pulse_width_ms"]) <= 0.011   # one step of 0.01 ms
    assert got["m_eff_touchdown_kg"] == pytest.approx(M, rel=1e-9)
    assert got["force_law_ratio_at_peak"] == pytest.approx(1.0, abs=1e-12)


def test_applied_head_contact_on_a_welded_torso_follows_the_whole_mass():
    """A torso welded above the head: the contact sees head + torso, and so must the law."""
    _, _, st = _drop(_sphere_xml(1e-5, torso_kg=4.0), 0.3)
    got = own_fall.analyse(st, K)
    ref = _ode(M + 4.0, K, math.sqrt(2 * G * 0.3))
    # the accelerometer is the head's: F / (m + M) for a rigid body
    assert got["m_eff_touchdown_kg"] == pytest.approx(M + 4.0, rel=1e-6)
    assert got["peak_accel_g"] == pytest.approx(ref["peak_accel_g"], rel=5e-4)
    assert got["max_compression_mm"] == pytest.approx(ref["max_compression_mm"], rel=5e-4)


@pytest.mark.parametrize("h", [0.15, 0.3, 2.0])
def test_damped_head_contact_rebounds_with_the_asked_restitution(h):
    """restitution 0.75 at every height: alpha solved per impact (the damped MuJoCo fit missed by 3.2 %
    over 0.15-2 m); the achieved e against the test's own ODE."""
    model, hc, st = _drop(_sphere_xml(1e-5), h, restitution=0.75)
    v0 = hc.impact_speed_mps
    assert v0 == pytest.approx(math.sqrt(2 * G * h), rel=2e-3)
    assert _ode(M, K, v0, hc.alpha_s_per_m)["e"] == pytest.approx(0.75, abs=1e-6)   # the alpha is the exact one
    got = own_fall.analyse(st, K)
    j1 = int(np.flatnonzero(st.force_N > 0)[-1]) + 1
    e_sim = st.head_vz_mps[j1] / v0
    assert e_sim == pytest.approx(0.75, abs=0.004)
    ref = _ode(M, K, v0, hc.alpha_s_per_m)
    assert got["peak_accel_g"] == pytest.approx(ref["peak_accel_g"], rel=1e-3)
    assert got["pulse_width_ms"] == pytest.approx(ref["pulse_width_ms"], abs=0.011)
    # and a constant alpha is kept as given (no per-impact solve)
    _, hc2, _ = _drop(_sphere_xml(1e-5), h, restitution=0.75, alpha_s_per_m=0.1)
    assert hc2.alpha_s_per_m == 0.1


def test_damped_reference_in_a_whole_model_rebounds_with_e_of_the_whole_mass():
    """check_fall with restitution: the in-model reference (a torso welded above the head) keeps the
    Hunt-Crossley law for the mass the contact sees; against the test's ODE of head + torso."""
    import tempfile
    with tempfile.TemporaryDirectory() as d:
        p = Path(d) / "welded.xml"
        p.write_text(_sphere_xml(1e-5, torso_kg=4.0))
        r = own_fall.check_fall(p, "head", "drop:underside:0.3", "11mo", timestep_s=1e-5, restitution=0.6,
                                keep_traces=True)
    ref = r.reference
    assert ref["m_eff_touchdown_kg"] == pytest.approx(M + 4.0, rel=1e-6)
    from hertz_head_drop.engines.hertz.dissipative import exact_alpha
    v0 = math.sqrt(2 * G * 0.3)
    ode = _ode(M + 4.0, K, v0, exact_alpha(M + 4.0, K, v0, 0.6, G))
    assert ode["e"] == pytest.approx(0.6, abs=1e-6)
    assert ref["peak_accel_g"] == pytest.approx(ode["peak_accel_g"], rel=1e-3)
    assert ref["max_compression_mm"] == pytest.approx(ode["max_compression_mm"], rel=1e-3)
    assert "restitution 0.6" in ref["contact"]


def test_head_contact_keeps_every_other_contact_and_drops_only_head_floor():
    """MuJoCo's rule (ct1 & ca2) || (ct2 & ca1), brute force over every geom pair, before and after."""
    xml = ('<mujoco><worldbody><geom name="floor" type="plane" size="1 1 .1" contype="3" conaffinity="1"/>'
           '<geom name="wall" type="box" pos="2 0 0" size=".1 .1 .1" contype="4" conaffinity="4"/>'
           '<body name="torso" pos="0 0 1"><freejoint/><geom name="t" type="box" size=".1 .1 .1" contype="1" '
           'conaffinity="2"/><geom name="t2" type="box" pos="0 .3 0" size=".05 .05 .05" contype="4" conaffinity="4"/>'
           '<body name="head" pos="0 0 .3"><joint type="ball"/><geom name="skull" type="sphere" size=".07"/>'
           '<body name="eye" pos=".07 0 0"><joint type="hinge"/><geom name="eye" type="sphere" size=".01" '
           'contype="2" conaffinity="1"/></body></body></body></worldbody></mujoco>')
    model = mujoco.MjModel.from_xml_string(xml)
    bid = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "head")
    heads = head_geoms(model, bid)
    gid = {mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, g): g for g in range(model.ngeom)}
    assert heads == [gid["skull"], gid["eye"]]          # the eye in the child body belongs to the head

    def rule():
        ct, ca = model.geom_contype.copy(), model.geom_conaffinity.copy()
        return {(a, b): bool((ct[a] & ca[b]) or (ct[b] & ca[a])) for a in range(model.ngeom)
                for b in range(a + 1, model.ngeom)}
    before = rule()
    switch_off_head_floor(model, heads, gid["floor"])
    after = rule()
    for (a, b), was in before.items():
        head_floor = gid["floor"] in (a, b) and ({a, b} & set(heads))
        world_pair = model.geom_bodyid[a] == 0 and model.geom_bodyid[b] == 0
        if head_floor:
            assert not after[(a, b)], (a, b)
        elif not world_pair:
            assert after[(a, b)] == was, (a, b)


def test_effective_mass_against_an_impulse_through_mujocos_own_dynamics():
    """m_eff = 1/(n^T J M^-1 J^T n) against dv = f dt / m_eff of one Euler step of the model."""
    model, _ = F.load(MIMO, "head", 1e-4)
    fall = F.prepare(model, "head", "topple:back:30")
    d = mujoco.MjData(model)
    d.qpos[:] = fall.qpos
    mujoco.mj_forward(model, d)
    ft = np.zeros(6)
    mujoco.mj_geomDistance(model, d, fall.head_geoms[0], fall.floor, 10.0, ft)   # the skull's lowest point
    p = ft[:3].copy()
    me = effective_mass(model, d, fall.head_body, p)
    model.opt.integrator = int(mujoco.mjtIntegrator.mjINT_EULER)
    model.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT | mujoco.mjtDisableBit.mjDSBL_SPRING
                                  | mujoco.mjtDisableBit.mjDSBL_DAMPER | mujoco.mjtDisableBit.mjDSBL_EULERDAMP
                                  | mujoco.mjtDisableBit.mjDSBL_GRAVITY)
    f = 10.0
    mujoco.mj_applyFT(model, d, np.array([0, 0, f]), np.zeros(3), p, fall.head_body, d.qfrc_applied)
    d.qvel[:] = 0
    mujoco.mj_step(model, d)
    jac = np.zeros((3, model.nv))
    d2 = mujoco.MjData(model)
    d2.qpos[:] = fall.qpos
    mujoco.mj_forward(model, d2)
    mujoco.mj_jac(model, d2, jac, None, p, fall.head_body)
    dv = float(jac[2] @ d.qvel)
    assert me == pytest.approx(f * model.opt.timestep / dv, rel=1e-6)
    assert 1.7748 < me < 10.905    # between the head body alone and the whole body


# -- the head is the whole subtree, named by the user's names or the user's own indices --------
def test_mimo_head_contact_is_head_and_both_eyes_by_the_users_indices():
    model = mujoco.MjModel.from_xml_path(str(MIMO))
    hc = HeadContact(model, "head", "11mo", quiet=True)
    labels = hc.to_dict()["head_geoms"]
    assert labels[0] == "head" and len(labels) == 3
    for lab in labels[1:]:
        i = int(lab.split("#")[1])
        assert mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_GEOM, i) is None
        body = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, model.geom_bodyid[i])
        assert body in ("left_eye", "right_eye")
        assert model.geom_size[i][0] == pytest.approx(0.01125)


# -- scenarios: the initial state, measured on the model's own frames ---------------------------
def test_topple_is_tilted_about_its_lowest_point_by_the_asked_angle():
    model, _ = F.load(MIMO, "head", 1e-4)
    d = mujoco.MjData(model)
    for direction, sign_x in (("back", -1), ("forward", 1)):
        fall = F.prepare(model, "head", f"topple:{direction}:20")
        d.qpos[:] = fall.qpos
        mujoco.mj_forward(model, d)
        hip = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, "hip")
        up = d.xmat[hip].reshape(3, 3)[:, 2]
        assert math.degrees(math.acos(up[2])) == pytest.approx(20.0, abs=1e-6)
        assert np.sign(up[0]) == sign_x            # MIMo faces +x: back tips the top towards -x
        low = min(mujoco.mj_geomDistance(model, d, g, fall.floor, 10.0, None) for g in range(1, model.ngeom)
                  if model.geom_contype[g] or model.geom_conaffinity[g])
        assert low == pytest.approx(F.REST_GAP_M, abs=1e-9)
        assert not fall.qvel.any()


def test_drop_site_points_down_and_starts_at_the_fall_speed():
    model, _ = F.load(MIMO, "head", 1e-4)
    fall = F.prepare(model, "head", "drop:forehead:0.4")
    d = mujoco.MjData(model)
    d.qpos[:] = fall.qpos
    mujoco.mj_forward(model, d)
    hid = fall.head_body
    assert (d.xmat[hid].reshape(3, 3) @ [1, 0, 0])[2] == pytest.approx(-1.0, abs=1e-9)
    v_touch = math.sqrt(fall.qvel[2] ** 2 + 2 * G * F.GAP_M)
    assert v_touch == pytest.approx(math.sqrt(2 * G * 0.4), rel=1e-12)
    assert F.deepest_point(model, d, fall.head_geoms, fall.floor)[0] == pytest.approx(F.GAP_M, abs=1e-9)


def test_state_and_keyframe_scenarios_start_from_the_given_state(tmp_path):
    model, _ = F.load(MIMO, "head", 1e-4)
    q = model.qpos0.copy()
    q[2] += 0.1
    v = np.zeros(model.nv)
    v[2] = -1.0
    p = tmp_path / "s.json"
    p.write_text(json.dumps({"qpos": q.tolist(), "qvel": v.tolist()}))
    fall = F.prepare(model, "head", f"state:{p}")
    assert np.array_equal(fall.qpos, q) and np.array_equal(fall.qvel, v)
    p.write_text(json.dumps({"qpos": q[:-1].tolist()}))
    with pytest.raises(HeadContactError, match=f"qpos has {model.nq - 1} values .* nq {model.nq}"):
        F.prepare(model, "head", f"state:{p}")


@pytest.mark.parametrize("bad, words", [("topple:up", "direction 'up'"), ("drop:lead:-1", "drop height '-1'"),
                                        ("drop:nose:0.3", "site 'nose'"), ("fall", "not understood"),
                                        ("topple:back:95", "tilt '95'")])
def test_bad_scenarios_are_one_line_naming_the_value(bad, words):
    with pytest.raises(HeadContactError, match=words):
        F.parse_scenario(bad)


# -- the grading, on hand-built trajectories ---------------------------------------------------
def _states(scale: float = 1.0, lag: int = 0, n: int = 400, dt: float = 1e-5) -> F.FallStates:
    t = np.arange(n) * dt
    x = np.where((t > 0.0005) & (t < 0.0035), 0.008 * np.sin(np.pi * (t - 0.0005) / 0.003), -0.001)
    Fz = np.where(x > 0, scale * K * np.clip(x, 0, None) ** 1.5, 0.0)
    if lag:
        Fz[np.flatnonzero(Fz > 0)[:lag]] = 0.0
    vz = np.cumsum(np.r_[0, (Fz[:-1] / M - G) * dt]) - 2.0
    return F.FallStates(t, np.zeros(n), vz, x, Fz, Fz[:, None], np.zeros(n), np.full(n, M), G, dt, ["skull"],
                        "native", M, M, M)


def test_grading_ratio_exponent_and_a_penetration_without_force():
    ref = own_fall.analyse(_states(), K)
    assert ref["force_law_ratio_at_peak"] == pytest.approx(1.0) and ref["loading_exponent"] == pytest.approx(1.5)
    stiff = own_fall.analyse(_states(1.1), K)
    dep, ok, failed = own_fall.grade(stiff, ref)
    assert dep["force_law_ratio_at_peak"] == pytest.approx(10.0) and not ok
    assert "force_law_ratio_at_peak" in failed and "peak_accel_g" in failed
    assert own_fall.grade(ref, ref)[1] is True
    gap = own_fall.analyse(_states(lag=30), K)
    assert gap["penetration_without_force_ms"] == pytest.approx(0.30)
    assert any("before any force" in n for n in gap["notes"])
    none = _states(0.0)
    none_m = own_fall.analyse(none, K)
    assert none_m["head_strike"] is False and own_fall.grade(none_m, ref) == ({}, None, [])


# -- check-model --scenario on MIMo: the isolated patch is not valid in a whole-body fall -------
@pytest.fixture(scope="module")
def export_11mo(tmp_path_factory):
    from hertz_head_drop.engines.mujoco.export import export
    out = tmp_path_factory.mktemp("exp11")
    return Path(export("11mo", 1e-4, [0.15, 0.3], out)["files"]["json"])


def test_check_model_scenarios_on_mimo_grade_the_users_fall(tmp_path, export_11mo):
    out = tmp_path / "c"
    r = subprocess.run([sys.executable, str(ROOT / "compare" / "check_model.py"), str(MIMO), "--body", "head",
                        "--subject", "11mo", "--heights", "0.3", "--apply", str(export_11mo),
                        "--scenario", "drop:lead:0.3", "--out", str(out)], capture_output=True, text=True,
                       env={"MPLBACKEND": "Agg", "PATH": "/usr/bin:/bin"})
    assert r.returncode == 1, r.stderr[-2000:]      # the isolated PASS does not carry over
    rec = json.loads((out / "check.json").read_text())
    fall = rec["own_falls"][0]
    assert fall["status"] == "FAIL" and "own_falls" in rec["verdict_stages"]
    setups = {s["setup"]: s for s in fall["setups"]}
    # issue 23, measured with independent code: F = 5.76 k x^1.5 head-first, m_eff 10.27 kg at touchdown
    assert setups["patched"]["metrics"]["force_law_ratio_at_peak"] == pytest.approx(5.76, rel=0.03)
    assert setups["patched"]["metrics"]["m_eff_touchdown_kg"] == pytest.approx(10.27, rel=0.01)
    assert fall["reference"]["force_law_ratio_at_peak"] == pytest.approx(1.0, abs=1e-9)
    csv = (out / "own_falls.csv").read_text().splitlines()
    assert csv[0].startswith("scenario,setup,") and len(csv) == 1 + 5     # reference + 4 set-ups
    # the isolated patch says where it holds, and that this fall is outside it
    built = setups["patched"]["metrics"]["patch_built_for_m_eff_kg"]
    assert built == pytest.approx(1.7748, rel=1e-3)                          # the isolated head's mass
    assert any("outside the +-2%" in n and "HeadContact" in n for n in setups["patched"]["metrics"]["notes"])
    # the patch check-model writes for this fall is built for the effective mass the reference sees there
    own = setups["patched_for_this_fall"]["metrics"]
    # (the file stores it to 6 significant digits)
    assert own["patch_built_for_m_eff_kg"] == pytest.approx(fall["reference"]["m_eff_touchdown_kg"], rel=1e-5)
    assert not any("outside" in n for n in own.get("notes", []))
    assert (out / "mimo_scene_patched_drop_lead_0.3.xml").is_file()
    assert own["verdict_setup"] and not setups["patched"]["metrics"]["verdict_setup"]
    assert "own fall drop:lead:0.3 patched" in r.stdout and "FAIL" in r.stdout


def test_check_model_bad_scenario_is_one_line_exit_2(tmp_path):
    r = subprocess.run([sys.executable, str(ROOT / "compare" / "check_model.py"), str(MIMO), "--body", "head",
                        "--subject", "11mo", "--scenario", "topple:up", "--out", str(tmp_path)],
                       capture_output=True, text=True)
    assert r.returncode == 2
    assert r.stderr.strip().count("\n") == 0 and "direction 'up'" in r.stderr


def test_an_explicit_head_floor_pair_is_switched_off_and_the_law_applied():
    """pair_head.xml: the head touches the floor only through a <pair>; the applied law replaces it."""
    model = mujoco.MjModel.from_xml_path(str(ROOT / "tests" / "fixtures" / "pair_head.xml"))
    model.opt.timestep = 1e-5
    fall = F.prepare(model, "head", "drop:underside:0.3")
    hc = HeadContact(model, "head", k_N_per_m1p5=K, quiet=True)
    assert any("<pair> head_floor" in n for n in hc.notes)
    st = F.rollout(fall, hc)
    d = mujoco.MjData(model)
    d.qpos[:] = fall.qpos
    d.qvel[:] = fall.qvel
    native = 0
    for _ in range(len(st.t_s)):
        hc.step(d)
        native += d.ncon
    assert native == 0                      # no native head-floor contact was ever made
    got = own_fall.analyse(st, K)
    ref = _ode(2.1594, K, math.sqrt(2 * G * 0.3))
    assert got["peak_accel_g"] == pytest.approx(ref["peak_accel_g"], rel=2e-4)


def test_the_verdict_is_about_the_users_model_when_the_head_is_attached(tmp_path, export_11mo):
    """An attached head: the isolated stage is kept, and the whole body's head-first fall decides too."""
    from hertz_head_drop.compare import check_model as cm
    import pybullet_data
    humanoid = Path(pybullet_data.getDataPath()) / "mjcf" / "humanoid.xml"
    rec = cm.check(humanoid, "11mo", geom="head", heights_m=[0.3], apply=str(export_11mo), out=tmp_path / "h")
    assert rec["verdict_stages"] == ["applied", "own_falls"]
    assert [r["scenario"] for r in rec["own_falls"]] == ["drop:lead:0.3"]
    import pandas as pd
    rows = pd.read_csv(tmp_path / "h" / "check.csv")
    assert rows[(rows.stage == "applied") & rows.metric.isin(["peak_accel_g"])]["pass"].all()   # isolated: PASS
    assert not rec["passed"]                                   # the pasted file fails in the whole body
    assert any("the head is attached" in n for n in rec["notes"])
    report = (tmp_path / "h" / "report.md").read_text()
    assert "## Pass/fail: applied (isolated head: the certification-style drop, valid for that test only)" in report
    assert "## Your own falls" in report
    # a free head (nothing attached) is graded as before
    free = cm.check(ROOT / "tests" / "fixtures" / "chin_strike.xml", "11mo", body="head", heights_m=[0.3],
                    out=tmp_path / "f")
    assert "own_falls" not in free["verdict_stages"] and "own_falls" not in free
    iso = cm.check(humanoid, "11mo", geom="head", heights_m=[0.3], out=tmp_path / "i", isolated_only=True)
    assert iso["verdict_stages"] == ["as_given"]


def test_the_export_says_where_it_holds_and_what_to_use_on_a_body(export_11mo):
    rec = json.loads(export_11mo.read_text())
    ms = rec["mass_scaling"]
    assert ms["built_for_m_eff_kg"] == rec["mass_kg"]
    assert ms["m_eff_range_within_2pct_kg"] == pytest.approx([rec["mass_kg"] * 0.98, rec["mass_kg"] * 1.02])
    xml = Path(rec["files"]["default_class"] if "default_class" in rec["files"] else
               next(p for p in rec["files"].values() if p.endswith("_default.xml"))).read_text()
    comment = xml.split("-->")[0]
    assert "HeadContact" in comment and "effective mass" in comment and "- -" not in comment


def test_check_model_says_on_the_console_what_the_patch_changes(tmp_path, export_11mo):
    r = subprocess.run([sys.executable, str(ROOT / "compare" / "check_model.py"), str(ROOT / "tests" / "fixtures" /
                        "chin_strike.xml"), "--body", "head", "--subject", "11mo", "--heights", "0.3", "--apply",
                        str(export_11mo), "--out", str(tmp_path)], capture_output=True, text=True,
                       env={"MPLBACKEND": "Agg", "PATH": "/usr/bin:/bin"})
    assert r.returncode in (0, 1) and "Traceback" not in r.stderr, r.stderr[-1000:]
    assert r.stdout.rstrip().splitlines()[-1].startswith("check_model: ")     # it ran to its verdict line
    line = next(x for x in r.stdout.splitlines() if x.strip().startswith("patched "))
    assert "diagexact enabled (a global option" in line and "condim" in line and "priority" in line


def test_whole_model_names_unnamed_geoms_by_the_users_own_index(tmp_path):
    """Issue 23: the whole-model stage named MIMo's eyes "geom8, geom9", one off from the user's model
    (the stage's own floor, added to the world, shifted every later index)."""
    from hertz_head_drop.compare import check_model as cm
    rec = cm.check(MIMO, "11mo", body="head", heights_m=[0.3], whole_model=True, impact_site="forehead",
                   out=tmp_path)
    user = mujoco.MjModel.from_xml_path(str(MIMO))
    labels = [g for r in rec["whole_model"]["per_height"] for g in r["other_geoms"]]
    unnamed = [g for g in labels if mujoco.mj_name2id(user, mujoco.mjtObj.mjOBJ_GEOM, g) < 0]
    assert unnamed and all(g.startswith("geom#") for g in unnamed), unnamed
    for g in unnamed:
        i = int(g[5:])
        assert mujoco.mj_id2name(user, mujoco.mjtObj.mjOBJ_GEOM, i) is None and user.geom_bodyid[i] != 0
        assert user.geom_contype[i] or user.geom_conaffinity[i]


def test_a_pass_names_the_file_that_holds_in_each_fall(tmp_path, export_11mo):
    """MIMo tipping back from sitting: the patch built for that fall meets the targets, and the verdict
    line names that file (not the isolated patch, which fails there)."""
    r = subprocess.run([sys.executable, str(ROOT / "compare" / "check_model.py"), str(MIMO), "--body", "head",
                        "--subject", "11mo", "--heights", "0.3", "--apply", str(export_11mo), "--scenario",
                        "topple:back", "--keyframe", "sitting", "--out", str(tmp_path)], capture_output=True, text=True,
                       env={"MPLBACKEND": "Agg", "PATH": "/usr/bin:/bin"})
    rec = json.loads((tmp_path / "check.json").read_text())
    setups = {s["setup"]: s for s in rec["own_falls"][0]["setups"]}
    assert setups["patched"]["passed"] is False and setups["patched_for_this_fall"]["passed"] is True
    assert rec["passed"] and r.returncode == 0, r.stdout[-1500:]     # isolated test and that fall both hold
    last = r.stdout.rstrip().splitlines()[-1]
    assert last.endswith("(the file that holds in each fall graded: topple:back: "
                         "mimo_scene_patched_topple_back.xml)"), last
