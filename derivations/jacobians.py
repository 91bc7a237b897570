"""The right Jacobian of exp on sim(3), its inverse, in closed spectral form.

Definition: ``J_r(xi) = sum_k (-ad_xi)^k / (k+1)! = phi(M)``, ``M = -ad_xi``,
``phi(x) = (e^x - 1)/x``; the body velocity of ``exp(xi(t))`` is ``J_r(xi) xi'``.

Structure.  In (u, w, lam) coordinates, with ``G = lam I + Omega`` and ``[u]`` the skew
matrix of ``u``, ``[X, Y] = ([G, G'], G u' - G' u)`` gives

    M = -ad_xi = [[A, B, u], [0, D, 0], [0, 0, 0]],  A = -G, B = -[u], D = -Omega,

block upper triangular, so (Daleckii-Krein for block triangular matrices; A and D commute
and share the spectral projectors of Omega: P_0 = n n^T, P_+- = (I - n n^T -+ i [n])/2 with
eigenvalues a_s = -lam - i s theta of A and d_s = -i s theta of D, s in {0, +1, -1})

    J_r = [[V(-w, -lam), X, g(-G) u], [0, V(-w, 0), 0], [0, 0, 1]],
    X = sum_{s,t} phi[a_s, d_t] P_s B P_t,        g(x) = phi[x, 0] = (e^x - 1 - x)/x^2,

``phi[x, y] = (phi(x) - phi(y))/(x - y)`` the divided difference.  The nine coefficients
come in conjugate pairs; the distinct ones are ``g(-lam)``, ``g(-z)``, ``phi[-lam, -i theta]``,
``phi[-z, -i theta]`` and ``phi[-z, i theta]`` (``z = lam + i theta``).

The divided difference is evaluated through the identity (derived symbolically below)

    phi[x, y] = (e^y phi(x - y) - phi(y)) / x,       taken with |x| >= |y|,

whose only removable singularity is x = 0 (then both points are near 0), so a single
two-variable series branch ``phi[x, y] = sum_{i+j<N} x^i y^j / (i+j+1)!`` covers every
cancellation: the coefficient pairs above have max(|x|, |y|) <= |z|, and the switch radius
and order follow from the same two criteria as :mod:`derivations.kernel_series`: the closed
form is used only where it loses <= LOSS_BITS bits, and the series where its rigorous
remainder bound (|h_k(x, y)| <= (k+1) r^k for the complete symmetric polynomials) is below
half an ulp.

The inverse needs no new function: ``J_r^-1 = psi(M)``, and in the same spectral basis
``V(-w, -lam)^-1 = psi(A)``, ``V(-w, 0)^-1 = psi(D)`` and

    J_r^-1 = [[psi(A), -sum_{s,t} psi(a_s) phi[a_s, d_t] psi(d_t) P_s B P_t,
               -psi(A) g(A) u], [0, psi(D), 0], [0, 0, 1]]

(the block-triangular inverse, with each product diagonal in the shared eigenbasis).
"""

from __future__ import annotations

import functools
from collections.abc import Callable

import mpmath as mp
import sympy as sp

from derivations import kernel_series as KS
from derivations import kernels as K
from derivations._report import Check
from derivations.common import hat3

#: Source lines of the generated file: the scalar functions it calls.
GENERATED_IMPORTS = "from simlie._generated.sim3 import phi, psi\n"

phi_divided = sp.Function("phi_divided")
g_phi = sp.Function("g_phi")

x_, y_ = sp.symbols("x y")


# --- the divided difference: identity, coefficients ---------------------------------------


def divided_coefficient(k: int) -> sp.Rational:
    """Coefficient of h_{k-1}(x, y) in phi[x, y]: 1/(k+1)! (from phi = sum z^k/(k+1)!)."""
    return sp.Rational(1, sp.factorial(k + 1))


