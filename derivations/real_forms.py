"""Real-arithmetic forms of the kernels' complex operations, for the scalar C target.

The kernels (:mod:`derivations.kernels`) are written over complex values z = lam + i
theta; the NumPy target evaluates them in complex128.  The C target lowers every complex
value to a pair (re, im) of doubles and every operation to the real expressions derived
here, each checked symbolically against the complex operation it replaces:

* the product (a + ib)(c + id) = (ac - bd) + i(ad + bc), as NumPy and C99 multiply;
* the quotient by Smith's algorithm (the operations of NumPy's complex division, so the
  C and NumPy kernels round alike), written with one selection of the larger divisor
  component instead of two code paths: with (p, q) = (Re b, Im b) if |Re b| >= |Im b|,
  else (Im b, Re b), r = q / p and s = 1 / (p + q r), the quotient is
  ((Re a + Im a r) s, (Im a - Re a r) s) or ((Re a r + Im a) s, (Im a r - Re a) s);
  every intermediate is bounded by max|a| / max|b| times a small factor (no overflow
  where the quotient is finite), and no cancellation is added beyond that of the
  numerator (the cancellation factor kappa of :mod:`derivations.kernel_series`);
* e^(x + iy) - 1 = (expm1(x) cos y - 2 sin^2(y/2)) + i e^x sin y, cancellation-free;
* e^(x + iy) = e^x cos y + i e^x sin y;
* the series test |z| <= R as x^2 + y^2 <= R_SQ, without the square root: R_SQ is the
  largest float below (R / (1 + SLACK))^2, so that every z the float test sends to the
  series has |z| <= R, where the series meets half an ulp (R is the largest float that
  does, :func:`derivations.common.largest_radius`), and the closed form, taken from
  sqrt(R_SQ) (1 - SLACK) up, still loses at most kernel_series.LOSS_BITS bits (the
  switch radii are re-derived for the squared test).
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import mpmath as mp
import sympy as sp
from sympy.codegen.cfunctions import expm1

from derivations import kernel_series
from derivations._report import Check

#: The relative distance from sqrt(R_SQ) within which the float test x*x + y*y <= R_SQ
#: switches: the computed x*x + y*y is within (1 + 2^-53)^2 of |z|^2 (two squares and
#: the sum, no contraction), so within about 2^-53 of |z| after the square root; 2^-51
#: leaves a factor 4.
SQUARED_TEST_SLACK = 2.0**-51

Pair = tuple[sp.Expr, sp.Expr]


def product(a: Pair, b: Pair) -> Pair:
    """(a_re + i a_im)(b_re + i b_im) as (re, im)."""
    return a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0]


def smith_quotient(a: Pair, b: Pair, bind: Callable[[sp.Expr], sp.Expr] = lambda e: e) -> Pair:
    """a / b by Smith's algorithm with one selection (module docstring), as (re, im);
    ``bind`` names an intermediate (the selection, r and s), identity by default."""
    larger_re = bind(sp.Ge(sp.Abs(b[0]), sp.Abs(b[1])))
    p = bind(sp.Piecewise((b[0], larger_re), (b[1], True)))
    q = bind(sp.Piecewise((b[1], larger_re), (b[0], True)))
    r = bind(q / p)
    s = bind(1 / (p + q * r))
    re = sp.Piecewise((a[0] + a[1] * r, larger_re), (a[0] * r + a[1], True)) * s
    im = sp.Piecewise((a[1] - a[0] * r, larger_re), (a[1] * r - a[0], True)) * s
    return re, im


def expm1_parts(x: sp.Expr, y: sp.Expr) -> Pair:
    """Re and Im of e^(x + iy) - 1 without cancellation (cos y - 1 = -2 sin^2(y/2))."""
    return expm1(x) * sp.cos(y) - 2 * sp.sin(y / 2) ** 2, sp.exp(x) * sp.sin(y)


def exp_parts(x: sp.Expr, y: sp.Expr) -> Pair:
    """Re and Im of e^(x + iy)."""
    return sp.exp(x) * sp.cos(y), sp.exp(x) * sp.sin(y)


def _rational_pair_equals(pair: Pair, exact: sp.Expr) -> bool:
    """A pair of rational functions equals a complex rational expression."""
    diff = sp.expand_complex(pair[0] + sp.I * pair[1] - exact)
    return bool(sp.cancel(sp.re(diff)) == 0 and sp.cancel(sp.im(diff)) == 0)


def _trig_pair_equals(pair: Pair, exact: sp.Expr, y: sp.Symbol) -> bool:
    """A pair of exponential-trigonometric expressions in x, y equals ``exact`` (expm1
    written out, y = 2t so that the half angle expands)."""
    t = sp.Symbol("t", real=True)
    lhs = (pair[0] + sp.I * pair[1]).replace(expm1, lambda a: sp.exp(a) - 1)
    diff = sp.expand_complex(lhs - exact).subs(y, 2 * t)
    return bool(sp.trigsimp(sp.expand(sp.expand_trig(diff))) == 0)


def check_forms() -> str:
    """Each real form equals the complex operation (symbolically; the quotient on both
    sides of its selection)."""
    ar, ai, br, bi, x, y = sp.symbols("a_r a_i b_r b_i x y", real=True)
    a, b = ar + sp.I * ai, br + sp.I * bi
    assert _rational_pair_equals(product((ar, ai), (br, bi)), a * b)
    re, im = smith_quotient((ar, ai), (br, bi))
    for side in (True, False):
        # Every selection taken on one side (they all test the same condition).
        def pick(e: sp.Expr, side: bool = side) -> sp.Expr:
            return e.replace(
                lambda f: isinstance(f, sp.Piecewise),
                lambda f: f.args[0].expr if side else f.args[-1].expr,
            )

        parts = (pick(re), pick(im))
        assert _rational_pair_equals(parts, a / b), f"Smith quotient, side {side}"
    assert _trig_pair_equals(expm1_parts(x, y), sp.exp(x + sp.I * y) - 1, y)
    assert _trig_pair_equals(exp_parts(x, y), sp.exp(x + sp.I * y), y)
    return "product, Smith quotient (both selections), expm1 and exp of x + iy"


def squared_radius(radius: float) -> float:
    """R_SQ for the series radius R: the largest float <= (R / (1 + SLACK))^2 (the squared
    test then never takes the series beyond R, :func:`check_squared_radii`)."""
    with mp.workdps(50):
        exact = (mp.mpf(radius) / (1 + mp.mpf(SQUARED_TEST_SLACK))) ** 2
        value = float(exact)
        if mp.mpf(value) > exact:
            value = float(mp.mpf(value) * (1 - mp.mpf(2) ** -52))
    return value


@functools.cache
def squared_radii() -> dict[str, float]:
    """name_SQ -> :func:`squared_radius` of each series radius of the kernels."""
    return {
        f"{b.name.upper()}_SERIES_RADIUS_SQ": squared_radius(b.radius)
        for b in (kernel_series.phi_branch(), kernel_series.psi_branch())
    }


def check_squared_radii() -> str:
    """The squared test switches on both sides of R safely: the series is taken out to
    sqrt(R_SQ) (1 + SLACK) <= R at most, where its remainder stays below half an ulp, and
    the closed form's cancellation stays within 2^LOSS_BITS down to sqrt(R_SQ) (1 - SLACK)."""
    lines = []
    branches = {
        "phi": (kernel_series.phi_branch(), kernel_series._phi_abs, kernel_series._kappa_phi),
        "psi": (kernel_series.psi_branch(), kernel_series._psi_abs, kernel_series._kappa_psi),
    }
    from derivations.common import phi_mp, psi_mp

    functions = {"phi": phi_mp, "psi": psi_mp}
    for name, (branch, majorant, kappa) in branches.items():
        r_sq = squared_radii()[f"{name.upper()}_SERIES_RADIUS_SQ"]
        with mp.workdps(50):
            outer = mp.sqrt(mp.mpf(r_sq)) * (1 + mp.mpf(SQUARED_TEST_SLACK))
            assert outer <= mp.mpf(branch.radius), (name, outer)
            inner = mp.sqrt(mp.mpf(r_sq)) * (1 - mp.mpf(SQUARED_TEST_SLACK))
            remainder = kernel_series._relative_remainder(
                majorant, functions[name], branch.order, outer
            )
            loss = kernel_series.max_cancellation(kappa, inner)
        assert remainder <= kernel_series.HALF_ULP, (name, remainder)
        assert loss <= mp.mpf(2) ** kernel_series.LOSS_BITS, (name, loss)
        lines.append(
            f"{name}: R_SQ = {r_sq!r}, remainder {float(remainder):.2e} at "
            f"sqrt(R_SQ) (1 + 2^-51), cancellation {float(loss):.3g} at sqrt(R_SQ) (1 - 2^-51)"
        )
    return "; ".join(lines)


def checks() -> list[Check]:
    """The real forms of the complex operations and the squared series tests."""
    return [
        Check(
            key="real-forms",
            title="real-arithmetic forms of the complex kernel operations (C target)",
            status="derived",
            detail=check_forms(),
        ),
        Check(
            key="real-forms-squared-radii",
            title="the series switch as a squared-modulus test (C target)",
            status="derived",
            detail=check_squared_radii(),
        ),
    ]
