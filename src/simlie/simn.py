"""SIM(n) for every n >= 1: exp, principal log, the branch logs of SIM(3), invertibility of V.

Conventions
-----------
An element of sim(n) is the ``(n+1, n+1)`` matrix ``X = [[lam*I + Omega, u], [0, 0]]``
(``Omega`` skew, ``u`` in R^n); an element of SIM(n) is ``A = [[alpha*R, w], [0, 1]]``
(``alpha > 0``, ``R`` in SO(n)), acting as ``x -> alpha R x + w``.  By Prop. 4.2 of
Leonardos, Allen-Blanchette and Gallier, ``exp(X) = [[e^lam e^Omega, V u], [0, 1]]`` with
``V = int_0^1 e^(lam t) e^(t Omega) dt``.

How each n is computed
----------------------
* n = 1 and n = 2: the closed forms generated from ``derivations/sim2.py``
  (``V = phi(lam)``; ``V = Re phi(z) I + Im phi(z) J``, ``z = lam + i theta``).
* n = 3: :mod:`simlie.sim3` (Theorem 4.3, spectral form).
* n >= 4: Prop. 4.1/4.2 through the spectral decomposition of ``Omega``.  For ``exp``,
  the Hermitian matrix ``i Omega = U diag(mu) U^H`` (``numpy.linalg.eigh``, batched) gives
  ``e^Omega = U diag(e^(-i mu)) U^H`` and ``V = U diag(phi(lam - i mu)) U^H``: on each
  rotation plane ``V`` is the n = 2 closed form ``phi(lam + i theta_j)``, on the kernel of
  ``Omega`` it is ``phi(lam)``.  Both functions are entire, so eigenvectors mixed inside a
  cluster of (nearly) equal angles do not matter.  For ``log`` the principal branch
  has its cut at the eigenvalue -1 of ``R``, where the conjugate eigenvectors of a
  near-half-turn plane must not be mixed; the real Schur form ``R = Z T Z^T``
  (LAPACK's ``dgees`` through ``scipy.linalg.lapack``, one call per element; orthogonal
  ``Z``, 2x2 rotation blocks and 1x1 blocks +-1) keeps every plane real; the blocks are
  read, and ``Omega`` and ``V^-1 w`` assembled, in array operations over the whole batch.
  NumPy has no real Schur decomposition; ``eigh`` of ``i Omega`` or of
  ``-Omega^2`` either mixes those conjugate eigenvectors (no real log) or squares small
  angles away.  scipy is imported only there (never for n <= 3).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any, Literal, overload

import numpy as np

from simlie import sim3
from simlie._generated import sim2 as _k2
from simlie._generated import sim3 as _k3
from simlie._layout import LOG_MAX, flat
from simlie._precise import log_mean_diag, norm3, two_product, two_sum
from simlie._rotation import MAX_POLAR_STEPS, newton_converged, polar_iterations
from simlie._validate import (
    FloatArray,
    as_array,
    as_float_array,
    check_integers,
    check_tol,
    float_input,
    no_hint,
    precision_note,
    require,
    vector_hint,
)
from simlie.errors import (
    NotInAlgebraError,
    NotInGroupError,
    ResultOverflowError,
    ShapeError,
    SingularVError,
)

__all__ = [
    "DEFAULT_TOL",
    "exp",
    "is_v_invertible",
    "log",
    "log_branch",
    "v_condition",
    "v_eigenvalues",
]

DEFAULT_TOL = sim3.DEFAULT_TOL
_LN2 = math.log(2.0)
_EPS = float(np.finfo(np.float64).eps)


# --- input ------------------------------------------------------------------------------


def _square_input(
    x: Any, name: str, hint: Callable[[tuple[int, ...]], str] = no_hint
) -> tuple[FloatArray, int, np.dtype[Any]]:
    """``x`` as float64 (..., m, m), m >= 2; returns it, n = m - 1 and the input dtype."""
    shape = as_array(x, name).shape
    if len(shape) < 2 or shape[-1] != shape[-2] or shape[-1] < 2:
        raise ShapeError(
            f"{name} must have shape (..., n+1, n+1) with n >= 1, got {shape}{hint(shape)}"
        )
    arr, dtype = float_input(x, tuple(shape[-2:]), name)
    return arr, shape[-1] - 1, dtype


def _sim2_note(n: int, kind: str) -> str:
    """For n = 2: how a 3x3 matrix was read (a rotation of R^3 is often meant)."""
    if n != 2:
        return ""
    if kind == "group":
        return (
            "; a 3x3 matrix is read as an element [[alpha R, w], [0, 1]] of SIM(2) (R a 2x2 "
            "rotation): a rotation R of R^3 goes in as the 4x4 [[R, 0], [0, 1]]"
        )
    return (
        "; a 3x3 matrix is read as an element [[lam I + Omega, u], [0, 0]] of sim(2): a "
        "rotation vector w of R^3 goes in as simlie.hat((0, 0, 0, *w, 0))"
    )


def _algebra_parts(x: FloatArray, n: int, tol: float, note: str) -> tuple[FloatArray, ...]:
    """(lam, Omega, u) of the nearest sim(n) element, after the membership check.

    ``lam`` is the mean of the diagonal (exact when the diagonal entries are equal),
    ``Omega`` the skew part of the n x n block ``G``; the symmetric part minus ``lam I``
    and the bottom row must be within ``tol * max|G|`` (docs' conventions page); the
    translation column is not compared.

    The rule of :mod:`simlie.sim3` too, which applies it to n = 3 on entry rows, a pass at
    a time; one function for both would change this one's rounding (NumPy's pairwise sums
    over the diagonal) or slow that pass, so each layout keeps its own.
    """
    g = x[..., :n, :n]
    gt = np.swapaxes(g, -1, -2)
    d = np.diagonal(g, axis1=-2, axis2=-1)
    # Entries near the largest float overflow the differences: inf off the algebra.
    with np.errstate(over="ignore", invalid="ignore"):
        lam = d[..., 0] + (d[..., 1:] - d[..., :1]).sum(axis=-1) / n
        lam = np.where(np.isfinite(lam), lam, (d / n).sum(axis=-1))
        sym = sim3.half_sum(g, gt) - lam[..., None, None] * np.eye(n)
    with np.errstate(over="ignore"):  # tol * size may overflow to inf: then no bound
        bound = tol * np.abs(g).max(axis=(-2, -1))
    require(
        np.abs(sym).max(axis=(-2, -1)) <= bound,
        NotInAlgebraError,
        f"X{{where}} is not in sim({n}): the {n}x{n} block is not lam*I + skew (its "
        f"symmetric part minus lam*I exceeds tol={tol:g} times the block's largest entry)" + note,
    )
    require(
        np.abs(x[..., n, :]).max(axis=-1) <= bound,
        NotInAlgebraError,
        f"X{{where}} is not in sim({n}): the bottom row is not zero (beyond tol={tol:g} "
        f"times the {n}x{n} block's largest entry; the translation column is not compared)" + note,
    )
    omega = sim3.half_sum(g, -gt)
    return lam, omega, x[..., :n, n]


# --- exp --------------------------------------------------------------------------------


def _exp_spectral(lam: FloatArray, omega: FloatArray, u: FloatArray) -> tuple[Any, Any]:
    """(e^Omega, V u) for n >= 4 from ``i Omega = U diag(mu) U^H`` (Prop. 4.1/4.2)."""
    mu, vecs = np.linalg.eigh(1j * omega)
    vh = np.conj(np.swapaxes(vecs, -1, -2))
    rot = np.real((vecs * np.exp(-1j * mu)[..., None, :]) @ vh)
    # The eigenvalues of V: phi at the eigenvalues lam - i mu of Gamma = lam I + Omega.
    eig_v = _k3.phi(flat(lam[..., None] - 1j * mu)).reshape(mu.shape)
    # u scaled by a power of two first, so that no partial sum overflows.
    _, e = np.frexp(np.where(np.abs(u).max(axis=-1) > 0, np.abs(u).max(axis=-1), 1.0))
    us = np.ldexp(u, -e[..., None])
    coords = np.einsum("...ij,...j->...i", vh, us)
    vu = np.real(np.einsum("...ij,...j->...i", vecs, eig_v * coords))
    return rot, np.ldexp(vu, e[..., None])


def exp(x: Any, *, tol: float = DEFAULT_TOL) -> FloatArray:
    """Exponential map sim(n) -> SIM(n), any n >= 1 (Prop. 4.1/4.2).

    Parameters
    ----------
    x : array_like, shape (..., n+1, n+1)
        Elements ``[[lam*I + Omega, u], [0, 0]]`` of sim(n), ``n >= 1``.  A float matrix
        whose n x n block ``G`` is off the algebra by at most ``tol * max|G|`` (symmetric
        part of ``G`` minus ``lam I``, bottom row) is replaced by its nearest element
        (``lam`` the mean of the diagonal, ``Omega`` the skew part); the translation
        column takes no part in the check (docs' conventions page).
    tol : float
        Membership tolerance, finite and >= 0, relative to the largest entry of each
        matrix's n x n block.

    Returns
    -------
    A : ndarray, shape (..., n+1, n+1)
        ``[[e^lam e^Omega, V u], [0, 1]]``.

    Raises
    ------
    NotInAlgebraError
        If an element is not in sim(n) within ``tol``.
    ResultOverflowError
        If ``e^lam`` or ``V u`` overflow float64, or ``e^lam`` underflows to 0.
    ShapeError, DTypeError, NonFiniteError
        For malformed input (not square, smaller than 2x2, complex, NaN, ragged, a
        7-vector: the message points to :func:`simlie.hat`).
    ParameterError
        For a ``tol`` that is negative or not finite.

    Notes
    -----
    n = 3 is :func:`simlie.sim3.exp`; n = 1, 2 use the generated closed forms of
    ``derivations/sim2.py``; n >= 4 the spectral form described in the module docstring
    (accuracy: see ``tests/test_simn.py``; a few units of ``2^-52`` times
    ``max(1, |Omega|_2)``, since the computed angles carry an absolute error of about
    ``2^-52 |Omega|_2``).

    Examples
    --------
    >>> import numpy as np
    >>> from simlie import simn
    >>> X = np.zeros((3, 3)); X[0, 1], X[1, 0] = -np.pi / 2, np.pi / 2; X[0, 2] = 1.0
    >>> np.round(simn.exp(X), 12) + 0.0  # SIM(2): a quarter turn, V u = phi(i pi/2) u
    array([[ 0.        , -1.        ,  0.63661977],
           [ 1.        ,  0.        ,  0.63661977],
           [ 0.        ,  0.        ,  1.        ]])
    """
    tol = check_tol(tol)
    arr, n, dtype = _square_input(x, "X", vector_hint)
    if n == 3:
        return sim3.exp(x if dtype != np.float64 else arr, tol=tol)
    batch = arr.shape[:-2]
    note = precision_note(dtype, tol, "X") + _sim2_note(n, "algebra")
    lam, omega, u = _algebra_parts(arr, n, tol, note)
    require(
        lam <= LOG_MAX, ResultOverflowError, "exp(X){where} overflows float64: e^lam is too large"
    )
    out = np.zeros(arr.shape)
    out[..., n, n] = 1.0
    with np.errstate(over="ignore", invalid="ignore"):
        if n == 1:
            a, t = _k2.sim1_exp(flat(u[..., 0]), flat(lam))
            out[..., 0, 0] = a.reshape(batch)
            out[..., 0, 1] = t.reshape(batch)
        elif n == 2:
            top = _k2.sim2_exp(flat(u[..., 0]), flat(u[..., 1]), flat(omega[..., 1, 0]), flat(lam))
            out[..., :2, :2] = np.stack(top[:4], axis=-1).reshape(*batch, 2, 2)
            out[..., :2, 2] = np.stack(top[4:], axis=-1).reshape(*batch, 2)
        else:
            rot, vu = _exp_spectral(lam, omega, u)
            out[..., :n, :n] = np.exp(lam)[..., None, None] * rot
            out[..., :n, n] = vu
    ok = np.isfinite(out).all(axis=(-2, -1))
    require(ok, ResultOverflowError, "exp(X){where} overflows float64")
    nonzero = (out[..., :n, :n] != 0).any(axis=(-2, -1))
    require(nonzero, ResultOverflowError, "exp(X){where} is not representable: e^lam underflows")
    return out


# --- log --------------------------------------------------------------------------------


def _group_block(arr: FloatArray, n: int, tol: float, note: str) -> tuple[FloatArray, FloatArray]:
    """(M / 2^e, e): the n x n block scaled by a power of two near 1/max|M|, after the
    bottom-row, reflection and orthogonality checks of :func:`log` (``note`` appended to
    their messages)."""
    bottom = np.abs(arr[..., n, :] - np.eye(n + 1)[n]).max(axis=-1)
    require(
        bottom <= tol,
        NotInGroupError,
        f"A{{where}} is not in SIM({n}): the bottom row is not (0, ..., 0, 1) (tol={tol:g})" + note,
    )
    m = arr[..., :n, :n]
    size = np.abs(m).max(axis=(-2, -1))
    require(
        size > 0,
        NotInGroupError,
        f"A{{where}} is not in SIM({n}): its {n}x{n} block is zero" + note,
    )
    e = np.rint(np.log2(np.where(size > 0, size, 1.0)))
    m1 = np.ldexp(m, -e.astype(int)[..., None, None])
    det = np.linalg.det(m1) if n > 1 else m1[..., 0, 0]
    require(
        det > 0,
        NotInGroupError,
        f"A{{where}} is not in SIM({n}): det of the {n}x{n} block is not positive "
        "(a reflection or a singular block)" + note,
    )
    gram = np.swapaxes(m1, -1, -2) @ m1
    s2 = np.trace(gram, axis1=-2, axis2=-1) / n
    defect = np.abs(gram / s2[..., None, None] - np.eye(n)).max(axis=(-2, -1))
    require(
        defect <= tol,
        NotInGroupError,
        f"A{{where}} is not in SIM({n}): the {n}x{n} block is not a positive multiple of a "
        f"rotation (orthogonality defect beyond tol={tol:g})" + note,
    )
    return m1, e


def _log_scale_2(p: FloatArray, q: FloatArray, pl: FloatArray, ql: FloatArray) -> FloatArray:
    """ln(|P + iQ| / 2) for P = p + pl, Q = q + ql (double-doubles, |P|, |Q| <= 2).

    Near |P + iQ| = 2 the argument of log1p, (P^2 + Q^2)/4 - 1, is formed in double-double
    (the squares exactly, the subtraction of 4 exact by Sterbenz), so that a log-scale of
    1e-17 keeps its digits.
    """
    pp, ppe = two_product(p, p)
    qq, qqe = two_product(q, q)
    s, se = two_sum(pp, qq)
    near = np.abs(s - 4) < 2
    x = ((s - 4) + (se + ppe + qqe + 2 * p * pl + 2 * q * ql)) / 4
    with np.errstate(divide="ignore"):
        far = np.log(np.hypot(p, q) / 2)
    out: FloatArray = np.where(near, 0.5 * np.log1p(np.where(near, x, 0.0)), far)
    return out


def _log_scale_n(r: FloatArray, m: FloatArray, n: int) -> FloatArray:
    """ln(tr(R*^T M) / n), R* the exact polar factor (``_precise.log_mean_diag``)."""
    flat_r = np.moveaxis(r.reshape(*r.shape[:-2], n * n), -1, 0)
    flat_m = np.moveaxis(m.reshape(*m.shape[:-2], n * n), -1, 0)
    return log_mean_diag(list(flat_r), list(flat_m))


def _no_select(re: float, im: float) -> int:  # pragma: no cover - never called (no sort)
    return 0


def _real_schur(r: FloatArray) -> tuple[FloatArray, FloatArray]:
    """Real Schur forms ``R = Z T Z^T`` of each R (k, n, n): (T, Z), both (k, n, n).

    LAPACK's ``dgees``, one call per element (NumPy has no batched real Schur), called
    directly: ``scipy.linalg.schur`` runs the same routine after a workspace query and
    checks of its own, at about four times the cost per small matrix.  ``lwork = 3 n`` is
    the minimum ``dgees`` accepts, enough for the unblocked code that small n takes.
    """
    try:
        from scipy.linalg import lapack
    except ImportError as exc:  # pragma: no cover - scipy is a test dependency
        raise ImportError(
            "simlie.simn.log for n >= 4 needs scipy (scipy.linalg.lapack.dgees): "
            "pip install 'simlie[simn]'"
        ) from exc
    gees = lapack.dgees
    t, z = np.empty_like(r), np.empty_like(r)
    # Each R as a Fortran-ordered matrix (the transpose of a C-ordered R^T) that dgees may
    # overwrite, so that the wrapper makes no copy.
    work = np.ascontiguousarray(np.swapaxes(r, -1, -2))
    for b in range(r.shape[0]):
        t[b], _, _, _, z[b], _, info = gees(_no_select, work[b].T, overwrite_a=1)
        if info != 0:  # pragma: no cover - the QR iteration failed (not seen on rotations)
            raise NotInGroupError(f"the real Schur form of element {b} did not converge")
    return t, z


def _schur_planes(
    t: FloatArray, batch: tuple[int, ...]
) -> tuple[Any, FloatArray, FloatArray, FloatArray]:
    """Rotation planes of real Schur forms ``T`` (k, n, n) of rotations, as flat lists.

    Returns ``(elem, i, j, theta)`` (P,) each: the element each plane belongs to, index
    pairs ``(i, j)`` in the Schur basis such that ``log R = sum theta (z_j z_i^T - z_i
    z_j^T)``, angles in (0, pi].  A standardised 2x2 block ``[[a, x], [y, a]]`` (``x y < 0``,
    LAPACK's form: no two consecutive nonzero subdiagonal entries) has eigenvalues
    ``a +- i sqrt(-x y)``; the 1x1 blocks ``-1`` (half-turns, an even number per element
    since det R > 0) are paired in the order the Schur form lists them.  ``batch`` locates a
    bad element in errors.
    """
    k, n = t.shape[0], t.shape[-1]
    lower = np.arange(1, n), np.arange(n - 1)
    starts = t[:, lower[0], lower[1]] != 0  # (k, n - 1): a 2x2 block starts at i
    covered = np.zeros((k, n), dtype=bool)
    covered[:, :-1] |= starts
    covered[:, 1:] |= starts
    halfturn = ~covered & (np.diagonal(t, axis1=-2, axis2=-1) < 0)
    odd = (halfturn.sum(axis=-1) % 2 == 1).reshape(batch)
    require(~odd, NotInGroupError, "A{where} is not in SIM(n): an odd number of eigenvalues -1")
    be, bi = np.nonzero(starts)
    x, y = t[be, bi, bi + 1], t[be, bi + 1, bi]
    sin_t = np.sqrt(np.maximum(-x * y, 0.0))
    angle = np.arctan2(sin_t, 0.5 * (t[be, bi, bi] + t[be, bi + 1, bi + 1]))
    he, hi = np.nonzero(halfturn)  # row-major: each element's half-turns in order, even
    elem = np.concatenate([be, he[0::2]])
    i_ = np.concatenate([np.where(y > 0, bi, bi + 1), hi[0::2]])
    j_ = np.concatenate([np.where(y > 0, bi + 1, bi), hi[1::2]])
    theta = np.concatenate([angle, np.full(he.size // 2, math.pi)])
    used = theta > 0  # a block whose sine underflows to 0 is no rotation
    return elem[used], i_[used], j_[used], theta[used]


def _polar_newton(m: FloatArray) -> FloatArray:
    """Orthogonal polar factor of each M (det > 0, small defect) by Newton's iteration.

    Unlike R = U V^T from an SVD, the iteration X <- (X + X^-T)/2 keeps a symmetric M
    symmetric to rounding, so the skew part of R (which carries the small angles) keeps
    the digits of M's skew part.  Step count as in ``_rotation.polar_iterations``.
    """
    n = m.shape[-1]
    gram = np.swapaxes(m, -1, -2) @ m
    s = np.sqrt(np.trace(gram, axis1=-2, axis2=-1) / n)
    x = m / s[..., None, None]
    defect = np.abs(np.swapaxes(x, -1, -2) @ x - np.eye(n)).max(initial=0.0)
    steps = polar_iterations(float(defect))
    for _ in range(MAX_POLAR_STEPS if steps is None else steps):
        new = (x + np.swapaxes(np.linalg.inv(x), -1, -2)) / 2
        done = steps is None and newton_converged(x, new)
        x = new
        if done:  # one more step settles rounding
            x = (x + np.swapaxes(np.linalg.inv(x), -1, -2)) / 2
            break
    out: FloatArray = x
    return out


def _require_psi_range(lam: FloatArray) -> None:
    """Refuse log-scales beyond :data:`simlie.sim3.PSI_LAM_MAX`, where psi(z) of V^-1
    overflows inside its complex division and returns a wrong value."""
    require(
        lam <= sim3.PSI_LAM_MAX,
        ResultOverflowError,
        sim3.PSI_LIMIT_MESSAGE.format(what="log(A)", limit=sim3.PSI_LAM_MAX),
    )


def _log_general(m1: FloatArray, e: FloatArray, w: FloatArray, n: int) -> tuple[Any, Any, Any]:
    """(lam, Omega, u) for n >= 4: polar factor by Newton, planes by real Schur, u = V^-1 w.

    Everything after the per-element Schur decomposition is one array pass over all the
    planes of the batch (``elem``, ``i_``, ``j_``, ``th`` flat over them).
    """
    batch = m1.shape[:-2]
    r = _polar_newton(m1).reshape(-1, n, n)
    lam = (e * _LN2 + _log_scale_n(r.reshape(m1.shape), m1, n)).reshape(-1)
    _require_psi_range(lam.reshape(batch))
    t, z = _real_schur(r)
    elem, i_, j_, th = _schur_planes(t, batch)
    w = w.reshape(-1, n)
    bi = (elem,)
    # The Schur block gives sin(theta) with an absolute error of an ulp of R, which is
    # all the relative accuracy lost for small angles.  The skew part (R - R^T)/2 holds
    # sin(theta) z_j z_i^T - ... with the digits of the small entries of R, so take the
    # sine from its projection on each plane (cos from the Schur angle: its error is
    # second order where the angle is small); the orientation of a half-turn pair follows.
    zt = np.swapaxes(z, -1, -2)
    skew = zt @ ((r - np.swapaxes(r, -1, -2)) / 2) @ z
    th = np.arctan2(skew[(*bi, j_, i_)], np.cos(th))
    flip = th < 0
    i_, j_, th = np.where(flip, j_, i_), np.where(flip, i_, j_), np.abs(th)
    d = np.zeros((lam.shape[0], n, n))
    d[(*bi, j_, i_)] = th
    d[(*bi, i_, j_)] = -th
    omega = z @ d @ zt
    omega = (omega - np.swapaxes(omega, -1, -2)) / 2
    # V^-1 in the Schur basis: psi(lam) on the kernel, Re psi(z) I + Im psi(z) J per plane.
    g = _k3.psi(flat(lam[bi] + 1j * th)) if th.size else np.zeros(0, complex)
    vinv = np.zeros_like(d)
    vinv[..., np.arange(n), np.arange(n)] = _k3.psi(flat(lam)).reshape(lam.shape)[..., None]
    vinv[(*bi, i_, i_)] = g.real
    vinv[(*bi, j_, j_)] = g.real
    vinv[(*bi, j_, i_)] = g.imag
    vinv[(*bi, i_, j_)] = -g.imag
    # Matrix products rather than einsum: NumPy's einsum is several times slower on
    # stacks of small matrices.
    u = (z @ (vinv @ (zt @ w[..., None])))[..., 0]
    return lam.reshape(batch), omega.reshape(*batch, n, n), u.reshape(*batch, n)


def log(a: Any, *, tol: float = DEFAULT_TOL) -> FloatArray:
    """Principal logarithm SIM(n) -> sim(n), any n >= 1 (Theorem 5.2 made constructive).

    Parameters
    ----------
    a : array_like, shape (..., n+1, n+1)
        Elements ``[[alpha*R, w], [0, 1]]`` of SIM(n), ``n >= 1``.
    tol : float
        Membership tolerance, finite and >= 0: the bottom row may differ from
        ``(0, ..., 0, 1)`` by ``tol`` (absolute), and the n x n block ``M`` may have
        orthogonality defect ``max|M^T M / s^2 - I| <= tol`` (``s^2 = tr(M^T M)/n``: about
        twice the deviation of ``M`` from the nearest ``alpha R`` relative to ``alpha``);
        ``det M`` must be positive.  The translation column takes no part (docs'
        conventions page).

    Returns
    -------
    X : ndarray, shape (..., n+1, n+1)
        ``[[lam*I + Omega, u], [0, 0]]``, every rotation angle of ``Omega`` in ``[0, pi]``,
        with ``exp(X)`` the nearest similarity to ``A``.

    Raises
    ------
    NotInGroupError
        If an element is not in SIM(n) within ``tol``: a reflection (``det M < 0``, for
        every n, e.g. ``alpha < 0`` for n = 1), a singular block, a shear or non-uniform
        scaling, or a wrong bottom row.
    ResultOverflowError
        If ``u = V^-1 w`` overflows float64, or (n >= 2) the scale is beyond
        ``e^PSI_LAM_MAX`` as in :func:`simlie.sim3.log`.
    ShapeError, DTypeError, NonFiniteError
        For malformed input.
    ParameterError
        For a ``tol`` that is negative or not finite.

    Notes
    -----
    As :func:`simlie.sim3.log`, the log of a float matrix is the exact principal log of the
    nearest similarity ``[[s R, w], [0, 1]]``: ``R`` the orthogonal polar factor of ``M``,
    ``s = tr(R^T M)/n``.  Then ``lam = ln s``, ``Omega`` is the principal log of ``R`` and
    ``u = V^-1 w`` (V is invertible there, Prop. 5.1, since all angles are in [0, pi]).

    * n = 1: ``lam = ln M``.  n = 2: ``R`` is the rotation by ``theta = atan2(c - b, a + d)``
      (``M = [[a, b], [c, d]]``), in ``(-pi, pi]`` (``theta = pi`` for a half-turn).
    * n = 3: :func:`simlie.sim3.log`.
    * n >= 4: ``R`` by Newton's polar iteration on ``M``; the planes and angles from the
      real Schur form (module docstring).  Where ``R`` has the eigenvalue -1 (half-turns, in
      any even multiplicity) the principal log is not unique: the -1 eigenvectors that the
      Schur form returns are paired in order into half-turn planes, each of angle pi.
      Repeated angles need no special treatment: each 2x2 Schur block is one plane.

    Examples
    --------
    >>> import numpy as np
    >>> from simlie import simn
    >>> X = np.zeros((6, 6)); X[:5, :5] = 0.1 * np.eye(5); X[:5, 5] = [1, 2, 3, 4, 5]
    >>> X[0, 1], X[1, 0], X[2, 3], X[3, 2] = -0.5, 0.5, -3.0, 3.0
    >>> bool(np.allclose(simn.log(simn.exp(X)), X, rtol=0, atol=1e-13))
    True
    """
    tol = check_tol(tol)
    arr, n, dtype = _square_input(a, "A")
    if n == 3:
        return sim3.log(a if dtype != np.float64 else arr, tol=tol)
    batch = arr.shape[:-2]
    m1, e = _group_block(arr, n, tol, precision_note(dtype, tol, "A") + _sim2_note(n, "group"))
    w = arr[..., :n, n]
    out = np.zeros(arr.shape)
    with np.errstate(over="ignore", invalid="ignore"):
        if n == 1:
            lam = e * _LN2 + np.log(m1[..., 0, 0])
            out[..., 0, 1] = _k2.sim1_log(flat(lam), flat(w[..., 0])).reshape(batch)
            out[..., 0, 0] = lam
        elif n == 2:
            p, pl = two_sum(m1[..., 0, 0], m1[..., 1, 1])
            q, ql = two_sum(m1[..., 1, 0], -m1[..., 0, 1])
            theta = np.arctan2(q, p)
            theta = np.where(theta == -np.pi, np.pi, theta)  # Q = -0: the half-turn is +pi
            lam = e * _LN2 + _log_scale_2(p, q, pl, ql)
            _require_psi_range(lam)
            u = _k2.sim2_log(flat(theta), flat(lam), flat(w[..., 0]), flat(w[..., 1]))
            out[..., 0, 0] = out[..., 1, 1] = lam
            out[..., 1, 0], out[..., 0, 1] = theta, -theta
            out[..., :2, 2] = np.stack(u, axis=-1).reshape(*batch, 2)
        else:
            lam, omega, u = _log_general(m1, e, w, n)
            out[..., :n, :n] = omega + lam[..., None, None] * np.eye(n)
            out[..., :n, n] = u
    require(
        np.isfinite(out).all(axis=(-2, -1)),
        ResultOverflowError,
        "log(A){where} overflows float64 (u = V^-1 w)",
    )
    return out


# --- branch logarithms of SIM(3) --------------------------------------------------------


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
    nvec = as_float_array(axis, (3,), "axis")
    if nvec.ndim != 1 or not np.any(nvec):
        raise ShapeError(f"axis must be one nonzero 3-vector, got shape {nvec.shape}")
    # Scaled by its largest entry first: the squared norm of (1e308, 1e308, 0) overflows,
    # that of (5e-324, 0, 0) underflows.
    nvec = nvec / np.abs(nvec).max()
    nvec = nvec / np.linalg.norm(nvec)
    # sim3.log sees the input dtype, for the precision note of its membership errors.
    x0 = sim3.log(a if dtype != np.float64 else arr, tol=tol)
    lam = x0[..., 0, 0]
    omega0 = np.stack([x0[..., 2, 1], x0[..., 0, 2], x0[..., 1, 0]], axis=-1)
    # Scaled norm: squares of angles below 1e-154 would underflow in numpy.linalg.norm.
    theta = norm3(*(flat(omega0[..., i]) for i in range(3)))[0].reshape(batch)
    safe = np.where(theta > 0, theta, 1.0)
    n = np.where((theta > 0)[..., None], omega0 / safe[..., None], nvec)
    require(
        ~((lam == 0) & (theta == 0) & (kk != 0)),
        SingularVError,
        "V{where} is singular on this branch: lam = 0 and the branch angle 2 k pi, k != 0 "
        "(Prop. 5.1)",
    )
    theta_k = theta + 2 * np.pi * kk
    w = arr[..., :3, 3]
    with np.errstate(over="ignore", invalid="ignore", divide="ignore"):
        z0 = lam + 1j * theta
        zk = lam + 1j * theta_k
        d = np.expm1(z0)
        psi_k = np.where(kk == 0, _k3.psi(flat(z0)).reshape(batch), zk / np.where(d != 0, d, 1))
        psi_ax = _k3.psi(flat(lam)).reshape(batch)
        along = np.einsum("...i,...i->...", n, w)
        u = (
            (psi_ax * along)[..., None] * n
            + psi_k.real[..., None] * (w - along[..., None] * n)
            + psi_k.imag[..., None] * np.cross(n, w)
        )
        u = np.where((kk == 0)[..., None], x0[..., :3, 3], u)
        eig_plane = np.where(
            kk == 0, np.abs(_k3.phi(flat(z0)).reshape(batch)), np.abs(d) / np.abs(zk)
        )
        eig_axis = np.abs(_k3.phi(flat(lam)).reshape(batch))
        cond = np.maximum(eig_plane, eig_axis) / np.minimum(eig_plane, eig_axis)
    # The documented rule: cond >= 2^52 (or not a number) is singular to float64 precision,
    # whether or not u_k happens to be finite.
    require(
        cond < 2**52,
        SingularVError,
        "V{where} is singular to float64 precision on this branch (cond_2(V_k) >= 2^52)",
    )
    finite = np.isfinite(u).all(axis=-1)
    require(finite, ResultOverflowError, "log_branch(A){where} overflows float64 (u = V^-1 w)")
    xi = np.concatenate([u, theta_k[..., None] * n, lam[..., None]], axis=-1)
    out = sim3.hat(xi)
    return (out, cond) if return_condition else out


# --- invertibility of V -----------------------------------------------------------------


def _skew_input(omega: Any, lam: Any, tol: float) -> tuple[FloatArray, FloatArray, int]:
    tol = check_tol(tol)
    shape = as_array(omega, "Omega").shape
    if len(shape) < 2 or shape[-1] != shape[-2] or shape[-1] < 1:
        raise ShapeError(f"Omega must have shape (..., n, n), got {shape}")
    om = as_float_array(omega, tuple(shape[-2:]), "Omega")
    lm = as_float_array(lam, (), "lam")
    try:
        batch = np.broadcast_shapes(om.shape[:-2], lm.shape)
    except ValueError:
        raise ShapeError(f"Omega {om.shape} and lam {lm.shape} do not broadcast") from None
    n = shape[-1]
    omt = np.swapaxes(om, -1, -2)
    sym = np.abs(sim3.half_sum(om, omt)).max(axis=(-2, -1))
    with np.errstate(over="ignore"):  # tol * size may overflow to inf: then no bound
        bound = tol * np.abs(om).max(axis=(-2, -1))
    require(
        sym <= bound,
        NotInAlgebraError,
        f"Omega{{where}} is not skew-symmetric (beyond tol={tol:g} relative)",
    )
    om = np.broadcast_to(sim3.half_sum(om, -omt), (*batch, n, n))
    return om, np.broadcast_to(lm, batch), n


def _angles(om: FloatArray, lm: FloatArray, n: int) -> Any:
    """mu (..., n): the eigenvalues of Omega are i mu (exact entries for n = 2, |omega| in
    double-double for n = 3, eigvalsh(i Omega) for n >= 4)."""
    if n == 1:
        mu = np.zeros((*lm.shape, 1))
    elif n == 2:
        th = om[..., 1, 0]
        mu = np.stack([th, -th], axis=-1)
    elif n == 3:
        th, _ = norm3(*(flat(om[..., i, j]) for i, j in ((2, 1), (0, 2), (1, 0))))
        th = th.reshape(lm.shape)
        mu = np.stack([np.zeros_like(th), th, -th], axis=-1)
    else:
        mu = -np.linalg.eigvalsh(1j * om)
    return mu


def v_eigenvalues(omega: Any, lam: Any, *, tol: float = DEFAULT_TOL) -> Any:
    """The eigenvalues of ``V = int_0^1 e^(lam t) e^(t Omega) dt`` (Prop. 5.1, derived).

    Parameters
    ----------
    omega : array_like, shape (..., n, n)
        Skew matrices ``Omega`` (for SIM(3), ``hat3(omega)``).
    lam : array_like, shape (...)
        Log-scales, broadcast against ``omega[..., 0, 0]``.
    tol : float
        Skew-symmetry tolerance, relative to ``max|Omega|``.

    Returns
    -------
    eig : ndarray of complex, shape (..., n)
        ``phi(lam + i mu_j)`` for the eigenvalues ``i mu_j`` of ``Omega``
        (``phi(z) = (e^z - 1)/z``, ``phi(0) = 1``): ``phi(lam)`` on the kernel of
        ``Omega``, ``phi(lam +- i theta_j)`` on the rotation planes.  Not 1 and
        ``lam +- i theta_j`` as Section V of the paper says (erratum "eigenvalues-of-V").
        The angles are exact input entries for n = 2, ``|omega|`` for n = 3, and from
        ``numpy.linalg.eigvalsh(i Omega)`` for n >= 4.

    Raises
    ------
    ResultOverflowError
        Where an eigenvalue overflows float64 (``lam`` beyond about 709.78 plus
        ``ln |lam + i mu|``); :func:`v_condition` raises likewise.
    NotInAlgebraError, ShapeError, DTypeError, NonFiniteError, ParameterError
        For a non-skew ``omega`` or malformed input.

    Examples
    --------
    >>> import numpy as np
    >>> from simlie import simn
    >>> om = np.array([[0.0, -2 * np.pi], [2 * np.pi, 0.0]])
    >>> bool(np.abs(simn.v_eigenvalues(om, 0.0)).max() < 1e-15)  # V singular, Prop. 5.1
    True
    """
    om, lm, n = _skew_input(omega, lam, tol)
    mu = _angles(om, lm, n)
    zz = np.broadcast_to(lm[..., None], mu.shape) + 1j * mu
    with np.errstate(over="ignore", invalid="ignore"):
        eig = _k3.phi(flat(zz)).reshape(mu.shape)
    require(
        np.isfinite(eig).all(axis=-1),
        ResultOverflowError,
        "the eigenvalues of V{where} overflow float64 (phi(lam + i mu) ~ e^lam / |lam + i mu|)",
    )
    return eig


def v_condition(omega: Any, lam: Any, *, tol: float = DEFAULT_TOL) -> FloatArray:
    """2-norm condition number of V(lam, Omega), from its derived eigenvalues.

    V is a normal matrix (a function of the normal ``lam I + Omega``), so
    ``cond_2(V) = max_j |phi(z_j)| / min_j |phi(z_j)|`` over the eigenvalues of
    :func:`v_eigenvalues`; no inverse is formed.

    Parameters
    ----------
    omega : array_like, shape (..., n, n)
        Skew matrices.
    lam : array_like, shape (...)
        Log-scales.
    tol : float
        Skew-symmetry tolerance.

    Returns
    -------
    cond : ndarray, shape (...)
        ``>= 1``; ``inf`` where an eigenvalue is exactly 0 or the ratio overflows.

    Examples
    --------
    >>> import numpy as np
    >>> from simlie import simn
    >>> om = np.zeros((4, 4)); om[0, 1], om[1, 0] = -2.0, 2.0
    >>> float(simn.v_condition(om, 0.0)) > 1.0
    True
    """
    mag = np.abs(v_eigenvalues(omega, lam, tol=tol))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        cond = mag.max(axis=-1) / mag.min(axis=-1)
    out: FloatArray = np.where(mag.min(axis=-1) > 0, cond, np.inf)
    return out


def is_v_invertible(
    omega: Any, lam: Any, *, rtol: float = 4 * _EPS, tol: float = DEFAULT_TOL
) -> Any:
    """Whether V(lam, Omega) is invertible to float64 precision (Prop. 5.1).

    V is singular exactly when an eigenvalue ``z_j = lam + i mu_j`` of ``lam I + Omega``
    lies in ``2 pi i Z \\ {0}`` (its eigenvalue ``phi(z_j)`` vanishes).  A float angle is
    never exactly such a multiple, so V counts as singular when some ``z_j`` is within
    relative distance ``rtol`` of that set (``|z_j - 2 pi i k| <= rtol |z_j|``, k != 0): the
    rounding of the inputs then decides whether V is invertible.  This is not the condition
    number: for n = 2, V is conformal (``cond = 1``) even next to its singular points.

    Parameters
    ----------
    omega : array_like, shape (..., n, n)
        Skew matrices.
    lam : array_like, shape (...)
        Log-scales.
    rtol : float
        Relative distance from the singular set below which V counts as singular.
    tol : float
        Skew-symmetry tolerance.

    Returns
    -------
    ok : ndarray of bool, shape (...)

    Examples
    --------
    >>> import numpy as np
    >>> from simlie import simn
    >>> om = np.zeros((3, 3)); om[0, 1], om[1, 0] = -2 * np.pi, 2 * np.pi
    >>> simn.is_v_invertible(om, [0.0, 0.1])
    array([False,  True])
    """
    rtol = check_tol(rtol, "rtol")
    om, lm, n = _skew_input(omega, lam, tol)
    mu = _angles(om, lm, n)
    k = np.rint(mu / (2 * np.pi))
    k = np.where(k == 0, np.where(mu >= 0, 1.0, -1.0), k)
    dist = np.hypot(lm[..., None], mu - 2 * np.pi * k)
    with np.errstate(over="ignore"):  # a huge rtol: the bound is inf, V counts as singular
        out = (dist > rtol * np.hypot(lm[..., None], mu)).all(axis=-1)
    return out
