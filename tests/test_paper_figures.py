"""Each ``paper_figures/plot_*.py`` runs alone and writes its PNGs; the output is deterministic.

One subprocess per script (as ``simlie figures`` runs them), with ``--out`` a temporary
folder; about 2 s each.  Determinism is checked on the cheapest script by two runs.
"""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("matplotlib")

ROOT = Path(__file__).resolve().parents[1]
FIGURES = ROOT / "paper_figures"
#: The PNGs each script writes (its ``figures()`` keys).
EXPECTED = {
    "plot_fig1_torus.py": ["fig1_torus.png"],
    "plot_fig2_earth.py": ["fig2_earth.png"],
    "plot_fig3_earth_sequence.py": ["fig3_earth_sequence.png"],
    "plot_branch_choice.py": ["branch_choice.png"],
    "plot_junction.py": ["junction.png"],
}


def _run(script: str, out: Path) -> None:
    env = {**os.environ, "MPLBACKEND": "Agg"}
    cmd = [sys.executable, str(FIGURES / script), "--out", str(out)]
    proc = subprocess.run(cmd, capture_output=True, text=True, timeout=120, cwd=ROOT, env=env)
    assert proc.returncode == 0, f"{script} failed:\n{proc.stdout}\n{proc.stderr}"
    assert "Warning" not in proc.stderr, proc.stderr


def test_every_script_is_listed() -> None:
    assert sorted(p.name for p in FIGURES.glob("plot_*.py")) == sorted(EXPECTED)


@pytest.mark.parametrize("script", sorted(EXPECTED))
def test_script_runs_alone_and_writes_png(script: str, tmp_path: Path) -> None:
    _run(script, tmp_path)
    written = sorted(p.name for p in tmp_path.iterdir())
    assert written == sorted(EXPECTED[script])
    for name in written:
        data = (tmp_path / name).read_bytes()
        assert data.startswith(b"\x89PNG\r\n\x1a\n") and len(data) > 10_000, name


def test_scripts_are_deterministic(tmp_path: Path) -> None:
    script = "plot_fig2_earth.py"
    _run(script, tmp_path / "a")
    _run(script, tmp_path / "b")
    for name in EXPECTED[script]:
        first, second = ((tmp_path / d / name).read_bytes() for d in "ab")
        assert first == second, f"{name}: two runs differ"
