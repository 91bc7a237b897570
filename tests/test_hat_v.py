"""hat/vee (exact, documented ordering) and V, V^-1 against mpmath.

V reference: column j of V is the top-right column of mp.expm([[lam I + Omega,
e_j], [0, 0]]) (the power series sum_k G^k e_j / (k+1)!, Prop. 4.2), at 50
digits; V^-1 is mp.inverse of it. Bounds: 4 * 2^-52 normwise relative for both.
"""

from __future__ import annotations

import math

import mpmath as mp
import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from reference import (
    DPS,
    EPS,
    UNDERFLOW,
    check_close,
    fro,
    record_error,
    ref_v_inverse_mp,
    ref_v_matrix_mp,
    rel_err,
    strict_call,
    to_mp,
)
from strategies import ALGEBRA_REGIMES, batch_shapes, hat_np, sim3_tangent
from test_exp import switch_point_tangent

import simlie

BOUND = 4 * EPS


# ---------------------------------------------------------------------------
# hat / vee


@pytest.mark.parametrize("regime", ALGEBRA_REGIMES)
@given(data=st.data())
def test_hat_vee_exact_round_trip(regime: str, data: st.DataObject) -> None:
    xi = data.draw(sim3_tangent(regime), label="xi")
    x = strict_call(simlie.hat, xi)
    assert x.shape == (*xi.shape[:-1], 4, 4) and x.dtype == np.float64
    assert np.array_equal(x, hat_np(xi)), f"hat(xi) differs from the documented layout: {xi!r}"
    back = strict_call(simlie.vee, x)
    assert back.shape == xi.shape and back.dtype == np.float64
    assert np.array_equal(back, xi), f"vee(hat(xi)) != xi: {xi!r} -> {back!r}"
    assert np.array_equal(strict_call(simlie.vee, hat_np(xi)), xi)


# The documented layout, written out by hand (Sophus order u, omega, lam).
HAT_BASIS = {
    0: [[0, 0, 0, 1], [0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]],
    1: [[0, 0, 0, 0], [0, 0, 0, 1], [0, 0, 0, 0], [0, 0, 0, 0]],
    2: [[0, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 1], [0, 0, 0, 0]],
    3: [[0, 0, 0, 0], [0, 0, -1, 0], [0, 1, 0, 0], [0, 0, 0, 0]],
    4: [[0, 0, 1, 0], [0, 0, 0, 0], [-1, 0, 0, 0], [0, 0, 0, 0]],
    5: [[0, -1, 0, 0], [1, 0, 0, 0], [0, 0, 0, 0], [0, 0, 0, 0]],
    6: [[1, 0, 0, 0], [0, 1, 0, 0], [0, 0, 1, 0], [0, 0, 0, 0]],
}


@pytest.mark.parametrize("k", sorted(HAT_BASIS))
def test_hat_ordering(k: int) -> None:
    xi = np.zeros(7)
    xi[k] = 1.0
    assert np.array_equal(strict_call(simlie.hat, xi), np.array(HAT_BASIS[k], dtype=float))
    assert np.array_equal(strict_call(simlie.vee, np.array(HAT_BASIS[k], dtype=float)), xi)


def test_hat_rotation_part_is_cross_product() -> None:
    """hat3(w) x = w x x, checked on small integers (all products exact)."""
    rng = np.random.default_rng(12345)
    for _ in range(20):
        w = rng.integers(-9, 10, size=3).astype(float)
        v = rng.integers(-9, 10, size=3).astype(float)
        xi = np.concatenate([[0.0, 0.0, 0.0], w, [0.0]])
        x = strict_call(simlie.hat, xi)
        assert np.array_equal(x[:3, :3] @ v, np.cross(w, v)), (w, v)


@given(shape=batch_shapes())
def test_hat_vee_batch_shapes(shape: tuple[int, ...]) -> None:
    xi = np.arange(float(np.prod(shape, dtype=int) * 7)).reshape((*shape, 7))
    x = strict_call(simlie.hat, xi)
    assert x.shape == (*shape, 4, 4)
    for idx in np.ndindex(shape):
        assert np.array_equal(x[idx], strict_call(simlie.hat, xi[idx]))
    assert np.array_equal(strict_call(simlie.vee, x), xi)


# ---------------------------------------------------------------------------
# V and V^-1


