"""The group operations of :mod:`simlie.group`: compose, inverse, act (conventions there)."""

from __future__ import annotations

from typing import Any

import numpy as np

from simlie._group_core import _broadcast, _element, _finite, _ldexp, _parts
from simlie._group_n import act_n, compose_n, inverse_n, is_sim3
from simlie._validate import FloatArray, check_tol, float_input, require
from simlie.errors import ResultOverflowError
from simlie.sim3 import DEFAULT_TOL

__all__ = ["act", "compose", "inverse"]


def compose(a: Any, b: Any, *, tol: float = DEFAULT_TOL) -> FloatArray:
    """The product ``a @ b`` of SIM(3) (or SIM(n)) elements, batches broadcast.

    Parameters
    ----------
    a, b : array_like, shape (..., 4, 4)
        Elements of SIM(3), each checked as :func:`simlie.log` checks (``tol``); or both
        of SIM(n), shape (..., n+1, n+1) (the same formula, SIM(n)'s membership rule).
    tol : float
        Membership tolerance, as in :func:`simlie.log`.

    Returns
    -------
    C : ndarray, shape (broadcast(...), 4, 4) (n+1, n+1 for SIM(n))
        ``a @ b``, the map ``x -> a(b(x))``.

    Raises
    ------
    NotInGroupError
        If an element of ``a`` or ``b`` is not in SIM(3) (the message names it).
    ResultOverflowError
        If the product overflows float64 or its scale underflows to zero.
    ShapeError, DTypeError, NonFiniteError
        For malformed input or batches that do not broadcast.

    Examples
    --------
    >>> import numpy as np, simlie
    >>> a = simlie.from_parts(rotation_vector=[0, 0, np.pi / 2], translation=[1, 0, 0])
    >>> b = simlie.from_parts(scale=2.0, translation=[0, 0, 3])
    >>> np.round(simlie.compose(a, b), 12) + 0.0
    array([[ 0., -2.,  0.,  1.],
           [ 2.,  0.,  0.,  0.],
           [ 0.,  0.,  2.,  3.],
           [ 0.,  0.,  0.,  1.]])
    """
    tol = check_tol(tol)
    if not (is_sim3(a) and is_sim3(b)):
        return compose_n(a, b, tol)
    aa, bb = _element(a, "a", tol), _element(b, "b", tol)
    batch = _broadcast("a", aa.shape[:-2], "b", bb.shape[:-2])
    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        out: FloatArray = np.matmul(aa, bb)
    out = np.broadcast_to(out, (*batch, 4, 4)).copy()
    _finite(out, 2, "compose(a, b)")
    block = np.abs(out[..., :3, :3]).max(axis=(-2, -1), initial=0.0)
    require(
        block > 0,
        ResultOverflowError,
        "compose(a, b){where} is not representable: its scale underflows to 0",
    )
    return out


def inverse(a: Any, *, tol: float = DEFAULT_TOL) -> FloatArray:
    """The inverse ``[[R^T / alpha, -R^T t / alpha], [0, 1]]``, in closed form.

    Parameters
    ----------
    a : array_like, shape (..., 4, 4)
        Elements of SIM(3), checked as :func:`simlie.log` checks; or of SIM(n), shape
        (..., n+1, n+1), with the nearest similarity of SIM(n)'s log.
    tol : float
        Membership tolerance, as in :func:`simlie.log`.

    Returns
    -------
    Ainv : ndarray, shape (..., 4, 4) (n+1, n+1 for SIM(n))
        The inverse of the nearest similarity (module notes; ``a`` itself if exact).
        ``1/alpha`` is applied as ``2^-e / m`` with one rounding, so it is as accurate as
        a float can be for every ``alpha`` whose inverse is a float.

    Raises
    ------
    NotInGroupError
        If an element is not in SIM(3).
    ResultOverflowError
        If ``1/alpha`` or ``R^T t / alpha`` overflows (a subnormal block, a huge ``t``).
    ShapeError, DTypeError, NonFiniteError
        For malformed input.

    Examples
    --------
    >>> import numpy as np, simlie
    >>> a = simlie.from_parts(rotation_vector=[0.1, 0.2, 0.3], translation=[1, 2, 3],
    ...                       log_scale=600.0)
    >>> bool(np.allclose(simlie.compose(simlie.inverse(a), a), np.eye(4), atol=1e-13))
    True
    >>> float(simlie.log_scale(simlie.inverse(a)))
    -600.0
    """
    if not is_sim3(a):
        return inverse_n(a, check_tol(tol))
    arr, sim = _parts(a, tol)
    batch = arr.shape[:-2]
    rt = np.swapaxes(sim.r, -1, -2)
    t = arr.reshape(-1, 4, 4)[:, :3, 3]
    out = np.zeros((rt.shape[0], 4, 4))
    out[:, :3, :3] = _ldexp(rt / sim.m[:, None, None], -sim.e[:, None, None])
    rtt = np.einsum("kij,kj->ki", rt, t)  # |R^T t| = |t|: no overflow
    out[:, :3, 3] = _ldexp(-rtt / sim.m[:, None], -sim.e[:, None])
    out[:, 3, 3] = 1.0
    return _finite(out.reshape(*batch, 4, 4), 2, "inverse(A)")


def act(a: Any, points: Any, *, tol: float = DEFAULT_TOL) -> FloatArray:
    """The points ``alpha R p + t``: ``a`` applied to ``points``, batches broadcast.

    Parameters
    ----------
    a : array_like, shape (..., 4, 4)
        Elements of SIM(3), checked as :func:`simlie.log` checks; or of SIM(n), shape
        (..., n+1, n+1), with points (..., n).
    points : array_like, shape (..., 3)
        Points; their batch broadcasts against ``a``'s (a cloud (N, 3) under one
        element (4, 4), or one point per element).
    tol : float
        Membership tolerance, as in :func:`simlie.log`.

    Returns
    -------
    q : ndarray, shape (broadcast(...), 3) (n for SIM(n))
        ``(a @ [p, 1])[:3]``.

    Raises
    ------
    NotInGroupError
        If an element of ``a`` is not in SIM(3).
    ResultOverflowError
        If a point's image overflows float64.
    ShapeError, DTypeError, NonFiniteError
        For malformed input or batches that do not broadcast.

    Examples
    --------
    >>> import numpy as np, simlie
    >>> a = simlie.from_parts(rotation_vector=[0, 0, np.pi / 2], scale=2.0,
    ...                       translation=[0, 0, 1])
    >>> np.round(simlie.act(a, [[1, 0, 0], [0, 1, 0]]), 12) + 0.0
    array([[ 0.,  2.,  1.],
           [-2.,  0.,  1.]])
    """
    tol = check_tol(tol)
    if not is_sim3(a):
        return act_n(a, points, tol)
    arr = _element(a, "a", tol)
    p = float_input(points, (3,), "points")[0]
    batch = _broadcast("a", arr.shape[:-2], "points", p.shape[:-1])
    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        out = np.matmul(arr[..., :3, :3], p[..., None])[..., 0] + arr[..., :3, 3]
    return _finite(np.broadcast_to(out, (*batch, 3)).copy(), 1, "act(a, points)")
