"""simlie.interpolate: the three methods, their measured continuity, errors and warnings."""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest
import reference
from scipy.interpolate import CubicSpline
from spline_helpers import (
    EPS,
    METHODS,
    junction_keys,
    random_keys,
    rz,
)

import simlie
from simlie import right_jacobian
from simlie._kernels import body_jet, curvature
from simlie.errors import HalfTurnWarning, KnotError, OutOfRangeError
from simlie.interpolate import SimSpline, choose_logs, de_boor_points, diagnostics

# ---------------------------------------------------------------------------
# The differential of exp (the engine of velocities, accelerations and "c2")


def _jr_mp(xi: np.ndarray) -> mp.matrix:
    """J_r from its definition sum (-ad)^k/(k+1)! at 50 digits (ad from [X, Y] of 4x4s)."""
    with mp.workdps(50):
        x = reference.to_mp(simlie.hat(xi))
        basis = [reference.to_mp(simlie.hat(np.eye(7)[k])) for k in range(7)]

        def vee_mp(a: mp.matrix) -> list:
            return [a[0, 3], a[1, 3], a[2, 3], a[2, 1], a[0, 2], a[1, 0], a[0, 0]]

        cols = []
        for b in basis:
            term, total = b, b
            for k in range(1, 80):
                term = -(x * term - term * x) / (k + 1)
                total = total + term
            cols.append(vee_mp(total))
        return mp.matrix([[cols[j][i] for j in range(7)] for i in range(7)])


@pytest.mark.parametrize("scale", [1e-9, 0.3, 1.0, 3.0])
def test_right_jacobian_against_series(scale: float) -> None:
    rng = np.random.default_rng(int(scale * 1e3) % 97)
    for _ in range(3):
        xi = rng.normal(size=7) * scale
        got = right_jacobian(xi)
        ref = _jr_mp(xi)
        assert reference.rel_err(got, ref) < 64 * EPS


def test_right_jacobian_large_translation() -> None:
    xi = np.array([3e6, -1e6, 2e5, 0.4, -1.1, 0.7, 0.2])
    assert reference.rel_err(right_jacobian(xi), _jr_mp(xi)) < 64 * EPS


def test_body_jet_matches_group_derivative() -> None:
    """v = vee(c^-1 c') and a = v' for c(t) = exp(P(t)), by mpmath differentiation."""
    rng = np.random.default_rng(3)
    p0, p1, p2 = rng.normal(size=(3, 7))
    v, a = body_jet(p0, p1, 2 * p2)
    with mp.workdps(40):

        def vel(t: mp.mpf) -> mp.matrix:
            x = reference.to_mp(simlie.hat(p0)) + t * reference.to_mp(simlie.hat(p1))
            x = x + t * t * reference.to_mp(simlie.hat(p2))
            dx = reference.to_mp(simlie.hat(p1)) + 2 * t * reference.to_mp(simlie.hat(p2))
            big = mp.matrix(8, 8)
            for i in range(4):
                for j in range(4):
                    big[i, j] = big[i + 4, j + 4] = x[i, j]
                    big[i, j + 4] = dx[i, j]
            e = mp.expm(big)
            c = mp.matrix([[e[i, j] for j in range(4)] for i in range(4)])
            dc = mp.matrix([[e[i, j + 4] for j in range(4)] for i in range(4)])
            w = mp.inverse(c) * dc
            return mp.matrix([w[0, 3], w[1, 3], w[2, 3], w[2, 1], w[0, 2], w[1, 0], w[0, 0]])

        ref_v = vel(mp.mpf(0))
        ref_a = mp.diff(lambda t: vel(t)[0], 0), None
        ref_a = mp.matrix([mp.diff(lambda t, k=k: vel(t)[k], 0) for k in range(7)])
    assert reference.rel_err(v, ref_v) < 64 * EPS
    assert reference.rel_err(a, ref_a) < 1e-13


