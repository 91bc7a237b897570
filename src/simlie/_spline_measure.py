"""The measurements of :func:`simlie.interpolate.diagnostics` (internal): keyframe errors,
velocity and acceleration jumps at the knots, lengths and rotation stray per segment.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from simlie._kernels import segment_chunks
from simlie._keyframes import (
    keyframe_errors,
    other_weights,
    rotation_angles,
    safe_norm,
    scale_and_rotation,
)
from simlie._validate import FloatArray

if TYPE_CHECKING:
    from simlie.interpolate import SimSpline

#: keyframe_error, velocity_jump, acceleration_jump, velocity_scale, acceleration_scale,
#: rotation_length, length, rotation_stray.
Measures = tuple[
    FloatArray, FloatArray, FloatArray, float, float, FloatArray, FloatArray, FloatArray
]

#: Largest ``nodes`` of :func:`simlie.interpolate.diagnostics` (Gauss-Legendre nodes per
#: segment: the rule is exact for polynomials of degree 2 nodes - 1; finding its nodes
#: costs O(nodes^3)).
MAX_NODES = 100


def gauss(nodes: int) -> tuple[FloatArray, FloatArray]:
    """Gauss-Legendre nodes and weights (nodes,) on [0, 1]."""
    x, w = np.polynomial.legendre.leggauss(nodes)
    return (x + 1) / 2, w / 2


def measure(spline: SimSpline, nodes: int) -> Measures:
    """The fields of :class:`simlie.interpolate.SplineDiagnostics`, in its order, of
    ``spline`` with ``nodes`` Gauss-Legendre nodes per segment (both checked by the
    caller)."""
    times, keys = spline.times, spline.keyframes
    m = len(times) - 1
    h = np.diff(times)
    g0, v0, a0, g1, v1, a1 = spline._knot_limits()
    err = np.zeros(m + 1)
    lam, _, rot_inv = scale_and_rotation(keys)
    w_right, w_left = other_weights(lam[:-1], lam[1:])
    err[:-1] = keyframe_errors(g0, keys[:-1], keys[1:], w_right)
    err[1:] = np.maximum(err[1:], keyframe_errors(g1, keys[1:], keys[:-1], w_left))
    vj = safe_norm(v0[1:] - v1[:-1])
    aj = safe_norm(a0[1:] - a1[:-1])
    x, w = gauss(nodes)
    rot_len, length, stray = np.empty(m), np.empty(m), np.empty(m)
    for sl in segment_chunks(m, nodes + 2):
        seg = np.arange(m)[sl]
        tau = np.concatenate([np.zeros((seg.size, 1)), h[sl, None] * x, h[sl, None]], axis=1)
        idx = np.broadcast_to(seg[:, None], tau.shape)
        v = spline._velocity_at(idx[:, 1:-1], tau[:, 1:-1])
        rot_len[sl] = h[sl] * (safe_norm(v[..., 3:6]) @ w)
        length[sl] = h[sl] * (safe_norm(v) @ w)
        _, rg, _ = scale_and_rotation(spline._group(idx, tau).reshape(-1, 4, 4))
        rg = rg.reshape(*tau.shape, 3, 3)
        near0 = rotation_angles((rot_inv[sl, None] @ rg).reshape(-1, 3, 3))
        near1 = rotation_angles((rot_inv[1:][sl, None] @ rg).reshape(-1, 3, 3))
        stray[sl] = np.minimum(near0, near1).reshape(tau.shape).max(axis=1)
    vs = float(safe_norm(np.concatenate([v0, v1])).max())
    acs = float(safe_norm(np.concatenate([a0, a1])).max())
    return err, vj, aj, vs, acs, rot_len, length, stray
