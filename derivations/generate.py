"""Write ``src/simlie/_generated`` from the kernels of :mod:`derivations.kernels`.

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
import difflib
import importlib
import importlib.util
import subprocess
import sys
from pathlib import Path

import sympy as sp
from sympy.printing.numpy import NumPyPrinter

from derivations import ROOT, SIMLIE_DIR
from derivations import kernels as K

OUT_DIR = SIMLIE_DIR / "_generated"
REGENERATE = "make generate"
RUFF = (sys.executable, "-m", "ruff")
#: The settings of [tool.ruff] in pyproject.toml, given explicitly and no configuration
#: file read: run from an installation (no pyproject.toml), ruff would otherwise format
#: to its defaults and sort every package of site-packages as first-party.
RUFF_SETTINGS = (
    "--isolated",
    "--line-length=100",
    "--target-version=py311",
    "--config=lint.isort.known-first-party=['simlie', 'derivations']",
    "--config=lint.isort.known-third-party=['numpy']",
)


class KernelPrinter(NumPyPrinter):
    """NumPy printer: numpy.hypot, float literals, generated helpers called by name."""

    def __init__(self) -> None:
        super().__init__({"allow_unknown_functions": True, "fully_qualified_modules": True})

    def _print_hypot(self, expr: sp.Expr) -> str:
        return f"numpy.hypot({self._print(expr.args[0])}, {self._print(expr.args[1])})"

    def _print_quotient(self, expr: sp.Expr) -> str:
        # Parenthesized whole: in a product a * quotient(b, c) the division comes first.
        return f"(({self._print(expr.args[0])}) / ({self._print(expr.args[1])}))"

    def _print_Rational(self, expr: sp.Rational) -> str:
        # Correctly rounded: Python's int / int true division.
        return repr(int(expr.p) / int(expr.q))

    def _print_Half(self, expr: sp.Rational) -> str:
        return "0.5"

    def _print_Integer(self, expr: sp.Integer) -> str:
        return f"{int(expr)}.0" if expr not in (0, 1, -1, 2) else str(int(expr))

    def _print_Abs(self, expr: sp.Expr) -> str:
        return f"numpy.abs({self._print(expr.args[0])})"


def _print_assign(printer: KernelPrinter, target: sp.Symbol, expr: sp.Expr) -> str:
    return f"    {target.name} = {printer.doprint(expr)}"


def _emit_branch(printer: KernelPrinter, step: K.Branch, index: int, arrays: set) -> list[str]:
    """Each side evaluated only on its own elements (masked), then merged.

    A side with no elements is skipped, except on the kernel's first call for its argument
    dtypes (``_known is None``), which evaluates both and records each target's dtype
    (NumPy's promotion depends on dtypes, not values, so the record holds for every later
    call with those dtypes): the result never depends on which sides a batch happens to
    use.  Without the skip, a side's series of some hundred array operations costs as much
    on zero elements as on thousands (per-call overhead).
    """
    m = f"_mask{index}"
    has = {"t": f"_t{index}", "f": f"_f{index}"}
    count = f"_n{index}"
    lines = [
        f"    {m} = {printer.doprint(step.cond)}",
        f"    {count} = numpy.count_nonzero({m})",
        f"    {has['t']} = _known is None or {count} > 0",
        f"    {has['f']} = _known is None or {count} < {m}.size",
    ]
    sides = []
    for tag, exprs, sel in (("t", step.then_exprs, m), ("f", step.else_exprs, f"_not{index}")):
        body = [f"    _not{index} = ~{m}"] if tag == "f" else []
        used = sorted(set().union(*(e.free_symbols for e in exprs)) & arrays, key=str)
        subs = {s: sp.Symbol(f"_{s.name}_{tag}{index}", **s.assumptions0) for s in used}
        body += [f"    {subs[s].name} = {s.name}[{sel}]" for s in used]
        replacements, reduced = sp.cse(
            [e.xreplace(subs) for e in exprs],
            symbols=sp.numbered_symbols(f"_c{index}{tag}"),
            order="canonical",
        )
        body += [_print_assign(printer, s, e) for s, e in replacements]
        vals = []
        for k, e in enumerate(reduced):
            name = f"_v{index}{tag}{k}"
            body.append(f"    {name} = {printer.doprint(e)}")
            vals.append(name)
        lines += [f"    if {has[tag]}:", *("    " + line for line in body)]
        sides.append(vals)
    lines.append("    if _known is None:")
    lines += [
        f'        _dtypes["{target.name}"] = numpy.result_type({sides[0][k]}, {sides[1][k]})'
        for k, target in enumerate(step.targets)
    ]
    lines += [
        f'    {target.name} = numpy.empty({m}.shape, dtype=_dtypes["{target.name}"])'
        for target in step.targets
    ]
    for side, tag, sel in ((0, "t", m), (1, "f", f"_not{index}")):
        lines.append(f"    if {has[tag]}:")
        lines += [
            f"        {target.name}[{sel}] = {sides[side][k]}"
            for k, target in enumerate(step.targets)
        ]
    return lines


def used_after_steps(kernel: K.Kernel) -> dict[int, set[sp.Basic]]:
    """used_after[i]: the symbols read by steps i, i+1, ... and by the outputs (a target
    not in used_after[i + 1] only feeds its own block and is inlined away)."""
    used: dict[int, set[sp.Basic]] = {len(kernel.steps): set()}
    for out in kernel.outputs:
        used[len(kernel.steps)] |= out.free_symbols
    for i in range(len(kernel.steps) - 1, -1, -1):
        used[i] = used[i + 1].union(*(e.free_symbols for e in K.step_expressions(kernel.steps[i])))
    return used


def emit_kernel(kernel: K.Kernel) -> str:
    """Python source of one kernel function."""
    printer = KernelPrinter()
    args = ", ".join(f"{s.name}: Any" for s in kernel.inputs)
    outs = ", ".join(kernel.output_names)
    single = len(kernel.outputs) == 1
    returns = outs if single else f"({outs})"
    lines = [
        f"def {kernel.name}({args}) -> Any:",
        f'    """{kernel.summary}',
        "",
        f"    From ``{kernel.source}``.",
        "    Arguments are 1-D arrays of one length (complex where the math is complex);",
        f"    returns ``{returns}``.",
        '    """',
    ]
    arrays = set(kernel.inputs)
    pending: list[tuple[sp.Symbol, sp.Expr]] = []
    branched = any(isinstance(step, K.Branch) for step in kernel.steps)
    if branched:
        key = ", ".join([f'"{kernel.name}"', *(f"{s.name}.dtype" for s in kernel.inputs)])
        lines += [
            f"    _key = ({key})",
            "    _known = _BRANCH_DTYPES.get(_key)",
            "    _dtypes = {} if _known is None else _known",
        ]

    def flush(tag: int) -> None:
        # Consecutive assignments share their common subexpressions.
        if not pending:
            return
        # Inline the block's own targets first: otherwise a common subexpression that uses
        # an earlier target of the block would be hoisted above that target's definition.
        inlined: dict[sp.Symbol, sp.Expr] = {}
        for target, expr in pending:
            inlined[target] = expr.xreplace(inlined)
        replacements, reduced = sp.cse(
            list(inlined.values()), symbols=sp.numbered_symbols(f"_s{tag}_"), order="canonical"
        )
        lines.extend(_print_assign(printer, s, e) for s, e in replacements)
        # Targets that only fed later steps of this block are inlined away.
        needed = used_after[tag]
        lines.extend(
            _print_assign(printer, t, e)
            for t, e in zip(inlined, reduced, strict=True)
            if t in needed
        )
        pending.clear()

    used_after = used_after_steps(kernel)

    for i, step in enumerate(kernel.steps):
        if isinstance(step, K.Branch):
            flush(i)
            lines += _emit_branch(printer, step, i, arrays)
            arrays |= set(step.targets)
        else:
            pending.append(step)
            arrays.add(step[0])
    flush(len(kernel.steps))
    replacements, reduced = sp.cse(
        list(kernel.outputs), symbols=sp.numbered_symbols("_x"), order="canonical"
    )
    lines += [_print_assign(printer, s, e) for s, e in replacements]
    if branched:
        lines += ["    if _known is None:", "        _BRANCH_DTYPES[_key] = _dtypes"]
    values = ", ".join(printer.doprint(e) for e in reduced)
    lines.append(f"    return {values}" if single else f"    return ({values},)")
    return "\n".join(lines) + "\n"


