"""Atomic output: every file is written to a temporary sibling and renamed into place,
so a killed run never leaves a half-written file that looks complete."""
from __future__ import annotations

import json
import os
import tempfile
from pathlib import Path
from typing import Any

from hertz_head_drop.errors import HHDError


_UMASK = os.umask(0)
os.umask(_UMASK)
_RECORD: list[list[Path]] = []  # stack of open recorders (see ``recording``)


class recording:
    """Context manager collecting every path written atomically inside it (for manifests)."""

    def __enter__(self) -> list[Path]:
        self.paths: list[Path] = []
        _RECORD.append(self.paths)
        return self.paths

    def __exit__(self, *exc) -> None:
        _RECORD.remove(self.paths)


def remove(path: Path) -> None:
    """Delete a file if present (e.g. a stale manifest before a new run starts)."""
    try:
        Path(path).unlink()
    except FileNotFoundError:
        pass


def _atomic(path: Path, write) -> Path:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "wb") as f:
            write(f)
            f.flush()
            os.fsync(f.fileno())
        os.chmod(tmp, 0o666 & ~_UMASK)  # mkstemp makes 0600; give the file the usual permissions
        os.replace(tmp, path)
        for rec in _RECORD:
            rec.append(path)
    except BaseException:
        try:
            os.unlink(tmp)
        except FileNotFoundError:
            pass
        raise
    return path


def write_text(path: Path, text: str) -> Path:
    return _atomic(path, lambda f: f.write(text.encode("utf-8")))


def write_json(path: Path, obj: Any) -> Path:
    return write_text(path, json.dumps(obj, indent=2, sort_keys=False, default=_json_default) + "\n")


def write_csv(path: Path, df) -> Path:
    return write_text(path, df.to_csv(index=False, float_format="%.10g"))


def save_figure(path: Path, fig) -> Path:
    import matplotlib.pyplot as plt

    def w(f):
        fig.savefig(f, format="png", dpi=110, bbox_inches="tight", metadata={"Software": None})
    try:
        return _atomic(path, w)
    finally:
        plt.close(fig)


class OutputNotWritable(HHDError, OSError):
    """The output directory cannot be created or written (message names it and the fix)."""


def check_writable(out_dir: Path) -> Path:
    """Create out_dir and prove it is writable, or raise :class:`OutputNotWritable`."""
    out_dir = Path(out_dir)
    try:
        out_dir.mkdir(parents=True, exist_ok=True)
        probe = tempfile.NamedTemporaryFile(dir=out_dir, prefix=".probe", delete=True)
        probe.close()
    except OSError as e:
        raise OutputNotWritable(f"output directory {str(out_dir)!r} is not writable ({e.strerror}); "
                                "choose another with out_dir=DIR") from None
    return out_dir


def _json_default(o):
    import numpy as np
    if isinstance(o, (np.floating, np.integer)):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    if isinstance(o, Path):
        return str(o)
    raise TypeError(f"not JSON serialisable: {type(o).__name__}")


INTERRUPTED_MSG = "interrupted; partial results removed"
_PROVENANCE_PACKAGES = ("hertz-head-drop", "mujoco", "pybullet", "numpy", "scipy", "pandas", "matplotlib")


# exit code when stdout is closed before the output is written (``... --json | head``): 128 + SIGPIPE,
# what a shell reports for a command ended by a closed pipe; nothing is printed
EXIT_BROKEN_PIPE = 141


def _stdout_closed() -> bool:
    """True when stdout is a pipe whose reader has gone (poll reports an error on it)."""
    import select
    import sys
    try:
        fd = sys.__stdout__.fileno()
        if not hasattr(select, "poll"):
            return True
        p = select.poll()
        p.register(fd, select.POLLOUT)
        return any(ev & (select.POLLERR | select.POLLHUP) for _, ev in p.poll(0))
    except (OSError, ValueError, AttributeError):
        return True


