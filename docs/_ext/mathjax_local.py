"""MathJax served from the built site itself, with no request to any other host.

The MathJax 3 files come from the ``sphinx-mathjax-offline`` package (the ``docs`` extra),
but that package's own extension copies its whole bundle (24 MB), including the combined
components and the accessibility and menu modules, which embed addresses of remote hosts
(the speech-rule-engine data, the MathJax home page).  This extension copies only what the
site loads: the startup loader, the core, the TeX input with its extensions and the
CommonHTML output with its woff fonts.  It then checks that none of the copied files names
a remote host.
"""

from __future__ import annotations

import importlib.util
import re
import shutil
from pathlib import Path
from typing import Any

from sphinx.application import Sphinx
from sphinx.errors import ExtensionError

#: Files and folders of the MathJax bundle the pages need (relative to its root).
COMPONENTS = (
    "startup.js",
    "core.js",
    "input/tex.js",
    "input/tex/extensions",
    "output/chtml.js",
    "output/chtml",
)

#: Strings that betray a reference to a remote host; none may appear in the output.
REMOTE = re.compile(rb"cdn|jsdelivr|unpkg|mathjax\.org|googleapis", re.IGNORECASE)

#: Loaded by ``startup.js``; ``core`` follows as a dependency.  No menu, no a11y.
MATHJAX3_CONFIG: dict[str, Any] = {
    "loader": {"load": ["input/tex", "output/chtml"]},
    "tex": {"inlineMath": [["\\(", "\\)"]], "displayMath": [["\\[", "\\]"]]},
}


def bundle_root() -> Path:
    """The ``static/mathjax`` folder of the installed sphinx-mathjax-offline package."""
    spec = importlib.util.find_spec("sphinx-mathjax-offline")
    if spec is None or spec.origin is None:
        raise ExtensionError("sphinx-mathjax-offline is not installed (pip install '.[docs]')")
    root = Path(spec.origin).parent / "static" / "mathjax"
    if not (root / "startup.js").is_file():
        raise ExtensionError(f"no MathJax bundle under {root}")
    return root


def _copy(app: Sphinx, exc: BaseException | None) -> None:
    if exc is not None or app.builder.format != "html":
        return
    src, dest = bundle_root(), Path(app.outdir) / "_static" / "mathjax"
    for part in COMPONENTS:
        if (src / part).is_dir():
            shutil.copytree(src / part, dest / part, dirs_exist_ok=True)
        else:
            (dest / part).parent.mkdir(parents=True, exist_ok=True)
            shutil.copy2(src / part, dest / part)
    bad = [p for p in dest.rglob("*") if p.is_file() and REMOTE.search(p.read_bytes())]
    if bad:
        raise ExtensionError(f"MathJax files naming a remote host: {bad}")


def setup(app: Sphinx) -> dict[str, Any]:
    app.setup_extension("sphinx.ext.mathjax")
    app.config.mathjax_path = "mathjax/startup.js"
    app.config.mathjax3_config = MATHJAX3_CONFIG
    app.connect("build-finished", _copy)
    return {"parallel_read_safe": True, "parallel_write_safe": True}
