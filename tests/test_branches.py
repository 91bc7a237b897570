"""simlie.simn.log_branch: every logarithm of SIM(3), and V's condition number.

exp(log_k(A)) = A for k = -3 ... 3 where V_k is invertible, checked in mpmath: the float
branch log re-exponentiated at 50 digits reproduces the nearest similarity of A to
``4 * 2^-52 * (1 + ||L_k||_F) * cond_k``: ``(1 + ||L||)`` is exp's amplification of the
rounding of L's entries (the angle theta + 2 k pi is rounded to float64), ``cond_k`` that of
the translation part (u_k = V_k^-1 w).  Where V_k is singular, SingularVError.
"""

from __future__ import annotations

import math
from typing import Any

import mpmath as mp
import numpy as np
import pytest
import simn_helpers as H
from hypothesis import given, settings
from hypothesis import strategies as st
from reference import record_error, ref_log_details
from strategies import GROUP_REGIMES, sim3_group

import simlie
from simlie import simn
from simlie.errors import DTypeError, ParameterError, ShapeError, SingularVError

EPS = H.EPS
BOUND = 4 * EPS
REGIMES = [r for r in GROUP_REGIMES if r not in ("exact_pi",)]


@pytest.mark.parametrize("regime", REGIMES)
@settings(max_examples=5)
@given(data=st.data(), k=st.integers(-3, 3))
def test_branch_log_reexponentiates(regime: str, data: st.DataObject, k: int) -> None:
    a = data.draw(sim3_group(regime, shape=()))
    x0 = simlie.log(a)
    if k != 0 and x0[0, 0] == 0 and not x0[:3, :3].any():
        with pytest.raises(SingularVError):  # lam = 0, R = I: V_k singular (Prop. 5.1)
            simn.log_branch(a, k)
        return
    try:
        x, cond = simn.log_branch(a, k, return_condition=True)
    except SingularVError:
        _assert_singular_justified(x0, k)
        return
    with mp.workdps(H.DPS):
        sim, _, _ = H.nearest_similarity(a)
        err = float(H.fro(H.expm_mp(H.to_mp(x)) - sim) / H.fro(sim))
    big = float(np.abs(x).max())
    scale = (1 + (big * float(np.linalg.norm(x / big)) if big > 0 else 0.0)) * float(cond)
    record_error("simn log_branch exp(log_k)", regime, err / scale)
    assert err <= BOUND * scale, f"k={k}: {err / EPS:.3g} ulps, cond {cond:.3g}; A={a.tolist()}"
    # The rotation vector is (theta + 2 k pi) n with (theta, n) principal.
    w0 = np.array([x0[2, 1], x0[0, 2], x0[1, 0]])
    theta = float(np.hypot(np.hypot(w0[0], w0[1]), w0[2]))
    if theta > 0:
        wk = np.array([x[2, 1], x[0, 2], x[1, 0]])
        np.testing.assert_allclose(wk, (theta + 2 * math.pi * k) * (w0 / theta), rtol=4 * EPS)


def _assert_singular_justified(x0: np.ndarray, k: int) -> None:
    """A SingularVError on branch k of the principal log x0 is justified only by the
    documented rule, cond_2(V_k) >= 2^52, recomputed here in mpmath from V_k's eigenvalues
    phi(lam) and phi(lam +- i theta_k) (Prop. 5.1's singular set lam = 0, theta_k in
    2 pi Z \\ {0}, and its float64 neighbourhood: e.g. lam = 2e-32 with theta = 2.4e-16
    gives cond 2.6e16); a factor 2 allows for the float computation of cond."""
    w0 = np.array([x0[2, 1], x0[0, 2], x0[1, 0]])
    theta = float(np.hypot(np.hypot(w0[0], w0[1]), w0[2]))
    assert k != 0, "SingularVError on the principal branch"
    with mp.workdps(50):
        lam = mp.mpf(float(x0[0, 0]))
        theta_k = mp.mpf(theta) + 2 * mp.pi * k

        def phi(z: Any) -> Any:
            return mp.expm1(z) / z if z != 0 else mp.mpf(1)

        axis, plane = abs(phi(lam)), abs(phi(mp.mpc(lam, theta_k)))
        cond = max(axis, plane) / min(axis, plane)
    assert cond >= mp.mpf(2) ** 51, f"SingularVError where V_k is regular (cond {cond})"


