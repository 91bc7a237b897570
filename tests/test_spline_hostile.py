"""SimSpline under hostile input: regressions found by trying to break it (issue 16)."""

from __future__ import annotations

import numpy as np
import pytest

import simlie
from simlie._evaluate import LOG_NORMAL
from simlie.errors import ResultOverflowError, SimlieError
from simlie.interpolate import SimSpline

METHODS = ("c2", "paper", "principal")
EPS = float(np.finfo(np.float64).eps)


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
    # Keyframes alternating log-scale by 700 with a clamped end velocity that makes the
    # log-scale overshoot ln(max) on the last piece: the spline is returned (its knot
    # check holds), but its value overflows inside [t_0, t_m]; the message said "far
    # extrapolation beyond the keyframes".
    xi = np.random.default_rng(0).normal(size=(5, 7)) * 0.5
    xi[1::2, 6] += 700
    ends = np.ones((2, 7))
    ends[1, 6] = -3000.0
    s = SimSpline(keys_from(xi), bc="clamped", end_values=ends)
    with pytest.raises(ResultOverflowError) as info:
        s(3.5)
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


# -- defects found and fixed (once strict xfails) ----------------------------------------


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


def _product_error(s: SimSpline, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Errors of c(t) against A_i expm(hat(P_i)) in mpmath (40 digits), at the spline's
    own chart points: the 3x3 block relative to its largest entry, the translation
    relative to the larger of its two terms ``|A_i[:3, :3] t_P|`` and ``|w_i|`` (the
    rounding scale of the sum); and which points the direct product could not give
    (its entries not finite, or the chart's e^lam underflowing)."""
    import mpmath as mp

    from simlie._evaluate import base_entries, compose, exp_entries, representable

    _, idx, tau = s._locate(t)
    p = s._chart_rows(idx, tau)
    with np.errstate(over="ignore", invalid="ignore"):
        direct = compose(base_entries(s._base)[:, idx], exp_entries(p))
    in_log_scale = ~(representable(direct, p[6], LOG_NORMAL) & np.isfinite(direct).all(axis=0))
    got = s(t)
    errors = []
    with mp.workdps(40):
        for k in range(t.size):
            a = mp.matrix(s._base[idx[k]].tolist())
            x = mp.expm(mp.matrix(simlie.hat(p[:, k]).tolist()))
            want = a * x
            big = max(abs(want[i, j]) for i in range(3) for j in range(3))
            terms = max(
                abs(sum(a[i, j] * x[j, 3] for j in range(3))) + abs(a[i, 3]) for i in range(3)
            )
            block = max(abs(mp.mpf(got[k, i, j]) - want[i, j]) for i in range(3) for j in range(3))
            trans = max(abs(mp.mpf(got[k, i, 3]) - want[i, 3]) for i in range(3))
            errors.append((float(block / big), float(trans / terms)))
    return np.array(errors), in_log_scale


def test_c2_evaluates_inside_its_range_for_log_scale_steps_of_300() -> None:
    # Was a strict xfail: c(t) = A_i exp(P_i) overflowed in exp(P_i) (chart u ~ 1e235,
    # lam ~ 174: V u beyond float64) where the product, scaled by e^-300, is
    # representable; then composed in log-scale there.  With every piece based at its
    # smaller keyframe (simlie._c2fit.chart_orientation) the chart points stay moderate
    # (|u| ~ 1e2): the direct product gives every point, to rounding (against mpmath).
    xi = np.random.default_rng(0).normal(size=(5, 7)) * 0.5
    xi[1::2, 6] -= 300
    s = SimSpline(keys_from(xi))
    assert np.isfinite(s(np.linspace(0, 4, 4001))).all()
    t = np.linspace(0, 4, 161)
    errors, in_log_scale = _product_error(s, t)
    assert not in_log_scale.any()
    assert errors.max() <= 8 * EPS, errors.max(axis=0)


def test_c2_extrapolates_where_the_charts_scale_underflows() -> None:
    # A scale rising from e^700 to e^705, extrapolated backwards: the piece is based at
    # A_0 (scale e^700) and its chart's log-scale falls by 5 per unit of time, so past t =
    # -141.7 the chart's own e^lam is subnormal (lam < ln 2^-1022; the direct product
    # lost up to 5e-5 relative there) and past t = -149 it underflows to 0, while A_0
    # exp(P), of scale e^(700 + lam), is representable: its block comes from the summed
    # log-scales (within about (|lam_0 + lam| + 4) eps), its translation as in the direct
    # product; where e^(700 + lam) itself underflows, the spline refuses as simlie.exp
    # does.
    xi = np.random.default_rng(0).normal(size=(2, 7)) * 0.5
    xi[0, 6], xi[1, 6] = 700.0, 705.0
    s = SimSpline(keys_from(xi), extrapolate=True)
    t = np.array([0.0, -141.8, -150.0, -200.0, -250.0])
    _, idx, tau = s._locate(t)
    lam = s._chart_rows(idx, tau)[6]
    assert lam[0] > LOG_NORMAL > lam[1] > -745 > lam[2]  # direct, subnormal, underflow
    errors, _ = _product_error(s, t)
    total = np.abs(lam + 700)
    assert (errors[:, 0] <= (total + 8) * EPS).all(), errors[:, 0]
    assert errors[:, 1].max() <= 8 * EPS, errors[:, 1]
    with pytest.raises(ResultOverflowError, match="underflows"):
        s(-300.0)


@pytest.mark.parametrize("tol", [np.inf, np.nan, -1.0])
def test_tol_must_be_finite_and_non_negative(tol: float) -> None:
    # inf was accepted by the spline's own check (its docstring said "inf allowed") and
    # refused later by simlie.log with a different message.
    with pytest.raises(SimlieError, match="tol must be finite and >= 0"):
        SimSpline(base_keys(), tol=tol)


def test_c2_velocity_raises_where_evaluation_raises() -> None:
    # Documented: velocity "raises what evaluating c(t) raises where that fails". On the
    # log-scale-300 spline c(3.75) raised ResultOverflowError (chart u ~ 1e235, lam 174:
    # exp(P) overflows though A_3 exp(P), scaled by e^-300, is representable) while
    # velocity(3.75) returned a finite vector (strict xfail); now all three evaluate.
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


@pytest.mark.parametrize("lam", [709.0, 709.5, 709.78])
def test_keyframe_error_measure_near_the_float_maximum(lam: float) -> None:
    """A 50% miss of a keyframe whose block is near 1.8e308 measures 0.5 (it measured 0,
    inf / inf, above lam ~ 709.4, so the fit's self-check checked nothing there)."""
    from simlie.interpolate import keyframe_errors

    keys = simlie.exp(simlie.hat(np.array([[1.0, 0, 0, 0.3, 0, 0, lam]])))
    off = keys.copy()
    off[:, :3, :3] *= 0.5
    assert keyframe_errors(off, keys, keys)[0] == pytest.approx(0.5, rel=1e-12)
    off = keys.copy()
    off[:, 0, 3] *= 1 + 1e-10
    assert keyframe_errors(off, keys, keys)[0] == pytest.approx(1e-10, rel=1e-3)
    assert keyframe_errors(keys, keys, keys)[0] == 0.0


@pytest.mark.parametrize("lam", [709.0, 709.78, -709.0])
def test_c2_fits_log_scale_steps_up_to_the_float_maximum(lam: float) -> None:
    """Log-scale steps 0 -> lam -> 0: at |lam| = 709 the u system's curvature blocks
    overflowed (ResultOverflowError naming the segment; before that a RuntimeWarning).
    Based at the smaller keyframe, the charts' Jacobians have rho_lam >= 0 and no
    e^|lam| terms: every step whose relative transform e^|lam| is a float fits and
    passes the self-check."""
    xi = np.zeros((3, 7))
    xi[1, 0], xi[2, 3] = 1.0, 0.5
    xi[1, 6] = lam
    s = SimSpline(simlie.exp(simlie.hat(xi)))
    assert s._reversed.tolist() == ([False, True] if lam > 0 else [True, False])


def test_c2_refuses_a_step_whose_relative_transform_overflows() -> None:
    """A step of 720: e^720 is not a float, so A_1^-1 A_2 is not representable (the
    largest step the chart's representation allows is ln(max) = 709.78)."""
    xi = np.zeros((3, 7))
    xi[1, 0], xi[2, 3] = 1.0, 0.5
    xi[1, 6] = -720.0
    with pytest.raises(ResultOverflowError, match="keyframes 1 and 2"):
        SimSpline(simlie.exp(simlie.hat(xi)))


def test_diagnostics_of_something_else_is_a_clear_error() -> None:
    """diagnostics(keyframes) raised AttributeError ('numpy.ndarray' has no 'times')."""
    from simlie.errors import ParameterError

    with pytest.raises(ParameterError, match="measures a SimSpline, got ndarray"):
        simlie.diagnostics(np.eye(4)[None])


def test_c2_evaluates_where_the_charts_own_scale_overflows() -> None:
    """Keyframes alternating log-scale -20 and 689 (steps of 709): the natural spline's
    chart log-scale overshoots to 724.7 > ln(max) inside the pieces, so exp(P) alone is
    not a float (its V u overflowed: ResultOverflowError) while A_i exp(P), of scale
    e^(-20 + 724.7), is.  Evaluated as (A_i exp(P/2)) exp(P/2): both ways (direct and
    halved) within 8 eps of mpmath."""
    from simlie._evaluate import LOG_OVER

    xi = np.random.default_rng(0).normal(size=(5, 7)) * 0.5
    xi[0::2, 6], xi[1::2, 6] = -20.0, 689.0
    s = SimSpline(keys_from(xi))
    t = np.linspace(0, 4, 161)
    _, idx, tau = s._locate(t)
    over = s._chart_rows(idx, tau)[6] > LOG_OVER
    assert 0 < over.sum() < t.size
    errors, _ = _product_error(s, t)
    for side in (over, ~over):
        assert errors[side].max() <= 8 * EPS, errors[side].max(axis=0)
