"""Measure what overflows the text column of the built site, in headless Chromium.

Every page of a built site (``make docs``: ``docs/_build/html``) is served from a local
HTTP server, opened in headless Chromium at each width (1300 and 900 px by default), and,
once MathJax has typeset it and the fonts have loaded, measured:

* every display equation (MathJax's ``mjx-container[display]``): its typeset width against
  the width of the text column (the content box of furo's ``article``);
* every other element of the column (tables, code blocks, figures, field lists) whose box
  sticks out of the column; an element inside a box that scrolls sideways and itself fits
  (a wide table in furo's ``table-wrapper``, a long line in a code block) does not count:
  the reader scrolls that box, not the page;
* MathJax's own errors (``mjx-merror``).

The browser is Debian's ``chromium`` with ``chromedriver``, driven by Selenium (never a
downloaded browser).  ``tests/test_docs_browser.py`` runs this on the site it builds;
run alone it prints the overflows and writes their counts per page::

    python docs/overflow.py docs/_build/html --json benchmarks/results/overflow_after.json
"""

from __future__ import annotations

import argparse
import functools
import http.server
import json
import shutil
import socketserver
import sys
import threading
from collections.abc import Iterator
from contextlib import contextmanager
from dataclasses import asdict, dataclass
from pathlib import Path
from typing import Any

#: Viewport widths (CSS px) the site is measured at: furo's three-column layout (1300) and
#: its layout without the table of contents on the right (900, the navigation collapsed).
WIDTHS = (1300, 900)
HEIGHT = 1000
#: How long one page may take to load and typeset (MathJax on the longest page: ~2 s).
PAGE_SECONDS = 60
#: A rendering tolerance: sub-pixel rounding of the boxes.
SLACK_PX = 0.5

CHROMIUM = ("chromium", "chromium-browser", "google-chrome")
CHROMEDRIVER = ("chromedriver",)

#: The measurement, run in the page once MathJax and the fonts are ready.
MEASURE_JS = r"""
const done = arguments[arguments.length - 1];
const slack = arguments[0];
const mj = window.MathJax;
const typeset = mj && mj.startup && mj.startup.promise ? mj.startup.promise : Promise.resolve();
typeset.then(() => document.fonts.ready).then(() => {
  const article = document.querySelector('article[role="main"]');
  if (!article) { done({column: null, items: [], errors: 0, equations: 0}); return; }
  const style = getComputedStyle(article);
  const box = article.getBoundingClientRect();
  const left = box.left + parseFloat(style.paddingLeft);
  const right = box.right - parseFloat(style.paddingRight);
  const column = right - left;
  const where = (el) => {
    const s = el.closest('section[id], section');
    const sid = s ? (s.id || (s.querySelector('[id]') || {}).id || '') : '';
    const h = s ? s.querySelector('h1, h2, h3, h4') : null;
    return {section: sid, heading: h ? h.textContent.replace(/[\u00b6#]\s*$/, '').trim() : ''};
  };
  const tex = (el) => {
    try {
      const items = mj.startup.document.getMathItemsWithin(el);
      return items.length ? String(items[0].math) : '';
    } catch (e) { return ''; }
  };
  const items = [];
  const displays = Array.from(article.querySelectorAll('mjx-container[display="true"]'));
  displays.forEach((c, i) => {
    const m = c.querySelector('mjx-math') || c;
    const w = m.getBoundingClientRect().width;
    if (w > column + slack) {
      items.push(Object.assign({kind: 'equation', index: i + 1, width: w, column: column,
                                tex: tex(c).trim().slice(0, 160)}, where(c)));
    }
  });
  // Other boxes sticking out of the column, outermost only; a box inside a fitting
  // sideways-scrolling ancestor is fine (the reader scrolls that box).
  const scrollsInside = (el) => {
    for (let p = el.parentElement; p && p !== article; p = p.parentElement) {
      const ox = getComputedStyle(p).overflowX;
      if ((ox === 'auto' || ox === 'scroll' || ox === 'hidden') &&
          contentRight(p) <= right + slack) return true;
    }
    return false;
  };
  const reported = [];
  // The content box: furo pads headings with a negative margin for the target highlight.
  const contentRight = (el) => {
    const s = getComputedStyle(el);
    return el.getBoundingClientRect().right - parseFloat(s.paddingRight) -
      parseFloat(s.borderRightWidth);
  };
  for (const el of article.querySelectorAll('*')) {
    if (el.closest('mjx-container')) continue;
    const r = el.getBoundingClientRect();
    if (r.width === 0 || contentRight(el) <= right + slack) continue;
    if (reported.some((p) => p.contains(el)) || scrollsInside(el)) continue;
    reported.push(el);
    const kind = el.closest('table') ? 'table'
      : (el.closest('pre') ? 'code' : el.tagName.toLowerCase());
    const text = (el.textContent || '').replace(/\s+/g, ' ').trim().slice(0, 80);
    items.push(Object.assign({kind: kind, index: reported.length, column: column,
                              width: contentRight(el) - left, tex: text}, where(el)));
  }
  done({column: column, items: items, equations: displays.length,
        errors: article.querySelectorAll('mjx-merror').length,
        page_width: document.scrollingElement.scrollWidth, viewport: window.innerWidth});
}).catch((e) => done({error: String(e)}));
"""


