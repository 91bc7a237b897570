"""Derived expressions set in the paper's shape for the report and the docs.

SymPy's canonical order prints ``(theta - sin theta)/theta^3`` as
``-(-theta + sin theta)/theta^3`` and a polynomial highest power first; the paper writes
the first form and its series lowest power first.  :func:`paper_shape` takes the leading
minus into such a sum (and checks the result equal to what it was given);
:func:`series_latex` prints a sum of powers lowest first.
"""

from __future__ import annotations

from typing import Any

import sympy as sp
from sympy.printing.latex import LatexPrinter


def _leads_with_minus(add: sp.Expr) -> bool:
    return printed_latex(add).startswith("-")


def _unsigned(expr: sp.Expr) -> sp.Expr:
    """``-c (-x + y) r`` -> ``c (x - y) r`` (and ``-(y - 1)`` -> ``1 - y``) at every level,
    other factors kept."""
    if not expr.args:
        return expr
    expr = expr.func(*(_unsigned(a) for a in expr.args))
    if not isinstance(expr, sp.Mul):
        return expr
    coeff, factors = expr.as_coeff_mul()
    sums = [f for f in factors if isinstance(f, sp.Add) and not _leads_with_minus(-f)]
    if not coeff.is_negative or not sums:
        return expr
    rest = [f for f in factors if f is not sums[0]]
    return sp.Mul(-coeff, -sums[0], *rest)


def paper_shape(expr: sp.Expr) -> sp.Expr:
    """``expr`` without a minus sign in front of a sum that reads without one negated;
    equal to ``expr`` (asserted; an equation side by side)."""
    shaped = _unsigned(sp.sympify(expr))
    sides = zip(shaped.args, expr.args, strict=True) if isinstance(expr, sp.Eq) else []
    for new, old in [*sides] or [(shaped, expr)]:
        assert sp.expand(new - old) == 0, (old, new)
    return shaped


def series_latex(expr: sp.Expr) -> str:
    """LaTeX of a sum of powers (a truncated series), lowest power first."""
    return str(sp.latex(expr, order="rev-grlex"))


class _PaperPrinter(LatexPrinter):  # type: ignore[misc]
    """SymPy's LaTeX, each sum with its positive terms first (``e^lam - 1``, not
    ``-1 + e^lam``), the others after, each group in SymPy's order."""

    def _as_ordered_terms(self, expr: sp.Expr, order: Any = None) -> list[sp.Expr]:
        terms = list(super()._as_ordered_terms(expr, order=order))
        if not isinstance(expr, sp.Add):
            return terms
        minus = [t.could_extract_minus_sign() for t in terms]
        return [t for t, m in zip(terms, minus, strict=True) if not m] + [
            t for t, m in zip(terms, minus, strict=True) if m
        ]


def printed_latex(expr: sp.Expr) -> str:
    """LaTeX of a formula as the paper sets it: every sum opens with a positive term."""
    return str(_PaperPrinter().doprint(expr))


def shaped_latex(expr: sp.Expr) -> str:
    """LaTeX of a derived formula in the paper's shape (:func:`paper_shape`,
    :func:`printed_latex`)."""
    return printed_latex(paper_shape(expr))


def combination_latex(lhs: str, terms: list[tuple[sp.Expr, str]], printer: Any = None) -> str:
    """``lhs = c_1 X_1 + c_2 X_2 + ...`` in the order given (``terms``: coefficient, LaTeX of
    its matrix), a sum coefficient in parentheses: how the paper writes (15), (19), (20)."""
    printer = printer or printed_latex
    parts = []
    for coef, basis in terms:
        tex = printer(coef)
        if coef == 1:
            parts.append(basis)
        elif isinstance(coef, sp.Add):
            parts.append(rf"\left({tex}\right) {basis}")
        else:
            parts.append(f"{tex} {basis}")
    return f"{lhs} = " + " + ".join(parts)
