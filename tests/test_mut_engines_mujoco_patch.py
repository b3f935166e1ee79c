"""Mutation-found gaps in engines/mujoco/patch.py (issue 27 item 1): what ``calibrate_for_mass``
hands the fit (the export's subject, surface, single height, k, settings), what it returns, the
export's dissipative target, and what ``apply_mujoco`` writes into the user's model (the tuned
timestep over the model's own, the ``<numeric>`` tags, margin/gap 0 in geoms and pairs, condim)
and into its record. The fit itself is replaced by a recorder (its physics is tested in
test_fit_mujoco_mutants.py and test_oracles_mass_rescaling.py): the oracle is the values written
here, and the patched file re-read by MuJoCo's own compiler."""
from __future__ import annotations

from types import SimpleNamespace

import pytest

from tests.helpers import require

mujoco = require("mujoco")

from hertz_head_drop.engines.mujoco import fit as mfit  # noqa: E402
from hertz_head_drop.engines.mujoco import patch as P  # noqa: E402
from hertz_head_drop.scenes import registry  # noqa: E402

SOLREF, SOLIMP = [-80000.0, -50.0], [0.2, 0.5, 0.1, 0.001, 10.0]
REST = {"target": 0.75, "damping_formula": "flores", "D": -12.5, "rebound_velocity_ratio": 0.751,
        "worst_restitution_err": 0.001, "tol": 0.005}


@pytest.fixture
def calls(monkeypatch):
    """Replace engines.mujoco.fit.calibrate by a recorder returning fixed, recognisable values."""
    seen = []

    def fake(scene, heights=None, dissipation=None):
        seen.append(SimpleNamespace(scene=scene, heights=heights, dissipation=dissipation))
        return SimpleNamespace(solref=[-90000.0, -20.0], solimp=[0.3, 0.6, 0.1, 0.001, 9.0], converged=True,
                               worst_err_pct=lambda: 0.37, tol_pct=1.0, rollouts=17, restitution=dict(REST))
    monkeypatch.setattr(mfit, "calibrate", fake)
    return seen


def _params(**kw):
    s = registry.drop("9mo", "concrete", 0.3)
    p = {"subject": "9mo", "surface": "concrete", "timestep_s": 1e-4, "heights_m": [0.45], "mass_kg": s.mass_kg,
         "contact_stiffness_N_per_m1.5": 1.23e5, "solref": SOLREF, "solimp": SOLIMP,
         "parameters": {"condim": 3, "cone": "elliptic", "integrator": "implicitfast", "solver": "CG"}}
    p.update(kw)
    return p


def test_the_fit_gets_the_exports_scene_at_the_effective_mass(calls):
    p = _params()
    out = P.calibrate_for_mass(p, 0.8)
    c = calls[0]
    assert c.heights is None and c.dissipation is None          # one height: the scene's own
    assert c.scene.height_m == 0.45 and c.scene.surface.name == "concrete"
    assert (c.scene.mass_kg, c.scene.stiffness_N_per_m1p5) == (0.8, 1.23e5)
    st = c.scene.settings
    assert (st.timestep_s, st.integrator, st.solver, st.cone, st.condim) == (1e-4, "implicitfast", "CG", "elliptic", 3)
    # elastic export: S re-fitted, D keeps its damping force (D m / m_eff)
    assert out == {"solref": [-90000.0, SOLREF[1] * p["mass_kg"] / 0.8], "solimp": [0.3, 0.6, 0.1, 0.001, 9.0],
                   "calibrated_mass_kg": 0.8, "converged": True, "worst_err_pct": 0.37, "tol_pct": 1.0,
                   "heights_m": [0.45], "rollouts": 17}


def test_without_k_the_subjects_own_k_is_used_and_several_heights_go_to_the_fit(calls):
    p = _params(heights_m=[0.3, 0.6])
    del p["contact_stiffness_N_per_m1.5"]
    P.calibrate_for_mass(p, 1.0)
    assert calls[0].heights == [0.3, 0.6]
    assert calls[0].scene.stiffness_N_per_m1p5 == registry.drop("9mo", "concrete", 0.3).stiffness_N_per_m1p5


def test_a_damped_export_is_refitted_with_its_target(calls):
    out = P.calibrate_for_mass(_params(restitution={"target": 0.75, "damping_formula": "flores"}), 0.8)
    assert calls[0].dissipation == {"restitution": 0.75, "damping_formula": "flores"}
    assert out["solref"] == [-90000.0, -20.0]                    # the re-fit's own D
    assert out["restitution"] == REST


