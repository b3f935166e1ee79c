"""One contract test over every registered engine (issue 24, rule 1), as scikit-learn's
``parametrize_with_checks``: each engine declares its roles (``engines/roles.py``) and each
declared role is checked here, by behaviour, the same way for every engine. A new engine is one
folder plus one registry line; if it passes this file, run_all, drop, export and check_model can
use it. ``test_a_minimal_new_engine_passes_the_contract`` shows it with an engine written in the
test itself.

What each role must do (checked below):
* simulate: ``engine().simulate(scene)`` returns a physical Trajectory (the scene's mass,
  increasing time, F >= 0, a = F/m, first contact at t = 0, a pulse), and a timestep too coarse
  for the Hertz pulse is refused with TimestepTooCoarseError (stepping engines);
* tune: every run's params record ``converged``, ``worst_err_pct``, ``tol_pct`` and ``meets_target``
  (worst <= tol); the tuned engine re-simulated is within its recorded worst error;
* export: the written JSON equals the record, reloads through the parameter-file reader, and the
  engine built from it re-simulates each height to the record's ``achieved`` errors;
* user_model: the exported model file, read back as a user's model, drops a head of the subject's
  mass; ``apply`` writes a patched file that reads back;
* whole_model: the same model dropped whole gives the free head's effective mass (m_eff = m);
* bench: ``(suite drop, bare loop, steps, close)`` whose two callables each run one drop.
"""
from __future__ import annotations

import inspect
import json

import numpy as np
import pytest

from hertz_head_drop import engines
from hertz_head_drop.engines.base import EngineBackend, NotSupported, TimestepTooCoarseError, Trajectory
from hertz_head_drop.engines.metrics import metrics
from hertz_head_drop.engines.roles import ROLE_OF, ROLES
from hertz_head_drop.scenes import EngineSettings, registry
from tests.helpers import require

SUBJECT, HEIGHT_M, DT_S = "9mo", 0.3, 1e-4


def _scene(dt_s: float = DT_S):
    return registry.drop(SUBJECT, "aluminium", HEIGHT_M, settings=EngineSettings(timestep_s=dt_s))


def _usable(name: str) -> EngineBackend:
    b = engines.backend(name)
    if b.simulator is not None:
        require(b.simulator)            # skips with the reason, or fails when CI requires the engine
    return b


def _role_cases(role: str) -> list[str]:
    return [n for n in engines.REGISTRY if engines.backend(n).offers(role)]


# -- the declaration: roles exist, calls are there or absent, signatures match --------------------
@pytest.mark.parametrize("name", list(engines.REGISTRY))
def test_roles_are_declared_and_only_their_calls_exist(name):
    b = engines.backend(name)
    cls = type(b)
    assert "simulate" in b.roles and set(b.roles) <= set(ROLES), b.roles
    own = {k for c in cls.__mro__ if c is not EngineBackend and issubclass(c, EngineBackend) for k in vars(c)}
    for role in ROLES.values():
        for call in role.calls:
            if role.name in b.roles:
                assert call in own, f"{name} declares role {role.name} but does not implement {call}"
            else:
                assert call not in own, f"{name} implements {call} without declaring role {role.name}"
                assert not hasattr(b, call)
                with pytest.raises(NotSupported, match=repr(name)):
                    getattr(b, call)
    assert b.whole_model == ("whole_model" in b.roles)


def _signature_cases():
    return [(n, call) for n in engines.REGISTRY for r in engines.backend(n).roles for call in ROLES[r].calls]


@pytest.mark.parametrize("name,call", _signature_cases())
def test_every_role_call_has_the_role_signature(name, call):
    ref = list(inspect.signature(getattr(ROLES[ROLE_OF[call]].reference, call)).parameters.values())[1:]
    got = list(inspect.signature(getattr(type(engines.backend(name)), call)).parameters.values())[1:]
    if [p.kind for p in ref] == [inspect.Parameter.VAR_KEYWORD]:      # the engine's own keyword parameters
        assert all(p.kind == p.VAR_KEYWORD or p.default is not p.empty for p in got), got
        return

    def shape(ps):      # a **catch-all's own name is free
        return [(p.kind,) if p.kind == p.VAR_KEYWORD else (p.name, p.kind, p.default) for p in ps]
    assert shape(got) == shape(ref)


