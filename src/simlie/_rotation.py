"""Nearest rotation (polar factor) and rotation-to-quaternion, vectorized over batches.

These are numerical algorithms, not formulas of the paper: they turn a float matrix into
the data the generated log kernel takes (unit quaternion, log-scale).

A 3x3 matrix is handled as its nine entries ``m[3*i + j]``, each a 1-D array over the
batch: every operation is then one contiguous elementwise pass, which is several times
faster in NumPy than reductions over small trailing axes.

Internal: the names in ``__all__`` are the interface the other modules and the tests
use (CONTRIBUTING.md, "Internal interfaces").
"""

from __future__ import annotations

from typing import Any

import numpy as np

from simlie._validate import FloatArray

__all__ = [
    "MAX_POLAR_STEPS",
    "Entries",
    "nearest_rotation",
    "newton_converged",
    "orthogonality_defect",
    "polar_iterations",
    "rotation_to_quaternion",
]

_U = np.finfo(np.float64).eps / 2  # unit roundoff

Entries = list[FloatArray]


#: Newton steps that bring any nonsingular float64 matrix to its polar factor: a step maps
#: each singular value sigma (scaled so their mean square is 1) to (sigma + 1/sigma) / 2,
#: which at least halves a sigma > 1 and lifts a sigma < 1 above 1; the singular values
#: span at most 2^-1074..2^1024, so about 2100 halvings, then the quadratic phase.
MAX_POLAR_STEPS = 2200


def polar_iterations(defect: float) -> int | None:
    """Newton steps that take a matrix with orthogonality defect ``defect`` to its polar
    factor; None for ``defect >= 1``, where no count follows from the defect (a nearly
    singular block has defect about 1 whatever its condition): iterate until the iterates
    stop changing (:func:`newton_converged`), at most :data:`MAX_POLAR_STEPS` times.

    With X = R (I + E), E symmetric, one Newton step X <- (X + X^-T)/2 maps E to about
    E^2 (I + E)^-1 / 2; the defect ||X^T X - I|| is about 2 ||E||.  Count the steps until the
    bound is below a quarter of the unit roundoff, then one more to settle rounding.
    """
    if not defect < 1:
        return None
    e = max(defect, _U) / 2
    steps = 1
    while e > _U / 4:
        e = e * e / (2 * (1 - e))
        steps += 1
    return steps


def _cofactors(m: Entries) -> tuple[Entries, FloatArray]:
    """Cofactor matrix (so that M^-T = cof / det) and det M."""
    m00, m01, m02, m10, m11, m12, m20, m21, m22 = m
    c00 = m11 * m22 - m12 * m21
    c01 = m12 * m20 - m10 * m22
    c02 = m10 * m21 - m11 * m20
    c10 = m02 * m21 - m01 * m22
    c11 = m00 * m22 - m02 * m20
    c12 = m01 * m20 - m00 * m21
    c20 = m01 * m12 - m02 * m11
    c21 = m02 * m10 - m00 * m12
    c22 = m00 * m11 - m01 * m10
    det = m00 * c00 + m01 * c01 + m02 * c02
    return [c00, c01, c02, c10, c11, c12, c20, c21, c22], det


def orthogonality_defect(m: Entries) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(defect, det M, s) with s^2 = tr(M^T M)/3 and defect = max |M^T M / s^2 - I|.

    The defect is zero exactly for a positive or negative multiple of an orthogonal matrix
    (infinite for M = 0).  M should be scaled to max |entry| ~ 1.
    """
    cols = [(m[j], m[3 + j], m[6 + j]) for j in range(3)]
    gram = {}
    for i in range(3):
        for j in range(i, 3):
            a, b = cols[i], cols[j]
            gram[i, j] = a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
    s2 = (gram[0, 0] + gram[1, 1] + gram[2, 2]) / 3
    with np.errstate(divide="ignore", invalid="ignore"):
        inv = 1 / s2
        defect = np.abs(gram[0, 0] * inv - 1)
        for key in ((1, 1), (2, 2)):
            defect = np.maximum(defect, np.abs(gram[key] * inv - 1))
        for key in ((0, 1), (0, 2), (1, 2)):
            defect = np.maximum(defect, np.abs(gram[key] * inv))
    _, det = _cofactors(m)
    return np.where(s2 > 0, defect, np.inf), det, np.sqrt(s2)


def newton_converged(old: Any, new: Any) -> bool:
    """Whether a Newton polar step changed no entry by more than 8 units of roundoff
    (the iterates have entries <= 1 once near convergence): one more step then settles
    rounding."""
    return bool(np.all(np.abs(np.asarray(new) - np.asarray(old)) <= 8 * _U))


def nearest_rotation(m: Entries, s: FloatArray, steps: int | None) -> Entries:
    """Polar factor of M (det M > 0), by Newton's iteration from M / s: ``steps`` steps,
    or (None) until converged (:func:`polar_iterations`)."""
    x = [entry / s for entry in m]
    for _ in range(MAX_POLAR_STEPS if steps is None else steps):
        cof, det = _cofactors(x)
        inv = 1 / det
        new = [(xe + ce * inv) / 2 for xe, ce in zip(x, cof, strict=True)]
        done = steps is None and newton_converged(x, new)
        x = new
        if done:
            cof, det = _cofactors(x)
            x = [(xe + ce / det) / 2 for xe, ce in zip(x, cof, strict=True)]
            break
    return x


def rotation_to_quaternion(r: Entries) -> Entries:
    """Unit quaternions [w, x, y, z] with w >= 0, by Shepperd's method.

    Of the four expressions 4 q_i q, the one with the largest diagonal entry 4 q_i^2 is
    used, so the division is by at least 1/2: accurate for every angle, half-turns
    included.  At w = 0 (angle exactly pi) the sign is the one that makes the
    largest-magnitude component positive (the first one on ties).
    """
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = r
    rows = (
        (1 + r00 + r11 + r22, r21 - r12, r02 - r20, r10 - r01),
        (r21 - r12, 1 + r00 - r11 - r22, r01 + r10, r02 + r20),
        (r02 - r20, r01 + r10, 1 - r00 + r11 - r22, r12 + r21),
        (r10 - r01, r02 + r20, r12 + r21, 1 - r00 - r11 + r22),
    )
    k = np.argmax(np.stack([rows[i][i] for i in range(4)]), axis=0)
    q = [np.choose(k, [rows[i][c] for i in range(4)]) for c in range(4)]
    norm = np.sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3])
    sign = np.where(q[0] < 0, -1.0, 1.0) / norm
    return [c * sign for c in q]
