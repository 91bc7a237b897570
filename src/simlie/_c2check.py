"""The c2 fit's check of its own result (internal), O(m): keyframes hit, body velocity
and acceleration continuous at every knot to rounding, each measured at the knot's own
magnitudes, else SplineConvergenceError naming the knot."""

from __future__ import annotations

from typing import TYPE_CHECKING, NoReturn

import numpy as np
from numpy.typing import NDArray

from simlie._banded import mv
from simlie._kernels import Curvature, generated_jacobian, segment_chunks
from simlie._keyframes import keyframe_errors, other_weights, scale_and_rotation
from simlie._validate import FloatArray
from simlie.errors import SplineConvergenceError

if TYPE_CHECKING:
    from simlie.interpolate import SimSpline

_EPS = float(np.finfo(np.float64).eps)


#: The keyframe error allowed (the measure of :func:`simlie._keyframes.keyframe_errors`,
#: with the other keyframe's translation weighted by :func:`other_weights`), before the
#: allowance ``LAM_ULPS eps |rho_lam|`` for the chart point's log-scale: ``rho_lam`` is a
#: float, so ``e^{rho_lam}`` is off by up to half an ulp of ``rho_lam`` (``eps |rho_lam|
#: / 2``) however it is computed, and ``rho_lam`` has passed through three such roundings
#: (the difference of the keyframes' log-scales, the relative transform's scale, its log):
#: 3/2, taken as 2.
KEYFRAME_TOL, LAM_ULPS = 1e-13, 2.0

#: Rounding allowance, in units of eps, on the jumps of body velocity and acceleration
#: at a knot relative to the knot's magnitudes (:func:`velocity_scales`,
#: :func:`acceleration_scales`).  One side of each knot is a piece's base, where the
#: velocity and acceleration are P' and P'' (3-term sums); the other is the far end of the
#: other piece, ``J_r(rho) q`` and ``J_r(rho) P'' + N`` with ``rho_lam >= 0`` (no terms
#: larger than the knot's magnitudes, :func:`simlie._c2fit.chart_orientation`), whose
#: kernels are accurate to a few ulps normwise, plus the solves' rounding (the Newton
#: tolerance, 32 eps of the rows' magnitudes).  The accelerations' allowance grows by
#: ``1 + |rho_lam| / LAM_SPREAD`` with the largest log-scale step at the knot: measured,
#: not derived (400 random cases, steps 0 to 650 and spacing ratios to 10^3: worst
#: acceleration jumps 23, 47, 90 and 545 eps of the knot's magnitude at steps <= 50, 100,
#: 300 and 650, against allowances 64 to 128, 264, 664 and 1364; velocities <= 3 eps).
JUMP_ULPS, LAM_SPREAD = 64, 32.0


def velocity_scales(vel: FloatArray, rel: FloatArray, h: FloatArray) -> FloatArray:
    """Per knot (m+1,), the magnitude its body velocity is computed at: ``|v_k| +
    max(|r| / h)`` over the knot's pieces (2-norms of the 7-vectors; the chord term is
    the size of the right-hand side the velocities are solved from)."""
    chord = _norm(rel) / h
    out = _norm(vel)
    out[:-1] += chord
    out[1:] = np.maximum(out[1:], _norm(vel[1:]) + chord)
    return out


def acceleration_scales(
    vel: FloatArray, rel: FloatArray, h: FloatArray, s_v: FloatArray
) -> FloatArray:
    """Per knot (m+1,), the part of the magnitude its body acceleration is computed at
    that the fit fixes, ``S_k (1/h_{k-1} + 1/h_k) + |v_k,(w, lam)| S_k`` with ``S_k`` of
    :func:`velocity_scales` (``s_v``), times :func:`lam_spread`; the check adds the
    limits' own norm ``|a_k|`` (times the spread): P'' sums terms ``v / h`` and ``r /
    h^2``, the curvature term is bilinear in the rotation-scale velocity and the whole
    velocity."""
    inv_h = np.zeros_like(s_v)
    inv_h[:-1] += 1 / h
    inv_h[1:] += 1 / h
    out: FloatArray = (s_v * inv_h + _norm(vel[:, 3:]) * s_v) * lam_spread(rel)
    return out


def _norm(x: FloatArray) -> FloatArray:
    """2-norms along the last axis, overflow-free (scaled by the largest entry)."""
    big = np.abs(x).max(axis=-1)
    safe = np.where(big > 0, big, 1.0)
    out: FloatArray = big * np.linalg.norm(x / safe[..., None], axis=-1)
    return out


