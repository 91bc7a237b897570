"""Motion interpolation in SIM(3): the paper's Section VI method, and a spline C^2 in the group.

Three methods, all interpolating keyframes ``A_0, ..., A_m`` at times ``t_0 < ... < t_m``:

``"c2"`` (default)
    ``c(t) = A_i exp(p_i(t - t_i))`` on ``[t_i, t_{i+1}]``, ``p_i`` a cubic in the local
    chart with ``p_i(0) = 0`` and ``p_i(h_i) = r_i = log(A_i^-1 A_{i+1})`` (principal: the
    short way).  The knot body velocities are solved for so that body velocity *and* body
    acceleration are continuous at every knot (the idea of scipy's ``RotationSpline``,
    carried over to sim(3) through the right Jacobian of exp).  Left-invariant:
    interpolating ``G A_i`` gives ``G c(t)``.
``"paper"``
    Section VI of Leonardos, Allen-Blanchette and Gallier exactly: principal logs ``X_i``;
    for each next keyframe the rotation log nearest (eq. (39)) to that of ``X_i`` among the
    principal one and the ``2 pi - theta`` one of eq. (42), its translation recomputed as
    ``u = V^-1 w``; subsequences split where the non-principal log was chosen; a cubic
    spline in sim(3) through the logs, from de Boor control points (Gallier's tridiagonal
    system), with C^0 jumps at the junctions and equal first and second derivatives there;
    then ``exp``.  The group motion is only C^0 at junctions (measured by
    :func:`diagnostics`; the paper's eq. (43) claims C^2).
``"principal"``
    The same log-space spline through the principal logs only (the paper's strawman of
    eqs. (34)-(38)).

Velocities are *body* velocities, the 7-vector of ``c(t)^-1 dc/dt`` (in sim(3), order
``(u, omega, lam)`` as in :func:`simlie.hat`); accelerations are their time derivatives.
"""

from __future__ import annotations

import inspect
import warnings
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Literal, NoReturn

import numpy as np
from numpy.typing import NDArray

from simlie import backend as _backend
from simlie._errors import ResultOverflowError, ShapeError, SimlieError
from simlie._errors_interp import (
    HalfTurnWarning,
    KnotError,
    OutOfRangeError,
    SplineConvergenceError,
)
from simlie._generated import hermite as _kh
from simlie._generated import sim3 as _kg
from simlie._generated import sim3_jacobians as _kj
from simlie._precise import angle_parts, norm3
from simlie._validate import FloatArray, as_float_array
from simlie.sim3 import (
    _LOG_UNDER,
    DEFAULT_TOL,
    exp,
    hat,
    hat3,
    log,
    require_in_group,
    v_inverse,
    vee,
)

__all__ = [
    "SimSpline",
    "SplineDiagnostics",
    "ad_matrix",
    "diagnostics",
    "right_jacobian",
    "right_jacobian_inverse",
]

Method = Literal["c2", "paper", "principal"]
EndCondition = Literal["natural", "clamped", "acceleration"]

_EPS = float(np.finfo(np.float64).eps)


# ---------------------------------------------------------------------------
# The differential of exp on sim(3)


def ad_matrix(xi: Any) -> FloatArray:
    """The 7x7 matrix of ``ad_xi = [xi, .]`` on sim(3), in (u, omega, lam) coordinates.

    From ``[(G, u), (G', u')] = ([G, G'], G u' - G' u)`` with ``G = lam I + hat3(omega)``:
    ``ad = [[lam I + hat3(omega), hat3(u), -u], [0, hat3(omega), 0], [0, 0, 0]]``.

    Parameters
    ----------
    xi : array_like, shape (..., 7)

    Returns
    -------
    ad : ndarray, shape (..., 7, 7)

    Examples
    --------
    >>> import numpy as np, simlie.interpolate as si
    >>> x, y = np.arange(7.0), np.ones(7)
    >>> X, Y = si.hat(x), si.hat(y)
    >>> bool(np.allclose(si.hat(si.ad_matrix(x) @ y), X @ Y - Y @ X))
    True
    """
    v = np.asarray(xi, dtype=np.float64)
    u, w, lam = v[..., :3], v[..., 3:6], v[..., 6]
    out = np.zeros((*v.shape[:-1], 7, 7))
    hw = hat3(w)
    out[..., :3, :3] = hw + lam[..., None, None] * np.eye(3)
    out[..., :3, 3:6] = hat3(u)
    out[..., :3, 6] = -u
    out[..., 3:6, 3:6] = hw
    return out


def _call(kernel: Callable[..., Any], args: list[Any]) -> Any:
    """A generated kernel of ``sim3_jacobians`` on 1-D argument arrays: its outputs (a
    sequence of arrays, or of scalars broadcasting to them), by the C backend when it is
    on (:func:`simlie.backend.c_kernel`, the same formulas), else by NumPy."""
    count = len(getattr(_kj, f"{kernel.__name__.upper()}_OUTPUTS"))
    rows = _backend.c_kernel(kernel.__name__, args, count)
    if rows is not None:
        return rows
    with np.errstate(over="ignore", invalid="ignore"):
        return kernel(*args)


def _call_chunked(kernel: Callable[..., Any], args: list[FloatArray], chunk: int) -> FloatArray:
    """:func:`_call` on argument arrays of one length n, in passes of ``chunk`` points; the
    outputs (real parts) as the rows of an (outputs, n) array."""
    count = len(getattr(_kj, f"{kernel.__name__.upper()}_OUTPUTS"))
    n = len(args[0])
    out = np.empty((count, n))
    for start in range(0, n, chunk):
        sl = slice(start, start + chunk)
        for k, part in enumerate(_call(kernel, [a[sl] for a in args])):
            out[k, sl] = np.real(part)
    return out


#: Points per call of the Jacobian kernels (measured, J_r: 10^5 points in one call 554 ms,
#: in chunks of 4096 381 ms, of 16384 508 ms; 10^4 points: 47 / 47 / 46 ms).
_JACOBIAN_CHUNK = 4096


def _generated_jacobian(xi: Any, inverse: bool) -> FloatArray:
    v = np.asarray(xi, dtype=np.float64)
    flat = np.ascontiguousarray(v.reshape(-1, 7).T)
    theta, _ = norm3(flat[3], flat[4], flat[5])
    kernel: Callable[..., Any] = (
        _kj.sim3_right_jacobian_inverse if inverse else _kj.sim3_right_jacobian
    )
    rows = _call_chunked(kernel, [*flat[:6], theta, flat[6]], _JACOBIAN_CHUNK)
    return np.ascontiguousarray(rows.T).reshape(*v.shape[:-1], 7, 7)


def _jacobian_entries(xi: FloatArray) -> FloatArray:
    """J_r at points (n, 7), entry-major (7, 7, n) (for the blockwise products of _mv)."""
    flat = np.ascontiguousarray(xi.T)
    theta, _ = norm3(flat[3], flat[4], flat[5])
    rows = _call_chunked(_kj.sim3_right_jacobian, [*flat[:6], theta, flat[6]], _JACOBIAN_CHUNK)
    return rows.reshape(7, 7, -1)


def right_jacobian(xi: Any) -> FloatArray:
    """The right Jacobian of exp on sim(3): ``J_r(xi) = sum_k (-ad_xi)^k / (k+1)!``.

    ``exp(xi)^-1 d/dt exp(xi + t eta)|_0 = hat(J_r(xi) eta)`` (body frame).  Closed
    block-triangular spectral form generated from ``derivations/jacobians.py``.

    Parameters
    ----------
    xi : array_like, shape (..., 7)

    Returns
    -------
    J : ndarray, shape (..., 7, 7)

    Examples
    --------
    >>> import numpy as np, simlie.interpolate as si
    >>> x = np.array([1.0, 2, 3, 0.1, -0.2, 0.3, 0.5])
    >>> bool(np.allclose(si.right_jacobian(x) @ x, x))  # ad_x x = 0
    True
    """
    return _generated_jacobian(xi, inverse=False)


def right_jacobian_inverse(xi: Any) -> FloatArray:
    """``J_r(xi)^-1 = psi(-ad_xi)``, shape (..., 7, 7), in closed form (generated).

    Examples
    --------
    >>> import numpy as np, simlie.interpolate as si
    >>> x = np.array([1.0, 2, 3, 0.1, -0.2, 0.3, 0.5])
    >>> bool(np.allclose(si.right_jacobian_inverse(x) @ si.right_jacobian(x), np.eye(7)))
    True
    """
    return _generated_jacobian(xi, inverse=True)


#: Chart points per call of the curvature contraction: its ~600 temporaries of this
#: length stay in the core's cache (measured: 2048 to 4096 are fastest).
_CURVATURE_CHUNK = 2048
#: Chart points per call of a coefficient kernel (few temporaries, but masked series
#: tiers whose per-call cost is high; measured, fit coefficients: m = 10^4, 2048 / 16384:
#: 49 / 37 ms; m = 10^5: 560 / 334 ms, and 32768 or one call no faster).  A multiple of
#: _CURVATURE_CHUNK.
_COEFFICIENT_CHUNK = 8 * _CURVATURE_CHUNK


def _coefficient_rows(kernel: Callable[..., Any], source: Callable[..., Any]) -> list[int]:
    """Which outputs of the coefficient kernel ``source`` ``kernel`` takes, in its order
    (the generated kernels name their coefficient arguments as those outputs)."""
    names = getattr(_kj, f"{source.__name__.upper()}_OUTPUTS")
    return [names.index(p) for p in inspect.signature(kernel).parameters if p in names]


def _kernel_plan(
    kernel: Callable[..., Any], source: Callable[..., Any]
) -> tuple[str, str, list[int]]:
    """(kernel name, its coefficient kernel's name, the rows it takes); the kernels are
    looked up by name when called."""
    return kernel.__name__, source.__name__, _coefficient_rows(kernel, source)


_CONTRACTION = _kernel_plan(_kj.sim3_right_jacobian_curvature, _kj.sim3_curvature_coefficients)
_ROTATION = _kernel_plan(_kj.sim3_curvature_rotation, _kj.sim3_curvature_fit_coefficients)
_AFFINE = _kernel_plan(_kj.sim3_curvature_translation_affine, _kj.sim3_curvature_fit_coefficients)
_FIT_JACOBIANS = _kernel_plan(_kj.sim3_fit_jacobians, _kj.sim3_curvature_fit_coefficients)
_JACOBIAN_UR = _kernel_plan(_kj.sim3_jacobian_ur_times, _kj.sim3_curvature_fit_coefficients)
_ROTATION_JACOBIAN = _kernel_plan(
    _kj.sim3_curvature_rotation_jacobian, _kj.sim3_curvature_fit_coefficients
)