def test_k0_is_the_principal_log() -> None:
    rng = np.random.default_rng(5)
    a = simlie.exp(simlie.hat(rng.normal(size=(4, 7))))
    np.testing.assert_array_equal(simn.log_branch(a, 0), simlie.log(a))


@settings(max_examples=10)
@given(data=st.data())
def test_paper_eq_42_is_k_minus_1(data: st.DataObject) -> None:
    """B'' = -(2 pi - theta) B' / theta (eq. (42)) is the rotation part of branch k = -1."""
    a = data.draw(sim3_group("generic", shape=()))
    x0 = simlie.log(a)
    if x0[0, 0] == 0 and not x0[:3, :3].any():
        return  # V_{-1} singular: tested in test_singular_branches_raise
    try:
        x1 = simn.log_branch(a, -1)
    except SingularVError:
        _assert_singular_justified(x0, -1)
        return
    b1 = x0[:3, :3] - x0[0, 0] * np.eye(3)
    theta = math.sqrt(-0.5 * float(np.trace(b1 @ b1)))
    if theta == 0:
        return
    b2 = -(2 * math.pi - theta) * b1 / theta
    np.testing.assert_allclose(x1[:3, :3] - x1[0, 0] * np.eye(3), b2, rtol=0, atol=32 * EPS)


@pytest.mark.parametrize("k", [-3, -2, -1, 1, 2, 3])
def test_singular_branches_raise(k: int) -> None:
    a = np.eye(4)
    a[:3, 3] = [1.0, -2.0, 0.5]  # R = I, lam = 0: V_k singular for every k != 0
    with pytest.raises(SingularVError, match="singular"):
        simn.log_branch(a, k)
    batch = np.stack([simlie.exp(simlie.hat([1, 0, 0, 0, 0, 1, 0.0])), a])
    with pytest.raises(SingularVError, match=r"batch element \(1,\)"):
        simn.log_branch(batch, k)
    # Either side of the singular point: lam != 0 or k = 0 is fine.
    assert np.isfinite(simn.log_branch(a, 0)).all()
    b = a.copy()
    b[:3, :3] *= 2.0
    x, cond = simn.log_branch(b, k, return_condition=True)
    assert np.isfinite(x).all() and np.isfinite(cond)


def test_identity_axis_rule() -> None:
    a = np.diag([2.0, 2.0, 2.0, 1.0])
    x = simn.log_branch(a, 1)
    np.testing.assert_array_equal([x[2, 1], x[0, 2], x[1, 0]], [0.0, 0.0, 2 * math.pi])
    x = simn.log_branch(a, -2, axis=[3.0, 0.0, 4.0])
    np.testing.assert_allclose([x[2, 1], x[0, 2], x[1, 0]], [-2.4 * math.pi, 0, -3.2 * math.pi])
    np.testing.assert_allclose(simlie.exp(x), a, rtol=0, atol=64 * EPS)


@pytest.mark.parametrize("tiny", [1e-3, 1e-8, 1e-12])
def test_condition_number_near_singular(tiny: float) -> None:
    """Near lam = 0, R = I the branch V_k is nearly singular: cond ~ 2 pi |k| / |z_0|, and
    the returned log still re-exponentiates (u_k is accurate relative to |w| cond)."""
    a = simlie.exp(simlie.hat([1.0, 0.5, -0.3, 0.0, 0.0, tiny, 0.0]))
    for k in (-1, 1, 3):
        x, cond = simn.log_branch(a, k, return_condition=True)
        want = abs(2 * math.pi * k + tiny) / tiny
        assert abs(float(cond) - want) <= 1e-6 * want
        err = H.rel_err(simlie.exp(x), H.to_mp(a))
        assert err <= BOUND * (1 + np.linalg.norm(x)) * 4


