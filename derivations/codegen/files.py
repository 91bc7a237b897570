"""The generated files: rendering every target, writing them, diffing the committed ones.

``src/simlie/_generated`` holds the NumPy modules at its top level and the C99 kernel in
:data:`C_DIR`; :data:`derivations.codegen.registry.MODULES` and ``registry.C`` say what is
in them.
"""

from __future__ import annotations

import difflib
from pathlib import Path

from derivations import ROOT as ROOT
from derivations import SIMLIE_DIR
from derivations.codegen.format import ruff_format

OUT_DIR = SIMLIE_DIR / "_generated"
#: The C99 kernel's folder in ``OUT_DIR`` (data, not a Python package).
C_DIR = "c"


def render_numpy() -> dict[str, str]:
    """The NumPy target's files: name -> formatted text."""
    from derivations.codegen import registry
    from derivations.codegen.backends import numpy as backend

    out = {"__init__.py": ruff_format(backend.render_init(registry.PACKAGE_SOURCE), "__init__.py")}
    angle = registry.ANGLE
    text = backend.render_constants(angle.title, angle.source, angle.table())
    out[angle.name] = ruff_format(text, angle.name)
    for module in registry.MODULES:
        text = backend.render_module(module.title, module.source, module.kernels(), module.imports)
        out[module.name] = ruff_format(text, module.name)
        backend.check_function_lengths(out[module.name], module.name)
    return out


def render_xp() -> dict[str, str]:
    """The array-API target's module: name -> formatted text (in ``OUT_DIR``)."""
    from derivations.codegen import registry
    from derivations.codegen.backends import numpy as numpy_backend
    from derivations.codegen.backends import xp

    module = registry.XP
    text = ruff_format(xp.render_module(module.title, module.source, module.kernels()), module.name)
    numpy_backend.check_function_lengths(text, module.name)
    return {module.name: text}


def render_c() -> dict[str, str]:
    """The C99 target's files: name -> text."""
    from derivations.codegen import registry
    from derivations.codegen.backends import c

    return c.render(registry.C)


def render_all() -> dict[str, str]:
    """Every generated file: name -> formatted text (the C99 kernel under ``c/``)."""
    out = render_numpy()
    out.update(render_xp())
    out.update({f"{C_DIR}/{name}": text for name, text in render_c().items()})
    return out


def cached_render_all(*, fresh: bool = False) -> dict[str, str]:
    """:func:`render_all` through :mod:`derivations._cache` (``fresh``: rendered anew and
    the cache refreshed)."""
    from derivations import _cache

    return _cache.cached("render-all", render_all, fresh=fresh)


def target_files(target: str | None = None, *, cached: bool = False) -> dict[str, str]:
    """The files of one target, named relative to its folder: ``"numpy"`` (the modules,
    in ``OUT_DIR``), ``"c"`` (in ``OUT_DIR / C_DIR``), or ``None`` for all of them;
    ``cached``: from :func:`cached_render_all`."""
    if cached:
        files = cached_render_all()
        if target == "c":
            return {n.split("/", 1)[1]: t for n, t in files.items() if n.startswith(f"{C_DIR}/")}
    elif target == "c":
        return render_c()
    else:
        files = render_all()
    return files if target is None else {n: t for n, t in files.items() if "/" not in n}


def write(out_dir: Path = OUT_DIR) -> list[Path]:
    """Write every generated file under ``out_dir``; returns the paths written."""
    out_dir.mkdir(parents=True, exist_ok=True)
    written = []
    for name, text in render_all().items():
        path = out_dir / name
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(text)
        written.append(path)
    return written


def present_files(out_dir: Path = OUT_DIR, target: str | None = None) -> set[str]:
    """The files now in ``out_dir`` that ``target`` (as in :func:`target_files`) would own,
    named as there; Python's byte-code caches are not counted."""
    if not out_dir.is_dir():
        return set()
    names = {
        p.relative_to(out_dir).as_posix()
        for p in out_dir.rglob("*")
        if p.is_file() and "__pycache__" not in p.parts and p.suffix != ".pyc"
    }
    # The NumPy target owns the top-level files only; the C folder is the "c" target's.
    return names if target is None else {n for n in names if "/" not in n}


def diff_against(
    out_dir: Path = OUT_DIR, target: str | None = None, *, cached: bool = False
) -> str:
    """Unified diff between the committed files and a fresh generation ('' if equal);
    ``target`` and ``cached`` as in :func:`target_files` (``out_dir`` is then that
    target's folder). A file in ``out_dir`` that the generator does not produce shows as
    deleted."""
    expected = target_files(target, cached=cached)
    chunks: list[str] = []
    for name in sorted(present_files(out_dir, target) - set(expected)):
        chunks += difflib.unified_diff(
            (out_dir / name).read_text(errors="replace").splitlines(keepends=True) or ["\n"],
            [],
            fromfile=f"committed/{name}",
            tofile=f"regenerated/{name} (not produced by the generator: remove it)",
        )
    for name, text in expected.items():
        path = out_dir / name
        old = path.read_text() if path.exists() else ""
        if old != text:
            chunks += difflib.unified_diff(
                old.splitlines(keepends=True),
                text.splitlines(keepends=True),
                fromfile=f"committed/{name}",
                tofile=f"regenerated/{name}",
            )
    return "".join(chunks)
