"""Generated right Jacobian of exp on sim(3) and its inverse vs a 50-digit reference.

Reference: J_r = sum_k (-ad)^k/(k+1)! with ad from the 4x4 bracket (mpmath, 40 digits,
200 terms), independent of the block formulas of derivations/jacobians.py.  Both the public
kernels and the pieces the "c2" fit uses instead (the diagonal blocks and J_ur times a
direction, ``_fit_jacobians``) are held to it.  Error:
normwise ||J - J_ref||_F / ||J_ref||_F in units of 2^-52, asserted <= 4 (the inverse: <= 4
times cond(J_ref) where V(-w, 0) approaches its singularity at theta = 2 pi).

Series switches: the kernels switch between a series and a closed form on |x| of their
arguments, which are the eigenvalues -lam, -lam -+ i theta and -+ i theta of -ad_xi (and
0); so each switch radius is crossed by |z| = |lam + i theta|, by |lam| and by theta.
``test_series_switches`` places points just below and just above every radius the Jacobian
kernels use (phi, psi: ``simlie._generated.sim3``; the divided differences phi[x, y] and
phi[x, y, w]: ``simlie._generated.sim3_jacobians``), for each of the three quantities, and
checks first that the point is on the intended side as the kernel computes it.

Every test runs on both backends (``kernel_backend``): the C kernels of
``simlie/_generated/c`` (generated from the same derivations, :func:`simlie.backend.c_kernel`)
are held to the same references and bounds as the NumPy ones; the references are computed
once per point.
"""

from __future__ import annotations

import functools
from collections.abc import Iterator

import mpmath as mp
import numpy as np
import pytest
from reference import HAS_CC

import simlie
import simlie.backend as backend
from simlie import right_jacobian, right_jacobian_inverse
from simlie._generated.sim3 import PHI_SERIES_RADIUS, PSI_SERIES_RADIUS
from simlie._generated.sim3_jacobians import (
    PHI_DIVIDED2_LOW_ORDER_RADIUS,
    PHI_DIVIDED2_SERIES_RADIUS,
    PHI_DIVIDED_SERIES_RADIUS,
)
from simlie._kernels import JACOBIAN_CHUNK, Curvature, curvature
from simlie._precise import norm3
from simlie.errors import NonFiniteError, ResultOverflowError

EPS = 2.0**-52
BOUND = 4.0


@pytest.fixture(scope="module")
def _c_cache(c_kernel_cache: str) -> str:
    return c_kernel_cache


@pytest.fixture(params=["numpy", "c"], autouse=True)
def kernel_backend(
    request: pytest.FixtureRequest, _c_cache: str, monkeypatch: pytest.MonkeyPatch
) -> Iterator[str]:
    """Each test once with the NumPy kernels and once with the C backend's."""
    if request.param == "c":
        if not HAS_CC:
            pytest.skip("no C compiler ($CC, cc, gcc, clang): the C kernels are untested")
        monkeypatch.setenv("SIMLIE_CACHE_DIR", _c_cache)
    backend.set_backend(request.param)
    yield request.param
    backend.set_backend("numpy")


def _series_mp(xi: np.ndarray) -> mp.matrix:
    return _series_mp_cached(tuple(float(v) for v in xi))


@functools.cache
def _series_mp_cached(xi: tuple[float, ...]) -> mp.matrix:
    def hat(v: list) -> mp.matrix:
        u0, u1, u2, w0, w1, w2, lm = v
        return mp.matrix([[lm, -w2, w1, u0], [w2, lm, -w0, u1], [-w1, w0, lm, u2], [0, 0, 0, 0]])

    x = hat([mp.mpf(float(v)) for v in xi])
    cols = []
    for k in range(7):
        e = hat([mp.mpf(int(i == k)) for i in range(7)])
        b = x * e - e * x
        cols.append([b[0, 3], b[1, 3], b[2, 3], b[2, 1], b[0, 2], b[1, 0], b[0, 0]])
    m = mp.matrix([[-cols[j][i] for j in range(7)] for i in range(7)])
    term, total = mp.eye(7), mp.eye(7)
    for k in range(1, 200):
        term = term * m / (k + 1)
        total += term
    return total


