"""simlie.log against the mpmath reference (principal log of the nearest similarity).

Away from theta = pi the bound is the package contract, ||log(A) - ref||_F /
||ref||_F <= 4 * 2^-52, in every regime of ``strategies.GROUP_REGIMES``.

Near theta = pi (``test_log_near_pi``) the principal log is discontinuous: the
rotations of angle pi - delta about n and about -n are 2 delta apart, their logs
about 2 pi apart. A float64 implementation computes the polar factor and the skew
part of the rotation with an absolute error of a few 2^-52; once the skew part
(size sin(delta) ~ delta) is below that error its sign, hence the axis sign, is not
determined by float64 arithmetic. Inside ``FLIP_WINDOW`` (delta <= 32 * 2^-52, i.e.
a skew part within 32 ulps of zero) the other branch is therefore accepted, with a
derived backward-error bound instead of the forward one; outside it the 4-ulp bound
applies unchanged.
"""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from reference import (
    DPS,
    EPS,
    describe_algebra,
    describe_group,
    exp_singular_values,
    expm_4x4_mp,
    fro,
    record_error,
    ref_exp_mp,
    ref_log_details,
    rel_err,
    strict_call,
    to_mp,
)
from strategies import (
    GROUP_REGIMES,
    batch_shapes,
    group_matrix,
    hat_np,
    sim3_group,
    sim3_tangent,
)
from test_exp import switch_point_tangent

import simlie

BOUND = 4 * EPS
FLIP_WINDOW = 32 * EPS
NEAR_PI_REGIMES = ("near_pi", "exact_pi", "noisy_near_pi")
FORWARD_REGIMES = tuple(r for r in GROUP_REGIMES if r not in NEAR_PI_REGIMES)


def _msg(regime: str, idx: tuple, a: np.ndarray, err: float, what: str = "log") -> str:
    return (
        f"{what}: regime {regime}, element {idx}: error {err / EPS:.3g} ulps "
        f"(bound {BOUND / EPS:g}); {describe_group(a)}; A = {a.tolist()!r}"
    )


def _theta_mp(lg: np.ndarray) -> mp.mpf:
    """|omega| of a float log, exactly (mpmath)."""
    with mp.workdps(DPS):
        return mp.sqrt(mp.fsum(mp.mpf(float(v)) ** 2 for v in (lg[2, 1], lg[0, 2], lg[1, 0])))


def _assert_log_structure(lg: np.ndarray, where: str) -> None:
    """[[lam I + skew, u], [0, 0]] exactly, and theta in [0, pi].

    theta may exceed pi only by the rounding of the three components of omega
    (relative 2^-53 each): |omega_hat| <= pi (1 + 4 eps).
    """
    assert np.array_equal(lg[3], np.zeros(4)), f"{where}: bottom row {lg[3]}"
    assert lg[0, 0] == lg[1, 1] == lg[2, 2], f"{where}: diagonal {np.diag(lg)}"
    blk = lg[:3, :3]
    assert np.array_equal(blk - np.diag(np.diag(blk)), -(blk - np.diag(np.diag(blk))).T), (
        f"{where}: off-diagonal part not skew: {blk.tolist()}"
    )
    theta = _theta_mp(lg)
    assert theta <= mp.pi * (1 + 4 * EPS), f"{where}: theta = {theta} > pi"


@pytest.mark.parametrize("regime", FORWARD_REGIMES)
@given(data=st.data())
def test_log_accuracy(regime: str, data: st.DataObject) -> None:
    a = data.draw(sim3_group(regime), label="A")
    lg = strict_call(simlie.log, a)
    assert isinstance(lg, np.ndarray) and lg.dtype == np.float64, type(lg)
    assert lg.shape == a.shape, (lg.shape, a.shape)
    for idx in np.ndindex(a.shape[:-2]):
        _assert_log_structure(lg[idx], f"{regime} element {idx}")
        ref = ref_log_details(a[idx])
        err = rel_err(lg[idx], ref.L)
        record_error("log normwise", regime, err)
        assert err <= BOUND, _msg(regime, idx, a[idx], err)


