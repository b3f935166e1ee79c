"""run_all gives the same files in separate processes with different hash seeds.

Both runs are separate interpreters (``PYTHONHASHSEED`` 1 and 2), so an iteration over a set
or a dict built from one, or any other process-dependent order, shows up as a difference.
Every output file is compared byte for byte, except the wall-clock timings the outputs
record on purpose (JSON keys and table columns ending in ``wall_s``), and the provenance's date
and command line (which names each run's own ``--out``), which are masked.
"""
from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

from tools.golden import normalised

ROOT = Path(__file__).resolve().parents[1]
SEEDS = ("1", "2")


def _normalised(path: Path) -> bytes:
    """The masks of the golden outputs (tools/golden.py): timings, provenance, commit, paths."""
    return normalised(path, path.parent)


def test_run_all_is_identical_across_processes_and_hash_seeds(tmp_path):
    outs, procs = [], []
    for seed in SEEDS:
        out = tmp_path / f"seed{seed}"
        env = {**os.environ, "PYTHONHASHSEED": seed, "MPLBACKEND": "Agg"}
        procs.append(subprocess.Popen([sys.executable, str(ROOT / "compare/run_all.py"), "--quick", "--out", str(out),
                                       "--no-progress"], env=env, cwd=tmp_path, stdout=subprocess.DEVNULL,
                                      stderr=subprocess.PIPE, text=True))
        outs.append(out)
    for pr in procs:
        _, err = pr.communicate(timeout=300)
        assert pr.returncode == 0, err[-2000:]
    files = [sorted(p.relative_to(o) for p in o.rglob("*") if p.is_file()) for o in outs]
    assert files[0] == files[1]
    assert len(files[0]) >= 15 and Path("engine_rows.csv") in files[0] and Path("report.html") in files[0]
    differ = [str(f) for f in files[0] if _normalised(outs[0] / f) != _normalised(outs[1] / f)]
    assert not differ, f"differ between PYTHONHASHSEED {SEEDS[0]} and {SEEDS[1]}: {differ}"
    # the masking hides only timings: the masked report still carries every other number
    md = _normalised(outs[0] / "report.md").decode()
    assert md.count("<wall>") >= 6 and "119.3" in md