def _fit_jacobians(xi: np.ndarray) -> list[tuple[np.ndarray, np.ndarray]]:
    """J_r and J_r^-1 (7x7) as the "c2" fit has them, without forming them: the diagonal
    blocks of ``Curvature.jacobian_blocks``, J_ur's columns from ``jacobian_ur`` and from
    the affine kernel's J_ur (w', lam') output, and J_r^-1's (u, (w, lam)) block as
    ``-J_uu^-1 J_ur J_rr^-1``; one (J, J^-1) pair per source of J_ur."""
    c = Curvature(xi[None])
    b = {k: v[..., 0] for k, v in c.jacobian_blocks().items()}
    unit = np.eye(4)
    sources = (
        np.stack([c.jacobian_ur(unit[:, [j]])[:, 0] for j in range(4)], axis=1),
        np.stack([c.translation_affine(unit[:, [j]], unit[:, [j]])[2][:, 0] for j in range(4)], 1),
    )
    jrr_inv = np.eye(4)
    jrr_inv[:3, :3] = b["jww_inv"]
    out = []
    for jur in sources:
        jac, inv = np.eye(7), np.eye(7)
        jac[:3, :3], jac[:3, 3:], jac[3:6, 3:6] = b["juu"], jur, b["jww"]
        inv[:3, :3], inv[3:6, 3:6] = b["juu_inv"], b["jww_inv"]
        inv[:3, 3:] = -b["juu_inv"] @ jur @ jrr_inv
        out.append((jac, inv))
    return out


def _errors(xi: np.ndarray) -> tuple[float, float, float]:
    """Errors of J_r and J_r^-1, the public kernels' and the fit's (the worst), and the
    condition number."""
    with mp.workdps(40):
        ref = _series_mp(xi)
        refi = mp.inverse(ref)
        e = ei = mp.mpf(0)
        for jac, inv in [(right_jacobian(xi), right_jacobian_inverse(xi)), *_fit_jacobians(xi)]:
            j, ji = mp.matrix(jac.tolist()), mp.matrix(inv.tolist())
            e = max(e, mp.mnorm(j - ref, "F") / mp.mnorm(ref, "F"))
            ei = max(ei, mp.mnorm(ji - refi, "F") / mp.mnorm(refi, "F"))
        cond = mp.mnorm(ref, "F") * mp.mnorm(refi, "F") / 7
        return float(e) / EPS, float(ei) / EPS, float(cond)


def _unit(rng: np.random.Generator) -> np.ndarray:
    n = rng.normal(size=3)
    return n / np.linalg.norm(n)


def _regime(name: str, rng: np.random.Generator) -> np.ndarray:
    u = rng.normal(size=3)
    r = PHI_DIVIDED_SERIES_RADIUS
    if name == "generic":
        return np.r_[u, rng.normal(size=3), rng.normal() * 0.5]
    if name == "tiny":
        return np.r_[u, rng.normal(size=3) * 1e-9, rng.normal() * 1e-9]
    if name == "theta0":
        return np.r_[u, 0.0, 0.0, 0.0, rng.normal()]
    if name == "lam0":
        return np.r_[u, rng.normal(size=3), 0.0]
    if name == "zero":
        return np.r_[u, 0.0, 0.0, 0.0, 0.0]
    if name in ("below_switch", "above_switch"):
        f = 1 - 1e-7 if name == "below_switch" else 1 + 1e-7
        a = rng.uniform(0, np.pi)
        return np.r_[u, r * f * np.sin(a) * _unit(rng), r * f * np.cos(a)]
    if name == "near_pi":
        return np.r_[u, (np.pi - 10.0 ** rng.uniform(-12, -1)) * _unit(rng), rng.normal() * 0.3]
    if name == "large":
        return np.r_[u * 1e3, rng.uniform(3, 12) * _unit(rng), rng.normal() * 3]
    raise AssertionError(name)


REGIMES = (
    "generic", "tiny", "theta0", "lam0", "zero", "below_switch", "above_switch", "near_pi",
    "large",
)  # fmt: skip


@pytest.mark.parametrize("regime", REGIMES)
def test_right_jacobian_and_inverse(regime: str) -> None:
    rng = np.random.default_rng(REGIMES.index(regime))
    worst = np.zeros(2)
    for _ in range(6):
        e, ei, cond = _errors(_regime(regime, rng))
        assert e <= BOUND, (regime, e)
        assert ei <= BOUND * max(1.0, cond), (regime, ei, cond)
        worst = np.maximum(worst, [e, ei])
    print(
        f"[{backend.get_backend()}] {regime}: J_r {worst[0]:.2f}, J_r^-1 {worst[1]:.2f}",
        "(units of 2^-52)",
    )


