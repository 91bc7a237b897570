"""The c2 fit's check of its own result (internal), O(m): keyframes hit, body velocity
and acceleration continuous at every knot to rounding, else SplineConvergenceError."""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import NoReturn

import numpy as np
from numpy.typing import NDArray

from simlie._banded import mv
from simlie._c2fit import FitTerms
from simlie._kernels import jacobian_entries, segment_chunks
from simlie._keyframes import keyframe_errors, scale_and_rotation
from simlie._validate import FloatArray
from simlie.errors import SplineConvergenceError

_EPS = float(np.finfo(np.float64).eps)


#: The c2 fit's self-check (see :func:`check_c2_fit`): the keyframe error allowed, and
#: the rounding allowance, in units of eps, on the jumps of velocity and acceleration
#: relative to the magnitudes they are computed from.  The velocity's left limit is
#: ``J_r(r) q`` (7-term sums, the kernel's entries within 4 ulps: 11 eps of ``|J| |q|``)
#: with ``q = J^-1 v`` from the fit (about as much again, of ``|v|`` through ``J J^-1``);
#: the acceleration's is ``J p''(h) + N`` against ``p''(0)``, p'' a 3-term sum, plus the
#: Newton residual (32 eps of its scale, which these magnitudes bound): below 64 eps.
KEYFRAME_TOL, JUMP_ULPS = 1e-13, 64


def check_c2_fit(
    evaluate: Callable[[NDArray[np.intp], FloatArray], FloatArray],
    bc: str,
    keys: FloatArray,
    fit: tuple[FloatArray, FloatArray, FloatArray],
    h: FloatArray,
    ends: FloatArray,
    terms: FitTerms,
) -> None:
    """The c2 fit's check of its own result, O(m): raises SplineConvergenceError unless

    * every keyframe is hit by both one-sided limits within ``KEYFRAME_TOL`` in the
      measure of :func:`keyframe_errors` (the right limits ``A_i exp(0)`` are A_i
      exactly; the left ones ``A_i exp(P_i(h_i))`` are evaluated as the spline does),
      plus twice the two keyframes' orthogonality defects (keyframes within ``tol`` of
      SIM(3) are fitted through their nearest similarities);
    * the body velocity's left limit at each knot, ``J_r(r_i) q_i`` by the generic
      kernels (not the fit's blocks), equals the right one ``v_{i+1}`` within
      ``JUMP_ULPS eps (|J|_b |q|_size + |v_{i+1}|)`` componentwise, ``|q|_size`` the
      magnitudes q is computed from (:func:`_tangent_sizes`) and ``|J|_b`` the blocks'
      largest entries (:func:`block_max`: the kernels are accurate normwise);
    * the body acceleration's left limit ``J_r(r_i) P''(h_i) + N_i``, ``N_i = (D
      J_r(r_i)[q_i]) q_i`` (``curvature_terms`` (m, 7), from the fit's kernels, whose
      coefficients it has computed: the full contraction would double the fit's time),
      equals the right one ``P_{i+1}''(0)`` (the end conditions at the ends) within
      ``JUMP_ULPS eps`` of the magnitudes both are computed from.

    ``evaluate(idx, tau)`` is the spline's value on segments ``idx`` at local times
    ``tau``; ``fit`` = (relative logs r (m, 7), knot velocities v (m+1, 7), end tangents
    q (m, 7)).
    """
    rel, vel, q = fit
    m = h.size
    _check_keyframes_hit(evaluate(np.arange(m), h), keys)
    # P'' at both ends in the Hermite form of SimSpline._chart (s = 1 and s = 0).
    hh, r_h = h[:, None], rel / h[:, None]
    ddp_h = (-6.0 * r_h + 2.0 * vel[:-1] + 4.0 * q) / hh
    ddp_0 = (6.0 * r_h - 4.0 * vel[:-1] - 2.0 * q) / hh
    del r_h
    n_all, dn_dq = _curvature_terms(terms, q)
    check_a = np.ones(m, dtype=bool)
    if bc == "clamped":
        check_a[-1] = False
        for k, given in ((0, ends[0]), (m, ends[1])):
            if not np.array_equal(vel[k], given):
                _failed_check(f"the clamped velocity at knot {k} is not the one given", k, 1.0)
    data = _Limits(rel, vel, q, h, ends, terms, ddp_0, ddp_h, n_all, dn_dq, check_a, bc)
    for sl in segment_chunks(m, 1):
        _check_chunk(data, sl)


