"""SimSpline under hostile input: regressions found by trying to break it (issue 16)."""

from __future__ import annotations

import numpy as np
import pytest

import simlie
from simlie.errors import ResultOverflowError, SimlieError
from simlie.interpolate import SimSpline

METHODS = ("c2", "paper", "principal")


def keys_from(xi: np.ndarray) -> np.ndarray:
    return simlie.exp(simlie.hat(xi))


def base_keys() -> np.ndarray:
    return keys_from(np.random.default_rng(0).normal(size=(5, 7)) * 0.5)


def limit_errors(s: SimSpline, keys: np.ndarray) -> np.ndarray:
    """Independent keyframe errors of both one-sided limits: the rotation and log-scale
    parts of simlie.log of each limit against the keyframe's (absolute), the translation
    relative to the larger of the segment's two keyframe translations."""
    m = keys.shape[0] - 1
    h = np.diff(s.times)
    seg = np.arange(m)
    out = []
    for limits, own, other in (
        (s._group(seg, np.zeros(m)), keys[:-1], keys[1:]),
        (s._group(seg, h), keys[1:], keys[:-1]),
    ):
        lc = simlie.vee(simlie.log(limits, tol=1e-3))
        lk = simlie.vee(simlie.log(own))
        rot = np.abs(lc[:, 3:] - lk[:, 3:]).max(axis=1)
        scale = np.maximum(np.abs(own[:, :3, 3]).max(axis=1), np.abs(other[:, :3, 3]).max(axis=1))
        tr = np.abs(limits[:, :3, 3] - own[:, :3, 3]).max(axis=1) / np.where(scale > 0, scale, 1)
        out.append(np.maximum(rot, tr))
    return np.concatenate(out)


# -- extrapolate is a flag -------------------------------------------------------------


@pytest.mark.parametrize("flag", ["no", None, np.array([True, False]), 1, 0.0])
def test_extrapolate_must_be_a_bool(flag: object) -> None:
    # "no" was truthy (silent extrapolation), an array raised a raw NumPy ValueError at
    # the first evaluation.
    with pytest.raises(SimlieError, match="extrapolate must be"):
        SimSpline(base_keys(), extrapolate=flag)  # type: ignore[arg-type]


@pytest.mark.parametrize("flag", [True, False, np.True_, np.False_])
def test_extrapolate_accepts_bools(flag: bool) -> None:
    s = SimSpline(base_keys(), extrapolate=flag)
    assert s.extrapolate is bool(flag)
    if flag:
        assert np.isfinite(s(4.5)).all()
    else:
        with pytest.raises(SimlieError):
            s(4.5)


# -- far extrapolation: an overflow of the spline, named as such -------------------------


@pytest.mark.parametrize("method", METHODS)
@pytest.mark.parametrize("what", ["__call__", "velocity", "acceleration"])
@pytest.mark.parametrize("t", [1e300, -1e300, 1e200])
def test_far_extrapolation_is_a_result_overflow(method: str, what: str, t: float) -> None:
    # Was NonFiniteError "xi holds NaN or infinity": an internal name, and the caller's
    # t is finite.
    s = SimSpline(base_keys(), method=method, extrapolate=True)
    with pytest.raises(ResultOverflowError, match="local time"):
        getattr(s, what)(t)


def test_in_range_overflow_does_not_blame_extrapolation() -> None:
    # Keyframes alternating log-scale by 700 with clamped ends: the spline is returned
    # (its knot check holds), but its value overflows inside [t_0, t_m]; the message said
    # "far extrapolation beyond the keyframes".
    xi = np.random.default_rng(0).normal(size=(5, 7)) * 0.5
    xi[1::2, 6] += 700
    s = SimSpline(keys_from(xi), bc="clamped", end_values=np.ones((2, 7)))
    with pytest.raises(ResultOverflowError) as info:
        s(4.0 - 1e-9)
    assert "extrapolation" not in str(info.value)
    assert "segment 3" in str(info.value)


# -- contract checked independently on what the fit returns ------------------------------


