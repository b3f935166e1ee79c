"""run_all gives the same files in separate processes with different hash seeds.

Both runs are separate interpreters (``PYTHONHASHSEED`` 1 and 2), so an iteration over a set
or a dict built from one, or any other process-dependent order, shows up as a difference.
Every output file is compared byte for byte, except the wall-clock timings the outputs
record on purpose (JSON keys and table columns ending in ``wall_s``), and the provenance's date
and command line (which names each run's own ``--out``), which are masked.
"""
from __future__ import annotations

import json
import os
import re
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SEEDS = ("1", "2")
PROVENANCE_KEYS = ("date_utc", "command")
# the command in backticks, in <code>, or (XML comments, io.command_options) stated by its options
PROV_LINE = re.compile(r"generated \S+ by (`.*?`|<code>.*?</code>|\S+ with options .*? is the command line\));")


def _mask_prov(text: str) -> str:
    return PROV_LINE.sub("generated <date> by <command>;", text)


def _mask_json(obj):
    if isinstance(obj, dict):
        return {k: ("<wall>" if k.endswith("wall_s") else "<prov>" if k in PROVENANCE_KEYS else _mask_json(v))
                for k, v in obj.items()}
    if isinstance(obj, list):
        return [_mask_json(v) for v in obj]
    return obj


def _mask_md(text: str) -> str:
    out, wall_cols = [], set()
    for line in text.splitlines():
        if line.startswith("|"):
            cells = line.strip().strip("|").split(" | ")
            if any(c.strip().endswith("wall_s") for c in cells):
                wall_cols = {i for i, c in enumerate(cells) if c.strip().endswith("wall_s")}
            elif wall_cols and not set(line) <= set("|-: "):
                cells = ["<wall>" if i in wall_cols else c for i, c in enumerate(cells)]
                line = "| " + " | ".join(cells) + " |"
        else:
            wall_cols = set()
        out.append(line)
    return "\n".join(out)


def _mask_html(text: str) -> str:
    def table(m):
        t = m.group(0)
        heads = re.findall(r"<th>(.*?)</th>", t)
        cols = {i for i, h in enumerate(heads) if h.endswith("wall_s")}
        if not cols:
            return t

        def row(r):
            cells = re.findall(r"<td>(.*?)</td>", r.group(0), re.S)
            return "<tr>" + "".join(f"<td>{'<wall>' if i in cols else c}</td>" for i, c in enumerate(cells)) + "</tr>"
        return re.sub(r"<tr><td>.*?</tr>", row, t, flags=re.S)
    return re.sub(r"<table>.*?</table>", table, text, flags=re.S)


def _normalised(path: Path) -> bytes:
    if path.suffix == ".json":
        return json.dumps(_mask_json(json.loads(path.read_text())), sort_keys=False).encode()
    if path.suffix == ".md":
        return _mask_md(_mask_prov(path.read_text())).encode()
    if path.suffix == ".html":
        return _mask_html(_mask_prov(path.read_text())).encode()
    return path.read_bytes()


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
