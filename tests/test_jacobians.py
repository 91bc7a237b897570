"""Generated right Jacobian of exp on sim(3) and its inverse vs a 50-digit reference.

Reference: J_r = sum_k (-ad)^k/(k+1)! with ad from the 4x4 bracket (mpmath, 40 digits,
200 terms), independent of the block formulas of derivations/jacobians.py.  Error:
normwise ||J - J_ref||_F / ||J_ref||_F in units of 2^-52, asserted <= 4 (the inverse: <= 4
times cond(J_ref) where V(-w, 0) approaches its singularity at theta = 2 pi).
"""

from __future__ import annotations

import mpmath as mp
import numpy as np
import pytest

from simlie._generated.sim3_jacobians import PHI_DIVIDED_SERIES_RADIUS
from simlie.interpolate import right_jacobian, right_jacobian_inverse

EPS = 2.0**-52
BOUND = 4.0


def _series_mp(xi: np.ndarray) -> mp.matrix:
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


def _errors(xi: np.ndarray) -> tuple[float, float, float]:
    with mp.workdps(40):
        ref = _series_mp(xi)
        refi = mp.inverse(ref)
        j = mp.matrix(right_jacobian(xi).tolist())
        ji = mp.matrix(right_jacobian_inverse(xi).tolist())
        e = mp.mnorm(j - ref, "F") / mp.mnorm(ref, "F")
        ei = mp.mnorm(ji - refi, "F") / mp.mnorm(refi, "F")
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
    print(f"{regime}: J_r {worst[0]:.2f}, J_r^-1 {worst[1]:.2f} (units of 2^-52)")


@pytest.mark.parametrize("shape", [(), (1,), (3, 1, 2)])
def test_inverse_times_jacobian_is_identity(shape: tuple[int, ...]) -> None:
    xi = np.random.default_rng(5).normal(size=(*shape, 7))
    prod = right_jacobian_inverse(xi) @ right_jacobian(xi)
    assert prod.shape == (*shape, 7, 7)
    assert np.abs(prod - np.eye(7)).max() < 64 * EPS


def _curvature_ref(xi: np.ndarray, eta: np.ndarray) -> list:
    """(D J_r(xi)[eta]) eta from the derivative of sum (-ad)^k/(k+1)! (mpmath, 40 digits)."""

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


@pytest.mark.parametrize("regime", REGIMES)
def test_curvature_against_series(regime: str) -> None:
    """The generated (D J_r[eta]) eta (second divided differences) vs the series; error
    relative to |D J_r| |eta|^2 (the term can vanish, e.g. at eta = xi)."""
    from simlie.interpolate import _curvature

    rng = np.random.default_rng(100 + REGIMES.index(regime))
    worst = 0.0
    for _ in range(4):
        xi, eta = _regime(regime, rng), rng.normal(size=7)
        with mp.workdps(40):
            ref = _curvature_ref(xi, eta)
        got = _curvature(xi, eta)
        scale = float(np.linalg.norm(eta) ** 2 * (1 + np.linalg.norm(xi[:3])))
        err = max(abs(float(g) - float(r)) for g, r in zip(got, ref, strict=True)) / scale
        worst = max(worst, err / EPS)
    print(f"{regime}: curvature {worst:.2f} (units of 2^-52 |eta|^2 (1 + |u|))")
    assert worst <= 64, (regime, worst)
