"""The "c2" fit (internal): knot body velocities making the spline C^2 in SIM(3).

Piece i of the spline is ``A_i exp(p_i(t - t_i))`` with ``p_i`` the cubic Hermite of
:func:`hermite_value` through 0 and the relative log ``r_i``; :func:`c2_velocities` solves
for the knot body velocities that make the body acceleration continuous: a linear solve
for the scale, Newton's method with a line search (and, if it stalls, a continuation in
the curvature term's weight) for the rotation, one balanced linear solve for the
translation.  The tuning of these solvers is :class:`FitSettings`.  The fit's check of
its own result is in :mod:`simlie._c2check`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import NoReturn

import numpy as np
from numpy.typing import NDArray

from simlie._banded import (
    Factors,
    adjugate,
    mm,
    mv,
    tridiagonal_factor,
    tridiagonal_product,
    tridiagonal_solve,
)
from simlie._generated import hermite as _kh
from simlie._kernels import Curvature
from simlie._keyframes import safe_norm
from simlie._validate import FloatArray
from simlie.errors import ResultOverflowError, SimlieError, SplineConvergenceError

_EPS = float(np.finfo(np.float64).eps)


def hermite_value(
    r: FloatArray, v: FloatArray, q: FloatArray, s: FloatArray, t: FloatArray, h: FloatArray
) -> FloatArray:
    """c2's piece H01(s) r + h (H10(s) v + H11(s) q) at s (t = 1 - s), exactly r at s = 1
    (see SimSpline._chart); shared by the jet and the entry rows."""
    out: FloatArray = ((s * s) * (3 - 2 * s)) * r + (h * s * t) * (t * v - s * q)
    return out


@dataclass(frozen=True)
class C2Weights:
    """The scalar weights of the knot velocities' system (see :func:`c2_velocities`),
    assembled from the cubic Hermite piece's end accelerations (generated from
    ``derivations/hermite.py``: ``p''(0) = s_v v + s_q q + s_r r``, ``p''(h) = e_v v + e_q
    q + e_r r`` on each segment).  Row k reads ``lower_k J_{k-1} v_{k-1} + diag_k v_k +
    upper_k J_k^-1 v_{k+1} = prev_k r_{k-1} + next_k r_k (+ the end terms) - N_{k-1}``:

    * interior row: ``lower = e_v(h_{k-1})``, ``diag = e_q(h_{k-1}) - s_v(h_k)``, ``upper =
      -s_q(h_k)``, ``prev = -e_r(h_{k-1})``, ``next = s_r(h_k)``;
    * natural ends, ``p_0''(0) = a_0`` negated (a positive diagonal) and ``J p_{m-1}''(h) +
      N = a_m``: row 0 ``diag = -s_v``, ``upper = -s_q``, ``next = s_r``, minus ``a_0``;
      row m ``lower = e_v``, ``diag = e_q``, ``prev = -e_r``, plus ``a_m``;
    * clamped ends: row 0 and row m are ``v = given`` (``diag = 1``, no couplings).

    ``lower`` (m,) is for rows 1..m, ``upper`` and ``next`` (m,) for rows 0..m-1, ``prev``
    (m,) for rows 1..m, ``diag`` (m+1,).
    """

    lower: FloatArray
    diag: FloatArray
    upper: FloatArray
    prev: FloatArray
    next: FloatArray
    clamped: bool

    @classmethod
    def of(cls, h: FloatArray, bc: str) -> C2Weights:
        s_v, s_q, s_r, e_v, e_q, e_r = _kh.hermite_end_accelerations(h)
        lower, upper = np.array(e_v, dtype=np.float64), -s_q
        prev, nxt = -e_r, np.array(s_r, dtype=np.float64)
        diag = np.empty(h.size + 1)
        diag[1:-1] = e_q[:-1] - s_v[1:]
        clamped = bc == "clamped"
        if clamped:
            diag[0] = diag[-1] = 1.0
            upper[0] = nxt[0] = lower[-1] = prev[-1] = 0.0
        else:
            diag[0], diag[-1] = -s_v[0], e_q[-1]
        return cls(lower, diag, upper, prev, nxt, clamped)

    def blocks(
        self, jac: FloatArray, jinv: FloatArray, rev: NDArray[np.bool_]
    ) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Blocks (lower, diag, upper), entry-major (k, k, m+1), of one diagonal block of
        the system, from that block of J_r and of J_r^-1 at each segment's chart point
        (k, k, m): a segment based at its left keyframe couples ``J v_i`` into row i+1
        and ``J^-1 v_{i+1}`` into row i, one based at its right keyframe (``rev``, see
        :func:`chart_orientation`) ``J^-1 v_i`` and ``J v_{i+1}``."""
        k, m = jac.shape[0], self.lower.size
        lower, upper = np.zeros((k, k, m + 1)), np.zeros((k, k, m + 1))
        lower[..., 1:] = np.where(rev, jinv, jac) * self.lower
        upper[..., :-1] = np.where(rev, jac, jinv) * self.upper
        return lower, np.eye(k)[:, :, None] * self.diag, upper

    def rhs(self, rel: FloatArray, ends: FloatArray) -> FloatArray:
        """The right-hand side (7, m+1) without the nonlinear term, from the chart points
        (m, 7) and the end values (2, 7): given end velocities (clamped) or end body
        accelerations (natural)."""
        r = rel.T
        out = np.zeros((7, self.lower.size + 1))
        out[:, :-1] = self.next * r
        out[:, 1:] += self.prev * r
        if self.clamped:
            out[:, 0], out[:, -1] = ends[0], ends[1]
        else:
            out[:, 0] -= ends[0]
            out[:, -1] += ends[1]
        return out


