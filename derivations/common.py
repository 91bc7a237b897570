"""Symbols and small constructions shared by the derivations."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import mpmath as mp
import sympy as sp

from derivations.codegen.ir import Branch, Step, hypot, quotient

# Rotation vector omega = (a, b, c) as in eq. (14) of the paper, the scale
# logarithm lambda, the angle theta = |omega| and the time variable t.
a, b, c = sp.symbols("a b c", real=True)
lam = sp.Symbol("lambda", real=True)
theta = sp.Symbol("theta", positive=True)
t = sp.Symbol("t", real=True)
u1, u2, u3 = sp.symbols("u1 u2 u3", real=True)


def real_symbols(names: str) -> tuple[sp.Symbol, ...]:
    """Real symbols named by ``names`` (SymPy's range syntax, ``"u0:3"``), always a tuple."""
    return tuple(sp.symbols(names, real=True, seq=True))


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


def unit_axis_omega() -> tuple[sp.Matrix, tuple[sp.Symbol, sp.Symbol, sp.Symbol]]:
    """(Omega, n) with Omega = theta hat3(n) for a unit axis n (:func:`unit_axis_hat`)."""
    nhat, n = unit_axis_hat()
    return theta * nhat, n


def unit_axis_steps(
    vec: tuple[sp.Symbol, ...], names: str, norm: sp.Symbol | None = None
) -> tuple[list[Step], sp.Symbol, tuple[sp.Symbol, ...]]:
    """Kernel steps computing |vec| (unless ``norm`` is given) and the unit axis vec/|vec|.

    The axis is 0 where vec = 0 (a safe divisor 1 there, so no branch divides by 0); the
    kernels' formulas are independent of the axis at that point.  Returns the steps, the
    norm's symbol and the axis symbols ``<names>0:3``.
    """
    steps: list[Step] = []
    if norm is None:
        norm = sp.Symbol(f"{names}_norm", real=True)
        steps.append((norm, hypot(hypot(vec[0], vec[1]), vec[2])))
    safe = sp.Symbol(f"{names}_safe", real=True)
    axis = real_symbols(f"{names}0:3")
    steps.append(Branch(sp.Gt(norm, 0), (safe,), (norm,), (sp.Integer(1),)))
    steps += [(axis[i], quotient(vec[i], safe)) for i in range(3)]
    return steps, norm, axis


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


def largest_radius(pred: Callable[[float], bool], lo: float, hi: float) -> float:
    """The largest float r in [lo, hi] with pred(r), pred monotone (true below, false above).

    Parameters
    ----------
    pred : callable
        float -> bool; true at ``lo``, false at ``hi``.  A caller working in mpmath
        converts r itself (``mp.mpf(r)`` is exact).
    lo, hi : float
        The bracket, 0 < lo < hi.

    Returns
    -------
    float
        The r with pred(r) true and pred false at the next float up.

    Bisection over the floats until the bracket is one ulp (lo and hi adjacent floats):
    the step count follows from the bracket, about 52 + log2((hi - lo)/r).  The switch
    radii are float constants tested as ``|z| <= radius``, so the largest float that
    meets the criterion is the derived value: no finer bisection can change it, a
    coarser one would.
    """
    lo, hi = float(lo), float(hi)
    assert 0 < lo < hi and pred(lo) and not pred(hi), (lo, hi)
    while True:
        mid = lo + (hi - lo) / 2
        if not lo < mid < hi:  # adjacent floats: the bracket is one ulp
            return lo
        lo, hi = (mid, hi) if pred(mid) else (lo, mid)
