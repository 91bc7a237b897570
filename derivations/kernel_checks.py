"""Checks of the SIM(3) kernels of :mod:`derivations.kernels`: they compute what the paper defines.

* the V and V^-1 kernels, with their phi / psi values replaced by the derived coordinates,
  are (20) and its inverse (symbolic, |n| = 1);
* the first-order corrections of phi_reduced and psi_reduced are the derivatives of the
  closed forms (symbolic);
* the exp kernel, run in 50-digit arithmetic (:func:`evaluate`), equals the matrix
  exponential of the 4x4 algebra element, and the log kernel inverts it.

The report also carries the angle reduction's checks (:mod:`derivations.angle_reduction`),
which the kernels' reduced angle rho + rho_lo relies on.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import mpmath as mp
import sympy as sp
from sympy.codegen.cfunctions import expm1

from derivations import angle_reduction, kernel_series, kernels, theorem43
from derivations._report import Check
from derivations.codegen.ir import Branch, Kernel, quotient
from derivations.common import hat3, real_symbols, tex

#: Points (u, omega, lam) of the exp check; the last has theta = 17 (reduced, k = 3).
EXP_POINTS = (
    (0.3, -0.7, 1.1, 0.5, -1.3, 2.2, 0.4),
    (1, 2, 3, 0, 0, 0, 0),
    (1, 2, 3, 2.9, 1, -3, -2),
    (1, 2, 3, 12.5, -9, 7, 0.3),
)
#: Points (u, omega, lam) of the log check (theta < pi).
LOG_POINTS = ((0.3, -0.7, 1.1, 0.5, -1.3, 2.2, 0.4), (1, -2, 0.5, 0.1, 0.2, -0.3, -1.5))
#: What the 50-digit runs must reproduce: 40 digits.
TOLERANCE = mp.mpf(10) ** -40


def _mp_functions() -> dict[str, Callable[..., Any]]:
    """The kernels' functions at the working precision, phi and psi from their definitions."""
    return {
        "phi": lambda x: mp.mpf(1) if x == 0 else mp.expm1(x) / x,
        "psi": lambda x: mp.mpf(1) if x == 0 else x / mp.expm1(x),
        "phi_reduced": lambda x, xr: mp.mpf(1) if x == 0 else mp.expm1(xr) / x,
        "psi_reduced": lambda x, xr: mp.mpf(1) if x == 0 else x / mp.expm1(xr),
        # The low parts are 0 in these checks (the inputs are exact): no correction.
        "dphi_reduced": lambda x, _f, r_lo, t_lo: r_lo + t_lo,
        "dpsi_reduced": lambda x, _f, r_lo, t_lo: r_lo + t_lo,
        "hypot": mp.hypot,
        "quotient": lambda a, b: a / b,
        "re": mp.re,
        "im": mp.im,
    }


def evaluate(kernel: Kernel, values: dict[sp.Symbol, Any]) -> list[Any]:
    """Run a kernel in mpmath arithmetic (the caller sets the precision).

    Parameters
    ----------
    kernel : Kernel
        Its phi, psi and reduced forms are taken from their definitions.
    values : dict
        Input symbol -> mpmath number, for every input of the kernel.

    Returns
    -------
    list
        The kernel's outputs, in order.
    """
    env: dict[sp.Basic, Any] = dict(values)
    env.update({sp.Symbol(name): mp.mpf(v) for name, v in kernel.constants.items()})
    impl = _mp_functions()

    def ev(expr: sp.Expr) -> Any:
        f = sp.lambdify(list(env), expr, modules=[impl, "mpmath"])
        return f(*env.values())

    for step in kernel.steps:
        if isinstance(step, Branch):
            side = step.then_exprs if ev(step.cond) else step.else_exprs
            for target, expr in zip(step.targets, side, strict=True):
                env[target] = ev(expr)
        else:
            env[step[0]] = ev(step[1])
    return [ev(out) for out in kernel.outputs]


def _algebra_matrix(u: list[Any], w: list[Any], lm: Any) -> Any:
    """The 4x4 matrix hat(u, omega, lam) in mpmath."""
    return mp.matrix(
        [
            [lm, -w[2], w[1], u[0]],
            [w[2], lm, -w[0], u[1]],
            [-w[1], w[0], lm, u[2]],
            [0, 0, 0, 0],
        ]
    )


def _exp_deviation(vals: tuple[float, ...]) -> Any:
    """max |exp kernel - expm| at one point (u, omega, lam), at the working precision."""
    kernel = kernels.exp_kernel()
    u0, u1, u2, w0, w1, w2, lm = (mp.mpf(v) for v in vals)
    ref = mp.expm(_algebra_matrix([u0, u1, u2], [w0, w1, w2], lm))
    th = mp.sqrt(w0**2 + w1**2 + w2**2)
    rho = th - 2 * mp.pi * mp.nint(th / (2 * mp.pi))
    args = (u0, u1, u2, w0, w1, w2, th, mp.mpf(0), rho, mp.mpf(0), lm)
    got = evaluate(kernel, dict(zip(kernel.inputs, args, strict=True)))
    want = [ref[i, j] for i in range(3) for j in range(3)] + [ref[i, 3] for i in range(3)]
    return max(abs(g - h) for g, h in zip(got, want, strict=True))