def check_c2_fit(
    spline: SimSpline,
    keys: FloatArray,
    ends: FloatArray,
    vel: FloatArray,
    rel: FloatArray,
    far_n: FloatArray | None = None,
) -> None:
    """The c2 fit's check of its own result, O(m), on the spline's own evaluation
    (:meth:`SimSpline._chart`, :meth:`SimSpline._group`: the one-sided limits a user
    gets); raises SplineConvergenceError naming the knot unless

    * every keyframe is hit by both one-sided limits within ``KEYFRAME_TOL + LAM_ULPS
      eps |rho_lam|`` in the measure of :func:`keyframe_errors` (translation relative to
      the keyframe's and, weighted by :func:`other_weights`, the other keyframe's), plus
      twice the two keyframes' orthogonality defects (keyframes within ``tol`` of SIM(3)
      are fitted through their nearest similarities);
    * at every knot k, both one-sided body velocities equal the fitted ``v_k`` within
      ``JUMP_ULPS eps S_k`` (2-norm, :func:`velocity_scales`), and the one-sided body
      accelerations agree with each other (interior knots) or with the end condition
      (``bc`` natural or acceleration) within ``JUMP_ULPS eps`` of
      :func:`acceleration_scales`.

    The magnitudes are the knot's own, not the largest of the spline's: a log-scale step
    of 50 between keyframes makes the body u velocities 1e20 times larger at one knot
    than at its neighbour, and a measure relative to the largest hides every jump at the
    smaller one.

    ``keys``, ``ends``, the knot velocities ``vel`` (m+1, 7) and relative logs ``rel``
    (m, 7) are those of the fit's world (:func:`simlie.interpolate.translation_unit`),
    where the limits are evaluated.  At a piece's base the limits are P' and P''
    (``J_r(0) = I``, ``N = 0``); at its far end ``J_r(rho) P'`` and ``J_r(rho) P'' + N``
    with the generic J_r kernel at the spline's own P', P'', and ``N`` (m, 7) the fit's
    curvature terms at the far-end tangents (:func:`simlie._c2fit.c2_velocities`: their
    kernels' coefficients are the fit's, and the generic contraction would double the
    fit's time; when not given, computed here from the stored tangents by
    :func:`_far_curvature`).
    """
    h = spline._h
    if far_n is None:
        far_n = _far_curvature(spline, vel)
    m = h.size
    lam, _, rot = scale_and_rotation(keys)
    defect = np.abs(np.einsum("nij,njk->nik", rot, np.moveaxis(rot, -1, -2)) - np.eye(3))
    defect = defect.max(axis=(1, 2))
    if spline.bc == "clamped":
        for k, given in ((0, ends[0]), (m, ends[1])):
            if not np.array_equal(vel[k], given):
                _failed_check(f"the clamped velocity at knot {k} is not the one given", k, 1.0)
    s_v = velocity_scales(vel, rel, h)
    acc_scales = (acceleration_scales(vel, rel, h, s_v), lam_spread(rel))
    for sl in segment_chunks(m, 4):
        seg = np.arange(sl.start, min(sl.stop + 1, m))  # and the next piece's start
        start = _limits(spline, seg, np.zeros(seg.size), far_n)
        end = _limits(spline, seg[: sl.stop - sl.start], h[sl], far_n)
        here, after = np.arange(sl.start, sl.stop), np.arange(sl.start + 1, sl.stop + 1)
        allowed = KEYFRAME_TOL + LAM_ULPS * _EPS * np.abs(rel[sl, 6])
        allowed += 2 * (defect[here] + defect[after])
        weights = other_weights(lam[here], lam[after])
        _check_keys(start[0][: here.size], keys[here], keys[after], weights[0], allowed, here)
        _check_keys(end[0], keys[after], keys[here], weights[1], allowed, after)
        _check_jump("velocity", start[1][: here.size], vel[here], s_v[here], here)
        _check_jump("velocity", end[1], vel[after], s_v[after], after)
        _check_accelerations(spline, (start[2], end[2]), (here, after), ends, acc_scales)


def _far_curvature(spline: SimSpline, vel: FloatArray) -> FloatArray:
    """``N_i = (D J_r(rho_i)[q_i]) q_i`` (m, 7) at the far-end tangents ``q_i = P_i'`` there
    (even in q): w part ``C q_w / 2``, u part ``L q_u + n_0`` (:class:`Curvature`'s split
    kernels, with the body velocity ``J_r q``'s (w, lam) part, the fitted one at the far
    knot, signed as q)."""
    rev = spline._reversed
    q = np.ascontiguousarray(spline._coef[:, 2].T)  # the far-end tangents as stored
    curvature = Curvature(spline._coef[:, 0])
    far_knot = np.arange(rev.size) + 1 - rev
    body = vel[far_knot].T * np.where(rev, -1.0, 1.0)
    n = np.zeros_like(q)
    n[3:6] = 0.5 * mv(curvature.rotation_jacobian(q[3:6]), q[3:6])
    l_mat, n_0, _ = curvature.translation_affine(q[3:], np.ascontiguousarray(body[3:]))
    n[:3] = mv(l_mat, q[:3]) + n_0
    curvature.release()
    return np.ascontiguousarray(n.T)


