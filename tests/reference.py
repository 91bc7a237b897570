"""Independent high-precision references for the simlie tests (mpmath).

Nothing here imports simlie or the derivations: every reference is computed from
the exact float64 input entries (``mp.mpf(float)`` is exact) with mpmath at
``DPS = 50`` significant digits, inside local ``mp.workdps`` contexts, and the
results are compared with the float64 outputs in mpmath as well.

Exact identities used to keep mpmath well-conditioned (none comes from the paper's
closed forms):

* Translation scaling. With ``D = diag(1, 1, 1, c)``, ``exp(D X D^-1) =
  D exp(X) D^-1`` and ``log(D A D^-1) = D log(A) D^-1``.  The translation column is
  scaled to norm ~1 before calling ``mp.expm``: mpmath's Taylor/squaring picks the
  number of squarings from the norm of the whole matrix, so a translation of 1e300
  would cost 1000 squarings and wash out the 3x3 block.
* Linearity of the translation part. The top-right column of
  ``exp([[G, u], [0, 0]])`` is ``sum_k G^k u / (k+1)!`` (the power series), linear in
  ``u``; its value at ``u = e_j`` is column ``j`` of ``V`` (Prop. 4.2 of the paper,
  which is just this series).

Large rotation angles.  Above ``CLOSED_FORM_THETA`` the exp and V references do not call
``mp.expm`` (its scaling and squaring would need ~log2(theta) squarings, and theta =
|omega| must be known to ~log10(theta) + 50 digits for its cosine to have 50): they
evaluate the definitions in closed form, e^Gamma = e^lam (cos theta I + (1 - cos theta)
n n^T + sin theta [n]) (Rodrigues) and V = int_0^1 e^{lam t} e^{t Omega} dt integrated on
the axis and in the plane normal to it (int_0^1 e^{(lam + i theta) t} dt = (e^{lam + i
theta} - 1) / (lam + i theta)), with theta = sqrt(omega . omega) and its trigonometric
functions at ``_angle_digits`` = 50 + 10 + log10(theta) digits (mpmath reduces an exact
argument mod 2 pi itself).  ``tests/test_exp.py`` checks these closed forms against
``mp.expm`` where both are affordable.

Why ``ref_log`` does not call ``mp.logm`` on the 4x4 matrix: measured with mpmath
1.3.0, ``mp.logm`` (inverse scaling and squaring over a Denman-Beavers ``sqrtm``)
returns a complex, non-principal logarithm for rotation angles near pi (the
``sqrtm`` falls back to rotating by ``1j**0.3``), fails with "matrix is numerically
singular" for ``lam = 600`` at 50 digits and takes ~8 s at 330 digits.  The
reference log is therefore assembled from pieces that are each exact or computed
at 50 digits, then *verified* with ``mp.expm``: ``exp(L)`` must reproduce the
nearest similarity blockwise to ``VERIFY_TOL``, ``L`` must be ``lam I + skew`` with a
zero bottom row and a rotation angle in [0, pi]. ``tests/test_log.py`` also checks
it against ``mp.logm`` where ``mp.logm`` is reliable.
"""

from __future__ import annotations

import math
import os
import shutil
from collections import defaultdict
from dataclasses import dataclass
from typing import Any

import mpmath as mp
import numpy as np

DPS = 50
EPS = 2.0**-52
#: A C compiler for the C backend is on PATH (as simlie.backend looks for one).
HAS_CC = any(shutil.which(c) for c in (os.environ.get("CC") or "cc", "gcc", "clang"))
VERIFY_TOL = mp.mpf(10) ** -40
# Absolute allowance added to every "4 ulps" bound: where the true value of an
# entry is subnormal its float64 spacing is 2^-1074, not 2^-52 |x|, so no float64
# result can be 4 * 2^-52 accurate relative to it. 16 * 2^-1074 is the Frobenius
# norm of 4 subnormal spacings in each of 16 entries; it matters only for results
# whose norm is below ~1e-307.
UNDERFLOW = 16 * 2.0**-1074


class ReferenceDomainError(ValueError):
    """The input is outside the domain of the reference (not in SIM(3))."""


class AmbiguousLogError(ReferenceDomainError):
    """Rotation angle equal to pi to the working precision: the axis sign is free."""


class ReferenceCheckError(AssertionError):
    """The reference failed its own verification (a bug in the reference)."""


