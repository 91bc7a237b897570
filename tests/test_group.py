"""simlie.group: compose, inverse, act, the parts, constructors, Adjoint and geodesic.

Each operation is held against mpmath (tests/reference.py) over the whole domain: scales
e^lam for lam in [-700, 709.7] (blocks from 1e-304 to near the largest float),
translations from 1e-300 to 1e300, subnormal entries, half-turns, noisy blocks.  Bounds:

* compose and act are plain float sums of 4 products per entry, so each entry is within
  gamma_4 (|A||B|)_ij of the exact product (Higham, Thm 3.5; any summation order), plus
  4 * 2^-1074 for products that round as subnormals.
* inverse, the parts and the Adjoint use the nearest similarity (polar factor R and
  alpha = tr(R^T M)/3): R is the log's polar factor (a few u, as tests/test_log.py holds
  the log to 4 ulps), alpha its mean diagonal (3 products and 2 sums in M's scale), and
  one division and one exact-or-once-rounded power of two: 8 eps blockwise, relative to
  the block's norm, covers those with room (the figures are printed by the error table).
"""

from __future__ import annotations

import doctest
import math
import warnings

import mpmath as mp
import numpy as np
import pytest
import reference as ref
import strategies as sts
from hypothesis import assume, given
from hypothesis import strategies as st

import simlie
import simlie._group_adjoint
import simlie._group_ops
import simlie._group_parts
from derivations import adjoint as adjoint_derivation
from simlie.errors import (
    HalfTurnWarning,
    NonFiniteError,
    NotInGroupError,
    ResultOverflowError,
    ShapeError,
)

U = 2.0**-53
GAMMA4 = 4 * U / (1 - 4 * U)
TINY = 4 * 2.0**-1074
BLOCK_ULPS = 8.0
MAX = float(np.finfo(np.float64).max)
REGIMES = ["generic", "tiny", "large_scale", "extreme_translation", "near_pi", "noisy"]


@st.composite
def unit_quaternions(draw: st.DrawFn) -> np.ndarray:
    q = np.array([draw(st.floats(-1.0, 1.0)) for _ in range(4)])
    n = float(np.linalg.norm(q))
    return q / n if n > 0.1 else np.array([0.0, 0.0, 0.0, 1.0])


def _component() -> st.SearchStrategy[float]:
    mag = st.floats(-300.0, 300.0).map(lambda e: 10.0**e)
    return st.one_of(st.just(0.0), st.tuples(mag, st.booleans()).map(lambda t: t[0] * (-1) ** t[1]))


@st.composite
def full_range(draw: st.DrawFn, lam_lo: float = -700.0, lam_hi: float = 709.7) -> np.ndarray:
    """One element with any scale a normal float block holds and any translation."""
    return simlie.from_parts(
        quaternion_xyzw=draw(unit_quaternions()),
        log_scale=draw(st.floats(lam_lo, lam_hi)),
        translation=[draw(_component()) for _ in range(3)],
    )


def elements() -> st.SearchStrategy[np.ndarray]:
    """Elements of every regime of tests/strategies.py, and of the full range."""
    return st.one_of(
        full_range(),
        st.sampled_from(REGIMES).flatmap(lambda r: sts.sim3_group(r, shape=())),
    )


def _abs_mp(m: mp.matrix) -> mp.matrix:
    return m.apply(abs)


def _exact_product_check(got: np.ndarray, a: np.ndarray, b: np.ndarray) -> None:
    """got == a @ b within gamma_4 |a||b| + TINY per entry, or an overflow refused."""
    am, bm = ref.to_mp(a), ref.to_mp(b)
    with mp.workdps(ref.DPS):
        exact = am * bm
        bound = _abs_mp(am) * _abs_mp(bm)
        for i in range(exact.rows):
            for j in range(exact.cols):
                err = abs(mp.mpf(float(got[i, j])) - exact[i, j])
                assert err <= GAMMA4 * bound[i, j] + TINY, (i, j, got[i, j], exact[i, j])


