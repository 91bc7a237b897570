"""Pages generated at build time from the derivations and from ``docs/accuracy.py``.

Directives (each renders data computed during the build; nothing is typed):

``.. simlie-checks:: MODULE``
    Every :class:`derivations._report.Check` of ``derivations.MODULE`` (or those named in
    ``:keys:``, less those in ``:exclude:``), one section each: the statement as the
    derivation titles it (with the paper's equation numbers), the LaTeX of its SymPy
    objects (``Check.latex``), the status and the verification detail.
``.. simlie-switch-table::``
    ``derivations.paper_series.switch_table()``: series orders and switch radii of the
    coefficient functions of the paper's forms.
``.. simlie-kernel-branches::``
    ``derivations.kernel_series.phi_branch()/psi_branch()``: the kernels' series branches.
``.. simlie-errata::``
    ``derivations.errata.collect()``: one section per erratum; then
    ``derivations.errata.noted()``: the slips of the text, apart (not checks).
``.. simlie-accuracy::``
    The tables and the figure written by ``docs/accuracy.py``.

At ``builder-inited`` the accuracy script starts in a subprocess while the derivations
run in this process (two cores: the build takes about as long as the slower of the two).
The derivations' checks come from :mod:`derivations._cache` when a run for the current
sources stored them (``make verify``, the test suite), and are computed otherwise; so
does the accuracy script's output (keyed also by the script, ``tests/reference.py`` and
matplotlib's version).
When the build ends, every check must have been rendered on exactly one page, and a
manifest ``_simlie/checks.json`` (keys, pages, LaTeX) is written next to the HTML for the
tests.
"""

from __future__ import annotations

import hashlib
import importlib
import json
import os
import pkgutil
import re
import subprocess
import sys
import time
from collections.abc import Iterable
from pathlib import Path
from typing import Any, ClassVar

from docutils import nodes
from docutils.parsers.rst import directives
from docutils.statemachine import StringList
from headings import heading
from sphinx.application import Sphinx
from sphinx.errors import ExtensionError
from sphinx.util import logging
from sphinx.util.docutils import SphinxDirective
from sphinx.util.nodes import nested_parse_with_titles
from tex_layout import layout

logger = logging.getLogger(__name__)

DOCS = Path(__file__).resolve().parents[1]
ROOT = DOCS.parent

# Filled at builder-inited: module name -> its checks, in errata.MODULES order.
_CHECKS: dict[str, list[Any]] = {}
_ACCURACY: dict[str, Any] = {}

# What a Check.latex key shows, when the key alone does not say it.
_CAPTIONS = {
    "closed": "Closed form:",
    "series": "Series (first terms, from the derivation):",
    "phi": "The function:",
    "psi": "The function:",
    "phi_lam": "On the axis:",
    "re_phi": "Real part on the plane normal to the axis:",
    "im_phi": "Imaginary part (coefficient of the axis' skew matrix):",
    "re_psi": "Real part on the plane normal to the axis:",
    "im_psi": "Imaginary part (coefficient of the axis' skew matrix):",
    "det_V": "Determinant:",
    "V_inv": "The inverse:",
}


def _caption(key: str) -> str:
    if key in _CAPTIONS:
        return _CAPTIONS[key]
    m = re.fullmatch(r"eq(\d+)", key)
    if m:
        return f"Eq. ({m.group(1)}), as derived:"
    if re.fullmatch(r"[A-Za-z]", key):
        return f"Coefficient {key}:"
    return f"{key.replace('_', ' ')}:"


def rst_escape(text: str) -> str:
    """Plain text safe in reStructuredText (no markup, no substitution references)."""
    return re.sub(r"([\\`*_|<>\[\]:])", r"\\\1", text)


def _math(latex: str, indent: str = "") -> list[str]:
    # nowrap, with the display delimiters written here: otherwise Sphinx's MathJax writer
    # wraps every block containing "\\" (each matrix row break) in \begin{split}, and the
    # page no longer carries the derivation's LaTeX as SymPy printed it.
    body = [r"\[", *latex.splitlines(), r"\]"]
    head = [f"{indent}.. math::", f"{indent}   :nowrap:", ""]
    return [*head, *(f"{indent}   {x}" for x in body), ""]


