"""The mutation-score tooling (tools/mutation_score.py): the sample is every RATE-th mutant of
each module in name order from the offset, and every mutant judged equivalent has a reason and
belongs to the core selection."""
from __future__ import annotations

import fnmatch

import pytest

from tools import mutation_score as ms
from tools.mutation_stage import MUTANTS


def test_the_sample_takes_every_rate_th_mutant_of_each_module_from_the_offset():
    ref = [f"hertz_head_drop.engines.hertz.reference.x_f__mutmut_{i}" for i in range(1, 8)]
    fit = [f"hertz_head_drop.engines.mujoco.fit.x_g__mutmut_{i}" for i in range(1, 18)]
    names = sorted(ref + fit, key=lambda n: n[::-1])         # input order must not matter
    got = ms.sample(names, 1)
    assert [n for n in got if ".reference." in n] == sorted(ref)[1::3]
    assert [n for n in got if ".mujoco." in n] == sorted(fit)[1::8]
    assert ms.sample(names, 4) == ms.sample(list(reversed(names)), 4)
    assert set(ms.sample(names, 0)).isdisjoint(got)


def test_every_equivalent_mutant_has_a_reason_and_is_in_the_selection():
    from tools import mutation_stage as mst
    pats = list(MUTANTS) + [p for path in mst.MODULES for p in mst.selection(path)["mutants"]]
    for name, why in ms.EQUIVALENT.items():
        assert len(why) > 20, name
        assert any(fnmatch.fnmatchcase(name, p) for p in pats), name


def test_every_extended_module_exists_and_its_selection_is_its_own_tests():
    from tools import mutation_stage as mst
    for path, (funcs, tests) in mst.MODULES.items():
        assert (mst.ROOT / path).is_file(), path
        sel = mst.selection(path)
        assert sel["source"] == "hertz_head_drop/" + path
        assert all((mst.ROOT / t).is_file() for t in sel["tests"]), sel["tests"]
        dotted = "hertz_head_drop." + path[:-3].replace("/", ".")
        want = [dotted + ".*"] if funcs is None else [
            f"{dotted}.{f}*__mutmut_*" if f.endswith("ǁ") else f"{dotted}.{f}__mutmut_*" for f in funcs]
        assert sel["mutants"] == want
        text = (mst.ROOT / path).read_text()
        for f in funcs or ():   # a restricted module names functions that exist (a rename must update MODULES)
            cls, _, meth = f[1:].strip("ǁ").partition("ǁ") if "ǁ" in f else ("", "", f[2:])
            assert (f"class {cls}" in text) if cls else (f"def {meth}(" in text), f
            assert not meth or f"def {meth}(" in text, f
    assert fnmatch.fnmatchcase("hertz_head_drop.engines.user_model.xǁIsolatedHeadǁgeometry__mutmut_3",
                               mst.selection("engines/user_model.py")["mutants"][0])


def test_a_test_mut_file_joins_its_modules_selection():
    from tools import mutation_stage as mst
    assert "tests/test_mut_fast.py" in mst.selection("engines/hertz/fast.py")["tests"]
    assert "tests/test_mut_fast.py" not in mst.selection("engines/hertz/dissipative.py")["tests"]