def _backward_error(lg: np.ndarray, sim: mp.matrix) -> tuple[float, float]:
    """(||expm(L_hat) - S||_F, ||S||_F) in mpmath; expm of the exact float L_hat."""
    with mp.workdps(DPS):
        e = expm_4x4_mp(to_mp(lg))
        return float(fro(e - sim)), float(fro(sim))


@pytest.mark.parametrize("regime", ["near_pi", "noisy_near_pi"])
@given(data=st.data())
def test_log_near_pi(regime: str, data: st.DataObject) -> None:
    """theta = pi - delta, delta = 10^-k (k = 1..16) and pi - float(pi), any scale.

    delta_ref = pi - theta_ref is that of the nearest similarity (mpmath). If
    delta_ref > FLIP_WINDOW: the 4-ulp forward bound. Otherwise the result must be
    either within 4 ulps of the reference, or the other branch: omega_hat . omega_ref
    < 0 and backward error
        ||exp(L_hat) - S||_F <= 4 eps (sigma_max ||L_hat||_F + ||S||_F)
                                + sqrt(2) s (delta_ref + FLIP_WINDOW),
    i.e. L_hat is a 4-ulp-accurate log of a similarity whose rotation differs from
    S's by an angle of at most delta_ref + FLIP_WINDOW (each side of pi), where
    ||R_eps - I||_F = 2 sqrt(2) sin(eps/2) <= sqrt(2) eps for a rotation by eps.
    sigma_max is the largest singular value of exp's Jacobian at L_hat.
    """
    a = data.draw(sim3_group(regime, shape=()), label="A")
    lg = strict_call(simlie.log, a)
    _assert_log_structure(lg, regime)
    ref = ref_log_details(a, axis_hint=_omega(lg))
    with mp.workdps(DPS):
        delta_ref = float(mp.pi - ref.theta)
    err = rel_err(lg, ref.L)
    in_window = delta_ref <= FLIP_WINDOW
    record_error("log normwise", regime + (" window" if in_window else ""), err)
    if not in_window or err <= BOUND:
        assert err <= BOUND, _msg(f"{regime} (delta_ref = {delta_ref:.3g})", (), a, err)
        return
    with mp.workdps(DPS):
        w_hat = to_mp(_omega(lg))
        dot = mp.fsum(w_hat[i] * ref.omega[i] for i in range(3))
        s = float(mp.exp(ref.lam))
    assert dot < 0, _msg(
        f"{regime} window, not a branch flip (delta_ref={delta_ref:.3g})", (), a, err
    )
    back, s_norm = _backward_error(lg, ref.S)
    _, smax = exp_singular_values(to_mp(lg))
    l_norm = float(fro(to_mp(lg)))
    allowed = 4 * EPS * (smax * l_norm + s_norm) + math.sqrt(2) * s * (delta_ref + FLIP_WINDOW)
    record_error("log backward (flip)", regime + " window", back / s_norm)
    assert back <= allowed, (
        f"near_pi flip: backward error {back / s_norm / EPS:.3g} ulps of ||S|| > allowed "
        f"{allowed / s_norm / EPS:.3g}; delta_ref = {delta_ref:.3g}; A = {a.tolist()!r}"
    )


def _omega(lg: np.ndarray) -> np.ndarray:
    return np.array([lg[2, 1], lg[0, 2], lg[1, 0]])


@given(data=st.data())
def test_log_exact_pi(data: st.DataObject) -> None:
    """A half-turn (quaternion scalar part exactly 0, so the float block is exactly
    symmetric and its polar factor a rotation by exactly pi): both axis signs give
    valid principal logs. The reference takes the sign of the returned axis, and the
    4-ulp bound applies to that log; the returned angle is pi to rounding."""
    a = data.draw(sim3_group("exact_pi", shape=()), label="A")
    lg = strict_call(simlie.log, a)
    _assert_log_structure(lg, "exact_pi")
    ref = ref_log_details(a, axis_hint=_omega(lg))
    err = rel_err(lg, ref.L)
    record_error("log normwise", "exact_pi", err)
    assert err <= BOUND, _msg("exact_pi", (), a, err)


