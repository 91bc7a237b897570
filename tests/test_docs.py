"""The Sphinx site builds offline with no warnings, and the built pages hold what they must.

One build per session (``make docs``'s command into a temporary folder, ~1.5 min:
``docs/accuracy.py`` runs during the build, and the derivations' checks are read from
:mod:`derivations._cache`, where ``tests/test_derivations.py`` (same xdist group, so the
same worker, run first) has just stored them; alone, the build computes them), then
checks on the HTML:
every derivation page shows the LaTeX of each of its checks as math, the errata page
lists every erratum key, the accuracy page shows its figure, the figures and interpolation
pages their images (drawn by ``paper_figures/`` through the plot directive), the API page
every public name, and no page, style sheet or script loads anything from a remote host
(math is served by the site's own MathJax).  The landing page's example runs as a doctest;
the equation index lists every numbered equation of the paper with the verdicts of the
checks naming it; every figure has a caption, links to its full-size image and has no text
below 10 px as displayed; the glossary's code names exist; the benchmarks page shows the
results files; CITATION.cff names this version.
"""

from __future__ import annotations

import html
import json
import os
import re
import sys
from html.parser import HTMLParser
from pathlib import Path
from typing import Any

import pytest
from docs_site import built_site
from docutils.nodes import make_id

import simlie

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"
REMOTE = re.compile(r"cdn|jsdelivr|unpkg|mathjax\.org|googleapis", re.IGNORECASE)
MATH = 'class="math notranslate nohighlight"'

sys.path.insert(0, str(DOCS / "_ext"))
import tex_layout  # noqa: E402  (docs/_ext/tex_layout.py: how the pages break equations)

pytest.importorskip("sphinx")
pytest.importorskip("furo")

pytestmark = pytest.mark.xdist_group("derivations-then-docs")


