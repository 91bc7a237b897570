"""The logarithms of SIM(3) on every branch: rotation angle ``theta + 2 k pi``.

:func:`log_branch` is public as :func:`simlie.simn.log_branch` (and
``simlie.log_branch``); it is defined here to keep :mod:`simlie.simn` to the exp and log
of every n.  Internal module: ``__all__`` is its interface.
"""

from __future__ import annotations

from typing import Any, Literal, overload

import numpy as np

from simlie import sim3
from simlie._generated import sim3 as _k3
from simlie._layout import flat
from simlie._precise import norm3
from simlie._validate import (
    FloatArray,
    as_float_array,
    check_integers,
    check_tol,
    float_input,
    require,
)
from simlie.errors import (
    ResultOverflowError,
    ShapeError,
    SingularVError,
)

__all__ = ["log_branch"]

DEFAULT_TOL = sim3.DEFAULT_TOL


@overload
def log_branch(
    a: Any,
    k: Any,
    *,
    axis: Any = ...,
    tol: float = ...,
    return_condition: Literal[False] = ...,
) -> FloatArray: ...


@overload
def log_branch(
    a: Any, k: Any, *, axis: Any = ..., tol: float = ..., return_condition: Literal[True]
) -> tuple[FloatArray, FloatArray]: ...