class _Curvature:
    """``eta -> (D J_r(p)[eta]) eta`` at fixed chart points ``p`` (n, 7), whole or split.

    Closed forms generated in ``derivations/jacobians.py`` (``curvature_kernels``: divided
    differences of phi in the spectral basis).  The divided differences depend on
    ``(theta, lam)`` of ``p`` only, so they are computed once here (per coefficient
    kernel, when first needed) and reused for every ``eta``.  Besides the whole
    contraction, :meth:`rotation` gives the w components (which depend on w' only) and
    :meth:`translation_affine` the ``L, n_0`` of ``N_u = L u' + n_0``: the "c2" fit
    iterates on the rotation part alone and then solves a linear system for the
    translation part; these two share a smaller set of coefficients.
    """

    def __init__(self, p: FloatArray) -> None:
        flat = np.ascontiguousarray(p.reshape(-1, 7).T)
        theta, _ = norm3(flat[3], flat[4], flat[5])
        self._count = flat.shape[1]
        self._u, self._w, self._lam, self._theta = flat[:3], flat[3:6], flat[6], theta
        self._coefs: dict[str, list[FloatArray]] = {}

    def release(self) -> None:
        """Drop the cached coefficients (they are recomputed if needed again)."""
        self._coefs.clear()

    def _coefficients(self, source: str) -> list[FloatArray]:
        """The outputs of the coefficient kernel ``source`` at every chart point."""
        if source not in self._coefs:
            fn = getattr(_kj, source)
            self._coefs[source] = list(
                _call_chunked(fn, [self._theta, self._lam], _COEFFICIENT_CHUNK)
            )
        return self._coefs[source]

    def _run(
        self,
        plan: tuple[str, str, list[int]],
        before: list[FloatArray],
        after: list[FloatArray],
        size: int,
    ) -> FloatArray:
        """fn(*before, *its coefficients, *after) in passes for plan = (fn, its coefficient
        kernel, the rows it takes), the arguments rows of length n; the outputs as rows of
        a (size, n) array (rows past the outputs stay 0)."""
        name, source, which = plan
        coefs = self._coefficients(source)
        rows = _call_chunked(
            getattr(_kj, name), [*before, *(coefs[i] for i in which), *after], _CURVATURE_CHUNK
        )
        out = np.zeros((size, self._count))
        out[: rows.shape[0]] = rows
        return out

    def __call__(self, eta: FloatArray) -> FloatArray:
        """(D J_r(p)[eta]) eta for eta (n, 7), shape (n, 7) (the lam component is 0)."""
        e = list(np.ascontiguousarray(eta.reshape(-1, 7).T))
        return self._run(_CONTRACTION, [*self._u, *self._w, self._theta], e, 7).T

    def rotation(self, eta_w: FloatArray) -> FloatArray:
        """The w components (3, n) of (D J_r(p)[eta]) eta, from eta's w part (3, n)
        (entry rows, as the block eliminations keep them)."""
        return self._run(_ROTATION, [*self._w, self._theta], list(eta_w), 3)

    def rotation_jacobian(self, eta_w: FloatArray) -> FloatArray:
        """``d N_w / d w'`` at eta's w part (3, n), entry-major (3, 3, n)."""
        out = self._run(_ROTATION_JACOBIAN, [*self._w, self._theta], list(eta_w), 9)
        return out.reshape(3, 3, -1)

    def translation_affine(
        self, eta_wl: FloatArray, body_wl: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """``L`` (3, 3, n) and ``n_0`` (3, n) with u components ``L u' + n_0``, and
        ``J_ur (w', lam')`` (3, n), from eta's ``(w', lam')`` part (4, n) and the body
        velocity ``J_r(p) eta``'s (4, n)."""
        before = [*self._u, *self._w, self._theta, self._lam]
        out = self._run(_AFFINE, before, [*eta_wl, *body_wl], 15)
        return out[:9].reshape(3, 3, -1), out[9:12], out[12:]

    def jacobian_blocks(self) -> dict[str, FloatArray]:
        """The diagonal blocks of J_r(p) and J_r(p)^-1, entry-major (3, 3, n): ``"juu"``
        (phi(-Omega)), ``"juu_inv"``, ``"jww"`` (phi(-[w])) and ``"jww_inv"``."""
        out = self._run(_FIT_JACOBIANS, [*self._w, self._theta], [], 36).reshape(4, 3, 3, -1)
        return dict(zip(("juu", "juu_inv", "jww", "jww_inv"), out, strict=True))

    def jacobian_ur(self, a_wl: FloatArray) -> FloatArray:
        """``J_ur a`` (3, n), the (u, (w, lam)) block of J_r(p) times directions (4, n)."""
        before = [*self._u, *self._w, self._theta, self._lam]
        return self._run(_JACOBIAN_UR, before, list(a_wl), 3)


def _curvature(p: FloatArray, dp: FloatArray) -> FloatArray:
    """``(D J_r(p)[dp]) dp``, (..., 7), for chart points and directions of one shape."""
    dp = np.broadcast_to(dp, p.shape)
    return _Curvature(p)(dp).reshape(p.shape)


def _jacobian_times(p: FloatArray, dp: FloatArray) -> FloatArray:
    """``J_r(p) dp`` (..., 7): the body velocity of ``exp(P)`` from ``P, P'``."""
    out: FloatArray = np.einsum("...ij,...j->...i", right_jacobian(p), dp)
    return out


def _body_jet(p: FloatArray, dp: FloatArray, ddp: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Body velocity and acceleration of ``t -> exp(P(t))`` from ``P, P', P''`` (..., 7).

    ``v = J_r(P) P'`` and ``a = J_r(P) P'' + (D J_r(P)[P']) P'``.
    """
    p, dp, ddp = np.broadcast_arrays(p, dp, ddp)
    jac = right_jacobian(p)
    v = np.einsum("...ij,...j->...i", jac, dp)
    a = np.einsum("...ij,...j->...i", jac, ddp) + _curvature(p, dp)
    return v, a


# ---------------------------------------------------------------------------
# Input checking


def _check_keyframes(keyframes: Any, tol: float) -> FloatArray:
    """Keyframes (m+1, 4, 4), checked to be in SIM(3) as :func:`simlie.log` checks."""
    arr = as_float_array(keyframes, (4, 4), "keyframes")
    if arr.ndim != 3:
        raise ShapeError(f"keyframes must have shape (m+1, 4, 4), got {arr.shape}")
    if arr.shape[0] < 2:
        raise ShapeError(f"at least 2 keyframes are needed, got {arr.shape[0]}")
    require_in_group(arr, tol)
    return arr.copy()  # the spline keeps its own: the caller may change theirs


#: Range of the knot spacings ``h_i``: the fits form ``h^3`` and ``1 / h^3`` (Hermite
#: and de Boor weights, accelerations ``r / h^2``), which stay normal floats for ``h`` in
#: ``[1e-100, 1e100]`` (``1e300`` and ``1e-300``) with room for the motion's own sizes.
_SPACING_RANGE = (1e-100, 1e100)


def _check_times(times: Any, count: int) -> FloatArray:
    if times is None:
        return np.arange(count, dtype=np.float64)
    t = as_float_array(times, (), "times")
    if t.shape != (count,):
        raise ShapeError(f"times must have shape ({count},) like the keyframes, got {t.shape}")
    with np.errstate(over="ignore", invalid="ignore"):
        h = np.diff(t)
    bad = np.flatnonzero(~(h > 0))
    if bad.size:
        i = int(bad[0])
        raise KnotError(f"times must be strictly increasing: times[{i}] >= times[{i + 1}]")
    with np.errstate(over="ignore"):
        span = t[-1] - t[0]
    lo, hi = _SPACING_RANGE
    bad = np.flatnonzero(~((h >= lo) & (h <= hi)))
    if bad.size or not np.isfinite(span):
        i = int(bad[0]) if bad.size else 0
        raise KnotError(
            f"the knot spacing times[{i + 1}] - times[{i}] = {h[i]:g} is outside "
            f"[{lo:g}, {hi:g}] (its cube or inverse cube would overflow in the fit): "
            "rescale the times"
        )
    return t.copy()


def _check_options(tol: Any, max_iter: Any) -> None:
    """``tol`` a finite non-negative number (as :func:`simlie.log` requires), ``max_iter``
    a positive integer."""
    if isinstance(tol, bool) or not isinstance(tol, (int, float, np.integer, np.floating)):
        raise SimlieError(f"tol must be a real number, got {tol!r}")
    if not 0 <= tol < np.inf:  # NaN too
        raise SimlieError(f"tol must be finite and >= 0, got {tol!r}")
    if isinstance(max_iter, bool) or not isinstance(max_iter, (int, np.integer)):
        raise SimlieError(f"max_iter must be an integer, got {max_iter!r}")
    if max_iter < 1:
        raise SimlieError(f"max_iter must be >= 1, got {max_iter}")


def _check_end_values(values: Any, bc: str, method: str) -> FloatArray:
    if bc not in ("natural", "clamped", "acceleration"):
        raise SimlieError(f"bc must be 'natural', 'clamped' or 'acceleration', got {bc!r}")
    if bc == "natural":
        if values is not None:
            raise SimlieError("end_values are only used with bc='clamped' or 'acceleration'")
        return np.zeros((2, 7))
    if values is None:
        raise SimlieError(f"bc={bc!r} needs end_values of shape (2, 7)")
    v = as_float_array(values, (7,), "end_values")
    if v.shape != (2, 7):
        raise ShapeError(f"end_values must have shape (2, 7), got {v.shape}")
    return v


# ---------------------------------------------------------------------------
# Section VI: branch choice, subsequences, de Boor control points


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
    factors = _tridiagonal_factor(lower[None, None], diag[None, None], upper[None, None])
    pts = _tridiagonal_solve(factors, rhs).T
    return np.concatenate([data[:1], pts, data[-1:]])


def _bezier_from_de_boor(data: FloatArray, d: FloatArray, times: FloatArray) -> FloatArray:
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


def _bernstein_value(
    b0: FloatArray, b1: FloatArray, b2: FloatArray, b3: FloatArray, s: FloatArray, t: FloatArray
) -> FloatArray:
    """The cubic with Bezier points b0..b3 at s (t = 1 - s): the one expression that both
    the jet and the evaluation's entry rows use, so that they agree bit for bit."""
    out: FloatArray = (t * t) * (t * b0 + (3 * s) * b1) + (s * s) * ((3 * t) * b2 + s * b3)
    return out


def _hermite_value(
    r: FloatArray, v: FloatArray, q: FloatArray, s: FloatArray, t: FloatArray, h: FloatArray
) -> FloatArray:
    """c2's piece H01(s) r + h (H10(s) v + H11(s) q) at s (t = 1 - s), exactly r at s = 1
    (see SimSpline._chart); shared by the jet and the entry rows."""
    out: FloatArray = ((s * s) * (3 - 2 * s)) * r + (h * s * t) * (t * v - s * q)
    return out