# ---------------------------------------------------------------------------
# Section VI as published


def test_de_boor_spline_matches_cubic_spline() -> None:
    """Gallier's de Boor system gives the unique C^2 interpolant (scipy's CubicSpline)."""
    rng = np.random.default_rng(7)
    t = np.cumsum(rng.uniform(0.3, 2.0, size=300))
    y = rng.normal(size=(300, 7))
    ones = np.ones(7)
    # 2, 3, 7 points: the dense last level only; 60 and 300: reduction levels too.
    for n in (2, 3, 7, 60, 300):
        for bc, ends, sbc in (
            ("natural", np.zeros((2, 7)), "natural"),
            ("clamped", np.stack([ones, -ones]), ((1, ones), (1, -ones))),
            ("acceleration", np.stack([2 * ones, ones]), ((2, 2 * ones), (2, ones))),
        ):
            keys = simlie.exp(simlie.hat(0.1 * y[:n]))
            given = None if bc == "natural" else ends
            s = SimSpline(keys, t[:n], method="principal", bc=bc, end_values=given)
            cs = CubicSpline(t[:n], s.logs, bc_type=sbc)
            # The fit stores Bezier points b (m, 4, 7); their power-form coefficients:
            b, hh = s._coef, np.diff(t[:n])[:, None]
            power = np.stack(
                [
                    b[:, 0],
                    3 * (b[:, 1] - b[:, 0]) / hh,
                    3 * (b[:, 2] - 2 * b[:, 1] + b[:, 0]) / hh**2,
                    (b[:, 3] - 3 * b[:, 2] + 3 * b[:, 1] - b[:, 0]) / hh**3,
                ],
                axis=1,
            )
            got = power[:, ::-1].transpose(1, 0, 2)
            assert np.abs(got - cs.c).max() < 1e3 * EPS * np.abs(cs.c).max()
            assert de_boor_points(s.logs, t[:n], bc, ends).shape == (n + 2, 7)


def test_example_34_38() -> None:
    """2pi/3 -> 4pi/3 about z: principal passes through I, the paper's through the half-turn."""
    keys = np.stack([rz(2 * np.pi / 3), rz(4 * np.pi / 3)])
    principal = SimSpline(keys, method="principal")(0.5)
    paper_spline = SimSpline(keys, method="paper")
    assert np.abs(principal - np.eye(4)).max() < 16 * EPS
    half_turn = np.diag([-1.0, -1.0, 1.0, 1.0])
    assert np.abs(paper_spline(0.5) - half_turn).max() < 16 * EPS
    assert paper_spline.junctions.tolist() == [1]
    assert math.isclose(paper_spline.arrival_logs[1, 5], 4 * np.pi / 3, rel_tol=1e-15)
    np.testing.assert_allclose(SimSpline(keys)(0.5), half_turn, rtol=0, atol=16 * EPS)
    stray = {m: diagnostics(SimSpline(keys, method=m)).rotation_stray[0] for m in METHODS}
    assert stray["principal"] > 1.8 > 1.0 > stray["paper"] == pytest.approx(stray["c2"])


def test_branch_rule_is_eq_42_nearest() -> None:
    keys = junction_keys()
    logs = simlie.vee(simlie.log(keys))
    arrival, junctions, offsets = choose_logs(logs)
    for i in range(1, len(logs)):
        th = np.linalg.norm(logs[i, 3:6])
        other = -(2 * np.pi - th) * logs[i, 3:6] / th
        d_prin = np.linalg.norm(logs[i, 3:6] - logs[i - 1, 3:6])
        d_other = np.linalg.norm(other - logs[i - 1, 3:6])
        expected = other if d_other < d_prin else logs[i, 3:6]
        np.testing.assert_allclose(arrival[i, 3:6], expected, rtol=0, atol=1e-15)
        # both logs exponentiate to the keyframe (translation recomputed, u = V^-1 w)
        np.testing.assert_allclose(simlie.exp(simlie.hat(arrival[i])), keys[i], atol=1e-13)
    assert junctions.size >= 2
    np.testing.assert_allclose(offsets[-1], (arrival - logs).sum(axis=0), atol=1e-13)