@pytest.fixture(scope="module")
def site(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The site built exactly as ``make docs`` builds it, into a temporary folder (once per
    process: ``tests/test_docs_browser.py`` measures the same build)."""
    return built_site(tmp_path_factory)


@pytest.fixture(scope="module")
def manifest(site: Path) -> dict[str, Any]:
    """What the build rendered: every check's key, page and LaTeX, the errata keys."""
    data: dict[str, Any] = json.loads((site / "_simlie" / "checks.json").read_text())
    return data


def _page(site: Path, docname: str) -> str:
    return (site / f"{docname}.html").read_text(encoding="utf-8")


def test_every_check_is_on_a_derivation_page(manifest: dict[str, Any]) -> None:
    from derivations.errata import MODULES

    assert {c["module"] for c in manifest["checks"]} == set(MODULES)
    for check in manifest["checks"]:
        assert check["page"] is not None, check["key"]
        assert check["page"].startswith("derivations/"), check


def test_derivation_pages_show_their_equations(site: Path, manifest: dict[str, Any]) -> None:
    assert len(list((site / "derivations").glob("*.html"))) >= 8
    # Pages whose checks carry LaTeX (some, e.g. the numerical claims, carry none).
    for page in {c["page"] for c in manifest["checks"] if c["latex"]}:
        assert MATH in _page(site, page), f"{page}: no rendered math"
    for check in manifest["checks"]:
        text = _page(site, check["page"])
        assert f'id="{make_id("check-" + check["key"])}"' in text, check["key"]
        for name, latex in check["latex"].items():
            shown = check["display"][name]
            assert shown == tex_layout.layout(latex)
            _assert_same_formula(latex, shown)
            # Sphinx writes the LaTeX, HTML-escaped, inside a math block for MathJax.
            block = re.search(
                rf"<div {MATH}[^>]*>\s*\\\[\s*{re.escape(html.escape(shown, quote=False))}",
                text,
            )
            assert block, f"{check['page']}: LaTeX {name!r} of {check['key']} not rendered"


def _section(text: str, key: str) -> str:
    """The HTML of check ``key``'s section, up to the next check's."""
    start = text.index(f'id="{make_id("check-" + key)}"')
    end = text.find('id="check-', start + 1)
    return text[start : end if end > 0 else len(text)]


def _has_math(part: str, shown: str) -> bool:
    """Whether a math block of ``part`` of a page shows the LaTeX ``shown``."""
    escaped = re.escape(html.escape(shown, quote=False))
    return re.search(rf"<div {MATH}[^>]*>\s*\\\[\s*{escaped}", part) is not None


def test_checks_show_the_printed_form_then_the_derived(
    site: Path, manifest: dict[str, Any]
) -> None:
    """Every verified check shows what the paper prints; on the page the printed forms
    come first (under "The paper prints"), then the verdict, then the derived forms."""
    from derivations._report import PRINTED

    for check in manifest["checks"]:
        printed = {k: v for k, v in check["display"].items() if k.startswith(PRINTED)}
        derived = {k: v for k, v in check["display"].items() if k not in printed}
        assert set(check["printed"]) == set(printed), check["key"]
        if check["status"] == "verified":
            assert printed, f"{check['key']}: verified, but shows nothing the paper prints"
        if not printed:
            continue
        section = _section(_page(site, check["page"]), check["key"])
        head = section.index("The paper prints")
        verdict = section.index(f"<strong>{check['status']}</strong>: ", head)
        for tex in printed.values():
            assert _has_math(section[head:verdict], tex), (check["key"], tex[:80])
        if derived:
            below = section.index("Derived here")
            assert verdict < below
            for tex in derived.values():
                assert _has_math(section[below:], tex), (check["key"], tex[:80])


def test_checks_link_to_their_source_line(site: Path, manifest: dict[str, Any]) -> None:
    """Each check's section links ``[source]`` to a page of the site showing the line of
    its derivation module that names the check (or that module's ``checks()``)."""
    link = re.compile(r'href="((?:\.\./)*_modules/derivations/(\w+)\.html)#line-(\d+)"')
    for check in manifest["checks"]:
        page = site / check["page"]
        found = link.search(_section(page.with_suffix(".html").read_text(), check["key"]))
        assert found, f"{check['key']}: no [source] link"
        target = (page.parent / found.group(1)).resolve()
        line = int(found.group(3))
        assert f'id="line-{line}"' in target.read_text(encoding="utf-8"), found.group(0)
        source = (ROOT / "derivations" / f"{found.group(2)}.py").read_text().splitlines()
        named = f'"{check["key"]}"' in source[line - 1]
        assert named or source[line - 1].startswith("def checks("), (check["key"], line)


def _squeeze(tex: str) -> str:
    return re.sub(r"\s+", "", tex)


def _assert_same_formula(latex: str, shown: str) -> None:
    """The displayed form is the derivation's LaTeX, only broken over lines; a matrix
    shown by its entries lists every nonzero cell of the matrix, in order."""
    if tex_layout.strip_layout(shown) == _squeeze(latex):
        return
    body = re.search(r"\\begin\{matrix\}(.*)\\end\{matrix\}", latex, re.S)
    assert body, f"displayed form differs from the derivation's LaTeX: {shown[:200]}"
    entries = [c for row in tex_layout.cells(body.group(1)) for c in row if c != "0"]
    flat = tex_layout.strip_layout(shown)
    pos = 0
    for cell in entries:
        found = flat.find(_squeeze(cell), pos)
        assert found >= 0, f"matrix entry {cell!r} is not shown"
        pos = found + len(_squeeze(cell))


LONG_SUM = " + ".join(rf"\frac{{z^{{{k}}}}}{{{k + 1}!}}" for k in range(30, 0, -1)) + " + 1"


@pytest.mark.parametrize(
    "latex",
    [
        LONG_SUM,
        f"V = {LONG_SUM}",
        r",\quad ".join(
            f"c_{{{k}}} = \\phi{{\\left(- \\lambda - i \\theta \\right)}}" for k in range(12)
        ),
        r"A = \left(\begin{matrix}"
        + r"\\".join(" & ".join(f"a_{{{i}{j}}} + b_{{{i}{j}}}" for j in range(8)) for i in range(3))
        + r"\end{matrix}\right)",
        r"x = \Omega^{2} \left(" + LONG_SUM + r"\right)",
    ],
    ids=["sum", "equation", "list", "matrix", "factor"],
)
def test_layout_breaks_what_is_too_wide_and_changes_nothing(latex: str) -> None:
    assert tex_layout.width_em(latex) > tex_layout.BUDGET_EM
    shown = tex_layout.layout(latex)
    assert shown != latex and r"\\" in shown
    _assert_same_formula(latex, shown)
    # Every line of the displayed form is estimated to fit.
    inner = re.sub(r"\\(begin|end)\{(aligned|gathered)\}", "", shown)
    for line in re.split(r"\\\\(?![^{]*\})", inner):
        assert tex_layout.width_em(line) <= tex_layout.BUDGET_EM + 2, line


def test_layout_leaves_what_fits() -> None:
    short = r"V = \frac{e^{\lambda} - 1}{\lambda} I + b \Omega + c \Omega^{2}"
    assert tex_layout.layout(short) == short


def test_errata_page_lists_every_erratum(site: Path, manifest: dict[str, Any]) -> None:
    from derivations import _cache

    text = _page(site, "errata")
    # Independently of the manifest, the errata of one module (from the suite's run).
    checks = _cache.module_checks("paper_claims")
    direct = {c.erratum.key for c in checks if c.erratum is not None}
    keys = set(manifest["errata"]) | direct
    assert direct <= set(manifest["errata"])
    for key in keys:
        assert f'id="{make_id("erratum-" + key)}"' in text, key
        assert f'<code class="docutils literal notranslate"><span class="pre">{key}' in text


def test_errata_page_lists_the_noted_slips_apart(site: Path, manifest: dict[str, Any]) -> None:
    # The noted slips (not checks) have their own anchors after the errata, and no
    # erratum anchor.
    from derivations import _cache

    text = _page(site, "errata")
    direct = {c.note.key for c in _cache.module_checks("paper_claims") if c.note is not None}
    assert direct and direct <= set(manifest["noted"])
    assert not direct & set(manifest["errata"])
    slips = text.index(f'id="{make_id("noted-slips")}"')
    for key in manifest["noted"]:
        assert text.index(f'id="{make_id("noted-" + key)}"') > slips, key
        assert f'id="{make_id("erratum-" + key)}"' not in text, key


def test_accuracy_page_has_its_figure_and_tables(site: Path) -> None:
    text = _page(site, "accuracy")
    images = re.findall(r'<img[^>]*src="([^"]+\.png)"', text)
    assert images, "no image on the accuracy page"
    for src in images:
        data = (site / src).read_bytes()
        assert data.startswith(b"\x89PNG"), src
    for regime in ("generic", "tiny", "near_pi", "extreme_translation"):
        assert f'<span class="pre">{regime}</span>' in text, regime


#: The images each page must show: the plot directive's ``:filename-prefix:`` names.
FIGURE_PAGES = {
    "figures": ["fig1_torus", "fig2_earth", "fig3_earth_sequence", "branch_choice", "junction"],
    "interpolation": ["interpolation_motion", "interpolation_velocity"],
}


@pytest.mark.parametrize("docname", sorted(FIGURE_PAGES))
def test_figure_pages_show_their_images(site: Path, docname: str) -> None:
    text = _page(site, docname)
    images = re.findall(r'<img[^>]*src="([^"]+\.png)"', text)
    names = [Path(src).stem for src in images]
    assert sorted(names) == sorted(FIGURE_PAGES[docname]), names
    for src in images:
        data = (site / src).read_bytes()
        assert data.startswith(b"\x89PNG") and len(data) > 10_000, src


def test_interpolation_page_prints_the_measured_jumps(site: Path) -> None:
    text = _page(site, "interpolation")
    table = text[text.index('id="measured"') :]
    assert "<table" in table
    for method in ("principal", "paper", "c2"):
        assert f"&quot;{method}&quot;" in table, method


def test_api_page_documents_every_public_name(site: Path) -> None:
    text = _page(site, "api")
    for name in simlie.__all__:
        assert f'id="simlie.{name}"' in text, name


#: What a page may load: a path inside the site, a fragment, or inline data.
LOCAL = re.compile(r"^(?!//)(?![A-Za-z][A-Za-z0-9+.-]*:)|^data:|^#")
#: Attributes of HTML elements that make the browser fetch something.
LOADING = {
    "script": ("src",),
    "link": ("href",),
    "img": ("src", "srcset"),
    "source": ("src", "srcset"),
    "iframe": ("src",),
    "video": ("src", "poster"),
    "audio": ("src",),
    "embed": ("src",),
    "object": ("data",),
}
CSS_URL = re.compile(r"""url\(\s*['"]?([^'")]+)|@import\s+['"]([^'"]+)""")


class _Loads(HTMLParser):
    """Every address an HTML page loads: loading attributes, inline CSS url(...)."""

    def __init__(self) -> None:
        super().__init__()
        self.urls: list[str] = []
        self._in_style = False

    def handle_starttag(self, tag: str, attrs: list[tuple[str, str | None]]) -> None:
        for name, value in attrs:
            if value is None:
                continue
            if name in LOADING.get(tag, ()):
                parts = value.split(",") if name == "srcset" else [value]
                self.urls += [p.split()[0] for p in parts if p.strip()]
            elif name == "style":
                self.urls += _css_urls(value)
        self._in_style = tag == "style"

    def handle_endtag(self, tag: str) -> None:
        self._in_style = False

    def handle_data(self, data: str) -> None:
        if self._in_style:
            self.urls += _css_urls(data)


def _css_urls(text: str) -> list[str]:
    return [a or b for a, b in CSS_URL.findall(text)]


def _remote(urls: list[str]) -> list[str]:
    return [u for u in urls if not LOCAL.match(u.strip())]


def test_loads_detector_finds_remote_addresses() -> None:
    page = _Loads()
    page.feed(
        '<script src="https://cdn.example/x.js"></script><img srcset="a.png 1x, //h/b.png 2x">'
        '<link href="_static/ok.css"><a href="https://example.org">a link loads nothing</a>'
        '<style>p { background: url("http://h/c.png") }</style><div style="x: url(d.png)">'
    )
    assert _remote(page.urls) == ["https://cdn.example/x.js", "//h/b.png", "http://h/c.png"]
    assert _remote(_css_urls("@import 'https://h/f.css'; a { b: url(data:image/png;base64,) }"))
    assert "jsdelivr" in _remote_js("var s = 'https://cdn.jsdelivr.net/npm/mathjax';")


def _remote_js(text: str) -> str:
    """The remote hosts a script names (scripts build addresses as strings)."""
    return " ".join(m.group(0) for m in REMOTE.finditer(text))


def test_no_page_loads_from_a_remote_host(site: Path) -> None:
    """Pages, style sheets and scripts load only what the site itself holds.

    What a page loads is read from its markup (the ``src``/``href`` of the elements that
    fetch, CSS ``url(...)``), not from the bytes of binary files, whose compressed data
    can spell any word by chance.
    """
    pages = list(site.rglob("*.html"))
    assert len(pages) > 20
    offending: list[str] = []
    for page in pages:
        loads = _Loads()
        loads.feed(page.read_text(encoding="utf-8"))
        offending += [f"{page.relative_to(site)}: {u}" for u in _remote(loads.urls)]
    for sheet in site.rglob("*.css"):
        urls = _css_urls(sheet.read_text(encoding="utf-8", errors="replace"))
        offending += [f"{sheet.relative_to(site)}: {u}" for u in _remote(urls)]
    for script in site.rglob("*.js"):
        hosts = _remote_js(script.read_text(encoding="utf-8", errors="replace"))
        offending += [f"{script.relative_to(site)}: {hosts}"] if hosts else []
    assert not offending, offending
    # Math is typeset by the MathJax copied into the site, referenced relatively.
    start = site / "_static" / "mathjax" / "startup.js"
    assert start.is_file()
    for page in pages:
        text = page.read_text(encoding="utf-8")
        if MATH in text:
            assert re.search(r'<script[^>]*src="(\.\./)*_static/mathjax/startup\.js', text), page


# --- the landing page, the equation index, figures, glossary, benchmarks, citation ----------

#: The paper numbers its equations (1) to (43) (its last, eq. (43), the junction identity
#: of Section VI) and has five propositions and theorems: a fact read from its text.
PAPER_EQUATIONS = 43
PAPER_STATEMENTS = [
    "Proposition 4.1",
    "Proposition 4.2",
    "Theorem 4.3",
    "Proposition 5.1",
    "Theorem 5.2",
]


def test_landing_example_runs() -> None:
    """The ten-line example of docs/index.rst, run as a doctest (its outputs compared)."""
    import doctest

    text = (DOCS / "index.rst").read_text(encoding="utf-8")
    test = doctest.DocTestParser().get_doctest(text, {}, "docs/index.rst", "index.rst", 0)
    assert len(test.examples) >= 8, "the landing page's example is missing"
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    result = runner.run(test)
    assert result.failed == 0 and result.attempted == len(test.examples)


def test_landing_page_has_three_doors_and_no_toctree(site: Path) -> None:
    text = _page(site, "index")
    main = text[text.index('<article role="main"') :]
    for door, target in [
        ("Verify the paper", "equations.html"),
        ("Use the code", "api.html"),
        ("Take the code", "c_target.html"),
    ]:
        assert door in main, door
        assert f'href="{target}' in main, target
    # A hidden toctree leaves an empty wrapper and no entries.
    assert "toctree-l1" not in main, "the toctree is shown on the landing page"
    assert "pip install ." in re.sub(r"<[^>]+>", "", main)


def _equation_rows(site: Path) -> list[dict[str, Any]]:
    rows: list[dict[str, Any]] = json.loads((site / "_simlie" / "equations.json").read_text())[
        "rows"
    ]
    return rows


def test_equation_index_lists_every_numbered_item(site: Path) -> None:
    labels = [r["label"] for r in _equation_rows(site)]
    expected = [f"Eq. ({k})" for k in range(1, PAPER_EQUATIONS + 1)] + PAPER_STATEMENTS
    assert labels == expected
    text = _page(site, "equations")
    cells = re.findall(r"<td><p>([^<]+)</p></td>", text)
    for label in expected:
        assert label in cells, f"{label} is not a row of the equation index"


def _names(title: str, number: int) -> bool:
    """Whether a check title names eq. (number) directly (not a range, not SIM(3))."""
    return re.search(rf"(?<![\w^)])\({number}\)", title) is not None


def test_equation_index_verdicts_come_from_the_checks(site: Path, manifest: dict[str, Any]) -> None:
    from derivations import _cache
    from derivations.errata import MODULES

    status = {c["key"]: c["status"] for c in manifest["checks"]}
    text = _page(site, "equations")
    titles = [c.title for m in MODULES for c in _cache.module_checks(m)]
    for row in _equation_rows(site):
        assert set(row["verdicts"]) == {status[k] for k in row["checks"]}, row
        for key in row["checks"]:
            assert f'#{make_id("check-" + key)}"' in text, (row["label"], key)
        if not row["checks"] and row["label"].startswith("Eq. ("):
            number = int(row["label"][5:-1])
            named = [t for t in titles if _names(t, number)]
            assert not named, f"{row['label']} is listed as not checked but named by {named}"
    # The converse, on the equations named directly: each one has the check naming it.
    by_label = {r["label"]: r for r in _equation_rows(site)}
    for m in MODULES:
        for check in _cache.module_checks(m):
            for number in range(1, PAPER_EQUATIONS + 1):
                if _names(check.title, number):
                    assert check.key in by_label[f"Eq. ({number})"]["checks"], check.key


@pytest.mark.parametrize("docname", sorted(FIGURE_PAGES))
def test_figures_have_captions_and_open_full_size(site: Path, docname: str) -> None:
    text = _page(site, docname)
    figures = re.findall(r"<figure[^>]*>(.*?)</figure>", text, re.S)
    assert len(figures) == len(FIGURE_PAGES[docname])
    for fig in figures:
        caption = re.search(r"<figcaption>(.*?)</figcaption>", fig, re.S)
        assert caption and re.sub(r"<[^>]+>", "", caption.group(1)).strip(), fig[:200]
        link = re.search(r'<a[^>]*href="([^"]+\.png)"[^>]*>\s*<img', fig)
        assert link, f"{docname}: a figure is not a link to its full-size image"


def test_figure_scripts_draw_no_titles() -> None:
    """Titles belong in the docs' captions, not in the images."""
    for script in sorted((ROOT / "paper_figures").glob("*.py")):
        assert "suptitle(" not in script.read_text(encoding="utf-8"), script.name


def test_glossary_names_exist() -> None:
    """Every code name on the glossary page resolves (roles and ``dotted.names``)."""
    text = (DOCS / "glossary.rst").read_text(encoding="utf-8")
    names = re.findall(r":(?:func|class|meth):`~?([\w.]+)`", text)
    names += re.findall(r"``((?:simlie|derivations)\.[\w.]+)", text)
    names += [f"simlie.SimSpline.{a}" for a in re.findall(r"``SimSpline\.(\w+)``", text)]
    assert len(names) >= 20
    for name in names:
        assert _resolves(name), f"glossary: {name} does not exist"


def _resolves(name: str) -> bool:
    """Whether ``name`` is a module, or an attribute (of a SimSpline instance too)."""
    import importlib

    import numpy as np

    parts = name.split(".")
    split = len(parts)
    while split:
        try:
            obj: Any = importlib.import_module(".".join(parts[:split]))
            break
        except ImportError:
            split -= 1
    else:
        return False
    for attr in parts[split:]:
        if obj is simlie.SimSpline and not hasattr(obj, attr):
            keys = simlie.exp(simlie.hat(np.random.default_rng(0).normal(size=(3, 7))))
            obj = simlie.SimSpline(keys, method="paper")
        if not hasattr(obj, attr):
            return False
        obj = getattr(obj, attr)
    return True


def test_benchmarks_page_shows_the_results_files(site: Path) -> None:
    text = _page(site, "benchmarks")
    results = ROOT / "benchmarks" / "results"
    interp = json.loads((results / "interpolate.json").read_text())
    for r in interp["rows"]:
        assert f"{r['fit_s'] / r['fit_scipy_s']:.2f}" in text, r
    sim3 = json.loads((results / "sim3.json").read_text())
    for r in sim3["rows"]:
        assert f"{r['simlie_ns'] / r['baseline_ns']:.2f}" in text, r
    for name in ("sim3.json", "interpolate.json", "simn.json", "huge_theta_accuracy.json"):
        assert name in text, name
    assert interp["machine"]["date"] in text
    # The dated measurements left the interpolation page for this one.
    assert "17 December 2026" not in _page(site, "interpolation")


def test_citation_file_names_this_version_and_invents_nothing() -> None:

    cff = (ROOT / "CITATION.cff").read_text(encoding="utf-8")
    version = simlie.__version__  # pyproject reads it from there (dynamic)
    assert re.search(r"^cff-version: 1\.2\.0$", cff, re.M)
    assert re.search(rf'^version: "{re.escape(version)}"$', cff, re.M)
    for key in ("title", "authors", "message", "license"):
        assert re.search(rf"^{key}:", cff, re.M), key
    assert not re.search(r"^\s*(doi|url|repository-code|date-released):", cff, re.M)


def test_licence_page_shows_the_licence(site: Path) -> None:
    text = html.unescape(re.sub(r"<[^>]+>", "", _page(site, "licence")))
    first = (ROOT / "LICENSE").read_text().splitlines()
    assert first[0] in text and "Redistribution and use in source and binary forms" in text


#: The width of furo's content column (46em at 16 px) that images are shown at, at most.
COLUMN_PX = 736
#: Every figure of the figures and interpolation pages: (module, function, arguments).
FIGURE_CALLS = [
    ("plot_fig1_torus", "make_figure", ()),
    ("plot_fig2_earth", "make_figure", ()),
    ("plot_fig3_earth_sequence", "make_figure", ()),
    ("plot_branch_choice", "make_figure", ()),
    ("plot_junction", "make_figure", ()),
    ("plot_junction", "motion_figure", (("principal", "paper", "c2"),)),
    ("plot_junction", "velocity_figure", (("principal", "paper", "c2"),)),
]


@pytest.mark.parametrize(("module", "function", "args"), FIGURE_CALLS)
def test_figure_text_is_at_least_10_px_as_displayed(
    module: str, function: str, args: tuple[Any, ...]
) -> None:
    """At the docs' dpi and rcParams, scaled to the column, no text is below 10 px."""
    import importlib
    import runpy

    matplotlib = pytest.importorskip("matplotlib")
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.text import Text

    conf = runpy.run_path(str(DOCS / "conf.py"))
    dpi = conf["plot_formats"][0][1]
    with matplotlib.rc_context(conf["plot_rcparams"]):
        fig = getattr(importlib.import_module(f"paper_figures.{module}"), function)(*args)
        fig.canvas.draw()  # tick labels exist once drawn
        scale = min(1.0, COLUMN_PX / (fig.get_figwidth() * dpi))
        small = [
            (t.get_text(), round(t.get_fontsize() * dpi / 72 * scale, 1))
            for t in fig.findobj(Text)
            if t.get_visible() and t.get_text().strip() and t.get_fontsize() * dpi / 72 * scale < 10
        ]
        plt.close(fig)
    assert not small, f"{module}.{function}: text below 10 px as displayed: {small[:5]}"


# --- the errata as a paper reader cites them ------------------------------------------------

#: The paper's text (not in the repository); the quotes are checked against it when present.
PAPER_TEXT = Path(os.environ.get("PAPER_TEXT", "/work/shared/paper/sim-exponential-map-paper.txt"))


def _quote_pattern(quote: str) -> re.Pattern[str]:
    """The quote's words exactly (spaces ignored, as the text is flattened from PDF), each
    ``:math:`` role standing for at most 40 characters of the paper's flattened formula."""
    parts = re.split(r":math:`[^`]*`", quote)
    words = [re.escape(re.sub(r"\s+", "", p)) for p in parts]
    return re.compile(".{1,40}?".join(words), re.S)


def test_quote_pattern_fails_on_changed_words() -> None:
    text = re.sub(r"\s+", "", "Therefore, the eigenvalues\nof V are 1 and λ± iθj , for j = 1.")
    assert _quote_pattern("the eigenvalues of :math:`V` are 1 and :math:`x`, for").search(text)
    assert not _quote_pattern("the eigenvalues of :math:`V` are 0 and :math:`x`, for").search(text)


def test_errata_quote_the_paper_exactly() -> None:
    from derivations.errata import CITATIONS

    if not PAPER_TEXT.is_file():
        pytest.skip(f"the paper's text is not at {PAPER_TEXT} (set PAPER_TEXT)")
    text = re.sub(r"\s+", "", PAPER_TEXT.read_text(encoding="utf-8"))
    missing = [
        (c.key, q[:60]) for c in CITATIONS for q in c.quotes if not _quote_pattern(q).search(text)
    ]
    assert not missing, f"not the paper's words: {missing}"


def test_every_erratum_and_slip_is_cited() -> None:
    from derivations.errata import CITATIONS, SEVERITIES, TITLES, all_checks, collect, noted

    checks = all_checks()
    keys = [e.key for e in collect(checks)] + [n.key for n in noted(checks)]
    cited = [c.key for c in CITATIONS]
    assert sorted(cited) == sorted(keys) == sorted(TITLES)
    for c in CITATIONS:
        assert c.severity in SEVERITIES and c.quotes and c.correction, c.key
    # The one erratum measured on simlie's reconstruction of an unprinted construction.
    assert [c.key for c in CITATIONS if c.reconstruction] == ["c2-full-spline"]


def test_errata_page_renders_math_quotes_and_evidence(site: Path, manifest: dict[str, Any]) -> None:
    from derivations.errata import CITATIONS

    text = _page(site, "errata")
    assert MATH in text and "_static/mathjax/startup.js" in text
    body = text[text.index('<article role="main"') :]
    assert body.count("<blockquote>") >= sum(1 for c in CITATIONS)
    for key in manifest["errata"]:
        section = body[body.index(f'id="{make_id("erratum-" + key)}"') :]
        section = section[: section.index("</section>")]
        assert "Severity" in section and "Correction." in section, key
        assert "<table" in section, f"{key}: no evidence table"
    plain = html.unescape(re.sub(r"<[^>]+>", "", body))
    assert "Reconstruction." in plain
    for ascii_math in ("lam +- i theta_j", "int_0^1 |J_r(x(t))"):
        assert ascii_math not in plain, ascii_math


def test_derivation_headings_are_words_or_math(manifest: dict[str, Any]) -> None:
    """Every check's section has a short heading (docs/_ext/headings.py), not its ASCII
    title; and no heading is left for a check that no longer exists."""
    from headings import HEADINGS

    keys = {c["key"] for c in manifest["checks"]}
    assert not set(HEADINGS) - keys, f"headings of no check: {sorted(set(HEADINGS) - keys)}"
    missing = sorted(keys - set(HEADINGS))
    assert not missing, f"checks without a heading in docs/_ext/headings.py: {missing}"
    ascii_math = re.compile(r"\b(Omega|theta|lam|phi|psi|Gamma)\b|\^|==|->|\bint_")
    for key, text in HEADINGS.items():
        words = re.sub(r":math:`[^`]*`", "", text)
        assert not ascii_math.search(words), f"{key}: ASCII math in its heading {text!r}"
        assert len(words) <= 70, f"{key}: heading too long for the sidebar"


def test_every_public_name_has_an_api_section() -> None:
    """The API page files each public name under its topic (docs/_ext/api_sections.py's
    API_SECTIONS); a module split or a new public module must be placed there, not left to
    the catch-all "Other names"."""
    import api_page

    sections = dict(api_page.api_sections())
    placed = sorted(n for names in sections.values() for n in names)
    assert placed == sorted(simlie.__all__)
    assert "Other names" not in sections, sections.get("Other names")