def _check_identity() -> str:
    """(e^y phi(x-y) - phi(y))/x == (phi(x) - phi(y))/(x - y), symbolically."""
    ph = sp.Lambda(x_, (sp.exp(x_) - 1) / x_)
    lhs = (sp.exp(y_) * ph(x_ - y_) - ph(y_)) / x_
    rhs = (ph(x_) - ph(y_)) / (x_ - y_)
    assert sp.simplify(sp.expand(sp.powsimp(lhs - rhs))) == 0
    return "phi[x, y] = (e^y phi(x - y) - phi(y))/x (symbolic)"


def _check_series_coefficients(order: int) -> str:
    """The two-variable series is the Taylor expansion of phi[x, y] (symbolic, 8 orders)."""
    ph = (sp.exp(x_) - 1) / x_
    t = sp.Symbol("t")
    # phi[x, y] = int_0^1 int_0^s phi'' ... : compare via a common scaling x -> t x, y -> t y.
    dd = (ph - ph.subs(x_, y_)) / (x_ - y_)
    deg = min(order, 8)
    taylor = sp.series(dd.subs({x_: t * x_, y_: t * y_}), t, 0, deg).removeO()
    poly = _divided_polynomial(deg, x_, y_, horner=False).subs({x_: t * x_, y_: t * y_})
    assert sp.simplify(sp.expand(taylor - poly)) == 0
    return f"series == Taylor of phi[x, y] through total degree {deg - 1}"


def _divided_polynomial(order: int, x: sp.Expr, y: sp.Expr, horner: bool = True) -> sp.Expr:
    """sum_{i + j < order} x^i y^j / (i + j + 1)!, nested Horner in x then y."""
    expr: sp.Expr = sp.Integer(0)
    for i in range(order - 1, -1, -1):
        q = sum(divided_coefficient(i + j + 1) * y**j for j in range(order - i))
        if horner and order - i > 1:
            q = sp.horner(sp.Poly(q, y))
        expr = q if i == order - 1 else expr * x + q
    return expr if horner else sp.expand(expr)


# --- series order and switch radius ------------------------------------------------------


def _pair_families() -> tuple[Callable[[mp.mpf, mp.mpf], tuple[mp.mpc, mp.mpc]], ...]:
    """The (x, y) pairs the kernels evaluate, as functions of (lam, theta)."""
    j = mp.mpc(0, 1)
    return (
        lambda lm, th: (-lm, mp.mpc(0)),
        lambda lm, th: (-lm - j * th, mp.mpc(0)),
        lambda lm, th: (-lm + 0 * j, -j * th),
        lambda lm, th: (-lm - j * th, -j * th),
        lambda lm, th: (-lm - j * th, j * th),
    )


def _dd_mp(x: mp.mpc, y: mp.mpc) -> mp.mpc:
    def ph(v: mp.mpc) -> mp.mpc:
        return mp.mpf(1) if v == 0 else mp.expm1(v) / v

    if abs(x - y) < mp.mpf(10) ** -20:
        return mp.diff(ph, x) if x != 0 else mp.mpf(1) / 2
    return (ph(x) - ph(y)) / (x - y)


def _pairs_at(r: mp.mpf) -> list[tuple[mp.mpc, mp.mpc]]:
    """Pairs of every family with max(|x|, |y|) = r, on a grid of directions."""
    out = []
    for fam in _pair_families():
        for k in range(25):
            a = mp.pi * (k + mp.mpf(1) / 2) / 25
            for lm, th in ((r * mp.cos(a), r * mp.sin(a)), (r * mp.cos(a), r)):
                if lm * lm + th * th < r * r / 4:
                    continue
                x, y = fam(lm, th)
                scale = r / max(abs(x), abs(y))
                out.append((x * scale, y * scale) if scale != 1 else (x, y))
    return out


