"""The SIM(3) kernels that the generator turns into NumPy code.

A kernel is a straight-line program over arrays of one batch shape: assignments, and
branches whose two sides are evaluated only on the elements where they apply (no NaN or
overflow from a discarded side).  The expressions come from the derivations:

* Rodrigues (15) in unit-axis form, R = cos(theta) I + (1 - cos theta) n n^T + sin(theta) [n],
  with 1 - cos(theta) = 2 sin^2(theta/2) (no cancellation at small theta);
* V of Theorem 4.3 in its spectral form,
  V = phi(lambda) n n^T + Re phi(z) (I - n n^T) + Im phi(z) [n],   z = lambda + i theta,
  built by :func:`derivations.theorem43.spectral_form`, where it is derived from V's
  definition (Rodrigues (15) and eq. (23) integrated) and shown equal to (20); V^-1 is the
  same form with psi = 1/phi (the form is multiplicative; :mod:`derivations.v_inverse`);
* phi and psi themselves: the primitive of eq. (23) (:func:`derivations.integrals.primitive`)
  with e^z - 1 as expm1, and the series branches of :mod:`derivations.kernel_series`.

The periodic parts (cos, sin, and e^z inside phi and psi) take the reduced angle rho =
theta - 2 pi k (a double-double from :mod:`derivations.angle_reduction`), the rest
(1/theta, z = lam + i theta in denominators, the axis w/theta) theta itself; both with
the first-order correction in their low parts.

In the spectral form the only removable singularity left is z = 0 (in phi and psi); the
axis n is undefined at theta = 0, where every formula above is independent of n, so n = 0
is used there.
"""

from __future__ import annotations

import functools

import mpmath as mp
import sympy as sp
from sympy.codegen.cfunctions import expm1

from derivations import angle_reduction, kernel_series, log_scale, theorem43
from derivations._report import Check
from derivations.codegen.ir import Branch, Kernel, Step, hypot, quotient
from derivations.common import hat3

phi = sp.Function("phi")
psi = sp.Function("psi")
#: f(z) with e^z taken at zr = z - 2 pi k i (the reduced angle), for f = phi, psi.
phi_reduced = sp.Function("phi_reduced")
psi_reduced = sp.Function("psi_reduced")
#: Their first-order corrections in the low parts of rho and theta (divided by i).
dphi_reduced = sp.Function("dphi_reduced")
dpsi_reduced = sp.Function("dpsi_reduced")
REDUCED = {phi: (phi_reduced, dphi_reduced), psi: (psi_reduced, dpsi_reduced)}


def _syms(names: str) -> tuple[sp.Symbol, ...]:
    out = sp.symbols(names, real=True, seq=True)
    return tuple(out)


#: The derivatives multiply theta's rounding error (<= 2^-53 theta), so this many correct
#: bits put their contribution's error below 2^-60 relative.
DERIVATIVE_BITS = 7


def _derivative_polynomial(branch: kernel_series.SeriesBranch, zz: sp.Symbol) -> sp.Expr:
    """The derivative of the branch's series, truncated where its tail, bounded termwise
    on |z| <= radius, falls below 2^-DERIVATIVE_BITS of the termwise sum."""
    r = sp.Rational(branch.radius)
    terms = [(k + 1) * c * zz**k for k, c in enumerate(branch.coefficients[1:])]
    sizes = [abs((k + 1) * c) * r**k for k, c in enumerate(branch.coefficients[1:])]
    total = sum(sizes)
    keep = next(m for m in range(1, len(terms) + 1) if sum(sizes[m:]) <= total / 2**DERIVATIVE_BITS)
    return sp.horner(sp.Poly(sum(terms[:keep]), zz))


