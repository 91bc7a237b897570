"""The committed kernels are exactly what the derivations generate (SymForce habit)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from derivations import generate

ROOT = Path(__file__).resolve().parent.parent


def test_generated_code_is_up_to_date() -> None:
    diff = generate.diff_against()
    assert not diff, f"src/simlie/_generated is stale; run `{generate.REGENERATE}`:\n{diff}"


def test_generate_check_entry_point(tmp_path: Path) -> None:
    # The command-line entry point agrees (exit 0) and writes nothing in --check mode.
    before = {p: p.read_text() for p in generate.OUT_DIR.glob("*.py")}
    proc = subprocess.run(
        [sys.executable, "-m", "derivations.generate", "--check"],
        cwd=ROOT,
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert before == {p: p.read_text() for p in generate.OUT_DIR.glob("*.py")}


def test_stale_file_is_reported(tmp_path: Path) -> None:
    # A hand edit must be caught, with a diff naming the file.
    for name, text in generate.render_all().items():
        (tmp_path / name).parent.mkdir(parents=True, exist_ok=True)
        (tmp_path / name).write_text(text)
    target = tmp_path / "sim3.py"
    target.write_text(target.read_text().replace("numpy.expm1", "numpy.exp", 1))
    diff = generate.diff_against(tmp_path)
    assert "regenerated/sim3.py" in diff and "numpy.expm1" in diff