# --- running the derivations and the accuracy script --------------------------------------


def _artifact_dir(app: Sphinx) -> Path:
    """Where generated images and data go: beside the doctrees, outside the source tree."""
    return Path(app.doctreedir).parent / "simlie-generated"


def _run_derivations() -> None:
    # Through the cache that `make verify` and the test suite share: computed here only if
    # no run for the current sources and versions has stored them.
    from derivations import _cache
    from derivations.errata import MODULES

    for name in MODULES:
        t0 = time.perf_counter()
        reused = _cache.is_cached(f"checks-{name}")
        _CHECKS[name] = _cache.module_checks(name)
        logger.info(
            "simlie: derivations.%s: %d checks (%s)",
            name,
            len(_CHECKS[name]),
            "cached" if reused else f"{time.perf_counter() - t0:.1f} s",
        )


def _start_accuracy(out: Path) -> subprocess.Popen[bytes]:
    env = dict(os.environ, MPLBACKEND="Agg")
    cmd = [sys.executable, str(DOCS / "accuracy.py"), "--out", str(out)]
    return subprocess.Popen(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT)


#: What the accuracy script writes, restored from the cache when its inputs are unchanged.
_ACCURACY_FILES = ("accuracy.json", "accuracy.png")


def _accuracy_entry() -> str:
    """The cache entry of the accuracy script's output: besides the sources and versions
    of the cache key, the script itself, its mpmath reference and matplotlib's version."""
    from derivations import _cache

    digest = hashlib.sha256(_cache.tool_version("matplotlib").encode())
    for path in (DOCS / "accuracy.py", ROOT / "tests" / "reference.py"):
        digest.update(path.read_bytes())
    return f"accuracy-{digest.hexdigest()[:16]}"


def _finish_accuracy(proc: subprocess.Popen[bytes] | None, out: Path) -> dict[str, bytes]:
    """Wait for the accuracy script (started now if ``proc`` is None); its files' bytes."""
    proc = proc or _start_accuracy(out)
    log, _ = proc.communicate()
    if proc.returncode != 0:
        raise ExtensionError(f"docs/accuracy.py failed:\n{log.decode(errors='replace')}")
    return {name: (out / name).read_bytes() for name in _ACCURACY_FILES}


def _builder_inited(app: Sphinx) -> None:
    from derivations import _cache

    out = _artifact_dir(app)
    out.mkdir(parents=True, exist_ok=True)
    t0 = time.perf_counter()
    entry = _accuracy_entry()
    proc = None if _cache.is_cached(entry) else _start_accuracy(out)
    _run_derivations()
    files = _cache.cached(entry, lambda: _finish_accuracy(proc, out))
    if proc is not None and proc.returncode is None:  # another build stored it meanwhile
        proc.communicate()
    for name, data in files.items():
        (out / name).write_bytes(data)
    _ACCURACY.update(json.loads((out / "accuracy.json").read_text()))
    logger.info("simlie: derivations and accuracy script done in %.0f s", time.perf_counter() - t0)
    if not hasattr(app.env, "simlie_rendered"):
        app.env.simlie_rendered = {}  # type: ignore[attr-defined]


def _all_checks() -> list[Any]:
    return [c for checks in _CHECKS.values() for c in checks]


# --- directives ---------------------------------------------------------------------------


class _GeneratedDirective(SphinxDirective):
    """Parse generated reStructuredText into the page (sections allowed)."""

    def parse_lines(self, lines: Iterable[str]) -> list[nodes.Node]:
        container = nodes.section()
        container.document = self.state.document
        source = f"<generated by {type(self).__name__}>"
        nested_parse_with_titles(self.state, StringList(list(lines), source), container)
        return list(container.children)

    def depend_on_derivations(self) -> None:
        for path in sorted((ROOT / "derivations").glob("*.py")):
            self.env.note_dependency(str(path))