def _closed_steps(
    zz: sp.Symbol, zr: sp.Expr, inverse: bool, f: sp.Symbol, branch: kernel_series.SeriesBranch
) -> tuple[list[Step], dict[str, float]]:
    """f = phi(z) (psi(z)), e^z taken at zr: the series inside the radius, beyond it the
    closed form, or for Re z beyond :func:`derivations.kernel_series.large_switch` the
    large-Re-z form (no overflowing intermediate).

    The two outer branches share one expression, quotient(num, den) * factor + addend,
    whose parts the first step picks (for the closed form factor = 1, addend = 0: the
    same value as the closed form itself), so each side is evaluated only where it applies.
    """
    radius = sp.Symbol(f"{branch.name.upper()}_SERIES_RADIUS")
    switch = sp.Symbol("LARGE_RE_SWITCH")
    num, den, factor, add = sp.symbols(f"{branch.name}_num {branch.name}_den scale add")
    one, zero = sp.Integer(1), sp.Integer(0)
    if inverse:
        # psi = quotient(num, den) * factor: z / expm1(zr), or the large form.
        closed = kernel_series.psi_closed(zz, zr)
        targets = (num, den, factor)
        large = kernel_series.psi_large(zz, zr)
        normal = (sp.numer(closed), sp.denom(closed), one)
        value = quotient(num, den) * factor
    else:
        # phi = quotient(num, z) * factor + add: expm1(zr) / z, or the large form.
        closed = kernel_series.phi_closed(zz, zr)
        targets = (num, factor, add)
        large = kernel_series.phi_large(zz, zr)
        normal = (sp.numer(closed), one, zero)
        value = quotient(num, zz) * factor + add
    steps: list[Step] = [
        Branch(cond=sp.Gt(sp.re(zz), switch), targets=targets, then_exprs=large, else_exprs=normal),
        Branch(
            cond=sp.Le(sp.Abs(zz), radius),
            targets=(f,),
            then_exprs=(branch.polynomial(zr),),
            else_exprs=(value,),
        ),
    ]
    return steps, {radius.name: branch.radius, switch.name: kernel_series.large_switch()}


def _scalar_kernel(name: str, branch: kernel_series.SeriesBranch, inverse: bool) -> Kernel:
    """f(z) with the series of ``branch`` inside its radius, the closed form beyond, the
    large-Re-z form beyond the switch."""
    zz, f = sp.Symbol("z"), sp.Symbol("f")
    steps, constants = _closed_steps(zz, zz, inverse, f, branch)
    return Kernel(
        name=name,
        summary=(
            f"{branch.name}(z), with the derived series branch for |z| <= "
            f"{branch.name.upper()}_SERIES_RADIUS and the large form for Re z > LARGE_RE_SWITCH."
        ),
        source="derivations.kernel_series",
        inputs=(zz,),
        steps=tuple(steps),
        outputs=(f,),
        output_names=("f",),
        constants=constants,
    )


def _reduced_kernel(name: str, branch: kernel_series.SeriesBranch, inverse: bool) -> Kernel:
    """f(z) = phi(z) (or psi(z)) for z = lam + i theta, with e^z taken at zr = lam + i rho
    (rho = theta - 2 pi k, so e^zr = e^z exactly while e^z of the float theta would not
    be): the series in zr inside the radius (there theta < pi, k = 0 and zr = z), beyond
    it expm1(zr) / z (phi) or z / expm1(zr) (psi), and beyond the large-Re-z switch the
    forms of :func:`derivations.kernel_series.psi_large` / ``phi_large``."""
    zz, zr, f = sp.Symbol("z"), sp.Symbol("zr"), sp.Symbol("f")
    steps, constants = _closed_steps(zz, zr, inverse, f, branch)
    return Kernel(
        name=name,
        summary=(
            f"{branch.name}(z) with e^z taken at zr (z - zr in 2 pi i Z), the derived series "
            f"branch for |z| <= {branch.name.upper()}_SERIES_RADIUS, the large form for "
            "Re z > LARGE_RE_SWITCH."
        ),
        source="derivations.kernel_series, derivations.angle_reduction",
        inputs=(zz, zr),
        steps=tuple(steps),
        outputs=(f,),
        output_names=("f",),
        constants=constants,
    )