def _kappa(x: mp.mpc, y: mp.mpc) -> mp.mpf:
    """Cancellation of (e^s phi(b - s) - phi(s))/b with |b| >= |s|: terms / result."""
    b, s = (x, y) if abs(x) >= abs(y) else (y, x)
    ph = mp.expm1(b - s) / (b - s) if b != s else mp.mpf(1)
    terms = abs(mp.exp(s) * ph) + abs(mp.expm1(s) / s if s != 0 else 1)
    return terms / abs(b * _dd_mp(x, y))


def _max_kappa(r: mp.mpf) -> mp.mpf:
    with mp.workdps(40):
        return max(_kappa(x, y) for x, y in _pairs_at(r))


def _remainder(order: int, r: mp.mpf) -> mp.mpf:
    """Tail sum_{k > order} (k r^(k-1))/(k+1)! relative to min |phi[x, y]| on the bidisk."""
    tail = mp.mpf(0)
    k = order + 1
    while True:
        term = k * r ** (k - 1) / mp.factorial(k + 1)
        tail += term
        if k > order + 8 and term < tail * mp.mpf(10) ** -30:
            break
        k += 1
    # The minimum of |phi[x, y]| over the pairs the kernels use (12 radii, the direction
    # grid of _pairs_at), less a margin of 1/16 for the grid (as kernel_series does).
    lower = _min_divided(r) * 15 / 16
    return tail / lower


def _largest_radius(pred: Callable[[mp.mpf], bool], lo: mp.mpf, hi: mp.mpf) -> mp.mpf:
    """Largest r in [lo, hi] with pred(r), to 2^-32 relative (pred monotone)."""
    assert pred(lo) and not pred(hi)
    for _ in range(32):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if pred(mid) else (lo, mid)
    return lo


@functools.cache
def _min_divided(r: mp.mpf) -> mp.mpf:
    with mp.workdps(40):
        return min(abs(_dd_mp(x, y)) for i in range(1, 13) for x, y in _pairs_at(r * i / 12))


@functools.cache
def divided_branch() -> KS.SeriesBranch:
    """Series order and switch radius of phi[x, y], derived like kernel_series'."""
    with mp.workdps(40):
        limit = mp.mpf(2) ** KS.LOSS_BITS
        rho = _largest_radius(lambda r: _max_kappa(r) > limit, mp.mpf("1e-3"), mp.mpf(2))
        order = 1
        while _remainder(order, rho) > KS.HALF_ULP:
            order += 1
        radius = _largest_radius(lambda r: _remainder(order, r) <= KS.HALF_ULP, rho, 2 * rho)
        radius_f = float(radius)
        if mp.mpf(radius_f) > radius:
            radius_f = float(mp.mpf(radius_f) * (1 - mp.mpf(2) ** -52))
        return KS.SeriesBranch(
            name="phi_divided",
            coefficients=tuple(divided_coefficient(k) for k in range(1, order + 1)),
            radius=radius_f,
            rho=float(rho),
            kappa_at_radius=float(_max_kappa(mp.mpf(radius_f))),
            remainder_at_radius=float(_remainder(order, mp.mpf(radius_f))),
        )


# --- kernels ------------------------------------------------------------------------------

RADIUS = sp.Symbol("PHI_DIVIDED_SERIES_RADIUS")


def _g_kernel(branch: KS.SeriesBranch) -> K.Kernel:
    """g(z) = phi[z, 0] = (phi(z) - 1)/z, the series being phi[z, 0]'s."""
    zz, f = sp.Symbol("z"), sp.Symbol("f")
    series = _divided_polynomial(branch.order, zz, sp.Integer(0))
    return K.Kernel(
        name="g_phi",
        summary=f"g(z) = (e^z - 1 - z)/z^2, series for |z| <= {RADIUS}.",
        source="derivations.jacobians.divided_branch",
        inputs=(zz,),
        steps=(
            K.Branch(sp.Le(sp.Abs(zz), RADIUS), (f,), (series,), (K.quotient(K.phi(zz) - 1, zz),)),
        ),
        outputs=(f,),
        output_names=("f",),
        constants={RADIUS.name: branch.radius},
    )