def _status_line(check: Any) -> str:
    return {
        "verified": "**verified**: the paper's printed statement was derived and found equal",
        "derived": "**derived**: not printed in the paper; derived and checked here",
        "erratum": "**erratum**: the printed statement is wrong (see below)",
        "noted": "**noted**: a slip of the text, read by eye; recorded, not a check",
    }[check.status]


def check_lines(module: str, check: Any) -> list[str]:
    """The reStructuredText of one check's section."""
    title = heading(check.key, check.title, rst_escape)
    lines = [f".. _check-{check.key}:", "", title, "-" * max(len(title), 4), ""]
    lines += [
        f":Status: {_status_line(check)}",
        f":Check: ``{check.key}`` in ``derivations/{module}.py``",
        "",
    ]
    for key, latex in check.latex.items():
        lines += [rst_escape(_caption(key)), "", *_math(layout(latex))]
    if check.detail:
        label = "Reading" if check.status == "noted" else "Verification"
        lines += [f"**{label}.** {rst_escape(check.detail)}", ""]
    if check.erratum is not None:
        lines += [f"Listed on the errata page: :ref:`erratum-{check.erratum.key}`.", ""]
    if check.note is not None:
        lines += [f"Listed on the errata page: :ref:`noted-{check.note.key}`.", ""]
    return lines


class ChecksDirective(_GeneratedDirective):
    required_arguments = 1
    option_spec: ClassVar[dict[str, Any]] = {
        "keys": directives.unchanged,
        "exclude": directives.unchanged,
    }

    def run(self) -> list[nodes.Node]:
        module = self.arguments[0]
        if module not in _CHECKS:
            raise self.error(f"unknown derivation module {module!r} (not in errata.MODULES)")
        checks = _CHECKS[module]
        keys = self.options.get("keys", "").split()
        exclude = set(self.options.get("exclude", "").split())
        known = {c.key for c in checks}
        unknown = (set(keys) | exclude) - known
        if unknown:
            raise self.error(f"derivations.{module} has no checks {sorted(unknown)}")
        chosen = [c for c in checks if (not keys or c.key in keys) and c.key not in exclude]
        chosen.sort(key=lambda c: keys.index(c.key) if keys else 0)
        self.depend_on_derivations()
        rendered = self.env.simlie_rendered  # type: ignore[attr-defined]
        lines: list[str] = []
        for check in chosen:
            rendered.setdefault(check.key, []).append(self.env.docname)
            lines += check_lines(module, check)
        return self.parse_lines(lines)


def _table(header: list[str], rows: list[list[str]], widths: str = "auto") -> list[str]:
    lines = [".. list-table::", "   :header-rows: 1", f"   :widths: {widths}", ""]
    for row in [header, *rows]:
        lines.append(f"   * - {row[0]}")
        lines += [f"     - {cell}" for cell in row[1:]]
    return [*lines, ""]


def _g(x: float | None, fmt: str = ".4g") -> str:
    return "n/a" if x is None else format(x, fmt)


class SwitchTableDirective(_GeneratedDirective):
    def run(self) -> list[nodes.Node]:
        from derivations import _cache

        self.depend_on_derivations()
        rows = []
        for e in _cache.switch_table():
            rows.append(
                [
                    f"``{e['function']}``",
                    rst_escape(e["singularity"]),
                    _g(e["terms"], "d") if e["terms"] is not None else "none works",
                    _g(e["order"], "d") if e["order"] is not None else "n/a",
                    _g(e["radius"]),
                    _g(e["kappa"], ".3f"),
                    rst_escape(e["note"]) or "",
                ]
            )
        header = [
            "function",
            "singular point",
            "terms N",
            "remainder order",
            "switch radius r*",
            "kappa(r*)",
            "note",
        ]
        return self.parse_lines(_table(header, rows, "6 14 8 8 10 8 46"))


