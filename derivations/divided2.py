"""The second divided difference phi[x, y, w]: series order, switch radii, kernels.

The curvature of exp (:mod:`derivations.curvature_terms`) needs phi[x, y, w] = exp[x, y,
w, 0].  With |x| the largest of the three points it is evaluated through

    phi[x, y, w] = (e^w phi[x - w, y - w] - phi[y, w]) / x

(exp[x, y, w] = e^w exp[x - w, y - w, 0]), whose only removable singularity is x = 0, i.e.
all three points near 0: confluent points elsewhere (lam -> 0 at any theta makes a_s = d_s)
only reach the first divided difference, whose own kernel has its only singularity at 0
too.  Near 0 the three-variable series sum_k h_k(x, y, w)/(k+3)! (h_k the complete
symmetric polynomials, |h_k| <= C(k+2, 2) r^k) is used, order and switch derived like
:func:`derivations.divided.divided_branch`: the closed form only where it loses <=
LOSS_BITS bits on the triples the kernel evaluates, the series where its remainder bound is
below half an ulp.  A shorter series (LOW_ORDER2) covers a smaller radius first.

At one point repeated, phi[z, z, z] = phi''(z)/2: the series with every point equal
(h_k(z, z, z) = C(k + 2, 2) z^k), and the identity with equal points, (e^z phi[0, 0] -
phi[z, z])/z, phi[0, 0] = 1/2, in the same two tiers.
"""

from __future__ import annotations

import functools
import math
from typing import Any

import mpmath as mp
import numpy as np
import sympy as sp

from derivations import kernel_series as KS
from derivations.codegen.ir import Branch, Kernel, quotient
from derivations.common import largest_radius
from derivations.divided import (
    confluent_series,
    divided_branch,
    divided_polynomial,
    h_series_np,
    one_point_kernel,
    phi_confluent,
    phi_divided,
)
from derivations.kernel_series import SeriesBranch

phi_divided2 = sp.Function("phi_divided2")
RADIUS2 = sp.Symbol("PHI_DIVIDED2_SERIES_RADIUS")
SIGNS = (-1, 0, 1)


def _triple_families() -> list[tuple[str, int, int, int]]:
    """The triples the curvature kernels evaluate: ("add", s, t, r) is (a_s, d_t, d_r),
    ("aad", s, t, r) is (a_s, a_t, d_r), ("ooo", s, t, r) is (o_s, o_t, o_r) (the fit's
    translation kernel); conjugates (-s, -t, -r) left out."""
    out = []
    for kind in ("add", "aad", "ooo"):
        for s in SIGNS:
            for t in SIGNS:
                for r in SIGNS:
                    if (s, t, r) >= (0, 0, 0):
                        out.append((kind, s, t, r))
    return out


def _triples_np(lam: np.ndarray, th: np.ndarray) -> np.ndarray:
    """(3, F, n) complex points of every family at the given (lam, theta) arrays."""
    pts = []

    def a(k: int) -> np.ndarray:
        return np.asarray(-lam - 1j * k * th)

    def d(k: int) -> np.ndarray:
        return np.asarray(-1j * k * th + 0 * lam)

    def o(k: int) -> np.ndarray:
        return np.asarray(lam + 1j * k * th)

    for kind, s, t, r in _triple_families():
        if kind == "ooo":
            pts.append((o(s), o(t), o(r)))
            continue
        first, second = a(s), (d(t) if kind == "add" else a(t))
        pts.append((first, second, d(r)))
    return np.moveaxis(np.array(pts), 1, 0)


def _second_divided_np(pts: np.ndarray) -> np.ndarray:
    """phi[x, y, w] by its (converging) series, 80 terms: exact to rounding for |.| <= 4."""
    return h_series_np(pts, 80, 3)