def _split(xi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    return np.array(xi[..., 3:6]), np.array(xi[..., 6])


def _msg(what: str, regime: str, idx: tuple, xi: np.ndarray, err: float) -> str:
    lam, w = float(xi[6]), xi[3:6]
    theta = math.hypot(*(float(v) for v in w))
    return (
        f"{what}: regime {regime}, element {idx}: {err / EPS:.3g} ulps (bound "
        f"{BOUND / EPS:g}); lam={lam!r}, theta={theta!r}, |z|={math.hypot(lam, theta)!r}; "
        f"omega={w.tolist()!r}"
    )


@pytest.mark.parametrize("regime", ALGEBRA_REGIMES)
@given(data=st.data())
def test_v_matrix_accuracy(regime: str, data: st.DataObject) -> None:
    xi = data.draw(sim3_tangent(regime), label="xi")
    omega, lam = _split(xi)
    v = strict_call(simlie.v_matrix, omega, lam)
    assert v.shape == (*xi.shape[:-1], 3, 3) and v.dtype == np.float64
    for idx in np.ndindex(xi.shape[:-1]):
        ok, err = check_close(v[idx], ref_v_matrix_mp(omega[idx], lam[idx]))
        record_error("v_matrix", regime, err)
        assert ok, _msg("v_matrix", regime, idx, xi[idx], err)


# V^-1 is what log needs (theta <= pi); large_theta includes lam = 0, theta = 2 pi k,
# where V is singular, so it is left out; large_lam is restricted to theta <= 3.
V_INVERSE_REGIMES = tuple(r for r in ALGEBRA_REGIMES if r not in ("large_theta", "huge_theta"))
#: The derived absolute error bound of the reduced angle (derivations/angle_reduction.py).
RHO_ERROR = mp.mpf(2) ** -58


def v_inverse_allowance(omega: np.ndarray, lam: float) -> float:
    """4 ulps plus the sensitivity of V^-1 to an error RHO_ERROR in the reduced angle:
    d psi / d rho = -i psi e^zr / expm1(zr) (zr = lam + i rho), on the plane part, whose
    Frobenius norm sqrt(2) |psi| is at most ||V^-1||_F: relative RHO_ERROR |e^zr / expm1(zr)|.
    Near lam = 0, theta = 2 pi k V is nearly singular and this dominates."""
    w = [float(v) for v in omega]
    big = max(abs(v) for v in w)
    with mp.workdps(DPS + 20 + math.ceil(math.log10(big))):
        theta = mp.sqrt(mp.fsum(mp.mpf(v) ** 2 for v in w))
        rho = theta - 2 * mp.pi * mp.nint(theta / (2 * mp.pi))
        zr = mp.mpc(lam, rho)
        sensitivity = abs(mp.exp(zr) / mp.expm1(zr))
    return float(BOUND + RHO_ERROR * sensitivity)


@given(data=st.data())
def test_v_inverse_huge_theta(data: st.DataObject) -> None:
    """V^-1 at huge angles (theta up to the largest float, multiples of 2 pi, both sides of
    the reduction's switch) within :func:`v_inverse_allowance` of mp.inverse(V_ref)."""
    xi = data.draw(sim3_tangent("huge_theta"), label="xi")
    omega, lam = _split(xi)
    for idx in np.ndindex(xi.shape[:-1]):
        ref = ref_v_inverse_mp(omega[idx], lam[idx])
        if max(abs(v) for v in ref) > 1.7976931348623157e308:  # V^-1 not representable
            with pytest.raises(simlie.SingularVError):
                strict_call(simlie.v_inverse, omega[idx], lam[idx])
            continue
        w = strict_call(simlie.v_inverse, omega[idx], lam[idx])
        allowed = v_inverse_allowance(omega[idx], float(lam[idx]))
        err = rel_err(w, ref)
        record_error("v_inverse", "huge_theta", err)
        assert err <= allowed, _msg("v_inverse", "huge_theta", idx, xi[idx], err) + (
            f"; allowed {allowed / EPS:.3g} ulps"
        )


@pytest.mark.parametrize("regime", V_INVERSE_REGIMES)
@given(data=st.data())
def test_v_inverse_accuracy(regime: str, data: st.DataObject) -> None:
    """V^-1 within 4 ulps of mp.inverse(V_ref), and V^-1 V = I to the derived bound
    ||W_hat V_hat - I||_F <= 8 eps (1 + 2 eps) ||W||_F ||V||_F (both factors 4-ulp
    accurate; the product is formed exactly in mpmath) + the UNDERFLOW terms
    UNDERFLOW (||W||_F + ||V||_F), each doubled for the cross term bound."""
    xi = data.draw(sim3_tangent(regime, max_theta=math.pi), label="xi")
    omega, lam = _split(xi)
    w = strict_call(simlie.v_inverse, omega, lam)
    v = strict_call(simlie.v_matrix, omega, lam)
    assert w.shape == (*xi.shape[:-1], 3, 3) and w.dtype == np.float64
    for idx in np.ndindex(xi.shape[:-1]):
        v_ref = ref_v_matrix_mp(omega[idx], lam[idx])
        w_ref = ref_v_inverse_mp(omega[idx], lam[idx])
        ok, err = check_close(w[idx], w_ref)
        record_error("v_inverse", regime, err)
        assert ok, _msg("v_inverse", regime, idx, xi[idx], err)
        with mp.workdps(DPS):
            prod = float(fro(to_mp(w[idx]) * to_mp(v[idx]) - mp.eye(3)))
            allowed = float(8 * EPS * (1 + 2 * EPS) * fro(w_ref) * fro(v_ref)) + 2 * UNDERFLOW * (
                float(fro(w_ref) + fro(v_ref))
            )
        assert prod <= allowed, (
            _msg("v_inverse @ v_matrix - I", regime, idx, xi[idx], prod)
            + f"; allowed {allowed / EPS:.3g} ulps"
        )


@pytest.mark.parametrize("name", ["PHI_SERIES_RADIUS", "PSI_SERIES_RADIUS"])
@pytest.mark.parametrize("k", [-2, -1, 0, 1, 2])
@pytest.mark.parametrize("direction", ["lam+", "lam-", "theta", "diag"])
def test_v_at_switch_points(name: str, k: int, direction: str) -> None:
    """Both sides of each series switch, a few ulps apart, in the four directions."""
    xi = switch_point_tangent(name, k, direction)
    omega, lam = _split(xi)
    ok, err = check_close(strict_call(simlie.v_matrix, omega, lam), ref_v_matrix_mp(omega, lam))
    record_error("v_matrix", f"switch {name[:3]}", err)
    assert ok, _msg("v_matrix", f"{name} {k:+d} {direction}", (), xi, err)
    ok, err = check_close(strict_call(simlie.v_inverse, omega, lam), ref_v_inverse_mp(omega, lam))
    record_error("v_inverse", f"switch {name[:3]}", err)
    assert ok, _msg("v_inverse", f"{name} {k:+d} {direction}", (), xi, err)


def test_v_at_zero_is_identity() -> None:
    for shape in [(), (1,), (3, 1, 2)]:
        omega, lam = np.zeros((*shape, 3)), np.zeros(shape)
        eye = np.broadcast_to(np.eye(3), (*shape, 3, 3))
        assert np.array_equal(strict_call(simlie.v_matrix, omega, lam), eye)
        assert np.array_equal(strict_call(simlie.v_inverse, omega, lam), eye)


@pytest.mark.parametrize(
    ("w", "representable"),
    [
        # |w| mod 2 pi = 8.5e-4: |psi| = theta / |e^{i rho} - 1| = 1.7e311.
        ((1.4346290474510378e308, 0.0, 0.0), False),
        # |w| mod 2 pi = 0.86: entries up to 1.62e308, representable.
        ((1.5e308, 0.0, 0.0), True),
    ],
)
def test_v_inverse_overflow_raises(w: tuple, representable: bool) -> None:
    """V^-1 beyond the largest float raises SingularVError; just below it is accurate."""
    omega = np.array(w)
    ref = ref_v_inverse_mp(omega, 0.0)
    assert (max(abs(v) for v in ref) <= 1.7976931348623157e308) == representable
    if not representable:
        with pytest.raises(simlie.SingularVError):
            strict_call(simlie.v_inverse, omega, 0.0)
        return
    err = rel_err(strict_call(simlie.v_inverse, omega, 0.0), ref)
    assert err <= v_inverse_allowance(omega, 0.0), f"{err / EPS:.3g} ulps"
