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
    CLOSED_FORM_THETA,
    DPS,
    EPS,
    check_close,
    describe_algebra,
    exp_closed_form_mp,
    expm_4x4_mp,
    fro,
    record_error,
    ref_exp_mp,
    ref_v_matrix_mp,
    strict_call,
    to_mp,
)
from strategies import (
    ALGEBRA_REGIMES,
    LARGEST_FLOAT,
    angle_switch,
    batch_shapes,
    hat_np,
    series_radius,
    sim3_algebra,
    unit_axes,
)

import simlie
from simlie._precise import angle_parts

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
        v_ref = ref_v_matrix_mp([x[2, 1], x[0, 2], x[1, 0]], x[0, 0])  # closed form if large
        scale = fro(v_ref) * fro(to_mp(x[:3, 3]))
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
    big = float(np.abs(x[:3, :3]).max())
    digits = DPS + 10 + (math.ceil(math.log10(big)) if big > 1 else 0)  # theta's cosine
    with mp.workdps(digits):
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
    "huge_theta",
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


# ---------------------------------------------------------------------------
# the reduced angle (rho = theta mod 2 pi) and the closed-form reference of large angles


@given(
    theta=st.floats(CLOSED_FORM_THETA, 1e4),
    axis=unit_axes(),
    lam=st.floats(-3.0, 3.0),
    u=st.tuples(*[st.floats(-2.0, 2.0)] * 3),
)
def test_reference_closed_form_matches_expm(
    theta: float, axis: tuple, lam: float, u: tuple
) -> None:
    """Above CLOSED_FORM_THETA the reference is the closed form (Rodrigues and the
    integral of e^{(lam + i theta) t}); where mp.expm is still affordable they agree."""
    x = hat_np(np.array([*u, *(theta * c for c in axis), lam]))
    closed = exp_closed_form_mp(x)
    with mp.workdps(DPS + 10):
        full = expm_4x4_mp(to_mp(x))
        diff = fro(full - closed) / fro(full)
    assert diff <= mp.mpf(10) ** -40, f"closed form off by {mp.nstr(diff, 3)}"


@given(data=st.data())
def test_reference_closed_form_is_converged(data: st.DataObject) -> None:
    """The huge-angle reference's entry (0, 0) equals e^lam (cos t + (1 - cos t) n_0^2)
    evaluated at 40 more digits than the reference uses (theta's digits suffice)."""
    x = data.draw(sim3_algebra("huge_theta", shape=()), label="X")
    ref = ref_exp_mp(x)
    omega = [mp.mpf(float(x[2, 1])), mp.mpf(float(x[0, 2])), mp.mpf(float(x[1, 0]))]
    digits = math.ceil(math.log10(float(max(abs(v) for v in omega)))) + DPS + 50
    with mp.workdps(digits):
        theta = mp.sqrt(mp.fsum(v * v for v in omega))
        lam = mp.mpf(float(x[0, 0]))
        rot = mp.exp(lam) * mp.cos(theta)  # the (1 - cos) n n^T part enters every entry
        diag = rot + mp.exp(lam) * (1 - mp.cos(theta)) * (omega[0] / theta) ** 2
        diff = abs(diag - ref[0, 0])
    assert diff <= mp.mpf(10) ** -45 * max(1, abs(diag)), f"{mp.nstr(diff, 3)}"


def _reduction_error(w: tuple[float, float, float], rho: mp.mpf) -> mp.mpf:
    """The distance of rho from |w| + 2 pi Z, at digits grown with |w| (independent of
    simlie; which multiple is subtracted is free where theta / 2 pi is near a half)."""
    big = max(abs(c) for c in w)
    with mp.workdps(DPS + 20 + (math.ceil(math.log10(big)) if big > 1 else 0)):
        theta = mp.sqrt(mp.fsum(mp.mpf(c) ** 2 for c in w))
        k = mp.nint((theta - rho) / (2 * mp.pi))
        return abs(rho - (theta - 2 * mp.pi * k))


def _switch_angles() -> list[float]:
    """theta = pi (no reduction at or below) and the double-double switch point, with
    three float neighbours on each side."""
    out = []
    for centre in (math.pi, angle_switch()):
        below, above = [centre], [centre]
        for _ in range(3):
            below.append(math.nextafter(below[-1], 0.0))
            above.append(math.nextafter(above[-1], math.inf))
        out += below[::-1] + above[1:]
    return out


@pytest.mark.parametrize("theta", _switch_angles())
@pytest.mark.parametrize("axis", [(1.0, 0.0, 0.0), (0.6, 0.0, -0.8), (0.48, 0.6, 0.64)])
def test_reduced_angle_on_both_sides_of_each_switch(theta: float, axis: tuple) -> None:
    """rho + rho_lo within the derived 2^-58 of |w| mod 2 pi on both sides of theta = pi
    (identity / Cody-Waite) and of ANGLE_DD_LIMIT (Cody-Waite / exact integers), and
    rho = theta (both parts) where theta <= pi."""
    w = tuple(theta * c for c in axis)
    th, th_lo, rho, rho_lo = (float(a[0]) for a in angle_parts(*(np.array([c]) for c in w)))
    with mp.workdps(40):
        err = _reduction_error(w, mp.mpf(rho) + mp.mpf(rho_lo))
    assert err <= mp.mpf(2) ** -58, f"theta {theta!r}: rho off by 2^{float(mp.log(err, 2)):.1f}"
    assert abs(rho) <= math.pi * (1 + 2**-12)
    if th <= math.pi:
        assert (rho, rho_lo) == (th, th_lo)


@pytest.mark.parametrize(
    "w",
    [
        (LARGEST_FLOAT, 0.0, 0.0),
        (0.0, -LARGEST_FLOAT, 0.0),
        (LARGEST_FLOAT / 2, LARGEST_FLOAT / 2, LARGEST_FLOAT / 2),  # |w| = 0.87 DBL_MAX
    ],
)
def test_exp_at_the_largest_angle(w: tuple) -> None:
    """theta up to the largest float: accurate (exact integer reduction)."""
    x = hat_np(np.array([1.0, -2.0, 0.5, *w, 0.3]))
    ok, err = check_close(strict_call(simlie.exp, x), ref_exp_mp(x))
    assert ok, _fail_msg("largest angle", (), x, err)


@pytest.mark.parametrize(
    "w", [(LARGEST_FLOAT, LARGEST_FLOAT, 0.0), (LARGEST_FLOAT, 0.0, 2.0**1000)]
)
def test_exp_refuses_an_angle_beyond_the_largest_float(w: tuple) -> None:
    """|w| above DBL_MAX (components finite): the documented AngleOverflowError, for
    exp, V and V^-1 (the other side of the limit: test_exp_at_the_largest_angle)."""
    x = hat_np(np.array([0.0, 0.0, 0.0, *w, 0.0]))
    with pytest.raises(simlie.AngleOverflowError, match="exceeds the largest float64"):
        strict_call(simlie.exp, x)
    with pytest.raises(simlie.AngleOverflowError, match="exceeds the largest float64"):
        strict_call(simlie.v_matrix, np.array([w, (1.0, 0.0, 0.0)]), 0.0)
    with pytest.raises(simlie.AngleOverflowError, match=r"omega at batch element \(0,\)"):
        strict_call(simlie.v_inverse, np.array([w]), 0.5)
