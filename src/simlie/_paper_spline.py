"""The paper's construction (Section VI) for methods "paper" and "principal" (internal).

The branch rule of eqs. (39), (42) (:func:`choose_logs`), the de Boor control points of
the C^2 cubic through the (unwrapped) logs (Gallier's tridiagonal system,
:func:`de_boor_points`) and their Bezier points, and the Bernstein form the spline
evaluates them in.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from simlie._banded import tridiagonal_factor, tridiagonal_solve
from simlie._validate import FloatArray
from simlie.sim3 import exp, hat, v_inverse


def choose_logs(logs: FloatArray) -> tuple[FloatArray, Any, FloatArray]:
    """The paper's branch rule (Section VI, eqs. (39), (42)).

    Parameters
    ----------
    logs : ndarray, shape (m+1, 7)
        Principal logs ``X_i`` (rotation angles in [0, pi]).

    Returns
    -------
    arrival : ndarray, shape (m+1, 7)
        ``Y_i``: the log of ``A_i`` picked from the rotation part of ``X_{i-1}``, either
        ``X_i`` or the eq. (42) log ``-(2 pi - theta_i) w_i / theta_i`` with
        ``u = V^-1(w, lam) w_translation`` recomputed for it (``Y_0 = X_0``).  Ties go to
        the principal log.  ``theta_i = 0`` keeps ``X_i``.
    junctions : ndarray of int, shape (k,)
        Knots where ``Y_i != X_i`` (the subsequence boundaries).
    offsets : ndarray, shape (m+1, 7)
        ``C_i = sum_{junctions j <= i} (Y_j - X_j)``: ``X_i + C_i`` is continuous.

    Examples
    --------
    >>> import numpy as np, simlie.interpolate as si
    >>> x = np.zeros((2, 7)); x[0, 5], x[1, 5] = 2 * np.pi / 3, -2 * np.pi / 3
    >>> arrival, junctions, _ = si.choose_logs(x)
    >>> round(float(arrival[1, 5] / np.pi), 12), junctions.tolist()  # eq. (37): 4 pi / 3
    (1.333333333333, [1])
    """
    arrival = logs.copy()
    theta = np.linalg.norm(logs[:, 3:6], axis=-1)
    nz = theta > 0
    other = np.zeros_like(logs[:, 3:6])
    other[nz] = -((2 * np.pi - theta[nz]) / theta[nz])[:, None] * logs[nz, 3:6]
    prev = logs[:-1, 3:6]
    d_prin = np.linalg.norm(logs[1:, 3:6] - prev, axis=-1)
    d_other = np.linalg.norm(other[1:] - prev, axis=-1)
    pick = np.flatnonzero(nz[1:] & (d_other < d_prin)) + 1
    if pick.size:
        lam = logs[pick, 6]
        # w = V(w_principal) u_principal is the keyframe's translation (exact relation).
        w = _translation(logs[pick])
        arrival[pick, 3:6] = other[pick]
        arrival[pick, :3] = np.einsum("...ij,...j->...i", v_inverse(other[pick], lam), w)
    offsets = np.cumsum(arrival - logs, axis=0)
    return arrival, pick, offsets


def _translation(logs: FloatArray) -> FloatArray:
    return exp(hat(logs))[..., :3, 3]


def de_boor_points(
    data: FloatArray, times: FloatArray, bc: str, end_values: FloatArray
) -> FloatArray:
    """De Boor control points of the C^2 cubic spline through ``data`` at ``times``.

    Gallier (Geometric Methods and Applications, Section 6.8; Farin's form for non-uniform
    knots): with ``Delta_i = t_{i+1} - t_i`` (``Delta_-1 = Delta_N = 0``), ``d_-1 = x_0``,
    ``d_{N+1} = x_N`` and, for ``1 <= i <= N-1``,
    ``alpha_i d_{i-1} + beta_i d_i + gamma_i d_{i+1} = (Delta_{i-1} + Delta_i) x_i``,
    ``alpha_i = Delta_i^2 / (Delta_{i-2} + Delta_{i-1} + Delta_i)``,
    ``gamma_i = Delta_{i-1}^2 / (Delta_{i-1} + Delta_i + Delta_{i+1})``,
    ``beta_i = Delta_i (Delta_{i-2} + Delta_{i-1}) / (Delta_{i-2} + Delta_{i-1} + Delta_i)
    + Delta_{i-1} (Delta_i + Delta_{i+1}) / (Delta_{i-1} + Delta_i + Delta_{i+1})``;
    the first and last rows are the end conditions (clamped: ``d_0 = x_0 + Delta_0 x'_0/3``;
    second derivative ``a``: ``x_0 - 2 b_1 + b_2 = Delta_0^2 a / 6`` on the first Bezier
    segment, natural for ``a = 0``).

    Parameters
    ----------
    data : ndarray, shape (N+1, 7)
    times : ndarray, shape (N+1,)
    bc : {"natural", "clamped", "acceleration"}
    end_values : ndarray, shape (2, 7)
        First (clamped) or second (acceleration) derivatives at ``t_0`` and ``t_N``.

    Returns
    -------
    d : ndarray, shape (N+3, 7)
        ``d_-1, d_0, ..., d_N, d_{N+1}``.
    """
    n = len(times) - 1
    dl = np.diff(times)
    # dd[i + 2] = Delta_i for -2 <= i <= n + 1 (Delta_-2 = Delta_-1 = Delta_N = Delta_N+1 = 0)
    dd = np.concatenate([[0.0, 0.0], dl, [0.0, 0.0]])
    lower, diag, upper = np.zeros(n + 1), np.zeros(n + 1), np.zeros(n + 1)
    rhs = np.zeros((data.shape[1], n + 1))
    # Rows 1..n-1: a, b, c, e = Delta_{i-2}, Delta_{i-1}, Delta_i, Delta_{i+1}.
    a, b, c, e = dd[1:n], dd[2 : n + 1], dd[3 : n + 2], dd[4 : n + 3]
    s1, s2 = a + b + c, b + c + e
    lower[1:n] = c**2 / s1
    diag[1:n] = c * (a + b) / s1 + b * (c + e) / s2
    upper[1:n] = b**2 / s2
    rhs[:, 1:n] = (b + c) * data[1:n].T
    d0, d_end = float(dl[0]), float(dl[-1])
    d1, d_before = float(dd[3]), float(dd[n])  # Delta_1 and Delta_{N-2} (0 if absent)
    if bc == "clamped":
        diag[0], rhs[:, 0] = 1.0, data[0] + d0 * end_values[0] / 3
        diag[n], rhs[:, n] = 1.0, data[n] - d_end * end_values[1] / 3
    else:  # b2 = (Delta_1 d_0 + Delta_0 d_1)/(Delta_0 + Delta_1) on the first segment
        s = d0 + d1
        diag[0], upper[0] = -2.0 + d1 / s, d0 / s
        rhs[:, 0] = d0**2 * end_values[0] / 6 - data[0]
        s = d_end + d_before
        diag[n], lower[n] = -2.0 + d_before / s, d_end / s
        rhs[:, n] = d_end**2 * end_values[1] / 6 - data[n]
        if n == 1:
            # The first segment's b_2 is d_1 and the last one's b_1 is d_0.
            diag[0], upper[0] = -2.0, 1.0
            diag[1], lower[1] = -2.0, 1.0
    if n == 1 and bc == "clamped":
        lower[1] = upper[0] = 0.0
    # Scalar blocks, the 7 components as right-hand sides: the banded solver of the "c2"
    # fit (O(n) work: C's block LU, or NumPy's block cyclic reduction in log2(n) levels).
    factors = tridiagonal_factor(lower[None, None], diag[None, None], upper[None, None])
    pts = tridiagonal_solve(factors, rhs).T
    return np.concatenate([data[:1], pts, data[-1:]])


def bezier_from_de_boor(data: FloatArray, d: FloatArray, times: FloatArray) -> FloatArray:
    """Bezier points (N, 4, 7) of each segment from the de Boor points (N+3, 7)."""
    n = len(times) - 1
    delta = np.concatenate([[0.0], np.diff(times), [0.0]])  # delta[i + 1] = Delta_i
    i = np.arange(n)
    dm, d0, dp = delta[i][:, None], delta[i + 1][:, None], delta[i + 2][:, None]
    tot = dm + d0 + dp
    left, right = d[i + 1], d[i + 2]  # d_i and d_{i+1}
    b1 = ((d0 + dp) * left + dm * right) / tot
    b2 = (dp * left + (dm + d0) * right) / tot
    return np.stack([data[:-1], b1, b2, data[1:]], axis=1)


def bernstein_value(
    b0: FloatArray, b1: FloatArray, b2: FloatArray, b3: FloatArray, s: FloatArray, t: FloatArray
) -> FloatArray:
    """The cubic with Bezier points b0..b3 at s (t = 1 - s): the one expression that both
    the jet and the evaluation's entry rows use, so that they agree bit for bit."""
    out: FloatArray = (t * t) * (t * b0 + (3 * s) * b1) + (s * s) * ((3 * t) * b2 + s * b3)
    return out


def bernstein_jet(
    b: FloatArray, s: FloatArray, h: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """P, P', P'' (..., 7) of cubics with Bezier points ``b`` (..., 4, 7) at ``s = tau / h``
    (..., 1), ``h`` the segments' lengths (..., 1): exactly ``b_0`` at ``s = 0`` and
    ``b_3`` at ``s = 1`` (the factors ``1 - s`` and ``s`` vanish there)."""
    b0, b1, b2, b3 = b[..., 0, :], b[..., 1, :], b[..., 2, :], b[..., 3, :]
    t = 1 - s
    p = bernstein_value(b0, b1, b2, b3, s, t)
    dp = (3 / h) * ((t * t) * (b1 - b0) + (2 * s * t) * (b2 - b1) + (s * s) * (b3 - b2))
    ddp = (6 / (h * h)) * (t * (b2 - 2 * b1 + b0) + s * (b3 - 2 * b2 + b1))
    return p, dp, ddp
