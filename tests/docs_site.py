"""The Sphinx site built once per test process, as ``make docs`` builds it.

``tests/test_docs.py`` and ``tests/test_docs_browser.py`` both need the built site; they
share one xdist group (``derivations-then-docs``), so they run in one process, and the
first to ask builds it (~2 min) into the session's temporary folder.
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"

_BUILT: dict[str, Path] = {}


def built_site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The HTML folder of the site (built on the first call of the process)."""
    if "html" not in _BUILT:
        out = tmp_path_factory.mktemp("docs")
        cmd = [sys.executable, "-m", "sphinx", "-W", "-n", "--keep-going", "-E", "-b", "html"]
        cmd += ["-d", str(out / "doctrees"), str(DOCS), str(out / "html")]
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=900, cwd=ROOT)
        assert proc.returncode == 0, f"sphinx-build failed:\n{proc.stdout[-4000:]}\n{proc.stderr}"
        _BUILT["html"] = out / "html"
    return _BUILT["html"]
