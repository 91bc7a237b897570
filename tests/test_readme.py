"""The README's example runs as printed."""

from __future__ import annotations

import re
from pathlib import Path

README = Path(__file__).resolve().parent.parent / "README.md"


def test_readme_example_runs() -> None:
    blocks = re.findall(r"```python\n(.*?)```", README.read_text(), re.S)
    assert blocks, "README has no python example"
    namespace: dict[str, object] = {}
    exec(compile(blocks[0], str(README), "exec"), namespace)
    assert namespace["frames"].shape == (101, 4, 4)  # type: ignore[attr-defined]


def test_readme_headline_is_the_committed_results() -> None:
    """The accuracy and speed figures in the README are rendered from
    benchmarks/results/*.json (benchmarks/headline.py), never typed."""
    import importlib.util

    path = README.parent / "benchmarks" / "headline.py"
    spec = importlib.util.spec_from_file_location("headline", path)
    assert spec and spec.loader
    headline = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(headline)
    _, block, _ = headline._split(README.read_text(encoding="utf-8"))
    assert block == headline.render(), "README headline is stale: python benchmarks/headline.py"
    assert "| exp |" in block and "| log |" in block and "Measured on" in block