def test_paper_method_jumps_at_junctions_only() -> None:
    """Log-space C^2 everywhere; in the group, velocity and acceleration jump at junctions."""
    keys = junction_keys()
    s = SimSpline(keys, method="paper")
    d = diagnostics(s)
    interior = np.arange(1, len(keys) - 1)
    at_junction = np.isin(interior, s.junctions)
    assert at_junction.any()
    assert d.keyframe_error.max() < 1e-13
    vj, aj = d.velocity_jump / d.velocity_scale, d.acceleration_jump / d.acceleration_scale
    print(f"paper method: relative velocity jumps at junctions {vj[at_junction]}")
    print(f"paper method: relative acceleration jumps at junctions {aj[at_junction]}")
    assert vj[at_junction].min() > 1e-3
    assert vj[~at_junction].max(initial=0) < 1e3 * EPS
    assert aj[~at_junction].max(initial=0) < 1e3 * EPS
    # the log-space derivatives themselves do match at the junctions (the paper's claim)
    seg = s.junctions[s.junctions < len(keys) - 1]
    _, dl, ddl = s._chart(seg - 1, np.diff(s.times)[seg - 1])
    _, dr, ddr = s._chart(seg, np.zeros(seg.size))
    assert np.abs(dl - dr).max() < 1e3 * EPS * np.abs(dl).max()
    assert np.abs(ddl - ddr).max() < 1e3 * EPS * np.abs(ddl).max()


# ---------------------------------------------------------------------------
# The default method


@pytest.mark.parametrize("bc", ["natural", "clamped", "acceleration"])
@pytest.mark.parametrize("seed", [0, 1, 2])
def test_c2_is_c2_in_the_group(bc: str, seed: int) -> None:
    keys = random_keys(9, seed, spread=1.2)
    rng = np.random.default_rng(seed + 10)
    times = np.cumsum(rng.uniform(0.2, 1.5, size=10))
    ends = None if bc == "natural" else rng.normal(size=(2, 7))
    s = SimSpline(keys, times, bc=bc, end_values=ends)
    d = diagnostics(s)
    vj = d.velocity_jump.max() / d.velocity_scale
    aj = d.acceleration_jump.max() / d.acceleration_scale
    print(f"c2 {bc} seed {seed}: keyframe error {d.keyframe_error.max():.2e}, "
          f"relative jumps v {vj:.2e} a {aj:.2e}")  # fmt: skip
    assert d.keyframe_error.max() < 1e-13
    assert vj < 64 * EPS
    assert aj < 256 * EPS
    _, v0, a0 = s._one_sided(np.array([0, len(keys) - 2]), np.array([0.0, np.diff(times)[-1]]))
    if bc == "clamped":
        np.testing.assert_allclose(v0, ends, rtol=0, atol=1e-13 * np.abs(ends).max())
    else:
        want = np.zeros((2, 7)) if ends is None else ends
        np.testing.assert_allclose(a0, want, rtol=0, atol=256 * EPS * d.acceleration_scale)


def test_c2_on_junction_case_and_short_way() -> None:
    keys = junction_keys()
    d = diagnostics(SimSpline(keys))
    assert d.keyframe_error.max() < 1e-13
    assert d.velocity_jump.max() < 64 * EPS * d.velocity_scale
    assert d.acceleration_jump.max() < 256 * EPS * d.acceleration_scale
    # each segment turns by at most pi (the relative log is principal)
    rel = SimSpline(keys).logs
    assert np.linalg.norm(rel[:, 3:6], axis=-1).max() <= np.pi