def check_exp_against_expm() -> tuple[str, Any]:
    """exp kernel == 50-digit matrix exponential of the 4x4 algebra element."""
    with mp.workdps(50):
        worst = max([mp.mpf(0), *(_exp_deviation(vals) for vals in EXP_POINTS)])
    assert worst < TOLERANCE, worst
    return f"max deviation from 50-digit expm {mp.nstr(worst, 3)}", worst


def _log_deviation(vals: tuple[float, ...]) -> Any:
    """max |log kernel(exp(x)) - x| at one point x = (u, omega, lam), theta < pi."""
    u = [mp.mpf(v) for v in vals[:3]]
    w = [mp.mpf(v) for v in vals[3:6]]
    lm = mp.mpf(vals[6])
    th = mp.sqrt(sum(x**2 for x in w))
    q = [mp.cos(th / 2)] + [mp.sin(th / 2) * x / th for x in w]
    e = mp.expm(_algebra_matrix(u, w, lm))
    kernel = kernels.log_kernel()
    args = [*q, lm, 0, e[0, 3], e[1, 3], e[2, 3]]
    got = evaluate(kernel, dict(zip(kernel.inputs, args, strict=True)))
    return max(abs(g - h) for g, h in zip(got, [*u, *w, lm], strict=True))


def check_log_inverts_exp() -> tuple[str, Any]:
    """log kernel applied to exp's output returns the input (theta < pi)."""
    with mp.workdps(50):
        worst = max([mp.mpf(0), *(_log_deviation(vals) for vals in LOG_POINTS)])
    assert worst < TOLERANCE, worst
    return f"max deviation {mp.nstr(worst, 3)}", worst


def _kernel_by_name(name: str) -> Kernel:
    return next(k for k in kernels.all_kernels() if k.name == name)


def check_spectral_v() -> tuple[str, sp.Matrix]:
    """The V and V^-1 kernels' outputs, with their phi / psi values replaced by the
    derived coordinates (:func:`derivations.theorem43.spectral_v_parts`,
    :func:`derivations.v_inverse.spectral_inverse_parts`), are (20) and its inverse."""
    from derivations.theorem43 import paper_v_coefficients, spectral_v_parts, v_from_coefficients
    from derivations.v_inverse import spectral_inverse_parts, v_inverse_coefficients

    th = sp.Symbol("theta", positive=True)
    n = real_symbols("n0:3")
    residuals = []
    for name, fn, parts, coefs in (
        ("v", kernels.phi, spectral_v_parts(), paper_v_coefficients()),
        ("v_inv", kernels.psi, spectral_inverse_parts(), v_inverse_coefficients()),
    ):
        values = dict(zip(sp.symbols(f"{name}_axis {name}_re {name}_im"), parts, strict=True))
        # all_kernels()' V kernels, built without deriving the series branches.
        kernel = kernels.v_kernel(name, fn, "")
        got = sp.Matrix(3, 3, [out.xreplace(values) for out in kernel.outputs])
        want = v_from_coefficients(coefs, th * hat3(n))
        residual = (got - want).applyfunc(lambda x: theorem43.reduced(x, n))
        assert residual == sp.zeros(3, 3), (name, residual)
        residuals.append(residual)
    return "the V and V^-1 kernels equal (20) and its inverse (symbolic, |n| = 1)", residuals[0]


def check_corrections() -> str:
    """The first-order corrections of phi_reduced and psi_reduced (the else sides of
    dphi_reduced, dpsi_reduced) are the derivative of the closed form:
    f(z + i eps theta_lo, zr + i eps rho_lo) = f + i eps * correction + O(eps^2)."""
    zz, zr, fv, eps = sp.symbols("z zr f_z epsilon")
    r_lo, t_lo = sp.Symbol("rho_lo"), sp.Symbol("theta_lo")
    for inverse in (False, True):
        closed = (kernel_series.psi_closed if inverse else kernel_series.phi_closed)(zz, zr)
        moved = closed.subs({zz: zz + sp.I * eps * t_lo, zr: zr + sp.I * eps * r_lo})
        slope = sp.diff(moved, eps).subs(eps, 0) / sp.I
        # e^zr - 1 in terms of f = f(z, zr): z f (phi) or z / f (psi).
        em1 = zz / fv if inverse else zz * fv
        slope = slope.subs({sp.exp(zr): 1 + em1, expm1(zr): em1})
        # What the correction kernels put on the branch's closed side.
        correction = kernels.psi_correction if inverse else kernels.phi_correction
        typed = correction(zz, fv, r_lo, t_lo).replace(
            lambda e: isinstance(e, quotient), lambda e: e.args[0] / e.args[1]
        )
        # Rational in z, f, rho_lo, theta_lo once e^zr is eliminated: cancel decides.
        assert sp.cancel(slope - typed) == 0, (inverse, slope, typed)
    return "dphi_reduced, dpsi_reduced: the closed forms' first-order terms (symbolic)"