def test_the_backend_runs_the_kernels(kernel_backend: str, monkeypatch: pytest.MonkeyPatch) -> None:
    """With the C backend on, the NumPy kernels are not called (so the tests here test
    the C kernels), and the results agree with NumPy's to a few ulps."""
    import simlie._generated.sim3_jacobians as kj

    calls = []
    names = ("sim3_right_jacobian", "sim3_curvature_coefficients", "sim3_fit_jacobians")
    names += ("sim3_jacobian_ur_times", "sim3_curvature_fit_coefficients")
    names += ("sim3_curvature_rotation_jacobian",)
    for name in names:
        original = getattr(kj, name)

        @functools.wraps(original)
        def counted(*args: object, _f: object = original) -> object:
            calls.append(_f)
            return _f(*args)  # type: ignore[operator]

        monkeypatch.setattr(kj, name, counted)
    xi = np.random.default_rng(7).normal(size=(5, 7))
    jac, curv = right_jacobian(xi), curvature(xi, xi[::-1])
    fit = _fit_jacobians(xi[0])[0]
    rot_jac = Curvature(xi).rotation_jacobian(xi[:, 3:6].T)
    assert {f.__name__ for f in calls} == (set(names) if kernel_backend == "numpy" else set())
    backend.set_backend("numpy")
    assert np.abs(jac - right_jacobian(xi)).max() <= 8 * EPS * np.abs(jac).max()
    assert np.abs(curv - curvature(xi, xi[::-1])).max() <= 8 * EPS * np.abs(curv).max()
    for got, want in zip(fit, _fit_jacobians(xi[0])[0], strict=True):
        assert np.abs(got - want).max() <= 8 * EPS * np.abs(want).max()
    want = Curvature(xi).rotation_jacobian(xi[:, 3:6].T)
    assert np.abs(rot_jac - want).max() <= 8 * EPS * np.abs(want).max()


def test_jacobians_in_chunks_match_pointwise() -> None:
    """A batch longer than a kernel call's chunk gives each point's own J_r and J_r^-1,
    on both sides of the chunk boundary."""
    xi = np.random.default_rng(8).normal(size=(JACOBIAN_CHUNK + 3, 7))
    jac, inv = right_jacobian(xi), right_jacobian_inverse(xi)
    for k in (0, JACOBIAN_CHUNK - 1, JACOBIAN_CHUNK, len(xi) - 1):
        np.testing.assert_array_equal(jac[k], right_jacobian(xi[k]))
        np.testing.assert_array_equal(inv[k], right_jacobian_inverse(xi[k]))


@pytest.mark.parametrize("shape", [(), (1,), (3, 1, 2)])
def test_inverse_times_jacobian_is_identity(shape: tuple[int, ...]) -> None:
    xi = np.random.default_rng(5).normal(size=(*shape, 7))
    prod = right_jacobian_inverse(xi) @ right_jacobian(xi)
    assert prod.shape == (*shape, 7, 7)
    assert np.abs(prod - np.eye(7)).max() < 64 * EPS


def _curvature_ref(xi: np.ndarray, eta: np.ndarray) -> list:
    """(D J_r(xi)[eta]) eta from the derivative of sum (-ad)^k/(k+1)! (mpmath, 40 digits)."""
    return _curvature_ref_cached(tuple(float(v) for v in xi), tuple(float(v) for v in eta))