def test_left_invariance() -> None:
    keys = random_keys(6, 5)
    g = simlie.exp(simlie.hat([3.0, -1.0, 2.0, 0.4, 1.3, -0.2, 0.7]))
    t = np.linspace(0, 6, 61)
    a, b = SimSpline(keys), SimSpline(g @ keys)
    np.testing.assert_allclose(g @ a(t), b(t), rtol=0, atol=1e-13 * np.abs(g @ a(t)).max())
    np.testing.assert_allclose(a.velocity(t), b.velocity(t), rtol=0, atol=1e-12)
    # the log-space methods are not invariant (principal logs depend on the frame)
    p, q = SimSpline(keys, method="principal"), SimSpline(g @ keys, method="principal")
    assert np.abs(g @ p(t) - q(t)).max() > 1e-3


def test_two_keyframes_and_shapes() -> None:
    keys = random_keys(1, 11)
    for method in METHODS:
        s = SimSpline(keys, method=method)
        assert s(0.3).shape == (4, 4)
        assert s(np.zeros((3, 1, 2))).shape == (3, 1, 2, 4, 4)
        assert s.velocity(np.zeros((2,))).shape == (2, 7)
        assert s.acceleration(0.5).shape == (7,)
        np.testing.assert_allclose(s([0.0, 1.0]), keys, atol=1e-13)


def test_pure_rotation_matches_scipy_rotation_spline_shape() -> None:
    """With zero translation and scale, "c2" is a C^2 rotation spline like RotationSpline."""
    from scipy.spatial.transform import Rotation, RotationSpline

    rng = np.random.default_rng(4)
    rv = rng.normal(size=(6, 3))
    xi = np.zeros((6, 7))
    xi[:, 3:6] = rv
    keys = simlie.exp(simlie.hat(xi))
    t = np.arange(6.0)
    s = SimSpline(keys, t)
    rs = RotationSpline(t, Rotation.from_rotvec(rv))
    tt = np.linspace(0, 5, 11)
    assert np.abs(s(tt)[:, :3, 3]).max() < 1e-14  # no translation appears
    # both are interpolating C^2 splines; end conditions differ, so only compare the knots
    np.testing.assert_allclose(s(t)[:, :3, :3], rs(t).as_matrix(), atol=1e-13)


# ---------------------------------------------------------------------------
# Policies: out of range, half-turns, bad input


def test_out_of_range_policy() -> None:
    keys = random_keys(3, 2)
    s = SimSpline(keys)
    with pytest.raises(OutOfRangeError, match=r"^t = 3.5 is outside \[0, 3\]"):
        s(3.5)
    with pytest.raises(OutOfRangeError, match=r"^t at batch element \(0,\) = -0.1 is outside"):
        s.velocity([-0.1, 1.0])
    with pytest.raises(OutOfRangeError, match=r"^t at batch element \(1, 0\) = 7 is outside"):
        s.acceleration([[0.0, 1.0], [7.0, 2.5]])
    e = SimSpline(keys, extrapolate=True)
    assert e(3.5).shape == (4, 4)
    np.testing.assert_allclose(e(3.0), s(3.0), atol=0)


def test_half_turn_warns_and_is_deterministic() -> None:
    keys = np.stack([np.eye(4), rz(np.pi), rz(np.pi) @ rz(0.3)])
    with pytest.warns(HalfTurnWarning):
        a = SimSpline(keys)
    with pytest.warns(HalfTurnWarning):
        b = SimSpline(keys)
    np.testing.assert_array_equal(a(np.linspace(0, 2, 9)), b(np.linspace(0, 2, 9)))


