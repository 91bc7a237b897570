"""The rotation angle theta = |w| reduced mod 2 pi: constants, error bounds, switch point.

exp, V and V^-1 depend on theta periodically through cos, sin and e^{i theta} (inside
phi(lam + i theta) and psi), and non-periodically through 1/theta factors.  The periodic
parts need the reduced angle rho = theta - 2 pi k (|rho| <= pi, up to the rounding of k)
to an absolute error well below 2^-52; the non-periodic parts only need theta to a
relative 2^-53.  At theta = 2^T the reduced angle needs theta to about T + 58 bits:
theta = 1e300 needs ~1055 bits, far beyond a double-double.  simlie therefore has two
paths (``simlie._precise.reduce_angle``):

* **double-double + Cody-Waite** (vectorized, theta <= ``ANGLE_DD_LIMIT``): theta as the
  double-double of ``norm3`` (relative error <= ``NORM3_REL_BOUND``, derived below), then
  rho = (hi + lo) - k (C1 + C2 + C3) with k = rint(hi / 2 pi), C1 + C2 + C3 the
  triple-double of 2 pi, k C1 and k C2 formed exactly (Dekker products) and subtracted
  exactly (Knuth sums);
* **exact integers** (theta > ``ANGLE_DD_LIMIT``): the sum of squares of three float64
  values is an exact dyadic rational S / 2^(2J); floor(theta 2^G) = isqrt(floor(S 2^(2G -
  2J))) exactly, and k and rho follow from the integer ``TWO_PI_FIXED`` = round(2 pi 2^G).

The switch point is where the derived error bound of the first path reaches
``ANGLE_TARGET`` (2^-58 absolute, 1/64 of a unit 2^-52 in the rotation block); the bits G
are what the second path needs at the largest theta a float64 can hold.  Everything here
is exact rational arithmetic or mpmath at more digits than the constants need.
"""

from __future__ import annotations

import functools
import math
import sys
from fractions import Fraction

import mpmath as mp

from derivations._report import Check

#: Absolute error allowed in the reduced angle (a rotation-block error of about
#: 0.82 |d rho| relative, i.e. 1/78 of a unit 2^-52).
ANGLE_TARGET = Fraction(1, 2**58)
#: Fractional bits of the fixed-point 2 pi of the integer path.
TWO_PI_BITS = 1152
#: The largest |w| whose theta is a finite float64: sqrt(3) DBL_MAX rounds to inf, so theta
#: itself is at most DBL_MAX (larger |w| is refused, see simlie.sim3).
THETA_MAX = Fraction(sys.float_info.max)
U = Fraction(1, 2**53)  # unit roundoff


@functools.cache
def two_pi_mp() -> mp.mpf:
    """2 pi with 200 more bits than the integer constant needs."""
    with mp.workprec(TWO_PI_BITS + 256):
        return +(2 * mp.pi)


@functools.cache
def two_pi_fixed() -> int:
    """round(2 pi 2^TWO_PI_BITS), the integer path's 2 pi."""
    with mp.workprec(TWO_PI_BITS + 256):
        return int(mp.nint(two_pi_mp() * mp.mpf(2) ** TWO_PI_BITS))


@functools.cache
def two_pi_triple() -> tuple[float, float, float]:
    """(C1, C2, C3): float64 values with C1 + C2 + C3 = 2 pi to ~2^-158 (each the rounding
    of what the previous ones leave)."""
    exact = Fraction(two_pi_fixed(), 2**TWO_PI_BITS)
    parts = []
    rest = exact
    for _ in range(3):
        part = float(rest)  # correctly rounded
        parts.append(part)
        rest -= Fraction(part)
    return parts[0], parts[1], parts[2]


def _triple_error() -> Fraction:
    """|2 pi - (C1 + C2 + C3)|, bounded by its value at TWO_PI_BITS (+ the fixed point's
    own rounding, 2^-(G+1))."""
    c1, c2, c3 = two_pi_triple()
    fixed = Fraction(two_pi_fixed(), 2**TWO_PI_BITS)
    return abs(fixed - Fraction(c1) - Fraction(c2) - Fraction(c3)) + Fraction(
        1, 2 ** (TWO_PI_BITS + 1)
    )