def _limits(
    spline: SimSpline, seg: NDArray[np.intp], tau: FloatArray, far_n: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """Value (n, 4, 4), body velocity and acceleration (n, 7) of pieces ``seg`` at local
    times ``tau`` (0 or h), from the spline's own chart jet: P' and P'' at the piece's
    base, ``J_r(rho) P'`` and ``J_r(rho) P'' + N`` (``far_n``, (m, 7)) at its far end."""
    p, dp, ddp = spline._chart(seg, tau)
    far = (tau > 0) != spline._reversed[seg]
    v, a = dp.copy(), ddp.copy()
    if far.any():
        jac = generated_jacobian(p[far], inverse=False)
        v[far] = np.einsum("nij,nj->ni", jac, dp[far])
        a[far] = np.einsum("nij,nj->ni", jac, ddp[far]) + far_n[seg[far]]
    return spline._group(seg, tau, world=False), v, a


def _check_accelerations(
    spline: SimSpline,
    acc: tuple[FloatArray, FloatArray],
    knots: tuple[NDArray[np.intp], NDArray[np.intp]],
    ends: FloatArray,
    scales: tuple[FloatArray, FloatArray],
) -> None:
    """The acceleration bullet of :func:`check_c2_fit` at the knots after the pieces
    ``knots[0]`` (their right-limit accelerations ``acc[0]``, one piece more when there
    is one) and at the first knot."""
    right, left = acc
    here, after = knots
    m, n = scales[0].size - 1, after.size
    natural = spline.bc != "clamped"
    if here[0] == 0 and natural:  # the first knot's end condition
        _compare_acc(right[:1], ends[:1], np.zeros(1, dtype=np.intp), scales)
    inner = n if right.shape[0] > n else n - 1  # knots with a right limit in this chunk
    if inner:
        _compare_acc(left[:inner], right[1 : inner + 1], after[:inner], scales)
    if after[-1] == m and natural:
        _compare_acc(left[-1:], ends[1:], after[-1:], scales)


def _compare_acc(
    left: FloatArray,
    right: FloatArray,
    knots: NDArray[np.intp],
    scales: tuple[FloatArray, FloatArray],
) -> None:
    """The acceleration jump check at ``knots`` (``scales``: :func:`acceleration_scales`
    and :func:`lam_spread` at every knot)."""
    fixed, spread = scales
    acc = np.maximum(_norm(left), _norm(right))
    _check_jump("acceleration", left, right, fixed[knots] + acc * spread[knots], knots)


def lam_spread(rel: FloatArray) -> FloatArray:
    """Per knot (m+1,), ``1 + max |r_lam| / LAM_SPREAD`` over its pieces (see
    ``JUMP_ULPS``)."""
    step = np.abs(rel[:, 6])
    out = np.ones(rel.shape[0] + 1)
    out[:-1] = np.maximum(out[:-1], 1 + step / LAM_SPREAD)
    out[1:] = np.maximum(out[1:], 1 + step / LAM_SPREAD)
    return out


def _check_keys(
    values: FloatArray,
    keys: FloatArray,
    other: FloatArray,
    weight: FloatArray,
    allowed: FloatArray,
    knots: NDArray[np.intp],
) -> None:
    """Raise unless the limits ``values`` (n, 4, 4) hit ``keys`` within ``allowed``."""
    err = keyframe_errors(values, keys, other, weight)
    bad = np.flatnonzero(~(err <= allowed))
    if bad.size:
        k = int(bad[np.argmax(err[bad])]) if np.isfinite(err[bad]).all() else int(bad[0])
        _failed_check(
            f"keyframe {int(knots[k])} is missed by {err[k]:.3g} (allowed {allowed[k]:.3g})",
            int(knots[k]),
            float(err[k]),
        )


def _check_jump(
    what: str, left: FloatArray, right: FloatArray, scale: FloatArray, knots: NDArray[np.intp]
) -> None:
    """Raise unless ``|left - right| <= JUMP_ULPS eps scale`` (2-norm per knot; rows
    of ``left``, ``right`` (n, 7) at ``knots`` (n,))."""
    with np.errstate(over="ignore", invalid="ignore"):
        ratio = _norm(left - right) / (JUMP_ULPS * _EPS * scale)
    ratio = np.where((left == right).all(axis=-1), 0.0, ratio)  # 0 / 0 where both are 0
    worst = np.where(np.isfinite(ratio), ratio, np.inf)
    if worst.size and not worst.max() <= 1.0:
        k = int(np.argmax(worst))
        _failed_check(
            f"the body {what} jumps at knot {int(knots[k])} by "
            f"{float(_norm(left - right)[k]):.3g}, {float(worst[k]):.3g} times the "
            f"rounding allowance ({JUMP_ULPS} eps of the knot's magnitude "
            f"{float(scale[k]):.3g})",
            int(knots[k]),
            float(worst[k]),
        )


def _failed_check(what: str, knot: int, measure: float) -> NoReturn:
    raise SplineConvergenceError(
        f"the c2 fit failed its own check: {what}; the spline is not returned (please "
        "report this input; method='paper' is an alternative)",
        residual=measure,
        knot=knot,
    )