@pytest.mark.parametrize(
    "case",
    ["lists", "float32", "readonly", "noncontiguous", "lam700", "lam-700", "tr1e300", "tr1e-300"],
)
def test_c2_hits_its_keyframes_on_odd_inputs(case: str) -> None:
    xi = np.random.default_rng(1).normal(size=(5, 7)) * 0.5
    if case == "lam700":
        xi[:, 6] += 700
    elif case == "lam-700":
        xi[:, 6] -= 700
    elif case == "tr1e300":
        xi[:, :3] *= 1e300
    elif case == "tr1e-300":
        xi[:, :3] *= 1e-300
    keys = keys_from(xi)
    given: object = keys
    if case == "lists":
        given = keys.tolist()
    elif case == "float32":
        keys = keys.astype(np.float32).astype(np.float64)
        given = keys.astype(np.float32)
    elif case == "readonly":
        keys.flags.writeable = False
    elif case == "noncontiguous":
        given = np.repeat(keys, 2, axis=0)[::2]
    s = SimSpline(given, tol=1e-6)
    err = limit_errors(s, keys)
    # float32 keyframes are off SIM(3) by ~1e-7: fitted through their nearest similarity.
    bound = 1e-6 if case == "float32" else 1e-13
    assert err.max() <= bound, err.max()


def test_mutating_inputs_after_construction_changes_nothing() -> None:
    keys, t = base_keys(), np.arange(5.0)
    for method in METHODS:
        k, tt = keys.copy(), t.copy()
        s = SimSpline(k, tt, method=method)
        before = s(np.linspace(0, 4, 9))
        k[:] = np.eye(4)
        tt *= 10
        np.testing.assert_array_equal(s(np.linspace(0, 4, 9)), before)


# -- known defects left open (strict xfail: they must start passing when fixed) -----------


@pytest.mark.parametrize("method", ["paper", "principal"])
def test_log_space_last_knot_is_hit_with_large_end_values(method: str) -> None:
    # The power form c0 + h (c1 + h (c2 + h c3)) at tau = h cancelled |c1 h| ~ 1e14 down
    # to the keyframe: the last keyframe was missed by 9.7e-3, silently.
    keys = base_keys()
    s = SimSpline(keys, method=method, bc="clamped", end_values=np.full((2, 7), 1e14))
    assert limit_errors(s, keys).max() <= 1e-13


@pytest.mark.parametrize("method", ["paper", "principal"])
def test_log_space_last_knot_is_hit_with_uneven_knots(method: str) -> None:
    # Spacing ratio 1e6: the power form missed the last keyframe by 1.3e-10.
    keys = base_keys()
    s = SimSpline(keys, [0, 1e-6, 1, 1 + 1e-6, 2], method=method)
    assert limit_errors(s, keys).max() <= 1e-13


@pytest.mark.xfail(strict=True, reason="exp of the chart overflows before the base scales it")
def test_c2_evaluates_inside_its_range_for_log_scale_steps_of_300() -> None:
    # The fit succeeds and hits its keyframes, but c(t) = A_i exp(P_i) overflows in
    # exp(P_i) (|lam| of the chart overshoots ~709) where the product is representable.
    xi = np.random.default_rng(0).normal(size=(5, 7)) * 0.5
    xi[1::2, 6] -= 300
    s = SimSpline(keys_from(xi))
    assert np.isfinite(s(np.linspace(0, 4, 4001))).all()


@pytest.mark.parametrize("tol", [np.inf, np.nan, -1.0])
def test_tol_must_be_finite_and_non_negative(tol: float) -> None:
    # inf was accepted by the spline's own check (its docstring said "inf allowed") and
    # refused later by simlie.log with a different message.
    with pytest.raises(SimlieError, match="tol must be finite and >= 0"):
        SimSpline(base_keys(), tol=tol)


@pytest.mark.xfail(strict=True, reason="exp of the chart overflows before the base scales it")
def test_c2_velocity_raises_where_evaluation_raises() -> None:
    # Documented: velocity "raises what evaluating c(t) raises where that fails". On the
    # log-scale-300 spline c(3.75) raises ResultOverflowError (chart u ~ 1e235, lam 174:
    # exp(P) overflows though A_3 exp(P), scaled by e^-300, is representable) while
    # velocity(3.75) returns a finite vector.
    xi = np.random.default_rng(0).normal(size=(5, 7)) * 0.5
    xi[1::2, 6] -= 300
    s = SimSpline(keys_from(xi))
    outcomes = []
    for f in (s, s.velocity, s.acceleration):
        try:
            f(3.75)
            outcomes.append(None)
        except SimlieError as e:
            outcomes.append(type(e))
    assert outcomes[0] is outcomes[1] is outcomes[2]