@dataclass(frozen=True)
class FitSettings:
    """Tuning of the c2 fit's solvers; the defaults are what :class:`simlie.SimSpline` uses
    (tests pass others to reach the branches they guard).

    Attributes
    ----------
    newton_tol : float
        Stopping level of the Newton iteration for the rotation velocities: every residual
        component within ``newton_tol`` of the magnitudes it is computed from,
        ``|F| <= newton_tol S`` with ``S = |M| |v| + |b| + |C| |J^-1| |v| / 2`` rowwise.  A
        component of F sums 19 terms (three 3x3 block products, b, and N = C q / 2 with its
        3x3 product), so its rounding alone is below ``19 eps S`` (first order); 32 eps
        leaves room for the curvature kernel's own error (measured at most 1.3 ulps).
    armijo, min_step : float
        Armijo's sufficient-decrease constant and the smallest step of the backtracking (a
        Newton direction of a nonsingular Jacobian always admits a step of about 1e-9 or
        more unless the residual is at its rounding level already).
    direct_iter : int
        Newton iterations of the direct attempt before the continuation takes over (smooth
        motions converge in 2-5; a stalled attempt creeps along a critical point's valley).
    continuation_first, continuation_min, continuation_tol : float
        Continuation in the weight s of the curvature term: first and smallest steps in s,
        and the looser tolerance of the intermediate solves (only the last one, at s = 1,
        must be at rounding level).
    refinement_steps : int
        Steps of iterative refinement of the u velocities' solve.  The block eliminations
        do not pivot between blocks; one refinement step in working precision brings the
        componentwise backward error to rounding level (Skeel, "Iterative refinement
        implies numerical stability for Gaussian elimination", Math. Comp. 35 (1980)).
    """

    newton_tol: float = 32 * _EPS
    armijo: float = 1e-4
    min_step: float = 2.0**-30
    direct_iter: int = 30
    continuation_first: float = 0.25
    continuation_min: float = 2.0**-12
    continuation_tol: float = 1e-8
    refinement_steps: int = 2


#: The settings SimSpline fits with.
DEFAULT_SETTINGS = FitSettings()