@dataclass(frozen=True)
class Overflow:
    """One box wider than the text column."""

    page: str
    viewport: int
    kind: str  # "equation", "table", "code", or the tag name of another element
    index: int  # the equation's number on the page (1-based), or the box's
    width: float  # its width from the column's left edge, CSS px
    column: float  # the column's width, CSS px
    section: str  # the id of the section holding it
    heading: str
    tex: str  # the start of its TeX (equations) or text

    def line(self) -> str:
        what = f"equation {self.index}" if self.kind == "equation" else f"{self.kind} {self.index}"
        return (
            f"{self.page} @ {self.viewport}px: {what} in #{self.section} ({self.heading!r}): "
            f"{self.width:.0f} px in a {self.column:.0f} px column: {self.tex[:90]!r}"
        )


@dataclass(frozen=True)
class PageResult:
    page: str
    viewport: int
    column: float | None
    equations: int
    math_errors: int
    overflows: tuple[Overflow, ...]


def find_browser() -> tuple[str, str] | str:
    """(chromium, chromedriver) paths, or why the measurement cannot run."""
    try:
        import selenium  # noqa: F401
    except ImportError:
        return "selenium is not installed (pip install '.[dev]')"
    browser = next((p for p in map(shutil.which, CHROMIUM) if p), None)
    driver = next((p for p in map(shutil.which, CHROMEDRIVER) if p), None)
    if browser is None or driver is None:
        missing = " and ".join(
            n for n, p in (("chromium", browser), ("chromedriver", driver)) if not p
        )
        return (
            f"no {missing} on PATH (Debian: apt-get install chromium chromium-driver); "
            "the docs' overflow check needs a real browser"
        )
    return browser, driver


def site_pages(site: Path) -> list[str]:
    """The built pages, relative to the site (not the search index, static files or the
    derivations' source listings, whose code boxes scroll sideways)."""
    skip = {"_static", "_sources", "_images", "_simlie", "_downloads", "_modules"}
    pages = [
        p.relative_to(site).as_posix()
        for p in sorted(site.rglob("*.html"))
        if not skip & set(p.relative_to(site).parts)
    ]
    return pages


@contextmanager
def serve(site: Path) -> Iterator[str]:
    """The site on an HTTP server at 127.0.0.1 (fonts and scripts load as on a web host)."""

    class Quiet(http.server.SimpleHTTPRequestHandler):
        def log_message(self, format: str, *args: Any) -> None:
            pass

    handler = functools.partial(Quiet, directory=str(site))
    with socketserver.ThreadingTCPServer(("127.0.0.1", 0), handler) as httpd:
        httpd.daemon_threads = True
        thread = threading.Thread(target=httpd.serve_forever, daemon=True)
        thread.start()
        try:
            yield f"http://127.0.0.1:{httpd.server_address[1]}/"
        finally:
            httpd.shutdown()