@functools.cache
def _curvature_ref_cached(xi: tuple[float, ...], eta: tuple[float, ...]) -> list:

    def minus_ad(v: np.ndarray) -> mp.matrix:
        # -ad_v from the bracket of 4x4 matrices (as _series_mp).
        def hat(a: list) -> mp.matrix:
            u0, u1, u2, w0, w1, w2, lm = a
            return mp.matrix(
                [[lm, -w2, w1, u0], [w2, lm, -w0, u1], [-w1, w0, lm, u2], [0, 0, 0, 0]]
            )

        x = hat([mp.mpf(float(c)) for c in v])
        cols = []
        for k in range(7):
            e = hat([mp.mpf(int(i == k)) for i in range(7)])
            b = x * e - e * x
            cols.append([b[0, 3], b[1, 3], b[2, 3], b[2, 1], b[0, 2], b[1, 0], b[0, 0]])
        return mp.matrix([[-cols[j][i] for j in range(7)] for i in range(7)])

    m, e = minus_ad(xi), minus_ad(eta)
    ev = mp.matrix([mp.mpf(float(c)) for c in eta])
    v, y = m * ev, e * ev
    total = y / 2
    for k in range(1, 200):
        y = m * y + e * v
        v = m * v
        total += y / mp.factorial(k + 2)
    return [total[i] for i in range(7)]


def _split_curvature(xi: np.ndarray, eta: np.ndarray) -> np.ndarray:
    """(D J_r[eta]) eta from the split kernels the "c2" fit uses: the rotation part from
    w' alone, the translation part as L u' + n_0 (L, n_0 from (w', lam') and the body
    velocity's (w, lam) part, J_r(xi) eta, as the fit has it)."""
    c = Curvature(xi[None])
    body = right_jacobian(xi) @ eta
    l_mat, n_0, _ = c.translation_affine(eta[3:7, None], body[3:7, None])
    return np.r_[l_mat[..., 0] @ eta[:3] + n_0[:, 0], c.rotation(eta[3:6, None])[:, 0], 0.0]


def _curvature_errors(xi: np.ndarray, eta: np.ndarray) -> float:
    """Worst error of the whole and the split curvature kernels, relative to
    |eta|^2 (1 + |u|), in units of 2^-52."""
    with mp.workdps(40):
        ref = _curvature_ref(xi, eta)
    scale = float(np.linalg.norm(eta) ** 2 * (1 + np.linalg.norm(xi[:3])))
    worst = 0.0
    for got in (curvature(xi, eta), _split_curvature(xi, eta)):
        err = max(abs(float(g) - float(r)) for g, r in zip(got, ref, strict=True))
        worst = max(worst, err / scale / EPS)
    return worst


@pytest.mark.parametrize("regime", REGIMES)
def test_rotation_jacobian_is_the_derivative(regime: str) -> None:
    """d N_w/d w' (the matrix of the c2 fit's chord iteration) against central differences
    of N_w, exact for the quadratic N_w up to rounding (the rotation kernel itself is held
    to the series in test_curvature_against_series)."""
    rng = np.random.default_rng(200 + REGIMES.index(regime))
    for _ in range(4):
        xi, q, d = _regime(regime, rng), rng.normal(size=3), rng.normal(size=3)
        c = Curvature(xi[None])
        g = c.rotation_jacobian(q[:, None])[..., 0]
        plus, minus = (c.rotation((q + s * d)[:, None])[:, 0] for s in (1, -1))
        scale = max(np.abs(plus).max(), np.abs(minus).max(), np.abs(g).max() * np.abs(d).max())
        assert np.abs((plus - minus) / 2 - g @ d).max() <= 16 * EPS * scale, (regime, xi)


@pytest.mark.parametrize("regime", REGIMES)
def test_curvature_against_series(regime: str) -> None:
    """The generated (D J_r[eta]) eta (second divided differences), whole and split, vs
    the series; error relative to |eta|^2 (1 + |u|) (the term can vanish, e.g. at
    eta = xi)."""
    rng = np.random.default_rng(100 + REGIMES.index(regime))
    worst = 0.0
    for _ in range(4):
        xi, eta = _regime(regime, rng), rng.normal(size=7)
        worst = max(worst, _curvature_errors(xi, eta))
    print(
        f"[{backend.get_backend()}] {regime}: curvature {worst:.2f}",
        "(units of 2^-52 |eta|^2 (1 + |u|))",
    )
    assert worst <= BOUND, (regime, worst)


# ---------------------------------------------------------------------------
# Both sides of every series switch