def phi_correction(zz: sp.Expr, fv: sp.Expr, r_lo: sp.Expr, t_lo: sp.Expr) -> sp.Expr:
    """phi_reduced's first-order correction (divided by i) beyond the series radius, f =
    phi_reduced(z, zr); checked against the closed form's derivative (kernel-corrections)."""
    return r_lo * fv + (r_lo - t_lo * fv) / zz


def psi_correction(zz: sp.Expr, fv: sp.Expr, r_lo: sp.Expr, t_lo: sp.Expr) -> sp.Expr:
    """psi_reduced's, as :func:`phi_correction`."""
    # f / z first: |psi| grows like |z| (up to 1e308), and f^2 would overflow.
    return quotient(fv, zz) * (t_lo - r_lo * fv) - r_lo * fv


def _correction_kernel(name: str, branch: kernel_series.SeriesBranch, inverse: bool) -> Kernel:
    """The first-order correction, divided by i, of f = phi (psi) for the low parts:
    f(z_true) = f + i * this, z_true = z + i theta_lo, zr_true = zr + i rho_lo.

    From f = expm1(zr)/z: df = (rho_lo e^zr - theta_lo f) / z with e^zr = 1 + z f, that
    is rho_lo f + (rho_lo - theta_lo f) / z; from f = z/expm1(zr): df = f (theta_lo -
    rho_lo f) / z - rho_lo f (e^zr = 1 + z/f).  Inside the series radius theta < pi, so
    rho_lo = theta_lo and df = rho_lo f'(z), with the derivative of the series: the
    correction is at most 2^-53 |z f'|, so 2^-DERIVATIVE_BITS relative accuracy is enough.
    """
    zz, fv, f = sp.Symbol("z"), sp.Symbol("f_z"), sp.Symbol("f")
    r_lo, t_lo = sp.Symbol("rho_lo"), sp.Symbol("theta_lo")
    radius = sp.Symbol(f"{branch.name.upper()}_SERIES_RADIUS")
    closed = (psi_correction if inverse else phi_correction)(zz, fv, r_lo, t_lo)
    return Kernel(
        name=name,
        summary=(
            f"the first-order correction of {branch.name} in the low parts rho_lo, theta_lo "
            f"(divided by i), the derived series branch for |z| <= {radius}."
        ),
        source="derivations.kernel_series, derivations.angle_reduction",
        inputs=(zz, fv, r_lo, t_lo),
        steps=(
            Branch(
                cond=sp.Le(sp.Abs(zz), radius),
                targets=(f,),
                then_exprs=(r_lo * _derivative_polynomial(branch, zz),),
                else_exprs=(closed,),
            ),
        ),
        outputs=(f,),
        output_names=("f",),
        constants={radius.name: branch.radius},
    )


def _unit_axis(
    vec: tuple[sp.Symbol, ...], names: str, norm: sp.Symbol | None = None
) -> tuple[list[Step], sp.Symbol, tuple]:
    """Steps computing |vec| (unless given) and the unit axis (0 where vec = 0)."""
    steps: list[Step] = []
    if norm is None:
        norm = sp.Symbol(f"{names}_norm", real=True)
        steps.append((norm, hypot(hypot(vec[0], vec[1]), vec[2])))
    safe = sp.Symbol(f"{names}_safe", real=True)
    axis = _syms(f"{names}0:3")
    steps += [Branch(sp.Gt(norm, 0), (safe,), (norm,), (sp.Integer(1),))]
    steps += [(axis[i], quotient(vec[i], safe)) for i in range(3)]
    return steps, norm, axis


def _spectral_apply(
    f_axis: sp.Expr, f_re: sp.Expr, f_im: sp.Expr, n: tuple, x: tuple
) -> list[sp.Expr]:
    """f(Gamma) x from f's values (V u for f = phi, V^-1 w for psi): the spectral form
    derived from V's definition, :func:`derivations.theorem43.spectral_apply`."""
    return theorem43.spectral_apply(f_axis, f_re, f_im, n, x)


def _spectral_matrix(f_axis: sp.Expr, f_re: sp.Expr, f_im: sp.Expr, n: tuple) -> sp.Matrix:
    """f(Gamma) from f's values: :func:`derivations.theorem43.spectral_matrix`."""
    return theorem43.spectral_matrix(f_axis, f_re, f_im, n)


