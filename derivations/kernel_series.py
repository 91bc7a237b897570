"""Series branches of the two scalar functions the generated kernels use.

simlie evaluates V and V^-1 in their spectral form (see :mod:`derivations.kernels`), which
needs only two analytic functions of z = lambda + i theta:

    phi(z) = (e^z - 1)/z     (eigenvalues of V, Prop. 5.1),
    psi(z) = z/(e^z - 1)     (eigenvalues of V^-1).

Both have a removable singularity at z = 0 only (psi's other singularities, z = 2 pi i k with
k != 0, are where V is singular).  Away from z = 0 the closed forms are evaluated with a
componentwise-accurate complex expm1; near z = 0 the imaginary part of the quotient cancels.
This module derives, for each function:

1. the cancellation factor kappa(r) of the closed form: the ratio of the rounding-error
   bound of the computed real and imaginary parts to their size, maximised over the circle
   |z| = r (evaluated in 50-digit arithmetic);
2. rho, the radius below which kappa exceeds 2**LOSS_BITS (the closed form is only used
   where it keeps all but LOSS_BITS bits);
3. the series order N: the smallest number of terms whose rigorous remainder bound stays
   below half an ulp (2**-54 relative) on the whole disk |z| <= rho, and the switch radius
   r*(N) >= rho: the largest radius on which that N-term series is still exact to half an ulp.
   The kernels use the series for |z| <= r*(N) and the closed form beyond.

The only chosen number is LOSS_BITS; everything else follows from it.
"""

from __future__ import annotations

import functools
import sys
from collections.abc import Callable
from dataclasses import dataclass

import mpmath as mp
import sympy as sp

from derivations._report import Check
from derivations._shape import series_latex
from derivations.common import largest_radius, phi_mp, psi_mp

#: The closed form may lose at most this many bits to cancellation where it is used.
LOSS_BITS = 2
#: Half an ulp, relative, in float64.
HALF_ULP = mp.mpf(2) ** -54

z = sp.Symbol("z")


@dataclass(frozen=True)
class SeriesBranch:
    """A derived series branch: f(z) ~ sum_{k<N} coeffs[k] z^k for |z| <= radius."""

    name: str
    coefficients: tuple[sp.Rational, ...]
    radius: float
    rho: float
    kappa_at_radius: float
    remainder_at_radius: float

    @property
    def order(self) -> int:
        return len(self.coefficients)

    def polynomial(self, var: sp.Expr) -> sp.Expr:
        """The truncated series in Horner form."""
        poly = sum(cf * var**k for k, cf in enumerate(self.coefficients))
        return sp.horner(sp.Poly(poly, var)) if self.order > 1 else poly


def phi_closed(var: sp.Expr, exp_at: sp.Expr | None = None) -> sp.Expr:
    """phi(z) = (e^z - 1)/z as evaluated by the kernels: the primitive of eq. (23)
    (:func:`derivations.integrals.primitive`, derived) with e^z - 1 as expm1 (accurate
    near 0), e^z taken at ``exp_at`` (the reduced argument; ``var`` if not given)."""
    from sympy.codegen.cfunctions import expm1

    from derivations.integrals import primitive

    at = var if exp_at is None else exp_at
    closed = primitive(var).subs(sp.exp(var) - 1, expm1(at))
    assert not closed.has(sp.exp), f"e^z - 1 not found in {closed}"
    return closed


def psi_closed(var: sp.Expr, exp_at: sp.Expr | None = None) -> sp.Expr:
    """psi(z) = z/(e^z - 1) = 1/phi(z) (:func:`phi_closed`)."""
    return 1 / phi_closed(var, exp_at)


# --- large Re z: the closed forms' overflow ------------------------------------------
# z/(e^z - 1) and (e^z - 1)/z are complex divisions (Smith's algorithm, NumPy's and the C
# runtime's simlie_cdiv), whose intermediate |Re d| + |Im d| <= sqrt(2) |d| of the
# numerator or divisor d = e^z - 1 overflows once sqrt(2) e^lam > max, although psi is
# tiny there and phi finite up to lam ~ ln(max) + ln|z|.  Beyond the switch the kernels
# use forms without a large intermediate:
#
#     psi(z) = e^{-z} psi(-z) = (-z e^{-z/2} / (e^{-z} - 1)) e^{-z/2},
#     phi(z) = e^{z} phi(-z)  = (e^{z/2} / z) e^{z/2} - 1/z,
#
# each factor bounded by about |z| e^{|lam|/2} (e^{-z} - 1 = -1 + O(e^{-lam}) has no
# cancellation there), and e^{-z/2} split in two so that no intermediate is subnormal
# where psi itself is normal.

