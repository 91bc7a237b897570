"""simlie.interpolate: the three methods, their measured continuity, errors and warnings."""

from __future__ import annotations

import math
import os
import warnings

import mpmath as mp
import numpy as np
import pytest
import reference
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from scipy.interpolate import CubicSpline

import simlie
from simlie import right_jacobian
from simlie._kernels import body_jet, curvature
from simlie.errors import HalfTurnWarning, KnotError, OutOfRangeError
from simlie.interpolate import SimSpline, choose_logs, de_boor_points, diagnostics

EPS = float(np.finfo(np.float64).eps)
METHODS = ("c2", "paper", "principal")


def rz(angle: float) -> np.ndarray:
    return simlie.exp(simlie.hat([0, 0, 0, 0, 0, angle, 0]))


def random_keys(m: int, seed: int, spread: float = 1.0) -> np.ndarray:
    """Keyframes with rotation angles up to ~2.5 (so that the paper's rule creates junctions)."""
    rng = np.random.default_rng(seed)
    xi = rng.normal(size=(m + 1, 7))
    xi[:, 3:6] *= spread
    xi[:, 6] *= 0.3
    return simlie.exp(simlie.hat(xi))


def junction_keys() -> np.ndarray:
    """Rotations about a tilted axis by angles crossing pi twice (mod 2 pi): two junctions."""
    axis = np.array([0.3, -0.2, 1.0]) / np.linalg.norm([0.3, -0.2, 1.0])
    angles = [0.2, 1.4, 2.5, 3.6, 4.7, 5.6, 6.9, 8.0, 9.4, 10.2]
    xi = np.zeros((len(angles), 7))
    xi[:, 3:6] = np.outer(angles, axis)
    xi[:, :3] = np.outer(np.arange(len(angles)), [0.5, -0.3, 0.2])
    xi[:, 6] = 0.1 * np.sin(np.arange(len(angles)))
    return simlie.exp(simlie.hat(xi))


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


# ---------------------------------------------------------------------------
# Issue 16: the c2 fit converges or says why, and checks its own result

THOROUGH = os.environ.get("SIMLIE_PROFILE") == "thorough"


def _rotation(axis: np.ndarray, angle: float) -> np.ndarray:
    return simlie.exp(simlie.hat(np.r_[0.0, 0.0, 0.0, angle * axis / np.linalg.norm(axis), 0.0]))[
        :3, :3
    ]


def motion_case(draw: st.DrawFn, max_m: int) -> tuple[np.ndarray, np.ndarray, str, object]:
    """Keyframes, knots, end condition and end values from the issue's domain, each regime
    reached on purpose: relative rotations up to pi - 1e-3 (small, medium, near the
    half-turn), log-scale steps |dlam| <= 50 (0, small, large), translations of size
    10^e, e in [-300, 300], neighbouring spacings in ratio up to 10^3; cases whose
    relative translations or accelerations leave float64's normal range (beyond 1e+-290)
    are not representable and skipped."""
    m = draw(st.integers(1, max_m))
    seed = draw(st.integers(0, 2**32 - 1))
    rng = np.random.default_rng(seed)
    angle_regime = draw(st.sampled_from(["small", "medium", "half-turn"]))
    lam_regime = draw(st.sampled_from(["none", "small", "large"]))
    size = 10.0 ** draw(st.integers(-300, 300))
    ratio_regime = draw(st.sampled_from(["even", "uneven"]))
    bc = draw(st.sampled_from(["natural", "clamped", "acceleration"]))
    angles = {
        "small": rng.uniform(0, 1e-3, m),
        "medium": rng.uniform(0, 2.5, m),
        "half-turn": np.pi - 1e-3 * rng.uniform(1, 10, m),
    }[angle_regime]
    dlam = {"none": np.zeros(m), "small": rng.normal(0, 0.3, m), "large": rng.uniform(-50, 50, m)}[
        lam_regime
    ]
    lam = np.concatenate([[0.0], np.cumsum(dlam)])
    rot = [np.eye(3)]
    for a in angles:
        rot.append(rot[-1] @ _rotation(rng.normal(size=3), a))
    keys = np.zeros((m + 1, 4, 4))
    keys[:, :3, :3] = np.exp(lam)[:, None, None] * np.array(rot)
    keys[:, :3, 3] = size * rng.normal(size=(m + 1, 3))
    keys[:, 3, 3] = 1.0
    logr = rng.uniform(-3, 3, m) if ratio_regime == "uneven" else np.zeros(m)
    h = 10.0 ** (logr / 2)  # in [10^-1.5, 10^1.5]: neighbouring ratios up to 10^3
    times = np.concatenate([[0.0], np.cumsum(h)])
    # Representable: relative translations and the velocities/accelerations they make.
    log_reach = np.log(size) - lam.min() + np.abs(dlam).max(initial=0) - 2 * np.log(h.min())
    assume(log_reach < np.log(1e290))
    # ... and normal: relative translations |w| / alpha below 1e-290 are subnormal (or 0),
    # with fewer digits than the contract asks for.
    assume(np.log(size) - lam.max() - np.abs(dlam).max(initial=0) > np.log(1e-290))
    ends = None
    if bc != "natural":
        rel = simlie.vee(
            simlie.log(
                np.linalg.inv(keys[[0, -2]]) @ keys[[1, -1]], tol=float(np.finfo(np.float64).max)
            )
        )
        power = 1 if bc == "clamped" else 2
        ends = rng.normal(size=(2, 7)) * np.abs(rel) / h[[0, -1], None] ** power
    return keys, times, bc, ends


