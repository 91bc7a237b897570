"""Symbols and small constructions shared by the derivations."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import mpmath as mp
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


def unit_axis_hat() -> tuple[sp.Matrix, tuple[sp.Symbol, sp.Symbol, sp.Symbol]]:
    """hat3(n) with a unit axis n = (n1, n2, n3) (n1^2+n2^2+n3^2 = 1; Omega = theta hat3(n)).

    Returns the matrix and the axis symbols; expressions built from it must be
    simplified with :func:`unit_axis_subs` (n3^2 -> 1 - n1^2 - n2^2).
    """
    n = sp.symbols("n1 n2 n3", real=True)
    return hat3(n), n


def unit_axis_subs(expr: sp.Expr, n: tuple[sp.Symbol, ...]) -> sp.Expr:
    """Impose |n| = 1 on a polynomial expression in the axis n."""
    return sp.expand(expr).subs(n[2] ** 2, 1 - n[0] ** 2 - n[1] ** 2)


def tex(expr: sp.Basic, mat_delim: str = "(") -> str:
    """LaTeX of ``expr`` for the report and the docs: matrices in ``mat_delim``, the
    kernels' symbol ``lam`` shown as lambda."""
    names = {sp.Symbol("lam", real=True): r"\lambda"}
    return str(sp.latex(expr, mat_delim=mat_delim, symbol_names=names))


def phi_mp(z: Any, expm1: Callable[[Any], Any] = mp.expm1) -> Any:
    """phi(z) = (e^z - 1)/z at the working precision (1 at z = 0), e^z - 1 by ``expm1``."""
    return mp.mpf(1) if z == 0 else expm1(z) / z


def psi_mp(z: Any, expm1: Callable[[Any], Any] = mp.expm1) -> Any:
    """psi(z) = z/(e^z - 1) = 1/phi(z) at the working precision (1 at z = 0)."""
    return mp.mpf(1) if z == 0 else z / expm1(z)


def largest_radius(pred: Callable[[Any], bool], lo: Any, hi: Any, *, bits: int) -> Any:
    """The largest r in [lo, hi] with pred(r), pred monotone (true below, false above);
    r is a float or an mpmath number, as lo and hi.

    Bisection to 2^-bits of the bracket hi - lo: ``bits`` halvings, each keeping the half
    whose ends pred separates (the result always satisfies pred).  The switch radii are
    derived with this; their callers say how many bits their result needs.
    """
    assert pred(lo) and not pred(hi)
    for _ in range(bits):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if pred(mid) else (lo, mid)
    return lo
