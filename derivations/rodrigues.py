"""Eq. (15), Rodrigues: e^Omega = I + (sin theta/theta) Omega + ((1 - cos theta)/theta^2) Omega^2.

Derived from Omega^3 = -theta^2 Omega (theta^2 = a^2 + b^2 + c^2, Omega of eq. (14)),
which folds the exponential series onto {I, Omega, Omega^2}; then re-checked as the
unique solution of dE/ds = Omega E, E(0) = I, and shown to lie in SO(3).
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from derivations._algebra import is_zero, matrix_is_zero, reduce_relations, to_polynomial_vars
from derivations._report import Check
from derivations._shape import combination_latex, shaped_latex
from derivations.common import a, b, c, omega_matrix, theta, unit_axis_omega

_m = sp.Symbol("m", integer=True, nonnegative=True)


def cube_residual() -> sp.Matrix:
    """Omega^3 + (a^2 + b^2 + c^2) Omega, expanded entrywise in a, b, c."""
    om = omega_matrix()
    return (om**3 + (a**2 + b**2 + c**2) * om).expand()


def cube_identity_holds() -> bool:
    """Omega^3 = -(a^2 + b^2 + c^2) Omega, entrywise as polynomials in a, b, c."""
    return bool(cube_residual() == sp.zeros(3, 3))


@cache
def rodrigues_coefficients() -> tuple[sp.Expr, sp.Expr]:
    """(A, B) with e^Omega = I + A Omega + B Omega^2, summed from the series.

    With Omega^{2m+1} = (-theta^2)^m Omega and Omega^{2m+2} = (-theta^2)^m Omega^2, the
    odd terms of sum Omega^k/k! give A and the even ones (k >= 2) give B.
    """
    big_a = sp.summation((-1) ** _m * theta ** (2 * _m) / sp.factorial(2 * _m + 1), (_m, 0, sp.oo))
    big_b = sp.summation((-1) ** _m * theta ** (2 * _m) / sp.factorial(2 * _m + 2), (_m, 0, sp.oo))
    return sp.simplify(big_a), sp.simplify(big_b)


def rodrigues_matrix(om: sp.Matrix, ang: sp.Expr = theta) -> sp.Matrix:
    """I + A(ang) om + B(ang) om^2 (eq. (15) with the angle of om given as ``ang``)."""
    big_a, big_b = rodrigues_coefficients()
    return sp.eye(3) + big_a.subs(theta, ang) * om + big_b.subs(theta, ang) * om**2


def _reduced(expr: sp.Expr, axis: tuple[sp.Symbol, ...]) -> sp.Expr:
    """Numerator of ``expr`` reduced modulo sin^2 + cos^2 = 1 and |axis| = 1 (see _algebra)."""
    return reduce_relations(sp.numer(sp.together(to_polynomial_vars(expr))), axis)


def printed_eq15() -> tuple[sp.Expr, sp.Expr]:
    """(A, B) of eq. (15) as printed: sin(theta)/theta and (1 - cos theta)/theta^2 (the
    mutation tests, tests/test_mutations.py, replace it)."""
    return sp.sin(theta) / theta, (1 - sp.cos(theta)) / theta**2


def _printed_matrix(om: sp.Matrix, ang: sp.Expr) -> sp.Matrix:
    """I + A(ang) om + B(ang) om^2 with the printed A, B."""
    big_a, big_b = printed_eq15()
    return sp.eye(3) + big_a.subs(theta, ang) * om + big_b.subs(theta, ang) * om**2


def _check_cube() -> None:
    """Omega^3 = -theta^2 Omega, and the folding rule on powers 3..6 (unit axis)."""
    assert cube_identity_holds()
    om, n = unit_axis_omega()
    for k in range(3, 7):
        j = (k - 1) // 2
        folded = (-(theta**2)) ** j * (om if k % 2 else om**2)
        assert matrix_is_zero(om**k - folded, axis=n)


def _check_eq15() -> None:
    """The summed series equal the printed A, B; the printed E(s) = e^{s Omega} solves
    E' = Omega E, E(0) = I."""
    big_a, big_b = rodrigues_coefficients()
    printed_a, printed_b = printed_eq15()
    assert sp.simplify(big_a - printed_a) == 0
    assert sp.simplify(big_b - printed_b) == 0
    om, n = unit_axis_omega()
    s = sp.Symbol("s", real=True)
    e_s = _printed_matrix(s * om, s * theta)
    assert matrix_is_zero(e_s.diff(s) - om * e_s, axis=n, trig_arg=s * theta)
    assert e_s.applyfunc(lambda x: sp.limit(x, s, 0)) == sp.eye(3)