class KernelBranchesDirective(_GeneratedDirective):
    def run(self) -> list[nodes.Node]:
        from derivations import _cache, kernel_series

        self.depend_on_derivations()
        rows = []
        for b in _cache.kernel_branches():
            rows.append(
                [
                    f"``{b.name}``",
                    str(b.order),
                    f"``{b.radius!r}``",
                    _g(b.rho),
                    _g(b.kappa_at_radius, ".3g"),
                    _g(b.remainder_at_radius, ".2e"),
                ]
            )
        header = [
            "function",
            "series terms N",
            "switch radius (float64, used by the kernels)",
            "closed form loses more than the allowed bits below |z| =",
            "closed-form cancellation at the switch",
            "series remainder at the switch (relative)",
        ]
        header = [rst_escape(h) for h in header]
        extra = [
            "",
            f"Allowed loss of the closed form: ``LOSS_BITS = {kernel_series.LOSS_BITS}`` bits "
            "(the only chosen number); the remainder bound must stay below half an ulp, "
            f"2\\ :sup:`-54` = {float(kernel_series.HALF_ULP):.3e}.",
            "",
        ]
        return self.parse_lines(_table(header, rows) + extra)


def _module_of(check: Any) -> str:
    return next(m for m, cs in _CHECKS.items() if any(c is check for c in cs))


def _citation_lines(cite: Any, mark: str, kind: str) -> list[str]:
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
        lines += _math(layout(cite.formula))
    if cite.reconstruction:
        lines += [".. note::", "", f"   **Reconstruction.** {cite.reconstruction}", ""]
    return lines


#: A cell that is a complex number or a vector of numbers: set as math, so that it does not
#: wrap inside its table cell.
_NUMERIC_CELL = re.compile(r"\(?-?\d[\d.e+-]*( [+-] [\d.e+-]+i)?(, -?[\d.e+-]+)*\)?")


def _evidence_lines(table: Any) -> list[str]:
    header, rows = table
    cells = [[f":math:`{c}`" if _NUMERIC_CELL.fullmatch(c) else c for c in r] for r in rows]
    return ["**Evidence** (computed in this build):", "", *_table(header, cells)]


class ErrataDirective(_GeneratedDirective):
    def run(self) -> list[nodes.Node]:
        from derivations.errata import citation, collect, evidence_tables, noted

        self.depend_on_derivations()
        checks = _all_checks()
        errata = collect(checks)
        evidence = evidence_tables()
        carrier = {}
        for c in checks:
            if c.status == "erratum" and c.erratum is not None:
                carrier.setdefault(c.erratum.key, c)
            if c.status == "noted" and c.note is not None:
                carrier.setdefault(c.note.key, c)
        try:
            cites = {
                k: citation(k) for k in [*(e.key for e in errata), *(n.key for n in noted(checks))]
            }
        except KeyError as exc:
            raise self.error(str(exc)) from exc

        def shown_by(key: str, verb: str) -> list[str]:
            check = carrier[key]
            module = _module_of(check)
            return [
                f"{verb} check :ref:`{check.key} <check-{check.key}>` of "
                f"``derivations/{module}.py``.",
                "",
            ]

        lines = [f"{len(errata)} errata, found by the derivations in this build.", ""]
        for e in errata:
            lines += [f".. _erratum-{e.key}:", ""]
            lines += _citation_lines(cites[e.key], "-", "")
            if e.key in evidence:
                lines += _evidence_lines(evidence[e.key])
            lines += shown_by(e.key, "Shown by the")
        slips = noted(checks)
        head = "Noted slips of the text (not checks)"
        lines += [".. _noted-slips:", "", head, "-" * len(head), ""]
        lines += [
            f"{len(slips)} slips, read by eye against another place of the paper: nothing in "
            "them can fail, so the report lists them apart and does not count them as checks.",
            "",
        ]
        for n in slips:
            lines += [f".. _noted-{n.key}:", ""]
            lines += _citation_lines(cites[n.key], "~", " (noted)")
            lines += shown_by(n.key, "Recorded by the")
        return self.parse_lines(lines)


