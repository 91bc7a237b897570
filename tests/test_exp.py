"""simlie.exp against the 50-digit mpmath reference, regime by regime.

Bound: every element has ||exp(X) - ref||_F / ||ref||_F <= 4 * 2^-52 (the contract
of the package), in every regime of ``strategies.ALGEBRA_REGIMES``; the regime is a
parameter so a failure names it. Errors are computed in mpmath from the exact float
outputs, so the check itself adds no rounding.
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
    check_close,
    describe_algebra,
    expm_4x4_mp,
    fro,
    gamma_of,
    record_error,
    ref_exp_mp,
    strict_call,
    to_mp,
    v_from_gamma_mp,
)
from strategies import ALGEBRA_REGIMES, batch_shapes, hat_np, series_radius, sim3_algebra

import simlie

BOUND = 4 * EPS


def _fail_msg(regime: str, idx: tuple, x: np.ndarray, err: float, what: str = "exp") -> str:
    return (
        f"{what}: regime {regime}, element {idx}: error {err / EPS:.3g} ulps "
        f"(bound {BOUND / EPS:g}); {describe_algebra(x)}; X = {x.tolist()!r}"
    )


@pytest.mark.parametrize("regime", ALGEBRA_REGIMES)
@given(data=st.data())
def test_exp_accuracy(regime: str, data: st.DataObject) -> None:
    x = data.draw(sim3_algebra(regime), label="X")
    e = strict_call(simlie.exp, x)
    assert isinstance(e, np.ndarray) and e.dtype == np.float64, type(e)
    assert e.shape == x.shape, (e.shape, x.shape)
    for idx in np.ndindex(x.shape[:-2]):
        ok, err = check_close(e[idx], ref_exp_mp(x[idx]))
        record_error("exp normwise", regime, err)
        assert ok, _fail_msg(regime, idx, x[idx], err)


@pytest.mark.parametrize("regime", ALGEBRA_REGIMES)
@given(data=st.data())
def test_exp_blocks(regime: str, data: st.DataObject) -> None:
    """Each block accurate on its own scale (the normwise test cannot see a block
    that is small next to the other one, e.g. e^-700 R next to a unit translation).

    Rotation-scale block: ||E - e^G||_F <= 4 eps ||e^G||_F. Translation: t = V u, and
    ||t_hat - t|| <= 4 eps ||V||_F ||u||, the error of a V accurate to 4 ulps applied
    to u (||V||_F ||u|| >= ||V u||; the product itself may cancel, e.g. near
    lam = 0, theta = 2 pi k where V is nearly singular). Both + UNDERFLOW (subnormal
    entries, e.g. e^-740 R).
    """
    x = data.draw(sim3_algebra(regime, shape=()), label="X")
    e = strict_call(simlie.exp, x)
    ref = ref_exp_mp(x)
    ok, err = check_close(e[:3, :3], ref[0:3, 0:3])
    record_error("exp block e^Gamma", regime, err)
    assert ok, _fail_msg(regime, (), x, err, "exp 3x3 block")
    with mp.workdps(DPS):
        scale = fro(v_from_gamma_mp(gamma_of(x))) * fro(to_mp(x[:3, 3]))
    ok, err = check_close(e[:3, 3], ref[0:3, 3], scale=scale)
    record_error("exp translation", regime, err)
    assert ok, _fail_msg(regime, (), x, err, "exp translation (/|V||u|)")
    assert np.array_equal(e[3], [0.0, 0.0, 0.0, 1.0]), e[3]


# ---------------------------------------------------------------------------
# lam = 0: the rigid-motion exponential (SE(3))


def _se3_exp_mp(x: np.ndarray) -> mp.matrix:
    """Classical SE(3) exponential (Rodrigues + its V) in mpmath, independent of expm.

    R = I + A K + B K^2, V = I + B K + C K^2 with A = sin t / t, B = (1 - cos t) / t^2,
    C = (t - sin t) / t^3 (t = theta, K = hat3(omega)); Taylor series for t < 1e-3
    (terms up to t^40: remainder < 1e-120), the closed forms otherwise at 50 digits.
    """
    with mp.workdps(DPS):
        k = to_mp(x[:3, :3])
        u = to_mp(x[:3, 3])
        t = mp.sqrt(k[2, 1] ** 2 + k[0, 2] ** 2 + k[1, 0] ** 2)
        if t < mp.mpf("1e-3"):
            series = [
                mp.fsum((-1) ** j * t ** (2 * j) / mp.factorial(2 * j + d) for j in range(20))
                for d in (1, 2, 3)
            ]
            a, b, c = series
        else:
            a, b, c = mp.sin(t) / t, (1 - mp.cos(t)) / t**2, (t - mp.sin(t)) / t**3
        k2 = k * k
        rot = mp.eye(3) + a * k + b * k2
        v = mp.eye(3) + b * k + c * k2
        out = mp.eye(4)
        tr = v * u
        for i in range(3):
            for j in range(3):
                out[i, j] = rot[i, j]
            out[i, 3] = tr[i]
        return out


SE3_REGIMES = (
    "generic",
    "tiny",
    "phi_below",
    "phi_above",
    "near_pi",
    "large_theta",
    "extreme_translation",
)


@pytest.mark.parametrize("regime", SE3_REGIMES)
@given(data=st.data())
def test_exp_rigid_motion(regime: str, data: st.DataObject) -> None:
    """exp at lam = 0 is in SE(3) to rounding and equals the rigid-motion exponential.

    Derived bounds, from the 4-ulp blockwise accuracy ||R_hat - R||_F <= 4 eps sqrt(3)
    (test_exp_blocks): ||R_hat^T R_hat - I||_F <= 2 ||dR||_F + ||dR||_F^2 <= 8 sqrt(3)
    eps (1 + eps), and |det R_hat - 1| <= ||R||_F ||dR||_F + O(eps^2) <= 12 eps (1 + eps).
    Both products are computed exactly in mpmath.
    """
    x = data.draw(sim3_algebra(regime, shape=()), label="X")
    for i in range(3):
        x[i, i] = 0.0
    e = strict_call(simlie.exp, x)
    ok, err = check_close(e, _se3_exp_mp(x))
    record_error("exp SE(3) vs Rodrigues", regime, err)
    assert ok, _fail_msg(regime, (), x, err, "exp (lam = 0) vs SE(3) formula")
    with mp.workdps(DPS):
        r = to_mp(e[:3, :3])
        orth = float(fro(r.T * r - mp.eye(3)))
        det_err = float(abs(mp.det(r) - 1))
    assert orth <= 8 * math.sqrt(3) * EPS * (1 + EPS), (
        f"R^T R - I: {orth / EPS:.3g} ulps; {describe_algebra(x)}; X = {x.tolist()!r}"
    )
    assert det_err <= 12 * EPS * (1 + EPS), (
        f"det R - 1: {det_err / EPS:.3g} ulps; {describe_algebra(x)}; X = {x.tolist()!r}"
    )


# ---------------------------------------------------------------------------
# exact values, batches, the switch points, the reference itself


@pytest.mark.parametrize("shape", [(), (1,), (3, 1, 2)])
def test_exp_of_zero_is_identity(shape: tuple[int, ...]) -> None:
    x = np.zeros((*shape, 4, 4))
    e = strict_call(simlie.exp, x)
    assert e.shape == x.shape
    assert np.array_equal(e, np.broadcast_to(np.eye(4), x.shape)), e
    assert np.array_equal(strict_call(simlie.exp, -x), e)  # -0.0 entries


@given(shape=batch_shapes(), data=st.data())
def test_exp_batch_matches_elementwise(shape: tuple[int, ...], data: st.DataObject) -> None:
    """Batched and one-by-one results agree (each is within 4 ulps of the same
    reference, so they differ by at most 8 ulps relative)."""
    regime = data.draw(st.sampled_from(ALGEBRA_REGIMES), label="regime")
    x = data.draw(sim3_algebra(regime, shape=shape), label="X")
    e = strict_call(simlie.exp, x)
    assert e.shape == x.shape
    for idx in np.ndindex(shape):
        single = strict_call(simlie.exp, x[idx])
        assert single.shape == (4, 4)
        with mp.workdps(DPS):
            ref = to_mp(single)
            diff = float(fro(to_mp(e[idx]) - ref) / fro(ref))
        assert diff <= 2 * BOUND, f"{regime} element {idx}: batch vs single {diff / EPS:.3g} ulps"


def _switch_cases() -> list:
    cases = []
    for name in ("PHI_SERIES_RADIUS", "PSI_SERIES_RADIUS"):
        for k in (-2, -1, 0, 1, 2):
            for direction in ("lam+", "lam-", "theta", "diag"):
                cases.append((name, k, direction))
    return cases


def switch_point_tangent(name: str, k: int, direction: str) -> np.ndarray:
    """xi with |z| = radius moved by k ulps, along lam, -lam, theta or the diagonal."""
    r = series_radius(name)
    for _ in range(abs(k)):
        r = math.nextafter(r, math.inf if k > 0 else 0.0)
    lam, theta = {
        "lam+": (r, 0.0),
        "lam-": (-r, 0.0),
        "theta": (0.0, r),
        "diag": (r / math.sqrt(2), r / math.sqrt(2)),
    }[direction]
    axis = np.array([2.0, -1.0, 2.0]) / 3.0  # exact-ish unit axis (norm 1 to rounding)
    return np.array([0.5, -1.0, 0.25, *(theta * axis), lam])


@pytest.mark.parametrize(("name", "k", "direction"), _switch_cases())
def test_exp_at_switch_points(name: str, k: int, direction: str) -> None:
    x = hat_np(switch_point_tangent(name, k, direction))
    ok, err = check_close(strict_call(simlie.exp, x), ref_exp_mp(x))
    record_error("exp normwise", f"switch {name[:3]}", err)
    assert ok, _fail_msg(f"{name} {k:+d} ulps {direction}", (), x, err)


EDGE_TANGENTS = {
    "theta=0": [0.3, -0.2, 0.1, 0.0, 0.0, 0.0, 0.7],
    "theta=min subnormal": [0.3, -0.2, 0.1, 5e-324, 0.0, 0.0, 0.7],
    "theta=1e-300 oblique": [0.3, -0.2, 0.1, 6e-301, -8e-301, 0.0, 0.7],
    "theta=1e-160": [0.3, -0.2, 0.1, 0.0, 1e-160, 0.0, -0.7],
    "theta=1e-8": [0.3, -0.2, 0.1, 0.0, 0.0, 1e-8, 1e-8],
    "lam=0,theta=0 (pure translation)": [1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 0.0],
    "lam=subnormal,theta=0": [1.0, 2.0, 3.0, 0.0, 0.0, 0.0, -5e-324],
    "theta=2pi,lam=0": [1.0, 2.0, 3.0, 0.0, 0.0, 2 * math.pi, 0.0],
    "theta=pi": [1.0, 2.0, 3.0, math.pi, 0.0, 0.0, 0.0],
    "lam=709": [1.0, -1.0, 1.0, 0.0, 1.0, 0.0, 709.0],
    "lam=-745": [1.0, -1.0, 1.0, 0.0, 1.0, 0.0, -745.0],
}


@pytest.mark.parametrize("name", list(EDGE_TANGENTS))
def test_exp_edge_cases(name: str) -> None:
    x = hat_np(np.array(EDGE_TANGENTS[name]))
    ok, err = check_close(strict_call(simlie.exp, x), ref_exp_mp(x))
    assert ok, _fail_msg(name, (), x, err)


@pytest.mark.parametrize(
    "regime", ["generic", "large_lam", "large_theta", "tiny", "extreme_translation"]
)
@given(data=st.data())
def test_reference_exp_is_converged(regime: str, data: st.DataObject) -> None:
    """The 50-digit reference agrees with mp.expm at 90 digits to 1e-40 (normwise)."""
    x = data.draw(sim3_algebra(regime, shape=()), label="X")
    ref = ref_exp_mp(x)
    with mp.workdps(90):
        hi = expm_4x4_mp(to_mp(x))
        diff = fro(hi - ref) / fro(hi)
    assert diff <= mp.mpf(10) ** -40, f"{regime}: reference off by {mp.nstr(diff, 3)}"
