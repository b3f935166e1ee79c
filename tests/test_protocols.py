"""Certification drop protocols (issue 18): the stored protocols, the grading rules, the Hertz
reference of each corridor, check_model --protocol and export --protocol.

Per protocol, a head that should pass and one that should fail. The MuJoCo heads are spheres
with a linear contact, F = m S x (solref (-S, 0), constant impedance: contact-facts.md), whose
peak is v0 sqrt(S) (gravity aside), so S is set from the corridor without any fitting; the
failing head has 9 S (3x the peak)."""
from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

from hertz_head_drop.calibration import export as export_cli
from hertz_head_drop.compare import check_model as cm
from hertz_head_drop.compare import protocols as P
from hertz_head_drop.scenes import registry
from tests.helpers import require  # noqa: E402

require("mujoco")
G = 9.81
HEAD_MASS_KG = {"hybrid3_50m": 4.54, "hybrid2_50m": 4.54, "q3s_frontal": 2.7, "q3s_lateral": 2.7}  # test heads
NUMBERS = {"heights_m": "heights", "height_tol_m": "height_tol", "peak_low_g": "peak", "peak_high_g": "peak",
           "ringing_max_frac": "ringing", "offaxis_max_g": "offaxis", "duration_level_g": "duration",
           "duration_min_ms": "duration", "duration_max_ms": "duration", "cfc": "cfc", "head_mass_kg": "head_mass",
           "surface": "surface", "site": "site"}


def linear_head(path, mass_kg, peak_g, height_m, factor=1.0, radius_m=0.08):
    """A sphere head whose contact is the linear spring with peak ``peak_g`` at ``height_m``."""
    S = factor * (peak_g * G) ** 2 / (2 * G * height_m)
    path.write_text(f'<mujoco><worldbody><geom name="floor" type="plane" size="5 5 .1"/><body name="head" pos="0 0 1">'
                    f'<freejoint/><geom name="head_g" type="sphere" size="{radius_m}" mass="{mass_kg}" priority="1" '
                    f'condim="1" solref="{-S} 0" solimp="0.99 0.99 0.001 0.5 2"/></body></worldbody></mujoco>')
    return path


def _run(capsys, args):
    rc = cm.main(args)
    return rc, capsys.readouterr()