class _RotationSystem:
    """The w rows of the knot velocities' system, ``F(v) = M v + N(J^-1 v) - b``.

    ``M`` is block tridiagonal (3x3 blocks: :meth:`C2Weights.blocks` of J_ww and its
    inverse), ``N`` the w part of the curvature terms: segment i's, quadratic in ``q_i =
    J_ww^-1 v_e`` with ``e`` the knot where its chart point is ``rho_i``
    (:class:`Orientation`), enters row e with the orientation's sign (not on a clamped
    row).  ``N`` being homogeneous of degree 2, ``N(q) = C(q) q / 2`` with ``C = dN/dq``
    (Euler), so one kernel call (:meth:`Curvature.rotation_jacobian`) gives N and F's
    Jacobian ``M + diag(sign C J_ww^-1)``.
    """

    def __init__(
        self,
        curvature: Curvature,
        weights: C2Weights,
        jb: dict[str, FloatArray],
        b: FloatArray,
        orient: Orientation,
    ) -> None:
        self.curvature, self.b, self.orient = curvature, b, orient
        self.weight = 1.0  # of N: < 1 in the continuation of _rotation_velocities
        # Clamped ends: rows "v = given", kept exact (the solves round them by the
        # couplings' eps, which their own rounding scale |v| would not allow).
        self.fixed = [0, b.shape[1] - 1] if weights.clamped else []
        self.jinv = jb["jww_inv"]
        self.blocks = weights.blocks(jb["jww"], self.jinv, orient.rev)
        # Rows over their diagonal weight (about 1/h_{k-1} + 1/h_k): all in velocity units.
        self.row_weight = 1.0 / np.abs(weights.diag)

    def project(self, v: FloatArray) -> FloatArray:
        """v with the clamped ends' velocities set to the given ones."""
        v[:, self.fixed] = self.b[:, self.fixed]
        return v

    def evaluate(self, v: FloatArray) -> tuple[FloatArray, FloatArray, FloatArray]:
        """Residual F (3, m+1), its rounding scale S (3, m+1) (the magnitudes its terms are
        computed from: :attr:`FitSettings.newton_tol`) and the Jacobian's diagonal
        additions ``sign C J_ww^-1`` (3, 3, m, one per segment, for its row e), at
        velocities v (3, m+1)."""
        o = self.orient
        with np.errstate(over="ignore", invalid="ignore"):
            v_e = v[:, o.end]
            q = mv(self.jinv, v_e)
            dn_dq = (self.weight * o.sign) * self.curvature.rotation_jacobian(q)
            f = tridiagonal_product(self.blocks, v) - self.b
            o.add_at_end(f, 0.5 * mv(dn_dq, q))
            scale = tridiagonal_product(tuple(np.abs(x) for x in self.blocks), np.abs(v))
            scale += np.abs(self.b)
            # N = C q / 2 with q = J^-1 v rounds relative to |C| |J^-1| |v|, not |N|.
            q_size = mv(np.abs(self.jinv), np.abs(v_e))
            o.add_at_end(scale, 0.5 * mv(np.abs(dn_dq), q_size))
            jac = mm(dn_dq, self.jinv)
        return f, scale, jac

    def merit(self, f: FloatArray) -> float:
        """``||W F||_2`` (W the fixed row weights; scaled, so no overflow in the squares);
        inf when F is not finite."""
        with np.errstate(over="ignore", invalid="ignore"):
            total = float(safe_norm((f * self.row_weight).reshape(1, -1))[0])
        return total if np.isfinite(total) else np.inf

    def direction(self, f: FloatArray, jac: FloatArray) -> FloatArray:
        """The Newton direction ``-(M + diag(sign C J^-1))^-1 F`` (3, m+1)."""
        lower, diag, upper = self.blocks
        full = diag.copy()
        self.orient.add_at_end(full, jac)
        return tridiagonal_solve(tridiagonal_factor(lower, full, upper), -f)


@dataclass(frozen=True)
class Orientation:
    """Which keyframe each segment's chart is based at (see :func:`chart_orientation`).

    Segment i is ``B_i exp(P_i(tau))``: based at ``A_i`` (``rev[i]`` False: ``P_i(0) =
    0``, ``P_i(h_i) = rho_i = r_i``) or at ``A_{i+1}`` (True: ``P_i(h_i) = 0``, ``P_i(0)
    = rho_i = -r_i``).  ``end`` (m,) is the knot where ``P_i = rho_i`` (i+1 or i): there
    the body velocity is ``J_r(rho_i) q_i`` with the chart tangent ``q_i = J_r(rho_i)^-1
    v_end`` (up to sign), and the curvature term ``N_i = (D J_r(rho_i)[q_i]) q_i`` enters
    row ``end`` with ``sign`` (+1 on the left side of the knot, -1 on the right; 0 on a
    clamped row, which carries no acceleration condition).
    """

    rev: NDArray[np.bool_]
    end: NDArray[np.intp]
    start: NDArray[np.intp]
    sign: FloatArray
    into_next: FloatArray
    into_this: FloatArray
    #: Set when this is the all-left retry after the smaller-keyframe orientation folded:
    #: that failure, raised if the retry's spline fails its self-check.
    folded: SplineConvergenceError | None = None

    @classmethod
    def of(
        cls, rel: FloatArray, clamped: bool, rev: NDArray[np.bool_] | None = None
    ) -> Orientation:
        m = rel.shape[0]
        rev = chart_orientation(rel) if rev is None else rev
        seg = np.arange(m)
        end = seg + 1 - rev
        sign = np.where(rev, -1.0, 1.0)
        if clamped:
            sign[(end == 0) | (end == m)] = 0.0
        # Segment i's end-row terms go to row i+1 (left-based) or row i (right-based).
        into_next = np.where(rev, 0.0, 1.0)
        return cls(rev, end, seg + rev, sign, into_next, 1.0 - into_next)

    def add_at_end(self, out: FloatArray, terms: FloatArray) -> None:
        """``out[..., end_i] += terms[..., i]`` for every segment i (out (..., m+1))."""
        out[..., 1:] += terms * self.into_next
        out[..., :-1] += terms * self.into_this