def _phi_steps(
    lam: sp.Symbol, th: sp.Symbol, fn: sp.Function, tag: str, low: tuple | None = None
) -> tuple[list, tuple]:
    """f(lam), Re f(z), Im f(z) for z = lam + i theta.

    ``low = (theta_lo, rho, rho_lo)``: theta is the high part of a double-double and rho
    + rho_lo the reduced angle (:mod:`derivations.angle_reduction`); f(z) is then taken
    with e^z at lam + i rho and corrected to first order in theta_lo and rho_lo.
    """
    f0, fz, fr, fi = sp.symbols(f"{tag}_axis {tag}_z {tag}_re {tag}_im")
    zz = lam + sp.I * th
    steps: list[Step] = [(f0, fn(lam))]
    if low is None:
        steps.append((fz, fn(zz)))
    else:
        th_lo, rho, rho_lo = low
        value, correction = REDUCED[fn]
        fz0 = sp.Symbol(f"{tag}_z0")
        steps += [
            (fz0, value(zz, lam + sp.I * rho)),
            (fz, fz0 + sp.I * correction(zz, fz0, rho_lo, th_lo)),
        ]
    steps += [(fr, sp.re(fz)), (fi, sp.im(fz))]
    return steps, (f0, fr, fi)


def _theta_precise_steps(rho: sp.Symbol, rho_lo: sp.Symbol) -> tuple[list[Step], tuple]:
    """cos, sin and 1 - cos of theta from its reduced angle rho + rho_lo = theta - 2 pi k.

    rho is a double-double within 2^-58 of theta mod 2 pi (``simlie._precise.reduce_angle``,
    :mod:`derivations.angle_reduction`), |rho_lo| <= ulp(rho)/2 <= 2^-51: the first-order
    Taylor term in rho_lo is added; the second-order term, rho_lo^2 / 2 <= 2^-103, is
    negligible.
    """
    cth, sth, vers = sp.symbols("cos_t sin_t vers_t", real=True)
    eps = sp.Symbol("eps")
    first = {}
    for target, f in ((cth, sp.cos(rho + eps)), (sth, sp.sin(rho + eps))):
        first[target] = sp.series(f, eps, 0, 2).removeO().subs(eps, rho_lo)
    steps: list[Step] = [
        (cth, first[cth]),
        (sth, first[sth]),
        # 1 - cos(rho + eps) = 2 sin^2(rho/2) + sin(rho) eps: no cancellation at small rho.
        (vers, 2 * sp.sin(rho / 2) ** 2 + sp.sin(rho) * rho_lo),
    ]
    return steps, (cth, sth, vers)


@functools.cache
def exp_kernel() -> Kernel:
    """exp of hat(u, omega, lambda): the 3x4 top block [e^lambda R, V u] (Theorem 4.3)."""
    u, w, (lam,) = _syms("u0:3"), _syms("w0:3"), _syms("lam")
    th, th_lo, rho, rho_lo = _syms("theta theta_lo rho rho_lo")
    steps, _, n = _unit_axis(w, "n", norm=th)
    trig, (cth, sth, vers) = _theta_precise_steps(rho, rho_lo)
    scale = sp.Symbol("scale", real=True)
    steps += [*trig, (scale, sp.exp(lam))]
    phi_steps, (f0, fr, fi) = _phi_steps(lam, th, phi, "phi", (th_lo, rho, rho_lo))
    steps += phi_steps
    nv = sp.Matrix(n)
    rot = cth * sp.eye(3) + vers * nv * nv.T + sth * hat3(n)
    vu = _spectral_apply(f0, fr, fi, n, u)
    outputs = [scale * rot[i, j] for i in range(3) for j in range(3)] + vu
    names = [f"a{i}{j}" for i in range(3) for j in range(3)] + ["t0", "t1", "t2"]
    return Kernel(
        name="sim3_exp",
        summary=(
            "Top 3x4 block of exp(hat(u, w, lam)): e^lam R (row major) and V u; "
            "theta + theta_lo = |w| and rho + rho_lo = |w| mod 2 pi in double-double."
        ),
        source="derivations.kernels.exp_kernel (Theorem 4.3, Rodrigues (15), Prop. 5.1)",
        inputs=(*u, *w, th, th_lo, rho, rho_lo, lam),
        steps=tuple(steps),
        outputs=tuple(outputs),
        output_names=tuple(names),
    )