def _check_keyframes_hit(left: FloatArray, keys: FloatArray) -> None:
    """Raise unless the left limits ``left`` (m, 4, 4) hit keyframes 1..m (the first
    bullet of :func:`check_c2_fit`)."""
    err = keyframe_errors(left, keys[1:], keys[:-1])
    # Keyframes off SIM(3) within tol are fitted through their nearest similarities:
    # each limit is off by up to its keyframes' defects (max |R^T R - I|, ~2x a stretch).
    _, rot, _ = scale_and_rotation(keys)
    defect = np.abs(np.einsum("nji,njk->nik", rot, rot) - np.eye(3)).max(axis=(1, 2))
    allowed = KEYFRAME_TOL + 2 * (defect[1:] + defect[:-1])
    bad = np.flatnonzero(~(err <= allowed))
    if bad.size:
        k = int(bad[np.argmax(err[bad])]) if np.isfinite(err[bad]).all() else int(bad[0])
        _failed_check(f"keyframe {k + 1} is missed by {err[k]:.3g}", k + 1, float(err[k]))


@dataclass(frozen=True)
class _Limits:
    """What the continuity checks of one chunk read: the fit (r, v, q, h, end values,
    terms), P'' at both ends of every piece, N and dN_w/dq at the end tangents, which
    knots' accelerations are checked, and the end condition."""

    rel: FloatArray
    vel: FloatArray
    q: FloatArray
    h: FloatArray
    ends: FloatArray
    terms: FitTerms
    ddp_0: FloatArray
    ddp_h: FloatArray
    n_all: FloatArray
    dn_dq: FloatArray
    check_a: NDArray[np.bool_]
    bc: str


def _check_chunk(d: _Limits, sl: slice) -> None:
    """The velocity and acceleration checks of :func:`check_c2_fit` at the knots after
    the segments ``sl``."""
    m, terms, vel = d.h.size, d.terms, d.vel
    # The generic J_r on the chunk and one segment past it (whose q's magnitudes the
    # right limit at the chunk's last knot needs), never kept beyond the chunk.
    ext = slice(sl.start, min(sl.stop + 1, m))
    jac = jacobian_entries(d.rel[ext])
    sliced = FitTerms(
        terms.curvature,
        {k: b[..., ext] for k, b in terms.blocks.items()},
        terms.l_mat,
        terms.n_0,
    )
    q_size = _tangent_sizes(sliced, jac[:3, 3:], vel[1:][ext])
    # P_i''(0) = (6 r / h - 4 v - 2 q) / h and the magnitudes it comes from.
    hx = d.h[ext, None]
    mag_0 = (6 * np.abs(d.rel[ext]) / hx + 4 * np.abs(vel[:-1][ext]) + 2 * q_size) / hx
    ends = d.ends
    if sl.start == 0 and d.bc != "clamped":  # the first knot's end condition
        _check_jump("acceleration", d.ddp_0[:1], ends[:1], mag_0[:1] + np.abs(ends[:1]), -1)
    # Right limits at knots sl.start + 1 .. sl.stop: the next piece's P''(0), and at
    # the last knot the end condition.
    right = d.ddp_0[sl.start + 1 : sl.stop + 1]
    right_scale = mag_0[1:]
    if sl.stop == m:
        right = np.concatenate([right, ends[1:]])
        right_scale = np.concatenate([right_scale, np.abs(ends[1:])])
    n = sl.stop - sl.start
    jac, q_size = jac[..., :n], q_size[:n]
    aj = block_max(jac)
    v_left = mv(jac, d.q[sl].T).T
    v_scale = mv(aj, q_size.T).T + np.abs(vel[1:][sl])
    _check_jump("velocity", v_left, vel[1:][sl], v_scale, sl.start)
    # N's magnitudes: |dN_w/dq| |q_w|_size / 2 and |L| |q_u|_size + |n_0|.
    n_scale = np.zeros((7, n))
    n_scale[3:6] = 0.5 * mv(np.abs(d.dn_dq[..., sl]), q_size[:, 3:6].T)
    n_scale[:3] = mv(np.abs(terms.l_mat[..., sl]), q_size[:, :3].T) + np.abs(terms.n_0[:, sl])
    a_left = mv(jac, d.ddp_h[sl].T).T + d.n_all[sl]
    hh = d.h[sl, None]
    magnitude_h = (6 * np.abs(d.rel[sl]) / hh + 2 * np.abs(vel[:-1][sl]) + 4 * q_size) / hh
    a_scale = (mv(aj, magnitude_h.T) + n_scale).T
    c = d.check_a[sl]
    scale = a_scale + right_scale
    _check_jump("acceleration", a_left[c], right[c], scale[c], sl.start)


