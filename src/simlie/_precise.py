"""Extra-precise primitives: double-double norms, the angle reduction, dot products.

``exp`` needs theta = |w| mod 2 pi to an absolute error far below 2^-52, while theta itself
may be as large as the largest float: :func:`reduce_angle` gives the reduced angle as a
double-double (``derivations/angle_reduction.py`` derives its two paths and the switch
point), and the kernels add the first-order correction in its low part
(``derivations/kernels.py``).

Internal: the names in ``__all__`` are the interface the other modules and the tests
use (CONTRIBUTING.md, "Internal interfaces").
"""

from __future__ import annotations

import math
from fractions import Fraction

import numpy as np

from simlie._generated import angle as _angle
from simlie._generated import sim3 as _k3
from simlie._validate import FloatArray

__all__ = [
    "angle_parts",
    "log_mean_diag",
    "log_scale",
    "norm3",
    "reduce_angle",
    "two_product",
    "two_sum",
]

_SPLIT = 134217729.0  # 2^27 + 1, Dekker's splitting constant


def _two_square(a: FloatArray) -> tuple[FloatArray, FloatArray]:
    """a*a = p + e exactly (Dekker), for moderate |a| (here |a| < 2, no overflow)."""
    p = a * a
    t = _SPLIT * a
    a_hi = t - (t - a)
    a_lo = a - a_hi
    e = ((a_hi * a_hi - p) + 2 * a_hi * a_lo) + a_lo * a_lo
    return p, e


def two_product(a: FloatArray, b: FloatArray) -> tuple[FloatArray, FloatArray]:
    """a*b = p + e exactly (Dekker), for moderate |a|, |b|."""
    p = a * b
    (ah, al), (bh, bl) = _split(a), _split(b)
    return p, ((ah * bh - p) + ah * bl + al * bh) + al * bl


def two_sum(a: FloatArray, b: FloatArray) -> tuple[FloatArray, FloatArray]:
    """a + b = s + e exactly (Knuth)."""
    return _two_sum(a, b)


def _two_sum(a: FloatArray, b: FloatArray) -> tuple[FloatArray, FloatArray]:
    """a + b = s + e exactly (Knuth)."""
    s = a + b
    bb = s - a
    e = (a - (s - bb)) + (b - bb)
    return s, e