@pytest.mark.parametrize(
    ("keys", "times", "error"),
    [
        (np.eye(4)[None], None, simlie.ShapeError),
        (np.eye(4), None, simlie.ShapeError),
        (np.zeros((2, 3, 3)), None, simlie.ShapeError),
        (np.stack([np.eye(4), np.diag([1.0, 1, -1, 1])]), None, simlie.NotInGroupError),
        (np.stack([np.eye(4), np.diag([1.0, 2, 1, 1])]), None, simlie.NotInGroupError),
        (np.stack([np.eye(4)] * 3), [0.0, 1.0], simlie.ShapeError),
        (np.stack([np.eye(4)] * 3), [0.0, 1.0, 1.0], KnotError),
        (np.stack([np.eye(4)] * 3), [0.0, 2.0, 1.0], KnotError),
        (np.stack([np.eye(4)] * 3), [0.0, np.nan, 1.0], simlie.NonFiniteError),
        (np.stack([np.eye(4), np.full((4, 4), np.inf)]), None, simlie.NonFiniteError),
    ],
)
def test_bad_input(keys: np.ndarray, times: object, error: type[Exception]) -> None:
    for method in METHODS:
        with pytest.raises(error):
            SimSpline(keys, times, method=method)  # type: ignore[arg-type]


def test_bad_options() -> None:
    keys = random_keys(2, 0)
    with pytest.raises(simlie.SimlieError):
        SimSpline(keys, method="linear")  # type: ignore[arg-type]
    with pytest.raises(simlie.SimlieError):
        SimSpline(keys, bc="clamped")
    with pytest.raises(simlie.ShapeError):
        SimSpline(keys, bc="clamped", end_values=np.zeros((3, 7)))
    with pytest.raises(simlie.SimlieError):
        SimSpline(keys, bc="periodic")  # type: ignore[arg-type]


def test_non_convergence_is_reported() -> None:
    """The cap raises, naming the iterations, the largest residual and its knot."""
    from simlie.errors import SplineConvergenceError

    keys = random_keys(6, 3, spread=1.5)
    with pytest.raises(SplineConvergenceError, match="in 1 Newton iterations") as e:
        SimSpline(keys, max_iter=1)
    assert e.value.iterations == 1
    assert e.value.residual is not None and e.value.residual > 32 * EPS
    assert e.value.knot is not None and f"at knot {e.value.knot}" in str(e.value)
    converged = SimSpline(keys)
    assert 1 < converged.iterations <= 100
    with pytest.raises(SplineConvergenceError) as e:
        SimSpline(keys, max_iter=converged.iterations - 1)
    assert e.value.iterations == converged.iterations - 1


def test_keyframes_near_the_tolerance_are_fitted() -> None:
    """Keyframes each within tol of SIM(3) (a stretch diag(1 + s, 1 - s, 1), defect about
    2 s = 0.9e-6 < 1e-6) are accepted by every method, although their relative transforms
    exceed tol.  The spline passes through the nearest similarities: each keyframe is off
    by its stretch, at most s max|M| per entry, and c2's last one by two (A_{m-1} times the
    nearest similarity to A_{m-1}^-1 A_m)."""
    keys, s = random_keys(5, 2), 0.45e-6
    for i in range(keys.shape[0]):
        keys[i, :3, :3] = keys[i, :3, :3] @ np.diag([1 + (-1) ** i * s, 1 - (-1) ** i * s, 1.0])
    simlie.log(keys)
    with pytest.raises(simlie.NotInGroupError):
        simlie.log(np.linalg.inv(keys[:-1]) @ keys[1:])
    for method in METHODS:
        c = SimSpline(keys, method=method)  # type: ignore[arg-type]
        bound = 2 * s * np.abs(keys[:, :3, :3]).max() + 64 * EPS
        assert np.abs(c(c.times) - keys).max() <= bound


