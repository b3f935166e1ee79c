"""Mutants of the extended set (issue 27; ``tools/mutation_stage.py --set extended``) judged equivalent:
no input the code accepts tells them apart from the code, or (where stated) the change is below
rounding, measured. Names hold for the code as committed at the date of each module's run
(docs/development.md). Merged into ``tools/mutation_score.EQUIVALENT``."""
from __future__ import annotations

# extended set (issue 27; tools/mutation_stage.py --set extended), measured 2026-12-17
F = "hertz_head_drop.engines.hertz.fast."
D = "hertz_head_drop.engines.hertz.dissipative."
CPR = "hertz_head_drop.compare.protocols."
CAL = "hertz_head_drop.calibration.protocols."
POP = "hertz_head_drop.compare.population."
_FLOAT = "asarray without dtype=float: every caller passes float arrays"
_DEAD_G0 = "the g == 0 branch of the fallback: the fallback needs 1 - 2.5 g/A < 0.05, so g > 0 there"
EXTENDED = {
    **{F + f"x__dimensionless__mutmut_{i}": _FLOAT for i in (3, 5)},
    F + "x_max_compression__mutmut_5": _FLOAT + " (the public entry, hertz_metrics, converts its inputs to float first)",
    **{F + f"x__r_star__mutmut_{i}": _FLOAT for i in (3, 5)},
    **{F + f"x__half_time__mutmut_{i}": _FLOAT for i in (4, 6)},
    F + "x__dimensionless__mutmut_9": "0.8 / one for 0.8 * one: one is an array of ones",
    F + "x__stationarity__mutmut_4": "0.8 / one for 0.8 * one: one is an array of ones",
    **{F + f"x__dimensionless__mutmut_{i}": "zeros_like / full_like(None, r): a 0-d array of the same r, "
       "broadcast against gamma in _half_time" for i in (52, 61, 73)},
    **{F + f"x__stationarity__mutmut_{i}": "another positive divisor (or a factor) sqrt(1 - r): _r_star uses "
       "only the sign of psi on (0, 1)" for i in (24, 34, 35)},
    F + "x__r_star__mutmut_16": "bisection bracket end 1 + 1e-9: a midpoint above 1 gives NaN, read as 'not below', "
                                "so the bracket falls under 1 again; 60 halvings reach the same r*",
    F + "x__r_star__mutmut_17": "bisection bracket end 2 - 1e-9: the first midpoint (1.0) gives NaN, read as "
                                "'not below', hi = 1; 60 halvings reach the same r*",
    F + "x__r_star__mutmut_20": "61 halvings for 60: after 60 the bracket (2^-60) is below one ulp of r*",
    **{F + f"x__r_for_half_time__mutmut_{i}": "the capped-window Newton's start point, slope or stop test: the "
       "same root, HIC moves <= 8e-14 relative (measured on 8 capped cases)" for i in (3, 4, 21, 23, 33, 51)},
    **{F + f"x__fallback_one__mutmut_{i}": _DEAD_G0 for i in (3, 12, 14, 15, 16, 17, 18, 19, 34, 45, 47, 48, 49,
                                                              50, 51, 52, 53, 54)},
    **{F + f"x__fallback_one__mutmut_{i}": "the rise time is half_at(0.1) - half_at(0.9): the constant "
       "(0.5 tau) cancels, any constant does" for i in (61, 62)},
    # engines/hertz/dissipative.py (a 1/8 sample)
    D + "x_exact_alpha__mutmut_63": "brentq's default maxiter (100) for 200: Brent stops at xtol 1e-14/v0 within "
                                    "46 iterations at most (measured: v0 0.5-6.3 m/s, e 0.2-0.999, g 0 and 9.81)",
    D + "xǁDissipativeImpactǁstate__mutmut_10": "asarray without dtype=float: np.clip to float bounds makes float times "
                                                 "of any numeric input",
    # (solve renumbered on 2026-12-18 when its unreachable force-zero end was removed: 76 is now 66)
    **{D + f"x_solve__mutmut_{i}": "event direction -2 for -1: solve_ivp uses only the sign of direction"
       for i in (66, 68, 72)},
    D + "x_solve__mutmut_173": "b >= a for b > a before a quadrature: at b = a the integral over [a, a] is 0 "
                               "either way",
    # compare/protocols.py (a 1/6 sample of the grading and reference functions)
    CPR + "x__uniform__mutmut_47": "asarray without dtype=float: np.interp returns floats of any numeric channel",
    CPR + "x_grade_pulse__mutmut_92": "trough test res < previous for <=: the first trough below 10 % always has a "
                                      "strictly higher predecessor (a plateau's first sample is reached from above), "
                                      "so both pick the same i_end",
    # calibration/protocols.py (a 1/8 sample)
    CAL + "x_duration_rule_reach__mutmut_1": "default mass 2 kg for 1 kg: k/m alone decides peak and shape, so the "
                                             "durations do not depend on the mass (the docstring's rule)",
    CAL + "x_hertz_time_at_or_above_ms__mutmut_21": "x_l > d for >=: at x_l = d the integral runs over [0, 0] and "
                                                    "is 0 as well",
    CAL + "x_load__mutmut_3": "newline=None for '': protocols.csv has no line breaks inside its fields (checked "
                              "with the csv module)",
    CAL + "x_hertz_time_at_or_above_ms__mutmut_42": "the slope of f's u = 0 limit (d^2.5 for d^1.5): QUADPACK's "
                                                    "Gauss-Kronrod nodes are interior, so quad never evaluates f at u = 0",
    # compare/population.py (a 1/6 sample of the draws and the study)
    POP + "x_study__mutmut_39": "2 / R_surface for 1 / R_surface: both study surfaces are flat (R = inf), so the "
                                "term is 0 either way",
    POP + "x_study__mutmut_149": "pd.Series(index=..., dtype='boolean') without pd.NA: a nullable boolean Series "
                                 "is all <NA> by default",
    # compare/sweep_population.py (population_arrays, every mutant)
    "hertz_head_drop.compare.sweep_population.x_population_arrays__mutmut_31": "clamp at 5 for 3: Generator.random draws from "
                                                                   "[0, 1), so int(4 u) <= 3 and the clamp never binds",
    # engines/user_model.py, a fresh 1/10 sample (offset 1) of 2026-12-18
    "hertz_head_drop.engines.user_model.x_rotation_onto__mutmut_11": "asarray without dtype=float: the division by "
        "the norm makes floats of any numeric input",
    **{f"hertz_head_drop.engines.user_model.x_rotation_onto__mutmut_{i}": "the antiparallel branch's helper vector "
       "twice as long: it is projected and normalised before use, so its length does not matter" for i in (39, 48)},
    "hertz_head_drop.engines.user_model.x_turn_to_site__mutmut_28": "the upper clamp 2 for 1 on cos(turn): "
        "rotation_onto's matrices have trace <= 3 (each diagonal entry is 1 plus a non-positive term), so it never "
        "binds (200000 near-identity rotations checked, none above 1)",
    "hertz_head_drop.engines.user_model.xǁIsolatedHeadǁstrike_effective_mass_kg__mutmut_15": "asarray without "
        "dtype=float: ipos is a float vector and enters a float subtraction",
    # engines/user_model.py (a 1/6 sample of the geometry and effective mass)
    "hertz_head_drop.engines.user_model.x_rotation_onto__mutmut_4": "asarray without dtype=float: the division by "
                                                                    "the norm makes floats of any numeric input",
    "hertz_head_drop.engines.user_model.xǁIsolatedHeadǁstrike_effective_mass_kg__mutmut_5":
        "asarray without dtype=float: the rotation only enters float products (Rb.T @ n, lowest_point_body)",
    # engines/mujoco/patch.py (a 1/10 sample, 2026-12-18)
    "hertz_head_drop.engines.mujoco.patch.x__patch_options__mutmut_31": "add_numeric without size=1: MuJoCo's "
        "numeric size defaults to the data's length, 1 (the compiled numeric_size is 1 either way, "
        "test_mut_engines_mujoco_patch.py reads it)",
    # engines/mujoco/equivalent_sphere.py (a 1/4 sample, 2026-12-18)
    "hertz_head_drop.engines.mujoco.equivalent_sphere.x__equivalent_sphere__mutmut_16": "a sphere geom's size "
        "[r, 0, 1] for [r, 0, 0]: MuJoCo reads only size[0] of a sphere",
    "hertz_head_drop.engines.mujoco.equivalent_sphere.x__equivalent_geometry__mutmut_39": "asarray without "
        "dtype=float: the head's ipos is already a float array (model_file reads it from MuJoCo's body_ipos)",
    # engines/mujoco/isolate.py (a 1/20 sample, 2026-12-18)
    "hertz_head_drop.engines.mujoco.isolate.x_build_mujoco_drop__mutmut_31": "the solver's default is never "
        "read: isolate_mujoco's options always hold the model's own solver (model_file.py reads o.solver)",
    # engines/head_geometry.py (a 1/8 sample, 2026-12-18)
    **{"hertz_head_drop.engines.head_geometry." + n: "asarray without dtype=float (or dtype None, numpy's float default): shape sizes, "
       "positions and rotations are float arrays already" for n in ("x__shape_lowest__mutmut_25",
       "x__shape_lowest__mutmut_4", "x_lowest_point_body__mutmut_43", "x_lowest_point_body__mutmut_72",
       "x_mat_to_quat__mutmut_5")},
    "hertz_head_drop.engines.head_geometry.x_mat_to_quat__mutmut_144": "q * |q| for q / |q|: the branch's q is unit already (Shepperd's "
        "formulas), so both differ by rounding only (test_mut_head_geometry checks |q| = 1 to 1e-14)",
    "hertz_head_drop.engines.head_geometry.x__mesh_curvature__mutmut_31": "z + z0 for z - z0: a constant added to every height, which the "
        "quadric's constant column absorbs; the curvatures (coefficients 3-5) are unchanged",
    "hertz_head_drop.engines.head_geometry.x__mesh_curvature__mutmut_53": "lstsq without rcond=None: numpy 2's default is rcond=None",
    "hertz_head_drop.engines.head_geometry.x_lowest_point__mutmut_46": "'or True' on min(k1, k2) < 0 inside the branch min(k1, k2) < -FLAT_TOL: "
        "already true there",
    "hertz_head_drop.engines.head_geometry.x_lowest_point__mutmut_75": "the inf-curvature case dropped: 1 / inf is 0.0 in Python, the same radius",
    # an unseen 1/10 sample (offset 5) of 2026-12-18
    "hertz_head_drop.engines.head_geometry.x__shape_lowest__mutmut_162": "asarray without dtype=float: mesh "
        "vertices are float arrays (both engines' readers), and R @ v makes floats of any numeric input",
    "hertz_head_drop.engines.head_geometry.x_lowest_point__mutmut_10": "asarray without dtype=float: Rb is a float "
        "rotation matrix, and only enters float products",
    "hertz_head_drop.engines.head_geometry.x_radii_from_curvatures__mutmut_9": "the inf case dropped: 2 / inf is 0.0 "
        "in Python, the same radius",
    "hertz_head_drop.engines.opensim.user_model.x_simulate_opensim__mutmut_49": "the plane's modulus: the contact "
        "law is the file's (stiffness given), so the scene's surface modulus enters nothing the drop uses",
    "hertz_head_drop.engines.head_geometry.x_radii_from_curvatures__mutmut_27": "the inf case dropped: 1 / sqrt(inf) is 0.0 in Python, the same radius",
    # engines/hertz/dissipative.py, an unseen 1/10 sample (offset 5) of 2026-12-18
    D + "x_exact_alpha__mutmut_19": "the too-high-e threshold 1.000000001 for 1e-9: e <= 1 is checked first and the "
                                    "elastic law's e is 1 to 1.5e-11 with or without gravity (energy conserved; "
                                    "measured on five heads), so e - e_el never reaches 1e-9",
    **{D + f"x_formula_note__mutmut_{i}": "the early None for the exact formula (or the elastic run) skipped: "
       "the note is None anyway, since the exact alpha's e, and a published formula's at e = 1 (alpha 0), round to "
       "the asked e" for i in (3, 11)},
    "hertz_head_drop.engines.mujoco.isolate.x_build_mujoco_drop__mutmut_36": "the solver's default is never read: "
        "isolate_mujoco's options always hold the model's own solver (model_file.py reads o.solver)",
    "hertz_head_drop.compare.reproduce.x_reproduction_table__mutmut_302": "the surface column's default dropped: "
        "the concatenated table always holds Table 11's surface column (NaN elsewhere, then filled)",
    # compare/sections/whole_body_falls.py, an unseen 1/10 sample (offset 5) of 2026-12-18
    "hertz_head_drop.compare.sections.whole_body_falls.x_compute__mutmut_121": "check_fall's timestep dropped: its "
        "default is DEFAULT_TIMESTEP_S, which is the section's TIMESTEP_S",
    "hertz_head_drop.compare.sections.whole_body_falls.x_compute__mutmut_194": "the note filter's second prefix: "
        "'head_contact' already covers 'head_contact_scaled'",
    "hertz_head_drop.compare.sections.whole_body_falls.x_compute__mutmut_30": "load_params without the engine: "
        "only the engine check is skipped, and the file is the section's own MuJoCo export",
    "hertz_head_drop.engines.opensim.export.x__record__mutmut_152": "the tuner's restitution block's damping_formula "
        "kept: it is the formula the export passed to the tuner, the value already written",
    "hertz_head_drop.engines.opensim.export.x_write_osim__mutmut_35": "the free coordinate's lower range -11 m for "
        "-10 m: either range holds every position of a drop from a few metres, clamped or not",
    # calibration/paper_model.py, an unseen 1/10 sample (offset 5) of 2026-12-18
    "hertz_head_drop.calibration.paper_model.x_range_estimate__mutmut_21": "the base scene at 1.3 m for 0.30 m: "
        "only its stiffness is read, and a scene's stiffness does not depend on its drop height",
    "hertz_head_drop.calibration.paper_model.x_stiffness_from_pulse__mutmut_40": "a wider Brent bracket (ln k0 + 3 "
        "for + 2): the pulse width is monotonic in k, so the same root",
    # engines/pybullet/export_damped.py (a 1/20 sample, 2026-12-18)
    "hertz_head_drop.engines.pybullet.export_damped.x_export_damped__mutmut_1": "the alpha_mode default is "
        "never read: its one caller (export.py) always passes the export's own alpha_mode",
    # engines/opensim/export.py (a 1/20 sample, 2026-12-18)
    "hertz_head_drop.engines.opensim.export.x_write_osim__mutmut_49": "the no-declaration branch's text: "
        "OpenSim's printed model always starts with its <?xml declaration, so the branch is never taken",
    # engines/pybullet/user_model.py (a 1/10 sample, 2026-12-18 at the code without the cylinder branches)
    "hertz_head_drop.engines.pybullet.user_model.x__build_head__mutmut_48": "the plane's restitution=0.0 dropped: "
        "PyBullet's default restitution is 0.0 (getDynamicsInfo of a new plane, measured)",
    "hertz_head_drop.engines.pybullet.user_model.x__build_head__mutmut_243": "the start moved 1 m along the infinite "
        "plane: the same drop (measured on a sphere, a turned sphere and a capsule: z, a and tilt bit-identical, "
        "v within 4.4e-16 m/s)",
    **{f"hertz_head_drop.engines.pybullet.user_model.x_apply_pybullet__mutmut_{i}": "the link_index default: "
       "isolate_pybullet always sets the head's link_index (-1 for the base link), so the default is never read"
       for i in (120, 122, 125, 126)},
    "hertz_head_drop.engines.pybullet.user_model.x_simulate_pybullet__mutmut_99": "t_c = 0 always: the drop starts "
        "at touchdown (x[0] = 0, i1 = 1), so the interpolated crossing is t[0] = 0 anyway",
    **{f"hertz_head_drop.engines.pybullet.user_model.x__build_head__mutmut_{i}": "createMultiBody's basePosition: "
       "resetBasePositionAndOrientation sets the start [0, 0, z_touch] again before the first step" for i in (158, 167)},
    "hertz_head_drop.engines.pybullet.user_model.x__build_head__mutmut_202": "the head's restitution not read: "
        "Bullet combines the two bodies' restitutions as their product and the plane's is 0 (a drop with the "
        "head's 0.8 and with 0 bit-identical, measured)",
    "hertz_head_drop.engines.pybullet.user_model.x__shapes__mutmut_40": "a sphere's radius from dims[1]: "
        "getCollisionShapeData gives a sphere's dims as (r, r, r)",
    "hertz_head_drop.engines.pybullet.user_model.x_simulate_pybullet__mutmut_76": "the out-of-contact zeroing "
        "threshold 1e-6 / g for 1e-6 g: both zero the free-flight residual of dvz/dt + g, float noise of at most "
        "3.4e-12 m/s^2 (measured on four heads at three heights), and no out-of-contact value lies between them",
    # a second unseen 1/10 sample (offset 3) of 2026-12-18
    "hertz_head_drop.engines.pybullet.user_model.x__build_head__mutmut_101": "a box's radius 1 for 0: PyBullet "
        "reads radii only for spheres, capsules and cylinders (a box head's drop bit-identical, measured)",
    "hertz_head_drop.engines.pybullet.user_model.x__build_head__mutmut_129": "halfExtents [0, 0, 1] for a non-box: "
        "PyBullet reads halfExtents only for boxes (a sphere-and-capsule body: shape data and drop bit-identical, "
        "measured)",
    "hertz_head_drop.engines.pybullet.user_model.x__build_head__mutmut_200": "the restitution default dropped: "
        "isolate_pybullet's contact always holds the link's restitution (from getDynamicsInfo)",
    "hertz_head_drop.engines.pybullet.user_model.x__build_head__mutmut_246": "resetBaseVelocity's angular velocity "
        "None for 0: a new body's is already 0 (four heads' drops bit-identical, measured)",
    "hertz_head_drop.engines.pybullet.user_model.x__build_head__mutmut_87": "a sphere's radius from dims[1]: "
        "getCollisionShapeData gives a sphere's dims as (r, r, r)",
    **{f"hertz_head_drop.engines.pybullet.user_model.x_simulate_pybullet__mutmut_{i}": "t_c = 0 (or t + t_c): the "
       "drop starts at touchdown (x[0] = 0, i1 = 1), so the interpolated crossing is t[0] = 0" for i in (92, 164)},
    "hertz_head_drop.engines.pybullet.user_model.x__shapes__mutmut_72": "asarray without dtype=float: PyBullet's "
        "getCollisionShapeData gives the frame position as a tuple of floats",
    # calibration/protocols.py: the 2026-12-17 run's two timeouts, re-run without the CPU limit 2026-12-18
    **{CAL + f"x_hertz_time_at_or_above_ms__mutmut_{i}": "the slope of f's u = 0 limit: QUADPACK's Gauss-Kronrod "
       "nodes are interior, so quad never evaluates f at u = 0 (measured: 483 calls, smallest u 9.8e-4)" for i in (36, 43)},
    "hertz_head_drop.calibration.params_file.x_extrapolation_notes__mutmut_61": "math.isclose without rel_tol: "
        "its default rel_tol is 1e-09, the value passed",
    # calibration/params_file.py (a 1/6 sample)
    "hertz_head_drop.calibration.params_file.x_load__mutmut_15": "encoding 'UTF-8' for 'utf-8': Python's codec "
                                                                 "names are case-insensitive",
}