# --- the report's records -----------------------------------------------------------------


def _steps_tex(kernel: Kernel, names: tuple[str, ...]) -> str:
    """Some assignments of a kernel, as equations."""
    found = {str(s[0]): s[1] for s in kernel.steps if not isinstance(s, Branch)}
    return r",\quad ".join(tex(sp.Eq(sp.Symbol(n), found[n])) for n in names)


def _spectral_statement(fn: sp.Function) -> sp.Expr:
    """f(lam) n n^T + Re f(z) (I - n n^T) + Im f(z) hat(n), for the report."""
    n_col, n_row, eye, nhat = sp.symbols(r"n n^T I \hat{n}", commutative=False)
    lm, zz = sp.Symbol("lambda"), sp.Symbol("z")
    return theorem43.spectral_form(fn(lm), sp.re(fn(zz)), sp.im(fn(zz)), n_col * n_row, eye, nhat)


def _deviation_tex(worst: Any, got: sp.Expr, want: sp.Expr) -> str:
    f = sp.Function(r"\max")
    return tex(sp.Eq(f(sp.Abs(got - want)), sp.Float(worst, 3), evaluate=False))


def _spectral_v_record() -> Check:
    spectral, residual = check_spectral_v()
    vs, om_s, eye = sp.Symbol("V"), sp.Symbol(r"\Omega"), sp.Symbol("I")
    abc = sp.symbols("a b c")
    return Check(
        "kernel-spectral-v",
        "the V and V^-1 kernels == (20) and its inverse",
        "derived",
        spectral,
        latex={
            "spectral V (theorem43.spectral_form, the kernels)": tex(
                sp.Eq(vs, _spectral_statement(kernels.phi))
            ),
            "paper (20)": tex(sp.Eq(vs, abc[0] * eye + abc[1] * om_s + abc[2] * om_s**2)),
            "difference, |n| = 1, simplified": tex(
                sp.Eq(sp.Symbol("V_spectral") - sp.Symbol("V_20"), residual, evaluate=False)
            ),
        },
    )


def _corrections_record() -> Check:
    corrections = check_corrections()
    return Check(
        "kernel-corrections",
        "first-order corrections of phi_reduced, psi_reduced == their derivatives",
        "derived",
        corrections,
        latex={
            kernel.name: tex(
                sp.Eq(sp.Symbol("f_{lo}"), kernel.steps[0].else_exprs[0], evaluate=False)
            )
            for kernel in map(_kernel_by_name, ("dphi_reduced", "dpsi_reduced"))
            if isinstance(kernel.steps[0], Branch)
        },
    )


def _exp_record() -> Check:
    exp_detail, exp_worst = check_exp_against_expm()
    ek = kernels.exp_kernel()
    rot = sp.Matrix(3, 3, ek.outputs[:9])
    scaled_rotation = sp.exp(sp.Symbol("lambda")) * sp.Symbol("R", commutative=False)
    v_u = sp.Symbol("V", commutative=False) * sp.Symbol("u", commutative=False)
    expm_b = sp.Function(r"\operatorname{expm}")(sp.Symbol("B"))
    return Check(
        "kernel-exp",
        "exp kernel == expm",
        "derived",
        exp_detail,
        latex={
            "e^lam R (kernel outputs a00..a22)": tex(sp.Eq(scaled_rotation, rot, evaluate=False)),
            "V u (kernel outputs t0..t2)": tex(
                sp.Eq(v_u, sp.Matrix(ek.outputs[9:]), evaluate=False)
            ),
            "with": _steps_tex(ek, ("vers_t", "phi_z", "phi_re", "phi_im")),
            "measured against the 50-digit expm, 4 points": _deviation_tex(
                exp_worst, sp.Symbol("E"), expm_b
            ),
        },
    )


def _log_record() -> Check:
    log_detail, log_worst = check_log_inverts_exp()
    lk = kernels.log_kernel()
    return Check(
        "kernel-log",
        "log kernel inverts exp",
        "derived",
        log_detail,
        latex={
            "u = V^-1 w (kernel outputs u0..u2)": tex(
                sp.Eq(sp.Symbol("u"), sp.Matrix(lk.outputs[:3]), evaluate=False)
            ),
            "with": _steps_tex(lk, ("theta", "psi_axis0", "psi_z0")),
            "measured, log of exp, 2 points": _deviation_tex(
                log_worst, sp.log(sp.exp(sp.Symbol("x"))), sp.Symbol("x")
            ),
        },
    )


def checks() -> list[Check]:
    """The generated kernels compute what the paper's formulas define (and the angle
    reduction's constants and switch point, :mod:`derivations.angle_reduction`)."""
    # The angle reduction the kernels rely on (rho, rho_lo) is derived beside them.
    return [
        *angle_reduction.checks(),
        _spectral_v_record(),
        _corrections_record(),
        _exp_record(),
        _log_record(),
    ]
