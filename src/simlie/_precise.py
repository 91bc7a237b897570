"""Extra-precise primitives: double-double norms and dot products.

``exp`` needs theta = |w| to more than float64 precision once theta is large: a half-ulp
error in theta moves cos(theta) and sin(theta) by theta * 2^-53.  The kernels take theta
as ``hi + lo`` and add the first-order correction (see ``derivations/kernels.py``).
"""

from __future__ import annotations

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


def _two_product(a: FloatArray, b: FloatArray) -> tuple[FloatArray, FloatArray]:
    """a*b = p + e exactly (Dekker), for moderate |a|, |b|."""
    p = a * b
    ta, tb = _SPLIT * a, _SPLIT * b
    a_hi, b_hi = ta - (ta - a), tb - (tb - b)
    a_lo, b_lo = a - a_hi, b - b_hi
    e = ((a_hi * b_hi - p) + a_hi * b_lo + a_lo * b_hi) + a_lo * b_lo
    return p, e


def _dd_sum_of_products(a: FloatArray, b: FloatArray) -> tuple[FloatArray, FloatArray]:
    """sum_k a_k b_k over the FIRST axis, as a double-double (hi, lo)."""
    p, e = _two_product(a, b)
    hi, lo = p[0], e[0]
    for k in range(1, a.shape[0]):
        hi, err = _two_sum(hi, p[k])
        lo = lo + err + e[k]
    return _two_sum(hi, lo)


def log_mean_diag(r: FloatArray, m: FloatArray) -> FloatArray:
    """log(tr(R*^T M) / 3) for batches (..., 3, 3), R* the exact polar factor of M.

    ``r`` is R* rounded to float64 (plus the last Newton step's error).  The trace is
    stationary in R* along rotations, but not across: if r^T r = I + 2S (S symmetric), then
    R* = r (I - S) to first order and tr(R*^T M) = tr(r^T M) - (s/2) tr(r^T r - I) with
    s ~ tr(r^T M)/3.  Both traces are summed in double-double (the products exactly), so
    tr(R*^T M)/3 - 1 keeps its digits and ``log1p`` gives the log-scale to full relative
    accuracy even at 1e-17.
    """
    # Entries first (contiguous rows of the batch), so each step is one fast pass.
    flat_r = np.moveaxis(r.reshape(*r.shape[:-2], 9), -1, 0).copy()
    flat_m = np.moveaxis(m.reshape(*m.shape[:-2], 9), -1, 0).copy()
    t_hi, t_lo = _dd_sum_of_products(flat_r, flat_m)
    q_hi, q_lo = _dd_sum_of_products(flat_r, flat_r)
    near = np.abs(t_hi - 3) < 1.5
    # t_hi - 3 and q_hi - 3 are exact (Sterbenz), so both differences keep their digits.
    a = (t_hi - 3) + t_lo
    b = (q_hi - 3) + q_lo
    rho = np.where(near, a / 3 - (1 + a / 3) * b / 6, 0.0)
    far = np.where(near, 1.0, (t_hi - t_hi * b / 6) / 3)
    with np.errstate(divide="ignore"):
        out: FloatArray = np.where(near, np.log1p(rho), np.log(far))
    return out