def _assert_roundtrip_group(a, lg, back, sim, regime, extra: float = 0.0) -> None:
    """||exp(log A) - A||_F <= ||A - S|| + 4 eps (sigma_max ||L|| + ||S||) + extra."""
    _, smax = exp_singular_values(to_mp(lg))
    with mp.workdps(DPS):
        am = to_mp(a)
        dist = float(fro(am - sim))
        err = float(fro(to_mp(back) - am))
        a_norm = float(fro(am))
        l_norm = float(fro(to_mp(lg)))
    allowed = dist + 4 * EPS * (smax * l_norm + float(fro(sim))) + extra
    record_error("exp(log A) vs A", regime, err / a_norm)
    assert err <= allowed, (
        f"exp(log A): regime {regime}: error {err / a_norm / EPS:.3g} ulps of ||A||, allowed "
        f"{allowed / a_norm / EPS:.3g} (sigma_max = {smax:.3g}, ||A - S|| = {dist:.3g}); "
        f"{describe_group(a)}; A = {a.tolist()!r}"
    )


def _assert_roundtrip_group(a, lg, back, sim, regime, extra: float = 0.0) -> None:
    """||exp(log A) - A||_F <= ||A - S||_F + 4 eps (sigma_max ||L_hat||_F + ||S||_F) + extra.

    exp(L_hat) - A = [fl(exp(L_hat)) - exp(L_hat)] + [exp(L_hat) - exp(L*)] + [S - A]
    with L* = log S: the float exp adds 4 eps ||exp L_hat|| (~ ||S||), a 4-ulp
    accurate log moves exp by at most sigma_max 4 eps ||L*|| (first order; sigma_max
    of exp's Jacobian, taken at L_hat), and A differs from its nearest similarity S.
    """
    _, smax = exp_singular_values(to_mp(lg))
    with mp.workdps(DPS):
        am = to_mp(a)
        dist = float(fro(am - sim))
        err = float(fro(to_mp(back) - am))
        a_norm = float(fro(am))
        l_norm = float(fro(to_mp(lg)))
        s_norm = float(fro(sim))
    allowed = dist + 4 * EPS * (smax * l_norm + s_norm) + extra
    record_error("exp(log A) vs A", regime, err / a_norm)
    assert err <= allowed, (
        f"exp(log A): regime {regime}: error {err / a_norm / EPS:.3g} ulps of ||A||, allowed "
        f"{allowed / a_norm / EPS:.3g} (sigma_max = {smax:.3g}, ||A - S|| = {dist:.3g}); "
        f"{describe_group(a)}; A = {a.tolist()!r}"
    )


@pytest.mark.parametrize("regime", GROUP_REGIMES)
@given(data=st.data())
def test_exp_of_log(regime: str, data: st.DataObject) -> None:
    """exp(log(A)) ~ A, with the derived bound of ``_assert_roundtrip_group``.

    Near pi, inside the flip window, the other branch is a log of a rotation up to
    delta_ref + FLIP_WINDOW away (see test_log_near_pi): sqrt(2) s (delta_ref +
    FLIP_WINDOW) is added there. At an exact half-turn any sign is valid (no term).
    """
    a = data.draw(sim3_group(regime, shape=()), label="A")
    lg = strict_call(simlie.log, a)
    back = strict_call(simlie.exp, lg)
    ref = ref_log_details(a, axis_hint=_omega(lg))
    with mp.workdps(DPS):
        delta_ref = float(mp.pi - ref.theta)
        s = float(mp.exp(ref.lam))
    extra = 0.0
    if delta_ref <= FLIP_WINDOW:
        extra = math.sqrt(2) * s * (delta_ref + FLIP_WINDOW)
    _assert_roundtrip_group(a, lg, back, ref.S, regime, extra)


ROUNDTRIP_ALGEBRA = (
    "generic",
    "tiny",
    "phi_below",
    "phi_above",
    "psi_below",
    "psi_above",
    "near_pi",
    "large_lam",
    "extreme_translation",
)