HEADER = '''"""{title}

GENERATED FILE -- DO NOT EDIT.
Generated by ``python -m derivations.generate`` from ``{source}``
with SymPy {sympy}.  Regenerate with ``{regen}``;
a test fails if this file differs from what the derivations produce.
"""

'''


#: Generated files: name -> (title, derivation module).  The module defines
#: ``generated_kernels() -> tuple[Kernel, ...]`` and may define ``GENERATED_IMPORTS`` (source
#: lines, e.g. importing phi and psi from the sim3 file).  Modules not present yet are skipped.
FILES: dict[str, tuple[str, str]] = {
    "sim3.py": (
        "SIM(3) kernels: exp, log, V, V^-1 and the scalar functions phi, psi.",
        "derivations.kernels",
    ),
    "sim3_jacobians.py": ("SIM(3) Jacobians of exp and their inverses.", "derivations.jacobians"),
    "sim2.py": ("SIM(2) and SIM(1) kernels: exp, log, V, V^-1.", "derivations.sim2"),
    "hermite.py": (
        "The cubic Hermite pieces of the c2 spline and their end accelerations.",
        "derivations.hermite",
    ),
}


def _present(module: str) -> bool:
    return importlib.util.find_spec(module) is not None


def render_module(title: str, module_name: str) -> str:
    """The text of one generated file."""
    module = importlib.import_module(module_name)
    kernels = module.generated_kernels()
    body = [
        HEADER.format(title=title, source=module_name, sympy=sp.__version__, regen=REGENERATE),
        "from typing import Any\n\nimport numpy\n",  # dropped below when unused
        getattr(module, "GENERATED_IMPORTS", ""),
        "\n",
    ]
    constants: dict[str, float] = {}
    for kernel in kernels:
        constants.update(kernel.constants)
    for name, value in sorted(constants.items()):
        body.append(f"#: derived in derivations.kernel_series\n{name} = {value!r}\n")
    if any(isinstance(s, K.Branch) for k in kernels for s in k.steps):
        body.append(
            "#: The dtype of each branch target, per kernel and argument dtypes, recorded on "
            "the first call\n#: (see derivations.generate._emit_branch).\n"
            "_BRANCH_DTYPES: dict[tuple[Any, ...], dict[str, Any]] = {}\n"
        )
    body.append("\n")
    for k in kernels:
        names = ", ".join(f'"{n}"' for n in k.output_names)
        body += [
            emit_kernel(k) + "\n\n",
            f"#: The names of what {k.name} returns, in order.\n"
            f"{k.name.upper()}_OUTPUTS = ({names},)\n\n\n",
        ]
    text = "".join(body)
    if "numpy." not in text.split("import numpy\n", 1)[1]:
        text = text.replace("import numpy\n", "", 1)
    return text