def _overflows(bound: mp.matrix) -> bool:
    return any(x > MAX * (1 - GAMMA4) for x in bound)


@given(elements(), elements())
def test_compose_is_the_product(a: np.ndarray, b: np.ndarray) -> None:
    with mp.workdps(ref.DPS):
        bound = _abs_mp(ref.to_mp(a)) * _abs_mp(ref.to_mp(b))
        scale = max(bound[i, j] for i in range(3) for j in range(3))
    try:
        c = simlie.compose(a, b)
    except ResultOverflowError:
        # Refused only where the product can overflow or its block is below 2^-1074.
        assert _overflows(bound) or scale < 2.0**-1070
        return
    _exact_product_check(c, a, b)


@given(elements(), st.lists(st.tuples(_component(), _component(), _component()), max_size=4))
def test_act_is_the_affine_map(a: np.ndarray, pts: list) -> None:
    p = np.array(pts, dtype=float).reshape(-1, 3)
    homog = np.concatenate([p, np.ones((p.shape[0], 1))], axis=1).T  # (4, n)
    with mp.workdps(ref.DPS):
        bound = _abs_mp(ref.to_mp(a)) * _abs_mp(ref.to_mp(homog)) if p.size else mp.matrix(1, 1)
    try:
        q = simlie.act(a, p)
    except ResultOverflowError:
        assert _overflows(bound)
        return
    assert q.shape == p.shape
    if p.size:
        got = np.concatenate([q.T, np.ones((1, p.shape[0]))], axis=0)
        _exact_product_check(got, a, homog)


def _blockwise(got: np.ndarray, exact: mp.matrix, scale: mp.mpf, what: str) -> None:
    ok, err = ref.check_close(got, exact, scale=scale, ulps=BLOCK_ULPS)
    ref.record_error(what, "group", err)
    assert ok, (what, err / ref.EPS)


def _nearest(a: np.ndarray) -> tuple[mp.mpf, mp.matrix, mp.matrix]:
    with mp.workdps(ref.DPS):
        return ref.nearest_similarity_mp(a)


@given(elements())
def test_inverse_in_closed_form(a: np.ndarray) -> None:
    s, r, t = _nearest(a)
    with mp.workdps(ref.DPS):
        block, trans = r.T / s, -(r.T * t) / s
        big = max(abs(x) for x in [*block, *trans])
    try:
        inv = simlie.inverse(a)
    except ResultOverflowError:
        assert big > MAX * (1 - 8 * ref.EPS)
        return
    with mp.workdps(ref.DPS):
        _blockwise(inv[:3, :3], block, mp.sqrt(3) / s, "inverse block")
        _blockwise(inv[:3, 3], trans, ref.fro(t) / s, "inverse translation")
    assert np.array_equal(inv[3], [0.0, 0.0, 0.0, 1.0])


@given(elements())
def test_parts(a: np.ndarray) -> None:
    s, r, _ = _nearest(a)
    with mp.workdps(ref.DPS):
        _blockwise(simlie.rotation(a), r, mp.sqrt(3), "rotation")
        # 4 ulps of lam, and eps absolute (the rounding of a block near 1 moves ln s by
        # that much; measured up to 0.15 eps: a lam of 3.3e-17 came out as 0).
        lam = simlie.log_scale(a)
        assert abs(mp.mpf(float(lam)) - mp.log(s)) <= 4 * ref.EPS * abs(mp.log(s)) + ref.EPS
        if s < MAX * (1 - 8 * ref.EPS):
            _blockwise(simlie.scale(a)[None], mp.matrix([s]), s, "scale")
        else:
            with pytest.raises(ResultOverflowError):
                simlie.scale(a)
    assert np.array_equal(simlie.translation(a), a[:3, 3])
    q = simlie.to_quaternion_xyzw(a)
    back = simlie.from_parts(quaternion_xyzw=q)[:3, :3]
    assert np.abs(back - simlie.rotation(a)).max() <= 8 * ref.EPS
    assert q[3] >= 0