def _kappa2_np(pts: np.ndarray) -> np.ndarray:
    """Cancellation of (e^w phi[x - w, y - w] - phi[y, w])/x, |x| the largest point."""
    order = np.argsort(-np.abs(pts), axis=0, kind="stable")
    x, y, w = np.take_along_axis(pts, order, axis=0)
    first = np.abs(np.exp(w) * h_series_np(np.stack([x - w, y - w]), 80, 2))
    second = np.abs(h_series_np(np.stack([y, w]), 80, 2))
    kappa: np.ndarray = (first + second) / np.abs(x * _second_divided_np(pts))
    return kappa


def _triples_at(r: float) -> np.ndarray:
    """Triples of every family with max |point| = r, on a grid of directions (lam, theta)."""
    a = np.pi * (np.arange(25) + 0.5) / 25
    lam = np.concatenate([r * np.cos(a), r * np.cos(a)])
    th = np.concatenate([r * np.sin(a), np.full(25, r)])
    pts = _triples_np(lam, th).reshape(3, -1)
    scale = r / np.abs(pts).max(axis=0)
    scaled: np.ndarray = pts * scale
    return scaled


def _max_kappa2(r: float) -> float:
    return float(_kappa2_np(_triples_at(r)).max())


def _min_divided2(r: float) -> float:
    return min(
        float(np.abs(_second_divided_np(_triples_at(r * i / 12))).min()) for i in range(1, 13)
    )


def remainder2(order: int, r: float) -> float:
    """Tail sum_{k >= order} C(k+2, 2) r^k/(k+3)! relative to min |phi[x, y, w]|."""
    tail = mp.mpf(0)
    for k in range(order, order + 80):
        tail += mp.binomial(k + 2, 2) * mp.mpf(r) ** k / mp.factorial(k + 3)
    return float(tail / (mp.mpf(_min_divided2(r)) * 15 / 16))


@functools.cache
def divided2_branch() -> SeriesBranch:
    """Series order and switch radius of phi[x, y, w] (same two criteria as divided_branch;
    kappa and the minimum of |phi[x, y, w]| in float64, which is ample for a ratio)."""
    limit = 2.0**KS.LOSS_BITS
    half = float(KS.HALF_ULP)
    rho = largest_radius(lambda r: _max_kappa2(r) > limit, 1e-3, 4.0)
    order = 1
    while remainder2(order, rho) > half:
        order += 1
    radius = largest_radius(lambda r: remainder2(order, r) <= half, rho, 2 * rho)
    return SeriesBranch(
        name="phi_divided2",
        coefficients=tuple(sp.Rational(1, sp.factorial(k + 3)) for k in range(order)),
        radius=radius,
        rho=rho,
        kappa_at_radius=_max_kappa2(radius),
        remainder_at_radius=remainder2(order, radius),
    )


def check_switch2(branch: SeriesBranch, low_radius: float) -> None:
    """The switch radii and orders are the derived ones, on both sides of each switch: at
    the radius the closed form loses <= LOSS_BITS bits (the full series' switch only) and
    the series' remainder bound is below half an ulp; at the next float up it is over."""
    half = float(KS.HALF_ULP)
    radius = branch.radius
    assert _max_kappa2(radius) <= 2.0**KS.LOSS_BITS, f"closed form too lossy at {radius}"
    for tier, order, r in (("full", branch.order, radius), ("low-order", LOW_ORDER2, low_radius)):
        up = math.nextafter(r, math.inf)
        assert remainder2(order, r) <= half, f"{tier} series: remainder over at {r}"
        assert remainder2(order, up) > half, f"{tier} series: a larger radius {up} holds"


def h_series_sym(points: tuple[Any, ...], order: int) -> sp.Expr:
    """sum_{k < order} h_k(points)/(k+3)!, h_k by the recurrence over the points."""
    h: list[sp.Expr] = [sp.Integer(1)] + [sp.Integer(0)] * (order - 1)
    for x in points:
        for k in range(1, order):
            h[k] = h[k] + x * h[k - 1]
    return sum(h[k] * sp.Rational(1, sp.factorial(k + 3)) for k in range(order))


