"""Nearest rotation (polar factor) and rotation-to-quaternion, vectorized over batches.

These are numerical algorithms, not formulas of the paper: they turn a float matrix into
the data the generated log kernel takes (unit quaternion, scale).
"""

from __future__ import annotations

import numpy as np

from simlie._validate import FloatArray

_U = np.finfo(np.float64).eps / 2  # unit roundoff


def polar_iterations(tol: float) -> int:
    """Newton steps that take a matrix with orthogonality defect <= tol to its polar factor.

    With X = R (I + E), E symmetric, one Newton step X <- (X + X^-T)/2 maps E to about
    E^2 (I + E)^-1 / 2; the defect ||X^T X - I|| is about 2 ||E||.  Count the steps until the
    bound is below a quarter of the unit roundoff, then one more to settle rounding.
    """
    e = max(tol, _U) / 2
    steps = 1
    while e > _U / 4:
        e = e * e / (2 * (1 - e))
        steps += 1
    return steps


def _cofactor_over_det(x: FloatArray) -> tuple[FloatArray, FloatArray]:
    """(X^-T, det X) for a batch (..., 3, 3), from the cross products of the columns."""
    c0, c1, c2 = x[..., :, 0], x[..., :, 1], x[..., :, 2]
    cof = np.stack([np.cross(c1, c2), np.cross(c2, c0), np.cross(c0, c1)], axis=-1)
    det = np.einsum("...i,...i->...", c0, cof[..., :, 0])
    return cof / det[..., None, None], det


def orthogonality_defect(m: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """For M (..., 3, 3) scaled to max |entry| = 1: (defect, det M, s) with s^2 = tr(M^T M)/3.

    defect = max |M^T M / s^2 - I|: zero exactly for a positive or negative multiple of an
    orthogonal matrix.
    """
    gram = np.einsum("...ki,...kj->...ij", m, m)
    s2 = np.trace(gram, axis1=-2, axis2=-1) / 3
    with np.errstate(divide="ignore", invalid="ignore"):
        defect = np.abs(gram / s2[..., None, None] - np.eye(3)).max(axis=(-2, -1))
    det = np.einsum("...i,...i->...", m[..., :, 0], np.cross(m[..., :, 1], m[..., :, 2]))
    return np.where(s2 > 0, defect, np.inf), det, np.sqrt(s2)


def nearest_rotation(m: FloatArray, s: FloatArray, steps: int) -> FloatArray:
    """Polar factor of M (det M > 0, defect within the tolerance), by Newton's iteration."""
    x = m / s[..., None, None]
    for _ in range(steps):
        inv_t, _det = _cofactor_over_det(x)
        x = (x + inv_t) / 2
    return x


def rotation_to_quaternion(r: FloatArray) -> FloatArray:
    """Unit quaternions (..., 4) = (w, x, y, z) with w >= 0, by Shepperd's method.

    Of the four expressions 4 q_i q (the rows below), the one with the largest diagonal
    entry 4 q_i^2 is used, so the division is by at least 1/2: accurate for every angle,
    including half-turns.  At w = 0 (angle exactly pi) the sign is the one that makes the
    largest-magnitude component positive (the first one on ties).
    """
    r00, r01, r02 = r[..., 0, 0], r[..., 0, 1], r[..., 0, 2]
    r10, r11, r12 = r[..., 1, 0], r[..., 1, 1], r[..., 1, 2]
    r20, r21, r22 = r[..., 2, 0], r[..., 2, 1], r[..., 2, 2]
    rows = np.stack(
        [
            np.stack([1 + r00 + r11 + r22, r21 - r12, r02 - r20, r10 - r01], axis=-1),
            np.stack([r21 - r12, 1 + r00 - r11 - r22, r01 + r10, r02 + r20], axis=-1),
            np.stack([r02 - r20, r01 + r10, 1 - r00 + r11 - r22, r12 + r21], axis=-1),
            np.stack([r10 - r01, r02 + r20, r12 + r21, 1 - r00 - r11 + r22], axis=-1),
        ],
        axis=-2,
    )
    diag = np.diagonal(rows, axis1=-2, axis2=-1)
    k = np.argmax(diag, axis=-1)
    q = np.take_along_axis(rows, k[..., None, None], axis=-2)[..., 0, :]
    q = q / np.linalg.norm(q, axis=-1, keepdims=True)
    out: FloatArray = np.where(q[..., :1] < 0, -q, q)
    return out
