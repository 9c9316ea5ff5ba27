"""The README's examples run as written: its Python blocks, its command lines, and its benchmark section.

- Each ``python`` block runs in a fresh namespace.
- Each line of a ``sh`` block runs: ``pendulum ...`` lines with the installed command, in a temporary
  directory; ``make ...`` lines are checked with ``make -n`` (the targets exist and their recipes
  expand), because running ``make install`` or ``make test`` from inside the test suite would recurse.
  CI runs those two lines for real (``.ci/run``).
- The benchmark section is exactly the rendering of the committed ``bench/results.json``.
"""

import json
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
TEXT = README.read_text()
BLOCKS = re.findall(r"```python\n(.*?)```", TEXT, flags=re.DOTALL)
COMMANDS = [
    line.strip()
    for block in re.findall(r"```sh\n(.*?)```", TEXT, flags=re.DOTALL)
    for line in block.splitlines()
    if line.strip() and not line.lstrip().startswith("#")
]
PENDULUM = Path(sys.executable).with_name("pendulum")


def test_the_readme_has_python_examples_and_commands():
    assert len(BLOCKS) >= 3
    assert any(c.startswith("make ") for c in COMMANDS) and any(c.startswith("pendulum ") for c in COMMANDS)
    assert all(c.split()[0] in ("make", "pendulum") for c in COMMANDS), COMMANDS


def test_the_readme_is_short():
    prose = re.sub(r"<!-- benchmarks -->.*<!-- /benchmarks -->", "", TEXT, flags=re.DOTALL)
    assert len(prose.split()) < 1200


@pytest.mark.slow
@pytest.mark.parametrize("code", BLOCKS, ids=[f"block{i}" for i in range(len(BLOCKS))])
def test_readme_python_block_runs(code, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    exec(compile(code, str(README), "exec"), {"__name__": "readme"})


@pytest.mark.slow
@pytest.mark.parametrize("command", COMMANDS, ids=COMMANDS)
def test_readme_command_runs(command, tmp_path):
    words = shlex.split(command)
    if words[0] == "make":
        done = subprocess.run(["make", "-n", *words[1:]], cwd=ROOT, capture_output=True, text=True, timeout=60)
    else:
        done = subprocess.run([str(PENDULUM), *words[1:]], cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, f"{command}\n{done.stdout[-2000:]}\n{done.stderr[-2000:]}"


def test_the_benchmark_section_is_the_rendering_of_the_committed_results():
    from bench import report

    expected = report.render_headline(json.loads(report.RESULTS.read_text()))
    assert report.current_section(TEXT) == expected, "run: .venv/bin/python -m bench.report"
