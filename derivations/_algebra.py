"""Exact zero tests shared by the derivations of this package (private helpers).

SymPy's ``simplify`` is slow and not a decision procedure.  The expressions of the
paper are rational in e^lambda, sin(theta), cos(theta), lambda, theta (and the axis
n), so we test ``expr == 0`` by mapping those to polynomial variables, clearing
denominators, and reducing the numerator modulo sin^2 + cos^2 = 1 (and |n| = 1).
The two relations involve disjoint variables with coprime leading terms, so they
form a Groebner basis and the remainder is a canonical form: zero iff the identity
holds.
"""

from __future__ import annotations

from collections.abc import Iterable

import sympy as sp

from derivations.common import lam, theta

X, S, C = sp.symbols("X S C")  # stand-ins for e^lambda, sin(theta), cos(theta)


def to_polynomial_vars(expr: sp.Expr, exp_arg: sp.Expr = lam, trig_arg: sp.Expr = theta) -> sp.Expr:
    """Replace exp(k exp_arg), sin(trig_arg), cos(trig_arg) by X**k, S, C."""
    expr = sp.expand(sp.sympify(expr), power_exp=True, mul=False, multinomial=False)
    expr = expr.subs({sp.exp(exp_arg): X, sp.sin(trig_arg): S, sp.cos(trig_arg): C})
    assert not expr.has(sp.exp, sp.sin, sp.cos), f"unhandled transcendental in {expr}"
    return expr


def reduce_relations(poly: sp.Expr, axis: Iterable[sp.Symbol] | None = None) -> sp.Expr:
    """Normal form of a polynomial modulo S^2 + C^2 - 1 (and n1^2 + n2^2 + n3^2 - 1)."""
    poly = sp.expand(poly)
    if poly.has(S):
        poly = sp.rem(poly, S**2 + C**2 - 1, S)
    if axis is not None:
        n1, n2, n3 = axis
        if poly.has(n3):
            poly = sp.rem(sp.expand(poly), n3**2 + n1**2 + n2**2 - 1, n3)
    return sp.expand(poly)


def is_zero(
    expr: sp.Expr,
    axis: Iterable[sp.Symbol] | None = None,
    exp_arg: sp.Expr = lam,
    trig_arg: sp.Expr = theta,
) -> bool:
    """Decide ``expr == 0`` for expressions rational in e^lam, sin, cos (see module doc)."""
    e = to_polynomial_vars(expr, exp_arg, trig_arg)
    num = sp.numer(sp.together(e))
    return bool(reduce_relations(num, axis) == 0)


def matrix_is_zero(m: sp.Matrix, **kwargs: object) -> bool:
    """``is_zero`` entrywise."""
    return all(is_zero(x, **kwargs) for x in m)  # type: ignore[arg-type]
