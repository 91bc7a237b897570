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
is used there.  The checks that the kernels compute what the paper defines are in
:mod:`derivations.kernel_checks`.
"""

from __future__ import annotations

import functools

import sympy as sp

from derivations import kernel_series, log_scale, theorem43
from derivations.codegen.ir import Branch, Kernel, Step, quotient
from derivations.common import hat3, real_symbols, unit_axis_steps

phi = sp.Function("phi")
psi = sp.Function("psi")
#: f(z) with e^z taken at zr = z - 2 pi k i (the reduced angle), for f = phi, psi.
phi_reduced = sp.Function("phi_reduced")
psi_reduced = sp.Function("psi_reduced")
#: Their first-order corrections in the low parts of rho and theta (divided by i).
dphi_reduced = sp.Function("dphi_reduced")
dpsi_reduced = sp.Function("dpsi_reduced")
REDUCED = {phi: (phi_reduced, dphi_reduced), psi: (psi_reduced, dpsi_reduced)}
#: Three symbols: the values of a function at lam, Re and Im at z, or cos, sin, vers.
Symbols3 = tuple[sp.Symbol, sp.Symbol, sp.Symbol]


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


def _phi_steps(
    lam: sp.Symbol, th: sp.Symbol, fn: sp.Function, tag: str, low: Symbols3 | None = None
) -> tuple[list[Step], Symbols3]:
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


def _theta_precise_steps(rho: sp.Symbol, rho_lo: sp.Symbol) -> tuple[list[Step], Symbols3]:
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
    u, w, (lam,) = real_symbols("u0:3"), real_symbols("w0:3"), real_symbols("lam")
    th, th_lo, rho, rho_lo = real_symbols("theta theta_lo rho rho_lo")
    steps, _, n = unit_axis_steps(w, "n", norm=th)
    trig, (cth, sth, vers) = _theta_precise_steps(rho, rho_lo)
    scale = sp.Symbol("scale", real=True)
    steps += [*trig, (scale, sp.exp(lam))]
    phi_steps, (f0, fr, fi) = _phi_steps(lam, th, phi, "phi", (th_lo, rho, rho_lo))
    steps += phi_steps
    nv = sp.Matrix(n)
    rot = cth * sp.eye(3) + vers * nv * nv.T + sth * hat3(n)
    vu = theorem43.spectral_apply(f0, fr, fi, n, u)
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
    (qw,), (lam, lam_lo) = real_symbols("qw"), real_symbols("lam lam_lo")
    qv, w = real_symbols("qx qy qz"), real_symbols("w0:3")
    steps, vnorm, n = unit_axis_steps(qv, "n")
    th = sp.Symbol("theta", real=True)
    # |q_v| = sin(theta/2), qw = cos(theta/2): atan2 is accurate at both ends of [0, pi].
    steps += [(th, 2 * sp.atan2(vnorm, qw))]
    steps += _psi_lam_lo_steps(lam, lam_lo, th)
    g0, gr, gi = sp.symbols("psi_axis psi_re psi_im")
    u = theorem43.spectral_apply(g0, gr, gi, n, w)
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


def v_kernel(name: str, fn: sp.Function, summary: str) -> Kernel:
    """``sim3_<name>``: f(Gamma) as a 3x3 matrix, row major, for f = phi (V) or psi
    (V^-1), in the spectral form with e^z at the reduced angle (:func:`_phi_steps`)."""
    w, (lam,) = real_symbols("w0:3"), real_symbols("lam")
    th, th_lo, rho, rho_lo = real_symbols("theta theta_lo rho rho_lo")
    steps, _, n = unit_axis_steps(w, "n", norm=th)
    f_steps, (f0, fr, fi) = _phi_steps(lam, th, fn, name, (th_lo, rho, rho_lo))
    steps += f_steps
    mat = theorem43.spectral_matrix(f0, fr, fi, n)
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
        v_kernel("v", phi, "V(omega, lam) of Theorem 4.3, row major; theta, rho as for sim3_exp."),
        v_kernel("v_inv", psi, "V(omega, lam)^-1, row major; theta, rho as for sim3_exp."),
    )