def _adjoint_mp(s: mp.mpf, r: mp.matrix, t: mp.matrix) -> tuple[mp.matrix, mp.matrix, mp.matrix]:
    """(A, A^-1, Ad) of the similarity [[s R, t], [0, 1]] with Ad's columns the 7-vectors
    of A hat(e_k) A^-1 (from the definition, not from the block formula)."""
    a, a_inv = mp.eye(4), mp.eye(4)
    for i in range(3):
        a[i, 3] = t[i]
        a_inv[i, 3] = -sum(r[j, i] * t[j] for j in range(3)) / s
        for j in range(3):
            a[i, j] = s * r[i, j]
            a_inv[i, j] = r[j, i] / s
    ad = mp.matrix(7, 7)
    for k in range(7):
        e = np.zeros(7)
        e[k] = 1.0
        y = a * ref.to_mp(simlie.hat(e)) * a_inv
        col = [y[0, 3], y[1, 3], y[2, 3], y[2, 1], y[0, 2], y[1, 0], y[0, 0]]
        for i in range(7):
            ad[i, k] = col[i]
    return a, a_inv, ad


@given(elements(), sts.sim3_tangent("generic", shape=()))
def test_adjoint_conjugates(a: np.ndarray, xi: np.ndarray) -> None:
    s, r, t = _nearest(a)
    with mp.workdps(ref.DPS):
        a_mp, a_inv, ad_mp = _adjoint_mp(s, r, t)
        tr_big = mp.sqrt(2) * ref.fro(t)
    try:
        ad = simlie.adjoint(a)
    except ResultOverflowError:
        assert s > MAX / 2 or tr_big > MAX / 2
        return
    with mp.workdps(ref.DPS):
        _blockwise(ad[:3, :3], ad_mp[0:3, 0:3], mp.sqrt(3) * s, "adjoint alpha R")
        _blockwise(ad[:3, 3:6], ad_mp[0:3, 3:6], tr_big, "adjoint hat(t) R")
        _blockwise(ad[3:6, 3:6], ad_mp[3:6, 3:6], mp.sqrt(3), "adjoint R")
        # -t and the zero and one blocks are exact: equal to the 50-digit conjugation.
        assert ref.fro_diff(ad[:3, 6], ad_mp[0:3, 6]) <= ref.VERIFY_TOL * ref.fro(t)
        assert ref.fro_diff(ad[3:, :3], ad_mp[3:7, 0:3]) <= ref.VERIFY_TOL
        assert ref.fro_diff(ad[3:6, 6:], ad_mp[3:6, 6]) <= ref.VERIFY_TOL
        assert ref.fro_diff(ad[6:, 3:], ad_mp[6, 3:7]) <= ref.VERIFY_TOL
        # hat(Ad xi) = A hat(xi) A^-1: the float Ad applied exactly to xi, against the
        # conjugation, within the blockwise error bound times |xi|.
        y = a_mp * ref.to_mp(simlie.hat(xi)) * a_inv
        lhs = ref.to_mp(ad) * ref.to_mp(xi)
        vee_y = [y[0, 3], y[1, 3], y[2, 3], y[2, 1], y[0, 2], y[1, 0], y[0, 0]]
        bound = (
            BLOCK_ULPS * ref.EPS * (mp.sqrt(3) * s + tr_big + mp.sqrt(3)) * ref.fro(ref.to_mp(xi))
        )
        assert mp.sqrt(mp.fsum((lhs[i] - vee_y[i]) ** 2 for i in range(7))) <= bound + 7 * TINY


