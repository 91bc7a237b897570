"""The kernel IR: what every code target prints.

A :class:`Kernel` is a straight-line program over arrays of one batch shape: assignments
``(target, expression)`` and :class:`Branch` steps, whose two sides are evaluated only on
the elements where they apply (no NaN or overflow from a discarded side).  Expressions are
SymPy expressions over the kernel's symbols, the functions of SymPy and the two IR
functions below (:class:`hypot`, :class:`quotient`), which every backend prints by name;
any other undefined function (``phi``, ``g_phi``, ...) is a call of another generated
kernel.

Nothing here knows a target language or a group: the derivation modules build kernels,
:mod:`derivations.codegen.backends` print them.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import sympy as sp


class hypot(sp.Function):
    """sqrt(x^2 + y^2) without overflow or underflow (numpy.hypot)."""

    nargs = 2

    def _eval_evalf(self, prec: int) -> sp.Expr:
        x, y = self.args
        return sp.sqrt(x**2 + y**2)._eval_evalf(prec)

    def fdiff(self, argindex: int = 1) -> sp.Expr:
        return self.args[argindex - 1] / self


class quotient(sp.Function):
    """a / b kept as one division: SymPy would write a * b**-1, and the reciprocal of a
    subnormal b overflows although a / b is fine."""

    nargs = 2

    def _eval_evalf(self, prec: int) -> sp.Expr:
        return (self.args[0] / self.args[1])._eval_evalf(prec)


@dataclass(frozen=True)
class Branch:
    """``targets = then_exprs if cond else else_exprs``, elementwise, each side evaluated
    only on its own elements."""

    cond: sp.Basic
    targets: tuple[sp.Symbol, ...]
    then_exprs: tuple[sp.Expr, ...]
    else_exprs: tuple[sp.Expr, ...]


Assignment = tuple[sp.Symbol, sp.Expr]
Step = Assignment | Branch


def step_expressions(step: Step) -> list[sp.Basic]:
    """The expressions a step reads: an assignment's right side, a branch's condition and
    both sides."""
    if isinstance(step, Branch):
        return [step.cond, *step.then_exprs, *step.else_exprs]
    return [step[1]]


@dataclass(frozen=True)
class Kernel:
    """A generated function: ``name(*inputs) -> outputs``.

    Attributes
    ----------
    name : str
        The function's name in every target.
    summary : str
        One line for the generated docstring.
    source : str
        The derivation (module.function) the kernel is built by.
    inputs : tuple of sympy.Symbol
        The arguments, in order.
    steps : tuple of Step
        Assignments and branches, in order.
    outputs : tuple of sympy.Expr
        The returned expressions (over the inputs and the steps' targets).
    output_names : tuple of str
        A name per output.
    constants : dict
        Module-level float constants the expressions name (switch radii).
    constants_source : str
        The derivation module the constants come from (the generated comment).
    """

    name: str
    summary: str
    source: str
    inputs: tuple[sp.Symbol, ...]
    steps: tuple[Step, ...]
    outputs: tuple[sp.Expr, ...]
    output_names: tuple[str, ...]
    constants: dict[str, float] = field(default_factory=dict)
    constants_source: str = "derivations.kernel_series"


def has_branches(kernels: tuple[Kernel, ...]) -> bool:
    """Whether any of the kernels has a :class:`Branch` step."""
    return any(isinstance(s, Branch) for k in kernels for s in k.steps)


def used_after_steps(kernel: Kernel) -> dict[int, set[sp.Basic]]:
    """used_after[i]: the symbols read by steps i, i+1, ... and by the outputs (a target
    not in used_after[i + 1] only feeds its own block and is inlined away)."""
    used: dict[int, set[sp.Basic]] = {len(kernel.steps): set()}
    for out in kernel.outputs:
        used[len(kernel.steps)] |= out.free_symbols
    for i in range(len(kernel.steps) - 1, -1, -1):
        used[i] = used[i + 1].union(*(e.free_symbols for e in step_expressions(kernel.steps[i])))
    return used


def inline_block(block: list[Assignment]) -> dict[sp.Symbol, sp.Expr]:
    """A block of consecutive assignments with its own targets substituted into the later
    expressions (so that a common subexpression that uses an earlier target of the block is
    not hoisted above that target's definition)."""
    inlined: dict[sp.Symbol, sp.Expr] = {}
    for target, expr in block:
        inlined[target] = expr.xreplace(inlined)
    return inlined


def branch_side_inputs(
    exprs: tuple[sp.Expr, ...], arrays: set[sp.Basic], tag: str, index: int
) -> dict[sp.Basic, sp.Symbol]:
    """The per-side copies of the arrays a branch side reads (``_z_t0`` for ``z``): the
    NumPy target indexes them by the side's mask; every target keeps these names inside the
    expressions because SymPy orders a sum's terms by name, and that order is the order of
    the floating-point additions."""
    used = sorted(set().union(*(e.free_symbols for e in exprs)) & arrays, key=str)
    return {s: sp.Symbol(f"_{s.name}_{tag}{index}", **s.assumptions0) for s in used}
