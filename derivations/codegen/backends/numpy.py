"""The NumPy target: each kernel as a Python function over 1-D arrays.

A branch evaluates each side on its own elements only (masked), consecutive assignments
share their common subexpressions (canonical CSE order), and the module text goes through
the pinned ruff formatter (:func:`derivations.codegen.files.ruff_format`).

A kernel whose body would run past :data:`MAX_BODY_LINES` is printed as a chain of
private part functions (:mod:`derivations.codegen.backends.numpy_split`): the same
statements in the same order, so the results are the same bit for bit; the entry point
keeps its name and signature.
"""

from __future__ import annotations

import ast
from typing import Any

import sympy as sp
from sympy.printing.numpy import NumPyPrinter

from derivations.codegen.backends import numpy_split as split
from derivations.codegen.format import HEADER, REGENERATE
from derivations.codegen.ir import (
    Branch,
    Kernel,
    branch_side_inputs,
    has_branches,
    inline_block,
    used_after_steps,
)

#: A kernel body estimated longer than this (formatted lines) is split into parts of at
#: most PART_LINES each: no generated function reaches a thousand lines.
MAX_BODY_LINES = 800
PART_LINES = 400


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

    def text(self, expr: sp.Basic) -> str:
        """``expr`` as Python source."""
        return str(self.doprint(expr))


def _assign(printer: KernelPrinter, target: sp.Symbol, expr: sp.Expr) -> str:
    return f"    {target.name} = {printer.text(expr)}"


def _branch_side(
    printer: KernelPrinter, exprs: tuple[sp.Expr, ...], arrays: set[sp.Basic], tag: str, index: int
) -> tuple[list[str], list[str]]:
    """The statements of one side of branch ``index`` on its own elements, and the names
    of its values (one per target)."""
    sel = f"_mask{index}" if tag == "t" else f"_not{index}"
    body = [f"    _not{index} = ~_mask{index}"] if tag == "f" else []
    subs = branch_side_inputs(exprs, arrays, tag, index)
    body += [f"    {copy.name} = {s.name}[{sel}]" for s, copy in subs.items()]
    replacements, reduced = sp.cse(
        [e.xreplace(subs) for e in exprs],
        symbols=sp.numbered_symbols(f"_c{index}{tag}"),
        order="canonical",
    )
    body += [_assign(printer, s, e) for s, e in replacements]
    values = []
    for k, e in enumerate(reduced):
        name = f"_v{index}{tag}{k}"
        body.append(f"    {name} = {printer.text(e)}")
        values.append(name)
    return body, values


def _emit_branch(
    printer: KernelPrinter, step: Branch, index: int, arrays: set[sp.Basic]
) -> list[str]:
    """Each side evaluated only on its own elements (masked), then merged.

    A side with no elements is skipped, except on the kernel's first call for its argument
    dtypes (``_known is None``), which evaluates both and records each target's dtype
    (NumPy's promotion depends on dtypes, not values, so the record holds for every later
    call with those dtypes): the result never depends on which sides a batch happens to
    use.  Without the skip, a side's series of some hundred array operations costs as much
    on zero elements as on thousands (per-call overhead).
    """
    m, count = f"_mask{index}", f"_n{index}"
    has = {"t": f"_t{index}", "f": f"_f{index}"}
    lines = [
        f"    {m} = {printer.text(step.cond)}",
        f"    {count} = numpy.count_nonzero({m})",
        f"    {has['t']} = _known is None or {count} > 0",
        f"    {has['f']} = _known is None or {count} < {m}.size",
    ]
    sides = []
    for tag, exprs in (("t", step.then_exprs), ("f", step.else_exprs)):
        body, values = _branch_side(printer, exprs, arrays, tag, index)
        lines += [f"    if {has[tag]}:", *("    " + line for line in body)]
        sides.append(values)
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


def _flush(
    printer: KernelPrinter,
    pending: list[tuple[sp.Symbol, sp.Expr]],
    tag: int,
    needed: set[sp.Basic],
) -> list[list[str]]:
    """The statements of a block of consecutive assignments (one per unit): their common
    subexpressions, then the targets read after the block (the others are inlined away)."""
    if not pending:
        return []
    inlined = inline_block(pending)
    replacements, reduced = sp.cse(
        list(inlined.values()), symbols=sp.numbered_symbols(f"_s{tag}_"), order="canonical"
    )
    units = [[_assign(printer, s, e)] for s, e in replacements]
    units += [
        [_assign(printer, t, e)] for t, e in zip(inlined, reduced, strict=True) if t in needed
    ]
    pending.clear()
    return units


def _body_units(printer: KernelPrinter, kernel: Kernel) -> list[list[str]]:
    """The kernel's statements up to its outputs, one unit (list of lines) per statement
    that a split may not cut: an assignment, or a whole branch."""
    arrays: set[sp.Basic] = set(kernel.inputs)
    pending: list[tuple[sp.Symbol, sp.Expr]] = []
    used_after = used_after_steps(kernel)
    units: list[list[str]] = []
    for i, step in enumerate(kernel.steps):
        if isinstance(step, Branch):
            units += _flush(printer, pending, i, used_after[i])
            units.append(_emit_branch(printer, step, i, arrays))
            arrays |= set(step.targets)
        else:
            pending.append(step)
            arrays.add(step[0])
    units += _flush(printer, pending, len(kernel.steps), used_after[len(kernel.steps)])
    return units


