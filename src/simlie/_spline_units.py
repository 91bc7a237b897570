"""The c2 fit's translation unit (internal): keyframes whose translations are all tiny are
fitted in a world scaled by an exact power of two (see :func:`translation_unit`).
"""

from __future__ import annotations

import numpy as np

from simlie._validate import FloatArray
from simlie.errors import ResultOverflowError


def translation_unit(keys: FloatArray) -> int:
    """The power of two (an exponent k) by which the c2 fit scales the keyframes'
    translations: 0 unless all of them are below ``2^-960``, then so that the largest is
    in ``[1/2, 1)``.

    The c2 spline commutes with the conjugation ``A -> S A S^-1`` by ``S = diag(2^k, 2^k,
    2^k, 1)`` (its relative logs, Jacobians and curvature terms are Ad_S-equivariant;
    translations and u velocities scale by ``2^k``, everything else is unchanged), and
    scaling by a power of two is exact.  Translations near the subnormal range would
    carry fewer digits through the fit (|u| ~ 1e-310 missed keyframes by 1.9e-13); fitted
    at ``2^k`` they keep 53 bits, and only the results, scaled back, round once."""
    big = float(np.abs(keys[:, :3, 3]).max())
    if big == 0.0 or big >= 2.0**-960:
        return 0
    return -int(np.frexp(big)[1])


def scaled_translations(
    keys: FloatArray, ends: FloatArray, k: int
) -> tuple[FloatArray, FloatArray]:
    """Keyframes (n, 4, 4) and end values (2, 7) with translations and u components
    scaled by ``2^k`` (see :func:`translation_unit`); the same arrays when k = 0."""
    if k == 0:
        return keys, ends
    keys = keys.copy()
    keys[:, :3, 3] = np.ldexp(keys[:, :3, 3], k)
    if np.abs(ends[:, :3]).max() >= 2.0 ** (960 - k):
        raise ResultOverflowError(
            "the keyframes' translations are all below 2^-960 (subnormal or nearly: too "
            "few digits to fit them as they are), so the fit scales them by 2^"
            f"{k}, but end_values' u components scaled alike would overflow float64: "
            "scale the translations and the end values' u components up together "
            "(the spline commutes with that scaling)"
        )
    ends = ends.copy()
    ends[:, :3] = np.ldexp(ends[:, :3], k)
    return keys, ends


def unscaled_u(x: FloatArray, k: int) -> FloatArray:
    """``x`` (..., 7) with its u components scaled back by ``2^-k``."""
    if k == 0:
        return x
    out = x.copy()
    out[..., :3] = np.ldexp(out[..., :3], -k)
    return out
