"""The errata page (``.. simlie-errata::``).

``derivations.errata.collect()``: one section per erratum, cited (severity, where, the
paper's words quoted, the correction), with its evidence table and the check that shows
it; then ``derivations.errata.noted()``: the slips of the text, apart (not checks).
"""

from __future__ import annotations

import re
from typing import Any

from derivation_data import all_checks, module_of
from docutils import nodes
from rst_blocks import GeneratedDirective, math_block, rst_escape, table
from tex_layout import layout


def citation_lines(cite: Any, mark: str, kind: str) -> list[str]:
    """Severity, where, the paper's words quoted, the correction (words and formula)."""
    from derivations.errata import SEVERITIES, TITLES

    title = rst_escape(TITLES[cite.key])
    where = cite.section + (f"; {cite.equation}" if cite.equation else "")
    lines = [title, mark * len(title), ""]
    lines += [
        f":Key: ``{cite.key}``{kind}",
        f":Severity: **{cite.severity}** ({SEVERITIES[cite.severity]})",
        f":Where: {where}",
        "",
        "The paper:",
        "",
    ]
    for quote in cite.quotes:
        lines += [f"   “{quote}”", ""]
    lines += [f"**Correction.** {cite.correction}", ""]
    if cite.formula:
        lines += math_block(layout(cite.formula))
    if cite.reconstruction:
        lines += [".. note::", "", f"   **Reconstruction.** {cite.reconstruction}", ""]
    return lines


#: A cell that is a complex number or a vector of numbers: set as math, so that it does not
#: wrap inside its table cell.
_NUMERIC_CELL = re.compile(r"\(?-?\d[\d.e+-]*( [+-] [\d.e+-]+i)?(, -?[\d.e+-]+)*\)?")


def evidence_lines(evidence: Any) -> list[str]:
    """The figures computed in this build that show an erratum, as a table."""
    header, rows = evidence
    cells = [[f":math:`{c}`" if _NUMERIC_CELL.fullmatch(c) else c for c in r] for r in rows]
    return ["**Evidence** (computed in this build):", "", *table(header, cells)]


def carriers(checks: list[Any]) -> dict[str, Any]:
    """Erratum or slip key -> the first check that records it."""
    out: dict[str, Any] = {}
    for c in checks:
        if c.status == "erratum" and c.erratum is not None:
            out.setdefault(c.erratum.key, c)
        if c.status == "noted" and c.note is not None:
            out.setdefault(c.note.key, c)
    return out


def shown_by(check: Any, verb: str) -> list[str]:
    """The sentence linking an erratum or slip to its check's section."""
    return [
        f"{verb} check :ref:`{check.key} <check-{check.key}>` of "
        f"``derivations/{module_of(check)}.py``.",
        "",
    ]


def slips_head(count: int) -> list[str]:
    head = "Noted slips of the text (not checks)"
    return [
        ".. _noted-slips:",
        "",
        head,
        "-" * len(head),
        "",
        f"{count} slips, read by eye against another place of the paper: nothing in "
        "them can fail, so the report lists them apart and does not count them as checks.",
        "",
    ]


class ErrataDirective(GeneratedDirective):
    def run(self) -> list[nodes.Node]:
        from derivations.errata import citation, collect, evidence_tables, noted

        self.depend_on_derivations()
        checks = all_checks()
        errata, slips = collect(checks), noted(checks)
        evidence = evidence_tables()
        carrier = carriers(checks)
        try:
            cites = {k: citation(k) for k in [*(e.key for e in errata), *(n.key for n in slips)]}
        except KeyError as exc:
            raise self.error(str(exc)) from exc
        lines = [f"{len(errata)} errata, found by the derivations in this build.", ""]
        for e in errata:
            lines += [f".. _erratum-{e.key}:", "", *citation_lines(cites[e.key], "-", "")]
            if e.key in evidence:
                lines += evidence_lines(evidence[e.key])
            lines += shown_by(carrier[e.key], "Shown by the")
        lines += slips_head(len(slips))
        for n in slips:
            lines += [f".. _noted-{n.key}:", "", *citation_lines(cites[n.key], "~", " (noted)")]
            lines += shown_by(carrier[n.key], "Recorded by the")
        return self.parse_lines(lines)