@pytest.mark.parametrize("rec, expected", [
    ({"target": 0.6}, {"restitution": 0.6, "damping_formula": "exact"}),
    ({"target": 0.6, "damping_formula": "hunt_crossley"}, {"restitution": 0.6, "damping_formula": "hunt_crossley"}),
    ({"target": 1.0}, None), ({"target": None}, None), (0.6, None)])
def test_the_exports_dissipative_target(rec, expected):
    assert P._dissipation({"restitution": rec}) == expected


MODEL = """<mujoco><option timestep="0.002"/><worldbody>
<geom name="floor" type="plane" size="1 1 .1"/>
<body name="head" pos="0 0 0.3"><freejoint/>
<geom name="skull" type="sphere" size="0.07" mass="1.2" condim="3" margin="0.01" gap="0.005"/></body>
</worldbody><contact><pair geom1="skull" geom2="floor" margin="0.02" gap="0.01" condim="4"/></contact></mujoco>"""


@pytest.fixture
def patched(tmp_path, calls):
    from hertz_head_drop.engines.mujoco.isolate import isolate_mujoco
    src = tmp_path / "m.xml"
    src.write_text(MODEL)
    head = isolate_mujoco(src, body="head")
    p = _params()
    del p["parameters"]["condim"]                                # condim not exported: 1
    rec = P.apply_mujoco(head, p, tmp_path / "patched.xml", m_eff_kg=0.9)
    first = mujoco.MjModel.from_xml_path(str(tmp_path / "patched.xml"))
    # a second patch of the patched file replaces the numerics (one of each, new values)
    head2 = isolate_mujoco(tmp_path / "patched.xml", body="head")
    P.apply_mujoco(head2, p, tmp_path / "again.xml", m_eff_kg=0.7)
    again = mujoco.MjModel.from_xml_path(str(tmp_path / "again.xml"))
    return rec, first, again, p


def test_the_patched_model_has_the_tuned_timestep_and_zero_margins(patched):
    rec, m, _, p = patched
    assert m.opt.timestep == 1e-4
    assert (rec["model_timestep_s"], rec["patched_timestep_s"], rec["exported_timestep_s"]) == (0.002, 1e-4, 1e-4)
    g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "skull")
    assert (m.geom_margin[g], m.geom_gap[g], m.geom_condim[g]) == (0.0, 0.0, 1)
    assert m.npair == 1 and (m.pair_margin[0], m.pair_gap[0], m.pair_dim[0]) == (0.0, 0.0, 1)
    # (MuJoCo's XML writer keeps 6 significant digits)
    assert list(m.pair_solref[0]) == pytest.approx([-90000.0, SOLREF[1] * p["mass_kg"] / 0.9], rel=5e-6)
    assert rec["margin"] == 0.0 and rec["gap"] == 0.0 and rec["condim"] == 1
    assert rec["exported_mass_kg"] == p["mass_kg"] and rec["exported_solref"] == SOLREF
    assert rec["effective_mass_kg"] == 0.9 and rec["recalibration"]["calibrated_mass_kg"] == 0.9


def test_the_patched_model_states_the_effective_mass_and_k_once(patched):
    _, first, again, _ = patched
    for m, m_eff in ((first, 0.9), (again, 0.7)):
        names = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_NUMERIC, i) for i in range(m.nnumeric)]
        assert sorted(names) == ["hertz_head_drop_k_N_per_m1p5", "hertz_head_drop_m_eff_kg"]
        val = {n: m.numeric_data[m.numeric_adr[i]:m.numeric_adr[i] + m.numeric_size[i]].tolist()
               for i, n in enumerate(names)}
        assert val == {"hertz_head_drop_m_eff_kg": [m_eff], "hertz_head_drop_k_N_per_m1p5": [1.23e5]}


def test_a_model_at_the_tuned_timestep_keeps_it(tmp_path, calls):
    from hertz_head_drop.engines.mujoco.isolate import isolate_mujoco
    src = tmp_path / "m.xml"
    src.write_text(MODEL.replace('timestep="0.002"', 'timestep="0.0001"'))
    rec = P.apply_mujoco(isolate_mujoco(src, body="head"), _params(), tmp_path / "p.xml")
    assert rec["model_timestep_s"] == rec["patched_timestep_s"] == 1e-4
    assert rec["condim"] == 3 and rec["effective_mass_kg"] == rec["head_mass_kg"]
    assert rec["mass_rule"] == "re-calibrated on a free sphere of the effective mass, diagexact"   # the rule said