def _inverse_mp(am: mp.matrix) -> mp.matrix:
    """The exact inverse (to 50 digits) of a 4x4 affine matrix of any scale (mpmath's
    inverse calls a block near 1e-300 singular: the block is scaled to 1 first)."""
    c = max(abs(am[i, j]) for i in range(3) for j in range(3))
    m_inv = mp.inverse(am[0:3, 0:3] / c) / c
    out = mp.eye(4)
    for i in range(3):
        for j in range(3):
            out[i, j] = m_inv[i, j]
        out[i, 3] = -mp.fsum(m_inv[i, k] * am[k, 3] for k in range(3))
    return out


#: large_scale is test_geodesic_log_scale's: mpmath's logm fails on relative blocks far
#: from 1 (it calls them singular, or returns complex logs).  Not noisy: off the group
#: the geodesic is that of the nearest similarities (a^-1 projected by the inverse, the
#: relative element by the log), not the raw matrices' logm (their gap is the noise).
GEODESIC_REGIMES = ["generic", "tiny", "extreme_translation"]


@st.composite
def geodesic_pairs(draw: st.DrawFn) -> tuple[np.ndarray, np.ndarray]:
    regime = draw(st.sampled_from(GEODESIC_REGIMES))
    return draw(sts.sim3_group(regime, shape=())), draw(sts.sim3_group(regime, shape=()))


@given(geodesic_pairs(), st.floats(-1, 2))
def test_geodesic_against_mpmath(pair: tuple[np.ndarray, np.ndarray], t: float) -> None:
    a, b = pair
    with mp.workdps(ref.DPS):
        am, bm = ref.to_mp(a), ref.to_mp(b)
        rel = _inverse_mp(am) * bm
        block = rel[0:3, 0:3]
        s_rel = mp.cbrt(mp.det(block))
        cos_rel = ((block[0, 0] + block[1, 1] + block[2, 2]) / s_rel - 1) / 2
        # mpmath's logm is unreliable near a half-turn (it returns complex logs there)
        # and calls blocks far from 1 singular: those are test_geodesic_log_scale's.
        assume(cos_rel > mp.cos(2.5) and abs(mp.log(s_rel)) < 8)
        # Conjugated by diag(1, 1, 1, 1/k), the translation is t/k and log and exp
        # commute with the conjugation: k = |t| keeps mpmath's logm well scaled.
        k = max(mp.sqrt(mp.fsum(rel[i, 3] ** 2 for i in range(3))), mp.mpf(1))
        scaled = rel.copy()
        for i in range(3):
            scaled[i, 3] = rel[i, 3] / k
        log_rel = mp.logm(scaled)
        assert all(abs(mp.im(x)) <= ref.VERIFY_TOL for x in log_rel)
        step = mp.expm(mp.mpf(t) * log_rel.apply(mp.re)).apply(mp.re)
        for i in range(3):
            step[i, 3] = step[i, 3] * k
        exact = am * step
        big = max(abs(x) for x in exact)
    try:
        g = simlie.geodesic(a, b, t)
    except ResultOverflowError:
        # Refused only where a^-1 b or the result leaves the float range.
        assert big > MAX / 2 or not 2.0**-1000 < s_rel < 2.0**1000
        return
    with mp.workdps(ref.DPS):
        err = ref.rel_err(g, exact)
        size = abs(t) * ref.fro(log_rel[0:3, 0:3])
    # A stated bound, not a derived one: the relative element's rounding (a few eps)
    # and the log's 4 ulps make an absolute error of about eps |t| ||log(a^-1 b)|| in
    # the argument of exp, which is its relative error in exp (the product adds a few).
    allowed = 16 * ref.EPS * (1 + float(size))
    ref.record_ratio("geodesic", "all", err, allowed)
    assert err <= allowed