#: float64's largest finite value, exactly.
_MAX = mp.mpf(sys.float_info.max)


@functools.cache
def large_switch() -> float:
    """Re z above which the kernels use the large-Re-z forms: the largest float lam whose
    closed forms' division intermediates, sqrt(2) (e^lam + 1), stay below max with a
    margin of 2^-40 relative (for the rounding of e^lam, a few units of 2^-52)."""
    with mp.workdps(50):
        limit = mp.log(_MAX / (mp.sqrt(2) * (1 + mp.mpf(2) ** -40))) - mp.mpf(2) ** -40
        value = float(limit)
        if mp.mpf(value) > limit:  # round down: the float test lam > switch is safe
            value = float(mp.mpf(value) * (1 - mp.mpf(2) ** -52))
        return value


def psi_large(var: sp.Expr, exp_at: sp.Expr) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """(numerator, divisor, factor) of psi(z) = quotient(num, div) * factor for Re z
    beyond :func:`large_switch`, e^z taken at ``exp_at``: -z e^{-zr/2}, expm1(-zr),
    e^{-zr/2}."""
    from sympy.codegen.cfunctions import expm1

    half = sp.exp(-exp_at / 2)
    return -var * half, expm1(-exp_at), half


def phi_large(var: sp.Expr, exp_at: sp.Expr) -> tuple[sp.Expr, sp.Expr, sp.Expr]:
    """(numerator, factor, addend) of phi(z) = quotient(num, z) * factor + addend for Re z
    beyond :func:`large_switch`: e^{zr/2}, e^{zr/2}, -1/z."""
    half = sp.exp(exp_at / 2)
    return half, half, -1 / var


def _check_large_forms() -> str:
    """The large-Re-z forms equal phi and psi (symbolic), their factors stay finite and
    normal where they are used, and the closed forms' intermediates stay finite up to the
    switch."""
    from derivations.integrals import primitive

    zs = sp.Symbol("z")
    num, div, factor = psi_large(zs, zs)
    psi_form = (num / div * factor).rewrite(sp.exp)
    assert sp.simplify(psi_form - 1 / primitive(zs)) == 0
    num, factor, add = phi_large(zs, zs)
    assert sp.simplify(num / zs * factor + add - primitive(zs)) == 0
    switch = mp.mpf(large_switch())
    with mp.workdps(50):
        # Up to the switch: the division intermediate sqrt(2) (e^lam + 1) is below max.
        assert mp.sqrt(2) * (mp.exp(switch) + 1) < _MAX
        # Beyond it: e^{-lam} < 2^-1000, so e^{-z} - 1 = -1 + O(2^-1000): no cancellation;
        # the half factor e^{-lam/2} is a normal float up to lam = ln(max) (every scale a
        # finite matrix has), and so is psi(lam) ~ lam e^{-lam} there.
        assert mp.exp(-switch) < mp.mpf(2) ** -1000
        top = mp.log(_MAX)
        assert mp.exp(-top / 2) > mp.mpf(2) ** -1022
        assert top / mp.expm1(top) > mp.mpf(2) ** -1022
    return (
        f"psi(z) = e^-z psi(-z) and phi(z) = e^z phi(-z) for Re z > {large_switch()!r} "
        "(the closed forms' complex-division intermediates overflow beyond it)"
    )


def phi_coefficient(k: int) -> sp.Rational:
    """Taylor coefficient of phi: 1/(k+1)! (Prop. 4.1, V = sum Gamma^k/(k+1)!)."""
    return sp.Rational(1, sp.factorial(k + 1))


def psi_coefficient(k: int) -> sp.Rational:
    """Taylor coefficient of psi: B_k/k! with B_1 = -1/2 (generating function of Bernoulli)."""
    return sp.Rational(sp.bernoulli(k) if k != 1 else sp.Rational(-1, 2), sp.factorial(k))


# --- remainder bounds -----------------------------------------------------------------
# Both the value (normwise) and the imaginary part relative to itself are bounded: for a
# power series with real coefficients, |Im z^k| <= k r^(k-1) |Im z| (since |Im z^k / Im z|
# = |sum_j z^j conj(z)^(k-1-j)| <= k r^(k-1)), so Im f / Im z is majorised termwise.


def _majorant(coeff: Callable[[int], mp.mpf], r: mp.mpf, start: int, deriv: bool) -> mp.mpf:
    """sum_{k>=start} |c_k| r^k (or k |c_k| r^(k-1)), summed until terms are negligible."""
    total = mp.mpf(0)
    k = start
    while True:
        term = abs(coeff(k)) * (k * r ** (k - 1) if deriv else r**k)
        total += term
        if k > start + 8 and term < total * mp.mpf(10) ** -30:
            return total
        k += 1


