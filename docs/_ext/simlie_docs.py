"""Pages generated at build time from the derivations and from ``docs/accuracy.py``.

Directives (each renders data computed during the build; nothing is typed):

``.. simlie-checks:: MODULE`` (``check_sections.py``)
    Every :class:`derivations._report.Check` of ``derivations.MODULE``, one section each:
    the statement (with the paper's equation numbers), what the paper prints
    (``Check.printed``) and what was derived (``Check.latex``), the status, the
    verification and a ``[source]`` link to the module (``module_source.py``).
``.. simlie-switch-table::``, ``.. simlie-kernel-branches::``, ``.. simlie-accuracy::``
    (``result_tables.py``) the series switch points and the measured accuracy.
``.. simlie-errata::`` (``errata_page.py``)
    The errata, cited, and the noted slips of the text apart.
``.. simlie-api::`` (``api_page.py``, sections in ``api_sections.py``)
    ``simlie.__all__`` in the order users reach for it.

The data is loaded at ``builder-inited`` (``derivation_data.py``).  When the build ends,
every check must have been rendered on exactly one page, and a manifest
``_simlie/checks.json`` (keys, pages, LaTeX printed and derived) is written next to the
HTML for the tests.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path
from typing import Any

import derivation_data
import module_source
from api_page import setup_api
from check_sections import ChecksDirective
from derivation_data import CHECKS, all_checks
from errata_page import ErrataDirective
from result_tables import AccuracyDirective, KernelBranchesDirective, SwitchTableDirective
from rst_blocks import ROOT
from sphinx.application import Sphinx
from sphinx.util import logging
from tex_layout import layout

logger = logging.getLogger(__name__)


def _env_merge(app: Sphinx, env: Any, docnames: Any, other: Any) -> None:
    for key, pages in getattr(other, "simlie_rendered", {}).items():
        env.simlie_rendered.setdefault(key, []).extend(pages)


def _env_purge(app: Sphinx, env: Any, docname: str) -> None:
    rendered = getattr(env, "simlie_rendered", {})
    for key in list(rendered):
        rendered[key] = [d for d in rendered[key] if d != docname]


def _env_updated(app: Sphinx, env: Any) -> None:
    rendered = getattr(env, "simlie_rendered", {})
    for module, checks in CHECKS.items():
        for c in checks:
            pages = rendered.get(c.key, [])
            if len(pages) != 1:
                logger.warning(
                    "simlie: check %r of derivations.%s is rendered on %d pages (%s); "
                    "every check belongs on exactly one derivation page",
                    c.key,
                    module,
                    len(pages),
                    ", ".join(pages) or "none",
                )


def _manifest_entry(module: str, check: Any, page: str | None) -> dict[str, Any]:
    return {
        "module": module,
        "key": check.key,
        "status": check.status,
        "page": page,
        "source": module_source.page_name(module),
        "latex": check.latex,
        "printed": check.printed,
        # as displayed: broken over lines where it would overflow the column
        "display": {k: layout(v) for k, v in check.latex.items()},
        "printed_display": {k: layout(v) for k, v in check.printed.items()},
    }


def _build_finished(app: Sphinx, exc: BaseException | None) -> None:
    if exc is not None or app.builder.format != "html":
        return
    from derivations.errata import collect, noted

    rendered = getattr(app.env, "simlie_rendered", {})
    manifest = {
        "checks": [
            _manifest_entry(module, c, rendered.get(c.key, [None])[0])
            for module, checks in CHECKS.items()
            for c in checks
        ],
        "errata": [e.key for e in collect(all_checks())],
        "noted": [n.key for n in noted(all_checks())],
        "accuracy_figure": derivation_data.ACCURACY["figure"]["file"],
    }
    dest = Path(app.outdir) / "_simlie"
    dest.mkdir(exist_ok=True)
    (dest / "checks.json").write_text(json.dumps(manifest, indent=1))


def setup(app: Sphinx) -> dict[str, Any]:
    for path in (str(ROOT), str(ROOT / "tests")):
        if path not in sys.path:
            sys.path.insert(0, path)
    app.add_directive("simlie-checks", ChecksDirective)
    app.add_directive("simlie-switch-table", SwitchTableDirective)
    app.add_directive("simlie-kernel-branches", KernelBranchesDirective)
    app.add_directive("simlie-errata", ErrataDirective)
    app.add_directive("simlie-accuracy", AccuracyDirective)
    setup_api(app)
    app.connect("builder-inited", derivation_data.load)
    app.connect("html-collect-pages", module_source.collect_pages)
    app.connect("env-purge-doc", _env_purge)
    app.connect("env-merge-info", _env_merge)
    app.connect("env-updated", _env_updated)
    app.connect("build-finished", _build_finished)
    return {"parallel_read_safe": False, "parallel_write_safe": True}