@given(st.floats(-700, 709), st.floats(-700, 709), st.floats(0, 1), unit_quaternions())
def test_geodesic_log_scale(la: float, lb: float, t: float, q: np.ndarray) -> None:
    # Any two scales: the geodesic's log-scale is (1 - t) la + t lb (the rotation part
    # does not change the scale), to the rounding of the two elements' own scales.
    a = simlie.from_parts(quaternion_xyzw=q, log_scale=la)
    b = simlie.from_parts(rotation_vector=[0.3, 0.2, 0.1], log_scale=lb)
    la, lb = float(simlie.log_scale(a)), float(simlie.log_scale(b))
    want = la + t * (lb - la)
    if want > 709.7 or want < -700 or abs(lb - la) > 709:
        return  # beyond the float range of a^-1 b or of the result: refused, tested below
    got = float(simlie.log_scale(simlie.geodesic(a, b, t)))
    assert abs(got - want) <= 16 * ref.EPS * (1 + abs(la) + abs(lb))


def test_geodesic_ends_batches_and_half_turn() -> None:
    a = simlie.from_parts(rotation_vector=[0.3, -0.2, 0.1], translation=[1e300, 0, 0])
    b = simlie.from_parts(rotation_vector=[[0, 0, 1], [1, 0, 0]], log_scale=[500.0, -2.0])
    assert np.array_equal(simlie.geodesic(a, b, 0.0), np.broadcast_to(a, (2, 4, 4)))
    assert simlie.geodesic(a, b, np.zeros((5, 1))).shape == (5, 2, 4, 4)
    half = simlie.compose(a, simlie.from_parts(rotation_vector=[0, 0, np.pi]))
    with pytest.warns(HalfTurnWarning, match="rotation of pi"):
        simlie.geodesic(a, half, 0.5)


def test_extremes_of_the_scale() -> None:
    for lam in (709.78, -700.0, 1e-300, 0.0):
        a = simlie.from_parts(rotation_vector=[1.0, 2.0, 3.0], log_scale=lam, translation=[1, 2, 3])
        lam_a, lam_inv = float(simlie.log_scale(a)), float(simlie.log_scale(simlie.inverse(a)))
        # ln of the inverse's scale: one rounding of 1/alpha (and the float R's own scale).
        assert abs(lam_inv + lam_a) <= 2 * ref.EPS * max(abs(lam_a), 1.0)
    huge = simlie.from_parts(rotation_vector=[0.5, 0.5, 0.5], log_scale=709.78)
    assert math.isclose(float(simlie.log_scale(huge)), 709.78, rel_tol=4 * ref.EPS)
    with pytest.raises(ResultOverflowError, match="overflows"):
        simlie.compose(huge, huge)
    with pytest.raises(ResultOverflowError):
        simlie.from_parts(log_scale=710.0)
    tiny = simlie.from_parts(log_scale=-700.0)
    with pytest.raises(ResultOverflowError, match="underflows"):
        simlie.compose(tiny, tiny)


def test_broadcasting_and_empty_batches() -> None:
    a = simlie.from_parts(rotation_vector=np.zeros((3, 1, 3)), scale=2.0)
    b = simlie.from_parts(translation=np.ones((4, 3)))
    assert simlie.compose(a, b).shape == (3, 4, 4, 4)
    assert simlie.act(a, np.ones((5, 3))).shape == (3, 5, 3)
    empty = np.zeros((0, 4, 4))
    assert simlie.compose(empty, np.eye(4)).shape == (0, 4, 4)
    assert simlie.inverse(empty).shape == (0, 4, 4)
    assert simlie.adjoint(empty).shape == (0, 7, 7)
    assert simlie.scale(empty).shape == (0,)
    assert simlie.rotation(empty).shape == (0, 3, 3)
    assert simlie.to_quaternion_xyzw(empty).shape == (0, 4)
    assert simlie.act(np.eye(4), np.zeros((0, 3))).shape == (0, 3)
    assert simlie.from_parts(translation=np.zeros((0, 3))).shape == (0, 4, 4)


