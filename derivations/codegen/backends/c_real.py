"""The C target's real-arithmetic form of a kernel (exp, log, V, V^-1).

The main kernels are printed as one static inline function of doubles each
(:func:`derivations.codegen.backends.c.emit_real_kernel`); this module lowers them:
the kernels they call are inlined (their branches become branches of the caller, so each
choice is made once per element), every complex value is lowered to a (re, im) pair with
the real forms of :mod:`derivations.real_forms` (products, Smith's quotient, ``expm1`` and
``exp`` of x + iy, the series tests squared), each intermediate a named double (the
compiler shares the arithmetic), and a libm call that several steps need is evaluated
once, before the first of them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import sympy as sp
from sympy.codegen.cfunctions import expm1

from derivations import real_forms
from derivations.codegen.ir import (
    Branch,
    Kernel,
    Step,
    hypot,
    quotient,
    step_expressions,
)


def is_complex(expr: sp.Basic, types: dict[sp.Basic, bool]) -> bool:
    """Whether ``expr`` is complex-valued, given which symbols are complex."""
    if expr is sp.I:
        return True
    if isinstance(expr, sp.Symbol):
        return types.get(expr, False)
    if isinstance(expr, sp.re | sp.im | sp.Abs | sp.Rel):
        return False
    return any(is_complex(a, types) for a in expr.args)


#: The libm functions whose repeated calls are evaluated once (the compiler does not
#: merge them itself: they may set errno).
_SHARED_CALLS: tuple[type, ...] = (sp.sin, sp.cos, sp.exp, expm1, hypot)


@dataclass(frozen=True)
class Side:
    """One side of a lowered branch: its own assignments (a step named as one of the
    branch's targets sets that target), then the targets' values (a target's own symbol:
    already set)."""

    steps: tuple[tuple[sp.Symbol, sp.Expr], ...]
    values: tuple[sp.Expr, ...]


@dataclass(frozen=True)
class RealBranch:
    """A lowered branch: ``targets`` (re, im of each complex one) set by ``sides[0]`` if
    ``cond`` holds, else by ``sides[1]``."""

    cond: sp.Basic
    targets: tuple[sp.Symbol, ...]
    sides: tuple[Side, Side]


#: A lowered step: an assignment of a real expression, or a branch.
RealStep = tuple[sp.Symbol, sp.Expr] | RealBranch


def _rename(sym: sp.Symbol, prefix: str) -> sp.Symbol:
    return sp.Symbol(f"{prefix}{sym.name}", **sym.assumptions0)


def _rename_step(step: Step, names: dict[sp.Basic, sp.Basic]) -> Step:
    if isinstance(step, Branch):
        return Branch(
            cond=step.cond.xreplace(names),
            targets=tuple(names[t] for t in step.targets),
            then_exprs=tuple(e.xreplace(names) for e in step.then_exprs),
            else_exprs=tuple(e.xreplace(names) for e in step.else_exprs),
        )
    return (names[step[0]], step[1].xreplace(names))


class _Inliner:
    """The steps of a kernel with the calls of other kernels replaced by their steps."""

    def __init__(self, callees: dict[str, Kernel]) -> None:
        self.callees = callees
        self.count = 0

    def steps(self, kernel: Kernel) -> tuple[list[Step], tuple[sp.Expr, ...]]:
        """(steps, outputs) of ``kernel`` with every call inlined."""
        out: list[Step] = []
        for step in kernel.steps:
            if isinstance(step, Branch):
                if any(self._calls(e) for e in step_expressions(step)):
                    raise NotImplementedError(f"a call inside a branch of {kernel.name}")
                out.append(step)
            else:
                out.append((step[0], self.expand(step[1], out)))
        outputs = tuple(self.expand(e, out) for e in kernel.outputs)
        return out, outputs

    def _calls(self, expr: sp.Basic) -> list[sp.Basic]:
        found = [f for f in expr.atoms(sp.Function) if type(f).__name__ in self.callees]
        # The outermost calls: one nested in another's arguments is inlined with them.
        outer = [f for f in found if not any(g != f and g.has(f) for g in found)]
        return sorted(outer, key=sp.default_sort_key)

    def expand(self, expr: sp.Expr, out: list[Step]) -> sp.Expr:
        """``expr`` with each call replaced by the callee's result, its steps (and those
        of the calls in its arguments, first) appended to ``out``."""
        mapping: dict[sp.Basic, sp.Basic] = {}
        for call in self._calls(expr):
            args = [self.expand(a, out) for a in call.args]
            callee = self.callees[type(call).__name__]
            if len(callee.outputs) != 1:
                raise NotImplementedError(f"inlining {callee.name}: more than one output")
            self.count += 1
            prefix = f"_{callee.name}{self.count}_"
            body, outputs = self.steps(callee)
            targets = [
                s
                for step in body
                for s in (step.targets if isinstance(step, Branch) else (step[0],))
            ]
            names: dict[sp.Basic, sp.Basic] = {s: _rename(s, prefix) for s in targets}
            for s, a in zip(callee.inputs, args, strict=True):
                if a.is_Atom:
                    names[s] = a  # a symbol or a number: substituted
                else:
                    names[s] = _rename(s, prefix)
                    out.append((names[s], a))
            out += [_rename_step(step, names) for step in body]
            mapping[call] = outputs[0].xreplace(names)
        return expr.xreplace(mapping)


class _Lowering:
    """Complex values as (re, im) pairs of real expressions (derivations.real_forms)."""

    def __init__(self, types: dict[sp.Basic, bool], radii: dict[str, float]) -> None:
        self.types = types
        self.parts: dict[sp.Basic, tuple[sp.Symbol, sp.Symbol]] = {}
        #: The series radii (name -> R) whose tests |z| <= R become squared tests.
        self.radii = radii
        self.constants: dict[str, float] = {}
        self.pre: list[tuple[sp.Symbol, sp.Expr]] = []
        self.count = 0

    def bind(self, e: sp.Expr) -> sp.Expr:
        """``e`` as a named intermediate (an atom as itself)."""
        if e.is_Atom:
            return e
        self.count += 1
        sym = sp.Symbol(f"_r{self.count}", real=True)
        self.pre.append((sym, e))
        return sym

    def bind_pair(self, p: tuple[sp.Expr, sp.Expr]) -> tuple[sp.Expr, sp.Expr]:
        return self.bind(p[0]), self.bind(p[1])

    def split(self, sym: sp.Symbol) -> tuple[sp.Symbol, sp.Symbol]:
        pair = (sp.Symbol(f"{sym.name}_re", real=True), sp.Symbol(f"{sym.name}_im", real=True))
        self.parts[sym] = pair
        return pair

    def pair(self, e: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
        """(re, im) of ``e`` as real expressions."""
        if not is_complex(e, self.types):
            return self.real(e), sp.Integer(0)
        if e is sp.I:
            return sp.Integer(0), sp.Integer(1)
        if isinstance(e, sp.Symbol):
            return self.parts[e]
        if isinstance(e, sp.Add):
            parts = [self.pair(a) for a in e.args]
            return sp.Add(*(p[0] for p in parts)), sp.Add(*(p[1] for p in parts))
        if isinstance(e, sp.Mul):
            return self._mul(e)
        if isinstance(e, sp.Pow) and e.exp.is_Integer:
            if e.exp == -1:
                return self._divide((sp.Integer(1), sp.Integer(0)), e.base)
            if e.exp > 1:
                base = self.bind_pair(self.pair(e.base))
                acc = base
                for _ in range(int(e.exp) - 1):
                    acc = real_forms.product(self.bind_pair(acc), base)
                return acc
        if isinstance(e, quotient):
            return self._divide(self.pair(e.args[0]), e.args[1])
        if isinstance(e, expm1):
            return real_forms.expm1_parts(*self.bind_pair(self.pair(e.args[0])))
        if isinstance(e, sp.exp):
            return real_forms.exp_parts(*self.bind_pair(self.pair(e.args[0])))
        raise NotImplementedError(f"complex {type(e).__name__} in a kernel: {e}")

    def _mul(self, e: sp.Mul) -> tuple[sp.Expr, sp.Expr]:
        real, den = [], []
        acc: tuple[sp.Expr, sp.Expr] | None = None
        for f in e.args:
            if f.is_Pow and f.exp == -1 and is_complex(f.base, self.types):
                den.append(f.base)
            elif is_complex(f, self.types):
                p = self.bind_pair(self.pair(f))
                acc = p if acc is None else real_forms.product(self.bind_pair(acc), p)
            else:
                real.append(self.real(f))
        scale = sp.Mul(*real)
        acc = (sp.Integer(1), sp.Integer(0)) if acc is None else acc
        acc = (scale * acc[0], scale * acc[1])
        for d in den:
            acc = self._divide(acc, d)
        return acc

    def _divide(self, num: tuple[sp.Expr, sp.Expr], den: sp.Expr) -> tuple[sp.Expr, sp.Expr]:
        if not is_complex(den, self.types):
            d = self.bind(self.real(den))
            return quotient(num[0], d), quotient(num[1], d)
        return real_forms.smith_quotient(
            self.bind_pair(num), self.bind_pair(self.pair(den)), self.bind
        )

    def real(self, e: sp.Expr) -> sp.Expr:
        """A real-valued expression with its complex subexpressions lowered."""
        if not e.args:
            return e
        if isinstance(e, sp.re):
            return self.pair(e.args[0])[0]
        if isinstance(e, sp.im):
            return self.pair(e.args[0])[1]
        if isinstance(e, sp.Abs) and is_complex(e.args[0], self.types):
            return hypot(*self.pair(e.args[0]))
        if (
            isinstance(e, sp.Le)
            and isinstance(e.lhs, sp.Abs)
            and is_complex(e.lhs.args[0], self.types)
            and isinstance(e.rhs, sp.Symbol)
            and e.rhs.name in self.radii
        ):
            # |z| <= R as re^2 + im^2 <= R_SQ (derivations.real_forms.squared_radius).
            name = f"{e.rhs.name}_SQ"
            self.constants[name] = real_forms.squared_radius(self.radii[e.rhs.name])
            x, y = self.bind_pair(self.pair(e.lhs.args[0]))
            return sp.Le(x**2 + y**2, sp.Symbol(name))
        if is_complex(e, self.types):
            raise NotImplementedError(f"complex value where a real one is needed: {e}")
        return e.func(*(self.real(a) for a in e.args))

    def step(self, step: Step) -> list[RealStep]:
        self.pre = []
        if isinstance(step, Branch):
            cond = self.real(step.cond)
            before = self.pre
            targets: list[sp.Symbol] = []
            complex_ = [
                any(is_complex(v, self.types) for v in (a, b))
                for a, b in zip(step.then_exprs, step.else_exprs, strict=True)
            ]
            sides = []
            for exprs in (step.then_exprs, step.else_exprs):
                self.pre = []
                values: list[sp.Expr] = []
                for v, cplx in zip(exprs, complex_, strict=True):
                    values += self.pair(v) if cplx else [self.real(v)]
                sides.append(Side(tuple(self.pre), tuple(values)))
            for t, cplx in zip(step.targets, complex_, strict=True):
                self.types[t] = cplx
                targets += self.split(t) if cplx else [t]
            return [*before, RealBranch(cond, tuple(targets), (sides[0], sides[1]))]
        target, expr = step
        if is_complex(expr, self.types):
            self.types[target] = True
            pair = self.pair(expr)
            return [*self.pre, *zip(self.split(target), pair, strict=True)]
        self.types[target] = False
        value = self.real(expr)
        return [*self.pre, (target, value)]


def _step_exprs(step: RealStep) -> list[sp.Basic]:
    if isinstance(step, RealBranch):
        out = [step.cond]
        for side in step.sides:
            out += [e for _, e in side.steps] + list(side.values)
        return out
    return [step[1]]


def _map_step(step: RealStep, fn: Callable[[sp.Basic], sp.Basic]) -> RealStep:
    if isinstance(step, RealBranch):
        sides = tuple(
            Side(tuple((t, fn(e)) for t, e in side.steps), tuple(fn(v) for v in side.values))
            for side in step.sides
        )
        return RealBranch(fn(step.cond), step.targets, (sides[0], sides[1]))
    return (step[0], fn(step[1]))


def _propagate_copies(
    steps: list[RealStep], outputs: tuple[sp.Expr, ...]
) -> tuple[list[RealStep], tuple[sp.Expr, ...]]:
    """Generated names (``_...``) assigned a symbol or a number substituted into the
    later steps; the kernel's own names stay (SymPy orders a sum's terms by name, and
    that order is the order of the floating-point additions, as in the NumPy module)."""
    alias: dict[sp.Basic, sp.Basic] = {}
    out: list[RealStep] = []
    for step in steps:
        step = _map_step(step, lambda e: e.xreplace(alias))
        if not isinstance(step, RealBranch) and step[1].is_Atom and step[0].name.startswith("_"):
            alias[step[0]] = step[1]
            continue
        out.append(step)
    return out, tuple(e.xreplace(alias) for e in outputs)


def _hoist_shared_calls(steps: list[RealStep], inputs: tuple[sp.Symbol, ...]) -> list[RealStep]:
    """Each libm call (of _SHARED_CALLS) that two or more steps make, evaluated once in a
    new assignment before the first of them (where its arguments are all defined)."""
    calls_of = [{f for e in _step_exprs(s) for f in e.atoms(*_SHARED_CALLS)} for s in steps]
    defined_before: list[set[sp.Basic]] = []
    known: set[sp.Basic] = set(inputs)
    for s in steps:
        defined_before.append(set(known))
        known |= set(s.targets) if isinstance(s, RealBranch) else {s[0]}
    first: dict[sp.Basic, int] = {}
    uses: dict[sp.Basic, int] = {}
    for i, calls in enumerate(calls_of):
        for c in calls:
            first.setdefault(c, i)
            uses[c] = uses.get(c, 0) + 1
    shared = sorted(
        (
            c
            for c in uses
            if uses[c] > 1 and c.free_symbols <= defined_before[first[c]] | _free_constants(c)
        ),
        key=lambda c: (first[c], sp.count_ops(c), sp.default_sort_key(c)),
    )
    names = {c: sp.Symbol(f"_libm{k}", real=True) for k, c in enumerate(shared)}
    out: list[RealStep] = []
    for i, s in enumerate(steps):
        for c in shared:
            if first[c] == i:
                # Calls nested in this one were hoisted before it (fewer operations).
                out.append((names[c], c.xreplace({d: names[d] for d in shared if d != c})))
        out.append(_map_step(s, lambda e: e.xreplace(names)))
    return out


def _merge_same_conditions(steps: list[RealStep]) -> list[RealStep]:
    """Two branches on the same condition, with only assignments between them, as one
    branch (the inlined phi and its derivative correction both test the series switch).

    Each side computes the first branch's values, the assignments between, then the
    second branch's steps, in that order: the same operations as before,
    so the same roundings, but the choice is made once and the compiler sees both
    sides' shared arithmetic (the Smith divisor of lam + i theta) in one block.
    """
    out: list[RealStep] = []
    i = 0
    while i < len(steps):
        step = steps[i]
        j = i + 1
        while j < len(steps) and not isinstance(steps[j], RealBranch):
            j += 1
        second = steps[j] if j < len(steps) else None
        if not (
            isinstance(step, RealBranch)
            and isinstance(second, RealBranch)
            and second.cond == step.cond
        ):
            out.append(step)
            i += 1
            continue
        between = [s for s in steps[i + 1 : j] if not isinstance(s, RealBranch)]
        merged = _merged_branch(step, between, second)
        steps = [*steps[:i], merged, *steps[j + 1 :]]  # the merged one may merge again
    return out


def _merged_branch(
    first: RealBranch, between: list[tuple[sp.Symbol, sp.Expr]], second: RealBranch
) -> RealBranch:
    """The branch of :func:`_merge_same_conditions`: the targets of ``first``,
    ``between`` and ``second``; each side assigns the first two groups as it goes (a side
    step whose name is a target sets it: the names stay, so sums print in the same term
    order) and the second branch's values last."""
    earlier = (*first.targets, *(t for t, _ in between))
    sides = []
    for k in range(2):
        body = list(first.sides[k].steps)
        body += list(zip(first.targets, first.sides[k].values, strict=True))
        body += between
        body += list(second.sides[k].steps)
        sides.append(Side(tuple(body), (*earlier, *second.sides[k].values)))
    return RealBranch(first.cond, (*earlier, *second.targets), (sides[0], sides[1]))