def _norms(x: np.ndarray) -> np.ndarray:
    """Row 2-norms without overflow in the squares."""
    big = np.abs(x).max(axis=-1)
    safe = np.where(big > 0, big, 1.0)
    return big * np.linalg.norm(x / safe[:, None], axis=-1)


def assert_contract(s: SimSpline) -> dict[str, float]:
    """Item 2's contract, measured independently of the fit's own check (the spline's
    evaluation at the knots, mpmath norms, the magnitudes recomputed here), each knot at
    its own magnitudes (a log-scale step of 50 makes the u velocities 1e20 times larger
    at one knot than at the next: a measure relative to the largest hides every jump at
    the smaller one):

    * every keyframe hit by both one-sided limits within 1e-13 + 2 eps |r_lam|
      (keyframe_errors' measure, the other keyframe's translation weighted by
      min(1, e^{lam_own - lam_other}));
    * at every knot k both one-sided body velocities equal the fitted v_k within 64 eps
      of ``S_k = |v_k| + max |r| / h`` over k's pieces (2-norms), and the two one-sided
      accelerations agree (interior knots) within 64 eps of ``|a_k| + S_k (1/h_{k-1} +
      1/h_k) + |v_k,(w, lam)| S_k``, times ``1 + max |r_lam| / 32`` over k's pieces.

    Returns the worst ratios (keyframe error over its allowance; jumps in eps of those
    scales)."""
    from simlie._keyframes import scale_and_rotation
    from simlie.interpolate import keyframe_errors

    g0, v0, a0, g1, v1, a1 = s._knot_limits()
    keys, vel, rel, h = s.keyframes, s.knot_velocities, s.logs, s._h
    lam = scale_and_rotation(keys)[0]
    w_right = np.minimum(1.0, np.exp(np.minimum(lam[:-1] - lam[1:], 0.0)))
    w_left = np.minimum(1.0, np.exp(np.minimum(lam[1:] - lam[:-1], 0.0)))
    allowed = 1e-13 + 2 * EPS * np.abs(rel[:, 6])
    err = np.maximum(
        keyframe_errors(g0, keys[:-1], keys[1:], w_right) / allowed,
        keyframe_errors(g1, keys[1:], keys[:-1], w_left) / allowed,
    )
    out = {"keyframe": float(err.max())}
    assert out["keyframe"] <= 1.0, err
    chord = _norms(rel) / h
    s_v = _norms(vel)
    s_v[:-1] += chord
    s_v[1:] = np.maximum(s_v[1:], _norms(vel[1:]) + chord)
    jump_v = np.maximum(_norms(v0 - vel[:-1]) / s_v[:-1], _norms(v1 - vel[1:]) / s_v[1:])
    out["velocity"] = float(jump_v.max() / EPS)
    inner = slice(1, -1)
    acc = np.maximum(_norms(a0[1:]), _norms(a1[:-1]))
    s_a = acc + s_v[inner] * (1 / h[:-1] + 1 / h[1:]) + _norms(vel[inner, 3:]) * s_v[inner]
    # The allowance grows as 1 + |r_lam| / 32 with the knot's largest log-scale step
    # (simlie._c2check.JUMP_ULPS: measured, up to 545 eps at steps of 650).
    step = np.abs(rel[:, 6])
    spread = 1 + np.maximum(step[:-1], step[1:]) / 32
    jump_a = _norms(a0[1:] - a1[:-1]) / (s_a * spread)
    out["acceleration"] = float(jump_a.max(initial=0.0) / EPS)
    assert out["velocity"] <= 64, jump_v / EPS
    assert out["acceleration"] <= 64, jump_a / EPS
    return out