def _phi_abs(k: int) -> mp.mpf:
    return 1 / mp.factorial(k + 1)


def _psi_abs(k: int) -> mp.mpf:
    # Rigorous majorant of |B_k/k!|: exact for k <= 1, 2 zeta(k) / (2 pi)^k <= 2 zeta(2) /
    # (2 pi)^k for k >= 2 (zero for odd k >= 3, which the bound ignores conservatively).
    if k == 0:
        return mp.mpf(1)
    if k == 1:
        return mp.mpf(1) / 2
    return _PI2_OVER_3 / (2 * mp.pi) ** k


with mp.workdps(50):
    _PI2_OVER_3 = 2 * mp.zeta(2)  # = pi^2/3


def _relative_remainder(
    coeff: Callable[[int], mp.mpf], f: Callable[[mp.mpc], mp.mpc], n: int, r: mp.mpf
) -> mp.mpf:
    """Remainder bound of the n-term series on |z| <= r, relative to the function.

    Returns the larger of tail/|f| (normwise) and tail_Im/|Im f| (imaginary part, through
    the divided difference Im f / Im z), with the minima of |f| and |Im f / Im z| over the
    disk taken on a polar grid, less a margin of 1/16 for the grid.
    """
    value_min, imag_min = _minima_on_disk(f, r)
    value_tail = _majorant(coeff, r, n, deriv=False)
    imag_tail = _majorant(coeff, r, max(n, 1), deriv=True)
    return max(value_tail / value_min, imag_tail / imag_min) * mp.mpf(16) / 15


@functools.cache
def _minima_on_disk(f: Callable[[mp.mpc], mp.mpc], r: mp.mpf) -> tuple[mp.mpf, mp.mpf]:
    value_min, imag_min = mp.inf, mp.inf
    for i in range(1, 13):
        radius = r * i / 12
        for j in range(49):
            # Angles in (0, pi): Im z > 0, the divided difference is well defined; the
            # conjugate half gives the same values.
            angle = mp.pi * (j + mp.mpf(1) / 2) / 49
            zz = mp.mpc(radius * mp.cos(angle), radius * mp.sin(angle))
            fz = f(zz)
            value_min = min(value_min, abs(fz))
            imag_min = min(imag_min, abs(fz.imag / zz.imag))
    return value_min, imag_min


# --- cancellation of the closed forms ---------------------------------------------------


def _expm1_parts(lam: mp.mpf, th: mp.mpf) -> tuple[mp.mpf, mp.mpf, mp.mpf]:
    """Re and Im of e^z - 1 and the size of the terms the real part is computed from.

    The complex expm1 computes Re = expm1(lam) cos(th) - 2 sin^2(th/2), Im = e^lam sin(th).
    """
    re_terms = abs(mp.expm1(lam) * mp.cos(th)) + 2 * mp.sin(th / 2) ** 2
    re = mp.expm1(lam) * mp.cos(th) - 2 * mp.sin(th / 2) ** 2
    im = mp.exp(lam) * mp.sin(th)
    return re, im, re_terms


def _kappa_phi(lam: mp.mpf, th: mp.mpf) -> mp.mpf:
    # phi = d / z with d = e^z - 1: Re = (dx lam + dy th)/|z|^2, Im = (dy lam - dx th)/|z|^2.
    dx, dy, dx_terms = _expm1_parts(lam, th)
    im_err = abs(dy * lam) + dx_terms * th
    re_err = dx_terms * abs(lam) + abs(dy * th)
    return max(im_err / abs(dy * lam - dx * th), re_err / abs(dx * lam + dy * th))


def _kappa_psi(lam: mp.mpf, th: mp.mpf) -> mp.mpf:
    # psi = z / d: Re = (lam dx + th dy)/|d|^2, Im = (th dx - lam dy)/|d|^2.
    dx, dy, dx_terms = _expm1_parts(lam, th)
    im_err = th * dx_terms + abs(lam * dy)
    re_err = abs(lam) * dx_terms + abs(th * dy)
    return max(im_err / abs(th * dx - lam * dy), re_err / abs(lam * dx + th * dy))


def max_cancellation(kappa: Callable[[mp.mpf, mp.mpf], mp.mpf], r: mp.mpf) -> mp.mpf:
    """max of kappa over the upper half circle |z| = r (the lower half is its mirror)."""
    with mp.workdps(50):
        angles = [mp.pi * (j + mp.mpf(1) / 2) / 48 for j in range(48)]
        return max(kappa(r * mp.cos(a), r * mp.sin(a)) for a in angles)