@pytest.mark.parametrize("regime", ROUNDTRIP_ALGEBRA)
@given(data=st.data())
def test_log_of_exp(regime: str, data: st.DataObject) -> None:
    """log(exp(X)) ~ X for theta < pi (theta <= 3, or pi - theta >= 1e-10 near pi).

    Derived bound: A_hat = exp(X) in float64 differs from exp(X) by dA (measured in
    mpmath). The log of the nearest similarity has derivative J^+ (J = exp's
    Jacobian at X; the nearest-point projection is orthogonal to first order), so
    ||log(A_hat) - X||_F <= ||dA||_F / sigma_min, and log adds its own 4 ulps:
        ||L_hat - X||_F <= ||dA||_F / sigma_min + 4 eps (||X||_F + ||dA||_F / sigma_min).
    """
    max_theta = math.pi - 1e-10 if regime == "near_pi" else 3.0
    xi = data.draw(sim3_tangent(regime, shape=(), max_theta=max_theta), label="xi")
    x = hat_np(xi)
    a_hat = strict_call(simlie.exp, x)
    lg = strict_call(simlie.log, a_hat)
    xm = to_mp(x)
    smin, _ = exp_singular_values(xm)
    ref_a = ref_exp_mp(x)
    with mp.workdps(DPS):
        da = float(fro(to_mp(a_hat) - ref_a))
        x_norm = float(fro(xm))
        err = float(fro(to_mp(lg) - xm))
    allowed = da / smin + 4 * EPS * (x_norm + da / smin)
    rel = err / x_norm if x_norm > 0 else (0.0 if err == 0 else math.inf)
    record_error("log(exp X) vs X", regime, rel)
    assert err <= allowed, (
        f"log(exp X): regime {regime}: |L - X| = {err:.3g} > allowed {allowed:.3g} "
        f"(|X| = {x_norm:.3g}, |dA| = {da:.3g}, sigma_min = {smin:.3g}); "
        f"{describe_algebra(x)}; X = {x.tolist()!r}"
    )


# ---------------------------------------------------------------------------
# batches, exact values, switch points, the reference itself


@given(shape=batch_shapes(), data=st.data())
def test_log_batch_matches_elementwise(shape: tuple[int, ...], data: st.DataObject) -> None:
    regime = data.draw(st.sampled_from(FORWARD_REGIMES), label="regime")
    a = data.draw(sim3_group(regime, shape=shape), label="A")
    lg = strict_call(simlie.log, a)
    assert lg.shape == a.shape
    for idx in np.ndindex(shape):
        single = strict_call(simlie.log, a[idx])
        assert single.shape == (4, 4)
        with mp.workdps(DPS):
            ref = to_mp(single)
            den = fro(ref)
            diff = float(fro(to_mp(lg[idx]) - ref) / den) if den > 0 else float(fro(to_mp(lg[idx])))
        assert diff <= 2 * BOUND, f"{regime} element {idx}: batch vs single {diff / EPS:.3g} ulps"


def test_log_of_identity_is_zero() -> None:
    for shape in [(), (1,), (3, 1, 2)]:
        a = np.broadcast_to(np.eye(4), (*shape, 4, 4)).copy()
        lg = strict_call(simlie.log, a)
        assert lg.shape == a.shape
        assert np.array_equal(lg, np.zeros_like(a)), lg


@pytest.mark.parametrize("name", ["PHI_SERIES_RADIUS", "PSI_SERIES_RADIUS"])
@pytest.mark.parametrize("k", [-2, -1, 0, 1, 2])
@pytest.mark.parametrize("direction", ["lam+", "lam-", "theta", "diag"])
def test_log_at_switch_points(name: str, k: int, direction: str) -> None:
    xi = switch_point_tangent(name, k, direction)
    theta = math.hypot(*xi[3:6])
    if theta > 3.0:
        pytest.skip("radius beyond theta = 3: not a principal log")
    axis = xi[3:6] / theta if theta > 0 else np.array([1.0, 0.0, 0.0])
    q0, sv = math.cos(theta / 2), math.sin(theta / 2)
    a = group_matrix(q0, tuple(sv * axis), float(xi[6]), tuple(xi[:3]))
    lg = strict_call(simlie.log, a)
    err = rel_err(lg, ref_log_details(a).L)
    record_error("log normwise", f"switch {name[:3]}", err)
    assert err <= BOUND, _msg(f"{name} {k:+d} ulps {direction}", (), a, err)