@settings(max_examples=200 if THOROUGH else 30)
@given(data=st.data())
def test_c2_fit_contract_on_the_domain(data: st.DataObject) -> None:
    keys, times, bc, ends = motion_case(data.draw, 40 if THOROUGH else 6)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HalfTurnWarning)
        s = SimSpline(keys, times, bc=bc, end_values=ends)  # type: ignore[arg-type]
    got = assert_contract(s)
    reference.record_ratio("c2 keyframe error", "issue-16 domain", got["keyframe"], 1.0)
    reference.record_ratio("c2 velocity jump (eps)", "issue-16 domain", got["velocity"], 64)
    reference.record_ratio("c2 accel. jump (eps)", "issue-16 domain", got["acceleration"], 64)


def test_uneven_knots_fit() -> None:
    """Issue 16, row 1: five random keyframes on times [0, 1, 2.5, 3, 10] (Newton stalls
    at a critical point of its merit function there; the continuation finds the
    spline), for every end condition."""
    keys = simlie.exp(simlie.hat(np.random.default_rng(0).normal(size=(5, 7))))
    for bc in ("natural", "clamped", "acceleration"):
        ends = None if bc == "natural" else np.zeros((2, 7))
        assert_contract(SimSpline(keys, [0, 1, 2.5, 3, 10], bc=bc, end_values=ends))


def test_random_non_uniform_sets_fit() -> None:
    """Issue 16, row 2: 40 random 6-keyframe sets on random non-uniform times."""
    rng = np.random.default_rng(16)
    for _ in range(40):
        keys = simlie.exp(simlie.hat(rng.normal(size=(6, 7))))
        times = np.cumsum(rng.uniform(0.1, 3.0, size=6))
        assert_contract(SimSpline(keys, times))


def test_end_value_rows() -> None:
    """Issue 16, row 3: bc='acceleration' on times 0, 10, ..., 40 with end values 1 fits;
    clamped end values 1e300 raise ResultOverflowError (accelerations beyond float64)."""
    keys = simlie.exp(simlie.hat(np.random.default_rng(0).normal(size=(5, 7))))
    s = SimSpline(keys, np.arange(0, 50.0, 10), bc="acceleration", end_values=np.ones((2, 7)))
    assert_contract(s)
    assert all(np.isfinite(getattr(diagnostics(s), f)).all() for f in ("length", "rotation_stray"))
    with pytest.raises(simlie.ResultOverflowError, match="overflow"):
        SimSpline(keys, bc="clamped", end_values=np.full((2, 7), 1e300))