def chart_orientation(rel: FloatArray) -> NDArray[np.bool_]:
    """Which segments (m,) are based at their right keyframe: those whose relative log
    ``r_i`` (m, 7) decreases the scale (``lam < 0``).

    The chart is then always based at the segment's smaller keyframe.  Based at the
    larger one, the value near the smaller end, ``w_b + M_b V(P) P_u``, would cancel the
    base's translation and the body velocity ``J_r(r) q`` would cancel terms ``e^{|lam|}``
    times larger than itself (``J_uu(r) ~ e^{-lam} / |lam|`` for ``lam < 0``): the
    accuracy lost grows like ``e^{|lam|}`` (a log-scale step of 30 lost 6 digits, 50 all
    of them).  Based at the smaller keyframe, ``J_r(rho)`` has ``rho_lam >= 0`` and no such
    terms, and the smaller keyframe is hit exactly.  The rule is left-invariant (a left
    factor shifts every log-scale alike) and symmetric in time (reversed keyframes give
    the reversed spline).
    """
    rev: NDArray[np.bool_] = rel[:, 6] < 0
    return rev


def _worst_knot(f: FloatArray, scale: FloatArray) -> tuple[int, float]:
    """The knot whose residual is largest relative to its rounding scale, and that ratio."""
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(np.abs(f) > 0, np.abs(f) / scale, 0.0)
    ratio = np.where(np.isfinite(ratio), ratio, np.inf).max(axis=0)
    k = int(np.argmax(ratio))
    return k, float(ratio[k])


def _no_convergence(why: str, advice: str, last: _Stalled, iterations: int, tol: float) -> NoReturn:
    k, ratio = _worst_knot(last.f, last.scale)
    raise SplineConvergenceError(
        f"the knot velocities did not converge in {iterations} Newton iterations: {why}; "
        f"the largest residual is at knot {k} ({ratio:.3g} relative to the magnitudes it "
        f"is computed from, tolerance {tol:.3g}); {advice} between knots "
        f"{max(k - 1, 0)} and {k + 1}, or make the knot spacing more even there",
        iterations=iterations,
        residual=ratio,
        knot=k,
    )


class _Stalled(Exception):
    """Newton's method stopped short (internal: the caller continues or reports)."""

    def __init__(self, why: str, f: FloatArray, scale: FloatArray, iterations: int) -> None:
        super().__init__(why)
        self.why, self.f, self.scale, self.iterations = why, f, scale, iterations


def _newton(
    system: _RotationSystem, v: FloatArray, max_iter: int, tol: float, settings: FitSettings
) -> tuple[FloatArray, int]:
    """Solve ``F(v) = 0`` by Newton's method with a backtracking (Armijo) line search on
    ``||W F||^2`` from the estimate ``v`` (3, m+1); the solution and the iterations used.

    The Newton direction is a descent direction of the merit function wherever the
    Jacobian is nonsingular, so every iteration decreases it; near a solution the full
    step is taken and convergence is quadratic.  Stops when ``|F| <= tol S`` everywhere;
    raises :class:`_Stalled` at the cap, when no step decreases the merit (a critical
    point of it that is not a zero), or when the Jacobian is singular or the iterate is
    not finite.
    """
    v = system.project(v.copy())
    f, scale, jac = system.evaluate(v)
    phi = system.merit(f)
    if not np.isfinite(phi) or not np.isfinite(scale).all():
        k = int(np.argmax(~np.isfinite(f).all(axis=0) | ~np.isfinite(scale).all(axis=0)))
        raise ResultOverflowError(
            f"the c2 fit's acceleration terms overflow float64 at knot {k} (the "
            "velocities there, from the keyframes' motion or the end values, are too large)"
        )
    for iteration in range(max_iter + 1):
        if _worst_knot(f, scale)[1] <= tol:
            return v, iteration
        if iteration == max_iter:
            break
        try:
            step = system.direction(f, jac)
        except SimlieError:
            raise _Stalled("the Newton matrix is singular", f, scale, iteration) from None
        if not np.isfinite(step).all():
            raise _Stalled("the Newton step overflows", f, scale, iteration)
        t = 1.0
        while True:
            trial = system.project(v + t * step)
            f_t, scale_t, jac_t = system.evaluate(trial)
            phi_t = system.merit(f_t)
            if phi_t <= (1 - settings.armijo * t) * phi:
                break
            t /= 2
            if t < settings.min_step:
                raise _Stalled("no step decreases the residual", f, scale, iteration + 1)
        v, f, scale, jac, phi = trial, f_t, scale_t, jac_t, phi_t
    raise _Stalled(f"the cap max_iter={max_iter} was reached", f, scale, max_iter)


