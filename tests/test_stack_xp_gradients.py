"""Autodiff gradients of simlie.xp.exp and simlie.xp.log (PyTorch, JAX eager and jit)
against the derivative computed independently in 50-digit mpmath.

References (no simlie code involved):

* exp: ``L_k = d/dt expm(hat(xi + t e_k))``, the upper-right block of
  ``expm([[X, E_k], [0, X]])`` (the Frechet derivative of the matrix exponential);
* the right Jacobian ``J_r = [vee(exp(X)^-1 L_k)]_k`` from those, and log's derivative
  along ``dA = A hat(e_k)``, which is ``J_r(xi)^-1 e_k`` (log o exp = id).

Bounds, with eps = 2^-52:

* exp: ``||G - L||_F <= sqrt(3) (12 + 4 theta) eps ||A||_F ||J_r||_F``.  The gradient is
  ``A hat(J_r eta)``: A within (4 + 2 theta) eps (tests/test_stack_xp.py), J_r within 4 eps
  (tests/test_jacobians.py) plus the angle's rounding (2 theta eps, as for A), the 4x4
  product within 4 eps, and ``||hat(v)||_F <= sqrt(3) ||v||``.
* log: ``||Jhat - J_r^-1||_F <= (16 + 2 theta) eps cond ||J_r^-1||_F`` with cond =
  ``||J_r||_F ||J_r^-1||_F / 7``: J_r^-1 within 4 eps cond (tests/test_jacobians.py), the
  log's own error (8 eps of ||xi||, entering J_r^-1 through cond), the body-frame
  motion ``R^T dM / s`` within 4 eps, and the angle's rounding.

Regimes: those of the exp/log tests (theta = 0, lam = 0, both, tiny, both sides of the
phi and psi series switches, near pi, large |lam|) and both sides of the divided
differences' switches the Jacobian kernels add.  Beyond their range: lam < -716, where
J_r itself overflows float64 (the gradient of exp there is not finite; docs/xp.rst).
"""

from __future__ import annotations

import functools
import math
from typing import Any

import mpmath as mp
import numpy as np
import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from reference import DPS, EPS, record_ratio, to_mp
from strategies import hat_np, sim3_tangent
from xp_namespaces import jax_namespace

import simlie.xp
from simlie._generated import xp_sim3
from tests.stacks import require

HYPOTHESIS_REGIMES = (
    "generic",
    "tiny",
    "phi_below",
    "phi_above",
    "psi_below",
    "psi_above",
    "near_pi",
    "large_lam",
)
FIXED_REGIMES = (
    "theta0",
    "lam0",
    "zero",
    "divided_below",
    "divided_above",
    "divided2_below",
    "divided2_above",
)
TARGETS = ("torch", "jax", "jax-jit")


def _hat_mp(v: list) -> mp.matrix:
    u0, u1, u2, w0, w1, w2, lm = v
    return mp.matrix([[lm, -w2, w1, u0], [w2, lm, -w0, u1], [-w1, w0, lm, u2], [0, 0, 0, 0]])


def _vee_mp(m: mp.matrix) -> list:
    return [m[0, 3], m[1, 3], m[2, 3], m[2, 1], m[0, 2], m[1, 0], (m[0, 0] + m[1, 1] + m[2, 2]) / 3]


def frechet_mp(xi: np.ndarray) -> tuple[mp.matrix, list[mp.matrix], mp.matrix, mp.matrix]:
    """(expm(X), [L_k], J_r, J_r^-1) at 50+ digits, X = hat(xi) (digits added for the
    condition of J_r, which grows like e^|lam|)."""
    digits = DPS + 10 + int(abs(float(xi[6])) / 2.3) + int(math.log10(1 + np.abs(xi).max()))
    with mp.workdps(digits):
        x = _hat_mp([mp.mpf(float(v)) for v in xi])
        derivs = []
        for k in range(7):
            e = _hat_mp([mp.mpf(int(i == k)) for i in range(7)])
            big = mp.zeros(8, 8)
            for i in range(4):
                for j in range(4):
                    big[i, j] = big[4 + i, 4 + j] = x[i, j]
                    big[i, 4 + j] = e[i, j]
            full = mp.expm(big)
            derivs.append(mp.matrix([[full[i, 4 + j] for j in range(4)] for i in range(4)]))
        a = mp.matrix([[full[i, j] for j in range(4)] for i in range(4)])
        ainv = mp.inverse(a)
        cols = [_vee_mp(ainv * d) for d in derivs]
        jr = mp.matrix([[cols[k][i] for k in range(7)] for i in range(7)])
        return a, derivs, jr, mp.inverse(jr)


