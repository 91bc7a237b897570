"""The command line of the generator: ``python -m derivations.generate``.

Usage::

    python -m derivations.generate          # rewrite the generated files
    python -m derivations.generate --check  # exit 1 with a diff if they would change
    python -m derivations.generate --check --fresh  # the same, rendering anew

``--check`` compares the committed files with the rendering kept by
:mod:`derivations._cache` for the current sources (rendered there if missing).

Output is deterministic: SymPy is pinned (pyproject.toml), common subexpressions are
eliminated in canonical order, and the result is passed through the pinned ruff formatter.
"""

from __future__ import annotations

import argparse
import sys

from derivations.codegen.files import ROOT, cached_render_all, diff_against, write
from derivations.codegen.format import REGENERATE


def main(argv: list[str] | None = None) -> int:
    """Run the generator; returns the exit status."""
    parser = argparse.ArgumentParser(description=(__doc__ or "").splitlines()[0])
    parser.add_argument("--check", action="store_true", help="fail with a diff if stale")
    parser.add_argument(
        "--fresh", action="store_true", help="with --check: render anew, not from the cache"
    )
    args = parser.parse_args(argv)
    if args.check:
        cached_render_all(fresh=args.fresh)  # --fresh: render now, then diff that
        diff = diff_against(cached=True)
        if diff:
            sys.stdout.write(diff)
            print(f"\nGenerated code is stale: run {REGENERATE}", file=sys.stderr)
            return 1
        print("generated code is up to date")
        return 0
    for path in write():
        print(f"wrote {path.relative_to(ROOT)}")
    return 0
