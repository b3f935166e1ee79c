"""The mutation-score tooling (tools/mutation_score.py): the sample is every RATE-th mutant of
each module in name order from the offset, and every mutant judged equivalent has a reason and
belongs to the core selection."""
from __future__ import annotations

import fnmatch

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
    for name, why in ms.EQUIVALENT.items():
        assert len(why) > 20, name
        assert any(fnmatch.fnmatchcase(name, p) for p in MUTANTS), name