class AccuracyDirective(_GeneratedDirective):
    """Tables and figure from the accuracy script's JSON and PNG."""

    def run(self) -> list[nodes.Node]:
        acc = _ACCURACY
        out = _artifact_dir(self.env.app)
        self.env.note_dependency(str(out / "accuracy.json"))
        meta = acc["meta"]
        lines = [
            f"Measured by ``docs/accuracy.py`` in {meta['seconds']:.0f} s: "
            f"seed {meta['seed']}, NumPy {meta['numpy']}, mpmath {meta['mpmath']}, "
            f"reference at {meta['dps']} digits (``tests/reference.py``). Errors are "
            "normwise, :math:`\\|\\hat A - A\\|_F / \\|A\\|_F`, in units of "
            ":math:`2^{-52}`.",
            "",
        ]
        for fn in ("exp", "log"):
            rows = [
                [
                    f"``{regime}``",
                    rst_escape(r["description"]),
                    str(r["n"]),
                    f"{r['max']:.3g}",
                    f"{r['median']:.3g}",
                ]
                for regime, r in acc[fn].items()
            ]
            title = f"``simlie.{fn}``"
            lines += [title, "-" * len(title), ""]
            header = ["regime", "inputs", "n", "max", "median"]
            lines += _table(header, rows, "12 58 6 10 10")
        fig = out / acc["figure"]["file"]
        rel = os.path.relpath(fig, Path(self.env.doc2path(self.env.docname)).parent)
        sweep = acc["figure"]
        lines += [
            "Across the series switch points",
            "-------------------------------",
            "",
            f".. figure:: {rel}",
            "   :alt: error of exp and log against theta and lambda, log-log",
            "   :width: 100%",
            "",
            f"   Left: error against :math:`\\theta` at :math:`\\lambda = {sweep['lam_fixed']}`."
            f" Right: error against :math:`|\\lambda|` at :math:`\\theta = "
            f"{sweep['theta_fixed']}`. Dashed: the kernels' switch radii "
            f"(:math:`|z| = {sweep['phi_radius']:.6g}` for exp, "
            f":math:`{sweep['psi_radius']:.6g}` for log). Grey: exp by the paper's printed "
            "formulas, Rodrigues (15) and Eq. (20), in float64 on the same inputs (at "
            ":math:`\\lambda = 0` with the paper's convention :math:`(e^\\lambda - 1)/\\lambda "
            f"= 1`): what the series branches buy. {sweep['zeros']} of "
            f"{sweep['points']} errors were exactly zero and are drawn at "
            f":math:`{sweep['floor']:g}`.",
            "",
        ]
        return self.parse_lines(lines)


#: The API page's sections, in the order users reach for them: (title, the modules whose
#: names it holds, the names to list first).  A name of ``simlie.__all__`` defined in a
#: module not listed here goes to "Other names", before the exceptions.
API_SECTIONS: tuple[tuple[str, tuple[str, ...], tuple[str, ...]], ...] = (
    (
        "The exponential map and the logarithm",
        ("simlie.simn", "simlie.sim3", "simlie._log_branch"),
        ("exp", "log", "hat", "vee", "log_branch", "DEFAULT_TOL"),
    ),
    ("The matrix V", ("simlie._v_invertibility",), ("v_matrix", "v_inverse")),
    (
        "Group operations",
        ("simlie.group", "simlie._group_ops", "simlie._group_parts", "simlie._group_adjoint"),
        ("compose", "inverse", "act"),
    ),
    ("Alignment of point sets", ("simlie.alignment",), ("align", "Alignment")),
    (
        "Jacobians",
        ("simlie.jacobians", "simlie.group_jacobians"),
        ("right_jacobian", "right_jacobian_inverse", "left_jacobian", "left_jacobian_inverse"),
    ),
    ("Splines", ("simlie.interpolate",), ("SimSpline", "diagnostics")),
    ("Backends", ("simlie.backend",), ()),
    ("The array-API target", ("simlie.xp",), ()),
    ("Exceptions and warnings", ("simlie.errors",), ("SimlieError",)),
)
#: Names placed by hand where their defining module would put them elsewhere.
API_PLACED = {"v_matrix": "The matrix V", "v_inverse": "The matrix V"}