def _bernstein_jet(
    b: FloatArray, s: FloatArray, h: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """P, P', P'' (..., 7) of cubics with Bezier points ``b`` (..., 4, 7) at ``s = tau / h``
    (..., 1), ``h`` the segments' lengths (..., 1): exactly ``b_0`` at ``s = 0`` and
    ``b_3`` at ``s = 1`` (the factors ``1 - s`` and ``s`` vanish there)."""
    b0, b1, b2, b3 = b[..., 0, :], b[..., 1, :], b[..., 2, :], b[..., 3, :]
    t = 1 - s
    p = _bernstein_value(b0, b1, b2, b3, s, t)
    dp = (3 / h) * ((t * t) * (b1 - b0) + (2 * s * t) * (b2 - b1) + (s * s) * (b3 - b2))
    ddp = (6 / (h * h)) * (t * (b2 - 2 * b1 + b0) + s * (b3 - 2 * b2 + b1))
    return p, dp, ddp


# ---------------------------------------------------------------------------
# method="c2": knot velocities from a block-tridiagonal system
#
# The block eliminations work on blocks stored entry-major, (k, k, n) for n blocks of
# k x k, and vectors (k, n): batched products are einsums whose inner loop runs along n
# (for k = 3 faster than a loop of length-n multiplies: n = 5000, products 150 against
# 605 us, matrix-vector 36 against 79 us; k = 1 is a plain multiply), and the inverse is
# the cofactor formula.  In the (n, k, k) layout NumPy's batched matmul, einsum and
# linalg.inv pay per-matrix overheads many times the arithmetic (n = 5000: einsum
# products 13x, linalg.inv 25x slower than the entry-major forms).


def _blocks(a: FloatArray) -> FloatArray:
    """(n, k, k) blocks as (k, k, n)."""
    return np.ascontiguousarray(np.moveaxis(a, 0, -1))


def _mm(a: FloatArray, b: FloatArray) -> FloatArray:
    """Blockwise a @ b for blocks (k, k, n)."""
    if a.shape[0] == 1:
        return a * b
    out: FloatArray = np.einsum("ijn,jkn->ikn", a, b)
    return out


def _mv(a: FloatArray, v: FloatArray) -> FloatArray:
    """Blockwise a @ v for blocks (k, k, n) and vectors (k, n)."""
    if a.shape[0] == 1:
        return a[:, 0] * v
    out: FloatArray = np.einsum("ijn,jn->in", a, v)
    return out


#: Cyclic index pairs of the cofactors: cofactor (i, j) = d[i1, j1] d[i2, j2] - d[i1, j2]
#: d[i2, j1] with i1, i2 = i + 1, i + 2 (mod 3); as (3, 3) index grids of the adjugate
#: adj[j, i] = cofactor (i, j), so each product is one gather of all nine entries.
_NEXT1, _NEXT2 = np.array([1, 2, 0]), np.array([2, 0, 1])


def _adjugate(d: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Adjugates (3, 3, n) and determinants (n,) of blocks (3, 3, n) (cofactors)."""
    i1, i2, j1, j2 = _NEXT1[None, :], _NEXT2[None, :], _NEXT1[:, None], _NEXT2[:, None]
    adj = d[i1, j1] * d[i2, j2]
    adj -= d[i1, j2] * d[i2, j1]
    return adj, d[0, 0] * adj[0, 0] + d[0, 1] * adj[1, 0] + d[0, 2] * adj[2, 0]


def _inv(d: FloatArray) -> FloatArray:
    """Inverses of blocks (k, k, n), k = 1 or 3 (cofactors over the determinant)."""
    k = d.shape[0]
    if k == 1:
        det = d[0, 0]
    elif k == 3:
        cof, det = _adjugate(d)
    else:
        raise NotImplementedError(f"{k} x {k} blocks")
    size = np.abs(det)
    if not (size.min() > 0 and size.max() < np.inf):  # a NaN fails both
        bad = np.flatnonzero(~(size > 0) | ~(size < np.inf))
        raise SimlieError(
            "the spline's block-tridiagonal system is singular in its elimination "
            f"(block {int(bad[0])} of a reduction level)"
        )
    if k == 1:
        return 1.0 / d
    cof /= det
    return cof


def _pad(a: FloatArray) -> FloatArray:
    """a with a zero block (or entry) before and after, along the last axis."""
    zero = np.zeros((*a.shape[:-1], 1))
    return np.concatenate([zero, a, zero], axis=-1)


_Level = tuple[FloatArray, FloatArray, FloatArray, FloatArray, FloatArray]


def _block_cr_factor(lower: FloatArray, diag: FloatArray, upper: FloatArray) -> list[_Level]:
    """Block cyclic reduction of a block-tridiagonal matrix, blocks entry-major (k, k, n),
    k = 1 or 3.

    Row i reads ``lower_i x_{i-1} + diag_i x_i + upper_i x_{i+1}`` (``lower_0`` and
    ``upper_{n-1}`` unused).  Each level eliminates the odd rows with blockwise products:
    log2(n) levels, O(n) work in all, no Python loop over the blocks.  Returns, per level,
    the odd rows' inverse diagonals and couplings and the multipliers of the even rows
    (entry-major, see :func:`_mm`); the last level, once at most :data:`_CR_DENSE_ROWS`
    scalar rows remain, is the inverse of what remains, as a dense matrix.
    """
    lo, dg, up = lower, diag, upper
    levels: list[_Level] = []
    while True:
        n = dg.shape[-1]
        if dg.shape[0] * n <= _CR_DENSE_ROWS:
            empty = np.zeros((*dg.shape[:2], 0))
            levels.append((_dense_inverse(lo, dg, up), empty, empty, empty, empty))
            return levels
        ne = (n + 1) // 2  # even rows 2j: neighbours 2j - 1 and 2j + 1, odd rows j - 1, j
        dinv = _inv(dg[..., 1::2])
        lo_odd, up_odd = lo[..., 1::2], up[..., 1::2]
        dinv_p, lo_p, up_p = _pad(dinv), _pad(lo_odd), _pad(up_odd)
        alpha = _mm(lo[..., ::2], dinv_p[..., :ne])
        gamma = _mm(up[..., ::2], dinv_p[..., 1 : ne + 1])
        new_dg = dg[..., ::2] - _mm(alpha, up_p[..., :ne])
        new_dg -= _mm(gamma, lo_p[..., 1 : ne + 1])
        lo, up = _mm(alpha, lo_p[..., :ne]), _mm(gamma, up_p[..., 1 : ne + 1])
        np.negative(lo, out=lo)
        np.negative(up, out=up)
        levels.append((dinv, lo_odd, up_odd, alpha, gamma))
        dg = new_dg


#: Scalar rows left to the dense last level of the block reduction (16 blocks of 3x3).  The
#: levels below it would cost more in per-call overhead than in arithmetic (each is some 30
#: NumPy calls on a few blocks); the dense inverse is formed once per factorization and
#: applied as one product.  Measured: the fit at m = 10^3 (best of 24 runs alternating the
#: settings) with 1 / 16 / 32 / 64 blocks of 3x3 left, 62.5 / 54.1 / 54.8 / 59.5 ms (at
#: m = 10^4 the differences are within this machine's 10% run-to-run noise); the inverse
#: of 48 / 96 rows takes 0.2 / 0.85 ms, one more reduction level about 0.1 ms.
_CR_DENSE_ROWS = 48


def _dense_inverse(lower: FloatArray, diag: FloatArray, upper: FloatArray) -> FloatArray:
    """The inverse (k n, k n) of the block-tridiagonal matrix of blocks (k, k, n)."""
    k, _, n = diag.shape
    dense = np.zeros((n, k, n, k))
    rows = np.arange(n)
    dense[rows, :, rows, :] = np.moveaxis(diag, -1, 0)
    dense[rows[1:], :, rows[:-1], :] = np.moveaxis(lower[..., 1:], -1, 0)
    dense[rows[:-1], :, rows[1:], :] = np.moveaxis(upper[..., :-1], -1, 0)
    try:
        inv: FloatArray = np.asarray(np.linalg.inv(dense.reshape(n * k, n * k)), np.float64)
    except np.linalg.LinAlgError:
        inv = np.full((n * k, n * k), np.nan)
    if not np.isfinite(inv).all():
        raise SimlieError(
            "the spline's block-tridiagonal system is singular in its elimination "
            f"(its last {n} rows)"
        )
    return inv


def _block_cr_solve(levels: list[_Level], rhs: FloatArray) -> FloatArray:
    """Solve with the factors of :func:`_block_cr_factor`; rhs and solution (k, n) (with
    scalar blocks, each of any number of rows is a right-hand side)."""
    stack = []
    b = rhs
    for _, _, _, alpha, gamma in levels[:-1]:
        ne = alpha.shape[-1]
        bo = _pad(b[:, 1::2])
        stack.append(b)
        b = b[:, ::2] - _mv(alpha, bo[:, :ne]) - _mv(gamma, bo[:, 1 : ne + 1])
    # The dense last level, rows ordered block by block: the rows of b in sets of the
    # block size (one set for 3x3 blocks and 3 rows, one per row for scalar blocks).
    k, n = b.shape
    size = levels[-1][1].shape[0]
    sets = b.reshape(-1, size, n).transpose(0, 2, 1).reshape(-1, n * size)
    x = (sets @ levels[-1][0].T).reshape(-1, n, size).transpose(0, 2, 1).reshape(k, n)
    for (dinv, lo_odd, up_odd, _, _), bfull in zip(levels[-2::-1], stack[::-1], strict=True):
        no = dinv.shape[-1]
        full = np.empty_like(bfull)
        full[:, ::2] = x
        xp = _pad(x)[:, 1:]  # x of even row 2j at xp[:, j], a zero past the end
        full[:, 1::2] = _mv(
            dinv, bfull[:, 1::2] - _mv(lo_odd, xp[:, :no]) - _mv(up_odd, xp[:, 1 : no + 1])
        )
        x = full
    return x


_Factors = list[_Level] | _backend.CBlockFactors


def _tridiagonal_factor(lower: FloatArray, diag: FloatArray, upper: FloatArray) -> _Factors:
    """Factor a block-tridiagonal matrix (blocks entry-major (k, k, n), k = 1 or 3, as
    :func:`_block_cr_factor`): by the C kernel's block LU when the C backend is on, else
    by the block cyclic reduction.  Neither pivots between blocks; if the block LU meets
    a singular (or non-finite) pivot, the reduction, whose elimination order differs, is
    run instead, and raises :class:`SimlieError` if it meets one too (so the error does
    not depend on the backend)."""
    factors = _backend.c_block_factor(lower, diag, upper)
    return _block_cr_factor(lower, diag, upper) if factors is None else factors


def _tridiagonal_solve(factors: _Factors, rhs: FloatArray) -> FloatArray:
    """Solve with :func:`_tridiagonal_factor`'s factors; rhs and solution as
    :func:`_block_cr_solve`'s."""
    if isinstance(factors, _backend.CBlockFactors):
        return _backend.c_block_solve(factors, rhs)
    return _block_cr_solve(factors, rhs)


@dataclass(frozen=True)
class _C2Weights:
    """The scalar weights of the knot velocities' system (see :func:`_c2_velocities`),
    assembled from the cubic Hermite piece's end accelerations (generated from
    ``derivations/hermite.py``: ``p''(0) = s_v v + s_q q + s_r r``, ``p''(h) = e_v v + e_q
    q + e_r r`` on each segment).  Row k reads ``lower_k J_{k-1} v_{k-1} + diag_k v_k +
    upper_k J_k^-1 v_{k+1} = prev_k r_{k-1} + next_k r_k (+ the end terms) - N_{k-1}``:

    * interior row: ``lower = e_v(h_{k-1})``, ``diag = e_q(h_{k-1}) - s_v(h_k)``, ``upper =
      -s_q(h_k)``, ``prev = -e_r(h_{k-1})``, ``next = s_r(h_k)``;
    * natural ends, ``p_0''(0) = a_0`` negated (a positive diagonal) and ``J p_{m-1}''(h) +
      N = a_m``: row 0 ``diag = -s_v``, ``upper = -s_q``, ``next = s_r``, minus ``a_0``;
      row m ``lower = e_v``, ``diag = e_q``, ``prev = -e_r``, plus ``a_m``;
    * clamped ends: row 0 and row m are ``v = given`` (``diag = 1``, no couplings).

    ``lower`` (m,) is for rows 1..m, ``upper`` and ``next`` (m,) for rows 0..m-1, ``prev``
    (m,) for rows 1..m, ``diag`` (m+1,).
    """

    lower: FloatArray
    diag: FloatArray
    upper: FloatArray
    prev: FloatArray
    next: FloatArray
    clamped: bool

    @classmethod
    def of(cls, h: FloatArray, bc: str) -> _C2Weights:
        s_v, s_q, s_r, e_v, e_q, e_r = _kh.hermite_end_accelerations(h)
        lower, upper = np.array(e_v, dtype=np.float64), -s_q
        prev, nxt = -e_r, np.array(s_r, dtype=np.float64)
        diag = np.empty(h.size + 1)
        diag[1:-1] = e_q[:-1] - s_v[1:]
        clamped = bc == "clamped"
        if clamped:
            diag[0] = diag[-1] = 1.0
            upper[0] = nxt[0] = lower[-1] = prev[-1] = 0.0
        else:
            diag[0], diag[-1] = -s_v[0], e_q[-1]
        return cls(lower, diag, upper, prev, nxt, clamped)

    def blocks(
        self, jac: FloatArray, jinv: FloatArray
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Blocks (lower, diag, upper), entry-major (k, k, m+1), of one diagonal block of
        the system, from that block of J_r and of J_r^-1 at each segment (k, k, m)."""
        k, m = jac.shape[0], self.lower.size
        lower, upper = np.zeros((k, k, m + 1)), np.zeros((k, k, m + 1))
        lower[..., 1:] = jac * self.lower
        upper[..., :-1] = jinv * self.upper
        return lower, np.eye(k)[:, :, None] * self.diag, upper

    def rhs(self, rel: FloatArray, ends: FloatArray) -> FloatArray:
        """The right-hand side (7, m+1) without the nonlinear term, from the chart points
        (m, 7) and the end values (2, 7): given end velocities (clamped) or end body
        accelerations (natural)."""
        r = rel.T
        out = np.zeros((7, self.lower.size + 1))
        out[:, :-1] = self.next * r
        out[:, 1:] += self.prev * r
        if self.clamped:
            out[:, 0], out[:, -1] = ends[0], ends[1]
        else:
            out[:, 0] -= ends[0]
            out[:, -1] += ends[1]
        return out


#: Stopping level of the Newton iteration for the rotation velocities: every residual
#: component within ``_NEWTON_TOL`` of the magnitudes it is computed from, ``|F| <=
#: _NEWTON_TOL S`` with ``S = |M| |v| + |b| + |C| |J^-1| |v| / 2`` rowwise.  A component
#: of F sums 19 terms (three 3x3 block products, b, and N = C q / 2 with its 3x3 product), so its
#: rounding alone is below ``19 eps S`` (first order); 32 eps leaves room for the
#: curvature kernel's own error (measured at most 1.3 ulps).
_NEWTON_TOL = 32 * _EPS
#: Armijo's sufficient-decrease constant and the smallest step of the backtracking (a
#: Newton direction of a nonsingular Jacobian always admits a step of about 1e-9 or
#: more unless the residual is at its rounding level already).
_ARMIJO, _MIN_STEP = 1e-4, 2.0**-30


class _RotationSystem:
    """The w rows of the knot velocities' system, ``F(v) = M v + N(J^-1 v) - b``.

    ``M`` is block tridiagonal (3x3 blocks: :meth:`_C2Weights.blocks` of J_ww and its
    inverse), ``N`` the w part of the curvature term on rows ``1..stop-1``, quadratic in
    ``q = J_ww^-1 v`` (the end tangent of the row's previous segment).  ``N`` being
    homogeneous of degree 2, ``N(q) = C(q) q / 2`` with ``C = dN/dq`` (Euler), so one
    kernel call (:meth:`_Curvature.rotation_jacobian`) gives N and F's Jacobian
    ``M + diag(C J_ww^-1)``.
    """

    def __init__(
        self,
        curvature: _Curvature,
        weights: _C2Weights,
        jb: dict[str, FloatArray],
        b: FloatArray,
        stop: int,
    ) -> None:
        self.curvature, self.stop, self.b = curvature, stop, b
        self.weight = 1.0  # of N: < 1 in the continuation of _rotation_velocities
        # Clamped ends: rows "v = given", kept exact (the solves round them by the
        # couplings' eps, which their own rounding scale |v| would not allow).
        self.fixed = [0, b.shape[1] - 1] if weights.clamped else []
        self.jinv = jb["jww_inv"]
        self.blocks = weights.blocks(jb["jww"], self.jinv)
        # Rows over their diagonal weight (about 1/h_{k-1} + 1/h_k): all in velocity units.
        self.row_weight = 1.0 / np.abs(weights.diag)

    @staticmethod
    def _product(blocks: tuple[FloatArray, ...], v: FloatArray) -> FloatArray:
        lower, diag, upper = blocks
        out = _mv(diag, v)
        out[:, 1:] += _mv(lower[..., 1:], v[:, :-1])
        out[:, :-1] += _mv(upper[..., :-1], v[:, 1:])
        return out

    def project(self, v: FloatArray) -> FloatArray:
        """v with the clamped ends' velocities set to the given ones."""
        v[:, self.fixed] = self.b[:, self.fixed]
        return v

    def evaluate(self, v: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Residual F (3, m+1), its rounding scale S (3, m+1) (the magnitudes its terms are
        computed from: :data:`_NEWTON_TOL`) and the Jacobian's diagonal
        addition ``C J_ww^-1`` (3, 3, stop-1), at velocities v (3, m+1)."""
        s = self.stop
        with np.errstate(over="ignore", invalid="ignore"):
            q = _mv(self.jinv, v[:, 1:])
            dn_dq = self.weight * self.curvature.rotation_jacobian(q)[..., : s - 1]
            n_w = 0.5 * _mv(dn_dq, q[:, : s - 1])
            f = self._product(self.blocks, v) - self.b
            f[:, 1:s] += n_w
            scale = self._product(tuple(np.abs(x) for x in self.blocks), np.abs(v))
            scale += np.abs(self.b)
            # N = C q / 2 with q = J^-1 v rounds relative to |C| |J^-1| |v|, not |N|.
            q_size = _mv(np.abs(self.jinv[..., : s - 1]), np.abs(v[:, 1:s]))
            scale[:, 1:s] += 0.5 * _mv(np.abs(dn_dq), q_size)
            jac = _mm(dn_dq, self.jinv[..., : s - 1])
        return f, scale, jac

    def merit(self, f: FloatArray) -> float:
        """``||W F||_2`` (W the fixed row weights; scaled, so no overflow in the squares);
        inf when F is not finite."""
        with np.errstate(over="ignore", invalid="ignore"):
            total = float(_safe_norm((f * self.row_weight).reshape(1, -1))[0])
        return total if np.isfinite(total) else np.inf

    def direction(self, f: FloatArray, jac: FloatArray) -> FloatArray:
        """The Newton direction ``-(M + diag(C J^-1))^-1 F`` (3, m+1)."""
        lower, diag, upper = self.blocks
        full = diag.copy()
        full[..., 1 : self.stop] += jac
        return _tridiagonal_solve(_tridiagonal_factor(lower, full, upper), -f)


def _worst_knot(f: FloatArray, scale: FloatArray) -> tuple[int, float]:
    """The knot whose residual is largest relative to its rounding scale, and that ratio."""
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(np.abs(f) > 0, np.abs(f) / scale, 0.0)
    ratio = np.where(np.isfinite(ratio), ratio, np.inf).max(axis=0)
    k = int(np.argmax(ratio))
    return k, float(ratio[k])


def _no_convergence(
    why: str, advice: str, f: FloatArray, scale: FloatArray, iterations: int
) -> NoReturn:
    k, ratio = _worst_knot(f, scale)
    raise SplineConvergenceError(
        f"the knot velocities did not converge in {iterations} Newton iterations: {why}; "
        f"the largest residual is at knot {k} ({ratio:.3g} relative to the magnitudes it "
        f"is computed from, tolerance {_NEWTON_TOL:.3g}); {advice} between knots "
        f"{max(k - 1, 0)} and {k + 1}, or make the knot spacing more even there",
        iterations=iterations,
        residual=ratio,
        knot=k,
    )


class _Stalled(Exception):
    """Newton's method stopped short (internal: the caller continues or reports)."""

    def __init__(self, why: str, f: FloatArray, scale: FloatArray, iterations: int) -> None:
        super().__init__(why)
        self.why, self.f, self.scale, self.iterations = why, f, scale, iterations


def _newton(
    system: _RotationSystem, v: FloatArray, max_iter: int, tol: float
) -> tuple[FloatArray, int]:
    """Solve ``F(v) = 0`` by Newton's method with a backtracking (Armijo) line search on
    ``||W F||^2`` from the estimate ``v`` (3, m+1); the solution and the iterations used.

    The Newton direction is a descent direction of the merit function wherever the
    Jacobian is nonsingular, so every iteration decreases it; near a solution the full
    step is taken and convergence is quadratic.  Stops when ``|F| <= tol S`` everywhere;
    raises :class:`_Stalled` at the cap, when no step decreases the merit (a critical
    point of it that is not a zero), or when the Jacobian is singular or the iterate is
    not finite.
    """
    v = system.project(v.copy())
    f, scale, jac = system.evaluate(v)
    phi = system.merit(f)
    if not np.isfinite(phi) or not np.isfinite(scale).all():
        k = int(np.argmax(~np.isfinite(f).all(axis=0) | ~np.isfinite(scale).all(axis=0)))
        raise ResultOverflowError(
            f"the c2 fit's acceleration terms overflow float64 at knot {k} (the "
            "velocities there, from the keyframes' motion or the end values, are too large)"
        )
    for iteration in range(max_iter + 1):
        if _worst_knot(f, scale)[1] <= tol:
            return v, iteration
        if iteration == max_iter:
            break
        try:
            step = system.direction(f, jac)
        except SimlieError:
            raise _Stalled("the Newton matrix is singular", f, scale, iteration) from None
        if not np.isfinite(step).all():
            raise _Stalled("the Newton step overflows", f, scale, iteration)
        t = 1.0
        while True:
            trial = system.project(v + t * step)
            f_t, scale_t, jac_t = system.evaluate(trial)
            phi_t = system.merit(f_t)
            if phi_t <= (1 - _ARMIJO * t) * phi:
                break
            t /= 2
            if t < _MIN_STEP:
                raise _Stalled("no step decreases the residual", f, scale, iteration + 1)
        v, f, scale, jac, phi = trial, f_t, scale_t, jac_t, phi_t
    raise _Stalled(f"the cap max_iter={max_iter} was reached", f, scale, max_iter)


#: Continuation in the weight s of the curvature term: first and smallest steps in s, and
#: the looser tolerance of the intermediate solves (only the last one, at s = 1, must be
#: at rounding level).
_CONTINUATION_FIRST, _CONTINUATION_MIN, _CONTINUATION_TOL = 0.25, 2.0**-12, 1e-8
#: Newton iterations of the direct attempt before the continuation takes over (smooth
#: motions converge in 2-5; a stalled attempt creeps along a critical point's valley).
_DIRECT_ITER = 30


def _rotation_velocities(
    system: _RotationSystem, first: FloatArray, max_iter: int
) -> tuple[FloatArray, int]:
    """The rotation velocities and the Newton iterations used (at most ``max_iter``).

    Newton from ``first`` (the solution without N).  If that stalls at a critical point
    of the merit function, a continuation ``M v + s N - b = 0`` from s = 0 (where
    ``first`` is the unique solution, M being block diagonally dominant) to s = 1, each
    step a Newton solve from the last solution, the step in s divided by 4 when one
    stalls: it follows the branch of solutions while its Jacobian stays nonsingular.
    :class:`SplineConvergenceError` when the iterations run out or the step in s falls
    below :data:`_CONTINUATION_MIN` (the branch folds).
    """
    try:
        return _newton(system, first, min(max_iter, _DIRECT_ITER), _NEWTON_TOL)
    except _Stalled as exc:
        used, last = exc.iterations, exc
    s, ds, v = 0.0, _CONTINUATION_FIRST, first
    s_prev, v_prev = 0.0, first
    while used < max_iter and ds >= _CONTINUATION_MIN:
        target = min(1.0, s + ds)
        system.weight = target
        tol = _NEWTON_TOL if target == 1.0 else _CONTINUATION_TOL
        # Secant predictor along the branch (the last two solutions), then Newton.
        guess = v if s == s_prev else v + (target - s) / (s - s_prev) * (v - v_prev)
        try:
            v_new, it = _newton(system, guess, max_iter - used, tol)
        except _Stalled as exc:
            used, last, ds = used + exc.iterations, exc, ds / 4
            continue
        used += it
        s_prev, v_prev = s, v
        s, v, ds = target, v_new, min(2 * ds, 0.5)
        if s == 1.0:
            return v, used
    system.weight = 1.0
    if used >= max_iter:
        why = f"the cap max_iter={max_iter} was reached"
        advice = "raise max_iter, or insert a keyframe"
    else:
        why = f"{last.why} at every step in s"
        advice = "insert a keyframe"
    if s > 0 or used > last.iterations:
        why += " (Newton's method, then a continuation in the curvature term's weight s, "
        why += f"reached s = {s:.4g} of 1)"
    _no_convergence(why, advice, last.f, last.scale, used)


#: Steps of iterative refinement of the u velocities' solve.  The block eliminations do
#: not pivot between blocks; one refinement step in working precision brings the
#: componentwise backward error to rounding level (Skeel, "Iterative refinement implies
#: numerical stability for Gaussian elimination", Math. Comp. 35 (1980)).
_REFINEMENT_STEPS = 2


def _factor_or_fail(blocks: tuple[FloatArray, ...], what: str) -> _Factors:
    try:
        return _tridiagonal_factor(*blocks)
    except SimlieError as exc:
        raise SplineConvergenceError(
            f"the {what} knot velocities' linear system is singular ({exc}); insert "
            "keyframes or make the knot spacing more even"
        ) from None


def _linear_solve(blocks: tuple[FloatArray, ...], rhs: FloatArray, what: str) -> FloatArray:
    """A linear block-tridiagonal solve of the fit, its failures as SplineConvergenceError."""
    try:
        x = _tridiagonal_solve(_tridiagonal_factor(*blocks), rhs)
    except SimlieError as exc:
        raise SplineConvergenceError(
            f"the {what} knot velocities' linear system is singular ({exc}); insert "
            "keyframes or make the knot spacing more even"
        ) from None
    if not np.isfinite(x).all():
        k = int(np.flatnonzero(~np.isfinite(x).all(axis=0))[0])
        raise ResultOverflowError(f"the {what} knot velocities overflow float64 (knot {k})")
    return x


@dataclass(frozen=True)
class _FitTerms:
    """What the c2 fit computed at the relative logs that its check reuses: the
    curvature evaluator (coefficients cached), the diagonal blocks of J_r and J_r^-1
    (:meth:`_Curvature.jacobian_blocks`), and ``L`` (3, 3, m), ``n_0`` (3, m) of
    ``N_u = L q_u + n_0`` at the fitted (w, lam) tangents."""

    curvature: _Curvature
    blocks: dict[str, FloatArray]
    l_mat: FloatArray
    n_0: FloatArray


def _c2_velocities(
    rel: FloatArray, h: FloatArray, bc: str, end_values: FloatArray, max_iter: int
) -> tuple[FloatArray, FloatArray, int, _FitTerms]:
    """Knot body velocities (m+1, 7) making the body acceleration continuous, the end
    tangents ``q_i`` (m, 7) of the pieces, the Newton iterations used and what the fit
    computed that its self-check reuses (:class:`_FitTerms`).

    Piece i is the cubic Hermite ``p_i`` with ``p_i(0) = 0``, ``p_i'(0) = v_i``,
    ``p_i(h_i) = r_i``, ``p_i'(h_i) = q_i = J_i^-1 v_{i+1}`` (so the body velocity is
    continuous).  Body acceleration: ``p_i''(0)`` at the start, ``J_i p_i''(h_i) + N_i`` at
    the end, with ``N_i = (D J_r(r_i)[q_i]) q_i``.  Equating them gives, at interior knot k,
    ``2/h_{k-1} J_{k-1} v_{k-1} + (4/h_{k-1} + 4/h_k) v_k + 2/h_k J_k^-1 v_{k+1}
    = 6 r_{k-1}/h_{k-1}^2 + 6 r_k/h_k^2 - N_{k-1}`` (``J r = r``).

    J_r is block triangular, ``[[J_uu, J_ur], [0, J_ww (+) 1]]``: the w rows involve w
    only, the lam rows lam only; N's w part depends on w' only and its lam part is 0.  So
    the lam velocities solve a linear tridiagonal system, and the w velocities a nonlinear
    system of their own, solved by Newton's method with a line search
    (:func:`_newton_rotation`) from the solution without N.  The u part of N is affine in
    q's u part, ``L q_u + n_0`` with L and n_0 fixed by (w, lam), so the u velocities then
    solve one linear system (3x3 blocks).  The fit never forms the 7x7 J_r: only its
    diagonal blocks and J_ur times the (w, lam) velocities
    (:meth:`_Curvature.jacobian_blocks`, :meth:`_Curvature.jacobian_ur`).
    """
    m = rel.shape[0]
    # The right-hand side rows that carry N_{k-1}: knots 1..m (not the clamped last one).
    stop = m if bc == "clamped" else m + 1
    curvature = _Curvature(rel)
    jb = curvature.jacobian_blocks()
    weights = _C2Weights.of(h, bc)
    rhs0 = weights.rhs(rel, end_values)
    ones = np.ones((1, 1, m))
    # lam: N has no lam part and the lam rows involve lam only, a linear solve.
    vel_lam = _linear_solve(weights.blocks(ones, ones), rhs0[6:7], "scale")
    system = _RotationSystem(curvature, weights, jb, rhs0[3:6], stop)
    first = _linear_solve(system.blocks, rhs0[3:6], "rotation")  # N = 0
    vel_w, iterations = _rotation_velocities(system, first, max_iter)
    del system, first  # its blocks (memory: the fit's peak is in the u solve next)
    if bc == "clamped":  # the given end velocities exactly (the solves round them)
        vel_w[:, [0, -1]] = end_values[:, 3:6].T
        vel_lam[:, [0, -1]] = end_values[:, 6:].T
    vel_r = np.concatenate([vel_w, vel_lam])
    vel_u, tangents, l_mat, n_0 = _c2_translation(rhs0[:3], weights, stop, vel_r, curvature, jb)
    terms = _FitTerms(curvature, jb, l_mat, n_0)
    return np.concatenate([vel_u, vel_r]).T, tangents.T, iterations, terms


def _log_sizes(blocks: FloatArray) -> FloatArray:
    """``ln |det B|^(1/3)`` (n,) of 3x3 blocks (3, 3, n), overflow-free (scaled first)."""
    big = np.abs(blocks).max(axis=(0, 1))
    _, det = _adjugate(blocks / big)
    out: FloatArray = np.log(big) + np.log(np.abs(det)) / 3
    return out


def _balanced_solve(blocks: tuple[FloatArray, ...], rhs: FloatArray, juu: FloatArray) -> FloatArray:
    """The u velocities' block-tridiagonal solve, balanced (the blocks are scaled in
    place): unknown k scaled by c_k and row k by 1/c_k, with ``c_k / c_{k-1} =
    |det J_uu(r_{k-1})|^(1/3)``.

    The couplings are ``J_uu(r_{k-1})`` (lower) and ``J_uu(r_k)^-1`` (upper), whose sizes
    are ``e^{-lam}``-like: a log-scale step of 50 makes them 1e20 and 1e-20, and the u
    velocities follow (the body frame shrinks or grows).  Unbalanced, the elimination's
    rounding, relative to the largest velocities, swamps the small ones (acceleration
    jumps up to 1e-6 relative at steps of 20); balanced, the couplings are near-normal
    blocks of size ~1 and the system is block diagonally dominant as the rotation one.
    """
    lower, diag, upper = blocks
    # Any positive scaling is exact algebra (only the rounding changes); clipped, so
    # that long motions (whose log c_k drifts) keep c_k and v_k / c_k representable.
    log_c = np.concatenate([[0.0], np.cumsum(_log_sizes(juu))])
    c = np.exp(np.clip(log_c - (log_c.max() + log_c.min()) / 2, -300, 300))
    lower *= np.concatenate([[1.0], c[:-1] / c[1:]])  # in place: the caller's blocks
    upper *= np.concatenate([c[1:] / c[:-1], [1.0]])
    scaled = (lower, diag, upper)
    b = rhs / c
    factors = _factor_or_fail(scaled, "translation")
    y = _tridiagonal_solve(factors, b)
    for _ in range(_REFINEMENT_STEPS):  # iterative refinement: see the constant
        if not np.isfinite(y).all():
            break
        y += _tridiagonal_solve(factors, b - _RotationSystem._product(scaled, y))
    with np.errstate(over="ignore"):
        out: FloatArray = y * c
    if not np.isfinite(out).all():
        raise ResultOverflowError("the translation knot velocities overflow float64")
    return out


def _c2_translation(
    rhs0: FloatArray,
    weights: _C2Weights,
    stop: int,
    vel_r: FloatArray,
    curvature: _Curvature,
    jb: dict[str, FloatArray],
) -> tuple[FloatArray, FloatArray, FloatArray, FloatArray]:
    """The u knot velocities (3, m+1) from the (w, lam) ones (4, m+1), the end tangents
    ``q_i = J_i^-1 v_{i+1}`` (7, m) and the ``L`` (3, 3, m), ``n_0`` (3, m) of
    ``N_u = L q_u + n_0``: the u rows of the system of :func:`_c2_velocities`
    with ``N_u = L q_u + n_0`` are linear in the u velocities (3x3 blocks).

    With ``J_i^-1 = [[J_uu^-1, -J_uu^-1 J_ur J_rr^-1], [0, J_rr^-1]]`` (block triangular),
    ``q_r = J_rr^-1 v_r`` and ``q_u = J_uu^-1 (v_u - c)``, ``c = J_ur q_r``; the (w, lam)
    velocities enter the u rows through ``J_ur v_r`` (lower blocks) and ``c`` (upper
    blocks and N); ``stop`` as in :func:`_c2_velocities` (the rows 1..stop-1 carry N)."""
    juu, juu_inv = jb["juu"], jb["juu_inv"]
    q_r = np.concatenate([_mv(jb["jww_inv"], vel_r[:3, 1:]), vel_r[3:, 1:]])
    l_mat, n_0, j_ur_q = curvature.translation_affine(q_r, vel_r[:, 1:])
    j_ur_v = curvature.jacobian_ur(vel_r[:, :-1])
    c = _mv(juu_inv, j_ur_q)
    lower, diag, upper = weights.blocks(juu, juu_inv)
    rhs = rhs0.copy()
    rhs[:, 1:] -= weights.lower * j_ur_v  # (the clamped ends' weights are 0)
    rhs[:, :-1] += weights.upper * c
    # N_{k-1} = L_{k-1} (J_uu^-1 v_u,k - c_{k-1}) + n_0,{k-1} on the rows that carry it.
    diag[..., 1:stop] += _mm(l_mat, juu_inv)[..., : stop - 1]
    rhs[:, 1:stop] -= (n_0 - _mv(l_mat, c))[:, : stop - 1]
    vel_u = _balanced_solve((lower, diag, upper), rhs, juu)
    if weights.clamped:  # the given end velocities exactly (the solve rounds them)
        vel_u[:, [0, -1]] = rhs0[:, [0, -1]]
    q_u = _mv(juu_inv, vel_u[:, 1:]) - c
    return vel_u, np.concatenate([q_u, q_r]), l_mat, n_0


def _scale_and_rotation(keys: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Log-scales ``lam`` (n,), rotation parts ``R = M / alpha`` and their inverses
    (n, 3, 3) of keyframes ``[[alpha R, w], [0, 1]]`` (n, 4, 4), without forming
    ``alpha^3`` (which overflows from ``|lam| > 236``): ``M`` is first divided by its
    largest entry ``s``, so ``lam = ln s + ln det(M / s) / 3``.  The inverses are by
    cofactors (exact inverses, also for keyframes off SIM(3) within the tolerance)."""
    m = keys[:, :3, :3]
    s = np.abs(m).max(axis=(1, 2))  # > 0: the keyframes passed the membership test
    adj, det = _adjugate(_blocks(m / s[:, None, None]))
    cube = np.cbrt(det)
    lam = np.log(s) + np.log(det) / 3
    rot = m / (s * cube)[:, None, None]
    rot_inv = np.moveaxis(adj * cube / det, -1, 0)  # (R)^-1 = adj(M/s) cbrt(det) / det
    return lam, rot, rot_inv


def _relative_transforms(keys: FloatArray) -> FloatArray:
    """``A_i^-1 A_{i+1}`` (m, 4, 4) in log-scale form: scale ``exp(lam_{i+1} - lam_i)``,
    rotation ``R_i^-1 R_{i+1}``, translation ``R_i^-1 (w_{i+1} - w_i) / alpha_i``, so any
    keyframes that :func:`simlie.log` accepts give finite relative transforms unless
    these are not representable (:class:`ResultOverflowError`, naming the pair)."""
    lam, rot, rot_inv = _scale_and_rotation(keys)
    out = np.zeros((keys.shape[0] - 1, 4, 4))
    with np.errstate(over="ignore", invalid="ignore"):
        out[:, :3, :3] = (rot_inv[:-1] @ rot[1:]) * np.exp(np.diff(lam))[:, None, None]
        du = keys[1:, :3, 3] - keys[:-1, :3, 3]
        out[:, :3, 3] = np.einsum("nij,nj->ni", rot_inv[:-1], du) * np.exp(-lam[:-1])[:, None]
    out[:, 3, 3] = 1.0
    bad = ~np.isfinite(out).all(axis=(1, 2))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise ResultOverflowError(
            f"keyframes {i} and {i + 1}: their relative transform A_{i}^-1 A_{i + 1} "
            "overflows float64 (the translation between them over the scale of the first)"
        )
    return out


def _rotation_angles(rel: FloatArray) -> FloatArray:
    """Rotation angles (n,) of matrices ``beta Q`` (n, 3, 3), Q near a rotation, any beta >
    0: atan2 of the skew part's norm and the trace part (accurate near pi)."""
    q = rel / np.abs(rel).max(axis=(1, 2))[:, None, None]
    sk = np.stack([q[:, 2, 1] - q[:, 1, 2], q[:, 0, 2] - q[:, 2, 0], q[:, 1, 0] - q[:, 0, 1]], -1)
    # Q = c (cos I + sin [n] + (1 - cos) n n^T): skew part 2 c sin, trace c (1 + 2 cos).
    c = np.cbrt(np.linalg.det(q))
    angle: FloatArray = np.arctan2(
        np.linalg.norm(sk, axis=-1) / 2, (np.trace(q, axis1=1, axis2=2) - c) / 2
    )
    return angle


def _warn_half_turns(keys: FloatArray, rel: FloatArray | None = None, stacklevel: int = 4) -> None:
    """:class:`HalfTurnWarning` if consecutive keyframes differ by a rotation of pi (to
    rounding): the short way (c2), and the principal log's axis (paper, principal) are
    ambiguous there."""
    if rel is None:
        _, rot, rot_inv = _scale_and_rotation(keys)
        theta = _rotation_angles(rot_inv[:-1] @ rot[1:])
    else:
        theta = np.linalg.norm(rel[:, 3:6], axis=-1)
    half = np.flatnonzero(np.pi - theta <= 8 * _EPS * np.pi)
    if half.size:
        warnings.warn(
            f"keyframes {int(half[0])} and {int(half[0]) + 1} differ by a rotation of "
            "exactly pi: the way between them is ambiguous; following simlie.log's axis",
            HalfTurnWarning,
            stacklevel=stacklevel,  # the caller of SimSpline
        )


#: Samples per pass of the evaluation: the exp kernel makes tens of temporaries of this
#: length, which stay in cache (as :data:`simlie.sim3.CHUNK`).
_CHUNK = 8192


def _compose(b: FloatArray, g: Any) -> tuple[FloatArray, ...]:
    """The 12 entries of ``B G`` from those of B (12, k) and G (12 rows of k): both
    ``[[M, t], [0, 1]]``, so ``B G = [[M_B M_G, M_B t_G + t_B], [0, 1]]``."""
    out = []
    for i in range(3):
        row = b[3 * i : 3 * i + 3]
        for j in range(3):
            out.append(row[0] * g[j] + row[1] * g[3 + j] + row[2] * g[6 + j])
    for i in range(3):
        row = b[3 * i : 3 * i + 3]
        out.append(row[0] * g[9] + row[1] * g[10] + row[2] * g[11] + b[9 + i])
    return tuple(out)


#: The c2 fit's self-check (see :func:`_check_c2_fit`): the keyframe error allowed, and
#: the rounding allowance, in units of eps, on the jumps of velocity and acceleration
#: relative to the magnitudes they are computed from.  The velocity's left limit is
#: ``J_r(r) q`` (7-term sums, the kernel's entries within 4 ulps: 11 eps of ``|J| |q|``)
#: with ``q = J^-1 v`` from the fit (about as much again, of ``|v|`` through ``J J^-1``);
#: the acceleration's is ``J p''(h) + N`` against ``p''(0)``, p'' a 3-term sum, plus the
#: Newton residual (32 eps of its scale, which these magnitudes bound): below 64 eps.
_KEYFRAME_TOL, _JUMP_ULPS = 1e-13, 64


def _check_c2_fit(
    spline: SimSpline,
    keys: FloatArray,
    rel: FloatArray,
    vel: FloatArray,
    q: FloatArray,
    h: FloatArray,
    ends: FloatArray,
    terms: _FitTerms,
) -> None:
    """The c2 fit's check of its own result, O(m): raises SplineConvergenceError unless

    * every keyframe is hit by both one-sided limits within ``_KEYFRAME_TOL`` in the
      measure of :func:`keyframe_errors` (the right limits ``A_i exp(0)`` are A_i
      exactly; the left ones ``A_i exp(P_i(h_i))`` are evaluated as the spline does),
      plus twice the two keyframes' orthogonality defects (keyframes within ``tol`` of
      SIM(3) are fitted through their nearest similarities);
    * the body velocity's left limit at each knot, ``J_r(r_i) q_i`` by the generic
      kernels (not the fit's blocks), equals the right one ``v_{i+1}`` within
      ``_JUMP_ULPS eps (|J|_b |q|_size + |v_{i+1}|)`` componentwise, ``|q|_size`` the
      magnitudes q is computed from (:func:`_tangent_sizes`) and ``|J|_b`` the blocks'
      largest entries (:func:`_block_max`: the kernels are accurate normwise);
    * the body acceleration's left limit ``J_r(r_i) P''(h_i) + N_i``, ``N_i = (D
      J_r(r_i)[q_i]) q_i`` (``curvature_terms`` (m, 7), from the fit's kernels, whose
      coefficients it has computed: the full contraction would double the fit's time),
      equals the right one ``P_{i+1}''(0)`` (the end conditions at the ends) within
      ``_JUMP_ULPS eps`` of the magnitudes both are computed from.
    """
    m = h.size
    left = spline._group(np.arange(m), h)
    err = keyframe_errors(left, keys[1:], keys[:-1])
    # Keyframes off SIM(3) within tol are fitted through their nearest similarities:
    # each limit is off by up to its keyframes' defects (max |R^T R - I|, ~2x a stretch).
    _, rot, _ = _scale_and_rotation(keys)
    defect = np.abs(np.einsum("nji,njk->nik", rot, rot) - np.eye(3)).max(axis=(1, 2))
    allowed = _KEYFRAME_TOL + 2 * (defect[1:] + defect[:-1])
    bad = np.flatnonzero(~(err <= allowed))
    if bad.size:
        k = int(bad[np.argmax(err[bad])]) if np.isfinite(err[bad]).all() else int(bad[0])
        _failed_check(f"keyframe {k + 1} is missed by {err[k]:.3g}", k + 1, float(err[k]))
    # P'' at both ends in the Hermite form of SimSpline._chart (s = 1 and s = 0).
    hh, r_h = h[:, None], rel / h[:, None]
    ddp_h = (-6.0 * r_h + 2.0 * vel[:-1] + 4.0 * q) / hh
    ddp_0 = (6.0 * r_h - 4.0 * vel[:-1] - 2.0 * q) / hh
    del r_h
    n_all, dn_dq = _curvature_terms(terms, q)
    check_a = np.ones(m, dtype=bool)
    if spline.bc == "clamped":
        check_a[-1] = False
        for k, given in ((0, ends[0]), (m, ends[1])):
            if not np.array_equal(vel[k], given):
                _failed_check(f"the clamped velocity at knot {k} is not the one given", k, 1.0)
    for sl in _segment_chunks(m, 1):
        # The generic J_r on the chunk and one segment past it (whose q's magnitudes the
        # right limit at the chunk's last knot needs), never kept beyond the chunk.
        ext = slice(sl.start, min(sl.stop + 1, m))
        jac = _jacobian_entries(rel[ext])
        sliced = _FitTerms(
            terms.curvature,
            {k: b[..., ext] for k, b in terms.blocks.items()},
            terms.l_mat,
            terms.n_0,
        )
        q_size = _tangent_sizes(sliced, jac[:3, 3:], vel[1:][ext])
        # P_i''(0) = (6 r / h - 4 v - 2 q) / h and the magnitudes it comes from.
        hx = h[ext, None]
        mag_0 = (6 * np.abs(rel[ext]) / hx + 4 * np.abs(vel[:-1][ext]) + 2 * q_size) / hx
        if sl.start == 0 and spline.bc != "clamped":  # the first knot's end condition
            _check_jump("acceleration", ddp_0[:1], ends[:1], mag_0[:1] + np.abs(ends[:1]), -1)
        # Right limits at knots sl.start + 1 .. sl.stop: the next piece's P''(0), and at
        # the last knot the end condition.
        right = ddp_0[sl.start + 1 : sl.stop + 1]
        right_scale = mag_0[1:]
        if sl.stop == m:
            right = np.concatenate([right, ends[1:]])
            right_scale = np.concatenate([right_scale, np.abs(ends[1:])])
        n = sl.stop - sl.start
        jac, q_size = jac[..., :n], q_size[:n]
        aj = _block_max(jac)
        v_left = _mv(jac, q[sl].T).T
        v_scale = _mv(aj, q_size.T).T + np.abs(vel[1:][sl])
        _check_jump("velocity", v_left, vel[1:][sl], v_scale, sl.start)
        # N's magnitudes: |dN_w/dq| |q_w|_size / 2 and |L| |q_u|_size + |n_0|.
        n_scale = np.zeros((7, n))
        n_scale[3:6] = 0.5 * _mv(np.abs(dn_dq[..., sl]), q_size[:, 3:6].T)
        n_scale[:3] = _mv(np.abs(terms.l_mat[..., sl]), q_size[:, :3].T) + np.abs(terms.n_0[:, sl])
        a_left = _mv(jac, ddp_h[sl].T).T + n_all[sl]
        hh = h[sl, None]
        magnitude_h = (6 * np.abs(rel[sl]) / hh + 2 * np.abs(vel[:-1][sl]) + 4 * q_size) / hh
        a_scale = (_mv(aj, magnitude_h.T) + n_scale).T
        c = check_a[sl]
        scale = a_scale + right_scale
        _check_jump("acceleration", a_left[c], right[c], scale[c], sl.start)


#: The (u | w | lam) blocks of J_r, whose generated kernels are accurate to a few ulps of
#: each block's largest entry (normwise, as the tests hold them), not of each entry.
_BLOCKS = (slice(0, 3), slice(3, 6), slice(6, 7))


def _block_max(a: FloatArray) -> FloatArray:
    """|a| (k, l, n) with each entry replaced by its (u | w | lam) block's largest one:
    ``_block_max(J) |x|`` bounds the rounding of ``J x`` by a normwise-accurate J."""
    out = np.empty_like(a)
    rows: tuple[slice, ...] = _BLOCKS if a.shape[0] == 7 else (slice(0, a.shape[0]),)
    cols: tuple[slice, ...] = _BLOCKS if a.shape[1] == 7 else (slice(0, a.shape[1]),)
    if a.shape[1] == 4:  # J_ur: the (w | lam) columns
        cols = (slice(0, 3), slice(3, 4))
    for r in rows:
        for c in cols:
            out[r, c] = np.abs(a[r, c]).max(axis=(0, 1))
    return out


def _tangent_sizes(terms: _FitTerms, jac_ur: FloatArray, vel: FloatArray) -> FloatArray:
    """The magnitudes (n, 7) that the end tangents ``q = J^-1 v_{i+1}`` are computed from,
    as :func:`_c2_translation` computes them: ``|J_rr^-1| |v_r|`` for (w, lam) and
    ``|J_uu^-1| (|v_u| + |J_ur| |J_rr^-1| |v_r|)`` for u (``jac_ur`` (3, 4, n) from the
    generic J_r; the inverse blocks (3, 3, n) from the fit, already sliced alike)."""
    v = np.abs(vel).T
    q_r = np.concatenate([_mv(_block_max(terms.blocks["jww_inv"]), v[3:6]), v[6:]])
    c = _mv(_block_max(jac_ur), q_r)
    q_u = _mv(_block_max(terms.blocks["juu_inv"]), v[:3] + c)
    return np.concatenate([q_u, q_r]).T


def _curvature_terms(terms: _FitTerms, q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``N_i = (D J_r(r_i)[q_i]) q_i`` (m, 7) at the fitted end tangents q (m, 7), from
    the fit's evaluator (w part ``C q_w / 2``, u part ``L q_u + n_0``), and ``dN_w/dq_w``
    (3, 3, m)."""
    qt = np.ascontiguousarray(q.T)
    n = np.zeros_like(qt)
    dn_dq = terms.curvature.rotation_jacobian(qt[3:6])
    terms.curvature.release()  # its coefficients: not needed again (memory)
    for name in ("juu", "jww"):  # nor these blocks (the check uses the inverses)
        terms.blocks.pop(name, None)
    n[3:6] = 0.5 * _mv(dn_dq, qt[3:6])
    n[:3] = _mv(terms.l_mat, qt[:3]) + terms.n_0
    return np.ascontiguousarray(n.T), dn_dq


def _check_jump(
    what: str, left: FloatArray, right: FloatArray, scale: FloatArray, start: int
) -> None:
    """Raise unless ``|left - right| <= _JUMP_ULPS eps scale`` componentwise (rows: the
    knots ``start + 1, ...``)."""
    with np.errstate(over="ignore", invalid="ignore"):
        ratio = np.abs(left - right) / (_JUMP_ULPS * _EPS * scale)
    ratio = np.where(left == right, 0.0, ratio)  # 0 / 0 where both are 0
    worst = np.where(np.isfinite(ratio), ratio, np.inf).max(axis=-1, initial=0.0)
    if worst.size and not worst.max() <= 1.0:
        k = int(np.argmax(worst))
        _failed_check(
            f"the body {what} jumps at knot {start + 1 + k} by "
            f"{float(np.abs(left - right)[k].max()):.3g}, {float(worst[k]):.3g} times the "
            f"rounding allowance ({_JUMP_ULPS} eps of the magnitudes it is computed from)",
            start + 1 + k,
            float(worst[k]),
        )


def _failed_check(what: str, knot: int, measure: float) -> NoReturn:
    raise SplineConvergenceError(
        f"the c2 fit failed its own check: {what}; the spline is not returned (please "
        "report this input; method='paper' is an alternative)",
        residual=measure,
        knot=knot,
    )


# ---------------------------------------------------------------------------
# The spline


class SimSpline:
    """Interpolating cubic spline in SIM(3).

    Parameters
    ----------
    keyframes : array_like, shape (m+1, 4, 4)
        Elements ``[[alpha R, w], [0, 1]]`` of SIM(3), ``m >= 1`` (checked as in
        :func:`simlie.log`, within ``tol``).
    times : array_like, shape (m+1,), optional
        Strictly increasing finite knot times; default ``0, 1, ..., m`` (the paper's).
    method : {"c2", "paper", "principal"}
        See :mod:`simlie.interpolate`.  ``"c2"``: C^2 in the group, left-invariant, short
        way between consecutive keyframes.  ``"paper"``: Section VI as published.
        ``"principal"``: principal logs only (eqs. (34)-(38)).
    bc : {"natural", "clamped", "acceleration"}
        End conditions.  ``"natural"``: zero acceleration at ``t_0`` and ``t_m``;
        ``"clamped"``: given velocities; ``"acceleration"``: given accelerations.  For
        ``"c2"`` these are body velocities/accelerations; for ``"paper"`` and
        ``"principal"`` first/second derivatives of the log-space curve, as in the paper.
    end_values : array_like, shape (2, 7), optional
        The velocities or accelerations at ``t_0`` and ``t_m`` (required for
        ``"clamped"``/``"acceleration"``).
    extrapolate : bool
        Outside ``[t_0, t_m]``: ``False`` (default) raises :class:`OutOfRangeError`;
        ``True`` continues the first/last cubic piece in its chart.
    tol : float
        Membership tolerance for the keyframes (as :func:`simlie.log`).
    max_iter : int
        Cap (>= 1) of the ``"c2"`` Newton iterations for the rotation velocities, counted
        over the direct attempt and the continuation (see ``_rotation_velocities``;
        smooth motions take 2-5, hard cases near half-turns with uneven knots up to
        about 200).  Reaching it raises :class:`SplineConvergenceError` naming the knot
        with the largest residual (never a silent stop).

    Attributes
    ----------
    times : ndarray, shape (m+1,)
    keyframes : ndarray, shape (m+1, 4, 4)
    logs : ndarray, shape (m+1, 7) or (m, 7)
        ``"paper"``/``"principal"``: the principal logs ``X_i``.  ``"c2"``: the relative
        logs ``r_i = log(A_i^-1 A_{i+1})``.
    arrival_logs : ndarray, shape (m+1, 7)
        ``"paper"``: ``Y_i``, the log each segment arrives with (``X_i`` off junctions);
        ``"principal"``: ``X_i``; ``"c2"``: the keyframes' principal logs (unused by the
        fit, computed on first access).
    junctions : ndarray of int
        Knots where the paper's method switched subsequence (empty for other methods).
    knot_velocities : ndarray, shape (m+1, 7)
        Body velocities at the knots (``"c2"``: solved for; others: right limits,
        computed on first access).
    iterations : int
        Newton iterations used by ``"c2"`` (0 for the others): each is one evaluation of
        the rotation part of the curvature term and its Jacobian at every segment, one
        block-tridiagonal factorization and solve for the w velocities, and the line
        search's trial evaluations; the lam and u velocities follow from one linear
        solve each.  Before returning, the fit checks its result
        (``_check_c2_fit``): keyframes hit to 1e-13, velocity and acceleration
        continuous to rounding.

    Warns
    -----
    HalfTurnWarning
        Two consecutive keyframes differ by a rotation of exactly pi (to rounding), for
        every method; the axis of :func:`simlie.log` at a half-turn is followed.

    Raises
    ------
    ShapeError, KnotError, NotInGroupError, NonFiniteError, DTypeError
        For bad input (``KnotError`` also for knot spacings outside ``[1e-100, 1e100]``).
    SplineConvergenceError
        ``"c2"``: the knot velocities were not found within ``max_iter``, or the fit
        failed its own check (the message names the knot and what to do).
    ResultOverflowError
        The relative transforms of two keyframes, or the fit's velocities or
        accelerations, are not representable in float64.

    Notes
    -----
    Every method stores, per segment ``i``, a cubic ``P_i(tau)`` (``tau = t - t_i``) and a
    base ``B_i``: ``c(t) = B_i exp(hat(P_i(t - t_i)))`` with ``B_i = I`` for the log-space
    methods and ``B_i = A_i`` for ``"c2"``.  At a knot the right piece is used.  Body
    velocity and acceleration are computed exactly (right Jacobian ``J_r = phi(-ad)`` and
    its Frechet derivative, :func:`right_jacobian`), not by differences.  Fitting is O(m)
    (tridiagonal / block-tridiagonal eliminations; for ``"c2"`` the divided differences of
    the curvature term are computed once per segment and each iteration re-evaluates only
    its contraction); evaluation is vectorized and calls the generated exp kernel in
    cache-sized chunks, composing with the stored bases entry by entry.

    Examples
    --------
    >>> import numpy as np, simlie
    >>> from simlie.interpolate import SimSpline
    >>> xi = np.array([[0, 0, 0, 0, 0, 0, 0], [1, 0, 0, 0, 0, 2.0, 0.3], [2, 1, 0, 0.5, 0, 3.5, 0]])
    >>> keys = simlie.exp(simlie.hat(xi))
    >>> c = SimSpline(keys)
    >>> bool(np.allclose(c([0.0, 1.0, 2.0]), keys, atol=1e-13))
    True
    >>> c(np.zeros((2, 3))).shape, c.velocity(0.5).shape
    ((2, 3, 4, 4), (7,))
    """

    def __init__(
        self,
        keyframes: Any,
        times: Any = None,
        *,
        method: Method = "c2",
        bc: EndCondition = "natural",
        end_values: Any = None,
        extrapolate: bool = False,
        tol: float = DEFAULT_TOL,
        max_iter: int = 500,
    ) -> None:
        if method not in ("c2", "paper", "principal"):
            raise SimlieError(f"method must be 'c2', 'paper' or 'principal', got {method!r}")
        _check_options(tol, max_iter)
        if not isinstance(extrapolate, (bool, np.bool_)):
            # A truthy string or an array would pass or fail later, at evaluation.
            raise SimlieError(f"extrapolate must be True or False, got {extrapolate!r}")
        extrapolate = bool(extrapolate)
        keys = _check_keyframes(keyframes, tol)
        self.times = _check_times(times, keys.shape[0])
        ends = _check_end_values(end_values, bc, method)
        self.keyframes, self.method, self.bc, self.extrapolate = keys, method, bc, extrapolate
        self.junctions = np.zeros(0, dtype=int)
        self.iterations = 0
        self._tol = tol
        self._arrival_logs: FloatArray | None = None
        self._knot_velocities: FloatArray | None = None  # c2: solved for; else when asked
        h = np.diff(self.times)
        if method == "c2":
            self._fit_c2(keys, h, ends, max_iter, tol)
        else:
            _warn_half_turns(keys, stacklevel=3)
            self._fit_log_space(vee(log(keys, tol=tol)), h, ends)
        self._h = h
        self._coef_rows = np.ascontiguousarray(self._coef.reshape(h.size, -1).T)
        self._base_rows = None if self._base is None else self._base_entries(self._base)

    def _fit_log_space(self, logs: FloatArray, h: FloatArray, ends: FloatArray) -> None:
        if self.method == "paper":
            arrival, self.junctions, offsets = choose_logs(logs)
        else:
            arrival, offsets = logs, np.zeros_like(logs)
        self.logs, self._arrival_logs = logs, arrival
        data = logs + offsets  # continuous ("unwrapped") data through Y_j = X_j + jump
        d = de_boor_points(data, self.times, self.bc, ends)
        # Bezier points, not power-form coefficients: the Bernstein form is exactly b_0
        # and b_3 at the segment's ends, where the power form c0 + h (c1 + ...) cancels
        # |c1 h| (end values 1e14 missed the last keyframe by 1e-2).  Segment i starts at
        # X_i: the offset accumulated up to knot i is removed from all four points.
        bez = _bezier_from_de_boor(data, d, self.times)
        bez -= offsets[:-1, None, :]
        self._coef = bez
        self._base: FloatArray | None = None

    @property
    def knot_velocities(self) -> FloatArray:
        """See the class attributes (not ``"c2"``: the right limits, computed when asked)."""
        if self._knot_velocities is None:
            seg = np.arange(self.keyframes.shape[0] - 1)
            self._knot_velocities = np.concatenate(
                [self._jet(seg, np.zeros(seg.size), 1), self._jet(seg[-1:], self._h[-1:], 1)]
            )
        return self._knot_velocities

    @property
    def arrival_logs(self) -> FloatArray:
        """See the class attributes (``"c2"``: the keyframes' logs, computed when asked)."""
        if self._arrival_logs is None:
            self._arrival_logs = vee(log(self.keyframes, tol=self._tol))
        return self._arrival_logs

    def _fit_c2(
        self, keys: FloatArray, h: FloatArray, ends: FloatArray, max_iter: int, tol: float
    ) -> None:
        # The keyframes are in SIM(3) within tol; their relative transforms have up to about
        # twice their defect, so they are not checked against tol again (the log is that
        # of the nearest similarity, as for any element).
        rel = vee(log(_relative_transforms(keys), tol=float(np.finfo(np.float64).max)))
        _warn_half_turns(keys, rel)
        vel, tangents, self.iterations, terms = _c2_velocities(rel, h, self.bc, ends, max_iter)
        self.logs, self._knot_velocities = rel, vel
        # Hermite data per segment (r_i, v_i, q_i): see _chart.
        self._coef = np.stack([rel, vel[:-1], tangents], axis=1)
        self._base = keys[:-1]
        self._h = h
        self._coef_rows = np.ascontiguousarray(self._coef.reshape(h.size, -1).T)
        self._base_rows = self._base_entries(self._base)
        _check_c2_fit(self, keys, rel, vel, tangents, h, ends, terms)

    # -- evaluation -------------------------------------------------------------------

    def _locate(self, t: Any) -> tuple[FloatArray, Any, FloatArray]:
        tt = as_float_array(t, (), "t")
        lo, hi = self.times[0], self.times[-1]
        if not self.extrapolate and ((tt < lo) | (tt > hi)).any():
            raise OutOfRangeError(
                f"t outside [{lo:g}, {hi:g}] (pass extrapolate=True to continue the end pieces)"
            )
        idx = np.clip(np.searchsorted(self.times, tt, side="right") - 1, 0, len(self.times) - 2)
        return tt, idx, tt - self.times[idx]

    def _chart(self, idx: Any, tau: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """P, P', P'' (..., 7) of the segments ``idx`` at local times ``tau``.

        The log-space methods store Bezier points (:func:`_bernstein_jet`).  ``"c2"``
        stores the Hermite data ``(r, v, q)`` and evaluates
        ``P = H01(s) r + h (H10(s) v + H11(s) q)``, ``s = tau / h``, with
        ``H01 = s^2 (3 - 2 s)``, ``H10 = s (1 - s)^2``, ``H11 = -s^2 (1 - s)``: at
        ``s = 1`` (``tau = h``) the factor ``1 - s`` is exactly 0, so ``P(h) = r`` and
        ``P'(h) = q`` exactly, however large v and q are beside r (the power form loses
        ``eps |v| h`` there: log-scale steps of 50 make the u velocities 1e20 times the
        relative translation).
        """
        c = self._coef[idx]
        ta = tau[..., None]
        hh = self._h[idx][..., None]
        if self._base is None:
            return _bernstein_jet(c, ta / hh, hh)
        r, v, q = c[..., 0, :], c[..., 1, :], c[..., 2, :]
        with np.errstate(over="ignore", invalid="ignore"):  # far extrapolation
            s = ta / hh
            t = 1 - s
            p = _hermite_value(r, v, q, s, t, hh)
            dp = 6 * s * t * (r / hh) + t * (1 - 3 * s) * v + s * (3 * s - 2) * q
            ddp = ((6 - 12 * s) * (r / hh) + (6 * s - 4) * v + (6 * s - 2) * q) / hh
        return p, dp, ddp

    @staticmethod
    def _base_entries(base: FloatArray) -> FloatArray:
        """The 12 varying entries (3x3 block row major, then translation) of the bases
        (m, 4, 4), as contiguous rows (12, m)."""
        top = base[:, :3, :].reshape(-1, 12)[:, [0, 1, 2, 4, 5, 6, 8, 9, 10, 3, 7, 11]]
        return np.ascontiguousarray(top.T)

    def _group(self, idx: Any, tau: FloatArray) -> FloatArray:
        """``B_i exp(hat(P_i(tau)))``, shape ``tau.shape + (4, 4)``, in chunks.

        The generated exp kernel is called directly on the chart points (which are finite
        7-vectors by construction, so the checks of :func:`simlie.exp` are not needed on
        the way in); a chunk with a non-finite result goes through :func:`simlie.exp`,
        which raises the error it would have raised.
        """
        flat_idx = np.broadcast_to(idx, tau.shape).reshape(-1)
        flat_tau = tau.reshape(-1)
        out = np.empty((flat_tau.size, 16))
        for start in range(0, flat_tau.size, _CHUNK):
            sl = slice(start, start + _CHUNK)
            out[sl] = self._group_rows(flat_idx[sl], flat_tau[sl]).T
        return out.reshape(*tau.shape, 4, 4)

    def _chart_rows(self, idx: NDArray[np.intp], tau: FloatArray) -> FloatArray:
        """P (7, k) of segments ``idx`` (k,) at ``tau`` (k,), in entry rows (see _chart)."""
        hh = np.take(self._h, idx)
        s = tau / hh
        t = 1 - s
        if self._base is None:
            b = np.take(self._coef_rows, idx, axis=1).reshape(4, 7, -1)
            return _bernstein_value(b[0], b[1], b[2], b[3], s, t)
        c = np.take(self._coef_rows, idx, axis=1).reshape(3, 7, -1)
        return _hermite_value(c[0], c[1], c[2], s, t, hh)

    def _group_rows(self, idx: NDArray[np.intp], tau: FloatArray) -> FloatArray:
        """Entry rows (16, k) of the motion on segments ``idx`` (k,) at ``tau`` (k,)."""
        with np.errstate(over="ignore", invalid="ignore"):  # far extrapolation: see below
            p = self._chart_rows(idx, tau)
            angle = angle_parts(p[3], p[4], p[5])
            u0, u1, u2, w0, w1, w2, lam = p
            top = _kg.sim3_exp(u0, u1, u2, w0, w1, w2, *angle, lam)
        # e^lam underflowing to 0 leaves a finite but singular result: simlie.exp refuses it.
        ok = np.logical_and.reduce([np.isfinite(t) for t in top]) & (lam >= _LOG_UNDER)
        if not ok.all():
            self._refuse_chart(p, idx, tau)
            # simlie.exp raises what it raises for this finite chart point
            # (ResultOverflowError); the kernel alone would return inf, nan or 0.
            exp(hat(p[:, int(np.argmin(ok))]))
        if self._base_rows is not None:
            with np.errstate(over="ignore", invalid="ignore"):
                top = _compose(np.take(self._base_rows, idx, axis=1), top)
            finite = np.logical_and.reduce([np.isfinite(t) for t in top])
            if not finite.all():
                k = int(np.argmin(finite))
                raise ResultOverflowError(
                    f"the spline's value overflows float64 at {self._where(idx[k], tau[k])}"
                )
        out = np.zeros((16, tau.size))
        for k, value in zip((0, 1, 2, 4, 5, 6, 8, 9, 10, 3, 7, 11), top, strict=True):
            out[k] = value
        out[15] = 1.0
        return out

    def _where(self, seg: Any, tau: Any) -> str:
        """'segment i, local time tau', and whether that is an extrapolation."""
        seg, tau = int(seg), float(tau)
        outside = tau < 0 or tau > self._h[seg]
        return f"segment {seg}, local time {tau:g}" + (" (extrapolated)" if outside else "")

    def _refuse_chart(self, p: FloatArray, idx: NDArray[np.intp], tau: FloatArray) -> None:
        """Raise for the first chart point of ``p`` (7, k) whose exp is not a finite
        similarity: ResultOverflowError where the chart itself overflows (far
        extrapolation: the caller's t is finite), else what :func:`simlie.exp` raises."""
        k = int(np.argmin(np.isfinite(p).all(axis=0)))
        if not np.isfinite(p[:, k]).all():
            raise ResultOverflowError(
                f"the spline's chart overflows float64 at {self._where(idx[k], tau[k])}"
            )

    def _jet(self, idx: Any, tau: FloatArray, order: int) -> FloatArray:
        """Body velocity (order 1) or acceleration (order 2), shape ``tau.shape + (7,)``,
        in chunks.  Where it is not finite, the evaluation there raises what it raises
        (:meth:`_group`), else :class:`ResultOverflowError`: never NaN or inf."""
        flat_idx = np.broadcast_to(idx, tau.shape).reshape(-1)
        flat_tau = tau.reshape(-1)
        out = np.empty((flat_tau.size, 7))
        for start in range(0, flat_tau.size, _CHUNK):
            sl = slice(start, start + _CHUNK)
            with np.errstate(over="ignore", invalid="ignore"):
                p, dp, ddp = self._chart(flat_idx[sl], flat_tau[sl])
                part = _jacobian_times(p, dp) if order == 1 else _body_jet(p, dp, ddp)[1]
            bad = ~np.isfinite(part).all(axis=-1)
            if bad.any():
                k = int(np.argmax(bad))
                self._group(flat_idx[sl][k : k + 1], flat_tau[sl][k : k + 1])
                what = "velocity" if order == 1 else "acceleration"
                raise ResultOverflowError(
                    f"the spline's body {what} overflows float64 at segment "
                    f"{int(flat_idx[sl][k])}, local time {float(flat_tau[sl][k]):g}"
                )
            out[sl] = part
        return out.reshape(*tau.shape, 7)

    def _velocity_at(self, idx: Any, tau: FloatArray) -> FloatArray:
        """Body velocities (..., 7) on segments ``idx`` at local times ``tau``."""
        return self._jet(idx, tau, 1)

    def _knot_limits(self) -> tuple[FloatArray, ...]:
        """Value, body velocity and acceleration of the right limits at knots 0..m-1
        (segment i at tau = 0) and of the left limits at knots 1..m (segment i at h_i)."""
        seg = np.arange(self.times.size - 1)
        out = []
        for tau in (np.zeros(seg.size), self._h):
            out += [self._group(seg, tau), self._jet(seg, tau, 1), self._jet(seg, tau, 2)]
        return tuple(out)

    def _one_sided(self, idx: Any, tau: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Value (..., 4, 4), body velocity and acceleration (..., 7) on segment ``idx``."""
        return self._group(idx, tau), self._jet(idx, tau, 1), self._jet(idx, tau, 2)

    def __call__(self, t: Any) -> FloatArray:
        """The motion at ``t``.

        Parameters
        ----------
        t : float or array_like, any shape S

        Returns
        -------
        A : ndarray, shape S + (4, 4)
        """
        _, idx, tau = self._locate(t)
        return self._group(idx, tau)

    def velocity(self, t: Any) -> FloatArray:
        """Body velocity ``vee(c(t)^-1 dc/dt)``, shape ``S + (7,)`` for ``t`` of shape S.

        Raises what evaluating ``c(t)`` raises where that fails, and
        :class:`ResultOverflowError` where only the velocity overflows.
        """
        _, idx, tau = self._locate(t)
        return self._jet(idx, tau, 1)

    def acceleration(self, t: Any) -> FloatArray:
        """Body acceleration ``d/dt vee(c(t)^-1 dc/dt)``, shape ``S + (7,)`` (raises as
        :meth:`velocity`)."""
        _, idx, tau = self._locate(t)
        return self._jet(idx, tau, 2)


# ---------------------------------------------------------------------------
# Diagnostics


@dataclass(frozen=True)
class SplineDiagnostics:
    """What :func:`diagnostics` measures (arrays indexed by knot or segment).

    Attributes
    ----------
    keyframe_error : ndarray, shape (m+1,)
        Over both one-sided limits ``c(t_i^+-)``, the larger of ``||M_c - M_i||_F /
        ||M_i||_F`` (3x3 blocks) and ``|w_c - w_i| / max(|w_i|, |w_j|)`` (translations;
        ``w_j`` that of the keyframe at the piece's other end), as
        ``simlie.interpolate.keyframe_errors`` measures it.
    velocity_jump, acceleration_jump : ndarray, shape (m-1,)
        ``||v(t_k^+) - v(t_k^-)||`` and the same for the body acceleration, at the
        interior knots (absolute, 2-norm of the 7-vector).
    velocity_scale, acceleration_scale : float
        The largest knot velocity/acceleration norm (to read the jumps relatively).
    rotation_length : ndarray, shape (m,)
        Bi-invariant length ``int |omega_body| dt`` of the rotation part per segment
        (metric of eq. (39)).
    length : ndarray, shape (m,)
        ``int ||v_body||_2 dt`` per segment (left-invariant metric, standard inner product on
        the 7-vector; SIM(3) has no bi-invariant metric).
    rotation_stray : ndarray, shape (m,)
        Per segment, the largest rotation angle between ``c(t)`` and the nearer of its two
        end keyframes: how far the path strays (``pi/2`` on a short half-turn).

    Examples
    --------
    >>> import numpy as np, simlie
    >>> keys = simlie.exp(simlie.hat(np.random.default_rng(1).normal(size=(4, 7)) / 2))
    >>> d = simlie.diagnostics(simlie.SimSpline(keys))
    >>> d.velocity_jump.shape, bool(d.keyframe_error.max() < 1e-13)
    ((2,), True)
    >>> bool(d.acceleration_jump.max() < 1e-12 * d.acceleration_scale)
    True
    """

    keyframe_error: FloatArray
    velocity_jump: FloatArray
    acceleration_jump: FloatArray
    velocity_scale: float
    acceleration_scale: float
    rotation_length: FloatArray
    length: FloatArray
    rotation_stray: FloatArray


#: Largest ``nodes`` of :func:`diagnostics` (Gauss-Legendre nodes per segment: the rule
#: is exact for polynomials of degree 2 nodes - 1; finding its nodes costs O(nodes^3)).
MAX_NODES = 100


def _gauss(nodes: int) -> tuple[FloatArray, FloatArray]:
    x, w = np.polynomial.legendre.leggauss(nodes)
    return (x + 1) / 2, w / 2


def _safe_norm(x: FloatArray) -> FloatArray:
    """The 2-norm along the last axis without overflow in the squares (scaled by the max)."""
    big = np.abs(x).max(axis=-1, keepdims=True)
    unit = x / np.where(big > 0, big, 1.0)
    out: FloatArray = big[..., 0] * np.linalg.norm(unit, axis=-1)
    return out


def keyframe_errors(values: FloatArray, keys: FloatArray, other: FloatArray) -> FloatArray:
    """How far one-sided limits ``values`` (n, 4, 4) miss the keyframes ``keys`` (n, 4, 4).

    ``max(||M_c - M_i||_F / ||M_i||_F, |w_c - w_i| / max(|w_i|, |w_j|))`` with ``M`` the
    3x3 blocks, ``w`` the translations and ``w_j`` (from ``other``, (n, 4, 4)) the
    translation of the keyframe at the segment's other end: the limit's translation is
    computed from both (``w_j + M_j t``), so their size is the scale of its rounding.  A
    limit whose two translations are 0 is measured absolutely.
    """
    em = _safe_norm((values[:, :3, :3] - keys[:, :3, :3]).reshape(-1, 9))
    em = em / _safe_norm(keys[:, :3, :3].reshape(-1, 9))
    du = _safe_norm(values[:, :3, 3] - keys[:, :3, 3])
    scale = np.maximum(_safe_norm(keys[:, :3, 3]), _safe_norm(other[:, :3, 3]))
    out: FloatArray = np.maximum(em, du / np.where(scale > 0, scale, 1.0))
    return out


def _segment_chunks(m: int, per_segment: int) -> list[slice]:
    step = max(1, _CHUNK // per_segment)
    return [slice(k, min(k + step, m)) for k in range(0, m, step)]


def diagnostics(spline: SimSpline, *, nodes: int = 16) -> SplineDiagnostics:
    """Measure a spline: keyframe errors, velocity/acceleration jumps, length, stray.

    Parameters
    ----------
    spline : SimSpline
    nodes : int
        Gauss-Legendre nodes per segment for the lengths and the stray maximum (the stray
        is the maximum over the nodes and the segment ends), ``1 <= nodes <= 100``
        (``simlie.interpolate.MAX_NODES``).

    Returns
    -------
    SplineDiagnostics

    Raises
    ------
    SimlieError
        ``nodes`` not an integer in ``[1, 100]``.
    ResultOverflowError
        A value, velocity or acceleration of the spline overflows float64.

    Notes
    -----
    The one-sided limits are the two neighbouring pieces evaluated at the knot, with body
    velocity ``J_r(P) P'`` and acceleration ``J_r(P) P'' + (D J_r(P)[P']) P'`` in closed
    (generated spectral) form; no finite differences.  Accelerations are computed at the
    knots only; the nodes need values and velocities, in chunks of segments (memory
    O(m), not O(m nodes)).

    Examples
    --------
    >>> import numpy as np, simlie
    >>> from simlie.interpolate import SimSpline, diagnostics
    >>> keys = simlie.exp(simlie.hat(np.outer(np.arange(4.0), [1, 0, 0, 0, 0, 1.5, 0.1])))
    >>> d = diagnostics(SimSpline(keys, method="paper"))
    >>> d.velocity_jump.shape, bool(d.keyframe_error.max() < 1e-13)
    ((2,), True)
    """
    if isinstance(nodes, bool) or not isinstance(nodes, (int, np.integer)):
        raise SimlieError(f"nodes must be an integer, got {nodes!r}")
    if not 1 <= nodes <= MAX_NODES:
        raise SimlieError(f"nodes must be in [1, {MAX_NODES}], got {nodes}")
    times, keys = spline.times, spline.keyframes
    m = len(times) - 1
    h = np.diff(times)
    g0, v0, a0, g1, v1, a1 = spline._knot_limits()
    err = np.zeros(m + 1)
    err[:-1] = keyframe_errors(g0, keys[:-1], keys[1:])
    err[1:] = np.maximum(err[1:], keyframe_errors(g1, keys[1:], keys[:-1]))
    vj = _safe_norm(v0[1:] - v1[:-1])
    aj = _safe_norm(a0[1:] - a1[:-1])
    x, w = _gauss(nodes)
    _, _, rot_inv = _scale_and_rotation(keys)
    rot_len, length, stray = np.empty(m), np.empty(m), np.empty(m)
    for sl in _segment_chunks(m, nodes + 2):
        seg = np.arange(m)[sl]
        tau = np.concatenate([np.zeros((seg.size, 1)), h[sl, None] * x, h[sl, None]], axis=1)
        idx = np.broadcast_to(seg[:, None], tau.shape)
        v = spline._velocity_at(idx[:, 1:-1], tau[:, 1:-1])
        rot_len[sl] = h[sl] * (_safe_norm(v[..., 3:6]) @ w)
        length[sl] = h[sl] * (_safe_norm(v) @ w)
        _, rg, _ = _scale_and_rotation(spline._group(idx, tau).reshape(-1, 4, 4))
        rg = rg.reshape(*tau.shape, 3, 3)
        near0 = _rotation_angles((rot_inv[sl, None] @ rg).reshape(-1, 3, 3))
        near1 = _rotation_angles((rot_inv[1:][sl, None] @ rg).reshape(-1, 3, 3))
        stray[sl] = np.minimum(near0, near1).reshape(tau.shape).max(axis=1)
    vs = float(_safe_norm(np.concatenate([v0, v1])).max())
    acs = float(_safe_norm(np.concatenate([a0, a1])).max())
    return SplineDiagnostics(err, vj, aj, vs, acs, rot_len, length, stray)
