"""The parts of an element and the constructor from them (:mod:`simlie.group`'s
conventions: quaternions scalar last, the nearest similarity)."""

from __future__ import annotations

from typing import Any

import numpy as np

from simlie._group_core import _broadcast, _element, _finite, _ldexp, _parts
from simlie._layout import LOG_MAX, LOG_UNDER
from simlie._rotation import rotation_to_quaternion
from simlie._validate import FloatArray, check_tol, float_input, require
from simlie.errors import NotInGroupError, ResultOverflowError, ShapeError
from simlie.sim3 import DEFAULT_TOL, exp, hat

__all__ = ["from_parts", "log_scale", "rotation", "scale", "to_quaternion_xyzw", "translation"]


def rotation(a: Any, *, tol: float = DEFAULT_TOL) -> FloatArray:
    """The rotation ``R`` of the nearest similarity (the polar factor of the block).

    Parameters
    ----------
    a : array_like, shape (..., 4, 4)
        Elements of SIM(3), checked as :func:`simlie.log` checks.
    tol : float
        Membership tolerance, as in :func:`simlie.log`.

    Returns
    -------
    R : ndarray, shape (..., 3, 3)
        Orthogonal with determinant +1 (to rounding).

    Examples
    --------
    >>> import numpy as np, simlie
    >>> a = simlie.from_parts(rotation_vector=[0, 0, np.pi / 2], scale=1e300)
    >>> np.round(simlie.rotation(a), 12) + 0.0
    array([[ 0., -1.,  0.],
           [ 1.,  0.,  0.],
           [ 0.,  0.,  1.]])
    """
    arr, sim = _parts(a, tol)
    return sim.r.reshape(*arr.shape[:-2], 3, 3)


def scale(a: Any, *, tol: float = DEFAULT_TOL) -> FloatArray:
    """The scale ``alpha = tr(R^T M)/3`` of the nearest similarity (no cube root of det).

    Parameters
    ----------
    a : array_like, shape (..., 4, 4)
        Elements of SIM(3), checked as :func:`simlie.log` checks.
    tol : float
        Membership tolerance, as in :func:`simlie.log`.

    Returns
    -------
    alpha : ndarray, shape (...)

    Raises
    ------
    ResultOverflowError
        If ``alpha`` exceeds the largest float (a block whose entries are near it):
        :func:`log_scale` still gives ``ln alpha``.

    Examples
    --------
    >>> import simlie
    >>> float(simlie.scale(simlie.from_parts(log_scale=-700.0)) / 9.859676543759770e-305)
    1.0
    """
    arr, sim = _parts(a, tol)
    return _finite(_ldexp(sim.m, sim.e).reshape(arr.shape[:-2]), 0, "scale(A)")


def log_scale(a: Any, *, tol: float = DEFAULT_TOL) -> FloatArray:
    """The log-scale ``lam = ln alpha`` of the nearest similarity, as :func:`simlie.log`
    computes it (``ln`` of ``m`` by ``log1p`` on double-double traces, plus ``e ln 2``):
    within 4 ulps of ``lam`` plus about ``eps`` absolute, so digits survive near 0.

    Parameters
    ----------
    a : array_like, shape (..., 4, 4)
        Elements of SIM(3), checked as :func:`simlie.log` checks.
    tol : float
        Membership tolerance, as in :func:`simlie.log`.

    Returns
    -------
    lam : ndarray, shape (...)

    Examples
    --------
    >>> import simlie
    >>> float(simlie.log_scale(simlie.from_parts(scale=1 + 2**-52)))  # eps - eps^2/2, a float
    2.2204460492503128e-16
    """
    arr, sim = _parts(a, tol)
    return sim.lam.reshape(arr.shape[:-2])