def norm3(x: FloatArray, y: FloatArray, z: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(hi, lo) with hi + lo = sqrt(x^2 + y^2 + z^2) to 61 * 2^-106 relative
    (``derivations.angle_reduction.norm3_rel_bound``), |lo| <= ulp(hi) / 2.

    The vector is first scaled by a power of two (exact) so that the squares neither
    overflow nor underflow; ``hi`` is the float64 norm (faithfully rounded), inf where the
    norm exceeds the largest float.
    """
    m = np.maximum(np.maximum(np.abs(x), np.abs(y)), np.abs(z))
    _, e = np.frexp(np.where(m > 0, m, 1.0))
    xs, ys, zs = np.ldexp(x, -e), np.ldexp(y, -e), np.ldexp(z, -e)
    px, ex = _two_square(xs)
    py, ey = _two_square(ys)
    pz, ez = _two_square(zs)
    s, err = _two_sum(px, py)
    s, err2 = _two_sum(s, pz)
    lo_sum = err + err2 + ex + ey + ez
    s, lo_sum = _two_sum(s, lo_sum)
    hi = np.sqrt(s)
    p, pe = _two_square(hi)
    with np.errstate(invalid="ignore", divide="ignore"):
        lo = np.where(hi > 0, ((s - p) - pe + lo_sum) / (2 * hi), 0.0)
    hi, lo = _fast_two_sum(hi, lo)  # normalized: theta <= pi reduces to exactly (hi, lo)
    with np.errstate(over="ignore"):  # |w| beyond the largest float: hi = inf (refused)
        return np.ldexp(hi, e), np.ldexp(lo, e)


def angle_parts(
    w0: FloatArray, w1: FloatArray, w2: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """(theta, theta_lo, rho, rho_lo): |w| and |w| mod 2 pi as double-doubles, the
    arguments the exp, V and V^-1 kernels take (:func:`norm3`, :func:`reduce_angle`).

    Where |w| overflows float64 theta is inf and rho, rho_lo are 0 (the callers refuse
    those elements with ``AngleOverflowError``).
    """
    th, th_lo = norm3(w0, w1, w2)
    finite = np.isfinite(th)
    if finite.all():
        return (th, th_lo, *reduce_angle(th, th_lo, (w0, w1, w2)))
    rho, rho_lo = np.zeros_like(th), np.zeros_like(th)
    rho[finite], rho_lo[finite] = reduce_angle(
        th[finite], th_lo[finite], (w0[finite], w1[finite], w2[finite])
    )
    return th, th_lo, rho, rho_lo


def _fast_two_sum(a: FloatArray, b: FloatArray) -> tuple[FloatArray, FloatArray]:
    """a + b = s + e exactly, for |a| >= |b| (Dekker)."""
    s = a + b
    return s, b - (s - a)


def reduce_angle(
    hi: FloatArray, lo: FloatArray, w: tuple[FloatArray, FloatArray, FloatArray]
) -> tuple[FloatArray, FloatArray]:
    """rho = theta - 2 pi k as a double-double (rho_hi, rho_lo), k = round(theta / 2 pi).

    Parameters
    ----------
    hi, lo : ndarray, shape (n,)
        theta = |w| from :func:`norm3` (finite).
    w : three ndarrays, shape (n,)
        The components of w (the exact integer path starts from them).

    Returns
    -------
    rho_hi, rho_lo : ndarray, shape (n,)
        ``rho_hi + rho_lo`` within 2^-58 of theta mod 2 pi (|rho| <= pi (1 + 2^-12));
        exactly ``(hi, lo)`` where theta <= pi (the arrays themselves when every theta
        is).  theta <= ``ANGLE_DD_LIMIT`` (2^41) is
        reduced in double-double (Cody-Waite, a triple-double 2 pi), larger theta with
        Python integers, elementwise (``derivations/angle_reduction.py``).
    """
    if not (hi > math.pi).any():
        return hi, lo  # no reduction (the kernels do not write their arguments)
    # Cody-Waite on every element: for theta < pi, k = 0 and it returns (hi, lo) exactly,
    # which is cheaper than selecting the elements that need it.  Huge theta is replaced
    # by 0 on that side (k theta would overflow the Dekker split) and reduced exactly.
    huge = hi > _angle.ANGLE_DD_LIMIT
    if huge.any():
        hi, lo = np.where(huge, 0.0, hi), np.where(huge, 0.0, lo)
    rho_hi, rho_lo = _cody_waite(hi, lo)
    for i in np.flatnonzero(huge):
        rho_hi[i], rho_lo[i] = _reduce_exactly(float(w[0][i]), float(w[1][i]), float(w[2][i]))
    return rho_hi, rho_lo


def _cody_waite(hi: FloatArray, lo: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(hi + lo) - k (C1 + C2 + C3), k = rint(hi / 2 pi), for theta <= 2^41: k C1 and k C2
    are formed and subtracted exactly, the small rest summed in float64."""
    k = np.rint(hi * (1 / _angle.TWO_PI_HI))
    p1, e1 = _product_by_constant(k, _angle.TWO_PI_HI)
    p2, e2 = _product_by_constant(k, _angle.TWO_PI_MID)
    s, t1 = _two_sum(hi, -p1)  # t1 = 0: the difference is exact (|s| < 4)
    s, t2 = _two_sum(s, -p2)
    rest = ((((lo - e1) - e2) - k * _angle.TWO_PI_LO) + t2) + t1
    return _two_sum(s, rest)


def _product_by_constant(a: FloatArray, c: float) -> tuple[FloatArray, FloatArray]:
    """a*c = p + e exactly (Dekker), c a float constant (split once, in Python)."""
    t = _SPLIT * c
    ch = t - (t - c)
    cl = c - ch
    p = a * c
    ah, al = _split(a)
    return p, ((ah * ch - p) + ah * cl + al * ch) + al * cl


def _reduce_exactly(x: float, y: float, z: float) -> tuple[float, float]:
    """theta mod 2 pi for theta = |(x, y, z)| from the exact sum of squares (integers).

    With den the largest denominator (a power of two) of x, y, z, theta^2 den^2 = s is an
    integer, and floor(theta 2^G) = isqrt(floor(s 2^(2G) / den^2)) exactly; k and rho
    follow from TWO_PI_FIXED = round(2 pi 2^G), G = TWO_PI_FIXED_BITS.
    """
    ratios = [v.as_integer_ratio() for v in (x, y, z)]
    den = max(d for _, d in ratios)
    s = sum((n * (den // d)) ** 2 for n, d in ratios)
    g = _angle.TWO_PI_FIXED_BITS
    shift = 2 * g - 2 * (den.bit_length() - 1)  # den = 2^(bit_length - 1)
    theta_g = math.isqrt(s << shift if shift >= 0 else s >> -shift)
    p = _angle.TWO_PI_FIXED
    k = (2 * theta_g + p) // (2 * p)
    rho = Fraction(theta_g - k * p, 1 << g)
    rho_hi = float(rho)
    return rho_hi, float(rho - Fraction(rho_hi))


def _split(a: FloatArray) -> tuple[FloatArray, FloatArray]:
    """a = hi + lo with hi of at most 26 significant bits (Dekker), for moderate |a|."""
    t = _SPLIT * a
    hi = t - (t - a)
    return hi, a - hi


def _dd_traces(
    r: list[FloatArray], m: list[FloatArray]
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """sum_k r[k] m[k] and sum_k r[k]^2 as double-doubles (each product exact, Dekker).

    Entries are 1-D arrays, so every temporary is one cache-sized row; each entry is
    split once for both sums.
    """
    t_hi = q_hi = t_lo = q_lo = np.zeros_like(r[0])
    for rk, mk in zip(r, m, strict=True):
        (rh, rl), (mh, ml) = _split(rk), _split(mk)
        p = rk * mk
        t_hi, err = _two_sum(t_hi, p)
        t_lo = t_lo + err + (((rh * mh - p) + rh * ml + rl * mh) + rl * ml)
        p = rk * rk
        q_hi, err = _two_sum(q_hi, p)
        q_lo = q_lo + err + (((rh * rh - p) + 2 * rh * rl) + rl * rl)
    t_hi, t_lo = _two_sum(t_hi, t_lo)
    q_hi, q_lo = _two_sum(q_hi, q_lo)
    return t_hi, t_lo, q_hi, q_lo


def log_mean_diag(r: list[FloatArray], m: list[FloatArray]) -> FloatArray:
    """log(tr(R*^T M) / n), R* the exact polar factor of the n x n matrix M; matrices as
    their n^2 entry arrays (any n).

    ``r`` is R* rounded to float64 (plus the last Newton step's error).  The trace is
    stationary in R* along rotations, but not across: if r^T r = I + 2S (S symmetric), then
    R* = r (I - S) to first order and tr(R*^T M) = tr(r^T M) - (s/2) tr(r^T r - I) with
    s ~ tr(r^T M)/n.  Both traces are summed in double-double (the products exactly), so
    tr(R*^T M)/n - 1 keeps its digits and ``log1p`` gives the log-scale to full relative
    accuracy even at 1e-17.
    """
    n = math.isqrt(len(r))
    t_hi, t_lo, q_hi, q_lo = _dd_traces(r, m)
    near = np.abs(t_hi - n) < n / 2
    # t_hi - n and q_hi - n are exact (Sterbenz), so both differences keep their digits.
    a = (t_hi - n) + t_lo
    b = (q_hi - n) + q_lo
    rho = np.where(near, a / n - (1 + a / n) * b / (2 * n), 0.0)
    far = np.where(near, 1.0, (t_hi - t_hi * b / (2 * n)) / n)
    with np.errstate(divide="ignore"):
        out: FloatArray = np.where(near, np.log1p(rho), np.log(far))
    return out


def log_scale(expo: FloatArray, rest: FloatArray) -> tuple[FloatArray, FloatArray]:
    """lam = expo ln 2 + rest as a double-double (hi, lo), |lo| <= ulp(hi) / 2.

    ``expo`` is an integer array (|expo| <= 1100), ``rest`` the log of the scaled block
    (:func:`log_mean_diag`).  ``expo * LN2_HI`` is exact (LN2_HI has 32 significant bits,
    ``derivations/log_scale.py``), so the only rounding left is that of ``rest`` and of
    the tiny ``expo * LN2_LO``: hi + lo carries the digits that rounding lam to one double
    would lose (up to 2^-44 at lam ~ 700).
    """
    return _two_sum(expo * _k3.LN2_HI, expo * _k3.LN2_LO + rest)