def _signature(kernel: Kernel) -> list[str]:
    """The def line and docstring of a kernel's entry point."""
    args = ", ".join(f"{s.name}: Any" for s in kernel.inputs)
    outs = ", ".join(kernel.output_names)
    returns = outs if len(kernel.outputs) == 1 else f"({outs})"
    return [
        f"def {kernel.name}({args}) -> Any:",
        f'    """{kernel.summary}',
        "",
        f"    From ``{kernel.source}``.",
        "    Arguments are 1-D arrays of one length (complex where the math is complex);",
        f"    returns ``{returns}``.",
        '    """',
    ]


def _prologue(kernel: Kernel) -> list[str]:
    """The dtype record lookup of a kernel with branches (see :func:`_emit_branch`)."""
    key = ", ".join([f'"{kernel.name}"', *(f"{s.name}.dtype" for s in kernel.inputs)])
    return [
        f"    _key = ({key})",
        "    _known = _BRANCH_DTYPES.get(_key)",
        "    _dtypes = {} if _known is None else _known",
    ]


RECORD = ["    if _known is None:", "        _BRANCH_DTYPES[_key] = _dtypes"]


def emit_kernel(kernel: Kernel) -> str:
    """Python source of one kernel: its entry point, preceded by its parts if split."""
    printer = KernelPrinter()
    branched = has_branches((kernel,))
    units = _body_units(printer, kernel)
    replacements, reduced = sp.cse(
        list(kernel.outputs), symbols=sp.numbered_symbols("_x"), order="canonical"
    )
    units += [[_assign(printer, s, e)] for s, e in replacements]
    values = [printer.text(e) for e in reduced]
    single = len(kernel.outputs) == 1
    prologue, record = (_prologue(kernel), RECORD) if branched else ([], [])
    if split.estimated_lines(units, values) > MAX_BODY_LINES:
        return split.emit_split(
            kernel, _signature(kernel), prologue, record, units, values, PART_LINES
        )
    lines = [*_signature(kernel), *prologue]
    lines += [line for unit in units for line in unit]
    lines += record
    joined = ", ".join(values)
    lines.append(f"    return {joined}" if single else f"    return ({joined},)")
    return "\n".join(lines) + "\n"


def _constant_lines(kernels: tuple[Kernel, ...]) -> list[str]:
    """The module-level constants of the kernels, sorted, each with its derivation."""
    constants: dict[str, tuple[float, str]] = {}
    for kernel in kernels:
        for name, value in kernel.constants.items():
            constants[name] = (value, kernel.constants_source)
    return [
        f"#: derived in {source}\n{name} = {value!r}\n"
        for name, (value, source) in sorted(constants.items())
    ]


def render_module(title: str, source: str, kernels: tuple[Kernel, ...], imports: str) -> str:
    """The text of one generated module (before formatting)."""
    body = [
        HEADER.format(title=title, source=source, sympy=sp.__version__, regen=REGENERATE),
        "from typing import Any\n\nimport numpy\n",  # dropped below when unused
        imports,
        "\n",
        *_constant_lines(kernels),
    ]
    if has_branches(kernels):
        body.append(
            "#: The dtype of each branch target, per kernel and argument dtypes, recorded on "
            "the first call\n#: (see derivations.codegen.backends.numpy._emit_branch).\n"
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


def render_constants(title: str, source: str, table: dict[str, tuple[Any, str]]) -> str:
    """The text of a module of named constants, each with its comment."""
    body = [HEADER.format(title=title, source=source, sympy=sp.__version__, regen=REGENERATE)]
    body += [f"#: {comment}\n{name} = {value!r}\n" for name, (value, comment) in table.items()]
    return "".join(body)


def render_init(source: str) -> str:
    """The text of the generated package's ``__init__.py``."""
    return HEADER.format(
        title="Kernels generated from the derivations.",
        source=source,
        sympy=sp.__version__,
        regen=REGENERATE,
    )


#: No generated function may be longer (formatted lines): a longer kernel is split first.
MAX_FUNCTION_LINES = 1000


def check_function_lengths(text: str, filename: str) -> None:
    """Raise ``ValueError`` if a function of the formatted module ``text`` runs to
    :data:`MAX_FUNCTION_LINES` lines (the split's estimate was too low)."""
    for node in ast.walk(ast.parse(text)):
        if isinstance(node, ast.FunctionDef) and node.end_lineno is not None:
            length = node.end_lineno - node.lineno + 1
            if length >= MAX_FUNCTION_LINES:
                raise ValueError(
                    f"{filename}: generated function {node.name} has {length} lines "
                    f"(limit {MAX_FUNCTION_LINES}): lower MAX_BODY_LINES or PART_LINES"
                )