def _h_series_horner(points: tuple[Any, ...], order: int) -> sp.Expr:
    """The same polynomial as :func:`h_series_sym`, evaluated without powers.

    ``sum_k c_k h_k(x, y, w) = sum_{a+b+d<order} c_{a+b+d} x^a y^b w^d``: with
    ``g_0(n) = c_n`` and ``g_j(n) = g_{j-1}(n) + p_j g_j(n+1)`` (Horner in each point in
    turn), the sum is ``g_3(0)``; 3 (order - 1) multiply-adds.
    """
    g: list[sp.Expr] = [sp.Rational(1, sp.factorial(k + 3)) for k in range(order)]
    for x in points:
        acc: list[sp.Expr] = [sp.Integer(0)] * order
        acc[-1] = g[-1]
        for n in range(order - 2, -1, -1):
            acc[n] = g[n] + x * acc[n + 1]
        g = acc
    return g[0]


def check_horner_series(order: int) -> None:
    """The power-free form of the phi[x, y, w] series is the series (expanded, symbolic)."""
    x, y, w = sp.symbols("x y w")
    diff = sp.expand(_h_series_horner((x, y, w), order) - h_series_sym((x, y, w), order))
    assert diff == 0, diff


def _divided2_kernel(branch: SeriesBranch) -> Kernel:
    """phi[x, y, w]: the series for max |.| <= radius, the identity about the largest else."""
    x, y, w, f = sp.symbols("x y w f")
    b1, o1, big, m1, m2 = sp.symbols("b1 o1 big m1 m2")
    ax, ay, aw, ab = sp.symbols("abs_x abs_y abs_w abs_b", real=True)
    closed = quotient(sp.exp(m2) * phi_divided(big - m2, m1 - m2) - phi_divided(m1, m2), big)
    return Kernel(
        name="phi_divided2_wide",
        summary=f"phi[x, y, w], series for max(|x|, |y|, |w|) <= {RADIUS2}.",
        source="derivations.divided2.divided2_branch",
        inputs=(x, y, w),
        steps=(
            (ax, sp.Abs(x)),
            (ay, sp.Abs(y)),
            (aw, sp.Abs(w)),
            Branch(sp.Ge(ax, ay), (b1, o1, ab), (x, y, ax), (y, x, ay)),
            Branch(sp.Ge(ab, aw), (big, m1, m2), (b1, o1, w), (w, b1, o1)),
            Branch(
                sp.And(sp.Le(ab, RADIUS2), sp.Le(aw, RADIUS2)),
                (f,),
                (_h_series_horner((big, m1, m2), branch.order),),
                (closed,),
            ),
        ),
        outputs=(f,),
        output_names=("f",),
        constants={RADIUS2.name: branch.radius},
        constants_source=__name__,
    )


#: Order of the short series of phi[x, y, w] (a speed choice: its radius, derived below,
#: covers chart steps of up to about 0.7 rad, typical of keyframe sequences; the full
#: series has order 25 for radius 2.36).
LOW_ORDER2 = 16
RADIUS2_LOW = sp.Symbol("PHI_DIVIDED2_LOW_ORDER_RADIUS")
phi_divided2_wide = sp.Function("phi_divided2_wide")


@functools.cache
def divided2_low_radius() -> float:
    """Largest radius where the order-LOW_ORDER2 series of phi[x, y, w] has its remainder
    bound below half an ulp (the criterion of the full series' own switch)."""
    half = float(KS.HALF_ULP)
    return float(
        largest_radius(
            lambda r: remainder2(LOW_ORDER2, r) <= half,
            1e-3,
            divided2_branch().radius,
        )
    )