def test_relative_logs_skip_membership_only() -> None:
    """c2's relative logs take no membership test of their own (the keyframes passed
    theirs: test_keyframes_near_the_tolerance_are_fitted is the side a test would
    refuse), but keep simlie.log's overflow checks: a relative translation of 1e307
    under a log-scale step of -300 makes u = V^-1 w ~ 300 * 1e307."""
    from simlie._keyframes import relative_logs, relative_transforms

    keys = random_keys(2, 4)
    want = simlie.vee(simlie.log(relative_transforms(keys)))
    np.testing.assert_array_equal(relative_logs(keys, simlie.DEFAULT_TOL), want)
    xi = np.zeros((2, 7))
    xi[1, 6] = -300.0
    keys = simlie.exp(simlie.hat(xi))
    keys[1, :3, 3] = 1e307
    with pytest.raises(simlie.ResultOverflowError, match="V\\^-1 w"):
        relative_logs(keys, simlie.DEFAULT_TOL)
    with pytest.raises(simlie.ResultOverflowError):
        SimSpline(keys)


def test_keyframe_check_is_logs() -> None:
    """SimSpline rejects a keyframe off SIM(3) with simlie.log's error and element."""
    keys = random_keys(5, 0)
    keys[3, 0, 1] += 1e-3
    with pytest.raises(simlie.NotInGroupError) as expected:
        simlie.log(keys)
    assert "(3,)" in str(expected.value)
    for method in METHODS:
        with pytest.raises(simlie.NotInGroupError) as got:
            SimSpline(keys, method=method)  # type: ignore[arg-type]
        assert str(got.value) == str(expected.value)


# ---------------------------------------------------------------------------
# The fast paths agree with the public functions


@pytest.mark.parametrize("method", METHODS)
def test_evaluation_matches_public_exp(method: str) -> None:
    """c(t) = B_i exp(hat(P_i(tau))) as simlie.exp computes it, across several chunks."""
    from simlie.sim3 import CHUNK

    keys = random_keys(7, 8, spread=1.1)
    s = SimSpline(keys, method=method)
    t = np.random.default_rng(2).uniform(0, 7, size=2 * CHUNK + 17)
    t[:8] = np.arange(8.0)
    _, idx, tau = s._locate(t)
    # The chart as evaluation computes it (entry rows): one expression with _chart's P.
    p = s._chart_rows(idx, tau).T
    np.testing.assert_array_equal(p, s._chart(idx, tau)[0])
    want = simlie.exp(simlie.hat(p))
    if method == "c2":
        want = s._base[idx] @ want  # each piece's chart base
    got = s(t)
    assert np.abs(got - want).max() <= 4 * EPS * np.abs(want).max()
    np.testing.assert_array_equal(s(t.reshape(3, -1)), got.reshape(3, -1, 4, 4))


def test_knot_velocities_are_the_right_limits() -> None:
    keys = random_keys(6, 4, spread=1.2)
    for method in METHODS:
        s = SimSpline(keys, method=method)
        v = s.velocity(s.times)
        v[-1] = s._one_sided(np.array([5]), np.array([1.0]))[1][0]  # last: the left limit
        scale = np.abs(v).max()
        assert np.abs(s.knot_velocities - v).max() <= 64 * EPS * scale, method


def test_curvature_in_chunks_matches_pointwise() -> None:
    """The chunked curvature (coefficients once, in chunks of their own, many
    directions) is pointwise, on both sides of both chunk boundaries."""
    from simlie._kernels import COEFFICIENT_CHUNK, CURVATURE_CHUNK, Curvature

    rng = np.random.default_rng(6)
    n = COEFFICIENT_CHUNK + CURVATURE_CHUNK + 5
    p, eta = rng.normal(size=(2, n, 7))
    many = Curvature(p)
    got = many(eta)
    edges = (CURVATURE_CHUNK, COEFFICIENT_CHUNK)
    for k in (0, *(e + d for e in edges for d in (-1, 0)), n - 1):
        np.testing.assert_array_equal(got[k], curvature(p[k], eta[k]))
    np.testing.assert_array_equal(many(2 * eta), Curvature(p)(2 * eta))
    assert np.all(got[:, 6] == 0)