@pytest.mark.parametrize("big", [20.0, 30.0, 50.0, 100.0, -100.0])
def test_large_log_scale_steps_keep_the_keyframes(big: float) -> None:
    """Issue 16, row 4: log-scale alternating 0 and L lost the keyframes (L = 50: 0.57)."""
    xi = np.random.default_rng(1).normal(size=(6, 7))
    xi[:, 6] = 0.0
    xi[1::2, 6] = big
    assert_contract(SimSpline(simlie.exp(simlie.hat(xi))))


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("lam", [237.0, -250.0])
def test_extreme_scales_fit(method: str, lam: float) -> None:
    """Issue 16, row 5: a keyframe with lam = 237 or -250 (alpha^3 overflows or
    underflows); diagnostics finite for every method (rotation_stray was NaN)."""
    xi = np.random.default_rng(0).normal(size=(4, 7))
    xi[2, 6] = lam
    s = SimSpline(simlie.exp(simlie.hat(xi)), method=method)  # type: ignore[arg-type]
    d = diagnostics(s)
    assert d.keyframe_error.max() <= 1e-12
    assert np.isfinite(d.rotation_stray).all() and np.isfinite(d.length).all()
    if method == "c2":
        assert_contract(s)


def test_inputs_are_copied() -> None:
    """Issue 16, row 6: changing the caller's arrays after construction changes nothing."""
    keys = random_keys(4, 1)
    times = np.arange(5.0)
    s = SimSpline(keys, times)
    before = s(np.linspace(0, 4, 9))
    times *= 10
    keys[:, :3, 3] += 1.0
    np.testing.assert_array_equal(s(np.linspace(0, 4, 9)), before)
    assert np.isfinite(diagnostics(s).keyframe_error).all()


@pytest.mark.parametrize("method", METHODS)
def test_velocity_raises_like_evaluation(method: str) -> None:
    """Issue 16, row 7: far extrapolation: velocity and acceleration raise what evaluation
    raises (they returned NaN u components)."""
    keys = simlie.exp(simlie.hat(np.random.default_rng(0).normal(size=(5, 7))))
    s = SimSpline(keys, extrapolate=True, method=method)  # type: ignore[arg-type]
    try:
        s(20.0)
    except simlie.SimlieError as exc:
        expected: type[Exception] = type(exc)
    else:  # evaluation succeeds: so must the derivatives, finite
        assert np.isfinite(s.velocity(20.0)).all() and np.isfinite(s.acceleration(20.0)).all()
        return
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        for fn in (s.velocity, s.acceleration):
            with pytest.raises(expected):
                fn(20.0)


@pytest.mark.parametrize("method", METHODS)
def test_half_turn_warns_for_every_method(method: str) -> None:
    """Issue 16, row 8."""
    keys = np.stack([np.eye(4), rz(np.pi), rz(np.pi) @ rz(0.3)])
    with pytest.warns(HalfTurnWarning, match="keyframes 0 and 1"):
        SimSpline(keys, method=method)  # type: ignore[arg-type]


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize(
    "times", [[-1e308, 0, 1, 2, 1e308], [0, 1e-101, 1, 2, 3], [0, 1, 2, 3, 1e101]]
)
def test_overflowing_knot_spacing_is_a_knot_error(method: str, times: list[float]) -> None:
    """Issue 16, row 9 (raw OverflowError from d0**2), and both sides of the range."""
    keys = random_keys(4, 0)
    with pytest.raises(KnotError, match="outside"):
        SimSpline(keys, times, method=method)  # type: ignore[arg-type]
    if times[0] == 0:  # the range's own ends are accepted
        edge = [0, 1e-100, 1, 2, 3] if times[1] < 1 else [0, 1, 2, 3, 1 + 1e100]
        SimSpline(keys, edge, method="paper")


@pytest.mark.parametrize("nodes", [0, 101, 10**4, 2.5, True])
def test_diagnostics_nodes_validated(nodes: object) -> None:
    """Issue 16, row 10: nodes is an integer in [1, MAX_NODES] (leggauss is O(n^3))."""
    from simlie.interpolate import MAX_NODES

    s = SimSpline(random_keys(3, 0))
    assert MAX_NODES == 100
    with pytest.raises(simlie.SimlieError, match="nodes"):
        diagnostics(s, nodes=nodes)  # type: ignore[arg-type]
    assert diagnostics(s, nodes=MAX_NODES).length.shape == (3,)