#: The switch radii the Jacobian kernels use, with the kernels that switch on them.
SWITCHES = {
    "phi": (PHI_SERIES_RADIUS, ("J_r",)),
    "psi": (PSI_SERIES_RADIUS, ("J_r^-1",)),
    "phi_divided": (PHI_DIVIDED_SERIES_RADIUS, ("J_r", "J_r^-1", "curvature")),
    "phi_divided2": (PHI_DIVIDED2_SERIES_RADIUS, ("curvature",)),
    "phi_divided2_low_order": (PHI_DIVIDED2_LOW_ORDER_RADIUS, ("curvature",)),
}
SIDES = {"below": 1 - 1e-9, "above": 1 + 1e-9}
QUANTITIES = ("abs_z", "abs_lam", "theta")


def _switch_point(radius: float, quantity: str, side: str, rng: np.random.Generator) -> np.ndarray:
    """xi whose |z|, |lam| or theta (as the kernels compute them) is radius (1 -+ 1e-9)."""
    r = radius * SIDES[side]
    u = rng.normal(size=3)
    if quantity == "abs_z":
        a = rng.uniform(0.05, np.pi - 0.05)
        theta, lam = r * np.sin(a), r * np.cos(a)
    elif quantity == "abs_lam":
        theta, lam = rng.uniform(0.0, 0.5), r * rng.choice([-1.0, 1.0])
    else:
        theta, lam = r, rng.uniform(-0.5, 0.5)
    xi = np.r_[u, theta * _unit(rng), lam]
    th = float(norm3(*(np.array([c]) for c in xi[3:6]))[0][0])
    got = {"abs_z": abs(complex(-xi[6], -th)), "abs_lam": abs(xi[6]), "theta": th}[quantity]
    assert (got <= radius) == (side == "below"), (quantity, side, got, radius)
    return xi


SWITCH_CASES = [
    (name, quantity, side)
    for name in SWITCHES
    for quantity in QUANTITIES
    for side in SIDES
]  # fmt: skip


@pytest.mark.parametrize(("name", "quantity", "side"), SWITCH_CASES)
def test_series_switches(name: str, quantity: str, side: str) -> None:
    """J_r, J_r^-1 and (D J_r[eta]) eta against the mpmath series on both sides of each
    switch radius (same bounds as the regime tests above)."""
    radius, kernels = SWITCHES[name]
    rng = np.random.default_rng(SWITCH_CASES.index((name, quantity, side)))
    worst = {k: 0.0 for k in kernels}
    for _ in range(3):
        xi = _switch_point(radius, quantity, side, rng)
        if "J_r" in kernels or "J_r^-1" in kernels:
            e, ei, cond = _errors(xi)
            assert e <= BOUND, (name, quantity, side, xi.tolist(), e)
            assert ei <= BOUND * max(1.0, cond), (name, quantity, side, xi.tolist(), ei)
            for k, v in (("J_r", e), ("J_r^-1", ei)):
                if k in worst:
                    worst[k] = max(worst[k], v)
        if "curvature" in kernels:
            err = _curvature_errors(xi, rng.normal(size=7))
            worst["curvature"] = max(worst["curvature"], err)
            assert err <= BOUND, (name, quantity, side, xi.tolist(), err)
    detail = ", ".join(f"{k} {v:.2f}" for k, v in worst.items())
    print(
        f"[{backend.get_backend()}] {name} {quantity} {side} {radius:.6f}: {detail}",
        "(units of 2^-52)",
    )


@pytest.mark.parametrize("fn", [right_jacobian, right_jacobian_inverse, simlie.ad_matrix])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_input_is_refused(fn: object, bad: float) -> None:
    xi = np.zeros((3, 7))
    xi[2, 4] = bad
    with pytest.raises(NonFiniteError, match=r"at batch element \(2,\)"):
        fn(xi)  # type: ignore[operator]


def test_right_jacobian_raises_exactly_where_it_overflows() -> None:
    """J_r's u block is phi(-lam) = (e^-lam - 1) / -lam at theta = 0, u = 0: finite at
    lam = -716 (1.26e308, checked against mpmath), beyond 1.8e308 at -717 (refused, the
    element named; before, NaN was returned silently)."""
    xi = np.zeros((2, 7))
    xi[:, 6] = -716.0
    j = right_jacobian(xi)
    exact = float((mp.exp(mp.mpf(716)) - 1) / 716)
    assert np.isfinite(j).all() and abs(j[0, 0, 0] - exact) <= 4 * EPS * exact
    xi[1, 6] = -717.0
    assert not np.isfinite(float((mp.exp(mp.mpf(717)) - 1) / 717))
    with pytest.raises(ResultOverflowError, match=r"right_jacobian\(xi\) at batch element \(1,\)"):
        right_jacobian(xi)