@functools.cache
def log_kernel() -> Kernel:
    """(u, omega, lambda) from the unit quaternion q (qw >= 0), lambda = ln s and w = V u."""
    qw, (lam, lam_lo), qv, w = _syms("qw")[0], _syms("lam lam_lo"), _syms("qx qy qz"), _syms("w0:3")
    steps, vnorm, n = _unit_axis(qv, "n")
    th = sp.Symbol("theta", real=True)
    # |q_v| = sin(theta/2), qw = cos(theta/2): atan2 is accurate at both ends of [0, pi].
    steps += [(th, 2 * sp.atan2(vnorm, qw))]
    steps += _psi_lam_lo_steps(lam, lam_lo, th)
    g0, gr, gi = sp.symbols("psi_axis psi_re psi_im")
    u = _spectral_apply(g0, gr, gi, n, w)
    outputs = [*u, *(th * ni for ni in n), lam]
    switch = sp.Symbol("LAM_LO_SWITCH")
    return Kernel(
        name="sim3_log",
        summary=(
            "(u, omega, lam) of the log of [[e^lam R(q), w], [0, 1]], q = (qw, qx, qy, qz), "
            "lam + lam_lo the log-scale as a double-double (lam_lo used for |lam| >= "
            f"{switch})."
        ),
        source="derivations.kernels.log_kernel (Theorem 5.2, V^-1 in spectral form)",
        inputs=(qw, *qv, lam, lam_lo, *w),
        steps=tuple(steps),
        outputs=tuple(outputs),
        output_names=("u0", "u1", "u2", "w0", "w1", "w2", "lam"),
        constants=log_scale.generated_constants(),
        constants_source="derivations.log_scale",
    )


def _psi_lam_lo_steps(lam: sp.Symbol, lam_lo: sp.Symbol, th: sp.Symbol) -> list[Step]:
    """psi(lam), Re psi(z), Im psi(z) at the double-double lam + lam_lo: psi(z) (1 + lam_lo
    g(z)), g = psi'/psi (:mod:`derivations.log_scale`), for |lam| >= LAM_LO_SWITCH; below
    it psi at lam itself (the neglected term is under 2^-53 |u|)."""
    zz = lam + sp.I * th
    f0, fz, c0, cz = sp.symbols("psi_axis0 psi_z0 psi_axis psi_z")
    fr, fi = sp.symbols("psi_re psi_im")
    switch = sp.Symbol("LAM_LO_SWITCH")
    return [
        (f0, psi(lam)),
        (fz, psi(zz)),
        Branch(
            cond=sp.Ge(sp.Abs(lam), switch),
            targets=(c0, cz),
            then_exprs=(
                f0 + f0 * (lam_lo * log_scale.g_of_psi(lam, f0, quotient)),
                fz + fz * (lam_lo * log_scale.g_of_psi(zz, fz, quotient)),
            ),
            else_exprs=(f0, fz),
        ),
        (fr, sp.re(cz)),
        (fi, sp.im(cz)),
    ]


def _v_kernel(name: str, fn: sp.Function, summary: str) -> Kernel:
    w, (lam,) = _syms("w0:3"), _syms("lam")
    th, th_lo, rho, rho_lo = _syms("theta theta_lo rho rho_lo")
    steps, _, n = _unit_axis(w, "n", norm=th)
    f_steps, (f0, fr, fi) = _phi_steps(lam, th, fn, name, (th_lo, rho, rho_lo))
    steps += f_steps
    mat = _spectral_matrix(f0, fr, fi, n)
    return Kernel(
        name=f"sim3_{name}",
        summary=summary,
        source=f"derivations.kernels ({'Theorem 4.3' if fn is phi else 'V^-1'}, spectral form)",
        inputs=(*w, th, th_lo, rho, rho_lo, lam),
        steps=tuple(steps),
        outputs=tuple(mat[i, j] for i in range(3) for j in range(3)),
        output_names=tuple(f"m{i}{j}" for i in range(3) for j in range(3)),
    )


