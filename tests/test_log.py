"""simlie.log against the mpmath reference (principal log of the nearest similarity).

Contract (normwise): ||log(A) - ref||_F <= 4 * 2^-52 ||ref||_F + UNDERFLOW in every
regime of ``strategies.GROUP_REGIMES`` (UNDERFLOW = 16 * 2^-1074, see reference.py:
subnormal entries cannot be relatively accurate).

Blockwise claims (``test_log_blocks``; the normwise bound cannot see a block that is
small next to the other one, e.g. a tiny Omega next to |u| = 1e300):
* the 3x3 block G_hat = lam I + Omega within 4 ulps of ||G_ref||_F;
* u_hat = V(G_hat)^-1 w to 4 ulps of ||V(G_hat)^-1||_F ||w||, i.e. the translation
  consistent with the returned block.  Against u_ref as well (``test_log_arbitrary_scale``,
  where |u| dominates): the kernel takes lam as a double-double, so the rounding of lam
  itself (0.5 ulp(690) ~ 6e-14, which V^-1 ~ e^-lam would turn into hundreds of ulps of
  |u|) does not enter u (derivations/log_scale.py).
The round trips are derived from these claims and exp's (test_exp_blocks).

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
    HAS_CC,
    UNDERFLOW,
    block_exp_singular_values,
    check_close,
    describe_algebra,
    describe_group,
    fro,
    fro_diff,
    gamma_of,
    record_error,
    record_ratio,
    ref_log_details,
    spectral_norm,
    strict_call,
    to_mp,
    v_from_gamma_mp,
)
from strategies import (
    GROUP_REGIMES,
    arbitrary_scale_group,
    batch_shapes,
    group_matrix,
    hat_np,
    sim3_group,
    sim3_tangent,
)
from test_exp import switch_point_tangent

import simlie
from simlie import backend
from simlie._generated import sim3 as _k3

BOUND = 4 * EPS
FLIP_WINDOW = 32 * EPS
# First-order bounds (through a Jacobian) get this relative margin for the
# neglected second-order term, which is O(eps) relative for these inputs.
LINEARISATION = 1 + 1e-6
NEAR_PI_REGIMES = ("near_pi", "exact_pi", "noisy_near_pi")
FORWARD_REGIMES = tuple(r for r in GROUP_REGIMES if r not in NEAR_PI_REGIMES)


def _msg(regime: str, idx: tuple, a: np.ndarray, err: float, what: str = "log") -> str:
    return (
        f"{what}: regime {regime}, element {idx}: error {err / EPS:.3g} ulps "
        f"(bound {BOUND / EPS:g}); {describe_group(a)}; A = {a.tolist()!r}"
    )


def _omega(lg: np.ndarray) -> np.ndarray:
    return np.array([lg[2, 1], lg[0, 2], lg[1, 0]])


def _theta_mp(lg: np.ndarray) -> mp.mpf:
    """|omega| of a float log, exactly (mpmath)."""
    with mp.workdps(DPS):
        return mp.sqrt(mp.fsum(mp.mpf(float(v)) ** 2 for v in _omega(lg)))


def _assert_log_structure(lg: np.ndarray, where: str) -> None:
    """[[lam I + skew, u], [0, 0]] exactly, and theta in [0, pi].

    theta may exceed pi only by the rounding of the three components of omega
    (relative 2^-53 each): |omega_hat| <= pi (1 + 4 eps).
    """
    assert np.array_equal(lg[3], np.zeros(4)), f"{where}: bottom row {lg[3]}"
    assert lg[0, 0] == lg[1, 1] == lg[2, 2], f"{where}: diagonal {np.diag(lg)}"
    off = lg[:3, :3] - np.diag(np.diag(lg[:3, :3]))
    assert np.array_equal(off, -off.T), f"{where}: off-diagonal part not skew: {off.tolist()}"
    theta = _theta_mp(lg)
    assert theta <= mp.pi * (1 + 4 * EPS), f"{where}: theta = {theta} > pi"


def _v_pair(lg: np.ndarray, lam: mp.mpf | None = None) -> tuple[mp.matrix, mp.matrix]:
    """V(G_hat) and V(G_hat)^-1 at the exact float block of a returned log (50 digits);
    with ``lam``, at that block with its diagonal replaced by ``lam``."""
    with mp.workdps(DPS):
        g = gamma_of(lg)
        if lam is not None:
            for i in range(3):
                g[i, i] = lam
        v = v_from_gamma_mp(g)
        return v, mp.inverse(v)


def _assert_translation_consistent(lg: np.ndarray, a: np.ndarray, regime: str) -> None:
    """u_hat = V(G_hat')^-1 w within 4 eps ||V(G_hat')^-1||_F ||w|| + UNDERFLOW, G_hat'
    the returned block with the exact log-scale ln s of ``a`` (the kernel takes lam as a
    double-double: u is that of ln s, not of the double nearest it)."""
    lam = ref_log_details(a, axis_hint=_omega(lg)).lam
    _, v_inv = _v_pair(lg, lam)
    with mp.workdps(DPS):
        w = to_mp(a[:3, 3])
        scale = fro(v_inv) * fro(w)
        ok, err = check_close(lg[:3, 3], v_inv * w, scale=scale)
    record_error("log translation (self)", regime, err)
    assert ok, _msg(regime, (), a, err, "log translation vs V(G_hat)^-1 w")


@pytest.mark.parametrize("regime", FORWARD_REGIMES)
@given(data=st.data())
def test_log_accuracy(regime: str, data: st.DataObject) -> None:
    a = data.draw(sim3_group(regime), label="A")
    lg = strict_call(simlie.log, a)
    assert isinstance(lg, np.ndarray) and lg.dtype == np.float64, type(lg)
    assert lg.shape == a.shape, (lg.shape, a.shape)
    for idx in np.ndindex(a.shape[:-2]):
        _assert_log_structure(lg[idx], f"{regime} element {idx}")
        ok, err = check_close(lg[idx], ref_log_details(a[idx]).L)
        record_error("log normwise", regime, err)
        assert ok, _msg(regime, idx, a[idx], err)


@pytest.mark.parametrize("regime", [*FORWARD_REGIMES, "exact_pi"])
@given(data=st.data())
def test_log_blocks(regime: str, data: st.DataObject) -> None:
    """The blockwise claims of the module docstring (exact_pi: sign of the result)."""
    a = data.draw(sim3_group(regime, shape=()), label="A")
    lg = strict_call(simlie.log, a)
    ref = ref_log_details(a, axis_hint=_omega(lg))
    ok, err = check_close(lg[:3, :3], ref.L[0:3, 0:3])
    record_error("log block lam I + Omega", regime, err)
    assert ok, _msg(regime, (), a, err, "log 3x3 block")
    _assert_translation_consistent(lg, a, regime)


def _block_backward(lg: np.ndarray, sim: mp.matrix) -> tuple[float, float]:
    """(||expm(G_hat) - S_blk||_F, ||S_blk||_F) in mpmath."""
    with mp.workdps(DPS):
        e = mp.expm(gamma_of(lg))
        return float(fro(e - sim[0:3, 0:3])), float(fro(sim[0:3, 0:3]))


@pytest.mark.parametrize("regime", ["near_pi", "noisy_near_pi"])
@given(data=st.data())
def test_log_near_pi(regime: str, data: st.DataObject) -> None:
    """theta = pi - delta, delta = 10^-k (k = 1..16) and pi - float(pi), any scale.

    delta_ref = pi - theta_ref is that of the nearest similarity (mpmath). If
    delta_ref > FLIP_WINDOW: the 4-ulp forward bound. Otherwise the result must be
    either within 4 ulps of the reference, or the other branch: omega_hat . omega_ref
    < 0 and the block a 4-ulp-accurate log of a similarity whose rotation differs
    from S's by an angle of at most delta_ref + FLIP_WINDOW:
        ||e^G_hat - S_blk||_F <= 4 eps sigma_max ||G_hat||_F + sqrt(2) s (delta_ref
                                 + FLIP_WINDOW) + UNDERFLOW,
    with ||R_eps - I||_F = 2 sqrt(2) sin(eps/2) <= sqrt(2) eps for a rotation by eps
    and sigma_max the largest singular value of G -> e^G at G_hat. In every case the
    translation is consistent with the returned block.
    """
    a = data.draw(sim3_group(regime, shape=()), label="A")
    check_near_pi(strict_call(simlie.log, a), a, regime, "log")


def check_near_pi(lg: np.ndarray, a: np.ndarray, regime: str, what: str) -> None:
    """The claims of :func:`test_log_near_pi` for the log ``lg`` of ``a`` (computed by the
    implementation ``what`` names: errors are recorded under it)."""
    label = regime if what == "log" else f"{what}, {regime}"
    _assert_log_structure(lg, label)
    _assert_translation_consistent(lg, a, regime)
    ref = ref_log_details(a, axis_hint=_omega(lg))
    with mp.workdps(DPS):
        delta_ref = float(mp.pi - ref.theta)
        s = float(mp.exp(ref.lam))
    ok, err = check_close(lg, ref.L)
    in_window = delta_ref <= FLIP_WINDOW
    record_error(f"{what} normwise", regime + (" window" if in_window else ""), err)
    if not in_window or ok:
        assert ok, _msg(f"{label} (delta_ref = {delta_ref:.3g})", (), a, err)
        return
    with mp.workdps(DPS):
        dot = mp.fsum(mp.mpf(float(c)) * ref.omega[i] for i, c in enumerate(_omega(lg)))
    assert dot < 0, _msg(f"{label} window, not a branch flip (delta={delta_ref:.3g})", (), a, err)
    back, s_norm = _block_backward(lg, ref.S)
    _, smax = block_exp_singular_values(gamma_of(lg))
    with mp.workdps(DPS):
        g_norm = float(fro(gamma_of(lg)))
    flip = math.sqrt(2) * s * (delta_ref + FLIP_WINDOW)
    allowed = LINEARISATION * 4 * EPS * smax * g_norm + flip + UNDERFLOW
    record_ratio(f"{what} block backward (flip)", regime + " window", back, allowed)
    assert back <= allowed, (
        f"{label} flip: block backward error {back / s_norm / EPS:.3g} ulps of ||S_blk|| > "
        f"allowed {allowed / s_norm / EPS:.3g}; delta_ref = {delta_ref:.3g}; A = {a.tolist()!r}"
    )


@given(data=st.data())
def test_log_exact_pi(data: st.DataObject) -> None:
    """A half-turn (quaternion scalar part exactly 0, so the float block is exactly
    symmetric and its polar factor a rotation by exactly pi): both axis signs give
    valid principal logs. The reference takes the sign of the returned axis, and the
    4-ulp bound applies to that log."""
    a = data.draw(sim3_group("exact_pi", shape=()), label="A")
    lg = strict_call(simlie.log, a)
    _assert_log_structure(lg, "exact_pi")
    ok, err = check_close(lg, ref_log_details(a, axis_hint=_omega(lg)).L)
    record_error("log normwise", "exact_pi", err)
    assert ok, _msg("exact_pi", (), a, err)


# ---------------------------------------------------------------------------
# round trips


def _assert_exp_of_log(
    a: np.ndarray, lg: np.ndarray, back: np.ndarray, ref, regime: str, flip: float = 0.0
) -> None:
    """exp(log A) ~ A, blockwise, from the component claims (A_hat = exp(L_hat)):

    block:  ||A_hat_blk - A_blk|| <= ||A_blk - S_blk|| + 4 eps sigma_max ||G|| (log's
            block claim through G -> e^G, first order) + 4 eps ||e^G_hat|| (exp's
            block claim) + flip + 2 UNDERFLOW, ||G|| = max(||G_ref||, ||G_hat||);
    translation (exact): A_hat_t - w = e_exp + V(G_hat) e_log with ||e_exp|| <=
            4 eps ||V(G_hat)||_F ||u_hat|| + UNDERFLOW and ||e_log|| <= 4 eps
            ||V(G_hat)^-1||_F ||w|| + UNDERFLOW (exp's and log's translation claims).
    ``flip``: sqrt(2) s (delta_ref + FLIP_WINDOW) inside the flip window near pi.
    """
    g_hat = gamma_of(lg)
    _, smax = block_exp_singular_values(g_hat)
    v, v_inv = _v_pair(lg)
    with mp.workdps(DPS):
        am = to_mp(a)
        dist = float(fro(am[0:3, 0:3] - ref.S[0:3, 0:3]))
        g_norm = float(max(fro(g_hat), fro(ref.L[0:3, 0:3])))
        e_norm = float(fro(mp.expm(g_hat)))
        err_b = float(fro_diff(back[:3, :3], am[0:3, 0:3]))
        err_t = float(fro_diff(back[:3, 3], am[0:3, 3]))
        blk_norm = float(fro(am[0:3, 0:3]))
        w_norm = float(fro(am[0:3, 3]))
        u_norm = float(fro(to_mp(lg[:3, 3])))
        v_fro, v_inv_fro = float(fro(v)), float(fro(v_inv))
    v_2 = spectral_norm(v)
    allowed_b = (
        dist + LINEARISATION * 4 * EPS * smax * g_norm + 4 * EPS * e_norm + flip + 2 * UNDERFLOW
    )
    allowed_t = 4 * EPS * (v_fro * u_norm + v_2 * v_inv_fro * w_norm) + UNDERFLOW * (1 + v_2)
    record_ratio("exp(log A) block", regime, err_b, allowed_b)
    record_ratio("exp(log A) translation", regime, err_t, allowed_t)
    detail = f"{describe_group(a)}; A = {a.tolist()!r}"
    assert err_b <= allowed_b, (
        f"exp(log A) block: regime {regime}: {err_b / blk_norm / EPS:.3g} ulps of ||A_blk||, "
        f"allowed {allowed_b / blk_norm / EPS:.3g} (sigma_max = {smax:.3g}); {detail}"
    )
    assert err_t <= allowed_t, (
        f"exp(log A) translation: regime {regime}: error {err_t:.3g}, allowed {allowed_t:.3g} "
        f"(|w| = {w_norm:.3g}, |V| = {v_2:.3g}); {detail}"
    )


@pytest.mark.parametrize("regime", GROUP_REGIMES)
@given(data=st.data())
def test_exp_of_log(regime: str, data: st.DataObject) -> None:
    """exp(log(A)) ~ A, with the derived bound of ``_assert_exp_of_log``."""
    a = data.draw(sim3_group(regime, shape=()), label="A")
    lg = strict_call(simlie.log, a)
    back = strict_call(simlie.exp, lg)
    ref = ref_log_details(a, axis_hint=_omega(lg))
    with mp.workdps(DPS):
        delta_ref = float(mp.pi - ref.theta)
        s = float(mp.exp(ref.lam))
    flip = math.sqrt(2) * s * (delta_ref + FLIP_WINDOW) if delta_ref <= FLIP_WINDOW else 0.0
    _assert_exp_of_log(a, lg, back, ref, regime, flip)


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

    From the component claims (A_hat = exp(X) in float64, L_hat = log(A_hat)):
    block (first order): the 3x3 block of A_hat is within d = 4 eps ||e^G||_F +
        UNDERFLOW of e^G (exp's block claim); log's block moves by at most
        d / sigma_min (sigma_min of G -> e^G at G = G_X), and log adds 4 ulps:
        ||G_hat - G_X|| <= d / sigma_min + 4 eps (||G_X|| + d / sigma_min) + UNDERFLOW;
    translation (exact): u_hat - u_X = V(G_hat)^-1 [e_exp + (V(G_X) - V(G_hat)) u_X]
        + e_log, with e_exp, e_log as in ``_assert_exp_of_log`` and the middle term
        computed in mpmath at the returned G_hat.
    lam < -708 is left out: e^lam R is then subnormal, not a similarity to float64
    precision, and log rightly rejects it.
    """
    max_theta = math.pi - 1e-10 if regime == "near_pi" else 3.0
    xi = data.draw(sim3_tangent(regime, shape=(), max_theta=max_theta), label="xi")
    assume(xi[6] >= -708.0)
    x = hat_np(xi)
    a_hat = strict_call(simlie.exp, x)
    lg = strict_call(simlie.log, a_hat)
    g_x = gamma_of(x)
    smin, _ = block_exp_singular_values(g_x)
    v_hat, v_hat_inv = _v_pair(lg)
    with mp.workdps(DPS):
        v_x = v_from_gamma_mp(g_x)
        u_x = to_mp(x[:3, 3])
        d = 4 * EPS * float(fro(mp.expm(g_x))) + UNDERFLOW
        g_norm = float(fro(g_x))
        err_b = float(fro_diff(lg[:3, :3], g_x))
        err_t = float(fro_diff(lg[:3, 3], u_x))
        coupling = float(fro((v_x - v_hat) * u_x))
        e_exp = 4 * EPS * float(fro(v_x) * fro(u_x)) + UNDERFLOW
        e_log = 4 * EPS * float(fro(v_hat_inv) * fro(to_mp(a_hat[:3, 3]))) + UNDERFLOW
    moved = LINEARISATION * d / smin
    allowed_b = moved + 4 * EPS * (g_norm + moved) + UNDERFLOW
    allowed_t = spectral_norm(v_hat_inv) * (e_exp + coupling) + e_log
    record_ratio("log(exp X) block", regime, err_b, allowed_b)
    record_ratio("log(exp X) translation", regime, err_t, allowed_t)
    detail = f"{describe_algebra(x)}; X = {x.tolist()!r}"
    assert err_b <= allowed_b, (
        f"log(exp X) block: regime {regime}: |G_hat - G| = {err_b:.3g} > allowed "
        f"{allowed_b:.3g} (|G| = {g_norm:.3g}, sigma_min = {smin:.3g}); {detail}"
    )
    assert err_t <= allowed_t, (
        f"log(exp X) translation: regime {regime}: |u_hat - u| = {err_t:.3g} > allowed "
        f"{allowed_t:.3g} (coupling {coupling:.3g}); {detail}"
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
        # both within 4 ulps (+ UNDERFLOW) of the same reference: 8 ulps apart at most
        ok, diff = check_close(lg[idx], to_mp(single), ulps=8)
        assert ok, f"{regime} element {idx}: batch vs single {diff / EPS:.3g} ulps"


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
    ok, err = check_close(lg, ref_log_details(a).L)
    record_error("log normwise", f"switch {name[:3]}", err)
    assert ok, _msg(f"{name} {k:+d} ulps {direction}", (), a, err)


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
    ref = ref_log_details(a)
    ok, err = check_close(lg, ref.L)
    record_error("log normwise", "edge cases", err)
    assert ok, _msg(name, (), a, err)
    ok, err = check_close(lg[:3, :3], ref.L[0:3, 0:3])
    assert ok, _msg(name, (), a, err, "log 3x3 block")
    _assert_translation_consistent(lg, a, "edge cases")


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
    ref = ref_log_details(a, axis_hint=_omega(lg))
    ok, err = check_close(lg, ref.L)
    assert ok, _msg(f"half-turn e_{i}", (), a, err)
    _assert_exp_of_log(a, lg, strict_call(simlie.exp, lg), ref, "coordinate half-turn")


def _assert_log_of_arbitrary_scale(a: np.ndarray) -> None:
    """log(A) within the contract of the exact log (lam = ln of the matrix's own scale),
    and u within the same bound of the exact u (it dominates ||log A||_F here)."""
    lg = strict_call(simlie.log, a)
    ref = ref_log_details(a, axis_hint=_omega(lg))  # a drawn half-turn: either sign
    ok, err = check_close(lg, ref.L)
    record_error("log normwise", "arbitrary_scale", err)
    assert ok, _msg("arbitrary_scale", (), a, err)
    ok, err = check_close(lg[:3, 3], ref.u)
    assert ok, _msg("arbitrary_scale", (), a, err, "log translation vs the exact u")


@given(a=arbitrary_scale_group())
def test_log_arbitrary_scale(a: np.ndarray) -> None:
    """alpha an arbitrary double (ln alpha to 709.78): u = V^-1(ln alpha) w must carry the
    digits of ln alpha beyond the double nearest it (before the double-double lam: 12
    units of 2^-52 at lam ~ 30, ~475 at 700)."""
    _assert_log_of_arbitrary_scale(a)


@pytest.mark.skipif(not HAS_CC, reason="no C compiler: the C backend is untested here")
@given(a=arbitrary_scale_group())
def test_log_arbitrary_scale_c_backend(a: np.ndarray) -> None:
    """The same on the C backend (its kernel is generated from the same IR)."""
    backend.set_backend("c")
    try:
        assert backend.get_backend() == "c"
        _assert_log_of_arbitrary_scale(a)
    finally:
        backend.set_backend("numpy")


@pytest.mark.parametrize("lam", [-2.0, 2.0, 30.0, -700.0, 709.5])
def test_log_kernel_uses_lam_lo_from_the_switch(lam: float) -> None:
    """At and beyond LAM_LO_SWITCH the kernel corrects psi for lam_lo; just below it
    lam_lo is ignored (the neglected term is under 2^-53 |u|, derivations/log_scale.py)."""
    switch = _k3.LAM_LO_SWITCH
    q = [np.array([v]) for v in (math.cos(0.6), math.sin(0.6) * 0.6, math.sin(0.6) * 0.8, 0.0)]
    w = [np.array([v]) for v in (1.0, -2.0, 0.5)]

    def u_of(hi: float, lo: float) -> np.ndarray:
        return np.array(_k3.sim3_log(*q, np.array([hi]), np.array([lo]), *w)[:3])

    # A lam_lo far larger than ulp(lam) / 2, so that taking it shows in every digit.
    assert not np.array_equal(u_of(lam, 1e-10), u_of(lam, 0.0))
    below = math.copysign(float(np.nextafter(switch, 0.0)), lam)
    assert np.array_equal(u_of(below, 1e-10), u_of(below, 0.0))