#: The (u | w | lam) blocks of J_r, whose generated kernels are accurate to a few ulps of
#: each block's largest entry (normwise, as the tests hold them), not of each entry.
_BLOCKS = (slice(0, 3), slice(3, 6), slice(6, 7))


def block_max(a: FloatArray) -> FloatArray:
    """|a| (k, l, n) with each entry replaced by its (u | w | lam) block's largest one:
    ``block_max(J) |x|`` bounds the rounding of ``J x`` by a normwise-accurate J."""
    out = np.empty_like(a)
    rows: tuple[slice, ...] = _BLOCKS if a.shape[0] == 7 else (slice(0, a.shape[0]),)
    cols: tuple[slice, ...] = _BLOCKS if a.shape[1] == 7 else (slice(0, a.shape[1]),)
    if a.shape[1] == 4:  # J_ur: the (w | lam) columns
        cols = (slice(0, 3), slice(3, 4))
    for r in rows:
        for c in cols:
            out[r, c] = np.abs(a[r, c]).max(axis=(0, 1))
    return out


def _tangent_sizes(terms: FitTerms, jac_ur: FloatArray, vel: FloatArray) -> FloatArray:
    """The magnitudes (n, 7) that the end tangents ``q = J^-1 v_{i+1}`` are computed from,
    as :func:`_c2_translation` computes them: ``|J_rr^-1| |v_r|`` for (w, lam) and
    ``|J_uu^-1| (|v_u| + |J_ur| |J_rr^-1| |v_r|)`` for u (``jac_ur`` (3, 4, n) from the
    generic J_r; the inverse blocks (3, 3, n) from the fit, already sliced alike)."""
    v = np.abs(vel).T
    q_r = np.concatenate([mv(block_max(terms.blocks["jww_inv"]), v[3:6]), v[6:]])
    c = mv(block_max(jac_ur), q_r)
    q_u = mv(block_max(terms.blocks["juu_inv"]), v[:3] + c)
    return np.concatenate([q_u, q_r]).T


def _curvature_terms(terms: FitTerms, q: FloatArray) -> tuple[FloatArray, FloatArray]:
    """``N_i = (D J_r(r_i)[q_i]) q_i`` (m, 7) at the fitted end tangents q (m, 7), from
    the fit's evaluator (w part ``C q_w / 2``, u part ``L q_u + n_0``), and ``dN_w/dq_w``
    (3, 3, m)."""
    qt = np.ascontiguousarray(q.T)
    n = np.zeros_like(qt)
    dn_dq = terms.curvature.rotation_jacobian(qt[3:6])
    terms.curvature.release()  # its coefficients: not needed again (memory)
    for name in ("juu", "jww"):  # nor these blocks (the check uses the inverses)
        terms.blocks.pop(name, None)
    n[3:6] = 0.5 * mv(dn_dq, qt[3:6])
    n[:3] = mv(terms.l_mat, qt[:3]) + terms.n_0
    return np.ascontiguousarray(n.T), dn_dq


def _check_jump(
    what: str, left: FloatArray, right: FloatArray, scale: FloatArray, start: int
) -> None:
    """Raise unless ``|left - right| <= JUMP_ULPS eps scale`` componentwise (rows: the
    knots ``start + 1, ...``)."""
    with np.errstate(over="ignore", invalid="ignore"):
        ratio = np.abs(left - right) / (JUMP_ULPS * _EPS * scale)
    ratio = np.where(left == right, 0.0, ratio)  # 0 / 0 where both are 0
    worst = np.where(np.isfinite(ratio), ratio, np.inf).max(axis=-1, initial=0.0)
    if worst.size and not worst.max() <= 1.0:
        k = int(np.argmax(worst))
        _failed_check(
            f"the body {what} jumps at knot {start + 1 + k} by "
            f"{float(np.abs(left - right)[k].max()):.3g}, {float(worst[k]):.3g} times the "
            f"rounding allowance ({JUMP_ULPS} eps of the magnitudes it is computed from)",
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
