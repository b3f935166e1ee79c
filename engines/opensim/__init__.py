"""OpenSim / Simbody (``--engine opensim``): a sphere on a half-space with the native
``HuntCrossleyForce``, i.e. Hertz's F = k x^1.5 (and Hunt-Crossley dissipation) built in.

One folder, everything that knows OpenSim:

* :mod:`.drop`       the drop model and :class:`OpensimEngine` (simulate; Simbody's stiffness rule);
* :mod:`.fit`        "calibration": the cheapest integrator setting within 0.1 % of exact Hertz;
* :mod:`.export`     the drop ``.osim``, the ``<HuntCrossleyForce>`` element and the JSON record;
* :mod:`.user_model` check_model on a user's ``.osim`` head body with a ContactSphere.

OpenSim is an optional engine: its wheels exist for Linux x86_64 and Windows AMD64
(Python 3.11-3.13). Elsewhere ``pip install`` skips it and the other engines still run;
run_all names the engine it skipped and why. The simulator is imported only inside the calls.
"""
from __future__ import annotations

from hertz_head_drop.engines.base import EngineBackend, NotSupported, params_used, tune_record


class OpensimBackend(EngineBackend):
    name = "opensim"
    label = "OpenSim"
    simulator = "opensim"
    roles = ("simulate", "tune", "export", "user_model", "bench")
    runs = ("opensim",)
    model_files = "OpenSim (.osim)"
    reports_model_options = False
    apply_sets_timestep = False
    unavailable_reason = ("the opensim package is not installed (wheels exist for Linux x86_64 and Windows AMD64, "
                          "Python 3.11-3.13): pip install opensim")

    def version(self) -> str:
        from hertz_head_drop.engines.opensim.drop import opensim_version
        return opensim_version()

    def engine(self, **kwargs):
        from hertz_head_drop.engines.opensim.drop import OpensimEngine
        return OpensimEngine(**kwargs)

    def tune(self, run, scenes, timestep_s, restitution=None, damping_formula="exact", alpha_mode="per_speed"):
        from hertz_head_drop.engines.opensim.fit import tuned
        eng, params = tuned(scenes, timestep_s, restitution, damping_formula, alpha_mode)
        return tune_record(eng, params, scenes, params["tol_pct"])

    def export(self, subject, timestep_s, heights_m, out_dir, max_evaluations=None, **kw):
        """``max_evaluations`` is not used: the law is native and the integrator ladder is short."""
        from hertz_head_drop.engines.opensim.export import export
        return export(subject=subject, timestep_s=timestep_s, heights_m=heights_m, out_dir=out_dir, **kw)

    def check_params(self, doc, number):
        number("engine_parameters.k_N_per_m1p5")
        number("engine_parameters.stiffness")
        number("engine_parameters.dissipation")

    def engine_for_params(self, doc, scene):
        """The exported k and dissipation; F = k x^1.5 is in force units, so a head of another
        mass needs no rescaling (``mass_matches`` records whether the mass is the file's)."""
        from hertz_head_drop.engines.opensim.drop import OpensimEngine
        used = params_used(doc, scene)
        integ = doc.get("integrator", {})
        eng = OpensimEngine(k_N_per_m1p5=float(doc["engine_parameters"]["k_N_per_m1p5"]),
                            dissipation_c_s_per_m=float(doc["engine_parameters"]["dissipation"]),
                            integrator=integ.get("method", "verlet"), accuracy=float(integ.get("accuracy", 1e-4)),
                            samples_per_pulse=int(integ.get("samples_per_pulse", 1100)))
        used.update(eng.params(scene))
        return eng, used

    def isolate(self, path, body=None, geom=None, mass_kg=None, package_roots=None):
        """``package_roots`` is accepted for the role's signature and not needed: an ``.osim``
        names its geometry files relative to the model, with no ``package://`` URIs."""
        from hertz_head_drop.engines.opensim.user_model import isolate_opensim
        return isolate_opensim(path, body=body, geom=geom, mass_kg=mass_kg)

    def simulate_head(self, head, height_m, timestep_s, gravity_mps2, duration_s, contact_override=None):
        if contact_override is not None:   # the head drops with the model's own force; never ignore an override
            raise NotSupported(f"engine {self.name!r}: simulate_head takes no contact_override; patch the model "
                               "with apply() instead")
        from hertz_head_drop.engines.opensim.user_model import simulate_opensim
        return simulate_opensim(head, height_m, timestep_s, gravity_mps2, duration_s)

    def apply(self, head, params, out_dir, heights_m):
        from pathlib import Path
        from hertz_head_drop.engines.opensim.user_model import apply_opensim
        patched = Path(out_dir) / f"{Path(head.model_path).stem}_patched.osim"
        return patched, apply_opensim(head, params, patched), []

    def report_notes(self):
        return ["Surface: an OpenSim ContactHalfSpace; the contact law is the head's HuntCrossleyForce "
                "(F = 4/3 E_c sqrt(R) x^1.5 (1 + 1.5 c xdot)), the surface's material enters only through the "
                "Hertz reference."]

    def bench_pair(self, scene):
        from hertz_head_drop.engines.opensim.bench import drop_pair
        return drop_pair(scene)


BACKEND = OpensimBackend()