def _divided_kernel(branch: KS.SeriesBranch) -> K.Kernel:
    """phi[x, y]: the two-variable series inside the bidisk, the identity outside."""
    x, y, f = sp.Symbol("x"), sp.Symbol("y"), sp.Symbol("f")
    big, small = sp.symbols("big small")
    ax, ay = sp.symbols("abs_x abs_y", real=True)
    closed = K.quotient(sp.exp(small) * K.phi(big - small) - K.phi(small), big)
    return K.Kernel(
        name="phi_divided",
        summary=(f"phi[x, y] = (phi(x) - phi(y))/(x - y), series for max(|x|, |y|) <= {RADIUS}."),
        source="derivations.jacobians.divided_branch",
        inputs=(x, y),
        steps=(
            (ax, sp.Abs(x)),
            (ay, sp.Abs(y)),
            K.Branch(sp.Ge(ax, ay), (big, small), (x, y), (y, x)),
            K.Branch(
                sp.And(sp.Le(ax, RADIUS), sp.Le(ay, RADIUS)),
                (f,),
                (_divided_polynomial(branch.order, x, y),),
                (closed,),
            ),
        ),
        outputs=(f,),
        output_names=("f",),
        constants={RADIUS.name: branch.radius},
    )


def _projectors(n: tuple) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """P_0, Re P_+, Im P_+ of hat3(n) (|n| = 1; all zero but Re P_+ = I/2 at n = 0)."""
    nv = sp.Matrix(n)
    p0 = nv * nv.T
    return p0, (sp.eye(3) - p0) / 2, -hat3(n) / 2


def _cmul(a: tuple, b: tuple) -> tuple:
    return (a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0])


def _divided_operator(coef: dict, n: tuple, u: tuple) -> sp.Matrix:
    """sum_{s,t} c_{st} P_s B P_t, B = -hat3(u), c_{-s,-t} = conj(c_{st}); coef maps
    (s, t) in {(0,0), (0,1), (1,0), (1,1), (1,-1)} to (re, im) pairs."""
    p0, pr, pi = _projectors(n)
    b = -hat3(u)
    proj = {0: (p0, sp.zeros(3)), 1: (pr, pi), -1: (pr, -pi)}

    def mat_mul(a: tuple, c: tuple) -> tuple:
        return (a[0] * c[0] - a[1] * c[1], a[0] * c[1] + a[1] * c[0])

    out = coef[(0, 0)][0] * p0 * b * p0
    for s, t in ((0, 1), (1, 0), (1, 1), (1, -1)):
        m_re, m_im = mat_mul(mat_mul(proj[s], (b, sp.zeros(3))), proj[t])
        cr, ci = coef[(s, t)]
        out += 2 * (cr * m_re - ci * m_im)
    return out


def _coefficient_steps(lam: sp.Symbol, th: sp.Symbol, inverse: bool) -> tuple[list, dict]:
    """Steps computing the phi (or psi), g and divided-difference values the blocks use;
    the values at real arguments are real and get no imaginary part."""
    zz = lam + sp.I * th
    vals = {
        "phi_a0": K.phi(-lam),
        "phi_ap": K.phi(-zz),
        "phi_dp": K.phi(-sp.I * th),
        "psi_a0": K.psi(-lam),
        "psi_ap": K.psi(-zz),
        "psi_dp": K.psi(-sp.I * th),
        "c00": g_phi(-lam),
        "c10": g_phi(-zz),
        "c01": phi_divided(-lam, -sp.I * th),
        "c11": phi_divided(-zz, -sp.I * th),
        "c1m": phi_divided(-zz, sp.I * th),
    }
    steps: list[K.Step] = []
    parts: dict[str, tuple] = {}
    for name, expr in vals.items():
        if name.startswith("psi" if not inverse else "phi"):
            continue
        if name in ("phi_a0", "psi_a0", "c00"):
            s = sp.Symbol(name, real=True)
            steps.append((s, expr))
            parts[name] = (s, sp.Integer(0))
            continue
        s = sp.Symbol(name)
        steps.append((s, expr))
        re_, im_ = sp.symbols(f"{name}_re {name}_im", real=True)
        steps += [(re_, sp.re(s)), (im_, sp.im(s))]
        parts[name] = (re_, im_)
    return steps, parts