@pytest.mark.parametrize(
    ("option", "value"),
    [("max_iter", 0), ("max_iter", 2.5), ("max_iter", True), ("tol", -1.0), ("tol", np.nan)],
)
def test_options_validated(option: str, value: object) -> None:
    """Issue 16: max_iter=0 said 'keyframes are too far apart'; tol=-1 was accepted."""
    with pytest.raises(simlie.SimlieError, match=option):
        SimSpline(random_keys(3, 0), **{option: value})  # type: ignore[arg-type]


def test_diagnostics_memory_is_linear() -> None:
    """Issue 16, row 11: diagnostics works in chunks of segments, so its peak memory
    (tracemalloc) grows by at most 10x the keyframes' bytes per keyframe: what it keeps
    per knot is 6 one-sided limits (2 x 16 + 4 x 7 floats, 3.75x) and its outputs; the
    rest is bounded by the chunk (measured slope 7.7x; it was ~200x, every node's 7x7
    Jacobian and acceleration at once)."""
    import tracemalloc

    peaks, sizes = [], []
    for m in (4000, 16000):
        s = SimSpline(random_keys(m, 3, spread=0.3), method="paper")
        tracemalloc.start()
        diagnostics(s)
        peaks.append(tracemalloc.get_traced_memory()[1])
        tracemalloc.stop()
        sizes.append(s.keyframes.nbytes)
    slope = (peaks[1] - peaks[0]) / (sizes[1] - sizes[0])
    assert slope <= 10, slope


def _perturbed(s: SimSpline, seg: int, which: int, factor: float) -> SimSpline:
    """A copy of the c2 spline s with one Hermite coefficient of piece seg scaled."""
    import copy

    out = copy.copy(s)
    out._coef = s._coef.copy()
    out._coef[seg, which] *= factor
    out._coef_rows = np.ascontiguousarray(out._coef.reshape(s._h.size, -1).T)
    return out


@pytest.mark.parametrize(("which", "what"), [(1, "velocity"), (2, "velocity"), (0, "missed")])
def test_self_check_refuses_a_wrong_fit(which: int, what: str) -> None:
    """The fit's own check can fail: one piece's coefficient (its chart point, base or
    far-end tangent) perturbed by 1e-9 relative is refused with SplineConvergenceError
    naming the knot, while the same check passes the spline as fitted."""
    from simlie._c2check import check_c2_fit
    from simlie.errors import SplineConvergenceError

    keys = random_keys(5, 1)
    s = SimSpline(keys)
    ends = np.zeros((2, 7))
    check_c2_fit(s, keys, ends, s.knot_velocities, s.logs)
    bad = _perturbed(s, 2, which, 1 + 1e-9)
    with pytest.raises(SplineConvergenceError, match=rf"failed its own check.*{what}") as e:
        check_c2_fit(bad, keys, ends, s.knot_velocities, s.logs)
    assert e.value.knot in (2, 3)


@pytest.mark.parametrize("step", [30.0, 50.0])
def test_self_check_refuses_charts_based_at_the_larger_keyframe(
    step: float, monkeypatch: pytest.MonkeyPatch
) -> None:
    """The silent defect of log-scale steps >= 30: with every piece based at its left
    keyframe (as before simlie._c2fit.chart_orientation), the velocity jumped at the
    knots after a falling step (1e-6 relative at 30, 100 % at 50) while the check, relative
    to magnitudes e^|step| too large, passed.  The check now refuses that spline, naming
    the knot; based at the smaller keyframes it passes."""
    import simlie._c2fit as fit
    from simlie.errors import SplineConvergenceError

    xi = np.random.default_rng(0).normal(size=(5, 7))
    xi[1::2, 6] += step
    keys = simlie.exp(simlie.hat(xi))
    for times in (None, [0, 1, 2.5, 3, 10]):
        assert_contract(SimSpline(keys, times))
    monkeypatch.setattr(fit, "chart_orientation", lambda rel: np.zeros(rel.shape[0], bool))
    with pytest.raises(
        SplineConvergenceError, match=r"failed its own check: (keyframe|.* knot) [24] "
    ):
        SimSpline(keys, [0, 1, 2.5, 3, 10])


