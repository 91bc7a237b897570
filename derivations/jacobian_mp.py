"""mpmath references for the Jacobian checks: -ad, the defining series, the kernels run
in mpmath with their scalar functions from their definitions."""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import mpmath as mp
import sympy as sp

from derivations.codegen.ir import Branch, Kernel
from derivations.common import phi_mp, psi_mp
from derivations.curvature import curvature_kernels
from derivations.divided import divided_mp
from derivations.divided2 import divided2_mp


def _mp_impl() -> dict[Any, Any]:
    return {
        "phi": phi_mp,
        "psi": psi_mp,
        "g_phi": lambda v: mp.mpf(1) / 2 if v == 0 else (phi_mp(v) - 1) / v,
        "phi_divided": divided_mp,
        "phi_divided2": divided2_mp,
        "phi_confluent": lambda v: divided_mp(v, v),
        "phi_confluent2": lambda v: divided2_mp(v, v, v),
        "phi_confluent2_wide": lambda v: divided2_mp(v, v, v),
        "phi_divided2_wide": divided2_mp,
        "hypot": mp.hypot,
        "quotient": lambda a, b: a / b,
        "re": mp.re,
        "im": mp.im,
    }


def _compiled_mp(kernel: Kernel) -> Callable[..., list[Any]]:
    """The kernel as one mpmath function, lambdified once: its steps become the
    assignments of the function's body in order (a branch a conditional expression, so
    the side not taken is not evaluated)."""
    key = id(kernel)
    if key not in _COMPILED:
        body: list[tuple[sp.Symbol, sp.Expr]] = []
        for step in kernel.steps:
            if isinstance(step, Branch):
                for target, yes, no in zip(
                    step.targets, step.then_exprs, step.else_exprs, strict=True
                ):
                    body.append((target, sp.Piecewise((yes, step.cond), (no, True))))
            else:
                body.append((step[0], step[1]))
        fn = sp.lambdify(
            list(kernel.inputs),
            list(kernel.outputs),
            modules=[_mp_impl(), "mpmath"],
            cse=lambda exprs: (body, list(exprs)),
        )
        _COMPILED[key] = (kernel, fn)  # the kernel kept alive, so ids stay unique
    return _COMPILED[key][1]


_COMPILED: dict[int, tuple[Kernel, Callable[..., list[Any]]]] = {}


def evaluate_mp(kernel: Kernel, args: list[Any]) -> list[Any]:
    """Run a kernel in mpmath arithmetic, scalar functions from their definitions."""
    return list(_compiled_mp(kernel)(*args))


def ad_mp(xi: list[Any]) -> mp.matrix:
    """-ad_xi from the bracket of 4x4 matrices (independent of the block formulas)."""

    def hat(v: list[Any]) -> mp.matrix:
        u0, u1, u2, w0, w1, w2, lm = v
        return mp.matrix([[lm, -w2, w1, u0], [w2, lm, -w0, u1], [-w1, w0, lm, u2], [0, 0, 0, 0]])

    def vee(a: mp.matrix) -> list[Any]:
        return [a[0, 3], a[1, 3], a[2, 3], a[2, 1], a[0, 2], a[1, 0], a[0, 0]]

    x = hat(xi)
    cols = []
    for k in range(7):
        e = hat([mp.mpf(int(i == k)) for i in range(7)])
        cols.append(vee(x * e - e * x))
    return mp.matrix([[-cols[j][i] for j in range(7)] for i in range(7)])


def series_jacobian_mp(xi: list[Any], terms: int = 120) -> mp.matrix:
    """sum_k (-ad)^k/(k+1)! by its definition (mpmath)."""
    m = ad_mp(xi)
    term, total = mp.eye(7), mp.eye(7)
    for k in range(1, terms):
        term = term * m / (k + 1)
        total += term
    return total


def series_curvature_mp(xi: list[Any], eta: list[Any], terms: int = 150) -> list[Any]:
    """(D J_r(xi)[eta]) eta = sum_k y_k/(k+1)!, y_1 = E eta, y_{k+1} = M y_k + E M^k eta
    (M = -ad_xi, E = -ad_eta; the derivative of the defining series, mpmath)."""
    m, e = ad_mp(xi), ad_mp(eta)
    eta_v = mp.matrix(eta)
    v = m * eta_v
    y = e * eta_v
    total = y / 2
    for k in range(1, terms):
        y = m * y + e * v
        v = m * v
        total += y / mp.factorial(k + 2)
    return [total[i] for i in range(7)]


CURVATURE_ETA = (0.2, -0.5, 0.1, 0.7, 0.3, -0.4, 0.25)


def curvature_coefficients_mp(
    xi: list[Any], kc: Kernel | None = None
) -> tuple[mp.mpf, dict[Any, Any]]:
    """theta and a coefficient kernel's outputs by symbol, in mpmath (default: the
    contraction's)."""
    kc = kc or curvature_kernels()[0]
    th = mp.sqrt(xi[3] ** 2 + xi[4] ** 2 + xi[5] ** 2)
    values = [mp.re(c) for c in evaluate_mp(kc, [th, xi[6]])]
    return th, dict(zip(kc.outputs, values, strict=True))


def run_curvature_mp(
    kernel: Kernel, before: list[Any], coefs: dict[Any, Any], after: list[Any]
) -> list[Any]:
    """kernel(*before, *the coefficients it takes, *after) in mpmath (real parts)."""
    taken = [coefs[q] for q in kernel.inputs if q in coefs]
    return [mp.re(v) for v in evaluate_mp(kernel, [*before, *taken, *after])]


def curvature_mp(
    xi: list[Any], eta: list[Any], kernels: tuple[Kernel, ...] | None = None
) -> list[Any]:
    """The generated pair of kernels (coefficients, contraction; default: the first two of
    curvature_kernels()), run in mpmath."""
    kc, kn = (kernels or curvature_kernels())[:2]
    th, coefs = curvature_coefficients_mp(xi, kc)
    return run_curvature_mp(kn, [*xi[:6], th], coefs, eta)