def test_bad_input_names_the_element() -> None:
    good = np.broadcast_to(np.eye(4), (3, 4, 4)).copy()
    bad = good.copy()
    bad[1, 0, 0] = -1.0  # a reflection
    with pytest.raises(NotInGroupError, match=r"^b at batch element \(1,\).*det"):
        simlie.compose(good, bad)
    with pytest.raises(NotInGroupError, match=r"^a at batch element \(1,\)"):
        simlie.act(bad, [1.0, 2.0, 3.0])
    nan = good.copy()
    nan[2, 0, 3] = np.nan
    with pytest.raises(NonFiniteError, match=r"\(2,\)"):
        simlie.inverse(nan)
    with pytest.raises(ShapeError):
        simlie.adjoint(np.eye(3))
    with pytest.raises(ShapeError, match="broadcast"):
        simlie.compose(good, np.broadcast_to(np.eye(4), (2, 4, 4)))
    with pytest.raises(ShapeError, match="at most one"):
        simlie.from_parts(rotation=np.eye(3), rotation_vector=[0, 0, 1])
    with pytest.raises(ShapeError, match="at most one"):
        simlie.from_parts(scale=1.0, log_scale=0.0)
    with pytest.raises(NotInGroupError, match=r"quaternion_xyzw at batch element \(1,\)"):
        simlie.from_parts(quaternion_xyzw=[[0, 0, 0, 1], [0, 0, 0, 2]])
    with pytest.raises(NotInGroupError, match="reflection"):
        simlie.from_parts(rotation=np.diag([1.0, 1.0, -1.0]))
    with pytest.raises(NotInGroupError, match="orthogonal"):
        simlie.from_parts(rotation=np.diag([1.0, 1.0, 1.1]))
    with pytest.raises(NotInGroupError, match="positive"):
        simlie.from_parts(scale=[1.0, -1.0])


def test_constructors_agree() -> None:
    w = np.array([0.3, -1.2, 2.0])
    theta = float(np.linalg.norm(w))
    q = np.concatenate([np.sin(theta / 2) * w / theta, [np.cos(theta / 2)]])
    from_vec = simlie.from_parts(rotation_vector=w)
    from_q = simlie.from_parts(quaternion_xyzw=q)
    assert np.abs(from_vec - from_q).max() <= 4 * ref.EPS
    assert np.array_equal(simlie.from_parts(rotation=from_vec[:3, :3]), from_vec)
    assert np.abs(simlie.to_quaternion_xyzw(from_q) - q).max() <= 4 * ref.EPS


def test_no_runtime_warning_at_the_edges() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        big = simlie.from_parts(log_scale=709.7, translation=[1e300, -1e300, 1e300])
        with pytest.raises(ResultOverflowError):
            simlie.act(big, [1e300, 1e300, 1e300])
        with pytest.raises(ResultOverflowError):
            simlie.inverse(simlie.from_parts(log_scale=-700.0, translation=[1e300, 0, 0]))


@pytest.mark.parametrize("module", [simlie._group_ops, simlie._group_parts, simlie._group_adjoint])
def test_docstring_examples(module: object) -> None:
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0 and result.failed == 0, result


def test_group_reexports_every_name() -> None:
    # The split keeps the public names where they were: simlie.group and simlie.
    import simlie.group

    for name in simlie.group.__all__:
        assert getattr(simlie, name) is getattr(simlie.group, name), name


def test_adjoint_derivation_fails_when_mutated(monkeypatch: pytest.MonkeyPatch) -> None:
    # Every check can fail: flip the sign of the -t block of the formula the code uses
    # (the unmutated checks pass in tests/test_derivations.py).
    original = adjoint_derivation.block_formula

    def flipped(r: object, alpha: object, t: object) -> object:
        ad = original(r, alpha, t)
        ad[:3, 6] = -ad[:3, 6]
        return ad

    monkeypatch.setattr(adjoint_derivation, "block_formula", flipped)
    with pytest.raises(AssertionError):
        adjoint_derivation.check_adjoint()
    with pytest.raises(AssertionError):
        adjoint_derivation.check_jacobians()