def run_command(main, argv=None) -> int:
    """``main(argv)`` as a command's exit code; Ctrl-C gives one line and exit 130 (no
    traceback). A closed stdout (``--json | head``) ends the command quietly with
    :data:`EXIT_BROKEN_PIPE` (stdout is pointed at /dev/null so the interpreter's final
    flush cannot print a traceback either). Every output is written by rename
    (:func:`_atomic`), so an interrupted write leaves no partial file behind. An
    :class:`~hertz_head_drop.errors.HHDError` the command did not word itself is its one stderr
    line and exit 2; any other exception is a bug and keeps its traceback."""
    import sys
    try:
        rc = int(main(argv) or 0)
        sys.stdout.flush()      # inside the try: a small output still in the buffer meets the closed pipe here
        return rc
    except KeyboardInterrupt:
        print(INTERRUPTED_MSG, file=sys.stderr)
        return 130
    except HHDError as e:
        from hertz_head_drop.flags import for_command_line
        print(f"error: {for_command_line(' '.join(str(e).split()))}", file=sys.stderr)
        return 2
    except BrokenPipeError:
        if not _stdout_closed():    # a broken pipe of something else (a worker): not ours to hide
            raise
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.__stdout__.fileno())
        os.close(devnull)
        return EXIT_BROKEN_PIPE


def provenance(argv=None) -> dict[str, Any]:
    """Where an output came from: UTC date and time, installed package versions, the
    project's git commit (with ``+dirty`` for uncommitted changes; ``None`` outside a
    checkout) and the command line (``argv``, default ``sys.argv``)."""
    import datetime
    import subprocess
    import sys
    from importlib import metadata
    versions = {}
    for pkg in _PROVENANCE_PACKAGES:
        try:
            versions[pkg] = metadata.version(pkg)
        except metadata.PackageNotFoundError:
            versions[pkg] = None
    versions["python"] = sys.version.split()[0]
    root = Path(__file__).resolve().parents[1]
    commit = None
    try:
        commit = subprocess.run(["git", "-C", str(root), "rev-parse", "HEAD"], capture_output=True, text=True,
                                timeout=5).stdout.strip() or None
        if commit:
            dirty = subprocess.run(["git", "-C", str(root), "status", "--porcelain", "--untracked-files=no"],
                                   capture_output=True, text=True, timeout=5).stdout.strip()
            commit += "+dirty" if dirty else ""
    except (OSError, subprocess.SubprocessError):
        commit = None
    args = list(sys.argv if argv is None else argv)
    return {"date_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%dT%H:%M:%SZ"),
            "versions": versions, "commit": commit, "command": " ".join(args)}


def command_options(command: str) -> str:
    """A command line stated as ``PROGRAM with options engine=mujoco subject=9mo force ...``:
    every ``--name value`` becomes ``name=value`` (a flag alone, ``name``). For XML comments,
    which may not contain ``--``: the command itself cannot be printed there, and replacing
    ``--`` would print a command that fails when pasted."""
    toks = command.split()
    i = next((j for j, t in enumerate(toks) if t.startswith("-") and not _is_number(t)), len(toks))
    prog, opts = " ".join(toks[:i]), []
    while i < len(toks):
        name = toks[i].lstrip("-")
        if "=" in name or i + 1 >= len(toks) or (toks[i + 1].startswith("-") and not _is_number(toks[i + 1])):
            opts.append(name)
            i += 1
        else:
            opts.append(f"{name}={toks[i + 1]}")
            i += 2
    return f"{prog} with options {' '.join(opts)}" if opts else prog


def _is_number(tok: str) -> bool:
    try:
        float(tok)
        return True
    except ValueError:
        return False


def provenance_line(prov: dict[str, Any], xml_comment: bool = False) -> str:
    """:func:`provenance` as one line, for file comments and the report. ``xml_comment``:
    the command is stated by its options (:func:`command_options`; '--' is illegal in an XML
    comment), pointing to the JSON's ``provenance.command`` for the command line itself."""
    v = ", ".join(f"{k} {x}" for k, x in prov["versions"].items() if x)
    cmd = (f"{command_options(prov['command'])} (name=value is the command's flag NAME, "
           "with two leading dashes, followed by VALUE; the JSON's provenance.command is the command line)" if xml_comment else f"`{prov['command']}`")
    return f"generated {prov['date_utc']} by {cmd}; commit {prov['commit'] or 'n/a (not a git checkout)'}; {v}"


VERBOSE_ENV = "HHD_VERBOSE"  # read by engines/pybullet/quiet.py (and inherited by worker processes)


def add_verbose_flag(ap) -> None:
    """``--verbose`` on a command line: let the simulators print their own messages."""
    ap.add_argument("--verbose", action="store_true",
                    help="show the simulators' own console messages (PyBullet's build-time banner, b3Warning and "
                         "urdfdom lines), hidden by default")


def set_verbose(on: bool) -> None:
    """Turn the simulators' console messages on for this process and its workers
    (``HHD_VERBOSE=1`` in the environment does the same)."""
    if on:
        os.environ[VERBOSE_ENV] = "1"