def _minus_ad_mp(xi: np.ndarray) -> mp.matrix:
    """-ad_xi from the 4x4 bracket (as :func:`_series_mp_cached`)."""

    def hat(v: list) -> mp.matrix:
        u0, u1, u2, w0, w1, w2, lm = v
        return mp.matrix([[lm, -w2, w1, u0], [w2, lm, -w0, u1], [-w1, w0, lm, u2], [0, 0, 0, 0]])

    x = hat([mp.mpf(float(v)) for v in xi])
    cols = []
    for k in range(7):
        e = hat([mp.mpf(int(i == k)) for i in range(7)])
        b = x * e - e * x
        cols.append([b[0, 3], b[1, 3], b[2, 3], b[2, 1], b[0, 2], b[1, 0], b[0, 0]])
    return mp.matrix([[-cols[j][i] for j in range(7)] for i in range(7)])


def _inverse_mp_large_lam(xi: np.ndarray) -> mp.matrix:
    """J_r^-1 = phi(M)^-1, phi(M) the upper right block of expm([[M, I], [0, 0]]) (the
    series needs ~e^|lam| terms); digits for cond(phi(M)) ~ e^|lam| on top of 60."""
    with mp.workdps(int(60 + abs(float(xi[6])) / 2.3)):
        m = _minus_ad_mp(xi)
        big = mp.zeros(14, 14)
        for i in range(7):
            big[i, 7 + i] = 1
            for j in range(7):
                big[i, j] = m[i, j]
        e = mp.expm(big)
        return mp.inverse(mp.matrix([[e[i, 7 + j] for j in range(7)] for i in range(7)]))


_SWITCH = float(simlie._generated.sim3.LARGE_RE_SWITCH)


@pytest.mark.parametrize(
    "lam",
    [
        -float(np.nextafter(_SWITCH, 0)),
        -_SWITCH,
        -float(np.nextafter(_SWITCH, 1e3)),
        -720.0,
        -800.0,
    ],
    ids=["above-switch", "at-switch", "below-switch", "-720", "-800"],
)
def test_right_jacobian_inverse_at_large_negative_lam(kernel_backend: str, lam: float) -> None:
    """Before: ResultOverflowError below lam ~ -709.78 (e^-lam overflows inside the
    kernel's phi divided differences) although J_r^-1 ~ psi(-ad) is representable.  Below
    -LARGE_RE_SWITCH it comes from the overflow-free spectral form (jacobians.py); both
    sides of that switch held to the normwise 4 * 2^-52 against phi(M)^-1 in mpmath."""
    xi = np.array([[0.3, -1.2, 0.7, 0.4, 0.5, -0.6, lam], [1e3, 2.0, -5.0, 2.0, 0.0, 1.0, lam]])
    got = right_jacobian_inverse(xi)
    for k in range(2):
        ref = _inverse_mp_large_lam(xi[k])
        with mp.workdps(50):
            err = mp.mnorm(mp.matrix(got[k].tolist()) - ref, "F") / mp.mnorm(ref, "F")
        assert float(err) <= 4 * EPS, (lam, k, float(err) / EPS)


def test_right_jacobian_inverse_refuses_what_it_cannot_compute() -> None:
    """Where J_r^-1 itself overflows (theta = fl(2 pi), next to the pole of psi(-i theta):
    |psi| ~ 2.6e16, times |u| = 1e300 in the (u, w) block) it is refused, naming the
    element; lam = -800 beside it is computed."""
    xi = np.zeros((3, 7))
    xi[1] = [1e300, 0.0, 0.0, 0.0, 0.0, 2 * np.pi, -800.0]
    xi[2, 6] = -800.0
    assert np.isfinite(right_jacobian_inverse(xi[[0, 2]])).all()
    with pytest.raises(ResultOverflowError, match=r"inverse\(xi\) at batch element \(1,\)"):
        right_jacobian_inverse(xi)


@pytest.mark.parametrize("fn", [right_jacobian, right_jacobian_inverse, simlie.ad_matrix])
def test_empty_batch(fn: object) -> None:
    assert fn(np.zeros((0, 7))).shape == (0, 7, 7)  # type: ignore[operator]
