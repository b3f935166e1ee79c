"""Golden outputs: a digest of every file a full ``run_all`` and a set of ``check_model`` runs write.

Why: restructuring the code (issue 24) must not change one byte a user reads. This tool runs the
jobs into a scratch directory and records, per output file, the SHA-256 of its content with the
wall-clock fields and the provenance line (date, command, output path) masked, exactly as
``tests/test_determinism.py`` masks them. ``tests/test_golden.py`` re-runs the jobs and compares.

    python tools/golden.py write            # re-record tests/golden/*.json (a deliberate change: say why in the commit)
    python tools/golden.py check            # compare, print the files that differ; exit 1 if any

A change of behaviour that is meant (a bug fixed, a new column) re-records the golden digests in
the same commit that makes it, and the commit message names the files that changed and why.
"""
from __future__ import annotations

import hashlib
import json
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
GOLDEN = ROOT / "tests" / "golden"
# the command in backticks, in <code>, or (XML comments, io.command_options) stated by its options
PROV_LINE = re.compile(r"generated \S+ by (`.*?`|<code>.*?</code>|\S+ with options .*? is the command line\));")
PROVENANCE_KEYS = ("date_utc", "command", "commit", "git_commit")
COMMIT = re.compile(r"\b[0-9a-f]{40}\b(\+dirty)?")   # "+dirty": a working tree with changes


def _humanoid() -> str:
    import pybullet_data
    return str(Path(pybullet_data.getDataPath()) / "mjcf" / "humanoid.xml")


def _fixture(name: str) -> str:
    return str(ROOT / "tests" / "fixtures" / name)


def check_model_cases(tmp: Path) -> dict[str, list[str]]:
    """name -> check_model arguments (``--out`` is added); ``{EXPORT}`` is a 9mo MuJoCo export."""
    return {
        "humanoid_geom": [_humanoid(), "--geom", "head", "--subject", "9mo", "--heights", "0.15,0.3"],
        "humanoid_whole_apply": [_humanoid(), "--geom", "head", "--subject", "9mo", "--heights", "0.3",
                                 "--whole-model", "--apply", "{EXPORT}"],
        "chin_strike": [_fixture("chin_strike.xml"), "--body", "head", "--subject", "11mo", "--heights", "0.3"],
        "rigid_head_pybullet": [_fixture("rigid_head.urdf"), "--engine", "pybullet", "--body", "head",
                                "--subject", "9mo", "--heights", "0.3"],
        "pair_head": [_fixture("pair_head.xml"), "--body", "head", "--subject", "5mo", "--heights", "0.15"],
    }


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


def _mask_csv(text: str) -> str:
    import csv
    import io
    rows = list(csv.reader(io.StringIO(text)))
    if not rows:
        return text
    cols = {i for i, h in enumerate(rows[0]) if h.endswith("wall_s")}
    metric = rows[0].index("metric") if "metric" in rows[0] else None

    def row(r):   # long tables: a timing is a row whose metric ends in wall_s, its value columns masked
        timing = metric is not None and r[metric].endswith("wall_s")
        return [c if (i not in cols and not (timing and i > metric)) else "<wall>" for i, c in enumerate(r)]
    buf = io.StringIO()
    csv.writer(buf, lineterminator="\n").writerows([rows[0]] + [row(r) for r in rows[1:]])
    return buf.getvalue()


def _mask_paths(text: str, scratch: Path) -> str:
    """The scratch directory, the installed pybullet_data, the environment's prefix and the
    checkout masked: the outputs name input files by absolute path (the fixtures, the humanoid
    model), and the digests must not depend on where the checkout and the venv live."""
    text = text.replace(str(scratch), "<out>")
    try:
        import pybullet_data
        text = text.replace(str(Path(pybullet_data.getDataPath())), "<pybullet_data>")
    except ImportError:
        pass
    return text.replace(sys.prefix, "<prefix>").replace(str(ROOT), "<checkout>")