def norm3_rel_bound() -> Fraction:
    """Relative error bound of ``simlie._precise.norm3``'s double-double hi + lo.

    The vector is scaled by a power of two so the largest |component| is in [1/2, 1): the
    exact sum S = sum p_i + e_i of the Dekker squares is in [1/4, 3).  Its double-double
    (s, t) = two_sum chains for the p_i (errors err, err2 <= ulp(s)/2 <= 2^-52), and the
    five small terms err + err2 + e_x + e_y + e_z (sum of moduli <= 2 2^-52 + 3 2^-53 = 7u)
    added in float64 with four roundings of at most u times 7u each: |dS| <= 28 u^2,
    relative <= 112 u^2 (S >= 1/4).  The square root hi = fl(sqrt(s)) is corrected by
    lo = d / (2 hi), d = (s - hi^2) + t with hi^2 exact (Dekker) and s - p exact
    (Sterbenz): d is rounded twice (<= 2.5 u^2 S relative), the division once
    (<= 1.5 u^2), and the first-order Newton step truncates d^2 / (8 hi^3) <= 0.6 u^2.
    Halving the relative error of S (sqrt) gives the total.  Components below 2^-969 of the
    largest add at most 2^-1074 absolute, covered by the slack of the rounding to 120 u^2.
    """
    sum_rel = 112 * U * U
    sqrt_rel = Fraction(5, 2) * U * U + Fraction(3, 2) * U * U + Fraction(6, 10) * U * U
    total = sum_rel / 2 + sqrt_rel
    return Fraction(math.ceil(total / (U * U)), 1) * U * U  # a whole number of u^2


def cody_waite_bound(exponent: int) -> Fraction:
    """Absolute error bound of the double-double reduction for theta <= 2^exponent.

    k = rint(hi / 2 pi) <= 2^exponent / (2 pi) + 1.  hi - k C1 and its remainder minus
    k C2 are exact (Dekker products, Knuth sums); what is rounded is the low sum
    ((lo - e1) - e2 - fl(k C3)) + t2 with |lo|, |e1| <= 2^(exponent-53), |e2|, k C3 <=
    2^(exponent-104), |t2| <= 2^-52: four roundings of at most u times 2^(exponent-52) +
    2^-51, one of k C3 (u k C3), and k times the triple's distance to 2 pi; plus theta's
    own error, NORM3_REL_BOUND 2^exponent.
    """
    top = Fraction(2) ** exponent
    k_max = top / Fraction(6) + 1  # 2 pi > 6
    low = top * U * 2 + Fraction(1, 2**51)
    rounding = 4 * U * low + U * k_max * Fraction(two_pi_triple()[2])
    return norm3_rel_bound() * top + rounding + k_max * _triple_error()


@functools.cache
def dd_limit_exponent() -> int:
    """The largest T with cody_waite_bound(T) <= ANGLE_TARGET: the double-double path
    serves theta <= 2^T."""
    t = 1
    while cody_waite_bound(t + 1) <= ANGLE_TARGET:
        t += 1
    return t


def integer_bound() -> Fraction:
    """Absolute error of the integer path's rho at the largest theta (before rounding rho
    to a double-double): floor(theta 2^G) is off by < 2^-G, k TWO_PI_FIXED by
    k 2^-(G+1) <= (THETA_MAX / 6 + 1) 2^-(G+1)."""
    k_max = THETA_MAX / 6 + 1
    bound: Fraction = Fraction(1, 2**TWO_PI_BITS) + k_max / 2 ** (TWO_PI_BITS + 1)
    return bound


def generated_constants() -> dict[str, tuple[object, str]]:
    """name -> (value, comment) for ``simlie/_generated/angle.py`` and the C kernel."""
    c1, c2, c3 = two_pi_triple()
    return {
        "ANGLE_DD_LIMIT": (
            float(2 ** dd_limit_exponent()),
            "theta above this goes to the exact integer reduction (derived bound)",
        ),
        "TWO_PI_HI": (c1, "2 pi = TWO_PI_HI + TWO_PI_MID + TWO_PI_LO to ~2^-158"),
        "TWO_PI_MID": (c2, "(see TWO_PI_HI)"),
        "TWO_PI_LO": (c3, "(see TWO_PI_HI)"),
        "TWO_PI_FIXED_BITS": (TWO_PI_BITS, "fractional bits of TWO_PI_FIXED"),
        "TWO_PI_FIXED": (two_pi_fixed(), "round(2 pi 2^TWO_PI_FIXED_BITS)"),
    }