LOG_EDGE_CASES = {
    # (theta, axis, lam, w)
    "theta=0": (0.0, (1.0, 0.0, 0.0), 0.7, (0.3, -0.2, 0.1)),
    "theta=0,lam=0 (pure translation)": (0.0, (1.0, 0.0, 0.0), 0.0, (1.0, 2.0, 3.0)),
    "theta=min subnormal": (5e-324, (0.0, 0.0, 1.0), 0.7, (0.3, -0.2, 0.1)),
    "theta=1e-300 oblique": (1e-300, (0.6, -0.8, 0.0), 0.7, (0.3, -0.2, 0.1)),
    "theta=1e-160": (1e-160, (0.0, 1.0, 0.0), -0.7, (0.3, -0.2, 0.1)),
    "theta=1e-8,lam=1e-8": (1e-8, (0.0, 0.0, 1.0), 1e-8, (0.3, -0.2, 0.1)),
    "theta=1e-8,lam=1e-8,w=1e-8": (1e-8, (0.0, 0.0, 1.0), 1e-8, (1e-8, -2e-8, 0.0)),
    "lam=subnormal": (0.5, (0.0, 0.0, 1.0), 5e-324, (1.0, 2.0, 3.0)),
    "theta=3,lam=0": (3.0, (0.0, 0.0, 1.0), 0.0, (1.0, 2.0, 3.0)),
}


@pytest.mark.parametrize("name", list(LOG_EDGE_CASES))
def test_log_edge_cases(name: str) -> None:
    theta, axis, lam, w = LOG_EDGE_CASES[name]
    qv = tuple(math.sin(theta / 2) * c for c in axis)
    a = group_matrix(math.cos(theta / 2), qv, lam, w)
    lg = strict_call(simlie.log, a)
    _assert_log_structure(lg, name)
    err = rel_err(lg, ref_log_details(a).L)
    record_error("log normwise", "edge cases", err)
    assert err <= BOUND, _msg(name, (), a, err)


@given(data=st.data())
def test_reference_log_matches_mp_logm(data: st.DataObject) -> None:
    """Cross-check of the assembled reference with mp.logm of the 4x4 similarity,
    where mp.logm is reliable (theta <= 2.5, |lam| <= 3, |w| ~ 1)."""
    a = data.draw(sim3_group("generic", shape=()), label="A")
    ref = ref_log_details(a)
    assume(ref.theta <= 2.5)
    with mp.workdps(DPS):
        other = mp.logm(ref.S)
        imag = max(abs(mp.im(v)) for v in other)
        diff = fro(other.apply(mp.re) - ref.L) / max(fro(ref.L), mp.mpf(1))
    assert imag <= mp.mpf(10) ** -40 and diff <= mp.mpf(10) ** -40, (
        f"reference log vs mp.logm: {mp.nstr(diff, 3)} (imag {mp.nstr(imag, 3)}); "
        f"A = {a.tolist()!r}"
    )


@pytest.mark.parametrize("i", [0, 1, 2])
@pytest.mark.parametrize("lam", [0.0, 0.5, -2.0])
def test_log_of_coordinate_half_turns(i: int, lam: float) -> None:
    """diag(-1, -1, 1) etc. (times e^lam): exact half-turns; either axis sign is a
    valid log, the reference takes the returned one, 4-ulp bound."""
    a = -np.eye(4) * math.exp(lam)
    a[i, i] = math.exp(lam)
    a[3, 3] = 1.0
    a[:3, 3] = [0.5, -2.0, 1.0]
    lg = strict_call(simlie.log, a)
    _assert_log_structure(lg, f"half-turn about e_{i}")
    err = rel_err(lg, ref_log_details(a, axis_hint=_omega(lg)).L)
    assert err <= BOUND, _msg(f"half-turn e_{i}", (), a, err)
    back = strict_call(simlie.exp, lg)
    _assert_roundtrip_group(a, lg, back, to_mp(a), "coordinate half-turn")