def _divided2_tier_kernel() -> Kernel:
    """phi[x, y, w]: the order-LOW_ORDER2 series within its radius (the points as given:
    the series is symmetric), else :func:`_divided2_kernel` (order 25, or the identity)."""
    x, y, w, f = sp.symbols("x y w f")
    ax, ay, aw = sp.symbols("abs_x abs_y abs_w", real=True)
    return Kernel(
        name="phi_divided2",
        summary=(
            f"phi[x, y, w]: a series of order {LOW_ORDER2} for max(|x|, |y|, |w|) <= "
            f"{RADIUS2_LOW}, else phi_divided2_wide."
        ),
        source="derivations.divided2.divided2_low_radius",
        inputs=(x, y, w),
        steps=(
            (ax, sp.Abs(x)),
            (ay, sp.Abs(y)),
            (aw, sp.Abs(w)),
            Branch(
                sp.And(sp.Le(ax, RADIUS2_LOW), sp.Le(ay, RADIUS2_LOW), sp.Le(aw, RADIUS2_LOW)),
                (f,),
                (_h_series_horner((x, y, w), LOW_ORDER2),),
                (phi_divided2_wide(x, y, w),),
            ),
        ),
        outputs=(f,),
        output_names=("f",),
        constants={RADIUS2_LOW.name: divided2_low_radius()},
        constants_source=__name__,
    )


phi_confluent2 = sp.Function("phi_confluent2")
phi_confluent2_wide = sp.Function("phi_confluent2_wide")


def check_confluent_series() -> None:
    """The one-variable series are the two- and three-point series at equal points."""
    z = sp.Symbol("z")
    order, order2 = divided_branch().order, divided2_branch().order
    pair = divided_polynomial(order, z, z, horner=False)
    assert sp.expand(confluent_series(2, order, z) - pair) == 0, "phi[z, z] series"
    for n in (order2, LOW_ORDER2):
        diff = sp.expand(confluent_series(3, n, z) - h_series_sym((z, z, z), n))
        assert diff == 0, f"phi[z, z, z] series, order {n}"


def _confluent2_kernels() -> tuple[Kernel, Kernel]:
    """phi_confluent2_wide and phi_confluent2 (phi[z, z, z], two series tiers as
    phi_divided2 and phi_divided2_wide)."""
    branch2 = divided2_branch()
    wide = one_point_kernel(
        "phi_confluent2_wide",
        "phi[z, z, z] = phi''(z)/2",
        "derivations.divided2.divided2_branch (coincident points)",
        (RADIUS2, branch2.radius),
        lambda v: confluent_series(3, branch2.order, v),
        lambda v: quotient(sp.exp(v) / 2 - phi_confluent(v), v),
    )
    tiers = one_point_kernel(
        "phi_confluent2",
        f"phi[z, z, z]: order {LOW_ORDER2} (else phi_confluent2_wide)",
        "derivations.divided2.divided2_low_radius (coincident points)",
        (RADIUS2_LOW, divided2_low_radius()),
        lambda v: confluent_series(3, LOW_ORDER2, v),
        phi_confluent2_wide,
    )
    return wide, tiers


@functools.cache
def kernels() -> tuple[Kernel, ...]:
    """phi[x, y, w] (both tiers) and phi[z, z, z] (both tiers), callees first."""
    return (_divided2_kernel(divided2_branch()), _divided2_tier_kernel(), *_confluent2_kernels())


def divided2_mp(x: mp.mpc, y: mp.mpc, w: mp.mpc) -> mp.mpc:
    """phi[x, y, w] = sum_k h_k(x, y, w)/(k+3)! (entire; summed to the working precision)."""
    total, k = mp.mpf(1) / 6, 0
    big = max(abs(x), abs(y), abs(w), 1)
    h1, h2, h3 = mp.mpf(1), mp.mpf(1), mp.mpf(1)  # h_k(x), h_k(x, y), h_k(x, y, w)
    while True:
        k += 1
        h1 = x * h1
        h2 = h1 + y * h2
        h3 = h2 + w * h3
        total += h3 / mp.factorial(k + 3)
        bound = mp.binomial(k + 2, 2) * big**k / mp.factorial(k + 3)
        if k > 8 and bound < abs(total) * mp.mpf(10) ** (-mp.mp.dps - 5):
            return total