# --- checks -----------------------------------------------------------------------------


def _mpf(x: Fraction) -> mp.mpf:
    """A fraction at the working precision."""
    return mp.mpf(x.numerator) / x.denominator


def _check_constants() -> str:
    """The fixed-point 2 pi and the triple agree with 2 pi computed at 200 more bits."""
    with mp.workprec(TWO_PI_BITS + 512):
        exact = 2 * mp.pi
        fixed_err = abs(mp.mpf(two_pi_fixed()) / mp.mpf(2) ** TWO_PI_BITS - exact)
        c1, c2, c3 = two_pi_triple()
        triple_err = abs(mp.mpf(c1) + mp.mpf(c2) + mp.mpf(c3) - exact)
        assert fixed_err <= mp.mpf(2) ** -(TWO_PI_BITS + 1), fixed_err
        assert triple_err <= _mpf(_triple_error())
    assert c1 == 2 * math.pi
    return (
        f"|TWO_PI_FIXED 2^-{TWO_PI_BITS} - 2 pi| = 2^{float(mp.log(fixed_err, 2)):.1f}, "
        f"|C1 + C2 + C3 - 2 pi| = 2^{float(mp.log(triple_err, 2)):.1f}"
    )


def _check_integer_reduction() -> str:
    """The integer path's arithmetic (isqrt of the exact sum of squares, TWO_PI_FIXED),
    written here on its own, agrees with mpmath at theta near the largest float."""
    worst = mp.mpf(0)
    cases = [
        (sys.float_info.max, 0.0, 0.0),
        (1e300, -3e299, 7.5e298),
        (2.0**100, 2.0**-1074, 1.0),
        (6381956970095103 * 2.0**797, 0.0, 0.0),  # a float very near a multiple of pi/2
    ]
    g = TWO_PI_BITS
    for w in cases:
        ratios = [Fraction(v) for v in w]
        den = max(r.denominator for r in ratios)
        s = sum((r * den) ** 2 for r in ratios)  # integer: theta^2 den^2
        shift = 2 * g
        theta_g = math.isqrt(s * 2**shift // den**2)  # floor(theta 2^g)
        p = two_pi_fixed()
        k = (2 * theta_g + p) // (2 * p)
        rho = Fraction(theta_g - k * p, 2**g)
        with mp.workprec(int(math.log2(max(abs(v) for v in w))) + 300):
            th = mp.sqrt(mp.fsum(mp.mpf(v) ** 2 for v in w))
            kk = mp.nint(th / (2 * mp.pi))
            want = th - kk * 2 * mp.pi
            err = abs(_mpf(rho) - want)
            assert int(kk) == k, (w, k)
            assert err <= _mpf(integer_bound()), (w, err)
        worst = max(worst, err)
    return f"4 points up to DBL_MAX: max |rho - mpmath| = {mp.nstr(worst, 3)}"


def checks() -> list[Check]:
    """The constants, the two paths' error bounds and the switch point between them."""
    t = dd_limit_exponent()
    bound_t = cody_waite_bound(t)
    assert bound_t <= ANGLE_TARGET < cody_waite_bound(t + 1)
    assert integer_bound() < ANGLE_TARGET / 2**60
    return [
        Check(
            key="angle-constants",
            title="2 pi as a fixed-point integer and as a triple-double",
            status="derived",
            detail=_check_constants(),
        ),
        Check(
            key="angle-dd-limit",
            title="double-double + Cody-Waite reduction: switch point",
            status="derived",
            detail=(
                f"norm3 relative error <= {norm3_rel_bound() / (U * U)} u^2; reduction error "
                f"<= 2^{math.log2(bound_t):.2f} at theta <= 2^{t} (target 2^-58; "
                f"2^{math.log2(cody_waite_bound(t + 1)):.2f} at 2^{t + 1})"
            ),
        ),
        Check(
            key="angle-integer",
            title="exact integer reduction up to the largest float",
            status="derived",
            detail=(
                f"{TWO_PI_BITS} fractional bits: error <= 2^{math.log2(integer_bound()):.1f}; "
                + _check_integer_reduction()
            ),
        ),
    ]