def render_sim3() -> str:
    """The text of ``_generated/sim3.py``."""
    return render_module(*FILES["sim3.py"])


def render_angle() -> str:
    """The text of ``_generated/angle.py``: the constants of the angle reduction."""
    from derivations import angle_reduction

    body = [
        HEADER.format(
            title="Constants of the reduction of the rotation angle mod 2 pi.",
            source="derivations.angle_reduction",
            sympy=sp.__version__,
            regen=REGENERATE,
        )
    ]
    for name, (value, comment) in angle_reduction.generated_constants().items():
        body.append(f"#: {comment}\n{name} = {value!r}\n")
    return "".join(body)


def render_init() -> str:
    return HEADER.format(
        title="Kernels generated from the derivations.",
        source="derivations.kernels",
        sympy=sp.__version__,
        regen=REGENERATE,
    )


def ruff_format(source: str, filename: str) -> str:
    """Format with the pinned ruff (same result everywhere)."""
    stdin = ("--stdin-filename", filename, "-")
    proc = subprocess.run(
        [*RUFF, "format", *RUFF_SETTINGS[:3], *stdin],
        input=source,
        capture_output=True,
        text=True,
        check=True,
        cwd=ROOT,
    )
    # Import sorting is a lint rule, not a format rule: apply it too, so the output is
    # exactly what `ruff check` accepts.
    fixed = subprocess.run(
        [*RUFF, "check", *RUFF_SETTINGS, "--select=I", "--fix", "--quiet", *stdin],
        input=proc.stdout,
        capture_output=True,
        text=True,
        check=False,
        cwd=ROOT,
    )
    return fixed.stdout


def render_all() -> dict[str, str]:
    """Every generated file: name -> formatted text (the C99 kernel under ``c/``)."""
    from derivations import generate_c

    out = {"__init__.py": ruff_format(render_init(), "__init__.py")}
    out["angle.py"] = ruff_format(render_angle(), "angle.py")
    for name, (title, module) in FILES.items():
        if _present(module):
            out[name] = ruff_format(render_module(title, module), name)
    out.update({f"{C_DIR}/{name}": text for name, text in generate_c.render().items()})
    return out


#: The C99 kernel's folder in ``OUT_DIR`` (data, not a Python package).
C_DIR = "c"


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
        from derivations import generate_c

        return generate_c.render()
    else:
        files = render_all()
    return files if target is None else {n: t for n, t in files.items() if "/" not in n}


def write(out_dir: Path = OUT_DIR) -> list[Path]:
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
    chunks = []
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


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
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


if __name__ == "__main__":
    raise SystemExit(main())