@contextmanager
def chromium(browser: str, driver_path: str) -> Iterator[Any]:
    """Headless Chromium through chromedriver (no download: both paths are given)."""
    from selenium import webdriver
    from selenium.webdriver.chrome.service import Service

    options = webdriver.ChromeOptions()
    options.binary_location = browser
    for arg in (
        "--headless=new",
        "--no-sandbox",  # CI runs as root, where Chromium's sandbox cannot start
        "--disable-dev-shm-usage",
        "--disable-gpu",
        "--hide-scrollbars",
        "--force-device-scale-factor=1",
        f"--window-size={WIDTHS[0]},{HEIGHT}",
    ):
        options.add_argument(arg)
    drv = webdriver.Chrome(service=Service(executable_path=driver_path), options=options)
    try:
        drv.set_script_timeout(PAGE_SECONDS)
        drv.set_page_load_timeout(PAGE_SECONDS)
        yield drv
    finally:
        drv.quit()


def set_viewport(drv: Any, width: int) -> None:
    drv.execute_cdp_cmd(
        "Emulation.setDeviceMetricsOverride",
        {"width": width, "height": HEIGHT, "deviceScaleFactor": 1, "mobile": False},
    )


def measure_page(drv: Any, base: str, page: str, width: int) -> PageResult:
    drv.get(base + page)
    data = drv.execute_async_script(MEASURE_JS, SLACK_PX)
    if "error" in data:
        raise RuntimeError(f"{page} @ {width}px: the measurement failed: {data['error']}")
    if data["column"] is not None and data["viewport"] != width:
        raise RuntimeError(f"{page}: viewport {data['viewport']} px, not {width}")
    found = tuple(Overflow(page=page, viewport=width, **item) for item in data["items"])
    return PageResult(page, width, data["column"], data["equations"], data["errors"], found)


def measure_site(
    site: Path, widths: tuple[int, ...] = WIDTHS, pages: list[str] | None = None
) -> list[PageResult]:
    """Every page at every width (raises if no browser: see :func:`find_browser`)."""
    found = find_browser()
    if isinstance(found, str):
        raise RuntimeError(found)
    pages = site_pages(site) if pages is None else pages
    results = []
    with serve(site) as base, chromium(*found) as drv:
        for width in widths:
            set_viewport(drv, width)
            results += [measure_page(drv, base, page, width) for page in pages]
    return results


def counts(results: list[PageResult]) -> dict[str, dict[str, int]]:
    """page -> {"1300": overflowing equations, "1300 other": other boxes, ...}."""
    out: dict[str, dict[str, int]] = {}
    for r in results:
        row = out.setdefault(r.page, {})
        eq = sum(1 for o in r.overflows if o.kind == "equation")
        row[f"{r.viewport} equations"] = eq
        row[f"{r.viewport} other"] = len(r.overflows) - eq
        row["display equations"] = r.equations
    return out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("site", type=Path, help="the built site (docs/_build/html)")
    parser.add_argument("--json", type=Path, help="write the counts per page here")
    parser.add_argument("--width", type=int, action="append", help="viewport width(s)")
    args = parser.parse_args(argv)
    widths = tuple(args.width) if args.width else WIDTHS
    results = measure_site(args.site, widths)
    for r in results:
        for o in r.overflows:
            print(o.line())
    table = counts(results)
    total = {w: sum(len(r.overflows) for r in results if r.viewport == w) for w in widths}
    print("overflows per width:", total)
    if args.json:
        payload = {
            "widths": list(widths),
            "pages": table,
            "total": {str(w): n for w, n in total.items()},
            "overflows": [asdict(o) for r in results for o in r.overflows],
        }
        args.json.write_text(json.dumps(payload, indent=1) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
