"""The README's Python examples run as written (each block in a fresh namespace)."""

import re
from pathlib import Path

import pytest

README = Path(__file__).resolve().parent.parent / "README.md"
BLOCKS = re.findall(r"```python\n(.*?)```", README.read_text(), flags=re.DOTALL)


def test_the_readme_has_python_examples():
    assert len(BLOCKS) >= 4


@pytest.mark.slow
@pytest.mark.parametrize("code", BLOCKS, ids=[f"block{i}" for i in range(len(BLOCKS))])
def test_readme_python_block_runs(code, tmp_path, tmp_path_factory, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("PENDULUM_CACHE_DIR", str(tmp_path_factory.getbasetemp() / "pendulum-cache"))
    exec(compile(code, str(README), "exec"), {"__name__": "readme"})


def test_the_benchmark_section_is_the_rendering_of_the_committed_results():
    import json

    from bench import report

    expected = report.render(json.loads(report.RESULTS.read_text()))
    assert report.current_section(README.read_text()) == expected, "run: .venv/bin/python -m bench.report"
