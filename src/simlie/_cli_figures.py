"""The figure scripts ``simlie figures`` runs: found, selected, run one process each.

The scripts are ``paper_figures/plot_*.py`` of the repository, installed with simlie as
``simlie._figures``; each runs in its own Python process with matplotlib's Agg backend and
writes its PNG files to the output folder.  Internal: ``__all__`` is the interface of
:mod:`simlie.cli` and of the tests.
"""

from __future__ import annotations

import importlib.util
import os
import subprocess
import sys
import time
from collections.abc import Sequence
from pathlib import Path

from simlie._cli_exits import CLIError

__all__ = [
    "figures_dir",
    "run_scripts",
    "select_scripts",
]


def figures_dir() -> Path:
    """The installed figure scripts: ``paper_figures/`` of the repository, shipped in the
    wheel as ``simlie._figures``."""
    spec = importlib.util.find_spec("simlie._figures")
    if spec is None or spec.origin is None:
        raise CLIError("the figure scripts (simlie._figures) are not installed: reinstall simlie")
    return Path(spec.origin).parent


def select_scripts(directory: Path, names: Sequence[str]) -> list[Path]:
    """The ``plot_*.py`` scripts of ``directory``, sorted; only those ``names`` names
    (``plot_x`` or ``plot_x.py``) if any are given, each of which must exist."""
    if not directory.is_dir():
        raise CLIError(f"{directory}: no such directory")
    scripts = sorted(directory.glob("plot_*.py"))
    if names:
        wanted = set(names)
        scripts = [s for s in scripts if s.stem in wanted or s.name in wanted]
        found = {s.stem for s in scripts} | {s.name for s in scripts}
        missing = sorted(wanted - found)
        if missing:
            raise CLIError(f"{directory}: no figure script {', '.join(missing)}")
    if not scripts:
        raise CLIError(f"{directory}: no plot_*.py scripts to run")
    return scripts


def run_scripts(scripts: Sequence[Path], out: Path) -> list[str]:
    """Run each script with ``--out out`` (one line each on stdout); the names that failed."""
    env = {**os.environ, "MPLBACKEND": "Agg"}
    failed = []
    for script in scripts:
        t0 = time.perf_counter()
        proc = subprocess.run(
            [sys.executable, str(script), "--out", str(out)], env=env, check=False
        )
        status = "ok" if proc.returncode == 0 else f"FAILED (exit {proc.returncode})"
        print(f"{status:8s} {script.name} ({time.perf_counter() - t0:.1f} s)")
        if proc.returncode != 0:
            failed.append(script.name)
    return failed
