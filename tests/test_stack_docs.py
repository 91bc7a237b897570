"""docs/stacks.rst ("Use simlie in your stack"): every example on the page runs as shown.

The C section's console commands run in order in a temporary folder: ``simlie generate``
(as a user without the derive extra runs it: SymPy made unimportable, so the shipped
kernel is written), the gcc line as printed, then the program, whose output must be the
page's output block; the matrix it prints must also be simlie's ``exp`` of the 7-vector in
the C source.  The Python examples (the Dask section) run as doctests.
"""

from __future__ import annotations

import doctest
import os
import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from blocking import SITECUSTOMIZE
from stacks import require

import simlie
from simlie._cli_generate import shipped_files

PAGE = Path(__file__).resolve().parents[1] / "docs" / "stacks.rst"
BLOCK = re.compile(
    r"^\.\. code-block:: (?P<lang>\w+)\n(?:   :caption: (?P<caption>.+)\n)?\n"
    r"(?P<body>(?:(?:   .*)?\n)+)",
    re.MULTILINE,
)


def blocks() -> list[tuple[str, str | None, str]]:
    """(language, caption, text) of each code-block of the page, dedented, in order."""
    text = PAGE.read_text(encoding="utf-8")
    out = []
    for m in BLOCK.finditer(text):
        body = "".join(line[3:] + "\n" for line in m["body"].rstrip("\n").split("\n"))
        out.append((m["lang"], m["caption"], body))
    return out


def block(lang: str, caption: str | None = None) -> str:
    (text,) = [b for lg, cap, b in blocks() if lg == lang and cap == caption]
    return text


def commands() -> list[list[str]]:
    """The ``$`` lines of the page's console blocks, in order, split as a shell would."""
    return [
        shlex.split(line[2:])
        for lang, _, text in blocks()
        if lang == "console"
        for line in text.splitlines()
        if line.startswith("$ ")
    ]


def run_simlie(args: list[str], cwd: Path, shim: Path) -> subprocess.CompletedProcess[str]:
    """``simlie ARGS`` in this interpreter, SymPy unimportable (no derive extra)."""
    env = os.environ | {"PYTHONPATH": str(shim), "SIMLIE_TEST_BLOCK": "sympy"}
    return subprocess.run(
        [sys.executable, "-m", "simlie", *args],
        cwd=cwd,
        env=env,
        capture_output=True,
        text=True,
        timeout=300,
    )


def require_gcc() -> str:
    gcc = shutil.which("gcc")
    if gcc is None:
        if os.environ.get("SIMLIE_REQUIRE_STACKS") == "1":
            pytest.fail("gcc is not on PATH: the page's C example cannot run")
        pytest.skip("gcc is not on PATH: the page's C example is untested")
    return gcc


def test_the_page_has_the_examples_this_test_runs() -> None:
    langs = [(lang, cap) for lang, cap, _ in blocks()]
    assert ("c", "demo.c") in langs and ("text", "output") in langs
    assert [c[0] for c in commands()] == ["simlie", "gcc", "./demo"]
    assert ">>> " in PAGE.read_text(encoding="utf-8")


def test_the_c_example_compiles_and_prints_its_output(tmp_path: Path) -> None:
    gcc = require_gcc()
    (tmp_path / "demo.c").write_text(block("c", "demo.c"), encoding="utf-8")
    shim = tmp_path / "shim"
    shim.mkdir()
    (shim / "sitecustomize.py").write_text(SITECUSTOMIZE, encoding="utf-8")
    generate, compile_line, program = commands()

    proc = run_simlie(generate[1:], tmp_path, shim)
    assert proc.returncode == 0, proc.stderr
    assert f"shipped with simlie {simlie.__version__} (not regenerated)" in proc.stderr
    out_dir = tmp_path / generate[generate.index("--out") + 1]
    written = {p.name: p.read_text(encoding="utf-8") for p in out_dir.iterdir()}
    assert written == shipped_files("c")

    proc = subprocess.run(
        [gcc, *compile_line[1:]], cwd=tmp_path, capture_output=True, text=True, timeout=600
    )
    assert proc.returncode == 0 and proc.stderr == "", proc.stderr
    proc = subprocess.run(program, cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout == block("text", "output")


def test_the_c_example_prints_simlies_exp() -> None:
    source = block("c", "demo.c")
    found = re.search(r"const double xi\[7\] = \{([^}]*)\};", source)
    assert found is not None
    xi = np.array([float(v) for v in found[1].split(",")])
    a = simlie.exp(simlie.hat(xi))
    printed = "".join(" ".join(f"{v:10.6f}" for v in row) + "\n" for row in a)
    assert block("text", "output").startswith(printed)


def test_the_python_examples_run_as_shown() -> None:
    require("dask.array")
    text = PAGE.read_text(encoding="utf-8")
    test = doctest.DocTestParser().get_doctest(text, {}, "docs/stacks.rst", str(PAGE), 0)
    assert len(test.examples) >= 8
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    runner.run(test)
    result = runner.summarize(verbose=False)
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed"