def _derive_branch(
    name: str,
    exact: Callable[[int], sp.Rational],
    majorant: Callable[[int], mp.mpf],
    function: Callable[[mp.mpc], mp.mpc],
    kappa: Callable[[mp.mpf, mp.mpf], mp.mpf],
) -> SeriesBranch:
    with mp.workdps(50):
        limit = mp.mpf(2) ** LOSS_BITS
        rho = largest_radius(lambda r: max_cancellation(kappa, mp.mpf(r)) > limit, 1e-4, 2.0)
        # The predicate above is "closed form too lossy"; rho is the edge of that region.
        n = 1
        while _relative_remainder(majorant, function, n, mp.mpf(rho)) > HALF_ULP:
            n += 1
            if n > 60:
                raise ArithmeticError(f"{name}: no series order reaches half an ulp at {rho}")
        # The largest float at which the n-term series is within half an ulp: the float
        # test |z| <= radius is on the safe side of the bound.
        radius_f = largest_radius(
            lambda r: _relative_remainder(majorant, function, n, mp.mpf(r)) <= HALF_ULP,
            rho,
            2 * rho,
        )
        return SeriesBranch(
            name=name,
            coefficients=tuple(exact(k) for k in range(n)),
            radius=radius_f,
            rho=rho,
            kappa_at_radius=float(max_cancellation(kappa, mp.mpf(radius_f))),
            remainder_at_radius=float(_relative_remainder(majorant, function, n, mp.mpf(radius_f))),
        )


@functools.cache
def phi_branch() -> SeriesBranch:
    """The derived series branch of phi(z) = (e^z - 1)/z."""
    return _derive_branch("phi", phi_coefficient, _phi_abs, phi_mp, _kappa_phi)


@functools.cache
def psi_branch() -> SeriesBranch:
    """The derived series branch of psi(z) = z/(e^z - 1)."""
    return _derive_branch("psi", psi_coefficient, _psi_abs, psi_mp, _kappa_psi)


def _check_series(branch: SeriesBranch, closed: sp.Expr) -> None:
    """The coefficients are the Taylor coefficients of the closed form (symbolically)."""
    taylor = sp.series(closed, z, 0, branch.order).removeO()
    poly = sum(cf * z**k for k, cf in enumerate(branch.coefficients))
    assert sp.expand(taylor - poly) == 0, f"{branch.name}: series differs from Taylor"
    # Value and first derivative agree at the removable singularity.
    assert sp.limit(closed, z, 0) == branch.coefficients[0]
    assert sp.limit(sp.diff(closed, z), z, 0) == branch.coefficients[1]


def checks() -> list[Check]:
    """Derive both branches and check them against the functions' definitions."""
    from derivations.integrals import primitive

    out = []
    for branch, closed in ((phi_branch(), primitive(z)), (psi_branch(), 1 / primitive(z))):
        _check_series(branch, closed)
        assert branch.kappa_at_radius <= 2**LOSS_BITS
        assert branch.remainder_at_radius <= float(HALF_ULP)
        # The series radius is far below the large-Re-z switch: the branches are nested.
        assert branch.radius < large_switch()
        out.append(
            Check(
                key=f"kernel-series-{branch.name}",
                title=f"series branch of {branch.name}(z) for the kernels",
                status="derived",
                detail=(
                    f"{branch.order} terms for |z| <= {branch.radius!r} "
                    f"(closed form loses > {LOSS_BITS} bits below |z| = {branch.rho:.4g}; "
                    f"remainder <= {branch.remainder_at_radius:.2e} relative at the switch; "
                    f"closed-form cancellation there {branch.kappa_at_radius:.3g})"
                ),
                latex={
                    "series": series_latex(
                        sum(c * z**k for k, c in enumerate(branch.coefficients))
                    ),
                    "closed": sp.latex(closed),
                },
            )
        )
    large_detail = _check_large_forms()
    zs = sp.Symbol("z")
    num, div, factor = psi_large(zs, zs)
    phi_num, phi_factor, phi_add = phi_large(zs, zs)
    out.append(
        Check(
            key="kernel-large-re-z",
            title="phi and psi for large Re z without overflow",
            status="derived",
            detail=large_detail,
            latex={
                "psi": sp.latex(sp.Eq(sp.Function("psi")(zs), num / div * factor)),
                "phi": sp.latex(sp.Eq(sp.Function("phi")(zs), phi_num / zs * phi_factor + phi_add)),
            },
        )
    )
    return out