def _fixed(regime: str, rng: np.random.Generator) -> np.ndarray:
    u = rng.normal(size=3)
    n = rng.normal(size=3)
    n /= np.linalg.norm(n)
    if regime == "theta0":
        return np.r_[u, 0.0, 0.0, 0.0, rng.normal()]
    if regime == "lam0":
        return np.r_[u, rng.uniform(0.1, 3.0) * n, 0.0]
    if regime == "zero":
        return np.r_[u, 0.0, 0.0, 0.0, 0.0]
    name, side = regime.rsplit("_", 1)
    radius = xp_sim3.FLOAT64[
        "PHI_DIVIDED_SERIES_RADIUS" if name == "divided" else "PHI_DIVIDED2_SERIES_RADIUS"
    ]
    # The divided differences of the J_r kernels take -lam -+ i theta and -+ i theta:
    # |lam + i theta| on either side of the radius.
    f = 1 - 1e-7 if side == "below" else 1 + 1e-7
    a = rng.uniform(0, math.pi / 2)
    return np.r_[u, radius * f * math.sin(a) * n, radius * f * math.cos(a)]


@functools.cache
def _jax_jacobian(which: str, jit: bool) -> Any:
    """jax.jacrev of simlie.xp.exp or log, jitted once (not per call) if ``jit``."""
    import jax

    fn = jax.jacrev(simlie.xp.exp if which == "exp" else simlie.xp.log)
    return jax.jit(fn) if jit else fn


def _exp_jacobian(target: str, xi: np.ndarray) -> np.ndarray:
    """d exp(xi) / d xi by the target's autodiff, (4, 4, 7)."""
    if target == "torch":
        torch = require("torch")
        t = torch.asarray(xi)
        jac = torch.autograd.functional.jacobian(simlie.xp.exp, t)
        return np.asarray(jac.detach().numpy())
    jax_namespace()
    import jax.numpy as jnp

    return np.asarray(_jax_jacobian("exp", target == "jax-jit")(jnp.asarray(xi)))


def _log_jacobian(target: str, a: np.ndarray) -> np.ndarray:
    """d log(A) / d A by the target's autodiff, (7, 4, 4)."""
    if target == "torch":
        torch = require("torch")
        jac = torch.autograd.functional.jacobian(simlie.xp.log, torch.asarray(a))
        return np.asarray(jac.detach().numpy())
    jax_namespace()
    import jax.numpy as jnp

    return np.asarray(_jax_jacobian("log", target == "jax-jit")(jnp.asarray(a)))


@functools.cache
def _frechet_cached(
    xi: tuple[float, ...],
) -> tuple[mp.matrix, list[mp.matrix], mp.matrix, mp.matrix]:
    return frechet_mp(np.array(xi))


def exp_gradient_error(target: str, xi: np.ndarray) -> float:
    """||G - L||_F / (||A||_F ||J_r||_F), in units of the bound."""
    g = _exp_jacobian(target, xi)
    assert np.isfinite(g).all(), (target, xi.tolist())
    a, derivs, jr, _ = _frechet_cached(tuple(float(v) for v in xi))
    with mp.workdps(DPS):
        diff = mp.sqrt(
            mp.fsum(
                (mp.mpf(float(g[i, j, k])) - derivs[k][i, j]) ** 2
                for i in range(4)
                for j in range(4)
                for k in range(7)
            )
        )
        scale = mp.mnorm(a, "F") * mp.mnorm(jr, "F")
        theta = float(np.linalg.norm(xi[3:6]))
        bound = math.sqrt(3) * (12 + 4 * theta) * EPS
        return float(diff / scale) / bound


def log_gradient_error(target: str, xi: np.ndarray) -> float:
    """||Jhat - J_r^-1||_F / ||J_r^-1||_F over the bound, A = the float exp(xi)."""
    a_float = np.asarray(simlie.exp(hat_np(xi)))
    jl = _log_jacobian(target, a_float)
    assert np.isfinite(jl).all(), (target, xi.tolist())
    directions = [a_float @ hat_np(np.eye(7)[k]) for k in range(7)]
    jhat = np.stack([np.einsum("kij,ij->k", jl, d) for d in directions], axis=-1)
    _, _, jr, jinv = _frechet_cached(tuple(float(v) for v in xi))
    with mp.workdps(DPS):
        diff = mp.mnorm(to_mp(jhat) - jinv, "F")
        cond = mp.mnorm(jr, "F") * mp.mnorm(jinv, "F") / 7
        theta = float(np.linalg.norm(xi[3:6]))
        bound = (16 + 2 * theta) * EPS * cond
        return float(diff / mp.mnorm(jinv, "F") / bound)


def _in_range(xi: np.ndarray) -> bool:
    """Within simlie.xp's gradient range: lam >= -709 (J_r, J_r^-1 finite), and the
    principal log (theta < pi) for the log round trip."""
    return float(xi[6]) >= -709.0 and float(xi[6]) <= 709.0


