"""Extra-precise primitives: double-double norms and dot products.

``exp`` needs theta = |w| to more than float64 precision once theta is large: a half-ulp
error in theta moves cos(theta) and sin(theta) by theta * 2^-53.  The kernels take theta
as ``hi + lo`` and add the first-order correction (see ``derivations/kernels.py``).
"""

from __future__ import annotations

import math

import numpy as np

from simlie._validate import FloatArray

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
    """(hi, lo) with hi + lo = sqrt(x^2 + y^2 + z^2) to about 1e-24 relative (measured).

    The vector is first scaled by a power of two (exact) so that the squares neither
    overflow nor underflow; ``hi`` is the correctly rounded-ish float64 norm.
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
    return np.ldexp(hi, e), np.ldexp(lo, e)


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