def test_far_extrapolation_raises_like_exp() -> None:
    s = SimSpline(random_keys(3, 2), extrapolate=True)
    with pytest.raises(simlie.ResultOverflowError):
        s(1e6)
    # The chart point itself overflows there: a result overflow, not a non-finite input.
    with pytest.raises(simlie.ResultOverflowError, match="chart overflows"):
        s([1.0, 1e120])


def test_far_extrapolation_to_zero_scale_raises_like_exp() -> None:
    """A shrinking motion extrapolated to e^lam < 2^-1074: the generated kernel alone
    would return a finite, singular matrix; the spline refuses it as simlie.exp does."""
    keys = simlie.exp(simlie.hat(np.array([[0, 0, 0, 0, 0, 0, -float(k)] for k in range(3)])))
    s = SimSpline(keys, extrapolate=True)
    assert s(2.0)[0, 0] == pytest.approx(np.exp(-2.0), rel=1e-15)
    with pytest.raises(simlie.ResultOverflowError, match="underflows"):
        s(800.0)


@pytest.mark.parametrize("k", [1, 3])
@pytest.mark.parametrize("n", [1, 2, 3, 8, 16, 17, 33, 48, 49, 100, 257])
def test_block_cyclic_reduction_solves_the_system(k: int, n: int) -> None:
    """The c2 fit's block eliminations against a dense solve of the same block-tridiagonal
    system (blocks near 4 I, like the fit's), to rounding relative to the solution: all
    dense (k n <= 48 = CR_DENSE_ROWS), one reduction level or several."""
    from simlie._banded import block_cr_factor, block_cr_factor_solve, block_cr_solve

    rng = np.random.default_rng(10 * k + n)
    lower, upper = rng.normal(size=(2, n, k, k))
    diag = 4 * np.eye(k) + rng.normal(size=(n, k, k))
    rhs = rng.normal(size=(n, k))
    dense = np.zeros((n * k, n * k))
    for i in range(n):
        dense[i * k : i * k + k, i * k : i * k + k] = diag[i]
        if i > 0:
            dense[i * k : i * k + k, i * k - k : i * k] = lower[i]
        if i < n - 1:
            dense[i * k : i * k + k, i * k + k : i * k + 2 * k] = upper[i]
    want = np.linalg.solve(dense, rhs.reshape(-1)).reshape(n, k)
    em = [np.ascontiguousarray(np.moveaxis(b, 0, -1)) for b in (lower, diag, upper)]
    got = block_cr_solve(block_cr_factor(*em), np.ascontiguousarray(rhs.T)).T
    cond = np.linalg.cond(dense)
    assert np.abs(got - want).max() <= 16 * EPS * cond * np.abs(want).max()
    # The one-use solve (the Newton directions') keeps no multipliers but does the same
    # operations: the same solution to the bit.
    once = block_cr_factor_solve(*em, np.ascontiguousarray(rhs.T)).T
    np.testing.assert_array_equal(once, got)


@pytest.mark.parametrize(
    ("n", "where"), [(4, "its last 4 rows"), (130, "block 0 of a reduction level")]
)
def test_block_cyclic_reduction_names_a_singular_block(n: int, where: str) -> None:
    """A singular system raises, naming the block of the reduction level or the dense
    last level where the elimination met it."""
    from simlie._banded import CR_DENSE_ROWS, block_cr_factor, block_cr_factor_solve

    assert (3 * n <= CR_DENSE_ROWS) == ("last" in where)
    diag = np.tile(np.eye(3)[:, :, None], (1, 1, n))
    diag[..., 1] = 0.0  # an odd row: eliminated at the first level
    zeros = np.zeros((3, 3, n))
    with pytest.raises(simlie.SimlieError, match=f"singular in its elimination \\({where}"):
        block_cr_factor(zeros, diag, zeros)
    with pytest.raises(simlie.SimlieError, match=f"singular in its elimination \\({where}"):
        block_cr_factor_solve(zeros, diag, zeros, np.ones((3, n)))
