"""Closed form of V^{-1} = p I + q Omega + r Omega^2 (not in the paper; Sec. VI's log needs it).

Any matrix commuting-polynomial in Omega reduces to span{I, Omega, Omega^2} because
Omega^3 = -theta^2 Omega, so V^{-1} (a power series in Omega where it exists) has that
form.  We solve the 3x3 linear system (a I + b Omega + c Omega^2)(p I + q Omega + r Omega^2)
= I for p, q, r, insert a, b, c of eq. (20), and reduce to

    p = psi(lam),  q theta = Im psi(z),  p - r theta^2 = Re psi(z),
    psi(z) = z/(e^z - 1) = 1/phi(z),  z = lam + i theta,

with D = |e^z - 1|^2 = e^{2 lam} - 2 e^lam cos theta + 1 in the denominators.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from derivations._algebra import is_zero, matrix_is_zero
from derivations._report import Check
from derivations.common import hat3, lam, theta
from derivations.theorem43 import (
    paper_v_coefficients,
    spectral_matrix,
    spectral_v_parts,
    v_from_coefficients,
)

Coefficients = tuple[sp.Expr, sp.Expr, sp.Expr]


def psi(z: sp.Expr) -> sp.Expr:
    """psi(z) = z/(e^z - 1) = 1/phi(z)."""
    return z / (sp.exp(z) - 1)


@cache
def generic_inverse() -> Coefficients:
    """(p, q, r) in terms of generic V-coefficients (va, vb, vc) and theta."""
    va, vb, vc, p, q, r, w = sp.symbols("v_a v_b v_c p q r W")
    # Multiply in the algebra R[W]/(W^3 + theta^2 W), W standing for Omega.
    prod = sp.rem(
        sp.expand((va + vb * w + vc * w**2) * (p + q * w + r * w**2)), w**3 + theta**2 * w, w
    )
    poly = sp.Poly(sp.expand(prod), w)
    eqs = [poly.coeff_monomial(w**j) - (1 if j == 0 else 0) for j in range(3)]
    (sol,) = sp.linsolve(eqs, [p, q, r])
    return tuple(sp.factor(x) for x in sol)


def _denominator() -> sp.Expr:
    """D = |e^z - 1|^2."""
    return sp.exp(2 * lam) - 2 * sp.exp(lam) * sp.cos(theta) + 1


@cache
def v_inverse_coefficients() -> Coefficients:
    """(p, q, r) with V^{-1} = p I + q Omega + r Omega^2, simplified closed form.

    Checked in :func:`checks` against the linear solve with eq. (20) inserted and against
    the psi form; valid for theta > 0 and V invertible (D != 0, see invertibility.py).
    """
    el, s, co, d = sp.exp(lam), sp.sin(theta), sp.cos(theta), _denominator()
    p = lam / (el - 1)
    q = (theta * (el * co - 1) - lam * el * s) / (theta * d)
    r = (p - (lam * (el * co - 1) + theta * el * s) / d) / theta**2
    return p, q, r


@cache
def spectral_inverse_parts() -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """(psi(lam), Re psi(z), Im psi(z)), z = lam + i theta, in real form."""
    pz = sp.expand_complex(psi(lam + sp.I * theta))
    return psi(lam), sp.re(pz), sp.im(pz)


def checks() -> list[Check]:
    """Derive V^{-1} and check it."""
    p, q, r = v_inverse_coefficients()
    subs = dict(zip(sp.symbols("v_a v_b v_c"), paper_v_coefficients(), strict=True))
    for solved, closed in zip(generic_inverse(), (p, q, r), strict=True):
        assert is_zero(solved.subs(subs) - closed)
    ps_l, re_z, im_z = spectral_inverse_parts()
    assert is_zero(p - ps_l)
    assert is_zero(q * theta - im_z)
    assert is_zero(p - r * theta**2 - re_z)
    n = sp.symbols("n1 n2 n3", real=True)
    om = theta * hat3(n)
    prod = v_from_coefficients(paper_v_coefficients(), om) * v_from_coefficients((p, q, r), om)
    assert matrix_is_zero(prod - sp.eye(3), axis=n)
    # The spectral form (theorem43's, which the kernels use) with psi is this inverse.
    v_inv = spectral_matrix(ps_l, re_z, im_z, n)
    assert matrix_is_zero(v_inv - v_from_coefficients((p, q, r), om), axis=n)
    assert matrix_is_zero(spectral_matrix(*spectral_v_parts(), n) * v_inv - sp.eye(3), axis=n)
    om_sym, eye = sp.Symbol(r"\Omega"), sp.Symbol("I")
    return [
        Check(
            "v-inverse",
            "V^{-1} = p I + q Omega + r Omega^2 in closed form",
            "derived",
            "3x3 linear system in R[Omega]/(Omega^3 + theta^2 Omega) solved and reduced; "
            "V V^{-1} = I exactly (unit axis)",
            latex={
                "p": sp.latex(p),
                "q": sp.latex(q),
                "r": sp.latex(r),
                "V_inv": sp.latex(sp.Eq(sp.Symbol("V^{-1}"), p * eye + q * om_sym + r * om_sym**2)),
            },
        ),
        Check(
            "v-inverse-spectral",
            "V^{-1} = psi(lam) n n^T + Re psi(z) (I - n n^T) + Im psi(z) hat(n)",
            "derived",
            "p = psi(lam), q theta = Im psi(z), p - r theta^2 = Re psi(z), psi = z/(e^z - 1)",
            latex={
                "psi": sp.latex(sp.Eq(sp.Function(r"\psi")(sp.Symbol("z")), psi(sp.Symbol("z")))),
                "re_psi": sp.latex(re_z),
                "im_psi": sp.latex(im_z),
            },
        ),
    ]
