"""SIM(3) as a group: compose, inverse, act, the parts, constructors, Adjoint, geodesic.

Conventions
-----------
An element is ``A = [[alpha*R, t], [0, 0, 0, 1]]`` acting as ``x -> alpha R x + t``
(:mod:`simlie.sim3`); its 7-vector tangent basis is ``xi = (u, w, lam)`` (Sophus' order).
Quaternions are **scalar-last** ``(x, y, z, w)``, as SciPy's ``Rotation.as_quat``, and the
arguments that take or give them say so in their name (``quaternion_xyzw``); Sophus and
Eigen store ``(x, y, z, w)`` too but construct from ``(w, x, y, z)``.

Every input element is checked to be in SIM(3) by the rule of :func:`simlie.log` (bottom
row within ``tol``, orthogonality defect of the 3x3 block within ``tol``, positive
determinant).  :func:`compose` and :func:`act` then use the matrices as given (``a @ b``);
:func:`inverse`, :func:`adjoint` and the parts use the *nearest similarity*
``[[alpha R, t], [0, 1]]`` of :func:`simlie.log` (``R`` the polar factor of the block,
``alpha = tr(R^T M)/3``), which for an exact similarity is the element itself.  The scale
is carried as ``alpha = m 2^e`` (``m`` near 1, ``e`` an integer), as the log does, so
that no ``alpha^2`` or ``alpha^3`` is formed: the inverse is exact in log-scale for every
block the float range holds.

Jacobians
---------
Derived in ``derivations/adjoint.py`` (checks ``adjoint-sim3``, ``adjoint-jacobians``) and
given by :func:`adjoint`.  *Right* perturbations ``f(A exp(xi)) = f(A) exp(J xi)`` to first
order (the convention of Sola et al., "A micro Lie theory"), *left* ones
``f(exp(xi) A) = exp(J xi) f(A)``:

* ``compose(a, b)``: ``adjoint(inverse(b))`` in ``a`` and the identity in ``b`` (right);
  the identity in ``a`` and ``adjoint(a)`` in ``b`` (left);
* ``inverse(a)``: ``-adjoint(a)`` (right), ``-adjoint(inverse(a))`` (left);
* ``act(a, p)`` with ``q = act(a, p)``: ``alpha R [I, -hat3(p), p]`` (3x7, right),
  ``[I, -hat3(q), q]`` (left), and ``alpha R`` in ``p``.

A left Jacobian is ``adjoint(f(A))`` times the right one times ``adjoint(inverse(A))``.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

from simlie._layout import CHUNK, LOG_MAX, LOG_UNDER, entry_runs
from simlie._precise import log_mean_diag
from simlie._rotation import nearest_rotation, polar_iterations, rotation_to_quaternion
from simlie._validate import FloatArray, check_tol, float_input, precision_note, require
from simlie.errors import HalfTurnWarning, NotInGroupError, ResultOverflowError, ShapeError
from simlie.sim3 import DEFAULT_TOL, _member_rows, exp, hat, log, require_in_group, vee

__all__ = [
    "act",
    "adjoint",
    "compose",
    "from_parts",
    "geodesic",
    "inverse",
    "log_scale",
    "rotation",
    "scale",
    "to_quaternion_xyzw",
    "translation",
]

_EPS = float(np.finfo(np.float64).eps)
_LN2 = float(np.log(2.0))


def _element(a: Any, name: str, tol: float) -> FloatArray:
    """``a`` as float64 (..., 4, 4), every element checked to be in SIM(3) as by log."""
    arr, dtype = float_input(a, (4, 4), name)
    try:
        require_in_group(arr, tol, precision_note(dtype, tol, name))
    except NotInGroupError as err:
        # log's messages call the element A; here it has the caller's argument name.
        message = str(err)
        raise NotInGroupError(name + message[1:] if message.startswith("A") else message) from None
    return arr


def _broadcast(name_a: str, a: tuple[int, ...], name_b: str, b: tuple[int, ...]) -> tuple[int, ...]:
    try:
        return np.broadcast_shapes(a, b)
    except ValueError:
        raise ShapeError(f"the batches of {name_a} {a} and {name_b} {b} do not broadcast") from None


def _finite(out: FloatArray, core: int, what: str) -> FloatArray:
    """``out`` (batch + ``core`` trailing dims) after refusing a non-finite element."""
    ok = np.isfinite(out).all(axis=tuple(range(out.ndim - core, out.ndim)))
    require(ok, ResultOverflowError, what + "{where} overflows float64")
    return out


class _Similarity:
    """The nearest similarity of each element: ``R`` (k, 3, 3), ``alpha = m 2^e`` with
    ``m`` (k,) near 1 and ``e`` (k,) integer-valued, and ``lam = ln alpha`` (k,)."""

    __slots__ = ("e", "lam", "m", "r")

    def __init__(self, arr: FloatArray, tol: float) -> None:
        k = int(np.prod(arr.shape[:-2]))
        self.r = np.empty((k, 3, 3))
        self.m, self.e, self.lam = np.empty(k), np.empty(k), np.empty(k)
        for run, rows_e, rows in entry_runs(arr, CHUNK):
            expo, m1, defect, s1 = _member_rows(rows_e, tol, rows, "")
            worst = float(defect.max()) if defect.size else 0.0
            r = nearest_rotation(m1, s1, polar_iterations(worst))
            self.r[run] = np.stack(r, axis=-1).reshape(-1, 3, 3)
            # tr(R^T M1)/3: M1 = M 2^-e has largest entry near 1, so this is near 1 too.
            self.m[run] = sum(ri * mi for ri, mi in zip(r, m1, strict=True)) / 3
            self.e[run] = expo
            self.lam[run] = expo * _LN2 + log_mean_diag(r, m1)


def _parts(a: Any, tol: float) -> tuple[FloatArray, _Similarity]:
    tol = check_tol(tol)
    arr = _element(a, "A", tol)
    return arr, _Similarity(arr, tol)


def _ldexp(x: FloatArray, e: FloatArray) -> FloatArray:
    """``x 2^e`` with one rounding (``e`` integer-valued; overflow gives inf, checked)."""
    with np.errstate(over="ignore"):
        out: FloatArray = np.ldexp(x, e.astype(np.int64))
    return out


def compose(a: Any, b: Any, *, tol: float = DEFAULT_TOL) -> FloatArray:
    """The product ``a @ b`` of SIM(3) elements, batches broadcast.

    Parameters
    ----------
    a, b : array_like, shape (..., 4, 4)
        Elements of SIM(3), each checked as :func:`simlie.log` checks (``tol``).
    tol : float
        Membership tolerance, as in :func:`simlie.log`.

    Returns
    -------
    C : ndarray, shape (broadcast(...), 4, 4)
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
        Elements of SIM(3), checked as :func:`simlie.log` checks.
    tol : float
        Membership tolerance, as in :func:`simlie.log`.

    Returns
    -------
    Ainv : ndarray, shape (..., 4, 4)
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
        Elements of SIM(3), checked as :func:`simlie.log` checks.
    points : array_like, shape (..., 3)
        Points; their batch broadcasts against ``a``'s (a cloud (N, 3) under one
        element (4, 4), or one point per element).
    tol : float
        Membership tolerance, as in :func:`simlie.log`.

    Returns
    -------
    q : ndarray, shape (broadcast(...), 3)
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
    arr = _element(a, "a", tol)
    p = float_input(points, (3,), "points")[0]
    batch = _broadcast("a", arr.shape[:-2], "points", p.shape[:-1])
    with np.errstate(over="ignore", invalid="ignore", under="ignore"):
        out = np.matmul(arr[..., :3, :3], p[..., None])[..., 0] + arr[..., :3, 3]
    return _finite(np.broadcast_to(out, (*batch, 3)).copy(), 1, "act(a, points)")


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


def adjoint(a: Any, *, tol: float = DEFAULT_TOL) -> FloatArray:
    """The 7x7 matrix of ``X -> A X A^-1`` on 7-vectors ``xi = (u, w, lam)``.

    ``hat(adjoint(A) @ xi) == A @ hat(xi) @ inverse(A)``; derived in
    ``derivations/adjoint.py``::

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
    arr, sim = _parts(a, tol)
    batch = arr.shape[:-2]
    t = arr.reshape(-1, 4, 4)[:, :3, 3]
    out = np.zeros((t.shape[0], 7, 7))
    out[:, :3, :3] = _ldexp(sim.r * sim.m[:, None, None], sim.e[:, None, None])
    with np.errstate(over="ignore", invalid="ignore"):
        # hat3(t) R column j = t x R[:, j]
        out[:, :3, 3:6] = np.cross(t[:, :, None], sim.r, axis=1)
    out[:, :3, 6] = -t
    out[:, 3:6, 3:6] = sim.r
    out[:, 6, 6] = 1.0
    return _finite(out.reshape(*batch, 7, 7), 2, "adjoint(A)")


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