def translation(a: Any, *, tol: float = DEFAULT_TOL) -> FloatArray:
    """The translation ``t`` (the image of the origin).

    Parameters
    ----------
    a : array_like, shape (..., 4, 4)
        Elements of SIM(3), checked as :func:`simlie.log` checks.
    tol : float
        Membership tolerance, as in :func:`simlie.log`.

    Returns
    -------
    t : ndarray, shape (..., 3)

    Examples
    --------
    >>> import simlie
    >>> simlie.translation(simlie.from_parts(translation=[1e300, -1e-300, 0]))
    array([ 1.e+300, -1.e-300,  0.e+000])
    """
    tol = check_tol(tol)
    return _element(a, "A", tol)[..., :3, 3].copy()


def to_quaternion_xyzw(a: Any, *, tol: float = DEFAULT_TOL) -> FloatArray:
    """The unit quaternion ``(x, y, z, w)`` (scalar last, as SciPy) of :func:`rotation`.

    Parameters
    ----------
    a : array_like, shape (..., 4, 4)
        Elements of SIM(3), checked as :func:`simlie.log` checks.
    tol : float
        Membership tolerance, as in :func:`simlie.log`.

    Returns
    -------
    q : ndarray, shape (..., 4)
        With ``w >= 0``; at a half-turn (``w = 0``) the sign making the largest-magnitude
        component positive (the first on ties), as :func:`simlie.log` chooses its axis.

    Examples
    --------
    >>> import numpy as np, simlie
    >>> q = simlie.to_quaternion_xyzw(simlie.from_parts(rotation_vector=[0, 0, np.pi / 2]))
    >>> np.round(q, 12) + 0.0
    array([0.        , 0.        , 0.70710678, 0.70710678])
    """
    arr, sim = _parts(a, tol)
    r = list(sim.r.reshape(-1, 9).T)
    qw, qx, qy, qz = rotation_to_quaternion(r)
    return np.stack([qx, qy, qz, qw], axis=-1).reshape(*arr.shape[:-2], 4)


def _rotation_input(
    rotation: Any, quaternion_xyzw: Any, rotation_vector: Any, tol: float
) -> FloatArray:
    """The rotation matrices (..., 3, 3) of whichever one of the three forms is given."""
    given = [x is not None for x in (rotation, quaternion_xyzw, rotation_vector)]
    if sum(given) > 1:
        raise ShapeError("give at most one of rotation, quaternion_xyzw and rotation_vector")
    if rotation is not None:
        r = float_input(rotation, (3, 3), "rotation")[0]
        gram = np.swapaxes(r, -1, -2) @ r
        defect = np.abs(gram - np.eye(3)).max(axis=(-2, -1), initial=0.0)
        require(
            defect <= tol,
            NotInGroupError,
            f"rotation{{where}} is not orthogonal: max|R^T R - I| exceeds tol={tol:g}",
        )
        require(
            np.linalg.det(r) > 0,
            NotInGroupError,
            "rotation{where} is a reflection (det R < 0), not a rotation",
        )
        return r
    if quaternion_xyzw is not None:
        return _quaternion_rotation(quaternion_xyzw, tol)
    if rotation_vector is not None:
        w = float_input(rotation_vector, (3,), "rotation_vector")[0]
        xi = np.concatenate([np.zeros_like(w), w, np.zeros_like(w[..., :1])], axis=-1)
        return exp(hat(xi))[..., :3, :3]
    return np.eye(3)


