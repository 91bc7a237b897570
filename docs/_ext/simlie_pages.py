"""The landing page's equation index and the benchmarks page, generated at build time.

Directives (nothing in them is typed: they render the derivations' checks and the
committed benchmark results):

``.. simlie-equation-index::``
    Every numbered equation, proposition and theorem of the paper
    (``paper_numbering.py``), the checks that name it in their title (or, for an erratum or
    a noted slip, in its location), their verdicts and links to them.  An item no check
    names is listed as *not checked*.  A manifest ``_simlie/equations.json`` is written
    next to the HTML for the tests.
``.. simlie-benchmarks::``
    The tables of ``benchmarks/results/*.json`` with the machine each was measured on.

The checks are those ``derivation_data.py`` loaded at ``builder-inited``.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import Any

from derivation_data import CHECKS
from docutils import nodes
from paper_numbering import ALIASES, EQUATIONS, STATEMENTS, Numbered
from rst_blocks import ROOT, GeneratedDirective, rst_escape, table
from sphinx.application import Sphinx

RESULTS = ROOT / "benchmarks" / "results"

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


class EquationIndexDirective(GeneratedDirective):
    def run(self) -> list[nodes.Node]:
        self.depend_on_derivations()
        rows = index_rows()
        body = []
        for item, verdicts, checks in rows:
            where = item.section + (f", {item.part_of}" if item.part_of else "")
            body.append(
                [item.label, where, item.what, _verdict_cell(verdicts), _checks_cell(checks)]
            )
        checked = sum(1 for _, v, _ in rows if v)
        lines = [
            f"{checked} of the paper's {len(rows)} numbered equations, propositions and "
            "theorems are named by a check; the others are listed as *not checked* (most "
            "are definitions, or steps of a proof whose result is checked).  Each check "
            "links to its section on a derivation page; an erratum also to the errata page.",
            "",
            *table(
                ["paper", "section", "states", "verdict", "checks"],
                body,
                "10 12 38 14 26",
            ),
        ]
        return self.parse_lines(lines)


# --- benchmarks --------------------------------------------------------------------------


def _load(name: str) -> dict[str, Any]:
    data: dict[str, Any] = json.loads((RESULTS / name).read_text())
    return data


def _machine(info: dict[str, Any]) -> str:
    load = ", ".join(f"{x:g}" for x in info["load_average"])
    end = info.get("load_average_end")
    tail = f", {', '.join(f'{x:g}' for x in end)} at the end" if end else ""
    return (
        f"Measured on {info['date']}: {rst_escape(info['cpu'])}, {info['cores']} cores, "
        f"load average {load} at the start{tail}; Python {info['python']}, "
        f"NumPy {info['numpy']}."
    )


def _num(x: float | None, fmt: str) -> str:
    if x is None:
        return "--"
    if x != x or x in (float("inf"), float("-inf")):
        return "inf (raised or overflowed)" if x > 0 else str(x)
    return format(x, fmt)


def _count(n: int) -> str:
    """A batch or keyframe count: a power of ten as one."""
    k = len(str(n)) - 1
    return f":math:`10^{{{k}}}`" if n == 10**k and k > 1 else str(n)


def _section(title: str, file: str) -> list[str]:
    return [title, "-" * len(title), "", f"From ``benchmarks/results/{file}``.", ""]


def _sim3() -> list[str]:
    res = _load("sim3.json")
    rows = []
    for r in res["rows"]:
        rows.append(
            [
                r["op"],
                _count(r["batch"]),
                _num(r["simlie_ns"], ".0f"),
                _num(r["simlie_ns"] / r["baseline_ns"], ".2f"),
                _num(r["simlie_ns"] / r["baseline_in_passes_ns"], ".2f"),
                _num(r.get("simlie_c_backend_ns"), ".0f"),
            ]
        )
    header = [
        "op",
        "batch",
        "simlie ns/element",
        "/ printed formulas",
        "/ printed, same passes",
        "C backend ns/element",
    ]
    return [
        *_section("exp and log of SIM(3)", "sim3.json"),
        "``benchmarks/bench_sim3.py``: per-element time, best of "
        f"{res['repeat']}, against the paper's printed formulas ((15), (20), the log of "
        "Section VI) in plain NumPy on the same inputs in the same process (a ratio below 1: "
        f"simlie faster; *same passes*: the baseline run in simlie's passes of "
        f"{res['chunk']} elements).",
        "",
        *table(header, rows),
        _machine(res["machine"]),
        "",
    ]


#: The speed and memory targets of issue 16 for the ``"c2"`` fit, against SciPy's
#: RotationSpline: a requirement, read against the measurements below.
FIT_TARGETS = {"c2": (1e4, 1.0), "c2/C": (0.0, 1.0)}  # method: (from m, ratio at most)
PEAK_TARGET = 8.0  # peak fit memory / keyframe bytes at 10^5 keyframes


def _interpolate() -> list[str]:
    res = _load("interpolate.json")
    rows = []
    for r in res["rows"]:
        rows.append(
            [
                _count(r["m"]),
                f"``{r['method']}``",
                str(r["iterations"]),
                _num(r["fit_s"], ".3g"),
                _num(r["fit_s"] / r["fit_scipy_s"], ".2f"),
                _num(r["eval_s"] / r["eval_scipy_s"], ".2f"),
                _num(r.get("fit_peak_over_keyframe_bytes"), ".1f"),
            ]
        )
    header = [
        "keyframes m",
        "method",
        "iterations",
        "fit s",
        "fit / RotationSpline",
        "evaluation / RotationSpline",
        "fit peak memory / keyframe bytes",
    ]
    lines = [
        *_section("Spline fit and evaluation", "interpolate.json"),
        ":class:`simlie.SimSpline` against SciPy's ``RotationSpline`` fitted to the rotation "
        "part of the same keyframes (``benchmarks/bench_interpolate.py``): the two timed in "
        f"alternation in one process, each warm, best of {res['repeat']}; evaluation of "
        f"{_count(res['samples'])} samples; ``c2/C`` is ``c2`` with the C backend "
        "(:func:`simlie.backend.set_backend`).  A ratio below 1: simlie faster.",
        "",
        *table(header, rows),
        _machine(res["machine"]),
        "",
        *_targets(res["rows"]),
        "Where the ``c2`` fit's time goes: it factors the rotation system at every Newton "
        "iteration (the iterations column), solves the translation system with two "
        "refinement steps, and checks its own result before returning it (the generic "
        r":math:`J_r` at every segment, the left limits and their rounding scales).",
        "",
    ]
    conv = res.get("convergence")
    if conv:
        lines += [
            f"Convergence: on {conv['cases']} random cases of the issue-16 domain (relative "
            r"rotations up to :math:`\pi - 10^{-3}`, log-scale steps up to 50, knot spacing "
            "ratios up to :math:`10^3`, 1 to 40 segments) the ``c2`` fit returned a spline, "
            f"having passed its own check, in {conv['simlie_c2_fitted']}; SciPy's "
            f"``RotationSpline`` on the rotation parts converged in "
            f"{conv['scipy_rotation_spline_converged']} (the rest stop at its iteration cap "
            "without saying so, or raise).",
            "",
        ]
    return lines


def _targets(rows: list[dict[str, Any]]) -> list[str]:
    """Each issue-16 target, met or not, with the measured figures it is read against."""
    out = []
    for method, (m_from, bound) in FIT_TARGETS.items():
        mine = [r for r in rows if r["method"] == method and r["m"] >= m_from]
        if not mine:
            continue
        ratios = [r["fit_s"] / r["fit_scipy_s"] for r in mine]
        verdict = "met" if max(ratios) <= bound else "not met"
        sizes = ", ".join(f"{_count(r['m'])}: {x:.2f}" for r, x in zip(mine, ratios, strict=True))
        where = f"from {_count(int(m_from))} keyframes" if m_from else "at every size"
        out.append(
            f"* ``{method}`` fit at most {bound:g} x RotationSpline's time {where}: "
            f"**{verdict}** ({sizes})."
        )
    peaks = [
        r["fit_peak_over_keyframe_bytes"]
        for r in rows
        if r["method"].startswith("c2") and r.get("fit_peak_over_keyframe_bytes") is not None
    ]
    if peaks:
        verdict = "met" if max(peaks) <= PEAK_TARGET else "not met"
        out.append(
            f"* ``c2`` fit peak memory at most {PEAK_TARGET:g} x the keyframes' bytes at "
            f":math:`10^5` keyframes: **{verdict}** (measured {max(peaks):.1f})."
        )
    return ["Against the targets of issue 16:", "", *out, ""] if out else []


def _simn() -> list[str]:
    res = _load("simn.json")
    rows = [
        [
            str(r["n"]),
            _count(r["batch"]),
            _num(r["new_us_per_element"], ".1f"),
            _num(r["old_us_per_element"], ".1f"),
            _num(r["old_over_new"], ".2f"),
            _num(r["schur_us_per_element"], ".1f"),
            _num(r["max_abs_difference"], ".2g"),
        ]
        for r in res["rows"]
    ]
    header = [
        "n",
        "batch",
        "µs/element",
        f"at {res['baseline']} µs/element",
        "speed-up",
        "of which Schur form µs",
        "largest difference",
    ]
    return [
        *_section("The log of SIM(n), n ≥ 4", "simn.json"),
        f"``benchmarks/bench_simn.py``: :func:`simlie.log` for :math:`n \\ge 4` against the "
        f"same function at commit ``{res['baseline']}``, best of {res['repeat']}.",
        "",
        *table(header, rows),
        _machine(res["machine"]),
        "",
    ]


def _huge_theta() -> list[str]:
    after, before = _load("huge_theta_accuracy.json"), _load("huge_theta_accuracy_before.json")
    rows = []
    for decade in after["numpy"]:
        cells = [f":math:`10^{{{decade[2:]}}}`"]
        for data in (before, after):
            for backend in ("numpy", "c"):
                r = data[backend].get(decade)
                cells.append("--" if r is None else _num(max(r["exp"], r["v_inv"]), ".3g"))
        rows.append(cells)
    header = [
        r"angle :math:`\theta`",
        "before, NumPy",
        "before, C",
        "after, NumPy",
        "after, C",
    ]
    return [
        *_section("Huge rotation angles", "huge_theta_accuracy.json"),
        "``benchmarks/huge_theta_accuracy.py``: the worst normwise error of exp and "
        r":math:`V^{-1}` (the larger of the two), in units of :math:`2^{-52}`, over "
        f"{after['meta']['n_per_decade']} inputs per decade of :math:`\\theta`, before "
        "(``huge_theta_accuracy_before.json``) and after the exact reduction of the angle mod "
        r":math:`2\pi`.",
        "",
        *table(header, rows),
    ]


class BenchmarksDirective(GeneratedDirective):
    def run(self) -> list[nodes.Node]:
        for path in sorted(RESULTS.glob("*.json")):
            self.env.note_dependency(str(path))
        return self.parse_lines([*_sim3(), *_interpolate(), *_simn(), *_huge_theta()])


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
    app.connect("build-finished", _build_finished)
    return {"parallel_read_safe": False, "parallel_write_safe": True}