def _check_in_so3() -> tuple[sp.Matrix, sp.Expr]:
    """The printed (15) is a rotation: R^T R = I, det R = 1 (reduced forms returned)."""
    om, n = unit_axis_omega()
    rot = _printed_matrix(om, theta)
    assert matrix_is_zero(rot.T * rot - sp.eye(3), axis=n)
    assert is_zero(rot.det() - 1, axis=n)
    orth = (rot.T * rot - sp.eye(3)).applyfunc(lambda x: _reduced(x, n))
    return orth, _reduced(rot.det() - 1, n) + 1


def checks() -> list[Check]:
    """Derive (15) and check it is the exponential and a rotation."""
    _check_cube()
    _check_eq15()
    orth, det = _check_in_so3()
    om_abc = omega_matrix()
    cube = (om_abc**3).applyfunc(sp.factor)
    big_a, big_b = rodrigues_coefficients()
    printed_a, printed_b = printed_eq15()
    om_sym = sp.Symbol(r"\Omega")
    om_mat, mat_r = (sp.MatrixSymbol(x, 3, 3) for x in (r"\Omega", "R"))
    fold = sp.Symbol("m", integer=True, nonnegative=True)
    # R = e^{theta hat(n)} of (15): the coefficients of hat(n), hat(n)^2 are A theta, B theta^2.
    rot_form = combination_latex(
        "R",
        [
            (sp.Integer(1), "I"),
            (sp.simplify(printed_a * theta), r"\hat{n}"),
            (sp.simplify(printed_b * theta**2), r"\hat{n}^{2}"),
        ],
    )
    return [
        Check(
            "omega-cube",
            "Omega^3 = -theta^2 Omega for Omega of eq. (14)",
            "verified",
            "polynomial identity in a, b, c",
            latex={
                "paper (14)": sp.latex(sp.Eq(om_mat, om_abc), mat_delim="("),
                "Omega^3, computed": sp.latex(sp.Eq(om_mat**3, cube), mat_delim="("),
                "result (theta^2 = a^2 + b^2 + c^2)": sp.latex(
                    sp.Eq(om_mat**3 + (a**2 + b**2 + c**2) * om_mat, cube_residual()),
                    mat_delim="(",
                ),
                "folding rule (n unit axis, powers 3 to 6 checked)": sp.latex(
                    sp.Eq(om_sym ** (2 * fold + 1), (-(theta**2)) ** fold * om_sym, evaluate=False)
                ),
            },
        ),
        Check(
            "eq15-rodrigues",
            "Eq. (15): Rodrigues' formula",
            "verified",
            "series folded by Omega^3 = -theta^2 Omega and summed: A = sin(theta)/theta, "
            "B = (1 - cos theta)/theta^2; E(s) solves E' = Omega E, E(0) = I",
            latex={
                "paper (15)": combination_latex(
                    r"e^{\Omega}",
                    [(sp.Integer(1), "I"), (printed_a, r"\Omega"), (printed_b, r"\Omega^{2}")],
                ),
                "A": sp.latex(big_a),
                "B": sp.latex(big_b),
                "eq15": combination_latex(
                    r"e^{\Omega}",
                    [(sp.Integer(1), "I"), (big_a, r"\Omega"), (big_b, r"\Omega^{2}")],
                    shaped_latex,
                ),
            },
        ),
        Check(
            "rodrigues-in-SO3",
            "e^Omega of (15) is a rotation",
            "verified",
            "R^T R = I and det R = 1 modulo sin^2 + cos^2 = 1, |n| = 1",
            latex={
                "paper (15), unit axis n (Omega = theta hat(n))": rot_form,
                "R^T R - I, reduced": sp.latex(
                    sp.Eq(mat_r.T * mat_r - sp.Identity(3), orth), mat_delim="("
                ),
                "det R, reduced": sp.latex(sp.Eq(sp.Determinant(mat_r), det)),
            },
        ),
    ]