def _rotation_velocities(
    system: _RotationSystem, first: FloatArray, max_iter: int, settings: FitSettings
) -> tuple[FloatArray, int]:
    """The rotation velocities and the Newton iterations used (at most ``max_iter``).

    Newton from ``first`` (the solution without N).  If that stalls at a critical point
    of the merit function, a continuation ``M v + s N - b = 0`` from s = 0 (where
    ``first`` is the unique solution, M being block diagonally dominant) to s = 1, each
    step a Newton solve from the last solution, the step in s divided by 4 when one
    stalls: it follows the branch of solutions while its Jacobian stays nonsingular.
    :class:`SplineConvergenceError` when the iterations run out or the step in s falls
    below ``settings.continuation_min`` (the branch folds).
    """
    try:
        return _newton(
            system, first, min(max_iter, settings.direct_iter), settings.newton_tol, settings
        )
    except _Stalled as exc:
        used, last = exc.iterations, exc
    s, ds, v = 0.0, settings.continuation_first, first
    s_prev, v_prev = 0.0, first
    while used < max_iter and ds >= settings.continuation_min:
        target = min(1.0, s + ds)
        system.weight = target
        tol = settings.newton_tol if target == 1.0 else settings.continuation_tol
        # Secant predictor along the branch (the last two solutions), then Newton.
        guess = v if s == s_prev else v + (target - s) / (s - s_prev) * (v - v_prev)
        try:
            v_new, it = _newton(system, guess, max_iter - used, tol, settings)
        except _Stalled as exc:
            used, last, ds = used + exc.iterations, exc, ds / 4
            continue
        used += it
        s_prev, v_prev = s, v
        s, v, ds = target, v_new, min(2 * ds, 0.5)
        if s == 1.0:
            return v, used
    system.weight = 1.0
    if used >= max_iter:
        why = f"the cap max_iter={max_iter} was reached"
        advice = "raise max_iter, or insert a keyframe"
    else:
        why = f"{last.why} at every step in s"
        advice = "insert a keyframe"
    if s > 0 or used > last.iterations:
        why += " (Newton's method, then a continuation in the curvature term's weight s, "
        why += f"reached s = {s:.4g} of 1)"
    _no_convergence(why, advice, last, used, settings.newton_tol)


def _factor_or_fail(blocks: tuple[FloatArray, ...], what: str) -> Factors:
    try:
        return tridiagonal_factor(*blocks)
    except SimlieError as exc:
        raise SplineConvergenceError(
            f"the {what} knot velocities' linear system is singular ({exc}); insert "
            "keyframes or make the knot spacing more even"
        ) from None


def _linear_solve(blocks: tuple[FloatArray, ...], rhs: FloatArray, what: str) -> FloatArray:
    """A linear block-tridiagonal solve of the fit, its failures as SplineConvergenceError."""
    try:
        x = tridiagonal_solve(tridiagonal_factor(*blocks), rhs)
    except SimlieError as exc:
        raise SplineConvergenceError(
            f"the {what} knot velocities' linear system is singular ({exc}); insert "
            "keyframes or make the knot spacing more even"
        ) from None
    if not np.isfinite(x).all():
        k = int(np.flatnonzero(~np.isfinite(x).all(axis=0))[0])
        raise ResultOverflowError(f"the {what} knot velocities overflow float64 (knot {k})")
    return x


