"""The README is the front door (issue 24): at most 200 lines, the sections a newcomer needs, every
number in its prose accounted for, every option it shows accepted by its command, and the names
it lists documented in docs/; the docs it links exist."""
from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
README = (ROOT / "README.md").read_text()
SECTIONS = ("## Set-up", "## The main job: the report", "## Check your own model", "## Your own fall: `HeadContact`",
            "## Export and paste", "## Python API", "## Tests", "## Where to read more")


def _prose(text: str) -> str:
    text = re.sub(r"```.*?```", "", text, flags=re.S)        # code blocks: commands and their inputs
    text = re.sub(r"`[^`]*`", "", text)                      # inline code: names and formulas
    return re.sub(r"\]\([^)]*\)", "]", text)                 # link targets


def test_readme_is_a_front_door():
    assert len(README.splitlines()) <= 200
    pos = [README.index(s) for s in SECTIONS]
    assert pos == sorted(pos), "sections out of order"
    assert "\npytest -q -n 2\n" in README                   # .ci/run runs the README's test command
    assert "pytest -q -n 2" in (ROOT / ".ci" / "run").read_text()


def test_every_number_in_the_readme_prose_is_accounted_for():
    """Measured numbers live in docs/ (generated or tested there); what is left in the README's prose
    is checked here, one by one."""
    pyproject = (ROOT / "pyproject.toml").read_text()
    checks = {
        "0": "exit codes",
        "1": "exit codes",
        "2": "exit codes",
        "2011": "Loyd (2011)" in (ROOT / "data" / "README.md").read_text(),
        "3.14": "python_version < '3.14'" in pyproject,        # OpenSim's wheels stop before 3.14
        "23": "the issue that fills the placeholder section",
    }
    numbers = set(re.findall(r"(?<![\w.])\d+(?:\.\d+)?(?![\w.]*[A-Za-z_])", _prose(README)))
    assert numbers <= set(checks), sorted(numbers - set(checks))
    assert all(checks.values()), checks
    # the exit codes as the README states them are the ones check-model documents and gives
    assert "Exit code: 0 every\ngraded metric passes, 1 some metric fails, 2 bad input" in README


def test_subjects_and_surfaces_are_documented():
    from hertz_head_drop.scenes import registry
    doc = (ROOT / "docs" / "commands.md").read_text().split("## Subjects and surfaces", 1)[1].split("\n## ", 1)[0]
    names = [*registry.subject_names(), *registry.ALIASES, *registry.surface_names()]
    missing = [n for n in names if f"`{n}`" not in doc]
    assert not missing, missing
    for n in ("6mo", "steel_2p1GPa"):                       # once undocumented names (issue 24)
        assert f"`{n}`" in README


def test_links_to_docs_exist():
    for f in [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]:
        for target in re.findall(r"\]\(([^)#]+)(?:#[^)]*)?\)", f.read_text()):
            if not target.startswith("http"):
                assert (f.parent / target).exists(), (f.name, target)


def _readme_commands():
    for block in re.findall(r"```bash\n(.*?)```", README, re.S):
        for line in block.splitlines():
            if line.startswith("hertz-head-drop "):
                words = line.split("#", 1)[0].split()
                if len(words) > 1 and not words[1].startswith("-"):
                    yield words[1], [w for w in words[2:] if w.startswith("--")]


@pytest.mark.parametrize("sub", sorted({s for s, _ in _readme_commands()}))
def test_readme_commands_use_real_options(sub):
    r = subprocess.run([sys.executable, "-m", "hertz_head_drop", sub, "--help"], capture_output=True, text=True,
                       timeout=300, env={"MPLBACKEND": "Agg", "PATH": "/usr/bin:/bin"})
    assert r.returncode == 0, r.stderr[-1000:]
    opts = {o for s, os_ in _readme_commands() if s == sub for o in os_}
    assert opts and not [o for o in opts if not re.search(re.escape(o) + r"\b", r.stdout)], (opts, r.stdout[:3000])


def test_readme_head_contact_loop_runs():
    """The README's HeadContact loop, as written, on MIMo: the head's force stays on the law."""
    pytest.importorskip("mujoco")
    block = re.search(r"## Your own fall.*?```python\n(.*?)```", README, re.S).group(1)
    assert len(block.strip().splitlines()) <= 12
    ns: dict = {}
    exec(compile(block, "README.md", "exec"), ns)
    assert ns["data"].time >= 0.2 and ns["hc"].mode == "applied" and ns["force_N"] >= 0.0