def api_sections() -> list[tuple[str, list[str]]]:
    """(title, names of ``simlie.__all__``) per section of the API page, in page order."""
    import simlie

    def home(name: str) -> str:
        if name in API_PLACED:
            return API_PLACED[name]
        module = getattr(getattr(simlie, name), "__module__", None)
        if _kind("simlie", name) == "data":
            module = "simlie.sim3"
        return next((t for t, mods, _ in API_SECTIONS if module in mods), "Other names")

    out: list[tuple[str, list[str]]] = []
    titles = [t for t, _, _ in API_SECTIONS]
    titles.insert(titles.index("Exceptions and warnings"), "Other names")
    first = {t: f for t, _, f in API_SECTIONS}
    for title in titles:
        mine = [n for n in simlie.__all__ if home(n) == title]
        lead = [n for n in first.get(title, ()) if n in mine]
        names = lead + sorted((n for n in mine if n not in lead), key=str.lower)
        if names or title == "Backends":
            out.append((title, names))
    return out


class ApiDirective(_GeneratedDirective):
    """``simlie.__all__`` in sections, in the order users reach for them
    (:data:`API_SECTIONS`); each public submodule's own names in the section of its topic."""

    def run(self) -> list[nodes.Node]:
        import simlie

        own = public_submodules()
        topic = {mod: t for t, mods, _ in API_SECTIONS for mod in mods}
        lines = [".. py:module:: simlie", ""]
        done: set[str] = set()
        for title, names in api_sections():
            lines += [title, "-" * len(title), ""]
            mods = [m for m in own if topic.get(m) == title]
            done |= set(mods)
            # A topic of one module opens with its docstring (the errors' hierarchy, ...);
            # the exp/log section with exp, its modules' own names after it.
            lead, tail = (mods, []) if len(mods) == 1 else ([], mods)
            lines += [x for m in lead for x in _submodule_intro(m)]
            for name in names:
                lines += _api_entry("simlie", name)
            for module in lead:
                lines += _submodule_members(module, own[module])
            for module in tail:
                lines += _submodule_intro(module) + _submodule_members(module, own[module])
        rest = [m for m in own if m not in done]
        if rest:
            title = "Other modules"
            lines += [title, "-" * len(title), ""]
            for module in rest:
                lines += _submodule_intro(module) + _submodule_members(module, own[module])
        assert simlie.__all__
        return self.parse_lines(lines)


def _api_entry(module: str, name: str) -> list[str]:
    kind = _kind(module, name)
    if kind == "data":
        # autodoc finds "#:" comments only in the defining module: take them there.
        return [f".. autodata:: {module}.{name}", "", *_data_doc(name), ""]
    return [f".. auto{kind}:: {module}.{name}", ""]


def _submodule_intro(module: str) -> list[str]:
    title = f"``{module}``"
    return [title, "~" * len(title), "", f".. automodule:: {module}", "   :no-members:", ""]


def _submodule_members(module: str, members: list[str]) -> list[str]:
    return [x for m in members for x in (f".. auto{_kind(module, m)}:: {module}.{m}", "")]


def public_submodules() -> dict[str, list[str]]:
    """Public submodule -> names of its ``__all__`` that ``simlie`` does not re-export."""
    import simlie

    out = {}
    for info in pkgutil.iter_modules(simlie.__path__):
        if info.name.startswith("_"):
            continue
        mod = importlib.import_module(f"simlie.{info.name}")
        own = [
            n
            for n in getattr(mod, "__all__", [])
            if getattr(simlie, n, None) is not getattr(mod, n)
        ]
        out[mod.__name__] = own
    return out


def _data_doc(name: str) -> list[str]:
    """The ``#:`` comment of a re-exported constant, from the submodule defining it."""
    from sphinx.pycode import ModuleAnalyzer

    for module in public_submodules():
        mod = importlib.import_module(module)
        if name in getattr(mod, "__all__", []):
            docs = ModuleAnalyzer.for_module(module).find_attr_docs().get(("", name))
            if docs:
                return [f"   {line}" for line in docs] + [f"   (Defined in ``{module}``.)"]
    return []