def test_every_number_has_a_source_and_every_row_says_what_was_not_checked():
    with open(registry.data_file("protocols.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    assert {r["name"] for r in rows} == {"hybrid3_50m", "hybrid2_50m", "q3s_frontal", "q3s_lateral", "loyd_infant"}
    for r in rows:
        for col, src in NUMBERS.items():
            assert r[f"{src}_source"].strip(), (r["name"], col)
        assert r["note"].strip(), r["name"]
    p = P.get("Hybrid2-50m")
    assert (p.heights_m, p.peak_low_g, p.peak_high_g, p.offaxis_max_g) == ((0.254,), 210, 260, 10)
    assert (p.duration_level_g, p.duration_min_ms, p.duration_max_ms) == (100, 0.9, 1.5)
    q = P.get("q3s_lateral")
    assert (q.heights_m, q.height_tol_m, q.peak_low_g, q.peak_high_g, q.offaxis_axis) == ((0.2,), 0.001, 114, 140, "x")


def test_protocol_list_prints_protocols_and_sources(capsys):
    rc = cm.main(["--protocol", "list"])
    out = capsys.readouterr().out
    assert rc == 0
    for name in P.load():
        assert f"{name}:" in out
    assert "572.212" in out and "source peak:" in out and "not checked:" in out


@pytest.mark.parametrize("name", ["hybrid3_50m", "q3s_frontal", "q3s_lateral"])
def test_head_inside_the_corridor_passes_and_one_far_outside_fails(tmp_path, capsys, name):
    p = P.get(name)
    h, mid = p.heights_m[0], 0.5 * (p.peak_low_g + p.peak_high_g)
    good = linear_head(tmp_path / "good.xml", HEAD_MASS_KG[name], mid, h)
    rc, cap = _run(capsys, [str(good), "--body", "head", "--protocol", name, "--out", str(tmp_path / "good")])
    rec = json.loads((tmp_path / "good" / "check.json").read_text())["protocol"]
    rules = {r["rule"]: r for r in rec["per_height"][0]["rules"]}
    assert rc == 0, cap.out + cap.err
    assert p.peak_low_g <= rules["peak_resultant"]["measured"] <= p.peak_high_g
    assert rules["unimodal"]["pass"] and rules["ringing_after_pulse"]["pass"]
    assert rules[f"{p.offaxis_axis}_component"]["pass"] is None   # not measured, and said so
    assert rec["not_graded"] == [f"{p.offaxis_axis}_component"]
    assert "not applied" in rec["site"] and "not graded" in cap.out
    bad = linear_head(tmp_path / "bad.xml", HEAD_MASS_KG[name], mid, h, factor=9.0)
    rc, cap = _run(capsys, [str(bad), "--body", "head", "--protocol", name, "--out", str(tmp_path / "bad")])
    rec = json.loads((tmp_path / "bad" / "check.json").read_text())["protocol"]
    peak = {r["rule"]: r for r in rec["per_height"][0]["rules"]}["peak_resultant"]
    assert rc == 1 and peak["pass"] is False and peak["measured"] > 2.5 * mid
    assert "FAIL" in (tmp_path / "bad" / "report.md").read_text()


def test_hybrid2_duration_rule_no_elastic_head_meets_it(tmp_path, capsys):
    """572.6: >= 100 g for 0.9-1.5 ms. An elastic Hertz head inside 210-260 g stays above 100 g
    for about 2.0-2.3 ms, and a linear spring head for longer; a narrow pulse passes."""
    p = P.get("hybrid2_50m")
    ref = P.hertz_reference(p, 4.54)
    row = ref["per_height"][0]
    for w in ("low", "mid", "high"):
        dur, ok = row[f"grade_at_k_{w}"]["time_at_or_above_100g"]
        assert ok is False and 1.9 < dur < 2.4
    assert row["grade_at_k_mid"]["peak_resultant"][1] is True and not ref["elastic_passes_all_rules_at_mid"]
    # the model that should pass: a narrow accelerometer pulse, 235 g, above 100 g for 1.2 ms
    sigma = 1.2e-3 / (2 * math.sqrt(2 * math.log(235 / 100)))
    t = np.arange(-5e-3, 5e-3, 1e-5)
    g = P.grade_pulse(p, t, 235 * np.exp(-t ** 2 / (2 * sigma ** 2)), 0.254, offaxis_g=2 * np.sin(t * 3e3))
    assert g["passed"] and not g["not_graded"]
    assert g["rules"][0]["measured"] == pytest.approx(235, rel=0.02)
    # a MuJoCo spring head inside the corridor: the peak passes, the duration does not
    good = linear_head(tmp_path / "h2.xml", 4.54, 235, 0.254)
    rc, _ = _run(capsys, [str(good), "--body", "head", "--protocol", "hybrid2_50m", "--out", str(tmp_path / "o")])
    rules = {r["rule"]: r for r in json.loads((tmp_path / "o" / "check.json").read_text())["protocol"]
             ["per_height"][0]["rules"]}
    assert rc == 1 and rules["peak_resultant"]["pass"] and rules["time_at_or_above_100g"]["pass"] is False


def test_loyd_infant_protocol_uses_the_age_group_corridors(tmp_path):
    p = P.get("loyd_infant")
    lo15, hi15, _ = p.corridor(0.15, "neonate")
    assert (lo15, hi15) == pytest.approx((39.29 - 9.62, 39.29 + 9.62))
    m = registry.subject("neonate").mass_kg
    good = linear_head(tmp_path / "n.xml", m, 0.5 * (lo15 + hi15), 0.15)
    rec, _ = P.check_protocol(p, good, "head", None, "mujoco", 1e-4, subject="neonate")
    assert rec["passed"] and [g["height_m"] for g in rec["per_height"]] == [0.15, 0.30]
    bad = linear_head(tmp_path / "nb.xml", m, 0.5 * (lo15 + hi15), 0.15, factor=9.0)
    rec, _ = P.check_protocol(p, bad, "head", None, "mujoco", 1e-4, subject="neonate")
    assert not rec["passed"] and all(not g["rules"][0]["pass"] for g in rec["per_height"])
    with pytest.raises(P.ProtocolError, match=r"give subject=\.\.\. \("):
        p.corridor(0.15)


def test_grading_rules_catch_ringing_a_second_mode_and_off_axis():
    p = P.get("hybrid3_50m")
    t = np.arange(-3e-3, 15e-3, 1e-5)
    tau = 4e-3
    main = np.where((t > 0) & (t < tau), 250 * np.sin(np.pi * t / tau), 0.0)

    def bump(amp, t0, w=1.5e-3):
        return np.where((t > t0) & (t < t0 + w), amp * np.sin(np.pi * (t - t0) / w), 0.0)
    ok = P.grade_pulse(p, t, main + bump(0.05 * 250, 6e-3), 0.376, offaxis_g=np.full_like(t, 3.0))
    assert ok["passed"] and not ok["not_graded"]
    ring = P.grade_pulse(p, t, main + bump(0.15 * 250, 6e-3), 0.376)
    r = {x["rule"]: x for x in ring["rules"]}
    assert r["ringing_after_pulse"]["pass"] is False and r["ringing_after_pulse"]["measured"] == pytest.approx(15, abs=1)
    two = P.grade_pulse(p, t, main + bump(0.5 * 250, 3.5e-3, 2e-3), 0.376)
    assert {x["rule"]: x for x in two["rules"]}["unimodal"]["pass"] is False
    lateral = P.grade_pulse(p, t, main, 0.376, offaxis_g=bump(20, 1e-3))
    assert {x["rule"]: x for x in lateral["rules"]}["lateral_component"]["pass"] is False
    with pytest.raises(P.ProtocolError, match="too low for CFC 1000"):
        P.grade_pulse(p, t[::40], main[::40], 0.376)


def test_hertz_reference_k_range_matches_the_closed_form():
    """The k range against the no-gravity closed form a = (k/m)^(2/5) (5 v0^2/4)^(3/5) (within
    gravity's share, < 1 % in peak at these 225-275 g) and E* = 3 k / (4 sqrt R)."""
    p, m, R = P.get("hybrid3_50m"), 4.54, 0.08
    ref = P.hertz_reference(p, m, radius_m=R)
    row = ref["per_height"][0]
    v0 = math.sqrt(2 * G * 0.376)
    for w, a_g in (("low", 225), ("high", 275), ("mid", 250)):
        k = row[f"k_{w}_N_per_m1p5"]
        assert P.hertz_peak_g(m, k, 0.376) == pytest.approx(a_g, rel=1e-9)
        k_nog = m * (a_g * G / (1.25 * v0 ** 2) ** 0.6) ** 2.5
        assert k == pytest.approx(k_nog, rel=0.03)
        assert row[f"E_star_{w}_Pa"] == pytest.approx(0.75 * k / math.sqrt(R))
    assert ref["range_exists"] and ref["elastic_passes_all_rules_at_mid"]
    # peak depends on k/m only: the k/m range does not change with the mass
    ref2 = P.hertz_reference(p, 2 * m, timestep_s=1e-4)
    assert ref2["per_height"][0]["k_over_m_low_per_s2"] == pytest.approx(row["k_over_m_low_per_s2"], rel=1e-9)


def test_export_for_the_corridor_middle(tmp_path, capsys):
    rc = export_cli.main(["--engine", "mujoco", "--protocol", "hybrid3_50m", "--mass", "4.54", "--out", str(tmp_path)])
    out = capsys.readouterr().out
    assert rc == 0, out
    doc = json.loads(next(tmp_path.glob("*.json")).read_text())
    k_mid = P.k_for_peak(4.54, 250.0, 0.376)
    assert doc["protocol"]["k_mid_N_per_m1p5"] == pytest.approx(k_mid)
    assert doc["contact_stiffness_N_per_m1.5"] == pytest.approx(k_mid)
    assert doc["heights_m"] == [0.376] and doc["mass_kg"] == 4.54
    assert "corridor's middle" in out


@pytest.mark.parametrize("args, msg", [
    (["--protocol", "nope"], "unknown --protocol 'nope'"),
    (["--protocol", "hybrid3_50m", "--heights", "0.3"], "drop --heights"),
    (["--protocol", "loyd_infant"], "give --subject"),
    ([], "--subject is required"),
])
def test_bad_protocol_inputs_are_one_line_errors(tmp_path, capsys, args, msg):
    model = linear_head(tmp_path / "m.xml", 4.54, 250, 0.376)
    rc, cap = _run(capsys, [str(model), "--body", "head", *args, "--out", str(tmp_path / "o")])
    assert rc == 2 and msg in cap.err and len(cap.err.strip().splitlines()) == 1


def test_export_protocol_needs_mass(capsys):
    assert export_cli.main(["--engine", "mujoco", "--protocol", "hybrid3_50m", "--out", "/tmp/never"]) == 2
    assert "needs --mass" in capsys.readouterr().err


def test_protocol_with_subject_adds_a_section_to_the_age_group_check(tmp_path, capsys):
    model = linear_head(tmp_path / "m.xml", 4.54, 250, 0.376)
    rc, _ = _run(capsys, [str(model), "--body", "head", "--protocol", "hybrid3_50m", "--subject", "aprica",
                          "--out", str(tmp_path / "o")])
    rec = json.loads((tmp_path / "o" / "check.json").read_text())
    report = (tmp_path / "o" / "report.md").read_text()
    assert rec["heights_m"] == [0.376] and rec["surface"] == "steel"        # the protocol's drop
    assert rec["protocol"]["passed"] and not rec["passed"]                   # a linear spring is not the Aprica law
    assert rc == 1 and "## Pass/fail: as_given" in report and "## Certification protocol" in report
    assert (tmp_path / "o" / "protocol.csv").exists()
