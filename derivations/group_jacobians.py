"""The Jacobians of compose, inverse and act, and the left Jacobian of exp, as kernels.

Not in the paper.  ``derivations/adjoint.py`` derives each Jacobian of the group
operations from its definition (:func:`derivations.adjoint.derived_jacobians`: right
perturbations ``f(A exp(xi)) = f(A) exp(J xi)``, left ones ``f(exp(xi) A) = exp(J xi)
f(A)``, to first order, with a rational symbolic rotation).  This module writes each one
as a formula in the *parts* the code has at hand, which keep every entry in the float
range for any scale (no ``alpha^2`` or ``alpha^3`` is formed):

* ``m = alpha R`` and ``n = R^T / alpha`` (each formed by the code as one scaling by
  ``2^e`` of a block near 1), ``r = R`` and the translation ``t`` of one element;
* a point ``p`` and its image ``q = A p`` (act).

``Ad(A) = [[m, hat3(t) r, -t], [0, r, 0], [0, 0, 1]]`` and ``Ad(A^-1) = [[n, -n hat3(t),
n t], [0, r^T, 0], [0, 0, 1]]`` (``hat3(-R^T t) R^T = -R^T hat3(t)``); with them the
Jacobians of compose are ``Ad(B^-1)`` in ``a`` (right) and ``Ad(A)`` in ``b`` (left), of
inverse ``-Ad(A)`` (right) and ``-Ad(A^-1)`` (left), of act ``m [I, -hat3(p), p]``
(right), ``[I, -hat3(q), q]`` (left) and ``m`` in the point; the other two of compose are
the identity.  :func:`check_kernels` substitutes the parts of the rational elements into
every kernel and compares with the derived Jacobian, as identities of rational functions.

The left Jacobian of exp is ``J_l(xi) = sum_k ad_xi^k / (k+1)! = J_r(-xi)``, term by term
because ``ad`` is linear (:func:`check_left_jacobian`): the generated right Jacobian at
``-xi`` (negation is exact) is as accurate as at ``xi``; ``Ad(exp xi) J_r(xi)``, the other
identity, would add a product and overflow with ``exp`` (``lam > 709.78``).
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from derivations._report import Check
from derivations.adjoint import _elements, _symbols, _zero, derived_jacobians
from derivations.codegen.ir import Kernel
from derivations.common import hat3, tex


def _block(name: str) -> sp.Matrix:
    return sp.Matrix(3, 3, lambda i, j: sp.Symbol(f"{name}{i}{j}", real=True))


def _vector(name: str) -> sp.Matrix:
    return sp.Matrix([sp.Symbol(f"{name}{i}", real=True) for i in range(3)])


def adjoint_formula(m: sp.Matrix, r: sp.Matrix, t: sp.Matrix) -> sp.Matrix:
    """Ad(A) from ``m = alpha R``, ``r = R`` and ``t``."""
    return sp.Matrix(
        sp.BlockMatrix(
            [
                [m, hat3(tuple(t)) * r, -t],
                [sp.zeros(3, 3), r, sp.zeros(3, 1)],
                [sp.zeros(1, 3), sp.zeros(1, 3), sp.eye(1)],
            ]
        )
    )


def adjoint_of_inverse_formula(n: sp.Matrix, r: sp.Matrix, t: sp.Matrix) -> sp.Matrix:
    """Ad(A^-1) from ``n = R^T / alpha``, ``r = R`` and ``t`` (A's own parts)."""
    return sp.Matrix(
        sp.BlockMatrix(
            [
                [n, -n * hat3(tuple(t)), n * t],
                [sp.zeros(3, 3), r.T, sp.zeros(3, 1)],
                [sp.zeros(1, 3), sp.zeros(1, 3), sp.eye(1)],
            ]
        )
    )


def act_right_formula(m: sp.Matrix, p: sp.Matrix) -> sp.Matrix:
    """``m [I, -hat3(p), p]``: the image's derivative under ``A exp(xi)``."""
    return sp.Matrix.hstack(m, -m * hat3(tuple(p)), m * p)


def act_left_formula(q: sp.Matrix) -> sp.Matrix:
    """``[I, -hat3(q), q]``: the image's derivative under ``exp(xi) A``, ``q = A p``."""
    return sp.Matrix.hstack(sp.eye(3), -hat3(tuple(q)), q)


#: kernel name -> (summary, the derived Jacobian it is, which element's parts it reads).
KERNELS = {
    "sim3_adjoint": ("Ad(A) = [[m, hat3(t) r, -t], [0, r, 0], [0, 0, 1]]", "compose_b_left", "a"),
    "sim3_compose_right_jacobian_a": (
        "d compose(a, b) / d a under right perturbations: Ad(B^-1) from b's parts",
        "compose_a_right",
        "b",
    ),
    "sim3_act_right_jacobian": (
        "d act(a, p) / d a under right perturbations: m [I, -hat3(p), p] (3 x 7)",
        "act_right",
        "a",
    ),
    "sim3_act_left_jacobian": (
        "d act(a, p) / d a under left perturbations: [I, -hat3(q), q] (3 x 7), q = a p",
        "act_left",
        "a",
    ),
}


#: The kernel of Ad(A^-1) from A's parts (compose's right Jacobian in a reads it at b).
KERNEL_AD_INVERSE = "sim3_compose_right_jacobian_a"


@cache
def kernel_formulas() -> dict[str, tuple[tuple[sp.Symbol, ...], sp.Matrix]]:
    """kernel name -> (its input symbols in order, its output matrix in them)."""
    m, n, r = _block("m"), _block("n"), _block("r")
    t, p, q = _vector("t"), _vector("p"), _vector("q")

    def flat(*ms: sp.Matrix) -> tuple[sp.Symbol, ...]:
        return tuple(s for mat in ms for s in mat)

    return {
        "sim3_adjoint": (flat(m, r, t), adjoint_formula(m, r, t)),
        "sim3_compose_right_jacobian_a": (flat(n, r, t), adjoint_of_inverse_formula(n, r, t)),
        "sim3_act_right_jacobian": (flat(m, p), act_right_formula(m, p)),
        "sim3_act_left_jacobian": (flat(q), act_left_formula(q)),
    }


def _kernel(name: str) -> Kernel:
    inputs, out = kernel_formulas()[name]
    rows, cols = out.shape
    return Kernel(
        name=name,
        summary=KERNELS[name][0] + f" (row-major {rows} x {cols} entries, elementwise).",
        source=f"derivations.group_jacobians.kernel_formulas[{name!r}]",
        inputs=inputs,
        steps=(),
        outputs=tuple(out),
        output_names=tuple(f"j{i}{j}" for i in range(rows) for j in range(cols)),
    )


@cache
def generated_kernels() -> tuple[Kernel, ...]:
    """The kernels of ``simlie/_generated/sim3_group.py`` (the generator's entry point)."""
    return tuple(_kernel(name) for name in KERNELS)


def _substitution(element: str) -> dict[sp.Symbol, sp.Expr]:
    """The parts of the rational element ``a`` (or ``b``) for the kernels' symbols, and
    the point x for p; q is A x."""
    e = _elements()
    rot, sc, tr = (e["r"], e["alpha"], e["t"]) if element == "a" else (e["r2"], e["beta"], e["t2"])
    a = sp.eye(4)
    a[:3, :3], a[:3, 3] = e["alpha"] * e["r"], e["t"]
    q = (a * e["x"].col_join(sp.Matrix([1])))[:3, 0]
    subs: dict[sp.Symbol, sp.Expr] = {}
    for name, value in (("m", sc * rot), ("n", rot.T / sc), ("r", rot)):
        subs.update({s: v for s, v in zip(_block(name), value, strict=True)})
    for name, value in (("t", tr), ("p", e["x"]), ("q", q)):
        subs.update({s: v for s, v in zip(_vector(name), value, strict=True)})
    return subs


def check_kernels() -> Check:
    """Each kernel's formula, on the parts of the symbolic elements, is the Jacobian
    derived from its definition; act in the point is m; compose's other two are I."""
    derived = derived_jacobians()
    for name, (_, source, element) in KERNELS.items():
        _, out = kernel_formulas()[name]
        assert _zero(out.xreplace(_substitution(element)) - derived[source]), name
    m = _block("m")
    assert _zero(m.xreplace(_substitution("a")) - derived["act_point"])
    # inverse's Jacobians are the negated Adjoint kernels on a's parts (negation is exact,
    # so simlie.inverse_jacobian negates those kernels instead of generating copies).
    ad_a, ad_a_inv = (kernel_formulas()[k][1] for k in ("sim3_adjoint", KERNEL_AD_INVERSE))
    assert _zero(-ad_a.xreplace(_substitution("a")) - derived["inverse_right"])
    assert _zero(-ad_a_inv.xreplace(_substitution("a")) - derived["inverse_left"])
    assert _zero(derived["compose_b_right"] - sp.eye(7))
    assert _zero(derived["compose_a_left"] - sp.eye(7))
    n, t = sp.MatrixSymbol("n", 3, 3), sp.MatrixSymbol("t", 3, 1)
    hat_t = sp.MatrixSymbol(r"\hat{t}", 3, 3)
    shown = sp.BlockMatrix(
        [
            [n, -n * hat_t, n * t],
            [sp.ZeroMatrix(3, 3), sp.MatrixSymbol("R", 3, 3).T, sp.ZeroMatrix(3, 1)],
            [sp.ZeroMatrix(1, 3), sp.ZeroMatrix(1, 3), sp.Identity(1)],
        ]
    )
    return Check(
        "group-jacobian-kernels",
        "The generated Jacobians of compose, inverse and act, in the parts m, n, R, t",
        "derived",
        "each kernel of simlie/_generated/sim3_group.py, with m = alpha R, n = R^T/alpha, "
        "r = R, t, p and q = A p of a symbolic element (rational rotation), equals the "
        "Jacobian derived from its definition in derivations/adjoint.py (exact rational "
        "identities); inverse's right and left Jacobians are the negated Ad(A) and "
        "Ad(A^-1) kernels; compose's right Jacobian in b and left one in a are I, act's "
        "in the point is m",
        latex={
            "adjoint of the inverse": r"\mathrm{Ad}(A^{-1}) = "
            + tex(shown).replace(r"\mathbb{I}", "1")
        },
    )


def _ad(xi: sp.Matrix) -> sp.Matrix:
    """ad_xi from the bracket of 4x4 matrices (its columns: vee([X, E_k]))."""
    from derivations.adjoint import _sim3_hat, _sim3_vee

    x = _sim3_hat(xi)
    cols = []
    for k in range(7):
        e = _sim3_hat(sp.Matrix([int(i == k) for i in range(7)]))
        cols.append(_sim3_vee(x * e - e * x))
    return sp.Matrix.hstack(*cols)


def check_left_jacobian() -> Check:
    """ad is odd in xi, so sum ad_xi^k/(k+1)! = sum (-ad_{-xi})^k/(k+1)!: J_l(xi) =
    J_r(-xi) term by term (every order, not a truncation)."""
    _, _, _, xi = _symbols()
    assert _zero(_ad(-xi) + _ad(xi))
    return Check(
        "left-jacobian-exp",
        "J_l(xi) = J_r(-xi): the left Jacobian of exp from the right one",
        "derived",
        "ad_{-xi} = -ad_xi as a matrix identity (bracket of symbolic 4x4 matrices), so the "
        "series sum ad^k/(k+1)! and sum (-ad)^k/(k+1)! agree term by term at -xi; the "
        "same for their inverses",
        latex={
            "left": r"J_l(\xi) = \sum_k \frac{\mathrm{ad}_\xi^k}{(k+1)!} = J_r(-\xi)",
        },
    )


def checks() -> list[Check]:
    """Check the kernels of the group Jacobians against their derivations, and the
    left Jacobian of exp."""
    return [check_kernels(), check_left_jacobian()]