def _kind(module: str, name: str) -> str:
    obj = getattr(importlib.import_module(module), name)
    if isinstance(obj, type):
        return "exception" if issubclass(obj, BaseException) else "class"
    return "function" if callable(obj) else "data"


def _resolve_reexport(app: Sphinx, env: Any, node: Any, contnode: Any) -> Any:
    """``simlie.sub.name`` -> ``simlie.name`` when both are the same object (re-export)."""
    if node.get("refdomain") != "py":
        return None
    target = node.get("reftarget", "").lstrip("~.")
    parts = target.split(".")
    domain = env.get_domain("py")
    if len(parts) == 1:
        # A bare name from a submodule's docstring: the one documented simlie object of
        # that name, if there is exactly one.
        found = [n for n in domain.objects if n.startswith("simlie.") and n.endswith(f".{target}")]
        if len(found) != 1:
            return None
        return domain.resolve_xref(
            env, node["refdoc"], app.builder, node["reftype"], found[0], node, contnode
        )
    if len(parts) < 3 or parts[0] != "simlie":
        return None
    import simlie

    try:
        obj = getattr(importlib.import_module(".".join(parts[:-1])), parts[-1])
    except (ImportError, AttributeError):
        return None
    if getattr(simlie, parts[-1], None) is not obj:
        return None
    public = f"simlie.{parts[-1]}"
    return domain.resolve_xref(
        env, node["refdoc"], app.builder, node["reftype"], public, node, contnode
    )


def _drop_type_docstring(
    app: Sphinx, what: str, name: str, obj: Any, options: Any, lines: list[str]
) -> None:
    """A constant's docstring is its type's ("Convert a string or number to a float..."):
    not documentation of the constant."""
    if what == "data" and lines and "\n".join(lines).strip() == (type(obj).__doc__ or "").strip():
        lines.clear()


# --- end of build: every check rendered once, manifest for the tests ----------------------


def _env_merge(app: Sphinx, env: Any, docnames: Any, other: Any) -> None:
    for key, pages in getattr(other, "simlie_rendered", {}).items():
        env.simlie_rendered.setdefault(key, []).extend(pages)


def _env_purge(app: Sphinx, env: Any, docname: str) -> None:
    rendered = getattr(env, "simlie_rendered", {})
    for key in list(rendered):
        rendered[key] = [d for d in rendered[key] if d != docname]


def _env_updated(app: Sphinx, env: Any) -> None:
    rendered = getattr(env, "simlie_rendered", {})
    for module, checks in _CHECKS.items():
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


def _build_finished(app: Sphinx, exc: BaseException | None) -> None:
    if exc is not None or app.builder.format != "html":
        return
    from derivations.errata import collect, noted

    rendered = getattr(app.env, "simlie_rendered", {})
    manifest = {
        "checks": [
            {
                "module": module,
                "key": c.key,
                "status": c.status,
                "page": rendered.get(c.key, [None])[0],
                "latex": c.latex,
                # as displayed: broken over lines where it would overflow the column
                "display": {k: layout(v) for k, v in c.latex.items()},
            }
            for module, checks in _CHECKS.items()
            for c in checks
        ],
        "errata": [e.key for e in collect(_all_checks())],
        "noted": [n.key for n in noted(_all_checks())],
        "accuracy_figure": _ACCURACY["figure"]["file"],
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
    app.add_directive("simlie-api", ApiDirective)
    app.connect("missing-reference", _resolve_reexport)
    app.connect("autodoc-process-docstring", _drop_type_docstring)
    app.connect("builder-inited", _builder_inited)
    app.connect("env-purge-doc", _env_purge)
    app.connect("env-merge-info", _env_merge)
    app.connect("env-updated", _env_updated)
    app.connect("build-finished", _build_finished)
    return {"parallel_read_safe": False, "parallel_write_safe": True}