def _spectral(parts: tuple, axis: sp.Expr, n: tuple) -> sp.Matrix:
    return K._spectral_matrix(axis, parts[0], parts[1], n)


def _jacobian_blocks(inverse: bool) -> tuple[tuple, list, sp.Matrix]:
    u, w, (lam,) = K._syms("u0:3"), K._syms("w0:3"), K._syms("lam")
    (th,) = K._syms("theta")
    steps, _, n = K._unit_axis(w, "n", norm=th)
    coef_steps, p = _coefficient_steps(lam, th, inverse)
    steps += coef_steps
    one = (sp.Integer(1), sp.Integer(0))
    c = {(0, 0): p["c00"], (0, 1): p["c01"], (1, 0): p["c10"], (1, 1): p["c11"]}
    c[(1, -1)] = p["c1m"]
    if not inverse:
        a_blk = _spectral(p["phi_ap"], p["phi_a0"][0], n)
        d_blk = _spectral(p["phi_dp"], sp.Integer(1), n)
        lam_col = K._spectral_apply(p["c00"][0], *p["c10"], n, u)
        x_blk = _divided_operator(c, n, u)
    else:
        a_blk = _spectral(p["psi_ap"], p["psi_a0"][0], n)
        d_blk = _spectral(p["psi_dp"], sp.Integer(1), n)
        psi_a = {0: (p["psi_a0"][0], sp.Integer(0)), 1: p["psi_ap"], -1: None}
        psi_d = {0: one, 1: p["psi_dp"], -1: (p["psi_dp"][0], -p["psi_dp"][1])}
        cc = {
            (s, t): tuple(-v for v in _cmul(_cmul(psi_a[s], val), psi_d[t]))
            for (s, t), val in c.items()
        }
        x_blk = _divided_operator(cc, n, u)
        ag = _cmul(p["psi_ap"], p["c10"])
        lam_col = [-v for v in K._spectral_apply(p["psi_a0"][0] * p["c00"][0], *ag, n, u)]
    jac = sp.zeros(7, 7)
    jac[:3, :3] = a_blk
    jac[:3, 3:6] = x_blk
    jac[3:6, 3:6] = d_blk
    for i in range(3):
        jac[i, 6] = lam_col[i]
    jac[6, 6] = 1
    return (*u, *w, th, lam), steps, jac


def _jacobian_kernel(inverse: bool) -> K.Kernel:
    inputs, steps, jac = _jacobian_blocks(inverse)
    what = "J_r(xi)^-1 = psi(-ad_xi)" if inverse else "J_r(xi) = phi(-ad_xi)"
    return K.Kernel(
        name="sim3_right_jacobian_inverse" if inverse else "sim3_right_jacobian",
        summary=f"{what}, 7x7 row major, theta = |w|.",
        source="derivations.jacobians (block-triangular spectral form)",
        inputs=inputs,
        steps=tuple(steps),
        outputs=tuple(jac[i, j] for i in range(7) for j in range(7)),
        output_names=tuple(f"j{i}{j}" for i in range(7) for j in range(7)),
    )


@functools.cache
def generated_kernels() -> tuple[K.Kernel, ...]:
    """The kernels of ``simlie/_generated/sim3_jacobians.py``, in file order."""
    branch = divided_branch()
    return (
        _g_kernel(branch),
        _divided_kernel(branch),
        _jacobian_kernel(inverse=False),
        _jacobian_kernel(inverse=True),
    )


# --- checks ------------------------------------------------------------------------------