@pytest.mark.slow
@pytest.mark.skipif(not THOROUGH, reason="10^5 keyframes: thorough profile only")
def test_c2_contract_at_a_hundred_thousand_keyframes() -> None:
    rng = np.random.default_rng(5)
    steps = rng.normal(size=(100_001, 7)) * np.array([0.3] * 6 + [0.05])
    keys = simlie.exp(simlie.hat(steps))
    times = np.cumsum(rng.uniform(0.5, 2.0, size=100_001))
    assert_contract(SimSpline(keys, times))


def test_hermite_basis_is_the_generated_cubic() -> None:
    """The c2 pieces, evaluated in the Hermite basis, are the cubic of
    derivations/hermite.py (generated power form v tau + c2 tau^2 + c3 tau^3) with its
    derivatives, to rounding; at tau = h the basis gives r and q exactly, where the
    power form loses eps |v| h (here |v| h = 1e20 |r|)."""
    from simlie._generated.hermite import hermite_cubic

    rng = np.random.default_rng(12)
    keys = random_keys(5, 12)
    s = SimSpline(keys, np.cumsum(rng.uniform(0.3, 2.0, size=6)))
    r, v, q = s._coef[:, 0], s._coef[:, 1], s._coef[:, 2]
    h = s._h[:, None]
    c2, c3 = hermite_cubic(h, r, v, q)
    seg = np.arange(5)
    rev = s._reversed
    assert 0 < rev.sum() < rev.size  # pieces based at either end
    sign = np.where(rev, -1.0, 1.0)[:, None]  # a right-based piece runs in h - tau
    for frac in (0.0, 0.3, 0.7, 1.0):
        tau = frac * s._h
        p, dp, ddp = s._chart(seg, tau)
        t = np.where(rev, s._h - tau, tau)[:, None]
        want = (
            v * t + c2 * t**2 + c3 * t**3,
            sign * (v + 2 * c2 * t + 3 * c3 * t**2),
            2 * c2 + 6 * c3 * t,
        )
        for got, ref in zip((p, dp, ddp), want, strict=True):
            assert np.abs(got - ref).max() <= 64 * EPS * np.abs(ref).max()
    far = np.where(rev, 0.0, s._h)
    p, dp, _ = s._chart(seg, far)
    np.testing.assert_array_equal(p, r)
    np.testing.assert_array_equal(dp, sign * q)
    np.testing.assert_array_equal(s._chart_rows(seg, far), r.T)
    # The power form at h with |v| h = 1e20 |r| misses r by ~eps 1e20.
    big_v, big_q = 1e20 * np.abs(r).max() * np.sign(v), -1e20 * np.abs(r).max() * np.sign(v)
    c2b, c3b = hermite_cubic(h, r, big_v / h, big_q / h)
    power = big_v + c2b * h**2 + c3b * h**3
    assert np.abs(power - r).max() > 1e-6 * np.abs(r).max()


@pytest.mark.parametrize("bc", ["natural", "clamped"])
def test_the_fits_far_end_curvature_terms_are_the_checks(bc: str) -> None:
    """The fit hands the self-check its curvature terms at the far ends (so that the
    curvature coefficients are freed before the u solve): they equal, to the bit, what
    the check computes on its own from the spline's stored tangents and velocities (N
    is even in the tangent: the right-based pieces store it negated)."""
    from simlie._c2check import _far_curvature
    from simlie._c2fit import c2_velocities
    from simlie._keyframes import relative_logs

    rng = np.random.default_rng(7)
    xi = rng.normal(size=(7, 7))
    xi[1::2, 6] += 20.0  # pieces based at both ends
    keys = simlie.exp(simlie.hat(xi))
    ends = rng.normal(size=(2, 7)) if bc == "clamped" else np.zeros((2, 7))
    s = SimSpline(keys, bc=bc, end_values=ends if bc == "clamped" else None)
    assert s._reversed.any() and not s._reversed.all()
    rel = relative_logs(keys, 1e-9)
    vel, _, _, _, far_n = c2_velocities(rel, s._h, bc, ends, 500)
    np.testing.assert_array_equal(far_n, _far_curvature(s, vel))
