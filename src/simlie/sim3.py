"""SIM(3): exponential and logarithm, hat and vee, the V matrix and its inverse.

Conventions
-----------
An element of sim(3) is the 4x4 matrix ``[[lam*I + hat3(w), u], [0, 0]]`` and its 7-vector
is ``xi = (u0, u1, u2, w0, w1, w2, lam)``: translation part ``u``, rotation vector ``w``
(``hat3(w) @ x == cross(w, x)``), log-scale ``lam``.  This is Sophus' order (upsilon, omega,
sigma).  GTSAM's ``Similarity3`` orders its tangent as ``(w, u, lam)`` and represents the
group element as ``[[R, t], [0, 1/s]]``; pypose's ``Sim3`` uses ``(t, rotation, s)``.
An element of SIM(3) is ``[[alpha*R, w], [0, 1]]`` acting as ``x -> alpha R x + w``.

The formulas are those of Theorem 4.3 of Leonardos, Allen-Blanchette and Gallier, "The
exponential map for the group of similarity transformations", in the spectral form derived
in ``derivations/kernels.py``; the arithmetic is generated into ``simlie._generated.sim3``.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from simlie import backend
from simlie._generated import sim3 as _k
from simlie._layout import (
    BLOCK,
    LOG_MAX,
    LOG_UNDER,
    algebra_rows,
    all_finite,
    entry_rows,
    entry_runs,
    flat,
    group_rows,
)
from simlie._layout import CHUNK as CHUNK  # sim3.CHUNK: the pass length, read per call
from simlie._precise import angle_parts, log_mean_diag, log_scale
from simlie._rotation import (
    nearest_rotation,
    orthogonality_defect,
    polar_iterations,
    rotation_to_quaternion,
)
from simlie._validate import (
    FloatArray,
    Rows,
    as_float_array,
    check_tol,
    float_input,
    precision_note,
    require,
    vector_hint,
)
from simlie.errors import (
    AngleOverflowError,
    NotInAlgebraError,
    NotInGroupError,
    ResultOverflowError,
    ShapeError,
    SingularVError,
)

__all__ = ["DEFAULT_TOL", "exp", "hat", "log", "v_inverse", "v_matrix", "vee"]

#: Default tolerance for membership tests (per block; docs' conventions page).
DEFAULT_TOL = 1e-6


def hat(xi: Any) -> FloatArray:
    """The sim(3) matrix of a 7-vector.

    Parameters
    ----------
    xi : array_like, shape (..., 7)
        ``(u0, u1, u2, w0, w1, w2, lam)``: translation part, rotation vector, log-scale.

    Returns
    -------
    X : ndarray, shape (..., 4, 4)
        ``[[lam*I + hat3(w), u], [0, 0]]``.

    Examples
    --------
    >>> import simlie
    >>> simlie.hat([1, 2, 3, 0, 0, 0.5, 0.1]) + 0.0  # + 0.0 prints -0. as 0.
    array([[ 0.1, -0.5,  0. ,  1. ],
           [ 0.5,  0.1,  0. ,  2. ],
           [ 0. ,  0. ,  0.1,  3. ],
           [ 0. ,  0. ,  0. ,  0. ]])
    """
    v = as_float_array(xi, (7,), "xi")
    out = np.zeros((*v.shape[:-1], 4, 4))
    out[..., :3, :3] = hat3(v[..., 3:6]) + v[..., 6, None, None] * np.eye(3)
    out[..., :3, 3] = v[..., :3]
    return out


def hat3(w: FloatArray) -> FloatArray:
    """The skew matrices (..., 3, 3) of vectors w (..., 3): ``hat3(w) @ x == cross(w, x)``."""
    z = np.zeros(w.shape[:-1])
    w0, w1, w2 = w[..., 0], w[..., 1], w[..., 2]
    rows = [[z, -w2, w1], [w2, z, -w0], [-w1, w0, z]]
    return np.stack([np.stack(r, axis=-1) for r in rows], axis=-2)


def vee(x: Any, *, tol: float = DEFAULT_TOL) -> FloatArray:
    """The 7-vector of a sim(3) matrix (inverse of :func:`hat`).

    Parameters
    ----------
    x : array_like, shape (..., 4, 4)
        Elements of sim(3), checked as in :func:`exp`.
    tol : float
        Membership tolerance, as in :func:`exp`.

    Returns
    -------
    xi : ndarray, shape (..., 7)
        ``(u0, u1, u2, w0, w1, w2, lam)``.  Off the exact algebra, the nearest element's.

    Examples
    --------
    >>> import simlie
    >>> simlie.vee(simlie.hat([1, 2, 3, 0.1, 0.2, 0.3, -1.0]))
    array([ 1. ,  2. ,  3. ,  0.1,  0.2,  0.3, -1. ])
    """
    tol = check_tol(tol)
    arr, dtype = float_input(x, (4, 4), "X")
    batch = arr.shape[:-2]
    parts = _algebra_parts(entry_rows(arr), tol, Rows(batch), precision_note(dtype, tol, "X"))
    return np.stack(parts, axis=-1).reshape(*batch, 7)


def half_sum(a: Any, b: Any) -> Any:
    """``(a + b) / 2`` without overflow: halves first where ``|a| > 1`` or ``|b| > 1``
    (exact there), the sum first elsewhere (exact halving of subnormals)."""
    with np.errstate(over="ignore"):
        small = (a + b) / 2
    big = (np.abs(a) > 1) | (np.abs(b) > 1)
    return np.where(big, a / 2 + b / 2, small)


def _block_size(e: FloatArray) -> FloatArray:
    """max |entry| of the 3x3 block of each matrix of the entry rows ``e`` (16, k)."""
    size: FloatArray = np.abs(e[0])
    for k in BLOCK[1:]:
        size = np.maximum(size, np.abs(e[k]))
    return size


def _algebra_parts(e: FloatArray, tol: float, rows: Rows, note: str) -> tuple[FloatArray, ...]:
    """(u0, u1, u2, w0, w1, w2, lam), 1-D, of the nearest sim(3) element to each matrix of
    the entry rows ``e`` (16, k), after the membership check (docs' conventions page): the
    symmetric traceless part of the 3x3 block and the bottom row within ``tol`` times the
    block's largest entry; the translation column is not compared."""
    d0, d1, d2 = e[0], e[5], e[10]
    # Exact when d0 = d1 = d2 (the mean (d0+d1+d2)/3 is not); entries near the largest
    # float overflow the differences (inf off the algebra, refused unless tol is huge).
    with np.errstate(over="ignore", invalid="ignore"):
        lam = d0 + ((d1 - d0) + (d2 - d0)) / 3
        lam = np.where(np.isfinite(lam), lam, d0 / 3 + d1 / 3 + d2 / 3)
        off = np.abs(d0 - lam)
        for resid in (
            d1 - lam,
            d2 - lam,
            half_sum(e[1], e[4]),
            half_sum(e[2], e[8]),
            half_sum(e[6], e[9]),
        ):
            off = np.maximum(off, np.abs(resid))
    bottom = np.maximum(np.maximum(np.abs(e[12]), np.abs(e[13])), np.abs(e[14]))
    bottom = np.maximum(bottom, np.abs(e[15]))
    with np.errstate(over="ignore"):  # tol * size may overflow to inf: then no bound
        bound = tol * _block_size(e)
    rows.require(
        off <= bound,
        NotInAlgebraError,
        "X{where} is not in sim(3): the 3x3 block is not lam*I + skew (its symmetric "
        f"traceless part exceeds tol={tol:g} times the block's largest entry){note}",
    )
    rows.require(
        bottom <= bound,
        NotInAlgebraError,
        f"X{{where}} is not in sim(3): the bottom row is not zero (beyond tol={tol:g} times "
        f"the 3x3 block's largest entry; the translation column is not compared){note}",
    )
    w = (half_sum(e[9], -e[6]), half_sum(e[2], -e[8]), half_sum(e[4], -e[1]))
    return (e[3], e[7], e[11], *w, lam)


def require_in_algebra(x: FloatArray, tol: float, note: str = "") -> None:
    """Raise as :func:`exp` does if an element of ``x`` (..., 4, 4) is not in sim(3) within
    ``tol``, without computing the exponentials."""
    for _, e, rows in entry_runs(x, CHUNK):
        _algebra_parts(e, tol, rows, note)


def _by_chunks(
    core: Callable[[FloatArray, float, Rows, str], FloatArray],
    arr: FloatArray,
    tol: float,
    note: str,
) -> FloatArray:
    """``core`` (entry rows (16, k) -> result rows (16, k)) over runs of CHUNK elements;
    ``note`` is appended to its membership errors.  ``simlie.sim3.CHUNK`` is read at each
    call (``benchmarks/bench_sim3.py --chunk`` sets it)."""
    out = np.empty((int(np.prod(arr.shape[:-2])), 16))
    for run, e, rows in entry_runs(arr, CHUNK):
        out[run] = core(e, tol, rows, note).T
    return out.reshape(*arr.shape[:-2], 4, 4)


def _require_finite(result: FloatArray, batch: tuple[int, ...], what: str) -> None:
    ok = np.isfinite(result).all(axis=tuple(range(len(batch), result.ndim)))
    require(ok, ResultOverflowError, what + "{where} overflows float64")


def exp(x: Any, *, tol: float = DEFAULT_TOL) -> FloatArray:
    """Exponential map sim(3) -> SIM(3) (Theorem 4.3).

    Parameters
    ----------
    x : array_like, shape (..., 4, 4)
        Elements ``[[lam*I + Omega, u], [0, 0]]`` of sim(3).  A float matrix whose 3x3
        block ``G`` is off ``lam*I + skew`` (its symmetric traceless part) and whose bottom
        row is off zero by at most ``tol * max|G|`` is replaced by its nearest element:
        ``lam`` the mean of the diagonal, ``Omega`` the skew part, bottom row zero.  The
        translation column ``u`` takes no part in the check (docs' conventions page).
    tol : float
        Membership tolerance, finite and >= 0, relative to the largest entry of each
        matrix's 3x3 block.

    Returns
    -------
    A : ndarray, shape (..., 4, 4)
        ``[[e^lam R, V u], [0, 1]]``, within ``4 * 2^-52 ||A||_F + 16 * 2^-1074`` of the
        exact exponential in the Frobenius norm (the absolute term only matters for
        subnormal entries; see the docs' accuracy page).

    Raises
    ------
    NotInAlgebraError
        If an element is not in sim(3) within ``tol``.
    ResultOverflowError
        If ``e^lam`` or ``V u`` overflow float64, or ``e^lam`` underflows to zero;
        :class:`~simlie.AngleOverflowError` (a subclass) if ``|w|`` exceeds the largest float64.
    ShapeError, DTypeError, NonFiniteError
        For malformed input (a 7-vector: the message points to :func:`hat`).
    ParameterError
        For a ``tol`` that is negative or not finite.

    Notes
    -----
    ``R = cos(t) I + (1 - cos t) n n^T + sin(t) [n]`` (Rodrigues (15), unit axis ``n``,
    angle ``t = |w|``, reduced mod 2 pi exactly for every finite ``|w|``:
    ``derivations/angle_reduction.py``) and
    ``V = phi(lam) n n^T + Re phi(z) (I - n n^T) + Im phi(z) [n]``
    with ``phi(z) = (e^z - 1)/z``, ``z = lam + i t``: the paper's (20) in the eigenbasis of
    Prop. 5.1, with series branches for ``|z|`` below the switch radius derived in
    ``derivations/kernel_series.py``.

    Examples
    --------
    >>> import numpy as np, simlie
    >>> A = simlie.exp(simlie.hat([1, 0, 0, 0, 0, np.pi / 2, np.log(2)]))
    >>> np.round(A, 12) + 0.0  # a quarter turn about z, scale 2; V u as mpmath's expm gives
    array([[ 0.        , -2.        ,  0.        ,  0.8305857 ],
           [ 2.        ,  0.        ,  0.        ,  1.00313332],
           [ 0.        ,  0.        ,  2.        ,  0.        ],
           [ 0.        ,  0.        ,  0.        ,  1.        ]])
    """
    tol = check_tol(tol)
    arr, dtype = float_input(x, (4, 4), "X", vector_hint)
    note = precision_note(dtype, tol, "X")
    # The C kernel checks membership by the same per-block rule; on a refusal (or an
    # element it leaves to NumPy) the NumPy path runs and raises the precise error.
    fast = backend.c_exp(arr, tol)  # None unless the C backend is on and accepted all
    return fast if fast is not None else _by_chunks(_exp_rows, arr, tol, note)


def _exp_rows(e: FloatArray, tol: float, rows: Rows, note: str) -> FloatArray:
    """:func:`exp` on entry rows (16, k)."""
    u0, u1, u2, w0, w1, w2, lam = _algebra_parts(e, tol, rows, note)
    rows.require(
        lam <= LOG_MAX, ResultOverflowError, "exp(X){where} overflows float64: e^lam is too large"
    )
    rows.require(
        lam >= LOG_UNDER,
        ResultOverflowError,
        "exp(X){where} is not representable: e^lam underflows to 0",
    )
    angle = angle_parts(w0, w1, w2)
    rows.require(np.isfinite(angle[0]), AngleOverflowError, _ANGLE_OVERFLOW.format("X"))
    with np.errstate(over="ignore", invalid="ignore"):
        top = _k.sim3_exp(u0, u1, u2, w0, w1, w2, *angle, lam)
    rows.require(all_finite(top), ResultOverflowError, "exp(X){where} overflows float64")
    return group_rows(top)


def log(a: Any, *, tol: float = DEFAULT_TOL) -> FloatArray:
    """Principal logarithm SIM(3) -> sim(3) (Theorem 5.2), rotation angle in [0, pi].

    Parameters
    ----------
    a : array_like, shape (..., 4, 4)
        Elements ``[[alpha*R, w], [0, 1]]`` of SIM(3).
    tol : float
        Membership tolerance, finite and >= 0: the bottom row may differ from
        ``(0, 0, 0, 1)`` by ``tol`` (absolute), and the 3x3 block ``M`` may have
        orthogonality defect ``max|M^T M / s^2 - I| <= tol`` (``s^2 = tr(M^T M)/3``, about
        twice the deviation of ``M`` from the nearest ``alpha R`` relative to ``alpha``);
        its determinant must be positive.  The translation column takes no part (docs'
        conventions page).

    Returns
    -------
    X : ndarray, shape (..., 4, 4)
        ``[[lam*I + Omega, u], [0, 0]]`` with ``exp(X)`` the nearest similarity to ``A``,
        within ``4 * 2^-52 ||X||_F + 16 * 2^-1074`` of the exact log of that similarity
        (Frobenius norm), except within ``32 * 2^-52`` of ``theta = pi``, where the axis
        sign is not determined by float64 data (see the docs' accuracy page).

    Raises
    ------
    NotInGroupError
        If an element is not in SIM(3) within ``tol``: a reflection (``det M < 0``), a
        singular block, a shear or non-uniform scaling, or a wrong bottom row.
    ResultOverflowError
        If ``u = V^-1 w`` overflows float64.
    ShapeError, DTypeError, NonFiniteError
        For malformed input.
    ParameterError
        For a ``tol`` that is negative or not finite.

    Notes
    -----
    A float matrix is almost never exactly a similarity.  ``log(A)`` is defined as the
    exact principal logarithm of the *nearest* similarity ``[[s R, w], [0, 1]]``: ``R`` the
    orthogonal polar factor of ``M`` (the rotation nearest to ``M`` in the Frobenius norm),
    ``s = tr(R^T M)/3``, and ``w`` unchanged.  Then ``lam = ln s``, ``Omega`` is the
    principal log of ``R`` (angle ``theta = 2 atan2(|q_v|, q_w)`` from the quaternion, which
    is accurate up to and at ``theta = pi``), and ``u = V^-1 w`` with
    ``V^-1 = psi(lam) n n^T + Re psi(z) (I - n n^T) + Im psi(z) [n]``,
    ``psi(z) = z/(e^z - 1)``, taken at ``lam`` as a double-double (``V^-1`` moves by about
    one relative per unit of ``lam``, so the rounding of ``lam`` to one double would enter
    ``u``; ``derivations/log_scale.py``).  At ``theta = pi`` exactly the axis sign is ambiguous; the
    sign making the largest-magnitude component of the axis positive (the first on ties)
    is taken.  At ``theta = 0`` the rotation part is zero.

    Examples
    --------
    >>> import numpy as np, simlie
    >>> X = simlie.hat([1, 2, 3, 0.1, -0.2, 0.3, 0.5])
    >>> bool(np.allclose(simlie.log(simlie.exp(X)), X, rtol=0, atol=1e-15))
    True
    """
    tol = check_tol(tol)
    arr, dtype = float_input(a, (4, 4), "A")
    # The C kernel checks membership by the same per-block rule (bottom row absolute,
    # orthogonality defect of the scaled block); on a refusal NumPy raises the error.
    fast = backend.c_log(arr, tol)  # None unless the C backend is on and accepted all
    if fast is not None:
        return fast
    note = precision_note(dtype, tol, "A")
    return _by_chunks(_log_rows, arr, tol, note)


def _member_rows(
    e: FloatArray, tol: float, rows: Rows, note: str
) -> tuple[FloatArray, list[FloatArray], FloatArray, FloatArray]:
    """The membership checks of :func:`log` on entry rows (16, k) (raising for the first
    element not in SIM(3)); returns the power-of-two exponent of each 3x3 block's scale,
    the scaled block's 9 entries, its orthogonality defect and its polar scale."""
    bottom = np.maximum(np.maximum(np.abs(e[12]), np.abs(e[13])), np.abs(e[14]))
    bottom = np.maximum(bottom, np.abs(e[15] - 1))
    rows.require(
        (bottom <= tol),
        NotInGroupError,
        f"A{{where}} is not in SIM(3): the bottom row is not (0, 0, 0, 1) (tol={tol:g})" + note,
    )
    m = [e[k] for k in BLOCK]
    size = np.abs(m[0])
    for entry in m[1:]:
        size = np.maximum(size, np.abs(entry))
    rows.require(
        (size > 0),
        NotInGroupError,
        "A{where} is not in SIM(3): its 3x3 block is zero" + note,
    )
    # Scale by a power of two (exact) near 1/size, so that log-scales near 0 stay exact.
    expo = np.rint(np.log2(np.where(size > 0, size, 1.0)))
    # 2^-expo as two factors, each a normal float even for |expo| ~ 1074 (subnormal or
    # huge blocks), built from their exponent bits (ldexp on arrays is ~10x slower); both
    # products are exact except for entries that underflow anyway.
    k = (-expo).astype(np.int64)
    half, rest = (((j + 1023) << 52).view(np.float64) for j in (k // 2, k - k // 2))
    m1 = [(entry * half) * rest for entry in m]
    defect, det, s1 = orthogonality_defect(m1)
    rows.require(
        (det > 0),
        NotInGroupError,
        "A{where} is not in SIM(3): det of the 3x3 block is not positive "
        "(a reflection or a singular block)" + note,
    )
    rows.require(
        (defect <= tol),
        NotInGroupError,
        "A{where} is not in SIM(3): the 3x3 block is not a positive multiple of a rotation "
        f"(orthogonality defect beyond tol={tol:g})" + note,
    )
    return expo, m1, defect, s1


def require_in_group(a: FloatArray, tol: float, note: str = "") -> None:
    """Raise as :func:`log` does if an element of ``a`` (..., 4, 4) is not in SIM(3) within
    ``tol`` (checked first: finite, >= 0), without computing the logs."""
    tol = check_tol(tol)
    for _, e, rows in entry_runs(a, CHUNK):
        _member_rows(e, tol, rows, note)


def log_scale_parts(arr: FloatArray, tol: float) -> tuple[FloatArray, FloatArray]:
    """(hi, lo), shape (...): lam = ln s of each element of ``arr`` (..., 4, 4), float64,
    as the double-double :func:`log` takes (for ``log_branch``, which starts from
    :func:`log`'s result; the membership checks raise as there)."""
    batch = arr.shape[:-2]
    hi, lo = np.empty(int(np.prod(batch))), np.empty(int(np.prod(batch)))
    for run, e, rows in entry_runs(arr, CHUNK):
        expo, m1, defect, s1 = _member_rows(e, tol, rows, "")
        worst = float(defect.max()) if defect.size else 0.0
        r = nearest_rotation(m1, s1, polar_iterations(worst))
        hi[run], lo[run] = log_scale(expo, log_mean_diag(r, m1))
    return hi.reshape(batch), lo.reshape(batch)


def _log_rows(e: FloatArray, tol: float, rows: Rows, note: str) -> FloatArray:
    """:func:`log` on entry rows (16, k)."""
    expo, m1, defect, s1 = _member_rows(e, tol, rows, note)
    # The Newton step count follows from the largest defect actually present (<= tol).
    worst = float(defect.max()) if defect.size else 0.0
    r = nearest_rotation(m1, s1, polar_iterations(worst))
    # lam = ln s, s = tr(R^T M)/3 the scale of the nearest similarity.
    lam, lam_lo = log_scale(expo, log_mean_diag(r, m1))
    qw, qx, qy, qz = rotation_to_quaternion(r)
    with np.errstate(over="ignore", invalid="ignore"):
        parts = _k.sim3_log(qw, qx, qy, qz, lam, lam_lo, e[3], e[7], e[11])
    rows.require(
        all_finite(parts),
        ResultOverflowError,
        "log(A){where} overflows float64 (u = V^-1 w)",
    )
    return algebra_rows(parts)


def _v_args(omega: Any, lam: Any) -> tuple[list[FloatArray], tuple[int, ...]]:
    w = as_float_array(omega, (3,), "omega")
    lm = as_float_array(lam, (), "lam")
    try:
        batch = np.broadcast_shapes(w.shape[:-1], lm.shape)
    except ValueError:
        raise ShapeError(
            f"omega (..., 3) and lam (...) do not broadcast: {w.shape} and {lm.shape}"
        ) from None
    w = np.broadcast_to(w, (*batch, 3))
    lm = np.broadcast_to(lm, batch)
    w0, w1, w2, lm = (flat(p) for p in (*np.moveaxis(w, -1, 0), lm))
    angle = angle_parts(w0, w1, w2)
    finite = np.isfinite(angle[0]).reshape(batch)
    require(finite, AngleOverflowError, _ANGLE_OVERFLOW.format("omega"))
    return [w0, w1, w2, *angle, lm], batch


#: simlie's one limit on the rotation angle: theta must be a finite float64.
_ANGLE_OVERFLOW = (
    "|omega| of {}{{where}} exceeds the largest float64 (theta = |omega| overflows; each "
    "component is finite): beyond simlie's documented range"
)


def v_matrix(omega: Any, lam: Any) -> FloatArray:
    """The matrix V of Theorem 4.3: ``V = int_0^1 e^(lam t) e^(t hat3(omega)) dt``.

    ``exp(hat(u, omega, lam))`` has translation part ``V @ u``.

    Parameters
    ----------
    omega : array_like, shape (..., 3)
        Rotation vectors.
    lam : array_like, shape (...)
        Log-scales; broadcast against ``omega[..., 0]``.

    Returns
    -------
    V : ndarray, shape (..., 3, 3)

    Raises
    ------
    ResultOverflowError
        Where V overflows float64 (``V ~ e^lam / |lam + i theta|``: beyond ``lam`` about
        716.35 at small angles).

    Examples
    --------
    >>> import numpy as np, simlie
    >>> simlie.v_matrix([0.0, 0.0, 0.0], 0.0)
    array([[1., 0., 0.],
           [0., 1., 0.],
           [0., 0., 1.]])
    """
    args, batch = _v_args(omega, lam)
    with np.errstate(over="ignore", invalid="ignore"):
        out = np.stack(_k.sim3_v(*args), axis=-1).reshape(*batch, 3, 3)
    _require_finite(out, batch, "V")
    return out


def v_inverse(omega: Any, lam: Any) -> FloatArray:
    """The inverse of :func:`v_matrix`, in closed form (``derivations/v_inverse.py``).

    Parameters
    ----------
    omega : array_like, shape (..., 3)
        Rotation vectors.
    lam : array_like, shape (...)
        Log-scales; broadcast against ``omega[..., 0]``.

    Returns
    -------
    Vinv : ndarray, shape (..., 3, 3)

    Raises
    ------
    SingularVError
        Where V is singular: ``lam = 0`` and ``|omega|`` a nonzero multiple of ``2 pi``
        (Prop. 5.1) as far as the kernel can tell (the inverse is not finite; at
        ``|omega| = fl(2 pi)`` it is finite, about ``2.6e16``).
    ResultOverflowError
        Where the inverse overflows with ``lam != 0`` (large negative ``lam``).

    Examples
    --------
    >>> import numpy as np, simlie
    >>> w, lam = [0.1, 0.2, 0.3], 0.5
    >>> bool(np.allclose(simlie.v_inverse(w, lam) @ simlie.v_matrix(w, lam), np.eye(3)))
    True
    """
    args, batch = _v_args(omega, lam)
    lm = args[-1].reshape(batch)
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        out = np.stack(_k.sim3_v_inv(*args), axis=-1).reshape(*batch, 3, 3)
    ok = np.isfinite(out.reshape(*batch, 9)).all(axis=-1)
    # V is singular only at lam = 0 (Prop. 5.1); elsewhere a non-finite entry is an
    # overflow (of psi's intermediates at a very negative lam).
    require(
        ok | (lm != 0),
        SingularVError,
        "V{where} is singular (lam = 0, |omega| in 2 pi Z \\ {{0}})",
    )
    require(
        ok,
        ResultOverflowError,
        "V^-1{where} overflows float64 (lam != 0, so V is invertible: Prop. 5.1)",
    )
    return out