def c2_velocities(
    rel: FloatArray,
    h: FloatArray,
    bc: str,
    end_values: FloatArray,
    max_iter: int,
    settings: FitSettings = DEFAULT_SETTINGS,
) -> tuple[FloatArray, FloatArray, Orientation, int, Curvature]:
    """Knot body velocities (m+1, 7) making the body acceleration continuous, the chart
    tangents ``q_i`` (m, 7) at the pieces' far ends, the pieces' orientation, the
    Newton iterations used and the curvature evaluator at the chart points (its
    coefficients computed: the self-check reuses them).

    Piece i is ``B_i exp(P_i)`` with ``P_i`` a cubic Hermite in its chart: based at the
    segment's smaller keyframe (:func:`chart_orientation`), ``P_i`` is 0 there with
    derivative the body velocity of that knot, and ``rho_i = +-r_i`` at the other knot e
    (:class:`Orientation`), with derivative ``+-q_i``, ``q_i = J_i^-1 v_e`` (``J_i =
    J_r(rho_i)``; so the body velocity is continuous).  Body acceleration: ``P_i''`` at
    the base knot, ``J_i P_i'' + N_i`` at knot e, ``N_i = (D J_i[q_i]) q_i`` (even in
    q).  Equating the two sides at interior knot k gives (the Hermite weights, generated
    in ``derivations/hermite.py``, are symmetric under reversal)
    ``2/h_{k-1} L_{k-1} v_{k-1} + (4/h_{k-1} + 4/h_k) v_k + 2/h_k U_k v_{k+1}
    = 6 r_{k-1}/h_{k-1}^2 + 6 r_k/h_k^2 - N_{k-1} + N_k`` with ``L = J``, ``U = J^-1`` and
    only ``N_{k-1}`` for a left-based piece, ``L = J^-1``, ``U = J`` and only ``N_k`` for a
    right-based one (:meth:`C2Weights.blocks`, :class:`Orientation`; ``J r = r``).

    J_r is block triangular, ``[[J_uu, J_ur], [0, J_ww (+) 1]]``: the w rows involve w
    only, the lam rows lam only; N's w part depends on w' only and its lam part is 0.  So
    the lam velocities solve a linear tridiagonal system, and the w velocities a nonlinear
    system of their own, solved by Newton's method with a line search
    (:func:`_rotation_velocities`) from the solution without N.  The u part of N is affine in
    q's u part, ``L q_u + n_0`` with L and n_0 fixed by (w, lam), so the u velocities then
    solve one linear system (3x3 blocks).  The fit never forms the 7x7 J_r: only its
    diagonal blocks and J_ur times the (w, lam) velocities
    (:meth:`Curvature.jacobian_blocks`, :meth:`Curvature.jacobian_ur`).
    """
    orient = Orientation.of(rel, bc == "clamped")
    try:
        return _oriented_velocities(orient, rel, h, bc, end_values, max_iter, settings)
    except SplineConvergenceError as exc:
        if not orient.rev.any():
            raise
        folded = exc
    # The mixed orientation's rotation system can fold on uneven knots (a knot that is a
    # local maximum of the scale carries two curvature terms of opposite sign): retry with
    # every piece based at its left keyframe, whose spline the self-check (_c2check) then
    # accepts only where the scale steps are small enough for it to be right.
    left = Orientation.of(rel, bc == "clamped", np.zeros(rel.shape[0], dtype=bool))
    left = dataclasses.replace(left, folded=folded)
    try:
        return _oriented_velocities(left, rel, h, bc, end_values, max_iter, settings)
    except SplineConvergenceError:
        raise folded from None


def _oriented_velocities(
    orient: Orientation,
    rel: FloatArray,
    h: FloatArray,
    bc: str,
    end_values: FloatArray,
    max_iter: int,
    settings: FitSettings,
) -> tuple[FloatArray, FloatArray, Orientation, int, Curvature]:
    """:func:`c2_velocities` with the pieces' orientation given."""
    m = rel.shape[0]
    rho = np.where(orient.rev[:, None], -rel, rel)
    curvature = Curvature(rho)
    jb = curvature.jacobian_blocks()
    weights = C2Weights.of(h, bc)
    rhs0 = weights.rhs(rel, end_values)
    ones = np.ones((1, 1, m))
    # lam: N has no lam part and the lam rows involve lam only, a linear solve.
    vel_lam = _linear_solve(weights.blocks(ones, ones, orient.rev), rhs0[6:7], "scale")
    system = _RotationSystem(curvature, weights, jb, rhs0[3:6], orient)
    del jb["jww"]  # in the system's blocks now (memory)
    first = _linear_solve(system.blocks, rhs0[3:6], "rotation")  # N = 0
    try:
        vel_w, iterations = _rotation_velocities(system, first, max_iter, settings)
    except SplineConvergenceError as exc:
        raise _with_domain(exc, h, end_values if bc == "clamped" else None, rel) from None
    del system, first  # its blocks (memory: the fit's peak is in the u solve next)
    if bc == "clamped":  # the given end velocities exactly (the solves round them)
        vel_w[:, [0, -1]] = end_values[:, 3:6].T
        vel_lam[:, [0, -1]] = end_values[:, 6:].T
    vel_r = np.concatenate([vel_w, vel_lam])
    vel_u, tangents = _c2_translation(
        rhs0[:3], weights, orient, vel_r, (curvature, jb), settings.refinement_steps
    )
    return np.concatenate([vel_u, vel_r]).T, tangents.T, orient, iterations, curvature