def _diff_mp(f: object, n: int) -> mp.matrix:
    """d/d eps at 0 of the matrix function ``f`` (n x n), differentiated in mpmath."""
    return mp.matrix(
        [[mp.diff(lambda e, i=i, j=j: f(e)[i, j], 0) for j in range(n)] for i in range(n)]
    )


@given(
    # Not the extreme scales: the reference's A^-1 A cancels terms of size |t|/alpha at 50
    # digits; the Adjoint itself is held over the whole range by test_adjoint_conjugates.
    st.sampled_from(["generic", "tiny"]).flatmap(
        lambda r: st.tuples(sts.sim3_group(r, shape=()), sts.sim3_group(r, shape=()))
    ),
    sts.sim3_tangent("generic", shape=()),
)
def test_jacobians_from_the_adjoint(pair: tuple[np.ndarray, np.ndarray], xi: np.ndarray) -> None:
    # The module's recipes, against the mpmath derivative of the perturbed operation.
    a, b = pair
    with mp.workdps(ref.DPS):
        am, bm, x = ref.to_mp(a), ref.to_mp(b), ref.to_mp(simlie.hat(xi))
        a_inv, b_inv = _inverse_mp(am), _inverse_mp(bm)
        d_inverse = _diff_mp(lambda e: am * _inverse_mp(am * mp.expm(e * x)), 4)
        d_compose = _diff_mp(lambda e: b_inv * a_inv * am * mp.expm(e * x) * bm, 4)
        xi_mp = ref.to_mp(xi)
    cases = [
        (-simlie.adjoint(a), d_inverse, "inverse right"),
        (simlie.adjoint(simlie.inverse(b)), d_compose, "compose right in a"),
    ]
    for jac, deriv, what in cases:
        with mp.workdps(ref.DPS):
            got = ref.to_mp(jac) * xi_mp  # the float Jacobian applied exactly
            want = [deriv[0, 3], deriv[1, 3], deriv[2, 3], deriv[2, 1], deriv[0, 2]]
            want += [deriv[1, 0], deriv[0, 0]]
            size = ref.fro(ref.to_mp(np.abs(jac))) * ref.fro(xi_mp)
            err = mp.sqrt(mp.fsum((got[i] - want[i]) ** 2 for i in range(7)))
            # The Adjoint's blockwise 8 eps, and mp.diff's own error far below it.
            assert err <= BLOCK_ULPS * ref.EPS * size + 7 * TINY, (what, float(err / size))


def test_low_precision_input_is_named() -> None:
    # float32 rounding alone exceeds a tight tol: the message says so, naming the argument.
    r = simlie.from_parts(rotation_vector=[0.4, 0.5, 0.6]).astype(np.float32)
    with pytest.raises(NotInGroupError, match=r"^b .*float32"):
        simlie.compose(np.eye(4), r, tol=1e-12)
    assert simlie.compose(np.eye(4), r).dtype == np.float64


# ---------------------------------------------------------------------------
# SIM(n), n != 3: the same formulas through the same names


@st.composite
def sim_n_elements(draw: st.DrawFn, n: int) -> np.ndarray:
    """[[alpha R, t], [0, 1]] with R from a QR factorisation (det +1), any scale a normal
    float block holds and translations from 1e-300 to 1e300 (plain numpy, no simlie)."""
    g = np.array([[draw(st.floats(-1, 1)) for _ in range(n)] for _ in range(n)])
    q, r = np.linalg.qr(g + 3 * np.eye(n))  # + 3 I: well-conditioned, never singular
    q = q * np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] = -q[:, 0]
    out = np.eye(n + 1)
    out[:n, :n] = math.exp(draw(st.floats(-690.0, 690.0))) * q
    out[:n, n] = [draw(_component()) for _ in range(n)]
    return out


