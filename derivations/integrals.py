"""Eqs. (23)-(25): the integrals of e^{lam t} sin(theta t) and e^{lam t} cos(theta t).

The paper obtains both from the complex primitive of e^{(lam + i theta) t}, eq. (23),
by taking imaginary and real parts, eqs. (24) and (25).  We redo exactly that, and
cross-check with SymPy's own real integration.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from derivations._algebra import is_zero
from derivations._report import Check
from derivations._shape import printed_latex, shaped_latex
from derivations.common import lam, t, theta

_Z = sp.Symbol("z", nonzero=True)


@cache
def _generic_primitive() -> sp.Expr:
    """int_0^1 e^{z t} dt for a generic z != 0, as one fraction: (e^z - 1)/z."""
    # A generic nonzero z, so SymPy does not split off the z = 0 case.
    return sp.together(sp.integrate(sp.exp(_Z * t), (t, 0, 1)))


def primitive(z: sp.Expr) -> sp.Expr:
    """phi(z) = int_0^1 e^{z t} dt, derived (z != 0): the function whose values at the
    eigenvalues of Gamma give V (:func:`derivations.theorem43.spectral_v_parts`) and the
    kernels' phi (:func:`derivations.kernel_series.phi_closed`)."""
    return _generic_primitive().subs(_Z, z)


@cache
def complex_primitive() -> sp.Expr:
    """Right side of eq. (23): int_0^1 e^{z t} dt for z = lam + i theta (z != 0)."""
    # theta > 0 in common.py guarantees z = lam + i theta != 0.
    return primitive(lam + sp.I * theta)


@cache
def sin_integral() -> sp.Expr:
    """int_0^1 e^{lam t} sin(theta t) dt = Im of eq. (23), derived."""
    return sp.im(sp.expand_complex(complex_primitive()))


@cache
def cos_integral() -> sp.Expr:
    """int_0^1 e^{lam t} cos(theta t) dt = Re of eq. (23), derived."""
    return sp.re(sp.expand_complex(complex_primitive()))


def paper_eq23(z: sp.Expr) -> sp.Expr:
    """Eq. (23)'s right side as printed: (e^z - 1)/z."""
    return (sp.exp(z) - 1) / z


def paper_sin_integral() -> sp.Expr:
    """Eq. (24) as printed."""
    el = sp.exp(lam)
    return (theta * (1 - el * sp.cos(theta)) + el * lam * sp.sin(theta)) / (lam**2 + theta**2)


def paper_cos_integral() -> sp.Expr:
    """Eq. (25) as printed."""
    el = sp.exp(lam)
    return (lam * (el * sp.cos(theta) - 1) + el * theta * sp.sin(theta)) / (lam**2 + theta**2)


def _integral(integrand: sp.Expr) -> sp.Integral:
    """int_0^1 integrand dt, unevaluated (the left side of (23)-(25))."""
    return sp.Integral(integrand, (t, 0, 1))


def _direct(kernel: sp.Expr) -> sp.Expr:
    # conds="none": theta > 0 already excludes lam^2 + theta^2 = 0.
    return sp.integrate(sp.exp(lam * t) * kernel, (t, 0, 1), conds="none")


def checks() -> list[Check]:
    """Derive (23)-(25) and compare with the printed forms."""
    z = lam + sp.I * theta
    prim = complex_primitive()
    assert is_zero(sp.expand_complex(prim - paper_eq23(z)))
    for derived, printed, kernel in (
        (sin_integral(), paper_sin_integral(), sp.sin(theta * t)),
        (cos_integral(), paper_cos_integral(), sp.cos(theta * t)),
    ):
        assert is_zero(derived - printed), (derived, printed)
        assert is_zero(_direct(kernel) - printed)
    sin_kernel = sp.exp(lam * t) * sp.sin(theta * t)
    cos_kernel = sp.exp(lam * t) * sp.cos(theta * t)
    sin_derived, cos_derived = (sp.together(f()) for f in (sin_integral, cos_integral))
    return [
        Check(
            "eq23-complex-primitive",
            "Eq. (23): int_0^1 e^{(lam + i theta) t} dt = (e^{lam + i theta} - 1)/(lam + i theta)",
            "verified",
            "SymPy integration in a generic z != 0, then z = lam + i theta",
            latex={
                "paper (23)": sp.latex(sp.Eq(_integral(sp.exp(z * t)), paper_eq23(z))),
                "eq23": sp.latex(sp.Eq(_integral(sp.exp(z * t)), prim)),
            },
        ),
        Check(
            "eq24-sin-integral",
            "Eq. (24): int_0^1 e^{lam t} sin(theta t) dt",
            "verified",
            "Im of (23) equals the printed form; direct real integration agrees",
            latex={
                "paper (24)": printed_latex(sp.Eq(_integral(sin_kernel), paper_sin_integral())),
                "eq24": shaped_latex(sp.Eq(_integral(sin_kernel), sin_derived)),
            },
        ),
        Check(
            "eq25-cos-integral",
            "Eq. (25): int_0^1 e^{lam t} cos(theta t) dt",
            "verified",
            "Re of (23) equals the printed form; direct real integration agrees",
            latex={
                "paper (25)": printed_latex(sp.Eq(_integral(cos_kernel), paper_cos_integral())),
                "eq25": shaped_latex(sp.Eq(_integral(cos_kernel), cos_derived)),
            },
        ),
    ]
