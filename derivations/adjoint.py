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


def _quaternion_rotation(name: str = "q") -> tuple[sp.Matrix, tuple[sp.Symbol, ...]]:
    """R(q) / |q|^2 for a symbolic quaternion q = (q0, q1, q2, q3) (any q != 0)."""
    q = sp.symbols(f"{name}0:4", real=True)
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


def check_adjoint() -> Check:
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


def _product(*factors: sp.Matrix) -> sp.Matrix:
    """The matrix product, entries cancelled after each step (exact; keeps them small)."""
    out = factors[0]
    for f in factors[1:]:
        out = (out * f).applyfunc(sp.cancel)
    return out


def _first_order(m: sp.Matrix, eps: sp.Symbol) -> sp.Matrix:
    """d/d eps of ``m`` at eps = 0."""
    return m.diff(eps).subs(eps, 0)


@cache
def _elements() -> dict[str, sp.Matrix | sp.Expr]:
    """The symbols of two elements A = [[alpha R(q), t], [0, 1]], B = [[beta R(p), s],
    [0, 1]] (rational rotations), a point x and the perturbation: name -> value."""
    r, alpha, t, _ = _symbols()
    r2, _ = _quaternion_rotation("p")
    beta = sp.Symbol("beta", positive=True)
    t2 = sp.Matrix(sp.symbols("s1:4", real=True))
    point = sp.Matrix(sp.symbols("x1:4", real=True))
    return {"r": r, "alpha": alpha, "t": t, "r2": r2, "beta": beta, "t2": t2, "x": point}


def _element(rot: sp.Matrix, sc: sp.Expr, tr: sp.Matrix) -> tuple[sp.Matrix, sp.Matrix]:
    """([[sc rot, tr], [0, 1]], its closed-form inverse)."""
    a, a_inv = sp.eye(4), sp.eye(4)
    a[:3, :3], a[:3, 3] = sc * rot, tr
    a_inv[:3, :3], a_inv[:3, 3] = rot.T / sc, -rot.T * tr / sc
    return a, a_inv


@cache
def derived_jacobians() -> dict[str, sp.Matrix]:
    """The Jacobians of compose, inverse and act from their definitions, name -> matrix.

    Right perturbations: ``f(A exp(xi)) = f(A) exp(J xi)``, left ones ``f(exp(xi) A) =
    exp(J xi) f(A)``, to first order in xi (``exp(eps X) = I + eps X + O(eps^2)``): the
    7-vector of ``f(A)^-1 d/d eps f(A (I + eps X))`` (right) or ``d/d eps f((I + eps X)
    A) f(A)^-1`` (left) at 0, as a matrix in xi; for act the image's derivative (3 x 7)
    and its derivative in the point (3 x 3).  Names: ``compose_{a,b}_{right,left}``,
    ``inverse_{right,left}``, ``act_{right,left}``, ``act_point``.
    """
    _, _, _, xi = _symbols()
    e = _elements()
    eps = sp.Symbol("epsilon")
    a, a_inv = _element(e["r"], e["alpha"], e["t"])
    b, b_inv = _element(e["r2"], e["beta"], e["t2"])
    x = _sim3_hat(xi)
    step = sp.eye(4) + eps * x  # exp(eps X) to first order
    # (I + eps X)(I - eps X) = I + O(eps^2): the first-order inverse of the step.
    assert _zero(_first_order(step * (sp.eye(4) - eps * x), eps))
    step_inv = sp.eye(4) - eps * x

    def jac(*factors: sp.Matrix) -> sp.Matrix:
        """The matrix in xi of the 7-vector of d/d eps (at 0) of the product."""
        return _sim3_vee(_first_order(_product(*factors), eps)).jacobian(xi)

    # f(A) = A B, f(A)^-1 = B^-1 A^-1; A^-1 A is multiplied first (associativity).
    inner = _product(a_inv, a)
    ph = e["x"].col_join(sp.Matrix([1]))
    return {
        "compose_a_right": jac(b_inv, inner, step, b),
        "compose_b_right": jac(b_inv, inner, b, step),
        "compose_a_left": jac(step, a, _product(b, b_inv), a_inv),
        "compose_b_left": jac(a, step, _product(b, b_inv), a_inv),
        "inverse_right": jac(a, step_inv, a_inv),
        "inverse_left": jac(a_inv, step_inv, a),
        "act_right": _first_order(a * step * ph, eps)[:3, 0].jacobian(xi),
        "act_left": _first_order(step * a * ph, eps)[:3, 0].jacobian(xi),
        "act_point": (a * ph)[:3, 0].jacobian(e["x"]),
    }


