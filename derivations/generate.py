"""Write ``src/simlie/_generated`` from the derivations (the generator's entry point).

Usage::

    python -m derivations.generate          # rewrite the generated files
    python -m derivations.generate --check  # exit 1 with a diff if they would change
    python -m derivations.generate --check --fresh  # the same, rendering anew

The generator itself is :mod:`derivations.codegen` (IR, registry, backends, files, CLI);
this module keeps the command and the names the ``simlie generate`` command and
``python -m derivations`` use.
"""

from __future__ import annotations

from derivations.codegen.cli import main
from derivations.codegen.files import (
    C_DIR,
    OUT_DIR,
    cached_render_all,
    diff_against,
    render_all,
    target_files,
    write,
)
from derivations.codegen.format import REGENERATE

__all__ = [
    "C_DIR",
    "OUT_DIR",
    "REGENERATE",
    "cached_render_all",
    "diff_against",
    "main",
    "render_all",
    "target_files",
    "write",
]

if __name__ == "__main__":
    raise SystemExit(main())