def log_branch(
    a: Any,
    k: Any,
    *,
    axis: Any = (0.0, 0.0, 1.0),
    tol: float = DEFAULT_TOL,
    return_condition: bool = False,
) -> FloatArray | tuple[FloatArray, FloatArray]:
    """The logarithm of SIM(3) on branch ``k``: rotation angle ``theta + 2 k pi``.

    Parameters
    ----------
    a : array_like, shape (..., 4, 4)
        Elements of SIM(3), as in :func:`simlie.sim3.log`.
    k : int or array_like of int, shape broadcastable to (...)
        Branch index: Python or NumPy integers in the int64 range (negative allowed);
        ``k = 0`` is the principal log.
    axis : array_like, shape (3,)
        The rotation axis used where the rotation is the identity (``theta = 0``, every
        axis is a valid one for ``k != 0``); normalised.  Default ``e_z``.
    tol : float
        Membership tolerance, finite and >= 0, as in :func:`simlie.sim3.log`.
    return_condition : bool
        Also return the 2-norm condition number of this branch's ``V``.

    Returns
    -------
    X : ndarray, shape (..., 4, 4)
        ``[[lam*I + hat3((theta + 2 k pi) n), u_k], [0, 0]]`` with ``(theta, n)`` the
        principal angle in [0, pi] and axis of :func:`simlie.sim3.log`, and
        ``u_k = V_k^-1 w`` for this branch's ``V_k``; ``exp(X) = A`` (nearest similarity).
    cond : ndarray, shape (...)
        Only with ``return_condition``: ``|V_k|_2 |V_k^-1|_2``.  ``V_k`` is normal, so this
        is ``max/min`` of the moduli of its eigenvalues ``phi(lam)`` (axis) and
        ``phi(lam +- i (theta + 2 k pi))`` (Prop. 5.1).  ``u_k`` carries a relative error of
        about ``cond * 2^-52`` in the directions V_k shrinks; ``cond >= 2^52`` means V_k
        is singular to float64 precision, and raises.

    Raises
    ------
    SingularVError
        Where ``V_k`` is singular: ``lam = 0`` and ``theta + 2 k pi`` in ``2 pi Z \\ {0}``,
        i.e. ``lam = 0``, ``R = I`` and ``k != 0`` (exactly: the principal angle is exactly
        0 and the log-scale exactly 0).  Also wherever ``V_k`` is singular to float64
        precision: ``cond >= 2^52``, whether or not ``u_k`` would be finite.
    ResultOverflowError
        If ``u_k`` overflows with ``cond < 2^52`` (a huge ``w``).
    NotInGroupError, ShapeError, DTypeError, NonFiniteError
        As :func:`simlie.sim3.log`, and for a non-integer ``k`` or a bad ``axis``.
    ParameterError
        For a ``k`` outside the int64 range, or a ``tol`` that is negative or not finite.

    Notes
    -----
    The paper's other candidate, eq. (42), ``B'' = -(2 pi - theta) B' / theta``, is the
    rotation by ``2 pi - theta`` about ``-n``, i.e. ``(theta - 2 pi) n``: branch ``k = -1``.
    In general the rotation vector is ``(theta + 2 k pi) n``; for ``k < 0`` it is the
    rotation by ``|theta + 2 k pi|`` about ``-n``.  At ``theta = pi`` the axis sign follows
    :func:`simlie.sim3.log` (then ``k = -1`` is the principal log with the other sign).

    The translation part uses ``V_k^-1 = psi(lam) n n^T + Re psi_k (I - n n^T) + Im psi_k
    [n]`` with ``psi_k = z_k / (e^(z_0) - 1)``, ``z_k = lam + i (theta + 2 k pi)``: the
    exponential is taken of the principal ``z_0`` (``e^(z_k) = e^(z_0)`` exactly), so the
    rounding of ``theta + 2 k pi`` does not enter the nearly singular factor.

    Examples
    --------
    >>> import numpy as np, simlie
    >>> from simlie import simn
    >>> A = simlie.exp(simlie.hat([1.0, 2.0, 3.0, 0.0, 0.0, 0.5, 0.2]))
    >>> X, cond = simn.log_branch(A, -1, return_condition=True)
    >>> float(X[1, 0]) / (0.5 - 2 * np.pi)  # omega_z = theta - 2 pi
    1.0
    >>> bool(np.allclose(simlie.exp(X), A, rtol=0, atol=1e-14))
    True
    """
    tol = check_tol(tol)
    arr, dtype = float_input(a, (4, 4), "A")
    batch = arr.shape[:-2]
    kk = check_integers(k, batch, "k")
    nvec = _unit_axis(axis)
    # sim3.log sees the input dtype, for the precision note of its membership errors.
    x0 = sim3.log(a if dtype != np.float64 else arr, tol=tol)
    lam, theta, n = _principal_angle_axis(x0, nvec)
    require(
        ~((lam == 0) & (theta == 0) & (kk != 0)),
        SingularVError,
        "V{where} is singular on this branch: lam = 0 and the branch angle 2 k pi, k != 0 "
        "(Prop. 5.1)",
    )
    theta_k = theta + 2 * np.pi * kk
    psi_ax, psi_k = _branch_eigenvalues(arr, tol, lam, theta, theta_k, kk)
    u, cond = _branch_translation(x0, arr[..., :3, 3], n, kk, psi_ax, psi_k)
    _require_regular(u, cond)
    xi = np.concatenate([u, theta_k[..., None] * n, lam[..., None]], axis=-1)
    out = sim3.hat(xi)
    return (out, cond) if return_condition else out


def _unit_axis(axis: Any) -> FloatArray:
    """The fallback rotation axis (3,) of :func:`log_branch`, checked and normalised."""
    nvec = as_float_array(axis, (3,), "axis")
    if nvec.ndim != 1 or not np.any(nvec):
        raise ShapeError(f"axis must be one nonzero 3-vector, got shape {nvec.shape}")
    # Scaled by its largest entry first: the squared norm of (1e308, 1e308, 0) overflows,
    # that of (5e-324, 0, 0) underflows.
    nvec = nvec / np.abs(nvec).max()
    out: FloatArray = nvec / np.linalg.norm(nvec)
    return out