def _nearest_n_mp(a: np.ndarray, n: int) -> tuple[mp.mpf, mp.matrix, mp.matrix]:
    """(s, R, t): the nearest similarity s R of the n x n block (polar factor by mpmath's
    symmetric eigensolver), as tests/reference.py does for n = 3."""
    am = ref.to_mp(a)
    m = am[0:n, 0:n]
    c = max(abs(x) for x in m)
    evals, v = mp.eigsy((m / c).T * (m / c))
    roots = [mp.sqrt(e) for e in evals]
    r = (m / c) * v * mp.diag([1 / x for x in roots]) * v.T
    return c * mp.fsum(roots) / n, r, am[0:n, n]


@pytest.mark.parametrize("n", [1, 2, 4])
@given(st.data())
def test_sim_n_operations(n: int, data: st.DataObject) -> None:
    a, b = data.draw(sim_n_elements(n)), data.draw(sim_n_elements(n))
    with mp.workdps(ref.DPS):
        bound = _abs_mp(ref.to_mp(a)) * _abs_mp(ref.to_mp(b))
    try:
        c = simlie.compose(a, b)
    except ResultOverflowError:
        assert (
            _overflows(bound) or max(bound[i, j] for i in range(n) for j in range(n)) < 2.0**-1070
        )
    else:
        assert c.shape == (n + 1, n + 1)
        _exact_product_check(c, a, b)
    p = np.array([data.draw(_component()) for _ in range(n)])
    homog = np.r_[p, 1.0][:, None]
    with mp.workdps(ref.DPS):
        bound = _abs_mp(ref.to_mp(a)) * _abs_mp(ref.to_mp(homog))
    try:
        q = simlie.act(a, p)
    except ResultOverflowError:
        assert _overflows(bound)
    else:
        _exact_product_check(np.r_[q, 1.0][:, None], a, homog)
    with mp.workdps(ref.DPS):
        s, r, t = _nearest_n_mp(a, n)
        block, trans = r.T / s, -(r.T * t) / s
        big = max(abs(x) for x in [*block, *trans])
    try:
        inv = simlie.inverse(a)
    except ResultOverflowError:
        assert big > MAX * (1 - 8 * ref.EPS)
        return
    with mp.workdps(ref.DPS):
        _blockwise(inv[:n, :n], block, mp.sqrt(n) / s, f"SIM({n}) inverse block")
        _blockwise(inv[:n, n], trans, ref.fro(t) / s, f"SIM({n}) inverse translation")
    assert np.array_equal(inv[n], np.eye(n + 1)[n])


def test_sim_n_shapes_and_bad_input() -> None:
    a2 = np.broadcast_to(np.eye(3), (2, 3, 3)).copy()
    assert simlie.compose(a2, np.eye(3)).shape == (2, 3, 3)
    assert simlie.act(a2, np.ones((5, 1, 2))).shape == (5, 2, 2)
    assert simlie.inverse(np.zeros((0, 5, 5))).shape == (0, 5, 5)
    bad = a2.copy()
    bad[1, 0, 0] = -1.0  # a reflection of the plane
    with pytest.raises(NotInGroupError, match=r"^b at batch element \(1,\).*SIM\(2\)"):
        simlie.compose(a2, bad)
    with pytest.raises(NotInGroupError, match=r"^A at batch element \(1,\)"):
        simlie.inverse(bad)
    with pytest.raises(ShapeError, match=r"SIM\(2\) and the other in SIM\(3\)"):
        simlie.compose(np.eye(3), np.eye(4))
    with pytest.raises(ShapeError):
        simlie.act(np.eye(3), [1.0, 2.0, 3.0])
    # SIM(3) is unchanged: a 4x4 takes the SIM(3) path (its membership messages).
    with pytest.raises(NotInGroupError, match=r"^a .*det"):
        simlie.compose(np.diag([-1.0, 1, 1, 1]), np.eye(4))