def _free_constants(expr: sp.Basic) -> set[sp.Basic]:
    """The upper-case named constants an expression reads (switch radii)."""
    return {s for s in expr.free_symbols if str(s).isupper()}


def _drop_unused(steps: list[RealStep], outputs: tuple[sp.Expr, ...]) -> list[RealStep]:
    """The steps without the assignments nothing later reads (from the last back)."""
    used: set[sp.Basic] = set().union(*(e.free_symbols for e in outputs))
    kept: list[RealStep] = []
    for step in reversed(steps):
        if isinstance(step, RealBranch):
            if not used & set(step.targets):
                continue
            sides = []
            for side in step.sides:
                side_used = set().union(*(v.free_symbols for v in side.values))
                side_steps: list[tuple[sp.Symbol, sp.Expr]] = []
                for t, e in reversed(side.steps):
                    if t in side_used:
                        side_steps.insert(0, (t, e))
                        side_used |= e.free_symbols
                sides.append(Side(tuple(side_steps), side.values))
                used |= side_used
            step = RealBranch(step.cond, step.targets, (sides[0], sides[1]))
            used |= step.cond.free_symbols
        elif step[0] in used:
            used |= step[1].free_symbols
        else:
            continue
        kept.insert(0, step)
    return kept


@dataclass(frozen=True)
class RealKernel:
    """A kernel in real arithmetic: the lowered steps, the real outputs, all constants."""

    kernel: Kernel
    steps: tuple[RealStep, ...]
    outputs: tuple[sp.Expr, ...]
    constants: dict[str, float]


def real_kernel(kernel: Kernel, callees: dict[str, Kernel]) -> RealKernel:
    """``kernel`` in real arithmetic (real inputs and outputs), its calls inlined."""
    steps, outputs = _Inliner(callees).steps(kernel)
    constants = dict(kernel.constants)
    for callee in callees.values():
        constants.update(callee.constants)
    radii = {n: v for n, v in constants.items() if n.endswith("_SERIES_RADIUS")}
    lowering = _Lowering(dict.fromkeys(kernel.inputs, False), radii)
    lowered = [t for s in steps for t in lowering.step(s)]
    lowering.pre = []
    real_outputs = tuple(lowering.real(e) for e in outputs)
    if lowering.pre:
        raise NotImplementedError(f"complex arithmetic in the outputs of {kernel.name}")
    constants.update(lowering.constants)
    lowered, real_outputs = _propagate_copies(lowered, real_outputs)
    lowered = _merge_same_conditions(_hoist_shared_calls(lowered, kernel.inputs))
    return RealKernel(kernel, tuple(_drop_unused(lowered, real_outputs)), real_outputs, constants)