def _principal_angle_axis(
    x0: FloatArray, nvec: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """(lam, theta, n) of principal logs ``x0`` (..., 4, 4): the log-scale, the angle in
    [0, pi] and the unit axis (``nvec`` where theta = 0)."""
    batch = x0.shape[:-2]
    lam = x0[..., 0, 0]
    omega0 = np.stack([x0[..., 2, 1], x0[..., 0, 2], x0[..., 1, 0]], axis=-1)
    # Scaled norm: squares of angles below 1e-154 would underflow in numpy.linalg.norm.
    theta = norm3(*(flat(omega0[..., i]) for i in range(3)))[0].reshape(batch)
    safe = np.where(theta > 0, theta, 1.0)
    n = np.where((theta > 0)[..., None], omega0 / safe[..., None], nvec)
    return lam, theta, n


def _branch_eigenvalues(
    arr: FloatArray,
    tol: float,
    lam: FloatArray,
    theta: FloatArray,
    theta_k: FloatArray,
    kk: Any,
) -> tuple[Any, Any]:
    """(psi(lam), psi_k): the eigenvalues of V_k^-1 on the axis and on the rotation plane,
    corrected for the low part of the exact log-scale."""
    batch = arr.shape[:-2]
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        z0 = lam + 1j * theta
        zk = lam + 1j * theta_k
        # psi_k = z_k / (e^z0 - 1) = psi(z0) z_k / z0: psi(z0) has no overflowing
        # intermediate (e^z0 overflows beyond lam ~ 709.78), and z0 != 0 (refused above).
        psi_0 = _k3.psi(flat(z0)).reshape(batch)
        psi_k = np.where(kk == 0, psi_0, psi_0 * (zk / np.where(z0 != 0, z0, 1)))
        psi_ax = _k3.psi(flat(lam)).reshape(batch)
        # The exact log-scale is lam + lam_lo (sim3.log rounds it): psi(z + lam_lo) =
        # psi(z) (1 + lam_lo g(z)), g = (1 - psi)/z - 1 also for psi_k = z_k/(e^z0 - 1)
        # (derivations/log_scale.py), where |lam| >= LAM_LO_SWITCH.
        hi, lo = sim3.log_scale_parts(arr, tol)
        lam_lo = np.where(np.abs(lam) >= _k3.LAM_LO_SWITCH, (hi - lam) + lo, 0.0)
        big = lam_lo != 0
        safe_lam = np.where(big, lam, 1.0)
        safe_zk = np.where(big, zk, 1.0)
        psi_ax = psi_ax * (1 + lam_lo * ((1 - psi_ax) / safe_lam - 1))
        psi_k = psi_k * (1 + lam_lo * ((1 - psi_k) / safe_zk - 1))
    return psi_ax, psi_k


def _branch_translation(
    x0: FloatArray, w: FloatArray, n: FloatArray, kk: Any, psi_ax: Any, psi_k: Any
) -> tuple[FloatArray, FloatArray]:
    """(u_k, cond): ``V_k^-1 w`` (the principal log's own u where k = 0) and the
    2-norm condition number of V_k, from its eigenvalues' reciprocals."""
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        along = np.einsum("...i,...i->...", n, w)
        u = (
            (psi_ax * along)[..., None] * n
            + psi_k.real[..., None] * (w - along[..., None] * n)
            + psi_k.imag[..., None] * np.cross(n, w)
        )
        u = np.where((kk == 0)[..., None], x0[..., :3, 3], u)
        # The eigenvalues of V_k^-1 (V_k's reciprocals): no e^lam, which overflows.
        eig_plane, eig_axis = np.abs(psi_k), np.abs(psi_ax)
        cond = np.maximum(eig_plane, eig_axis) / np.minimum(eig_plane, eig_axis)
    return u, cond


def _require_regular(u: FloatArray, cond: FloatArray) -> None:
    """Refuse a V_k singular to float64 precision, then a u_k that overflows."""
    # The documented rule: cond >= 2^52 (or not a number) is singular to float64 precision,
    # whether or not u_k happens to be finite; a psi_k that overflows (z_0 tiny) or is 0
    # gives cond = inf or nan and is refused here.
    require(
        cond < 2**52,
        SingularVError,
        "V{where} is singular to float64 precision on this branch (cond_2(V_k) >= 2^52)",
    )
    finite = np.isfinite(u).all(axis=-1)
    require(finite, ResultOverflowError, "log_branch(A){where} overflows float64 (u = V^-1 w)")
