"""The Adjoint of SIM(3) and the geodesic between two elements (:mod:`simlie.group`)."""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from simlie._group_core import _EPS, _broadcast, _element, _finite, adjoint_matrices
from simlie._group_ops import compose, inverse
from simlie._validate import FloatArray, check_tol, float_input
from simlie.errors import HalfTurnWarning
from simlie.sim3 import DEFAULT_TOL, exp, hat, log, vee

__all__ = ["adjoint", "geodesic"]


def adjoint(a: Any, *, tol: float = DEFAULT_TOL) -> FloatArray:
    """The 7x7 matrix of ``X -> A X A^-1`` on 7-vectors ``xi = (u, w, lam)``.

    ``hat(adjoint(A) @ xi) == A @ hat(xi) @ inverse(A)``; derived in
    ``derivations/adjoint.py``, generated from ``derivations/group_jacobians.py``::

        Ad(A) = [[alpha R, hat3(t) R, -t],
                 [0,       R,         0 ],
                 [0,       0,         1 ]]

    Parameters
    ----------
    a : array_like, shape (..., 4, 4)
        Elements of SIM(3), checked as :func:`simlie.log` checks; the nearest similarity
        is used (module notes).
    tol : float
        Membership tolerance, as in :func:`simlie.log`.

    Returns
    -------
    Ad : ndarray, shape (..., 7, 7)

    Raises
    ------
    NotInGroupError
        If an element is not in SIM(3).
    ResultOverflowError
        If ``alpha`` or ``hat3(t) R`` overflow float64.
    ShapeError, DTypeError, NonFiniteError
        For malformed input.

    Examples
    --------
    >>> import numpy as np, simlie
    >>> a = simlie.from_parts(rotation_vector=[0.1, 0.2, 0.3], translation=[1, 2, 3],
    ...                       scale=2.0)
    >>> xi = np.array([0.5, -1.0, 2.0, 0.3, 0.2, 0.1, 0.7])
    >>> lhs = simlie.hat(simlie.adjoint(a) @ xi)
    >>> bool(np.allclose(lhs, a @ simlie.hat(xi) @ simlie.inverse(a), atol=1e-14))
    True
    """
    tol = check_tol(tol)
    arr = _element(a, "A", tol)
    return _finite(adjoint_matrices(arr, tol), 2, "adjoint(A)")


#: The relative rotation angle from pi below which geodesic warns of a half-turn: the
#: rule of the spline's keyframes (8 eps pi, where the float rotation no longer tells
#: the two ways apart).
_HALF_TURN = 8 * _EPS * np.pi
#: The membership tolerance added for the relative element a^-1 b: it is a float product
#: of two checked elements, whose rounding (about 3 u per entry relative to alpha, twice
#: that in the defect, for the inverse and the product) adds a few eps to their defects.
_PRODUCT_SLACK = 32 * _EPS


def geodesic(a: Any, b: Any, t: Any, *, tol: float = DEFAULT_TOL) -> FloatArray:
    """The point ``a exp(t log(a^-1 b))`` of the geodesic from ``a`` (t = 0) to ``b`` (t = 1).

    Parameters
    ----------
    a, b : array_like, shape (..., 4, 4)
        Elements of SIM(3), checked as :func:`simlie.log` checks.
    t : array_like, shape (...)
        Parameters, any real (outside [0, 1] the geodesic is extrapolated); batches of
        ``a``, ``b`` and ``t`` broadcast.
    tol : float
        Membership tolerance, as in :func:`simlie.log` (the relative element ``a^-1 b``
        is checked with ``tol`` plus 32 eps, for its own rounding).

    Returns
    -------
    G : ndarray, shape (broadcast(...), 4, 4)
        ``a`` at ``t = 0`` exactly.  Off the exact group (float blocks within ``tol``) the
        relative element is ``inverse(a) @ b`` (the nearest similarity's inverse) and its
        log that of its nearest similarity, as :func:`simlie.log` defines it.

    Raises
    ------
    NotInGroupError
        If an element of ``a`` or ``b`` is not in SIM(3).
    ResultOverflowError
        If ``a^-1 b``, ``t log(a^-1 b)`` or the result is not representable (a relative
        scale beyond the float range).

    Warns
    -----
    HalfTurnWarning
        If ``a`` and ``b`` differ by a rotation of pi (within ``8 eps pi``): the branch
        rule is the principal log's (rotation angle in [0, pi]), whose axis at a
        half-turn is the one :func:`simlie.log` documents (largest axis component
        positive); the other way round is as short.

    Examples
    --------
    >>> import numpy as np, simlie
    >>> a = simlie.from_parts(translation=[0, 0, 0])
    >>> b = simlie.from_parts(rotation_vector=[0, 0, np.pi / 2], scale=4.0)
    >>> g = simlie.geodesic(a, b, 0.5)
    >>> float(simlie.scale(g)), np.round(simlie.rotation(g)[0, 1], 12)
    (2.0, np.float64(-0.707106781187))
    """
    tol = check_tol(tol)
    aa, bb = _element(a, "a", tol), _element(b, "b", tol)
    tt = float_input(t, (), "t")[0]
    rel = compose(inverse(aa, tol=tol), bb, tol=tol + _PRODUCT_SLACK)
    xi = vee(log(rel, tol=tol + _PRODUCT_SLACK))
    theta = np.linalg.norm(xi[..., 3:6], axis=-1)
    half = np.pi - theta <= _HALF_TURN
    if half.any():
        where = tuple(int(i) for i in np.argwhere(half)[0]) if half.ndim else ()
        warnings.warn(
            f"a and b{' at batch element ' + str(where) if where else ''} differ by a "
            "rotation of pi: the geodesic is ambiguous; following simlie.log's axis",
            HalfTurnWarning,
            stacklevel=2,
        )
    batch = _broadcast("a^-1 b", xi.shape[:-1], "t", tt.shape)
    step = exp(hat(tt[..., None] * np.broadcast_to(xi, (*batch, 7))))
    return compose(aa, step, tol=tol + _PRODUCT_SLACK)