#: The largest ratio of neighbouring knot spacings, and of a clamped end velocity's
#: turn over its piece to the piece's own rotation, on which the fit is tested to
#: converge (tests/test_interpolate.py's domain, tests/test_spline_domain.py).
SUPPORTED_SPACING_RATIO, SUPPORTED_END_TURN = 1e3, 1e3


def _with_domain(
    exc: SplineConvergenceError, h: FloatArray, clamped: FloatArray | None, rel: FloatArray
) -> SplineConvergenceError:
    """``exc`` with what of the input lies outside the domain the fit is tested on, at
    the knot it names: neighbouring spacings in a ratio above ``SUPPORTED_SPACING_RATIO``,
    or clamped end velocities turning ``SUPPORTED_END_TURN`` times more over their piece
    than the piece's rotation (the curvature term, quadratic in them, then dominates)."""
    k, m = exc.knot if exc.knot is not None else 0, h.size
    notes = []
    near = h[max(k - 2, 0) : min(k + 2, m)]
    ratio = float(near.max() / near.min())
    if ratio > SUPPORTED_SPACING_RATIO:
        notes.append(
            f"the knot spacings near knot {k} differ by a ratio of {ratio:.3g} (from "
            f"{near.min():.3g} to {near.max():.3g}); the c2 fit is tested to converge for "
            f"neighbouring ratios up to {SUPPORTED_SPACING_RATIO:.0e}: insert keyframes to "
            "make the spacing more gradual, or use method='paper'"
        )
    if clamped is not None:
        for end, seg in ((0, 0), (1, m - 1)):
            turn = float(np.abs(clamped[end, 3:6]).max() * h[seg])
            own = max(float(np.linalg.norm(rel[seg, 3:6])), 1.0)
            if turn > SUPPORTED_END_TURN * own:
                notes.append(
                    f"the clamped velocity at the {'first' if end == 0 else 'last'} knot "
                    f"turns {turn:.3g} rad over its piece, whose keyframes differ by "
                    f"{own:.3g} rad at most: give end velocities of the motion's size "
                    "(|r| / h), or bc='natural'"
                )
    if not notes:
        return exc
    # Out of the domain, more iterations are not the remedy.
    message = str(exc).replace("raise max_iter, or ", "")
    return SplineConvergenceError(
        f"{message}; outside the tested domain: {'; '.join(notes)}",
        iterations=exc.iterations,
        residual=exc.residual,
        knot=exc.knot,
    )


def _log_sizes(blocks: FloatArray) -> FloatArray:
    """``ln |det B|^(1/3)`` (n,) of 3x3 blocks (3, 3, n), overflow-free (scaled first)."""
    big = np.abs(blocks).max(axis=(0, 1))
    _, det = adjugate(blocks / big)
    out: FloatArray = np.log(big) + np.log(np.abs(det)) / 3
    return out


def _balanced_solve(
    blocks: tuple[FloatArray, ...], rhs: FloatArray, log_sizes: FloatArray, refinement_steps: int
) -> FloatArray:
    """The u velocities' block-tridiagonal solve, balanced (the blocks are scaled in
    place): unknown k scaled by c_k and row k by 1/c_k, with ``c_k / c_{k-1} = |det
    L_k|^(1/3)`` (``log_sizes``, :func:`_log_sizes` of the lower couplings' u blocks,
    ``J_uu(rho_{k-1})`` or its inverse by the piece's orientation).

    The couplings' sizes follow the pieces' log-scale steps (``J_uu(rho) ~ 1 / rho_lam``
    for large ``rho_lam``, its inverse ``~ rho_lam``), and the u velocities differ
    between knots by the keyframes' scales (a body velocity at a keyframe e^50 times
    smaller is e^50 times larger).  Unbalanced, the elimination's rounding, relative
    to the largest velocities, swamps the small ones; balanced, the couplings are
    blocks of size ~1 and the system is block diagonally dominant as the rotation one.
    """
    lower, diag, upper = blocks
    # Any positive scaling is exact algebra (only the rounding changes); clipped, so
    # that long motions (whose log c_k drifts) keep c_k and v_k / c_k representable.
    log_c = np.concatenate([[0.0], np.cumsum(log_sizes)])
    c = np.exp(np.clip(log_c - (log_c.max() + log_c.min()) / 2, -300, 300))
    lower *= np.concatenate([[1.0], c[:-1] / c[1:]])  # in place: the caller's blocks
    upper *= np.concatenate([c[1:] / c[:-1], [1.0]])
    scaled = (lower, diag, upper)
    b = rhs / c
    factors = _factor_or_fail(scaled, "translation")
    y = tridiagonal_solve(factors, b)
    for _ in range(refinement_steps):  # see FitSettings.refinement_steps
        if not np.isfinite(y).all():
            break
        y += tridiagonal_solve(factors, b - tridiagonal_product(scaled, y))
    with np.errstate(over="ignore"):
        out: FloatArray = y * c
    if not np.isfinite(out).all():
        raise ResultOverflowError("the translation knot velocities overflow float64")
    return out