# -- simulate ----------------------------------------------------------------------------------
def _assert_physical(tr: Trajectory, scene, mass_kg: float) -> None:
    assert isinstance(tr, Trajectory)
    assert tr.mass_kg == pytest.approx(mass_kg, rel=1e-12)
    assert np.all(np.diff(tr.t_s) > 0)
    assert tr.force_N.min() >= -1e-9 * tr.force_N.max()
    np.testing.assert_allclose(tr.a_mps2, tr.force_N / tr.mass_kg, rtol=1e-9, atol=1e-9)
    # first contact is t = 0: the interpolated compression there is within one step's travel of 0
    assert abs(np.interp(0.0, tr.t_s, tr.x_m)) <= scene.v0_mps * scene.settings.timestep_s * 1.01
    assert tr.x_m.max() > 0 and tr.force_N.max() > 0


@pytest.mark.parametrize("name", list(engines.REGISTRY))
def test_simulate_returns_a_physical_trajectory(name):
    b = _usable(name)
    assert isinstance(b.version(), str) and b.version()
    sc = _scene()
    try:
        tr = b.engine().simulate(sc)          # the simulator's own defaults
    except engines.EngineError as e:          # or a one-line refusal that names what to pass
        assert "pass " in str(e) and "\n" not in str(e), e
        assert b.offers("tune"), f"{name}: engine() cannot simulate and nothing can tune it"
        tr = b.tune(b.runs[0], [sc], DT_S)[0].simulate(sc)
    _assert_physical(tr, sc, sc.mass_kg)


@pytest.mark.parametrize("name", [n for n in engines.REGISTRY if engines.backend(n).simulator is not None])
def test_a_coarse_timestep_is_refused_or_still_meets_the_law(name):
    """A timestep with 7.5 steps over the Hertz pulse: a fixed-step engine refuses it with the
    one resolution rule (engines.base.require_steps); an adaptive one (OpenSim's integrator
    takes its own steps) must then still be within 0.1 % of the exact law."""
    b = _usable(name)
    sc = _scene(dt_s=2e-3)
    eng = b.tune(b.runs[0], [_scene()], DT_S)[0] if b.offers("tune") else b.engine()
    try:
        tr = eng.simulate(sc)
    except TimestepTooCoarseError as e:
        assert "steps over the analytic Hertz pulse" in str(e), e
        return
    m, mh = metrics(tr), metrics(engines.get_engine("hertz").simulate(sc))
    err = max(abs(m[q] / mh[q] - 1) * 100 for q in ("peak_accel_g", "pulse_width_ms", "max_compression_mm"))
    assert err <= 0.1, f"{name} accepted a 2 ms timestep and errs {err:.3g} %"


# -- tune --------------------------------------------------------------------------------------
def _runs():
    return [(n, r) for n in _role_cases("tune") for r in engines.backend(n).runs]


@pytest.mark.parametrize("name,run", _runs())
def test_a_tuned_run_reproduces_its_recorded_error(name, run):
    b = _usable(name)
    sc = _scene()
    eng, params = b.tune(run, [sc], DT_S)
    assert isinstance(params["converged"], bool) and params["tol_pct"] > 0
    m, mh = metrics(eng.simulate(sc)), metrics(engines.get_engine("hertz").simulate(sc))
    err = max(abs(m[q] / mh[q] - 1) * 100 for q in ("peak_accel_g", "pulse_width_ms", "max_compression_mm"))
    # the recorded worst is over these three metrics and maybe more (OpenSim's adds the time to
    # peak), rounded to 1e-3 %: it bounds them
    worst, tol = float(params["worst_err_pct"]), float(params["tol_pct"])
    assert err <= worst + 5e-4, (err, worst)
    assert params["meets_target"] is (worst <= tol)


# -- export ------------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def exports(tmp_path_factory):
    """name -> (record, out_dir): one single-height export per exporting engine, made once."""
    out = {}

    def get(name):
        if name not in out:
            d = tmp_path_factory.mktemp(f"export_{name}")
            out[name] = (_usable(name).export(SUBJECT, DT_S, [HEIGHT_M], d), d)
        return out[name]
    return get


@pytest.mark.parametrize("name", _role_cases("export"))
def test_an_export_reloads_and_resimulates_to_its_achieved_errors(name, exports):
    from hertz_head_drop.calibration import params_file
    b = _usable(name)
    rec, _ = exports(name)
    path = rec["files"]["json"]
    assert json.loads(json.dumps(rec, default=float)) == json.loads(open(path).read())
    doc = params_file.load(path, engine=name)
    sc = _scene()
    eng, used = b.engine_for_params(doc, sc)
    assert used["mass_matches"] is True
    m, mh = metrics(eng.simulate(sc)), metrics(engines.get_engine("hertz").simulate(sc))
    (row,) = [a for a in rec["achieved"] if a["height_m"] == pytest.approx(HEIGHT_M)]
    for q in ("peak_accel", "pulse_width", "max_compression"):
        key = {"peak_accel": "peak_accel_g", "pulse_width": "pulse_width_ms", "max_compression": "max_compression_mm"}[q]
        assert (m[key] / mh[key] - 1) * 100 == pytest.approx(row[f"{q}_err_pct"], abs=1e-6), q


