"""The small roles an engine folder can have (issue 24, rule 1), as scikit-learn's estimator roles.

An engine declares the roles it has (``EngineBackend.roles``) and implements every call of each;
a call of a role it does not declare is not there at all (no stub), and asking for it raises
:class:`~hertz_head_drop.engines.base.NotSupported` naming the engine and the role.
``tests/test_engine_contract.py`` checks every registered engine against this module: the calls
of each declared role exist with these signatures, and behave (a valid trajectory, a tuned law
that meets its own recorded error, an export that re-simulates to its recorded achievement, ...).

=============  ==========================================================  =========================
role           calls                                                       used by
=============  ==========================================================  =========================
simulate       ``engine(**params)``, ``version()`` (required)              everything
tune           ``tune(run, scenes, timestep_s, restitution, damping...)``  run_all, drop, calibrate
targets        ``targets()``: calibration-target tables                    run_all's report
export         ``export(...)``, ``check_params(doc, number)``,             export, ``--params``
               ``engine_for_params(doc, scene)``
user_model     ``isolate(path, ...)``, ``simulate_head(...)``,             check_model
               ``apply(head, params, out_dir, heights_m)``
whole_model    ``prepare_whole``, ``simulate_whole``, ``apply_whole``      check_model --whole-model
bench          ``bench_pair(scene)``                                       bench
bench_calib    ``bench_calibration(scene, heights_m)``                     bench
=============  ==========================================================  =========================

The reference signatures are the methods of the ``*Role`` classes below (their docstrings are
the contract); ``self`` aside, an engine's call takes the same parameters, in the same order,
with the same defaults (a ``**options`` catch-all only where the role has one).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable, Sequence


class SimulateRole:
    def engine(self, **params):
        """A configured engine (``.simulate(scene) -> Trajectory``); keyword arguments are the
        engine's own contact parameters (``solref=``, ``contact_stiffness=``, ...)."""

    def version(self) -> str:
        """The installed simulator's version string (provenance in every output)."""


class TuneRole:
    def tune(self, run: str, scenes: Sequence, timestep_s: float, restitution: float | None = None,
             damping_formula: str = "exact", alpha_mode: str = "per_speed"):
        """Calibrate run ``run`` (one of ``runs``) to the Hertz law shared by ``scenes`` at
        ``timestep_s`` (all heights jointly; one height is single-height mode); ``restitution``
        e < 1 targets the Hunt–Crossley law instead (``engines/hertz/dissipative.py``), with alpha
        re-derived per impact speed or one constant alpha (``alpha_mode``, ``engines/hertz/alpha_mode.py``).
        Returns ``(engine, params)``; ``params`` holds ``converged`` (the fit's own stopping
        test), ``worst_err_pct`` (the worst |relative error| over the tuned heights of peak,
        pulse width and compression at least, %), ``tol_pct`` and ``meets_target``
        (``worst_err_pct <= tol_pct``). A fit that misses is returned too, so that it is reported."""



class TargetsRole:
    def targets(self):
        """The calibration-target tables of the full run_all report (a ``TargetsReport``)."""


class ExportRole:
    def export(self, subject: str, timestep_s: float, heights_m: Sequence[float], out_dir,
               max_evaluations: int | None = None, **options) -> dict:
        """Calibrate for ``subject`` at ``heights_m`` and write the files users paste (the JSON
        record plus the engine's own format) into ``out_dir``; returns the record, whose
        ``achieved`` lists the re-simulated error at each height."""

    def check_params(self, doc: dict, number: Callable[[str], Any]) -> None:
        """Validate an exported file's engine entries: ``number("a.b")`` returns the finite
        number (list) at that key or raises the loader's one-line error; raise ValueError for
        anything else wrong."""

    def engine_for_params(self, doc: dict, scene):
        """``(engine, used)``: an engine that runs ``scene`` with an exported file's parameters,
        and the parameters it used (with the file's provenance, ``base.params_used``)."""


class UserModelRole:
    def isolate(self, path, body: str | None = None, geom: str | None = None, mass_kg: float | None = None,
                package_roots: Sequence | None = None):
        """The head of a user's model as an ``engines.user_model.IsolatedHead`` (mass, radius,
        geometry, the model's own contact), read with the engine's own loader."""

    def simulate_head(self, head, height_m: float, timestep_s: float, gravity_mps2: float, duration_s: float,
                      contact_override: dict | None = None):
        """Drop the isolated head from ``height_m`` onto a plane with its own contact; returns a
        ``Trajectory``. ``contact_override``: contact parameters replacing the model's (engines
        that cannot take one raise ``NotSupported`` when it is given)."""

    def apply(self, head, params: dict, out_dir, heights_m: Sequence[float]):
        """Patch an export's parameters into the user's model: ``(patched file, record, notes)``."""


class WholeModelRole:
    def prepare_whole(self, head, timestep_s: float, gravity_mps2: float, reference: bool = False):
        """The user's whole model, ready to drop head first; ``reference``: with the native
        head-floor contact off, for the exact force law."""

    def simulate_whole(self, whole, height_m: float, gravity_mps2: float, duration_s: float,
                       hertz_k: float | None = None, hertz_alpha_s_per_m: float = 0.0):
        """``(head trajectory, effective-mass record)`` of one whole-model drop (the record's
        ``m_eff_kg`` = contact impulse / head velocity change); ``hertz_k``: the exact law
        F = k x^1.5 (1 + alpha xdot) in place of the native contact (the in-engine reference;
        ``hertz_alpha_s_per_m`` alpha, 0: elastic)."""

    def apply_whole(self, head, params: dict, out_dir, heights_m: Sequence[float], timestep_s: float,
                    gravity_mps2: float):
        """Patch an export for the whole model's head-leading impact (its own effective mass)."""


class BenchRole:
    def bench_pair(self, scene):
        """``(suite drop, bare engine loop, steps, close)`` for the per-drop overhead benchmark:
        two callables running the same drop through the suite and through the bare simulator
        API, the step count, and a clean-up callable or None."""


class BenchCalibrationRole:
    def bench_calibration(self, scene, heights_m: Sequence[float]) -> dict:
        """One calibration's cost record (mode, simulations, wall_s, worst error) for bench."""


@dataclass(frozen=True)
class Role:
    """One role: its name, its calls (the reference class's methods), whether every engine must
    have it, and the sentence that says an engine lacks it."""

    name: str
    reference: type
    required: bool = False
    missing: str = "engine {engine!r} has no {role} role"

    @property
    def calls(self) -> tuple[str, ...]:
        return tuple(k for k, v in vars(self.reference).items() if callable(v) and not k.startswith("_"))


# the messages keep the wording users saw before the roles (docs/commands.md's bad-input table)
ROLES: dict[str, Role] = {r.name: r for r in (
    Role("simulate", SimulateRole, required=True, missing="engine {engine!r} builds no simulator"),
    Role("tune", TuneRole, missing="engine {engine!r} has no tuned contact"),
    Role("targets", TargetsRole, missing="engine {engine!r} has no calibration targets"),
    Role("export", ExportRole, missing="engine {engine!r} has no export"),
    Role("user_model", UserModelRole, missing="check_model: engine {engine!r} cannot read a user's model"),
    Role("whole_model", WholeModelRole,
         missing="check_model: whole_model=True is not available for engine {engine!r}"),
    Role("bench", BenchRole, missing="engine {engine!r} has no benchmark pair"),
    Role("bench_calib", BenchCalibrationRole, missing="engine {engine!r} has no calibration benchmark"),
)}

# call name -> its role
ROLE_OF: dict[str, str] = {call: r.name for r in ROLES.values() for call in r.calls}