def generated_kernels() -> tuple[Kernel, ...]:
    """The kernels of ``simlie/_generated/sim3.py`` (the generator's entry point)."""
    return all_kernels()


@functools.cache
def all_kernels() -> tuple[Kernel, ...]:
    """Every kernel of ``simlie/_generated/sim3.py``, in file order."""
    phi_b, psi_b = kernel_series.phi_branch(), kernel_series.psi_branch()
    return (
        _scalar_kernel("phi", phi_b, inverse=False),
        _scalar_kernel("psi", psi_b, inverse=True),
        _reduced_kernel("phi_reduced", phi_b, inverse=False),
        _reduced_kernel("psi_reduced", psi_b, inverse=True),
        _correction_kernel("dphi_reduced", phi_b, inverse=False),
        _correction_kernel("dpsi_reduced", psi_b, inverse=True),
        exp_kernel(),
        log_kernel(),
        _v_kernel("v", phi, "V(omega, lam) of Theorem 4.3, row major; theta, rho as for sim3_exp."),
        _v_kernel("v_inv", psi, "V(omega, lam)^-1, row major; theta, rho as for sim3_exp."),
    )


# --- checks -----------------------------------------------------------------------------


def _evaluate(kernel: Kernel, values: dict[sp.Symbol, mp.mpf]) -> list[mp.mpc]:
    """Run a kernel in 50-digit arithmetic, with phi and psi from their definitions."""
    env: dict[sp.Basic, object] = dict(values)
    env.update({sp.Symbol(name): mp.mpf(v) for name, v in kernel.constants.items()})
    impl = {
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

    def ev(expr: sp.Expr) -> mp.mpc:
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


def _check_exp_against_expm() -> tuple[str, mp.mpf]:
    """exp kernel == 50-digit matrix exponential of the 4x4 algebra element."""
    kernel = exp_kernel()
    worst = mp.mpf(0)
    rng = [
        (0.3, -0.7, 1.1, 0.5, -1.3, 2.2, 0.4),
        (1, 2, 3, 0, 0, 0, 0),
        (1, 2, 3, 2.9, 1, -3, -2),
        (1, 2, 3, 12.5, -9, 7, 0.3),  # theta = 17, reduced by 2 pi k, k = 3
    ]
    with mp.workdps(50):
        for vals in rng:
            u0, u1, u2, w0, w1, w2, lm = (mp.mpf(v) for v in vals)
            x = mp.matrix([[lm, -w2, w1, u0], [w2, lm, -w0, u1], [-w1, w0, lm, u2], [0, 0, 0, 0]])
            ref = mp.expm(x)
            th = mp.sqrt(w0**2 + w1**2 + w2**2)
            rho = th - 2 * mp.pi * mp.nint(th / (2 * mp.pi))
            args = (u0, u1, u2, w0, w1, w2, th, mp.mpf(0), rho, mp.mpf(0), lm)
            got = _evaluate(kernel, dict(zip(kernel.inputs, args, strict=True)))
            want = [ref[i, j] for i in range(3) for j in range(3)] + [ref[i, 3] for i in range(3)]
            worst = max(worst, max(abs(g - h) for g, h in zip(got, want, strict=True)))
    assert worst < mp.mpf(10) ** -40, worst
    return f"max deviation from 50-digit expm {mp.nstr(worst, 3)}", worst


def _check_log_inverts_exp() -> tuple[str, mp.mpf]:
    """log kernel applied to exp's output returns the input (theta < pi)."""
    worst = mp.mpf(0)
    with mp.workdps(50):
        for vals in [(0.3, -0.7, 1.1, 0.5, -1.3, 2.2, 0.4), (1, -2, 0.5, 0.1, 0.2, -0.3, -1.5)]:
            u = [mp.mpf(v) for v in vals[:3]]
            w = [mp.mpf(v) for v in vals[3:6]]
            lm = mp.mpf(vals[6])
            th = mp.sqrt(sum(x**2 for x in w))
            q = [mp.cos(th / 2)] + [mp.sin(th / 2) * x / th for x in w]
            x = mp.matrix(
                [
                    [lm, -w[2], w[1], u[0]],
                    [w[2], lm, -w[0], u[1]],
                    [-w[1], w[0], lm, u[2]],
                    [0, 0, 0, 0],
                ]
            )
            e = mp.expm(x)
            kernel = log_kernel()
            args = [*q, lm, 0, e[0, 3], e[1, 3], e[2, 3]]
            got = _evaluate(kernel, dict(zip(kernel.inputs, args, strict=True)))
            worst = max(worst, max(abs(g - h) for g, h in zip(got, [*u, *w, lm], strict=True)))
    assert worst < mp.mpf(10) ** -40, worst
    return f"max deviation {mp.nstr(worst, 3)}", worst


def _kernel_by_name(name: str) -> Kernel:
    return next(k for k in all_kernels() if k.name == name)


def _check_spectral_v_symbolic() -> tuple[str, sp.Matrix]:
    """The V and V^-1 kernels' outputs, with their phi / psi values replaced by the
    derived coordinates (:func:`derivations.theorem43.spectral_v_parts`,
    :func:`derivations.v_inverse.spectral_inverse_parts`), are (20) and its inverse."""
    from derivations.theorem43 import paper_v_coefficients, spectral_v_parts, v_from_coefficients
    from derivations.v_inverse import spectral_inverse_parts, v_inverse_coefficients

    th = sp.Symbol("theta", positive=True)
    n = _syms("n0:3")
    residuals = []
    for name, fn, parts, coefs in (
        ("v", phi, spectral_v_parts(), paper_v_coefficients()),
        ("v_inv", psi, spectral_inverse_parts(), v_inverse_coefficients()),
    ):
        values = dict(zip(sp.symbols(f"{name}_axis {name}_re {name}_im"), parts, strict=True))
        # all_kernels()' V kernels, built without deriving the series branches.
        kernel = _v_kernel(name, fn, "")
        got = sp.Matrix(3, 3, [out.xreplace(values) for out in kernel.outputs])
        want = v_from_coefficients(coefs, th * hat3(n))
        residual = (got - want).applyfunc(lambda x: theorem43.reduced(x, n))
        assert residual == sp.zeros(3, 3), (name, residual)
        residuals.append(residual)
    return "the V and V^-1 kernels equal (20) and its inverse (symbolic, |n| = 1)", residuals[0]


def _check_corrections() -> str:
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
        # What _correction_kernel puts on the branch's closed side.
        typed = (psi_correction if inverse else phi_correction)(zz, fv, r_lo, t_lo).replace(
            lambda e: isinstance(e, quotient), lambda e: e.args[0] / e.args[1]
        )
        # Rational in z, f, rho_lo, theta_lo once e^zr is eliminated: cancel decides.
        assert sp.cancel(slope - typed) == 0, (inverse, slope, typed)
    return "dphi_reduced, dpsi_reduced: the closed forms' first-order terms (symbolic)"


def _tex(expr: sp.Basic) -> str:
    return sp.latex(expr, mat_delim="(", symbol_names={sp.Symbol("lam", real=True): r"\lambda"})


def _steps(kernel: Kernel, names: tuple[str, ...]) -> str:
    """Some assignments of a kernel, as equations."""
    found = {str(s[0]): s[1] for s in kernel.steps if not isinstance(s, Branch)}
    return r",\quad ".join(_tex(sp.Eq(sp.Symbol(n), found[n])) for n in names)


def _spectral_statement(fn: sp.Function) -> sp.Expr:
    """f(lam) n n^T + Re f(z) (I - n n^T) + Im f(z) hat(n), for the report."""
    n_col, n_row, eye, nhat = sp.symbols(r"n n^T I \hat{n}", commutative=False)
    lm, zz = sp.Symbol("lambda"), sp.Symbol("z")
    return theorem43.spectral_form(fn(lm), sp.re(fn(zz)), sp.im(fn(zz)), n_col * n_row, eye, nhat)


def _deviation(worst: mp.mpf, got: sp.Expr, want: sp.Expr) -> str:
    f = sp.Function(r"\max")
    return _tex(sp.Eq(f(sp.Abs(got - want)), sp.Float(worst, 3), evaluate=False))


def checks() -> list[Check]:
    """The generated kernels compute what the paper's formulas define (and the angle
    reduction's constants and switch point, :mod:`derivations.angle_reduction`)."""
    spectral, residual = _check_spectral_v_symbolic()
    corrections = _check_corrections()
    exp_detail, exp_worst = _check_exp_against_expm()
    log_detail, log_worst = _check_log_inverts_exp()
    vs, om_s, eye = sp.Symbol("V"), sp.Symbol(r"\Omega"), sp.Symbol("I")
    abc = sp.symbols("a b c")
    ek, lk = exp_kernel(), log_kernel()
    rot = sp.Matrix(3, 3, ek.outputs[:9])
    # The angle reduction the kernels rely on (rho, rho_lo) is derived beside them.
    return [
        *angle_reduction.checks(),
        Check(
            "kernel-spectral-v",
            "the V and V^-1 kernels == (20) and its inverse",
            "derived",
            spectral,
            latex={
                "spectral V (theorem43.spectral_form, the kernels)": _tex(
                    sp.Eq(vs, _spectral_statement(phi))
                ),
                "paper (20)": _tex(sp.Eq(vs, abc[0] * eye + abc[1] * om_s + abc[2] * om_s**2)),
                "difference, |n| = 1, simplified": _tex(
                    sp.Eq(sp.Symbol("V_spectral") - sp.Symbol("V_20"), residual, evaluate=False)
                ),
            },
        ),
        Check(
            "kernel-corrections",
            "first-order corrections of phi_reduced, psi_reduced == their derivatives",
            "derived",
            corrections,
            latex={
                kernel.name: _tex(
                    sp.Eq(sp.Symbol("f_{lo}"), kernel.steps[0].else_exprs[0], evaluate=False)
                )
                for kernel in map(_kernel_by_name, ("dphi_reduced", "dpsi_reduced"))
                if isinstance(kernel.steps[0], Branch)
            },
        ),
        Check(
            "kernel-exp",
            "exp kernel == expm",
            "derived",
            exp_detail,
            latex={
                "e^lam R (kernel outputs a00..a22)": _tex(
                    sp.Eq(
                        sp.exp(sp.Symbol("lambda")) * sp.Symbol("R", commutative=False),
                        rot,
                        evaluate=False,
                    )
                ),
                "V u (kernel outputs t0..t2)": _tex(
                    sp.Eq(
                        sp.Symbol("V", commutative=False) * sp.Symbol("u", commutative=False),
                        sp.Matrix(ek.outputs[9:]),
                        evaluate=False,
                    )
                ),
                "with": _steps(ek, ("vers_t", "phi_z", "phi_re", "phi_im")),
                "measured against the 50-digit expm, 4 points": _deviation(
                    exp_worst, sp.Symbol("E"), sp.Function(r"\operatorname{expm}")(sp.Symbol("B"))
                ),
            },
        ),
        Check(
            "kernel-log",
            "log kernel inverts exp",
            "derived",
            log_detail,
            latex={
                "u = V^-1 w (kernel outputs u0..u2)": _tex(
                    sp.Eq(sp.Symbol("u"), sp.Matrix(lk.outputs[:3]), evaluate=False)
                ),
                "with": _steps(lk, ("theta", "psi_axis0", "psi_z0")),
                "measured, log of exp, 2 points": _deviation(
                    log_worst, sp.log(sp.exp(sp.Symbol("x"))), sp.Symbol("x")
                ),
            },
        ),
    ]
