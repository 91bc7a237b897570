"""Converters between simlie's SIM(3) conventions and GTSAM's, pypose's and Sophus'.

simlie (:mod:`simlie.sim3`): element ``A = [[alpha R, t], [0, 1]]`` acting as
``x -> alpha R x + t``; tangent 7-vector ``xi = (u, w, lam)``.

* **GTSAM** ``Similarity3``: stores ``(R, t_g, s)`` with ``matrix() = [[R, t_g], [0, 1/s]]``
  and acts as ``s (R x + t_g)``, so ``s = alpha`` and ``t_g = t / alpha``; its tangent is
  ``(w, u, lam)`` (rotation first): :func:`to_gtsam_tangent` permutes, exactly.
* **pypose** ``Sim3``: eight numbers ``(t, q_x, q_y, q_z, q_w, s)`` (quaternion scalar
  last, ``t`` simlie's translation); its ``sim3`` tangent is simlie's ``xi`` as it is.
* **Sophus** ``Sim3``: ``matrix()`` is simlie's matrix and its tangent
  ``(upsilon, omega, sigma)`` is simlie's ``xi`` as it is; the stored parameters are a
  quaternion of squared norm ``s`` and ``t`` (:func:`to_sophus_parameters`).

The elements go through :func:`simlie.rotation`, :func:`simlie.scale` and
:func:`simlie.from_parts`, so inputs are checked as there (``tol``) and the parts are those
of the nearest similarity.  The tangent permutations are exact; an element's round trip
is exact in ``R`` and ``t`` up to the rounding of ``t / s`` and ``s t`` (one ulp each) and
of the polar factor.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from simlie._group_parts import from_parts, rotation, scale, to_quaternion_xyzw, translation
from simlie._validate import FloatArray, float_input, require
from simlie.errors import NotInGroupError, ResultOverflowError
from simlie.sim3 import DEFAULT_TOL

__all__ = [
    "from_gtsam",
    "from_gtsam_tangent",
    "from_pypose",
    "from_sophus_parameters",
    "to_gtsam",
    "to_gtsam_tangent",
    "to_pypose",
    "to_sophus_parameters",
]

#: simlie's (u, w, lam) <-> GTSAM's (w, u, lam): the permutation is its own inverse.
_GTSAM_ORDER = np.array([3, 4, 5, 0, 1, 2, 6])


def to_gtsam_tangent(xi: Any) -> FloatArray:
    """GTSAM's ``Similarity3`` tangent ``(w, u, lam)`` of simlie's ``xi = (u, w, lam)``.

    Parameters
    ----------
    xi : array_like, shape (..., 7)

    Returns
    -------
    xi_gtsam : ndarray, shape (..., 7)
        The same numbers reordered (no arithmetic).

    Examples
    --------
    >>> from simlie.conventions import to_gtsam_tangent
    >>> to_gtsam_tangent([1.0, 2, 3, 4, 5, 6, 7])
    array([4., 5., 6., 1., 2., 3., 7.])
    """
    arr = float_input(xi, (7,), "xi")[0]
    return arr[..., _GTSAM_ORDER]


def from_gtsam_tangent(xi_gtsam: Any) -> FloatArray:
    """simlie's ``(u, w, lam)`` of GTSAM's tangent ``(w, u, lam)`` (inverse of
    :func:`to_gtsam_tangent`).

    Parameters
    ----------
    xi_gtsam : array_like, shape (..., 7)

    Returns
    -------
    xi : ndarray, shape (..., 7)

    Examples
    --------
    >>> from simlie.conventions import from_gtsam_tangent
    >>> from_gtsam_tangent([4.0, 5, 6, 1, 2, 3, 7])
    array([1., 2., 3., 4., 5., 6., 7.])
    """
    arr = float_input(xi_gtsam, (7,), "xi_gtsam")[0]
    return arr[..., _GTSAM_ORDER]


def to_gtsam(a: Any, *, tol: float = DEFAULT_TOL) -> tuple[FloatArray, FloatArray, FloatArray]:
    """The arguments ``(R, t_g, s)`` of ``gtsam.Similarity3(R, t_g, s)`` for ``A``.

    Parameters
    ----------
    a : array_like, shape (..., 4, 4)
        Elements of SIM(3), checked as :func:`simlie.log` checks.
    tol : float
        Membership tolerance, as in :func:`simlie.log`.

    Returns
    -------
    R : ndarray, shape (..., 3, 3)
        The rotation of the nearest similarity.
    t_g : ndarray, shape (..., 3)
        ``t / alpha``: GTSAM's ``translation()``, not simlie's ``t``.
    s : ndarray, shape (...)
        The scale ``alpha``.

    Raises
    ------
    ResultOverflowError
        Where ``t / alpha`` overflows float64 (a large translation and a tiny scale).

    Examples
    --------
    >>> import numpy as np, simlie
    >>> from simlie.conventions import to_gtsam
    >>> a = simlie.from_parts(translation=[1.0, 2, 3], scale=2.0)
    >>> r, t_g, s = to_gtsam(a)
    >>> t_g, s
    (array([0.5, 1. , 1.5]), array(2.))
    """
    s = scale(a, tol=tol)
    with np.errstate(over="ignore", under="ignore"):
        t_g = translation(a, tol=tol) / s[..., None]
    require(
        np.isfinite(t_g).all(axis=-1),
        ResultOverflowError,
        "to_gtsam(A){where}: t / alpha overflows float64 (GTSAM stores t over the scale)",
    )
    return rotation(a, tol=tol), t_g, s


def from_gtsam(
    rotation: Any, translation: Any, scale: Any, *, tol: float = DEFAULT_TOL
) -> FloatArray:
    """simlie's element of GTSAM's ``Similarity3(R, t_g, s)`` (``rotation().matrix()``,
    ``translation()``, ``scale()``): ``[[s R, s t_g], [0, 1]]``.

    Parameters
    ----------
    rotation : array_like, shape (..., 3, 3)
    translation : array_like, shape (..., 3)
        GTSAM's ``t_g`` (the element acts as ``s (R x + t_g)``).
    scale : array_like, shape (...)
    tol : float
        Tolerance of the rotation check, as in :func:`simlie.from_parts`.

    Returns
    -------
    A : ndarray, shape (broadcast(...), 4, 4)

    Raises
    ------
    NotInGroupError, ResultOverflowError, ShapeError
        As :func:`simlie.from_parts` (``s t_g`` overflowing included).

    Examples
    --------
    >>> import numpy as np
    >>> from simlie.conventions import from_gtsam
    >>> from_gtsam(np.eye(3), [0.5, 1.0, 1.5], 2.0)
    array([[2., 0., 0., 1.],
           [0., 2., 0., 2.],
           [0., 0., 2., 3.],
           [0., 0., 0., 1.]])
    """
    s = float_input(scale, (), "scale")[0]
    t_g = float_input(translation, (3,), "translation")[0]
    with np.errstate(over="ignore", under="ignore"):
        t = s[..., None] * t_g
    return from_parts(rotation=rotation, translation=t, scale=s, tol=tol)


def to_pypose(a: Any, *, tol: float = DEFAULT_TOL) -> FloatArray:
    """pypose's ``Sim3`` data ``(t, q_x, q_y, q_z, q_w, s)`` of ``A``.

    Parameters
    ----------
    a : array_like, shape (..., 4, 4)
        Elements of SIM(3), checked as :func:`simlie.log` checks.
    tol : float
        Membership tolerance, as in :func:`simlie.log`.

    Returns
    -------
    data : ndarray, shape (..., 8)
        ``pypose.Sim3(torch.from_numpy(data))`` is the same similarity.

    Examples
    --------
    >>> import simlie
    >>> from simlie.conventions import to_pypose
    >>> to_pypose(simlie.from_parts(translation=[1.0, 2, 3], scale=2.0))
    array([1., 2., 3., 0., 0., 0., 1., 2.])
    """
    parts = (translation(a, tol=tol), to_quaternion_xyzw(a, tol=tol), scale(a, tol=tol)[..., None])
    return np.concatenate(parts, axis=-1)


def from_pypose(data: Any, *, tol: float = DEFAULT_TOL) -> FloatArray:
    """simlie's element of pypose's ``Sim3`` data ``(t, q_x, q_y, q_z, q_w, s)``.

    Parameters
    ----------
    data : array_like, shape (..., 8)
        ``pypose.Sim3(...).tensor()`` as a NumPy array.
    tol : float
        Tolerance of the unit-quaternion check, as in :func:`simlie.from_parts`.

    Returns
    -------
    A : ndarray, shape (..., 4, 4)

    Examples
    --------
    >>> from simlie.conventions import from_pypose
    >>> from_pypose([1.0, 2, 3, 0, 0, 0, 1, 2])
    array([[2., 0., 0., 1.],
           [0., 2., 0., 2.],
           [0., 0., 2., 3.],
           [0., 0., 0., 1.]])
    """
    arr = float_input(data, (8,), "data")[0]
    return from_parts(
        translation=arr[..., :3], quaternion_xyzw=arr[..., 3:7], scale=arr[..., 7], tol=tol
    )


def to_sophus_parameters(a: Any, *, tol: float = DEFAULT_TOL) -> FloatArray:
    """Sophus' ``Sim3`` parameters ``(q_x, q_y, q_z, q_w, t)``, ``|q|^2 = s`` (``data()``).

    Parameters
    ----------
    a : array_like, shape (..., 4, 4)
        Elements of SIM(3), checked as :func:`simlie.log` checks.
    tol : float
        Membership tolerance, as in :func:`simlie.log`.

    Returns
    -------
    params : ndarray, shape (..., 7)
        The unit quaternion scaled by ``sqrt(s)``, then the translation.

    Examples
    --------
    >>> import simlie
    >>> from simlie.conventions import to_sophus_parameters
    >>> to_sophus_parameters(simlie.from_parts(translation=[1.0, 2, 3], scale=4.0))
    array([0., 0., 0., 2., 1., 2., 3.])
    """
    q = to_quaternion_xyzw(a, tol=tol) * np.sqrt(scale(a, tol=tol))[..., None]
    return np.concatenate((q, translation(a, tol=tol)), axis=-1)


def from_sophus_parameters(params: Any, *, tol: float = DEFAULT_TOL) -> FloatArray:
    """simlie's element of Sophus' ``Sim3`` parameters ``(q_x, q_y, q_z, q_w, t)``.

    Parameters
    ----------
    params : array_like, shape (..., 7)
        A quaternion of squared norm ``s > 0`` (its direction the rotation), then ``t``.
    tol : float
        Tolerance of the unit-quaternion check, as in :func:`simlie.from_parts`.

    Returns
    -------
    A : ndarray, shape (..., 4, 4)

    Raises
    ------
    NotInGroupError
        For a zero quaternion (scale 0), and as :func:`simlie.from_parts`.

    Examples
    --------
    >>> from simlie.conventions import from_sophus_parameters
    >>> from_sophus_parameters([0.0, 0, 0, 2, 1, 2, 3])
    array([[4., 0., 0., 1.],
           [0., 4., 0., 2.],
           [0., 0., 4., 3.],
           [0., 0., 0., 1.]])
    """
    arr = float_input(params, (7,), "params")[0]
    q = arr[..., :4]
    norm = np.linalg.norm(q, axis=-1)
    if not np.all(norm > 0):
        where = np.argwhere(~(norm > 0))[0]
        raise NotInGroupError(f"params{list(where)}: the quaternion is zero (scale |q|^2 = 0)")
    return from_parts(
        quaternion_xyzw=q / norm[..., None], translation=arr[..., 4:], scale=norm * norm, tol=tol
    )
