"""The derivation modules' source, as pages of the site (``_modules/derivations/NAME``).

Each check's section links to the line that builds it (``[source]``): the site is read
offline, so the code is shown on the site itself, highlighted with numbered lines (the
role of ``sphinx.ext.viewcode``, which only collects modules that autodoc documents; the
derivations are not part of the API).  A check is built where its key is written (often
in the module the page names, sometimes in a module it imports: ``branch_rule`` for
``paper_claims``); a key composed at run time (``f"series-{name}"``) links to its
module's ``checks()``.
"""

from __future__ import annotations

import re
from collections.abc import Iterator
from functools import cache
from typing import Any

from rst_blocks import ROOT
from sphinx.application import Sphinx

SOURCE = ROOT / "derivations"


def page_name(module: str) -> str:
    """The page of ``derivations/MODULE.py``, a docname without ``.html``."""
    return f"_modules/derivations/{module}"


def modules() -> list[str]:
    """The derivation modules shown: every ``derivations/*.py``."""
    return sorted(p.stem for p in SOURCE.glob("*.py"))


@cache
def _source(module: str) -> list[str]:
    return (SOURCE / f"{module}.py").read_text(encoding="utf-8").splitlines()


def _first(module: str, pattern: re.Pattern[str]) -> int | None:
    return next((i for i, line in enumerate(_source(module), 1) if pattern.search(line)), None)


def locate(module: str, key: str) -> tuple[str, int]:
    """(module, line) where the check ``key`` of ``derivations.MODULE`` is written: the
    module itself first, then the others; else the line of MODULE's ``def checks``."""
    quoted = re.compile(rf"[\"']{re.escape(key)}[\"']")
    for name in [module, *(m for m in modules() if m != module)]:
        line = _first(name, quoted)
        if line is not None:
            return name, line
    return module, _first(module, re.compile(r"^def checks\(")) or 1


def _page(app: Sphinx, module: str) -> tuple[str, dict[str, Any], str]:
    code = "\n".join(_source(module)) + "\n"
    # lineanchors: each line is an anchor "line-N" that the check sections link to.
    body = app.builder.highlighter.highlight_block(  # type: ignore[attr-defined]
        code, "python", linenos="inline", lineanchors="line"
    )
    title = f"derivations/{module}.py"
    context = {"title": title, "body": f"<h1>Source of <code>{title}</code></h1>\n{body}"}
    return page_name(module), context, "page.html"


def collect_pages(app: Sphinx) -> Iterator[tuple[str, dict[str, Any], str]]:
    """``html-collect-pages``: one page per derivation module."""
    for module in modules():
        yield _page(app, module)