def test_an_unknown_module_is_refused_in_one_line(capsys):
    from tools import mutation_stage as mst
    assert mst.main(["/nonexistent-stage", "--modules", "engines/nope.py"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "engines/nope.py" in err[0] and "engines/hertz/fast.py" in err[0]


def test_every_n_sample_and_the_module_table(tmp_path, monkeypatch):
    """A hand-made module stage: 9 mutants, exit codes chosen so the counts are known by hand (no
    lock: the listed equivalent is taken as listed)."""
    import json
    monkeypatch.setattr(ms, "LOCK", tmp_path / "no-lock.json")
    st = tmp_path / "engines.hertz.fast"
    (st / "mutants" / "hertz_head_drop" / "engines" / "hertz").mkdir(parents=True)
    pre = "hertz_head_drop.engines.hertz.fast.x_f__mutmut_"
    eq = next(k for k in ms.EQUIVALENT if k.startswith("hertz_head_drop.engines.hertz.fast."))
    codes = {pre + "1": 1, pre + "2": 0, pre + "3": 36, pre + "4": 5, pre + "5": None, pre + "6": -11,
             pre + "7": 1, pre + "8": 0, eq: 0}
    hashes = {"x_f": "0123abcd", eq.rpartition(".")[2].split("__mutmut_")[0]: "feedbeef"}
    (st / "mutants" / "hertz_head_drop" / "engines" / "hertz" / "fast.py.meta").write_text(
        json.dumps({"exit_code_by_key": codes, "hash_by_function_name": hashes}))
    (st / "selection.json").write_text(json.dumps({"mutants": ["hertz_head_drop.engines.hertz.fast.*"]}))
    (st / "run.json").write_text(json.dumps({"wall_s": 90.0, "every": 1, "offset": 0}))
    c, surv = ms.module_counts(st)
    # killed: 1 (exit 1), 3 (timeout), 6 (segfault), 7; survived 2, 8; no tests 4; not run 5; equivalent 1
    assert (c["killed"], c["survived"], c["no tests"], c["not checked"], c["equivalent"]) == (4, 2, 1, 1, 1)
    assert sorted(s.split()[0] for s in surv) == [pre + "2", pre + "4", pre + "8"]
    (st / "recheck.json").write_text(json.dumps({pre + "8": "killed"}))
    table, worst = ms.modules_table(tmp_path)
    assert worst == 100.0 * 5 / 7          # killed 5 of 7 live (2, 4 left; the equivalent and the unrun out)
    assert "| `engines.hertz.fast` | 9 | all | 8 | 5 | 1 | 1 | 1 | 1 | 1 | 1 | **71.4 %** | 1.5 min |" in table
    # a timeout (mutmut's CPU limit) that passes in a fresh process is a survivor; one that fails stays killed
    (st / "recheck.json").write_text(json.dumps({pre + "8": "killed", pre + "3": "survived"}))
    c, surv = ms.module_counts(st)
    assert (c["killed"], c["survived"], c["timeouts not re-checked"]) == (4, 2, 0) and pre + "3" in " ".join(surv)
    (st / "recheck.json").write_text(json.dumps({pre + "3": "timeout"}))
    assert ms.module_counts(st)[0]["killed"] == 4 and ms.timeouts(st) == [pre + "3"]
    names = sorted(codes)
    assert ms.sample(names, 1, every=4) == names[1::4]


def test_the_local_status_map_is_mutmuts():
    mutmut_stats = pytest.importorskip("mutmut.stats", reason="the mutation extra is not installed")
    for code, st in ms.STATUS.items():
        assert mutmut_stats.status_by_exit_code[code] == st, code


def test_the_stage_drops_cache_decorators_only():
    from tools.mutation_stage import uncached
    src = ("from functools import lru_cache\n@lru_cache(maxsize=None)\ndef f(x):\n    return x\n\n"
           "    @functools.cache\n    def g(self):\n        return 1\n@property\ndef h():\n    pass\n")
    assert uncached(src) == ("from functools import lru_cache\ndef f(x):\n    return x\n\n"
                             "    def g(self):\n        return 1\n@property\ndef h():\n    pass\n")


def test_a_moved_equivalent_stays_in_its_own_engines_package():
    """PyBullet's ``tuned`` and ``calibrate`` moved out of pybullet/fit.py; MuJoCo's fit defines
    functions of the same names. Each reason must follow its function into its own package."""
    P, J = "hertz_head_drop.engines.pybullet.", "hertz_head_drop.engines.mujoco."
    out, stale = ms._moved({P + "fit.x_tuned__mutmut_39": "a PyBullet reason for tune.tuned",
                            P + "fit.x_calibrate__mutmut_155": "a PyBullet reason for fit.calibrate",
                            J + "fit.x_tuned__mutmut_26": "a MuJoCo reason for fit.tuned",
                            P + "fit.x_damping_for_restitution__mutmut_95": "moved to restitution.py"})
    assert out == {P + "tune.x_tuned__mutmut_39": "a PyBullet reason for tune.tuned",
                   P + "fit.x_calibrate__mutmut_155": "a PyBullet reason for fit.calibrate",
                   J + "fit.x_tuned__mutmut_26": "a MuJoCo reason for fit.tuned",
                   P + "restitution.x_damping_for_restitution__mutmut_95": "moved to restitution.py"}
    assert stale == []
    assert not any(k.startswith(J) and "PyBullet" in why for k, why in ms.EQUIVALENT.items())


def test_an_equivalent_holds_only_on_the_function_source_it_was_read_on(tmp_path, monkeypatch):
    """The lock keeps mutmut's hash of each function whose equivalents were read. On a stage where that
    function's source differs, its numbers may name other mutants: they count as survivors, flagged."""
    import json
    monkeypatch.setattr(ms, "LOCK", tmp_path / "lock.json")
    eq = next(k for k in ms.EQUIVALENT if k.startswith("hertz_head_drop.engines.hertz.fast."))
    func = eq.split("__mutmut_")[0]
    st = tmp_path / "engines.hertz.fast"
    meta = st / "mutants" / "hertz_head_drop" / "engines" / "hertz" / "fast.py.meta"
    meta.parent.mkdir(parents=True)
    (st / "selection.json").write_text(json.dumps({"mutants": ["hertz_head_drop.engines.hertz.fast.*"]}))

    def stage(h):
        meta.write_text(json.dumps({"exit_code_by_key": {eq: 0}, "hash_by_function_name": {func.rpartition(".")[2]: h}}))
        return ms.module_counts(st)
    stage("aaaa")
    ok, stale, unlocked = ms.equivalents_here(st)      # not locked yet: taken as listed, and said
    same = {k for k in ms.EQUIVALENT if k.startswith(func + "__mutmut_")}
    assert ok == same == set(unlocked) and stale == [] and eq in ok
    assert ms.lock([st]) == {func: "aaaa"} and json.loads(ms.LOCK.read_text()) == {func: "aaaa"}
    c, surv = stage("aaaa")
    assert (c["equivalent"], c["survived"], c["stale equivalents"]) == (1, 0, 0)
    c, surv = stage("bbbb")                              # the function was edited after it was read
    assert (c["equivalent"], c["survived"], c["stale equivalents"]) == (0, 1, 1)
    assert surv == [f"{eq}  (survived; a stale equivalent)"]
    assert ms.equivalents_here(st) == (set(), sorted(same), [])


def test_the_committed_lock_names_only_functions_with_equivalents():
    import json
    lock = json.loads(ms.LOCK.read_text())
    funcs = {k.split("__mutmut_")[0] for k in ms.EQUIVALENT}
    assert lock and set(lock) <= funcs
    assert all(len(h) == 12 and int(h, 16) >= 0 for h in lock.values())