def test_issue_row_condition_says_singular() -> None:
    """Issue 15: cond = 6.3e300 came back with |u| = 1.3e301 and no error."""
    a = simlie.exp(simlie.hat([1, 2, 3, 0, 0, 1e-300, 0]))
    with pytest.raises(SingularVError, match="2\\^52"):
        simn.log_branch(a, 1, return_condition=True)
    with pytest.raises(SingularVError, match=r"batch element \(1,\)"):
        simn.log_branch(np.stack([simlie.exp(simlie.hat([1, 2, 3, 0, 0, 0.5, 0])), a]), 1)


@pytest.mark.parametrize("k", [-2, -1, 1, 3])
@pytest.mark.parametrize("side", [0.5, 2.0])
def test_condition_threshold_both_sides(k: int, side: float) -> None:
    """With lam = 0 and a small angle t, cond_2(V_k) = |2 pi k + t| / |phi(i t)| t ~
    2 pi |k| / t: the angle that puts it at side * 2^52 is returned below and raises above."""
    t = 2 * math.pi * abs(k) / (side * 2.0**52)
    a = simlie.exp(simlie.hat([1.0, -0.5, 0.25, 0.0, 0.0, t, 0.0]))
    if side < 1:
        x, cond = simn.log_branch(a, k, return_condition=True)
        assert 2.0**50 < float(cond) < 2.0**52
        assert np.isfinite(x).all()
    else:
        with pytest.raises(SingularVError):
            simn.log_branch(a, k, return_condition=True)


BIG_K = {
    "np.uint64(2**64 - 1)": np.uint64(2**64 - 1),
    "np.uint64(2**63)": np.uint64(2**63),
    "2**63": 2**63,
    "-2**63 - 1": -(2**63) - 1,
    "2**70 in a list": [0, 2**70],
    "np.uint64 array": np.array([1, 2**63], dtype=np.uint64),
}


@pytest.mark.parametrize("case", sorted(BIG_K))
def test_branch_index_out_of_range(case: str) -> None:
    a = np.stack([simlie.exp(simlie.hat([1, 2, 3, 0.1, 0.2, 0.3, 0.4]))] * 2)
    with pytest.raises(ParameterError, match="64-bit") as info:
        simn.log_branch(a, BIG_K[case])
    if np.ndim(BIG_K[case]):
        assert "(1,)" in str(info.value)


@pytest.mark.parametrize(
    "k", [np.uint64(3), np.uint8(3), np.int8(3), 3, np.array(3, dtype=np.uint32)]
)
def test_branch_index_integer_types(k: object) -> None:
    a = simlie.exp(simlie.hat([1, 2, 3, 0.1, 0.2, 0.3, 0.4]))
    np.testing.assert_array_equal(simn.log_branch(a, k).reshape(4, 4), simn.log_branch(a, 3))


def test_largest_branch_indices_are_singular_not_wrapped() -> None:
    """k = +-(2^63 - 1) fit; their V_k has cond ~ 2 pi |k| >= 2^52: singular, not wrapped."""
    a = simlie.exp(simlie.hat([1, 2, 3, 0.1, 0.2, 0.3, 0.4]))
    for k in (2**63 - 1, -(2**63) + 1, np.int64(-(2**63))):
        with pytest.raises(SingularVError):
            simn.log_branch(a, k)


def test_bad_branch_index() -> None:
    a = np.eye(4)
    for bad in (0.5, 1.0, True, np.array([1, 2.5]), [1, "2"], 1j, [1, 2.0**70]):
        with pytest.raises(DTypeError):
            simn.log_branch(a, bad)
    with pytest.raises(ShapeError):
        simn.log_branch(np.stack([a, a]), [1, 2, 3])
    with pytest.raises(ShapeError):
        simn.log_branch(a, 1, axis=[0.0, 0.0, 0.0])


def test_reference_agrees_with_principal_branch() -> None:
    """Sanity: branch 0 equals the foundation's verified reference log."""
    a = simlie.exp(simlie.hat([0.3, -1.0, 2.0, 0.4, 0.5, -0.6, 0.2]))
    ref = ref_log_details(a).L
    assert H.rel_err(simn.log_branch(a, 0), ref) <= BOUND