def _require_finite_segments(terms: tuple[FloatArray, ...]) -> None:
    """Raise ResultOverflowError naming the first segment (last axis) where a term of
    the u system is not finite: its Jacobian and curvature blocks grow like e^{|lam|} of
    the segment's relative log, so a log-scale step near ln(max) overflows them."""
    bad = np.zeros(terms[0].shape[-1], dtype=bool)
    for term in terms:
        bad |= ~np.isfinite(term.reshape(-1, term.shape[-1])).all(axis=0)
    if bad.any():
        k = int(np.flatnonzero(bad)[0])
        raise ResultOverflowError(
            f"the c2 fit's translation system overflows float64 at segment {k} (keyframes "
            f"{k} and {k + 1}: their log-scale step is too large for it); method='paper' "
            "fits such keyframes"
        )


def _c2_translation(
    rhs0: FloatArray,
    weights: C2Weights,
    orient: Orientation,
    vel_r: FloatArray,
    kernels: tuple[Curvature, dict[str, FloatArray]],
    refinement_steps: int,
) -> tuple[FloatArray, FloatArray]:
    """The u knot velocities (3, m+1) from the (w, lam) ones (4, m+1) and the chart
    tangents ``q_i = J_i^-1 v_e`` (7, m): the u rows of the system of
    :func:`c2_velocities` with ``N_u = L q_u + n_0`` are linear in the u velocities
    (3x3 blocks).

    With ``J_i^-1 = [[J_uu^-1, -J_uu^-1 J_ur J_rr^-1], [0, J_rr^-1]]`` (block triangular),
    ``q_r = J_rr^-1 v_r`` and ``q_u = J_uu^-1 (v_u - c)``, ``c = J_ur q_r`` (at knot e);
    the (w, lam) velocities enter the u rows through ``J_ur v_r`` (at the base knot, in
    the J coupling) and ``c`` (in the J^-1 coupling and N); ``kernels`` the curvature
    evaluator at the chart points and its Jacobian blocks."""
    curvature, jb = kernels
    o = orient
    juu, juu_inv = jb["juu"], jb["juu_inv"]
    v_e = vel_r[:, o.end]
    q_r = np.concatenate([mv(jb["jww_inv"], v_e[:3]), v_e[3:]])
    l_mat, n_0, j_ur_q = curvature.translation_affine(q_r, v_e)
    j_ur_v = curvature.jacobian_ur(vel_r[:, o.start])
    c = mv(juu_inv, j_ur_q)
    _require_finite_segments((l_mat, n_0, j_ur_v, c))
    lower, diag, upper = weights.blocks(juu, juu_inv, o.rev)
    log_sizes = _log_sizes(np.where(o.rev, juu_inv, juu))
    del juu, jb["juu"]  # in the blocks now (memory: the fit's peak is in the solve)
    rhs = rhs0.copy()
    # J v_start into row e (weights 2/h: lower into row i+1, upper into row i), and
    # J^-1 v_e into the base row (the clamped ends' weights are 0).
    fwd, rev = o.into_next, o.into_this
    rhs[:, 1:] -= weights.lower * (fwd * j_ur_v - rev * c)
    rhs[:, :-1] -= weights.upper * (rev * j_ur_v - fwd * c)
    # sign N_i = sign (L_i (J_uu^-1 v_u,e - c_i) + n_0,i) on row e.
    o.add_at_end(diag, o.sign * mm(l_mat, juu_inv))
    o.add_at_end(rhs, -o.sign * (n_0 - mv(l_mat, c)))
    vel_u = _balanced_solve((lower, diag, upper), rhs, log_sizes, refinement_steps)
    if weights.clamped:  # the given end velocities exactly (the solve rounds them)
        vel_u[:, [0, -1]] = rhs0[:, [0, -1]]
    q_u = mv(juu_inv, vel_u[:, o.end]) - c
    return vel_u, np.concatenate([q_u, q_r])
