"""The derivation modules' source, as pages of the site (``_modules/derivations/NAME``).

Each check's section links to the line of its module that builds it (``[source]``): the
site is read offline, so the code is shown on the site itself, highlighted with numbered
lines (the role of ``sphinx.ext.viewcode``, which only collects modules that autodoc
documents; the derivations are not part of the API).
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from functools import cache
from typing import Any

from derivation_data import CHECKS
from rst_blocks import ROOT
from sphinx.application import Sphinx


def page_name(module: str) -> str:
    """The page of ``derivations/MODULE.py``, a docname without ``.html``."""
    return f"_modules/derivations/{module}"


@cache
def _source(module: str) -> list[str]:
    return (ROOT / "derivations" / f"{module}.py").read_text(encoding="utf-8").splitlines()


def line_of(module: str, key: str) -> int:
    """The line that names the check ``key`` in its module (its ``Check(...)``), or 1."""
    quoted = re.compile(rf"[\"']{re.escape(key)}[\"']")
    return next((i for i, line in enumerate(_source(module), 1) if quoted.search(line)), 1)


def _page(app: Sphinx, module: str) -> tuple[str, dict[str, Any], str]:
    code = "\n".join(_source(module)) + "\n"
    # lineanchors: each line is an anchor "line-N" that the check sections link to.
    body = app.builder.highlighter.highlight_block(  # type: ignore[attr-defined]
        code, "python", linenos="inline", lineanchors="line", anchorlinenos=True
    )
    title = f"derivations/{module}.py"
    context = {"title": title, "body": f"<h1>Source of <code>{title}</code></h1>\n{body}"}
    return page_name(module), context, "page.html"


def collect_pages(app: Sphinx) -> Iterator[tuple[str, dict[str, Any], str]]:
    """``html-collect-pages``: one page per derivation module that has checks."""
    for module in CHECKS:
        yield _page(app, module)