def _mp_impl() -> dict:
    def ph(v: mp.mpc) -> mp.mpc:
        return mp.mpf(1) if v == 0 else mp.expm1(v) / v

    return {
        "phi": ph,
        "psi": lambda v: mp.mpf(1) if v == 0 else v / mp.expm1(v),
        "g_phi": lambda v: mp.mpf(1) / 2 if v == 0 else (ph(v) - 1) / v,
        "phi_divided": _dd_mp,
        "hypot": mp.hypot,
        "quotient": lambda a, b: a / b,
        "re": mp.re,
        "im": mp.im,
    }


def evaluate_mp(kernel: K.Kernel, args: list) -> list:
    """Run a kernel in mpmath arithmetic, scalar functions from their definitions."""
    env: dict = dict(zip(kernel.inputs, args, strict=True))
    impl = _mp_impl()

    def ev(expr: sp.Expr) -> mp.mpc:
        return sp.lambdify(list(env), expr, modules=[impl, "mpmath"])(*env.values())

    for step in kernel.steps:
        if isinstance(step, K.Branch):
            side = step.then_exprs if ev(step.cond) else step.else_exprs
            for target, expr in zip(step.targets, side, strict=True):
                env[target] = ev(expr)
        else:
            env[step[0]] = ev(step[1])
    return [ev(out) for out in kernel.outputs]


def ad_mp(xi: list) -> mp.matrix:
    """-ad_xi from the bracket of 4x4 matrices (independent of the block formulas)."""

    def hat(v: list) -> mp.matrix:
        u0, u1, u2, w0, w1, w2, lm = v
        return mp.matrix([[lm, -w2, w1, u0], [w2, lm, -w0, u1], [-w1, w0, lm, u2], [0, 0, 0, 0]])

    def vee(a: mp.matrix) -> list:
        return [a[0, 3], a[1, 3], a[2, 3], a[2, 1], a[0, 2], a[1, 0], a[0, 0]]

    x = hat(xi)
    cols = []
    for k in range(7):
        e = hat([mp.mpf(int(i == k)) for i in range(7)])
        cols.append(vee(x * e - e * x))
    return mp.matrix([[-cols[j][i] for j in range(7)] for i in range(7)])


def series_jacobian_mp(xi: list, terms: int = 120) -> mp.matrix:
    """sum_k (-ad)^k/(k+1)! by its definition (mpmath)."""
    m = ad_mp(xi)
    term, total = mp.eye(7), mp.eye(7)
    for k in range(1, terms):
        term = term * m / (k + 1)
        total += term
    return total


CHECK_POINTS = (
    (0.3, -0.7, 1.1, 0.5, -1.3, 2.2, 0.4),
    (1.0, 2.0, 3.0, 0.0, 0.0, 0.0, 0.0),
    (1.0, -2.0, 0.5, 0.0, 0.0, 0.0, 0.7),
    (1.0, -2.0, 0.5, 1e-3, -2e-3, 5e-4, 1e-3),
    (-0.4, 0.2, 0.9, 0.0, 0.0, 0.3, -2.5),
    (2.0, 1.0, -1.0, 0.1, 1.5, -2.6, 0.0),
)


def _near_switch_points() -> list[tuple]:
    r = divided_branch().radius
    out = []
    for f in (1 - 1e-9, 1 + 1e-9):
        for a in (0.3, 1.2, 2.5):
            lm, th = r * f * mp.cos(a), r * f * mp.sin(a)
            out.append((0.5, -1.0, 0.25, th * 0.6, 0.0, th * 0.8, lm))
    return out