def check_jacobians() -> Check:
    """Right-perturbation Jacobians (f(A exp(xi)) = f(A) exp(J xi) to first order) and
    left ones (f(exp(xi) A) = exp(J xi) f(A)) of compose, inverse and act, from the
    first-order expansion exp(eps X) = I + eps X + O(eps^2), against the Adjoint."""
    e = _elements()
    r, alpha, t, r2, beta, t2 = (e[k] for k in ("r", "alpha", "t", "r2", "beta", "t2"))
    d = derived_jacobians()
    ad_a, ad_b_inv = block_formula(r, alpha, t), block_formula(r2.T, 1 / beta, -r2.T * t2 / beta)
    ad_a_inv = block_formula(r.T, 1 / alpha, -r.T * t / alpha)
    eye7 = sp.eye(7)
    assert _zero(d["compose_a_right"] - ad_b_inv)  # d(AB)/dA, right: Ad(B^-1)
    assert _zero(d["compose_b_right"] - eye7)  # d(AB)/dB, right: I
    assert _zero(d["compose_a_left"] - eye7)  # d(AB)/dA, left: I
    assert _zero(d["compose_b_left"] - ad_a)  # d(AB)/dB, left: Ad(A)
    assert _zero(d["inverse_right"] + ad_a)  # d(A^-1)/dA, right: -Ad(A)
    assert _zero(d["inverse_left"] + ad_a_inv)  # d(A^-1)/dA, left: -Ad(A^-1)
    # act: A exp(eps X) p and exp(eps X) A p, the images' derivatives in xi.
    p = e["x"]
    q = (_element(r, alpha, t)[0] * p.col_join(sp.Matrix([1])))[:3, 0]
    m = alpha * r
    assert _zero(d["act_right"] - m * sp.Matrix.hstack(sp.eye(3), -hat3(tuple(p)), p))
    assert _zero(d["act_left"] - sp.Matrix.hstack(sp.eye(3), -hat3(tuple(q)), q))
    assert _zero(d["act_point"] - m)
    ad = sp.Function(r"\mathrm{Ad}")
    a_s, a_inv_s, b_inv_s = sp.Symbol("A"), sp.Symbol("A^{-1}"), sp.Symbol("B^{-1}")
    shown = {
        "compose_a_right": (r"J^{r}_{AB \mid A}", ad(b_inv_s)),
        "compose_b_left": (r"J^{l}_{AB \mid B}", ad(a_s)),
        "inverse_right": (r"J^{r}_{A^{-1}}", -ad(a_s)),
        "inverse_left": (r"J^{l}_{A^{-1}}", -ad(a_inv_s)),
    }
    return Check(
        "adjoint-jacobians",
        "Jacobians of compose, inverse and act under right and left perturbations",
        "derived",
        "right: f(A exp(xi)) = f(A) exp(J xi), left: f(exp(xi) A) = exp(J xi) f(A), to "
        "first order in xi (exp(eps X) = I + eps X); compose: Ad(B^-1) and I (right), I and "
        "Ad(A) (left); inverse: -Ad(A) (right), -Ad(A^-1) (left); act on p, q = A p: "
        "alpha R [I, -hat3(p), p] (right), [I, -hat3(q), q] (left), alpha R in p; exact "
        "rational identities",
        latex={k: tex(sp.Eq(sp.Symbol(n), v)) for k, (n, v) in shown.items()},
    )


def checks() -> list[Check]:
    """Derive the Adjoint of SIM(3) and the Jacobians it gives, and check the formulas
    the code implements."""
    return [check_adjoint(), check_jacobians()]
