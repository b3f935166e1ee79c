"""Re-run the audit of issue 19: apply each of its nine bugs (and a 3 % change of the neonate
modulus in data/) to a copy of the checkout and run the tests meant to catch it.

    python tools/audit_mutations.py [NAME ...]     # ~2 min; prints KILLED / SURVIVED per bug

Not collected by pytest (no test_ prefix): it copies the checkout ten times.
"""
import os
import shutil
import subprocess
import sys
from pathlib import Path

SRC = str(Path(__file__).resolve().parents[1])
MUTS = [
 ("check_model abs", "compare/check_model.py", 'bool(abs(dep) <= tol)', 'bool(dep <= tol)', ["tests/test_claims_check_model.py"]),
 ("set(groups)", "compare/engine_runs.py", 'for key, members in groups.items():', 'for key, members in ((k, groups[k]) for k in set(groups)):', ["tests/test_determinism.py"]),
 ("multi tol 20", "engines/mujoco/fit.py", 'TOL_MULTI_PCT = 2.0', 'TOL_MULTI_PCT = 20.0', ["tests/test_claims_engines.py"]),
 ("pb dt2", "engines/pybullet/drop.py", '            xp += dt_s * dt_s * (g - k * max(x_m, 0.0) ** 1.5 / mass_kg)', '            xp += 0.0', ["tests/test_claims_engines.py", "tests/test_pybullet.py"]),
 ("cfc 2.5", "engines/metrics.py", 'wd = 2 * math.pi * cfc * 2.0775', 'wd = 2 * math.pi * cfc * 2.5', ["tests/test_claims_reference.py", "tests/test_metrics.py"]),
 ("hic window +1", "engines/metrics.py", 'side="right")', 'side="right") + 1', ["tests/test_claims_reference.py", "tests/test_metrics.py"]),
 ("ttp from end", "engines/metrics.py", '"time_to_peak_ms": (float(t[i_pk]) - t0) * 1e3', '"time_to_peak_ms": (t1 - float(t[i_pk])) * 1e3', ["tests/test_claims_reference.py", "tests/test_metrics.py"]),
 ("traceback", "compare/drop.py", '        print(f"error: {e}", file=sys.stderr)', '        import traceback; traceback.print_exc()\n        print(f"error: {e}", file=sys.stderr)', ["tests/test_bad_inputs.py"]),
 ("a exponent", "engines/hertz/reference.py", 'a = np.where(before | after, 0.0, k * np.clip(x, 0, None) ** 1.5 / m)\n    return x, v, a\n\n\nclass', 'a = np.where(before | after, 0.0, k * np.clip(x, 0, None) ** 1.4 / m)\n    return x, v, a\n\n\nclass', ["tests/test_claims_reference.py", "tests/test_hertz.py"]),
 ("neonate E +3%", "data/subjects.csv", 'neonate,neonate,group,0,0.534,given: Results 2 and Table A-1 (mean of 6 neonates),0.0514,given: Table A-1 (0.323 m circumference / 2pi = 0.05141),464000.0', 'neonate,neonate,group,0,0.534,given: Results 2 and Table A-1 (mean of 6 neonates),0.0514,given: Table A-1 (0.323 m circumference / 2pi = 0.05141),477920.0', ["tests/test_derived_data.py"]),
]
only = sys.argv[1:]
for name, f, old, new, tests in MUTS:
    if only and name not in only: continue
    d = os.path.join(os.environ.get("TMPDIR", "/tmp"), "hhd_audit", name.replace(" ", "_"))
    shutil.rmtree(d, ignore_errors=True)
    shutil.copytree(SRC, d, ignore=shutil.ignore_patterns(".git", "__pycache__", ".pytest_cache"))
    text = open(os.path.join(d, f)).read()
    n = text.count(old)
    assert n >= 1, (name, "pattern not found")
    open(os.path.join(d, f), "w").write(text.replace(old, new))
    env = {**os.environ, "PYTHONPATH": d, "MPLBACKEND": "Agg"}
    r = subprocess.run([sys.executable, "-m", "pytest", "-q", "-x", "-p", "no:cacheprovider", *tests], cwd=d, env=env,
                       capture_output=True, text=True)
    last = [l for l in r.stdout.splitlines() if l.strip()][-1]
    print(f"{name:16s} replaced {n}x  -> {'KILLED' if r.returncode else 'SURVIVED'}: {last}", flush=True)
