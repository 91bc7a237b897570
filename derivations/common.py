"""Symbols and small constructions shared by the derivations."""

from __future__ import annotations

import sympy as sp

# Rotation vector omega = (a, b, c) as in eq. (14) of the paper, the scale
# logarithm lambda, the angle theta = |omega| and the time variable t.
a, b, c = sp.symbols("a b c", real=True)
lam = sp.Symbol("lambda", real=True)
theta = sp.Symbol("theta", positive=True)
t = sp.Symbol("t", real=True)
u1, u2, u3 = sp.symbols("u1 u2 u3", real=True)


def hat3(v: sp.Matrix | tuple[sp.Expr, sp.Expr, sp.Expr]) -> sp.Matrix:
    """The skew matrix of eq. (14): hat3((a, b, c)) @ x == (a, b, c) x x."""
    x, y, z = v
    return sp.Matrix([[0, -z, y], [z, 0, -x], [-y, x, 0]])


def omega_matrix() -> sp.Matrix:
    """Omega of eq. (14) in the symbols a, b, c."""
    return hat3((a, b, c))


def unit_axis_omega() -> tuple[sp.Matrix, tuple[sp.Symbol, sp.Symbol, sp.Symbol]]:
    """theta * hat3(n) with a unit axis n = (n1, n2, n3) (n1^2+n2^2+n3^2 = 1).

    Returns the matrix and the axis symbols; expressions built from it must be
    simplified with :func:`unit_axis_subs` (n3^2 -> 1 - n1^2 - n2^2).
    """
    n = sp.symbols("n1 n2 n3", real=True)
    return theta * hat3(n), n


def unit_axis_subs(expr: sp.Expr, n: tuple[sp.Symbol, ...]) -> sp.Expr:
    """Impose |n| = 1 on a polynomial expression in the axis n."""
    return sp.expand(expr).subs(n[2] ** 2, 1 - n[0] ** 2 - n[1] ** 2)