@pytest.mark.parametrize("target", TARGETS)
@pytest.mark.parametrize("regime", HYPOTHESIS_REGIMES)
@settings(max_examples=4)
@given(data=st.data())
def test_exp_gradient(target: str, regime: str, data: st.DataObject) -> None:
    xi = data.draw(sim3_tangent(regime, shape=(), max_theta=50.0), label="xi")
    assume(_in_range(xi))
    ratio = exp_gradient_error(target, xi)
    record_ratio(f"xp d exp ({target})", regime, ratio * 1.0, 1.0)
    assert ratio <= 1.0, (target, regime, ratio, xi.tolist())


@pytest.mark.parametrize("target", TARGETS)
@pytest.mark.parametrize("regime", FIXED_REGIMES)
def test_exp_gradient_fixed(target: str, regime: str) -> None:
    rng = np.random.default_rng(FIXED_REGIMES.index(regime))
    for _ in range(3):
        xi = _fixed(regime, rng)
        ratio = exp_gradient_error(target, xi)
        record_ratio(f"xp d exp ({target})", regime, ratio, 1.0)
        assert ratio <= 1.0, (target, regime, ratio, xi.tolist())


@pytest.mark.parametrize("target", TARGETS)
@pytest.mark.parametrize("regime", HYPOTHESIS_REGIMES)
@settings(max_examples=4)
@given(data=st.data())
def test_log_gradient(target: str, regime: str, data: st.DataObject) -> None:
    cap = math.pi if regime == "near_pi" else 3.0  # near_pi draws below its cap only
    xi = data.draw(sim3_tangent(regime, shape=(), max_theta=cap), label="xi")
    theta = float(np.linalg.norm(xi[3:6]))
    assume(_in_range(xi) and theta < math.pi - 1e-6)
    ratio = log_gradient_error(target, xi)
    record_ratio(f"xp d log ({target})", regime, ratio, 1.0)
    assert ratio <= 1.0, (target, regime, ratio, xi.tolist())


@pytest.mark.parametrize("target", TARGETS)
@pytest.mark.parametrize("regime", FIXED_REGIMES)
def test_log_gradient_fixed(target: str, regime: str) -> None:
    rng = np.random.default_rng(100 + FIXED_REGIMES.index(regime))
    for _ in range(3):
        xi = _fixed(regime, rng)
        ratio = log_gradient_error(target, xi)
        record_ratio(f"xp d log ({target})", regime, ratio, 1.0)
        assert ratio <= 1.0, (target, regime, ratio, xi.tolist())


def test_a_wrong_jacobian_fails(monkeypatch: pytest.MonkeyPatch) -> None:
    """The checks can fail: with J_r replaced by the identity (the first-order gradient
    of many libraries) the exp check fails at a generic point, and with J_r^-1 transposed
    the log check does."""
    require("torch")
    from simlie import _xp_core as core

    xi = np.array([0.3, -0.7, 1.1, 0.5, -1.3, 2.2, 0.4])
    real = core.jacobian

    def identity(xp, x, inverse):  # type: ignore[no-untyped-def]
        return xp.eye(7, dtype=x.dtype) + 0 * real(xp, x, inverse)

    monkeypatch.setattr(core, "jacobian", identity)
    assert exp_gradient_error("torch", xi) > 1.0
    monkeypatch.setattr(
        core, "jacobian", lambda xp, x, inverse: xp.matrix_transpose(real(xp, x, inverse))
    )
    assert log_gradient_error("torch", xi) > 1.0


def test_gradients_are_finite_at_the_singular_points() -> None:
    """theta = 0, lam = 0, u = 0 together, and the half-turn: finite gradients."""
    torch = require("torch")
    points = np.zeros((3, 7))
    points[1, 3:6] = [0.0, 0.0, math.pi - 1e-12]
    points[2, 6] = 700.0
    t = torch.asarray(points, requires_grad=True)
    simlie.xp.exp(t).sum().backward()
    assert torch.isfinite(t.grad).all()
    a = torch.asarray(np.asarray(simlie.exp(hat_np(points))), requires_grad=True)
    simlie.xp.log(a).sum().backward()
    assert torch.isfinite(a.grad).all()


def test_docs_examples() -> None:
    """The PyTorch and JAX gradient steps of docs/xp.rst, run as a doctest."""
    import doctest
    from pathlib import Path

    require("torch")
    require("jax")
    path = Path(__file__).resolve().parent.parent / "docs" / "xp.rst"
    test = doctest.DocTestParser().get_doctest(path.read_text(), {}, "xp.rst", str(path), 0)
    assert len(test.examples) > 10
    runner = doctest.DocTestRunner(optionflags=doctest.ELLIPSIS)
    runner.run(test)
    assert runner.failures == 0, f"{runner.failures} failing examples in docs/xp.rst"
