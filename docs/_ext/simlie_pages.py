"""The equation index and the benchmarks page, generated at build time.

Directives (nothing in them is typed: they render the derivations' checks and the
committed benchmark results):

``.. simlie-equation-index::``
    Every numbered equation, proposition and theorem of the paper
    (``paper_numbering.py``), the checks that name it in their title (or, for an erratum or
    a noted slip, in its location), their verdicts and links to them.  An item no check
    names is listed as *not checked*.  A manifest ``_simlie/equations.json`` is written
    next to the HTML for the tests.
``.. simlie-benchmarks::`` (``benchmark_tables.py``)
    The tables of ``benchmarks/results/*.json`` with the machine each was measured on.

The checks are those ``derivation_data.py`` loaded at ``builder-inited``.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

from benchmark_tables import BenchmarksDirective
from derivation_data import CHECKS
from docutils import nodes
from paper_numbering import ALIASES, EQUATIONS, STATEMENTS, Numbered
from rst_blocks import GeneratedDirective, table
from sphinx.application import Sphinx

#: "(20)" or a range "(34)-(38)", not a function's argument such as "SIM(2)" or "x^(2)".
_EQ = re.compile(r"(?<![\w^)])\((\d{1,2})\)(?:\s*[-–]\s*\((\d{1,2})\))?")
_STATEMENT = re.compile(
    r"\b(" + "|".join(re.escape(a) for names in ALIASES.values() for a in names) + r")\s*(\d\.\d)"
)
#: The order verdicts are listed in: what a paper reader must see first.
_VERDICTS = ("erratum", "verified", "derived", "noted")


def references(text: str) -> set[str]:
    """The labels of the paper's numbered items that ``text`` names ("Eq. (20)", ...)."""
    found = set()
    for m in _EQ.finditer(text):
        first = int(m.group(1))
        last = int(m.group(2) or first)
        found |= {f"Eq. ({k})" for k in range(first, last + 1)}
    for m in _STATEMENT.finditer(text):
        kind = next(k for k, names in ALIASES.items() if m.group(1) in names)
        found.add(f"{kind} {m.group(2)}")
    return found


def check_text(check: Any) -> str:
    """Where a check says what it is about: its title, and its erratum's or slip's location."""
    parts = [check.title]
    for record in (check.erratum, check.note):
        if record is not None:
            parts.append(record.location)
    return "\n".join(parts)


def index_rows() -> list[tuple[Numbered, list[str], list[Any]]]:
    """(item, verdicts, checks) for every numbered item of the paper."""
    checks = [c for cs in CHECKS.values() for c in cs]
    named = [(c, references(check_text(c))) for c in checks]
    rows = []
    for item in (*EQUATIONS, *STATEMENTS):
        mine = [c for c, refs in named if item.label in refs]
        verdicts = [v for v in _VERDICTS if any(c.status == v for c in mine)]
        rows.append((item, verdicts, mine))
    return rows


def _verdict_cell(verdicts: list[str]) -> str:
    return ", ".join(f"**{v}**" for v in verdicts) if verdicts else "not checked"


def _checks_cell(checks: list[Any]) -> str:
    links = []
    for c in checks:
        link = f":ref:`{c.key} <check-{c.key}>`"
        if c.erratum is not None:
            link += f" (:ref:`erratum <erratum-{c.erratum.key}>`)"
        links.append(link)
    return ", ".join(links) or "--"


def _pages_cell(checks: list[Any]) -> str:
    keys = list(dict.fromkeys(c.key for c in checks))
    return ", ".join(f":simlie-page:`{k}`" for k in keys) or "--"


class CheckPage(nodes.Inline, nodes.TextElement):
    """Where the page of a check goes (the page is known once every page is read)."""


def _page_role(
    name: str,
    rawtext: str,
    text: str,
    lineno: int,
    inliner: Any,
    options: Any = None,
    content: Any = None,
) -> tuple[list[nodes.Node], list[Any]]:
    """``:simlie-page:`KEY```: a link to the derivation page showing check KEY."""
    return [CheckPage(rawtext, "", key=text)], []


def _resolve_pages(app: Sphinx, doctree: nodes.document, docname: str) -> None:
    """``doctree-resolved``: each :class:`CheckPage` becomes a link to its page, by title;
    the links to one page in a cell are merged (a row's checks often share a page)."""
    rendered = getattr(app.env, "simlie_rendered", {})
    for node in list(doctree.findall(CheckPage)):
        pages = rendered.get(node["key"], [])
        if not pages:
            node.replace_self(nodes.Text("--"))
            continue
        title = app.env.titles[pages[0]].astext()
        uri = app.builder.get_relative_uri(docname, pages[0])
        node.replace_self(nodes.reference("", title, refuri=uri, internal=True))
    for para in doctree.findall(nodes.paragraph):
        _merge_repeated_links(para)


def _merge_repeated_links(para: nodes.paragraph) -> None:
    """Drop a link (and its separator) that repeats an earlier one in the same paragraph."""
    seen: set[str] = set()
    for ref in [r for r in para.children if isinstance(r, nodes.reference)]:
        uri = ref.get("refuri", "")
        if uri not in seen:
            seen.add(uri)
            continue
        prev = ref.previous_sibling()
        if isinstance(prev, nodes.Text) and prev.astext() == ", ":
            para.remove(prev)
        para.remove(ref)


class EquationIndexDirective(GeneratedDirective):
    def run(self) -> list[nodes.Node]:
        self.depend_on_derivations()
        rows = index_rows()
        body = []
        for item, verdicts, checks in rows:
            where = item.section + (f", {item.part_of}" if item.part_of else "")
            body.append(
                [
                    item.label,
                    f"{item.what} (Sec. {where})",
                    _verdict_cell(verdicts),
                    _pages_cell(checks),
                    _checks_cell(checks),
                ]
            )
        checked = sum(1 for _, v, _ in rows if v)
        lines = [
            f"{checked} of the paper's {len(rows)} numbered equations, propositions and "
            "theorems are named by a check; the others are listed as *not checked* (most "
            "are definitions, or steps of a proof whose result is checked).  Each check "
            "links to its section on a derivation page; an erratum also to the errata page.",
            "",
            *table(
                ["paper", "states (section)", "verdict", "page", "checks"],
                body,
                "10 34 12 22 22",
            ),
        ]
        return self.parse_lines(lines)


def _build_finished(app: Sphinx, exc: BaseException | None) -> None:
    if exc is not None or app.builder.format != "html":
        return
    rows = [
        {"label": item.label, "verdicts": verdicts, "checks": [c.key for c in checks]}
        for item, verdicts, checks in index_rows()
    ]
    dest = Path(app.outdir) / "_simlie"
    dest.mkdir(exist_ok=True)
    (dest / "equations.json").write_text(json.dumps({"rows": rows}, indent=1))


def setup(app: Sphinx) -> dict[str, Any]:
    app.add_directive("simlie-equation-index", EquationIndexDirective)
    app.add_directive("simlie-benchmarks", BenchmarksDirective)
    app.add_role("simlie-page", _page_role)
    app.add_node(CheckPage)
    app.connect("doctree-resolved", _resolve_pages)
    app.connect("build-finished", _build_finished)
    return {"parallel_read_safe": False, "parallel_write_safe": True}
