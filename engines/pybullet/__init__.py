"""PyBullet (``--engine pybullet``, run ``pybullet_scheduled``): a sphere on a plane with a
linear contactStiffness tuned to Hertz, or one updated every step to follow k sqrt(x).

One folder, everything that knows PyBullet:

* :mod:`.drop`       the drop scene and :class:`PybulletEngine` (simulate, stiffness schedules);
* :mod:`.fit`        calibration of contactStiffness/Damping (criteria, speed law, restitution);
* :mod:`.export`     the head URDF, a ``changeDynamics`` snippet and the JSON record;
* :mod:`.targets`    the calibration-target tables of the full report;
* :mod:`.user_model` isolate, drop and patch the head link of a user's URDF;
* :mod:`.bench`      the per-drop overhead and calibration-cost benchmarks.

The simulator is imported only inside the calls below.
"""
from __future__ import annotations

from hertz_head_drop.engines.base import EngineBackend, tune_record, params_used


class PybulletBackend(EngineBackend):
    name = "pybullet"
    label = "PyBullet"
    simulator = "pybullet"
    roles = ("simulate", "tune", "targets", "export", "user_model", "bench", "bench_calib")
    runs = ("pybullet", "pybullet_scheduled")
    model_files = "URDF (.urdf)"
    reports_model_options = False
    apply_sets_timestep = False
    single_height_note = ("a constant PyBullet contactStiffness fitted at one height drifts with impact speed "
                          "(the fitted K goes as v0^0.4); several heights give the speed law K = c v0^p")

    def version(self) -> str:
        from hertz_head_drop.engines.pybullet.drop import pybullet_version
        return pybullet_version()

    def engine(self, **kwargs):
        from hertz_head_drop.engines.pybullet.drop import PybulletEngine
        return PybulletEngine(**kwargs)

    def tune(self, run, scenes, timestep_s, restitution=None, damping_formula="exact", alpha_mode="per_speed"):
        """The stated target is the export's (``export.TARGET_TOL_PCT``, 2 %; dissipative
        ``restitution.TOL_DISSIPATIVE_PCT``): a least-squares fit has no tolerance of its own, and
        the schedule's error is re-measured (``base.tune_record``)."""
        from hertz_head_drop.engines.pybullet.export import TARGET_TOL_PCT
        from hertz_head_drop.engines.pybullet.restitution import TOL_DISSIPATIVE_PCT
        from hertz_head_drop.engines.pybullet.tune import tuned, tuned_dissipative, tuned_scheduled
        if restitution is not None and restitution != 1.0:  # Hunt-Crossley target (engines/hertz/dissipative.py)
            eng, params = tuned_dissipative(scenes, timestep_s, restitution, damping_formula,
                                            scheduled_mode=run == "pybullet_scheduled", alpha_mode=alpha_mode)
            return tune_record(eng, params, scenes, TOL_DISSIPATIVE_PCT, restitution, damping_formula)
        eng, params = (tuned_scheduled if run == "pybullet_scheduled" else tuned)(scenes, timestep_s)
        return tune_record(eng, params, scenes, TARGET_TOL_PCT)

    def targets(self):
        from hertz_head_drop.engines.pybullet.targets import report
        return report()

    def export(self, subject, timestep_s, heights_m, out_dir, max_evaluations=None, **kw):
        from hertz_head_drop.engines.pybullet.export import export
        budget = {} if max_evaluations is None else {"max_evaluations": max_evaluations}
        return export(subject=subject, timestep_s=timestep_s, heights_m=heights_m, out_dir=out_dir, **budget, **kw)

    def check_params(self, doc, number):
        number("engine_parameters.contactStiffness")
        number("engine_parameters.contactDamping")

    def engine_for_params(self, doc, scene):
        """contactStiffness from the exported speed law K = c v0^p at the scene's impact speed
        when the file has one, else the exported constant; contactDamping as exported
        (PyBullet's K is N/m, not per unit mass: a different head mass is not rescaled, and
        ``mass_matches`` says so)."""
        from hertz_head_drop.engines.pybullet.drop import PybulletEngine
        used = params_used(doc, scene)
        ep = doc["engine_parameters"]
        law = doc.get("stiffness_law")
        if law and all(k in law for k in ("c", "p")):
            K = float(law["c"]) * scene.v0_mps ** float(law["p"])
            used["stiffness_source"] = law.get("law", "speed law")
        else:
            K = float(ep["contactStiffness"])
            used["stiffness_source"] = "constant contactStiffness"
        C = float(ep["contactDamping"])
        dlaw = doc.get("damping_law")   # dissipative export: C = cC v0^pC as well
        if dlaw and all(k in dlaw for k in ("c", "p")):
            C = float(dlaw["c"]) * scene.v0_mps ** float(dlaw["p"])
            used["damping_source"] = dlaw.get("law", "speed law")
        used.update(contactStiffness=K, contactDamping=C)
        return PybulletEngine(contact_stiffness=K, contact_damping=C,
                              lateral_friction=float(ep.get("lateralFriction", 0.5))), used

    def isolate(self, path, body=None, geom=None, mass_kg=None, package_roots=None):
        from hertz_head_drop.engines.pybullet.user_model import isolate_pybullet
        return isolate_pybullet(path, body=body, geom=geom, mass_kg=mass_kg, package_roots=package_roots)

    def simulate_head(self, head, height_m, timestep_s, gravity_mps2, duration_s, contact_override=None):
        from hertz_head_drop.engines.pybullet.user_model import simulate_pybullet
        return simulate_pybullet(head, height_m, timestep_s, gravity_mps2, duration_s,
                                 contact_override=contact_override)

    def apply(self, head, params, out_dir, heights_m):
        """A patched URDF (the head link's <contact>), plus ``<stem>_changeDynamics.json``
        with the per-height calls for the speed law."""
        from pathlib import Path
        from hertz_head_drop import io
        from hertz_head_drop.engines.pybullet.user_model import apply_pybullet
        stem = Path(head.model_path).stem
        patched = Path(out_dir) / f"{stem}_patched.urdf"
        applied = apply_pybullet(head, params, patched, heights_m)
        ach = "; ".join(f"{a['height_m']:g} m: peak {a['peak_accel_err_pct']:+.1f} %, pulse "
                        f"{a['pulse_width_err_pct']:+.1f} %" for a in params.get("achieved", []))
        note = ("PyBullet's linear contactStiffness cannot match Hertz in peak and pulse width at once "
                f"(engines.pybullet.fit); the export itself achieved {ach or 'n/a'} for its own "
                "sphere. A Hertz-exact PyBullet contact needs the per-step stiffness schedule "
                "(engines.pybullet.drop, schedule='hertz'), which a URDF cannot hold.")
        io.write_json(Path(out_dir) / f"{stem}_changeDynamics.json", applied["changeDynamics_per_height"])
        return patched, applied, [note]

    def example_models(self):
        """pybullet_data's humanoids (installed with pybullet): a URDF and a MuJoCo-dialect MJCF."""
        from pathlib import Path
        import pybullet_data
        root = Path(pybullet_data.getDataPath())
        return {"humanoid_urdf": root / "humanoid" / "humanoid.urdf", "humanoid_mjcf": root / "mjcf" / "humanoid.xml"}

    def bench_pair(self, scene):
        from hertz_head_drop.engines.pybullet.bench import drop_pair
        return drop_pair(scene)

    def bench_calibration(self, scene, heights_m):
        from hertz_head_drop.engines.pybullet.bench import calibration_cost
        return calibration_cost(scene, heights_m)


BACKEND = PybulletBackend()