def _model_file(b: EngineBackend, rec: dict):
    """The exported file the engine reads back as a user's model (the JSON and snippets are not)."""
    errors = []
    for key, path in rec["files"].items():
        if key == "json":
            continue
        try:
            return path, b.isolate(path, body="head")
        except (engines.EngineError, ValueError, OSError) as e:   # a snippet, not a model
            errors.append(f"{key}: {e}")
    pytest.fail(f"no exported file of {b.name} reads back as a model: {errors}")


# -- user_model and whole_model ------------------------------------------------------------------
@pytest.mark.parametrize("name", [n for n in _role_cases("user_model") if engines.backend(n).offers("export")])
def test_an_exported_model_reads_back_as_a_users_model_and_patches(name, exports, tmp_path):
    b = _usable(name)
    rec, _ = exports(name)
    _, head = _model_file(b, rec)
    sc = _scene()
    assert head.mass_kg == pytest.approx(sc.mass_kg, rel=1e-6)
    tr = b.simulate_head(head, HEIGHT_M, DT_S, sc.gravity_mps2, 0.05)
    _assert_physical(tr, sc, sc.mass_kg)
    patched, record, notes = b.apply(head, rec, tmp_path, [HEIGHT_M])
    assert isinstance(record, dict) and isinstance(notes, list)
    assert b.isolate(patched, body="head").mass_kg == pytest.approx(sc.mass_kg, rel=1e-6)


@pytest.mark.parametrize("name", [n for n in _role_cases("whole_model") if engines.backend(n).offers("export")])
def test_a_free_head_dropped_whole_has_its_own_mass_as_effective_mass(name, exports):
    b = _usable(name)
    rec, _ = exports(name)
    _, head = _model_file(b, rec)
    sc = _scene()
    whole = b.prepare_whole(head, DT_S, sc.gravity_mps2)
    tr, meff = b.simulate_whole(whole, HEIGHT_M, sc.gravity_mps2, 0.05)
    _assert_physical(tr, sc, tr.mass_kg)
    assert meff["m_eff_kg"] == pytest.approx(sc.mass_kg, rel=1e-3)


# -- bench -------------------------------------------------------------------------------------
@pytest.mark.parametrize("name", _role_cases("bench"))
def test_the_bench_pair_runs_one_drop_each(name):
    b = _usable(name)
    suite, bare, steps, close = b.bench_pair(_scene())
    try:
        tr = suite()
        bare()
    finally:
        if close is not None:
            close()
    assert isinstance(tr, Trajectory) and steps > 0


# -- a new engine is one folder: one written here passes the same checks --------------------------
class _LinearSpringEngine:
    """F = K x with K chosen so the peak equals Hertz's without gravity at this scene's speed
    (energy: K x^2 / 2 = m v^2 / 2 and K x = k x^1.5 at the peak ... not needed: any spring)."""

    name = "linear_spring"

    def __init__(self, stiffness_N_per_m: float = 2e5):
        self.K = stiffness_N_per_m

    def simulate(self, scene) -> Trajectory:
        from hertz_head_drop.engines.base import require_resolution
        require_resolution(scene, self.name)
        m, v0, w = scene.mass_kg, scene.v0_mps, np.sqrt(self.K / scene.mass_kg)
        t = np.linspace(-5 * scene.settings.timestep_s, np.pi / w, 400)
        x = np.where(t < 0, v0 * t, v0 / w * np.sin(w * np.clip(t, 0, None)))
        v = np.where(t < 0, v0, v0 * np.cos(w * np.clip(t, 0, None)))
        f = np.where(t < 0, 0.0, self.K * np.clip(x, 0, None))
        return Trajectory(t, x, v, f / m, f, m, self.name, scene.name, False)


class _LinearSpringBackend(EngineBackend):
    name, label, simulator, roles = "linear_spring", "linear spring", "numpy", ("simulate",)

    def engine(self, stiffness_N_per_m: float = 2e5):
        return _LinearSpringEngine(stiffness_N_per_m)

    def version(self) -> str:
        return np.__version__


def test_a_minimal_new_engine_passes_the_contract(monkeypatch):
    monkeypatch.setitem(engines.REGISTRY, "linear_spring", _LinearSpringBackend())
    test_roles_are_declared_and_only_their_calls_exist("linear_spring")
    for call in ROLES["simulate"].calls:
        test_every_role_call_has_the_role_signature("linear_spring", call)
    test_simulate_returns_a_physical_trajectory("linear_spring")
    test_a_coarse_timestep_is_refused_or_still_meets_the_law("linear_spring")
    assert "linear_spring" in engines.run_names()
