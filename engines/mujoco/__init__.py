"""MuJoCo (``--engine mujoco``): a free sphere on a plane with solref/solimp tuned to Hertz.

One folder, everything that knows MuJoCo:

* :mod:`.drop`       the drop scene (``MjSpec``) and :class:`MujocoEngine` (simulate);
* :mod:`.fit`        calibration of solref/solimp to the Hertz law (single and multi height);
* :mod:`.export`     the MJCF ``<default>`` class, a drop scene and the JSON record;
* :mod:`.targets`    the calibration-target tables of the full report;
* :mod:`.user_model` isolate, drop and patch the head of a user's MJCF; the whole model;
* :mod:`.bench`      the per-drop overhead and calibration-cost benchmarks;
* :mod:`.batch`      many drops per rollout call, on native threads (sweeps).

The simulator is imported only inside the calls below.
"""
from __future__ import annotations

from hertz_head_drop.engines.base import EngineBackend, NotSupported, params_used, tune_record


class MujocoBackend(EngineBackend):
    name = "mujoco"
    label = "MuJoCo"
    simulator = "mujoco"
    roles = ("simulate", "tune", "targets", "export", "user_model", "whole_model", "bench", "bench_calib")
    runs = ("mujoco",)
    model_files = "MJCF (.xml)"
    reports_model_options = True      # the check record lists the model's <option> values
    apply_sets_timestep = True        # a patched model carries the timestep the contact was tuned at
    # measured (tmp script over neonate, 5mo, 9mo, 11mo at dt 1e-4 s, MuJoCo 4.0.1): shown wherever a one-height fit is offered
    single_height_note = ("a MuJoCo fit at one height drifts with height: fitted at 0.30 m alone it errs -11.3 to -11.5 % "
                          "in peak acceleration and -11.7 to -11.8 % in HIC15 at 2.0 m (the four age groups, dt 1e-4 s); "
                          "a fit over 0.15, 0.30 and 2.0 m stays within 0.8 %")

    def example_models(self):
        """MIMo, the 18-month infant body (trieschlab/MIMo, MIT), in the suite's own drop scene."""
        from pathlib import Path
        from hertz_head_drop import scenes
        return {"mimo": Path(scenes.__file__).resolve().parent / "mimo" / "mimo_scene.xml"}

    def version(self) -> str:
        import mujoco
        return mujoco.__version__

    def engine(self, **kwargs):
        from hertz_head_drop.engines.mujoco.drop import MujocoEngine
        return MujocoEngine(**kwargs)

    def simulate_many(self, scenes, nthread=1, until_rebound=False):
        """Many drops per ``mujoco.rollout`` call on native threads (:mod:`.batch`)."""
        from hertz_head_drop.engines.mujoco.batch import simulate_batch
        return simulate_batch(scenes, nthread=nthread, until_rebound=until_rebound)

    def tune(self, run, scenes, timestep_s, restitution=None, damping_formula="exact", alpha_mode="per_speed"):
        """``restitution`` e < 1: the Hunt–Crossley target (engines/hertz/dissipative.py), with
        alpha re-derived per impact speed; MuJoCo's damping is linear in xdot, and a fit to one
        constant alpha is not offered (refused, not ignored)."""
        from hertz_head_drop.engines.hertz.alpha_mode import check_alpha_mode
        if restitution is not None and check_alpha_mode(alpha_mode) != "per_speed":
            raise NotSupported("engine 'mujoco': alpha_mode 'constant' is not offered (its damped fit targets "
                               "alpha re-derived per impact speed); use alpha_mode='per_speed' or engine 'opensim'")
        from hertz_head_drop.engines.mujoco.fit import tuned
        eng, params = tuned(scenes, timestep_s, restitution=restitution, damping_formula=damping_formula)
        return tune_record(eng, params, scenes, params["tol_pct"])

    def targets(self):
        from hertz_head_drop.engines.mujoco.targets import report
        return report()

    def export(self, subject, timestep_s, heights_m, out_dir, max_evaluations=None, **kw):
        from hertz_head_drop.engines.hertz.alpha_mode import check_alpha_mode
        if check_alpha_mode(kw.pop("alpha_mode", "per_speed")) != "per_speed":   # refused, never ignored
            raise NotSupported("engine 'mujoco': alpha_mode 'constant' is not offered (its damped fit targets alpha "
                               "re-derived per impact speed); use engine 'opensim' or 'pybullet'")
        from hertz_head_drop.engines.mujoco.export import export
        budget = {} if max_evaluations is None else {"max_rollouts": max_evaluations}
        return export(subject=subject, timestep_s=timestep_s, heights_m=heights_m, out_dir=out_dir, **budget, **kw)

    def check_params(self, doc, number):
        ref, imp = number("solref"), number("solimp")
        if len(ref) != 2 or len(imp) != 5:
            raise ValueError(f"solref needs 2 numbers and solimp 5, got {len(ref)} and {len(imp)}")

    def engine_for_params(self, doc, scene):
        """solref rescaled to the scene's head mass (:func:`.drop.scaled_solref`), solimp as exported."""
        from hertz_head_drop.engines.mujoco.drop import MujocoEngine, scaled_solref
        used = params_used(doc, scene)
        solref = scaled_solref(doc, scene.mass_kg)
        solimp = tuple(float(v) for v in doc["solimp"])
        used.update(solref=list(solref), solimp=list(solimp))
        return MujocoEngine(solref=solref, solimp=solimp), used

    def isolate(self, path, body=None, geom=None, mass_kg=None, package_roots=None):
        from hertz_head_drop.engines.mujoco.isolate import isolate_mujoco
        return isolate_mujoco(path, body=body, geom=geom, mass_kg=mass_kg, package_roots=package_roots)

    def simulate_head(self, head, height_m, timestep_s, gravity_mps2, duration_s, contact_override=None):
        _no_override(self.name, contact_override)
        from hertz_head_drop.engines.mujoco.isolate import simulate_mujoco
        return simulate_mujoco(head, height_m, timestep_s, gravity_mps2, duration_s)

    def apply(self, head, params, out_dir, heights_m):
        """The patched model for the isolated head's impact: re-calibrated at the effective mass
        its contact sees at touchdown, with diagexact (engines.mujoco.user_model.apply_mujoco)."""
        from pathlib import Path
        from hertz_head_drop.engines.mujoco.effective_mass import isolated_effective_mass
        from hertz_head_drop.engines.mujoco.patch import apply_mujoco
        patched = Path(out_dir) / f"{Path(head.model_path).stem}_patched.xml"
        m_eff = isolated_effective_mass(head)
        rec = apply_mujoco(head, params, patched, m_eff, impact="isolated head")
        return patched, rec, _recal_notes(rec)

    def apply_whole(self, head, params, out_dir, heights_m, timestep_s, gravity_mps2):
        """The patched model for the whole model's head-leading impact (its own effective mass)."""
        from pathlib import Path
        from hertz_head_drop.engines.mujoco.effective_mass import whole_effective_mass, whole_strike_rot
        from hertz_head_drop.engines.mujoco.patch import apply_mujoco
        from hertz_head_drop.engines.mujoco.whole_model import prepare_whole_model
        patched = Path(out_dir) / f"{Path(head.model_path).stem}_patched_whole.xml"
        wm = prepare_whole_model(head, timestep_s, gravity_mps2)
        rec = apply_mujoco(head, params, patched, whole_effective_mass(wm, head), impact="whole model, head leading",
                           strike_rot=whole_strike_rot(wm))
        return patched, rec, _recal_notes(rec)

    def prepare_whole(self, head, timestep_s, gravity_mps2, reference=False):
        from hertz_head_drop.engines.mujoco.whole_model import prepare_whole_model
        return prepare_whole_model(head, timestep_s, gravity_mps2, reference=reference)

    def simulate_whole(self, whole, height_m, gravity_mps2, duration_s, hertz_k=None, hertz_alpha_s_per_m=0.0):
        from hertz_head_drop.engines.mujoco.whole_drop import simulate_whole_mujoco
        return simulate_whole_mujoco(whole, height_m, gravity_mps2, duration_s, hertz_k=hertz_k,
                                     hertz_alpha_s_per_m=hertz_alpha_s_per_m)

    def report_notes(self):
        return ["Surface: a MuJoCo plane with default contact parameters (priority 0); the surface's material "
                "enters only through the Hertz reference."]

    def bench_pair(self, scene):
        from hertz_head_drop.engines.mujoco.bench import drop_pair
        return drop_pair(scene)

    def bench_calibration(self, scene, heights_m):
        from hertz_head_drop.engines.mujoco.bench import calibration_cost
        return calibration_cost(scene, heights_m)


def _no_override(engine: str, contact_override) -> None:
    if contact_override is not None:   # the head drops with the model's own contact; say so, never ignore it
        raise NotSupported(f"engine {engine!r}: simulate_head takes no contact_override; patch the model "
                           "with apply() instead")


def _recal_notes(rec: dict) -> list[str]:
    r = rec["recalibration"]
    if r["converged"]:
        return []
    return [f"apply ({rec['impact']}): the re-calibration at the effective mass {rec['effective_mass_kg']:.4g} kg "
            f"reached a worst error of {r['worst_err_pct']:.2f} % against its {r['tol_pct']:g} % tolerance"]


BACKEND = MujocoBackend()