def _check_against_series() -> str:
    worst = mp.mpf(0)
    kj, ki = generated_kernels()[2:4]
    with mp.workdps(50):
        for vals in (*CHECK_POINTS, *_near_switch_points()):
            xi = [mp.mpf(v) for v in vals]
            th = mp.sqrt(xi[3] ** 2 + xi[4] ** 2 + xi[5] ** 2)
            ref = series_jacobian_mp(xi)
            got = mp.matrix(7, 7)
            for k, v in enumerate(evaluate_mp(kj, [*xi[:6], th, xi[6]])):
                got[k // 7, k % 7] = mp.re(v)
            inv = mp.matrix(7, 7)
            for k, v in enumerate(evaluate_mp(ki, [*xi[:6], th, xi[6]])):
                inv[k // 7, k % 7] = mp.re(v)
            worst = max(worst, mp.mnorm(got - ref, 1) / mp.mnorm(ref, 1))
            worst = max(worst, mp.mnorm(inv * ref - mp.eye(7), 1))
    assert worst < mp.mpf(10) ** -40, worst
    return f"J_r and J_r^-1 J_r - I vs the 50-digit series: max {mp.nstr(worst, 3)}"


def _check_velocity_against_expm() -> str:
    """J_r(xi) eta == vee(exp(xi)^-1 d/dt exp(xi + t eta)) (mp.expm, mp.diff)."""
    kj = generated_kernels()[2]
    eta = [mp.mpf(v) for v in (0.2, -0.5, 0.1, 0.7, 0.3, -0.4, 0.25)]
    worst = mp.mpf(0)
    with mp.workdps(30):
        for vals in CHECK_POINTS[:3]:
            xi = [mp.mpf(v) for v in vals]

            def hat(v: list) -> mp.matrix:
                u0, u1, u2, w0, w1, w2, lm = v
                return mp.matrix(
                    [[lm, -w2, w1, u0], [w2, lm, -w0, u1], [-w1, w0, lm, u2], [0, 0, 0, 0]]
                )

            base = mp.inverse(mp.expm(hat(xi)))
            d = mp.matrix(4, 4)
            for i in range(4):
                for j in range(4):
                    d[i, j] = mp.diff(
                        lambda t, i=i, j=j, xi=xi: mp.expm(
                            hat([a + t * b for a, b in zip(xi, eta, strict=True)])
                        )[i, j],
                        0,
                    )
            body = base * d
            ref = [body[0, 3], body[1, 3], body[2, 3], body[2, 1], body[0, 2], body[1, 0]]
            ref.append(body[0, 0])
            th = mp.sqrt(xi[3] ** 2 + xi[4] ** 2 + xi[5] ** 2)
            jac = [mp.re(v) for v in evaluate_mp(kj, [*xi[:6], th, xi[6]])]
            got = [sum(jac[7 * i + j] * eta[j] for j in range(7)) for i in range(7)]
            worst = max(worst, max(abs(g - r) for g, r in zip(got, ref, strict=True)))
    assert worst < mp.mpf(10) ** -20, worst
    return f"J_r eta vs numerical derivative of mp.expm: max {mp.nstr(worst, 3)}"


def checks() -> list[Check]:
    """Derive the series branch and check the Jacobian kernels against their definition."""
    b = divided_branch()
    assert b.kappa_at_radius <= 2**KS.LOSS_BITS and b.remainder_at_radius <= float(KS.HALF_ULP)
    return [
        Check(
            "jacobian-divided-identity", "divided difference of phi", "derived", _check_identity()
        ),
        Check(
            "jacobian-divided-series",
            "series branch of phi[x, y]",
            "derived",
            f"{_check_series_coefficients(b.order)}; {b.order} total degrees for "
            f"max(|x|,|y|) <= {b.radius!r} (closed form loses > {KS.LOSS_BITS} bits below "
            f"{b.rho:.4g}; remainder {b.remainder_at_radius:.2e}, cancellation "
            f"{b.kappa_at_radius:.3g} at the switch)",
        ),
        Check(
            "jacobian-series", "J_r, J_r^-1 == series of -ad", "derived", _check_against_series()
        ),
        Check("jacobian-expm", "J_r == d exp", "derived", _check_velocity_against_expm()),
    ]