def normalised(path: Path, scratch: Path) -> bytes:
    """The file's bytes with timings, provenance and the scratch directory's, the checkout's and
    pybullet_data's paths masked."""
    if path.suffix in (".json", ".md", ".html", ".csv", ".xml", ".urdf", ".txt"):
        text = COMMIT.sub("<commit>", _mask_paths(path.read_text(), scratch))
        text = PROV_LINE.sub("generated <date> by <command>;", text)
        if path.suffix == ".json":
            return json.dumps(_mask_json(json.loads(text)), sort_keys=False).encode()
        if path.suffix == ".md":
            return _mask_md(text).encode()
        if path.suffix == ".html":
            return _mask_html(text).encode()
        if path.suffix == ".csv":
            return _mask_csv(text).encode()
        return text.encode()
    return path.read_bytes()


def digests(out: Path, scratch: Path) -> dict[str, str]:
    return {str(p.relative_to(out)): hashlib.sha256(normalised(p, scratch)).hexdigest()
            for p in sorted(out.rglob("*")) if p.is_file()}


def _run(args: list[str], cwd: Path) -> None:
    r = subprocess.run([sys.executable, *args], cwd=cwd, capture_output=True, text=True,
                       env={**os.environ, "MPLBACKEND": "Agg", "PYTHONHASHSEED": "0"})
    if r.returncode not in (0, 1):   # check_model exits 1 on a FAIL verdict: that is an output too
        raise SystemExit(f"golden: {' '.join(args)} exited {r.returncode}: {r.stderr[-2000:]}")


def run_jobs(scratch: Path, which: str = "all") -> dict[str, dict[str, str]]:
    """Run the jobs into ``scratch``; return {job: {file: digest}}."""
    res: dict[str, dict[str, str]] = {}
    if which in ("all", "run_all"):
        out = scratch / "run_all"
        _run([str(ROOT / "compare" / "run_all.py"), "--out", str(out), "--no-progress"], scratch)
        res["run_all"] = digests(out, scratch)
    if which in ("all", "check_model"):
        exp = scratch / "export"
        _run([str(ROOT / "calibration" / "export.py"), "--engine", "mujoco", "--subject", "9mo",
              "--heights", "0.15,0.3", "--out", str(exp)], scratch)
        export_json = next(exp.glob("*.json"))
        res["export"] = digests(exp, scratch)
        for name, args in check_model_cases(scratch).items():
            out = scratch / "check_model" / name
            args = [a.replace("{EXPORT}", str(export_json)) for a in args]
            _run([str(ROOT / "compare" / "check_model.py"), *args, "--out", str(out)], scratch)
            res[f"check_model/{name}"] = digests(out, scratch)
    return res


def golden_file(job: str) -> Path:
    return GOLDEN / (job.replace("/", "__") + ".json")


def compare(res: dict[str, dict[str, str]]) -> list[str]:
    """Lines naming every file whose digest differs, is missing or is new."""
    bad = []
    for job, files in res.items():
        want = json.loads(golden_file(job).read_text())
        for f in sorted(set(want) | set(files)):
            if want.get(f) != files.get(f):
                bad.append(f"{job}/{f}: " + ("new" if f not in want else "missing" if f not in files else "differs"))
    return bad


def main(argv=None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    mode = argv[0] if argv else "check"
    which = argv[1] if len(argv) > 1 else "all"
    with tempfile.TemporaryDirectory() as d:
        res = run_jobs(Path(d), which)
    if mode == "write":
        GOLDEN.mkdir(parents=True, exist_ok=True)
        for job, files in res.items():
            golden_file(job).write_text(json.dumps(files, indent=1) + "\n")
        print(f"golden: wrote {len(res)} job digests to {GOLDEN}")
        return 0
    bad = compare(res)
    print("\n".join(bad) if bad else f"golden: {sum(map(len, res.values()))} files identical")
    return 1 if bad else 0


if __name__ == "__main__":
    sys.exit(main())
