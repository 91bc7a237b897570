"""The Adjoint of SIM(3): the 7x7 matrix of X -> A X A^-1 in the basis xi = (u, w, lam).

Not in the paper.  With ``A = [[alpha R, t], [0, 1]]`` and ``X = hat(u, w, lam) =
[[lam I + hat3(w), u], [0, 0]]``,

    A X A^-1 = [[lam I + hat3(R w), alpha R u + hat3(t) R w - lam t], [0, 0]],

so ``Ad(A) = [[alpha R, hat3(t) R, -t], [0, R, 0], [0, 0, 1]]`` (rows and columns in the
blocks u, w, lam; Sophus' order).  Derived here with a symbolic rotation: R is the
rotation of a quaternion (q0, q1, q2, q3) divided by its squared norm, a rational
parametrization of every rotation, so the identities are identities of rational
functions and are decided exactly (numerators expand to zero).  ``simlie.group.adjoint``
implements :func:`block_formula`.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from derivations._report import Check
from derivations.common import hat3, tex


def _quaternion_rotation() -> tuple[sp.Matrix, tuple[sp.Symbol, ...]]:
    """R(q) / |q|^2 for a symbolic quaternion q = (q0, q1, q2, q3) (any q != 0)."""
    q = sp.symbols("q0:4", real=True)
    q0, q1, q2, q3 = q
    n = q0**2 + q1**2 + q2**2 + q3**2
    r = sp.Matrix(
        [
            [q0**2 + q1**2 - q2**2 - q3**2, 2 * (q1 * q2 - q0 * q3), 2 * (q1 * q3 + q0 * q2)],
            [2 * (q1 * q2 + q0 * q3), q0**2 - q1**2 + q2**2 - q3**2, 2 * (q2 * q3 - q0 * q1)],
            [2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), q0**2 - q1**2 - q2**2 + q3**2],
        ]
    )
    return r / n, q


def _zero(m: sp.Matrix) -> bool:
    """Whether every entry of ``m`` (rational in its symbols) is identically zero."""
    return all(sp.expand(sp.numer(sp.together(x))) == 0 for x in m)


def _sim3_hat(xi: sp.Matrix) -> sp.Matrix:
    x = sp.zeros(4, 4)
    x[:3, :3] = xi[6] * sp.eye(3) + hat3(tuple(xi[3:6]))
    x[:3, 3] = xi[:3, 0]
    return x


def _sim3_vee(x: sp.Matrix) -> sp.Matrix:
    return sp.Matrix([x[0, 3], x[1, 3], x[2, 3], x[2, 1], x[0, 2], x[1, 0], x[0, 0]])


def block_formula(r: sp.Matrix, alpha: sp.Expr, t: sp.Matrix) -> sp.Matrix:
    """Ad(A) = [[alpha R, hat3(t) R, -t], [0, R, 0], [0, 0, 1]] (the code's formula)."""
    ad = sp.zeros(7, 7)
    ad[:3, :3] = alpha * r
    ad[:3, 3:6] = hat3(tuple(t)) * r
    ad[:3, 6] = -t
    ad[3:6, 3:6] = r
    ad[6, 6] = 1
    return ad


@cache
def _symbols() -> tuple[sp.Matrix, sp.Symbol, sp.Matrix, sp.Matrix]:
    r, _ = _quaternion_rotation()
    alpha = sp.Symbol("alpha", positive=True)
    t = sp.Matrix(sp.symbols("t1:4", real=True))
    xi = sp.Matrix(sp.symbols("u1:4", real=True) + sp.symbols("w1:4", real=True))
    xi = xi.col_join(sp.Matrix([sp.Symbol("lam", real=True)]))
    return r, alpha, t, xi


@cache
def derived_adjoint() -> tuple[sp.Matrix, sp.Matrix]:
    """(A hat(xi) A^-1, the Jacobian of its vee in xi): the Adjoint from its definition."""
    r, alpha, t, xi = _symbols()
    a = sp.eye(4)
    a[:3, :3] = alpha * r
    a[:3, 3] = t
    a_inv = sp.eye(4)
    a_inv[:3, :3] = r.T / alpha
    a_inv[:3, 3] = -r.T * t / alpha
    assert _zero(a * a_inv - sp.eye(4)), "the closed-form inverse is not the inverse"
    y = (a * _sim3_hat(xi) * a_inv).applyfunc(sp.cancel)
    return y, _sim3_vee(y).jacobian(xi)


def _check_adjoint() -> Check:
    r, alpha, t, xi = _symbols()
    y, jac = derived_adjoint()
    # A X A^-1 is in sim(3): bottom row zero, 3x3 block lam I + skew.
    block = y[:3, :3]
    assert _zero(y[3, :])
    assert _zero(block + block.T - 2 * y[0, 0] * sp.eye(3))
    assert _zero(sp.Matrix([y[1, 1] - y[0, 0], y[2, 2] - y[0, 0]]))
    # The derived matrix is the block formula, and the formula reproduces A X A^-1.
    ad = block_formula(r, alpha, t)
    assert _zero(jac - ad)
    assert _zero(_sim3_hat(ad * xi) - y)
    rs, ts = sp.MatrixSymbol("R", 3, 3), sp.MatrixSymbol("t", 3, 1)
    shown = sp.BlockMatrix(
        [
            [alpha * rs, sp.Symbol(r"\hat{t}") * rs, -ts],
            [sp.ZeroMatrix(3, 3), rs, sp.ZeroMatrix(3, 1)],
            [sp.ZeroMatrix(1, 3), sp.ZeroMatrix(1, 3), sp.Identity(1)],
        ]
    )
    return Check(
        "adjoint-sim3",
        "Ad(A) xi = vee(A hat(xi) A^-1): the 7x7 Adjoint of SIM(3) in (u, w, lam)",
        "derived",
        "A = [[alpha R, t], [0, 1]] with R the rotation of a symbolic quaternion (rational, "
        "every rotation) and the closed-form inverse (A A^-1 = I exactly); A hat(xi) A^-1 "
        "is in sim(3) and its vee is linear in xi with matrix equal to the block formula, "
        "as identities of rational functions",
        # The 1x1 identity block is the number 1.
        latex={"adjoint": r"\mathrm{Ad}(A) = " + tex(shown).replace(r"\mathbb{I}", "1")},
    )


def checks() -> list[Check]:
    """Derive the Adjoint of SIM(3) and check the formula the code implements."""
    return [_check_adjoint()]