# ---------------------------------------------------------------------------
# float64 <-> mpmath


def to_mp(a: Any) -> mp.matrix:
    """Exact mpmath copy of a float64 matrix (2-d) or vector (1-d, as a column)."""
    arr = np.asarray(a, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[:, None]
    m = mp.matrix(arr.shape[0], arr.shape[1])
    for i in range(arr.shape[0]):
        for j in range(arr.shape[1]):
            m[i, j] = mp.mpf(float(arr[i, j]))
    return m


def to_float(m: mp.matrix) -> np.ndarray:
    """Round an mpmath matrix entrywise to float64 (overflow gives +-inf)."""
    return np.array(
        [[float(mp.re(m[i, j])) for j in range(m.cols)] for i in range(m.rows)],
        dtype=np.float64,
    )


def fro(m: mp.matrix) -> mp.mpf:
    """Frobenius norm in mpmath (no overflow: mpmath exponents are unbounded)."""
    return mp.sqrt(mp.fsum(abs(x) ** 2 for x in m))


def fro_diff(approx: Any, ref_mp: mp.matrix) -> mp.mpf:
    """||approx - ref||_F with entrywise *exact* differences (``mp.fsub(exact=True)``).

    A plain ``mp.matrix`` subtraction rounds its operands to the working precision
    first, so 1 - (1 + 1e-149) would give 0 at 50 digits; references near the
    identity carry more digits than that and need the exact difference.
    """
    arr = np.asarray(approx, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[:, None]
    diffs = [
        mp.fsub(mp.mpf(float(arr[i, j])), ref_mp[i, j], exact=True)
        for i in range(ref_mp.rows)
        for j in range(ref_mp.cols)
    ]
    return mp.sqrt(mp.fsum(d * d for d in diffs))


def rel_err(approx: Any, ref_mp: mp.matrix) -> float:
    """``||approx - ref||_F / ||ref||_F`` computed in mpmath, returned as a float.

    ``approx`` is a float64 array of the same 2-d shape as ``ref_mp``. Non-finite
    entries give ``inf``. A zero reference gives 0 for an exactly zero ``approx``
    and ``inf`` otherwise.
    """
    arr = np.asarray(approx, dtype=np.float64)
    if arr.ndim == 1:
        arr = arr[:, None]
    if arr.shape != (ref_mp.rows, ref_mp.cols):
        raise ValueError(f"shape {arr.shape} does not match the reference")
    if not np.all(np.isfinite(arr)):
        return math.inf
    with mp.workdps(DPS):
        diff = fro_diff(arr, ref_mp)
        den = fro(ref_mp)
        if den == 0:
            return 0.0 if diff == 0 else math.inf
        return float(diff / den)


def check_close(
    approx: Any, ref_mp: mp.matrix, scale: Any = None, ulps: float = 4.0
) -> tuple[bool, float]:
    """Is ||approx - ref||_F <= ulps * 2^-52 * scale + UNDERFLOW?

    Returns (ok, err) with err = max(||approx - ref||_F - UNDERFLOW, 0) / scale, the
    relative error that counts against the ulps bound. ``scale`` defaults to
    ||ref||_F (a normwise relative bound); the blockwise tests pass their own scale.
    Non-finite ``approx`` fails with error inf.
    """
    arr = np.asarray(approx, dtype=np.float64)
    if not np.all(np.isfinite(arr)):
        return False, math.inf
    with mp.workdps(DPS):
        diff = fro_diff(arr, ref_mp)
        sc = fro(ref_mp) if scale is None else mp.mpf(scale)
        ok = diff <= ulps * EPS * sc + UNDERFLOW
        excess = max(diff - UNDERFLOW, mp.mpf(0))
        rel = float(excess / sc) if sc > 0 else (0.0 if excess == 0 else math.inf)
    return bool(ok), rel


def rel_err_batch(approx: np.ndarray, refs: np.ndarray) -> np.ndarray:
    """``rel_err`` over the leading dims: ``approx (..., m, n)``, ``refs`` object (...)."""
    out = np.empty(refs.shape, dtype=np.float64)
    for idx in np.ndindex(refs.shape):
        out[idx] = rel_err(approx[idx], refs[idx])
    return out


def _map_batch(fn: Any, a: np.ndarray, core_ndim: int) -> np.ndarray:
    batch = a.shape[: a.ndim - core_ndim]
    out = np.empty(batch, dtype=object)
    for idx in np.ndindex(batch):
        out[idx] = fn(a[idx])
    return out


# ---------------------------------------------------------------------------
# exp


def _translation_scale(m: mp.matrix) -> mp.mpf:
    """A power of two close to the norm of the translation column (1 if it is 0)."""
    t = mp.sqrt(mp.fsum(m[i, 3] ** 2 for i in range(3)))
    if t == 0:
        return mp.mpf(1)
    return mp.ldexp(mp.mpf(1), int(mp.floor(mp.log(t, 2))))


def expm_4x4_mp(xm: mp.matrix) -> mp.matrix:
    """``mp.expm`` of a 4x4 mp matrix, with the translation scaling identity."""
    c = _translation_scale(xm)
    xs = xm.copy()
    for i in range(3):
        xs[i, 3] = xs[i, 3] / c
        xs[3, i] = xs[3, i] * c
    e = mp.expm(xs)
    for i in range(3):
        e[i, 3] = e[i, 3] * c
        e[3, i] = e[3, i] / c
    return e


#: Above this |omega| the exp and V references use the closed forms (see the module doc).
CLOSED_FORM_THETA = 64.0


def _angle_digits(omega: list[mp.mpf]) -> int:
    """Working digits for theta = |omega|: 50 + 10 + the digits of theta's integer part."""
    big = max(abs(v) for v in omega)
    return DPS + 10 + (int(mp.ceil(mp.log10(big))) if big > 1 else 0)


def _theta_of(omega: list[mp.mpf]) -> mp.mpf:
    return mp.sqrt(mp.fsum(v * v for v in omega))


def _closed_form_parts(omega: list[mp.mpf], lam: mp.mpf) -> tuple[mp.matrix, mp.matrix]:
    """(e^Gamma, V) for Gamma = lam I + hat3(omega), omega != 0, in closed form at the
    current precision (Rodrigues; V integrated on the axis and across it)."""
    theta = _theta_of(omega)
    n = mp.matrix([v / theta for v in omega])
    nnt = n * n.T
    eye = mp.eye(3)
    nhat = _hat3_mp([n[0], n[1], n[2]])
    c, s = mp.cos(theta), mp.sin(theta)
    rot = c * eye + (1 - c) * nnt + s * nhat
    z = mp.mpc(lam, theta)
    plane = (mp.exp(z) - 1) / z  # int_0^1 e^{(lam + i theta) t} dt
    axis = mp.expm1(lam) / lam if lam != 0 else mp.mpf(1)
    v = axis * nnt + mp.re(plane) * (eye - nnt) + mp.im(plane) * nhat
    return mp.exp(lam) * rot, v


def _large_angle(omega: Any) -> bool:
    return max(abs(float(v)) for v in omega) > CLOSED_FORM_THETA


def exp_closed_form_mp(x: Any) -> mp.matrix:
    """exp of one float 4x4 element of sim(3) with omega != 0, in closed form (see the
    module doc), at ``_angle_digits`` digits."""
    arr = _as_4x4(x)
    omega = [mp.mpf(float(arr[2, 1])), mp.mpf(float(arr[0, 2])), mp.mpf(float(arr[1, 0]))]
    with mp.workdps(_angle_digits(omega)):
        lam = mp.mpf(float(arr[0, 0]))
        block, v = _closed_form_parts(omega, lam)
        u = mp.matrix([mp.mpf(float(arr[i, 3])) for i in range(3)])
        t = v * u
        e = mp.eye(4)
        for i in range(3):
            for j in range(3):
                e[i, j] = block[i, j]
            e[i, 3] = t[i]
        return e


def _as_4x4(x: Any) -> np.ndarray:
    arr = np.asarray(x, dtype=np.float64)
    if arr.shape != (4, 4):
        raise ValueError(f"expected one 4x4 matrix, got shape {arr.shape}")
    return arr


def _exp_working_digits(x: np.ndarray) -> int:
    """50 digits, plus -log10 ||X||_F for tiny X.

    exp(X) = I + X + ...: 50 digits give it to 1e-50 relative to ||exp(X)|| >= 1,
    which is all the normwise tests need; differences such as exp(X) - fl(exp(X))
    (used by round-trip bounds) are of the size of X and need the extra digits.
    """
    with mp.workdps(20):
        d = fro(to_mp(x))
    if d == 0 or d > mp.mpf("1e-3"):
        return DPS
    return DPS + int(mp.ceil(-mp.log10(d))) + 5


def ref_exp_mp(x: Any) -> mp.matrix:
    """exp of one float 4x4 matrix, as an mp matrix (50 digits, more for tiny X)."""
    arr = _as_4x4(x)
    if _large_angle((arr[2, 1], arr[0, 2], arr[1, 0])):
        return exp_closed_form_mp(arr)
    with mp.workdps(_exp_working_digits(arr)):
        return expm_4x4_mp(to_mp(arr))


def ref_exp(x: Any) -> np.ndarray:
    """exp of one float 4x4 matrix, rounded to float64."""
    return to_float(ref_exp_mp(x))


def ref_exp_mp_batch(x: np.ndarray) -> np.ndarray:
    """``ref_exp_mp`` over the leading dims of ``x (..., 4, 4)``: object array (...)."""
    return _map_batch(ref_exp_mp, np.asarray(x, dtype=np.float64), 2)


def _rounded(refs: np.ndarray, shape: tuple[int, ...]) -> np.ndarray:
    """An object array of mp matrices, rounded to float64 into ``shape``."""
    out = np.empty(shape, dtype=np.float64)
    for idx in np.ndindex(refs.shape):
        out[idx] = to_float(refs[idx])
    return out


def ref_exp_batch(x: np.ndarray) -> np.ndarray:
    """``ref_exp`` over the leading dims of ``x (..., 4, 4)``."""
    return _rounded(ref_exp_mp_batch(x), np.shape(x))


# ---------------------------------------------------------------------------
# V = int_0^1 e^{t Gamma} dt and its inverse


def _hat3_mp(w: Any) -> mp.matrix:
    x, y, z = w
    return mp.matrix([[0, -z, y], [z, 0, -x], [-y, x, 0]])


def gamma_mp(omega: Any, lam: Any) -> mp.matrix:
    """``lam I + hat3(omega)`` in mpmath from exact float (or mp) entries."""
    w = [mp.mpf(v) for v in omega]
    return mp.mpf(lam) * mp.eye(3) + _hat3_mp(w)


def v_from_gamma_mp(g: mp.matrix) -> mp.matrix:
    """V = top-right column block of expm([[G, e_j], [0, 0]]), j = 0, 1, 2."""
    v = mp.matrix(3, 3)
    for j in range(3):
        x = mp.matrix(4, 4)
        for r in range(3):
            for c in range(3):
                x[r, c] = g[r, c]
        x[j, 3] = mp.mpf(1)
        e = mp.expm(x)
        for r in range(3):
            v[r, j] = e[r, 3]
    return v


def v_closed_form_mp(omega: Any, lam: float) -> mp.matrix:
    """V(omega, lam), omega != 0, in closed form at ``_angle_digits`` digits."""
    w = [mp.mpf(float(v)) for v in omega]
    with mp.workdps(_angle_digits(w)):
        return _closed_form_parts(w, mp.mpf(float(lam)))[1]


def ref_v_matrix_mp(omega: Any, lam: float) -> mp.matrix:
    """V(omega, lam) for float inputs (omega (3,), lam scalar), 50 digits (closed form at
    more digits for |omega| > CLOSED_FORM_THETA)."""
    if _large_angle(omega):
        return v_closed_form_mp(omega, lam)
    with mp.workdps(DPS):
        return v_from_gamma_mp(gamma_mp([float(v) for v in omega], float(lam)))


def ref_v_inverse_mp(omega: Any, lam: float) -> mp.matrix:
    """V^-1 by mp.inverse of the reference V (at the digits V was computed with)."""
    digits = _angle_digits([mp.mpf(float(v)) for v in omega]) if _large_angle(omega) else DPS
    with mp.workdps(digits):
        return mp.inverse(ref_v_matrix_mp(omega, lam))


# ---------------------------------------------------------------------------
# log


@dataclass
class LogReference:
    """Pieces of the reference principal log of one float 4x4 matrix (all mp)."""

    L: mp.matrix  # [[lam I + hat3(omega), u], [0, 0]]
    S: mp.matrix  # nearest similarity [[s R, w], [0, 1]] of the float input
    lam: mp.mpf
    omega: mp.matrix  # 3x1
    theta: mp.mpf  # |omega| in [0, pi]
    u: mp.matrix  # 3x1


def _working_digits(a: np.ndarray) -> int:
    """50 digits, plus the digits lost when the 3x3 block is close to the identity.

    The polar factor and the rotation log are computed with an absolute error of
    ~10^-dps; the blockwise tests compare the log's 3x3 block relative to its own
    norm, ~ ||M - I||_F when that is small, so a tiny ||M - I|| needs that many more
    digits (the translation part is relatively accurate at any size).
    """
    with mp.workdps(20):
        d = fro(to_mp(a[:3, :3]) - mp.eye(3))
    if d == 0 or d > mp.mpf("1e-3"):
        return DPS
    return DPS + int(mp.ceil(-mp.log10(d))) + 5


def nearest_similarity_mp(a: np.ndarray) -> tuple[mp.mpf, mp.matrix, mp.matrix]:
    """(s, R, w) with s R the Frobenius-nearest similarity to the 3x3 block.

    R = M (M^T M)^(-1/2) (orthogonal polar factor, via mp.eigsy), s = tr(R^T M)/3 =
    tr((M^T M)^(1/2))/3. Raises ReferenceDomainError unless the bottom row is exactly
    (0, 0, 0, 1) and det M > 0 (else the nearest rotation does not exist or is a
    reflection).
    """
    if not np.array_equal(a[3], [0.0, 0.0, 0.0, 1.0]):
        raise ReferenceDomainError(f"bottom row {a[3].tolist()} is not (0, 0, 0, 1)")
    am = to_mp(a)
    m = am[0:3, 0:3]
    w = am[0:3, 3]
    if not mp.det(m) > 0:
        raise ReferenceDomainError("3x3 block has det <= 0")
    evals, q = mp.eigsy(m.T * m)
    if not min(evals) > 0:
        raise ReferenceCheckError("M^T M not positive definite although det M > 0")
    roots = [mp.sqrt(e) for e in evals]
    h_inv = q * mp.diag([1 / r for r in roots]) * q.T
    r = m * h_inv
    s = mp.fsum(roots) / 3
    return s, r, w


def rotation_log_mp(r: mp.matrix, axis_hint: Any = None) -> tuple[mp.mpf, mp.matrix]:
    """Principal rotation vector of an (mp-exact) rotation: (theta, omega), theta <= pi.

    At 50+ digits the textbook route has no cancellation problem except the axis
    near pi, where the axis is taken from the symmetric part (R + R^T)/2 - cos I =
    (1 - cos) n n^T and only its sign from the skew part. When theta = pi to the
    working precision (skew part below 10^-(dps-10)) both signs are valid logs: the
    sign is then taken from ``axis_hint`` (n . hint >= 0), or AmbiguousLogError.
    """
    cos_t = (r[0, 0] + r[1, 1] + r[2, 2] - 1) / 2
    sv = mp.matrix([(r[2, 1] - r[1, 2]) / 2, (r[0, 2] - r[2, 0]) / 2, (r[1, 0] - r[0, 1]) / 2])
    sin_t = fro(sv)
    theta = mp.atan2(sin_t, cos_t)
    if cos_t > -mp.mpf(0.5):
        if sin_t == 0:
            return theta, mp.matrix(3, 1)
        return theta, sv * (theta / sin_t)
    b = (r + r.T) / 2 - cos_t * mp.eye(3)
    k = max(range(3), key=lambda i: b[i, i])
    n = b[:, k] / fro(b[:, k])
    side = mp.fsum(n[i] * sv[i] for i in range(3))
    if abs(side) <= mp.mpf(10) ** (-(mp.mp.dps - 10)):
        if axis_hint is None:
            raise AmbiguousLogError(
                f"rotation angle pi - {mp.nstr(mp.pi - theta, 5)}: axis sign free"
            )
        side = mp.fsum(n[i] * mp.mpf(float(axis_hint[i])) for i in range(3))
        if side == 0:
            raise AmbiguousLogError("axis hint orthogonal to the half-turn axis")
    if side < 0:
        n = -n
    return theta, n * theta


def _verify_log(ref: LogReference) -> None:
    e = expm_4x4_mp(ref.L)
    blk_err = fro(e[0:3, 0:3] - ref.S[0:3, 0:3]) / fro(ref.S[0:3, 0:3])
    w_norm = fro(ref.S[0:3, 3])
    w_err = fro(e[0:3, 3] - ref.S[0:3, 3])
    bottom_ok = all(e[3, j] == (1 if j == 3 else 0) for j in range(4))
    if not (blk_err <= VERIFY_TOL and w_err <= VERIFY_TOL * w_norm and bottom_ok):
        raise ReferenceCheckError(
            f"expm(L) does not reproduce S: block {mp.nstr(blk_err, 3)}, "
            f"translation {mp.nstr(w_err, 3)} (|w| = {mp.nstr(w_norm, 3)})"
        )
    g = ref.L[0:3, 0:3]
    lam = (g[0, 0] + g[1, 1] + g[2, 2]) / 3
    sym = fro((g + g.T) / 2 - lam * mp.eye(3))
    if not (sym <= VERIFY_TOL * fro(g) and all(ref.L[3, j] == 0 for j in range(4))):
        raise ReferenceCheckError("L is not [[lam I + skew, u], [0, 0]]")
    if not ref.theta <= mp.pi:
        raise ReferenceCheckError(f"rotation angle {ref.theta} > pi")


def ref_log_details(a: Any, axis_hint: Any = None) -> LogReference:
    """Principal log of the nearest similarity of one float 4x4 matrix, verified.

    Precision: DPS digits, more near the identity (see ``_working_digits``); the mp
    numbers returned carry that precision. ``axis_hint`` (3 floats) picks the axis
    sign when the rotation angle is pi to the working precision (any sign is a
    valid principal log there); without it that case raises AmbiguousLogError.
    """
    arr = _as_4x4(a)
    with mp.workdps(_working_digits(arr)):
        s, r, w = nearest_similarity_mp(arr)
        sim = mp.eye(4)
        for i in range(3):
            for j in range(3):
                sim[i, j] = s * r[i, j]
            sim[i, 3] = w[i]
        lam = mp.log(s)
        theta, omega = rotation_log_mp(r, axis_hint)
        g = gamma_mp(omega, lam)
        u = mp.lu_solve(v_from_gamma_mp(g), w) if fro(w) != 0 else mp.matrix(3, 1)
        log = mp.matrix(4, 4)
        for i in range(3):
            for j in range(3):
                log[i, j] = g[i, j]
            log[i, 3] = u[i]
        ref = LogReference(L=log, S=sim, lam=lam, omega=omega, theta=theta, u=u)
        _verify_log(ref)
        return ref


def ref_log_mp(a: Any, axis_hint: Any = None) -> mp.matrix:
    """Reference principal log (mp matrix) of one float 4x4 matrix."""
    return ref_log_details(a, axis_hint).L


def nearest_similarity_matrix_mp(a: Any) -> mp.matrix:
    """[[s R, w], [0, 1]], the nearest similarity of one float 4x4 matrix (50 digits)."""
    arr = _as_4x4(a)
    with mp.workdps(_working_digits(arr)):
        s, r, w = nearest_similarity_mp(arr)
        sim = mp.eye(4)
        for i in range(3):
            for j in range(3):
                sim[i, j] = s * r[i, j]
            sim[i, 3] = w[i]
        return sim


def ref_log(a: Any, axis_hint: Any = None) -> np.ndarray:
    """Reference principal log of one float 4x4 matrix, rounded to float64."""
    return to_float(ref_log_mp(a, axis_hint))


def ref_log_mp_batch(a: np.ndarray) -> np.ndarray:
    """``ref_log_mp`` over the leading dims of ``a (..., 4, 4)``: object array (...)."""
    return _map_batch(ref_log_mp, np.asarray(a, dtype=np.float64), 2)


def ref_log_batch(a: np.ndarray) -> np.ndarray:
    """``ref_log`` over the leading dims of ``a (..., 4, 4)``."""
    return _rounded(ref_log_mp_batch(a), np.shape(a))


# ---------------------------------------------------------------------------
# Conditioning of G -> e^G (for the round-trip bounds)

_BASIS_NORMS = (1.0, 1.0, 1.0, math.sqrt(2), math.sqrt(2), math.sqrt(2), math.sqrt(3))


def _basis_mp(k: int) -> mp.matrix:
    """Element k of a Frobenius-orthonormal basis of sim(3), Sophus order."""
    e = mp.matrix(4, 4)
    if k < 3:
        e[k, 3] = 1
    elif k < 6:
        x = [0, 0, 0]
        x[k - 3] = 1
        h = _hat3_mp(x)
        for i in range(3):
            for j in range(3):
                e[i, j] = h[i, j]
    else:
        for i in range(3):
            e[i, i] = 1
    return e / mp.mpf(_BASIS_NORMS[k])


def gamma_of(x: np.ndarray) -> mp.matrix:
    """The exact 3x3 block of a float 4x4 matrix, as an mp matrix."""
    return to_mp(np.asarray(x, dtype=np.float64)[:3, :3])


def spectral_norm(m: mp.matrix) -> float:
    """Largest singular value (25 digits), as the square root of the largest eigenvalue of
    m^T m: mpmath's symmetric eigensolver, unlike its ``svd_r``, has not been seen to fail
    to converge (``svd_r`` did, on a noisy near-identity block)."""
    with mp.workdps(25):
        eig = mp.eigsy(m.T * m, eigvals_only=True)
        return float(mp.sqrt(max(max(eig), 0)))


def block_exp_singular_values(g: mp.matrix) -> tuple[float, float]:
    """(sigma_min, sigma_max) of the 9x4 Jacobian of G -> e^G on {lam I + Omega}.

    Orthonormal basis hat3(e_i)/sqrt(2), I/sqrt(3) -> Frobenius; column k is the
    top-right block of expm([[G, E_k], [0, G]]) (Van Loan). This is the part of
    exp's Jacobian that does not involve the translation (the 3x3 block of exp(X)
    depends on the 3x3 block of X only).
    """
    with mp.workdps(25):
        jac = mp.matrix(9, 4)
        for k in range(4):
            ek = _basis_mp(k + 3)
            big = mp.matrix(6, 6)
            for i in range(3):
                for j in range(3):
                    big[i, j] = g[i, j]
                    big[i + 3, j + 3] = g[i, j]
                    big[i, j + 3] = ek[i, j]
            d = mp.expm(big)
            for i in range(3):
                for j in range(3):
                    jac[3 * i + j, k] = d[i, j + 3]
        eig = mp.eigsy(jac.T * jac, eigvals_only=True)  # see spectral_norm: not svd_r
        sv = [float(mp.sqrt(max(v, 0))) for v in eig]
    return min(sv), max(sv)


# ---------------------------------------------------------------------------
# Error table (printed by conftest at the end of the session)

ERROR_TABLE: dict[tuple[str, str], list[float]] = defaultdict(list)


def record_error(quantity: str, regime: str, err: float) -> float:
    """Remember a measured relative error; returns it in units of 2^-52."""
    ulps = err / EPS
    ERROR_TABLE[(quantity, regime)].append(ulps)
    return ulps


def record_ratio(quantity: str, regime: str, err: float, allowed: float) -> float:
    """Remember err / allowed for a derived bound (<= 1 passes), as quantity + " /bound"."""
    ratio = err / allowed if allowed > 0 else (0.0 if err == 0 else math.inf)
    ERROR_TABLE[(quantity + " /bound", regime)].append(ratio)
    return ratio


# ---------------------------------------------------------------------------
# Small helpers shared by the test modules


def strict_call(fn: Any, *args: Any) -> Any:
    """Call ``fn`` with every warning turned into an error (independently of ``-W``)."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        return fn(*args)


def describe_algebra(x: np.ndarray) -> str:
    """lam, theta, |u| of one sim(3) matrix, for failure messages."""
    lam = (x[0, 0] + x[1, 1] + x[2, 2]) / 3
    w = np.array([x[2, 1], x[0, 2], x[1, 0]])
    theta = math.hypot(*(float(v) for v in w))
    tnorm = math.hypot(*(float(v) for v in x[:3, 3]))
    return f"lam={lam!r}, theta={theta!r}, |u|={tnorm!r}, hypot={math.hypot(lam, theta)!r}"


def describe_group(a: np.ndarray) -> str:
    """Scale, rotation angle and |w| of one (near-)similarity, for failure messages."""
    m = [float(v) for v in np.ravel(a[:3, :3])]
    s = math.hypot(*m) / math.sqrt(3)
    cos_t = ((m[0] + m[4] + m[8]) / s - 1) / 2 if s > 0 else math.nan
    tnorm = math.hypot(*(float(v) for v in a[:3, 3]))
    return f"s~{s!r}, cos(theta)~{cos_t!r}, |w|={tnorm!r}"