def _quaternion_rotation(quaternion_xyzw: Any, tol: float) -> FloatArray:
    q = float_input(quaternion_xyzw, (4,), "quaternion_xyzw")[0]
    norm2 = np.einsum("...i,...i->...", q, q)
    require(
        np.abs(norm2 - 1) <= tol,
        NotInGroupError,
        f"quaternion_xyzw{{where}} is not a unit quaternion: |q|^2 - 1 exceeds tol={tol:g}",
    )
    x, y, z, w = np.moveaxis(q / np.sqrt(norm2)[..., None], -1, 0)
    rows = [
        [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
        [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
        [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
    ]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def _scale_input(scale: Any, log_scale: Any) -> FloatArray:
    """``alpha`` (...) from ``scale`` or ``log_scale`` (at most one; 1 if neither)."""
    if scale is not None and log_scale is not None:
        raise ShapeError("give at most one of scale and log_scale")
    if scale is not None:
        s = float_input(scale, (), "scale")[0]
        require(s > 0, NotInGroupError, "scale{where} is not positive")
        return s
    if log_scale is not None:
        lam = float_input(log_scale, (), "log_scale")[0]
        require(
            lam <= LOG_MAX,
            ResultOverflowError,
            "log_scale{where} is beyond ln(max float64): e^lam overflows",
        )
        require(
            lam >= LOG_UNDER,
            ResultOverflowError,
            "log_scale{where} is below the float64 range: e^lam underflows to 0",
        )
        return np.exp(lam)
    return np.ones(())


def from_parts(
    *,
    rotation: Any = None,
    quaternion_xyzw: Any = None,
    rotation_vector: Any = None,
    translation: Any = None,
    scale: Any = None,
    log_scale: Any = None,
    tol: float = DEFAULT_TOL,
) -> FloatArray:
    """The element ``[[alpha R, t], [0, 1]]`` from its parts, batches broadcast.

    Parameters
    ----------
    rotation : array_like, shape (..., 3, 3), optional
        A rotation matrix, checked: ``max|R^T R - I| <= tol`` and ``det R > 0``; used as
        given.
    quaternion_xyzw : array_like, shape (..., 4), optional
        A unit quaternion **scalar last** ``(x, y, z, w)`` (SciPy's order; from Eigen's or
        Sophus' ``(w, x, y, z)`` constructor arguments, roll the last axis), checked:
        ``| |q|^2 - 1 | <= tol``; normalised.
    rotation_vector : array_like, shape (..., 3), optional
        ``theta n``: the rotation by ``|w|`` about ``w`` (Rodrigues, angle reduced exactly).
        At most one of the three rotation forms; none gives the identity.
    translation : array_like, shape (..., 3), optional
        ``t``; zero if not given.
    scale : array_like, shape (...), optional
        ``alpha > 0``.
    log_scale : array_like, shape (...), optional
        ``lam = ln alpha`` (at most one of ``scale`` and ``log_scale``; neither gives 1).
    tol : float
        Tolerance of the rotation checks, finite and >= 0.

    Returns
    -------
    A : ndarray, shape (broadcast(...), 4, 4)

    Raises
    ------
    NotInGroupError
        For a rotation that is not orthogonal or a reflection, a quaternion off unit
        length, a scale that is not positive.
    ResultOverflowError
        If ``e^lam`` is not a normal-range float (``lam`` beyond ``ln(max)`` or below
        about ``-745.13``), or ``alpha R`` overflows.
    ShapeError, DTypeError, NonFiniteError
        For malformed input, two forms of one part, batches that do not broadcast.

    Examples
    --------
    >>> import numpy as np, simlie
    >>> a = simlie.from_parts(quaternion_xyzw=[0, 0, np.sin(np.pi / 4), np.cos(np.pi / 4)],
    ...                       translation=[1, 2, 3], scale=2.0)
    >>> np.round(a, 12) + 0.0
    array([[ 0., -2.,  0.,  1.],
           [ 2.,  0.,  0.,  2.],
           [ 0.,  0.,  2.,  3.],
           [ 0.,  0.,  0.,  1.]])
    """
    tol = check_tol(tol)
    r = _rotation_input(rotation, quaternion_xyzw, rotation_vector, tol)
    alpha = _scale_input(scale, log_scale)
    t = np.zeros(3) if translation is None else float_input(translation, (3,), "translation")[0]
    batch = _broadcast("rotation", r.shape[:-2], "scale", alpha.shape)
    batch = _broadcast("the rotation and scale", batch, "translation", t.shape[:-1])
    out = np.zeros((*batch, 4, 4))
    with np.errstate(over="ignore", under="ignore"):
        out[..., :3, :3] = alpha[..., None, None] * r
    out[..., :3, 3] = t
    out[..., 3, 3] = 1.0
    return _finite(out, 2, "from_parts(...)")
