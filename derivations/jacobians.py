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
import itertools
import math
from collections.abc import Callable

import mpmath as mp
import numpy as np
import sympy as sp

from derivations import kernel_series as KS
from derivations import kernels as K
from derivations._report import Check
from derivations.common import hat3
from derivations.common import lam as LAMBDA

#: Source lines of the generated file: the scalar functions it calls.
GENERATED_IMPORTS = "from simlie._generated.sim3 import phi, psi\n"

phi_divided = sp.Function("phi_divided")
g_phi = sp.Function("g_phi")

x_, y_ = sp.symbols("x y")


# --- the divided difference: identity, coefficients ---------------------------------------


def divided_coefficient(k: int) -> sp.Rational:
    """Coefficient of h_{k-1}(x, y) in phi[x, y]: 1/(k+1)! (from phi = sum z^k/(k+1)!)."""
    return sp.Rational(1, sp.factorial(k + 1))


def _check_identity() -> tuple[str, dict[str, str]]:
    """(e^y phi(x-y) - phi(y))/x == (phi(x) - phi(y))/(x - y), symbolically; the text
    and the LaTeX of the objects compared."""
    ph = sp.Lambda(x_, (sp.exp(x_) - 1) / x_)
    identity = (sp.exp(y_) * K.phi(x_ - y_) - K.phi(y_)) / x_
    definition = (K.phi(x_) - K.phi(y_)) / (x_ - y_)
    lhs, rhs = identity.subs(K.phi, ph), definition.subs(K.phi, ph)
    residual = sp.simplify(sp.expand(sp.powsimp(lhs - rhs)))
    assert residual == 0
    dd = phi_divided(x_, y_)
    latex = {
        "phi": sp.latex(sp.Eq(K.phi(x_), ph(x_))),
        "definition of phi[x, y] (divided difference)": sp.latex(sp.Eq(dd, definition)),
        "identity, derived (taken with |x| >= |y|)": sp.latex(sp.Eq(dd, identity)),
        "identity - definition, simplified": sp.latex(sp.Eq(lhs - rhs, residual, evaluate=False)),
    }
    return "phi[x, y] = (e^y phi(x - y) - phi(y))/x (symbolic)", latex


def _check_series_coefficients(order: int) -> tuple[str, dict[str, str]]:
    """The two-variable series is the Taylor expansion of phi[x, y] (symbolic, 8 orders);
    the text and the LaTeX of the series compared."""
    ph = (sp.exp(x_) - 1) / x_
    t = sp.Symbol("t")
    # phi[x, y] = int_0^1 int_0^s phi'' ... : compare via a common scaling x -> t x, y -> t y.
    dd = (ph - ph.subs(x_, y_)) / (x_ - y_)
    deg = min(order, 8)
    expansion = sp.series(dd.subs({x_: t * x_, y_: t * y_}), t, 0, deg)
    taylor = expansion.removeO()
    poly = _divided_polynomial(deg, x_, y_, horner=False).subs({x_: t * x_, y_: t * y_})
    assert sp.simplify(sp.expand(taylor - poly)) == 0
    shown = 4  # of the deg orders compared, the first few (each coefficient cancelled)
    head = sum(sp.factor(sp.cancel(taylor.coeff(t, k))) * t**k for k in range(shown))
    i, j, n = sp.symbols("i j N", integer=True, nonnegative=True)
    term = x_**i * y_**j / sp.factorial(i + j + 1)
    latex = {
        "series branch, N total degrees": sp.latex(
            sp.Eq(phi_divided(x_, y_), sp.Sum(term, (j, 0, n - 1 - i), (i, 0, n - 1)))
        ),
        f"Taylor expansion of phi[t x, t y] (sp.series, compared through t^{deg - 1}; "
        f"first {shown} orders)": sp.latex(head + sp.O(t**shown)),
    }
    return f"series == Taylor of phi[x, y] through total degree {deg - 1}", latex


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


def _pairs_np(lam: np.ndarray, th: np.ndarray) -> np.ndarray:
    """(2, F, n) complex: the (x, y) pairs the kernels evaluate at the given (lam, theta)
    arrays: the J_r coefficients (a_s, 0), (a_s, d_t), and the curvature's (a_s, a_t) and
    (o_s, o_t) (o_s = lam + i s theta, the eigenvalues of Omega; the grid of _pairs_at
    takes lam of both signs, so these are the (a_s, a_t) pairs too)."""
    zero = 0 * lam + 0j
    a0, ap, dp = -lam + 0j, -lam - 1j * th, -1j * th + 0 * lam
    o0, op, om = lam + 0j, lam + 1j * th, lam - 1j * th
    pairs = [(a0, zero), (ap, zero), (a0, dp), (ap, dp), (ap, -dp)]
    pairs += [(o0, o0), (o0, op), (op, op), (op, om)]
    return np.moveaxis(np.array(pairs), 1, 0)


def _dd_mp(x: mp.mpc, y: mp.mpc) -> mp.mpc:
    """phi[x, y] to the working precision (coincident points included): with |b| >= |s|
    the larger and smaller point, the series sum_k h_k(x, y)/(k+2)! for |b| < 1/8, else
    (e^s phi(b - s) - phi(s))/b (singular only at b = 0; loses under 2 digits for
    |b| >= 1/8)."""

    def ph(v: mp.mpc) -> mp.mpc:
        return mp.mpf(1) if v == 0 else mp.expm1(v) / v

    b, s = (x, y) if abs(x) >= abs(y) else (y, x)
    if abs(b) >= mp.mpf(1) / 8:
        return (mp.exp(s) * ph(b - s) - ph(s)) / b
    total, k, h1, h2, fact = mp.mpf(1) / 2, 0, mp.mpf(1), mp.mpf(1), mp.mpf(2)
    tiny = mp.mpf(10) ** (-mp.mp.dps - 5)
    while True:
        k += 1
        h1 = x * h1
        h2 = h1 + y * h2
        fact *= k + 2
        total += h2 / fact
        if (k + 1) * abs(b) ** k / fact < abs(total) * tiny:
            return total


def _pairs_at(r: float) -> np.ndarray:
    """(2, N) pairs of every family with max(|x|, |y|) = r, on a grid of directions."""
    a = np.pi * (np.arange(25) + 0.5) / 25
    lam = np.concatenate([r * np.cos(a), r * np.cos(a)])
    th = np.concatenate([r * np.sin(a), np.full(25, r)])
    pts = _pairs_np(lam, th).reshape(2, -1)
    return pts * (r / np.abs(pts).max(axis=0))


def _kappa_np(pts: np.ndarray) -> np.ndarray:
    """Cancellation of (e^s phi(b - s) - phi(s))/b with |b| >= |s|: terms / result
    (float64 series, ample for a ratio; the points have |.| <= 2)."""
    order = np.argsort(-np.abs(pts), axis=0, kind="stable")
    b, sm = np.take_along_axis(pts, order, axis=0)
    terms = np.abs(np.exp(sm) * _h_series_np((b - sm)[None], 80, 1))
    terms += np.abs(_h_series_np(sm[None], 80, 1))
    return terms / np.abs(b * _h_series_np(pts, 80, 2))


def _max_kappa(r: mp.mpf) -> mp.mpf:
    return mp.mpf(float(_kappa_np(_pairs_at(float(r))).max()))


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
    """min |phi[x, y]| over the pairs at 12 radii up to r (float64 series)."""
    values = [np.abs(_h_series_np(_pairs_at(float(r) * i / 12), 80, 2)).min() for i in range(1, 13)]
    return mp.mpf(float(min(values)))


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


# --- the directional derivative of J_r: second divided differences -----------------------
#
# N(xi, eta) = (D J_r(xi)[eta]) eta, the term of the body acceleration of exp(p(t)) that is
# quadratic in p' (a = J_r(p) p'' + N(p, p')).  With M = -ad_xi and E = -ad_eta, D phi(M)[E]
# is the upper-right 7x7 block of phi([[M, E], [0, M]]); that 14x14 matrix is block upper
# triangular with diagonal blocks A, D, 0, A, D, 0 (eigenvalues a_s, d_t, 0), so its blocks are
# sums over block paths of divided differences times P_s T P_t T' P_r (the resolvent
# expansion).  With A' = -(lam' I + [w']), D' = -[w'], B' = -[u'] the nonzero paths give
#
#   N_u = sum phi[a_s, a_t] P_s A' P_t u'
#       + sum (phi[a_s, d_t] P_s B' P_t + phi[a_s, d_t, d_r] P_s B P_t D' P_r
#              + phi[a_s, a_t, d_r] P_s A' P_t B P_r) w'
#       + (sum phi[a_s, 0] P_s u' + sum phi[a_s, a_t, 0] P_s A' P_t u) lam',
#   N_w = sum phi[d_s, d_t] P_s D' P_t w',          N_lam = 0.
#
# The second divided difference phi[x, y, w] = exp[x, y, w, 0] is evaluated, with |x| the
# largest of the three, through
#
#   phi[x, y, w] = (e^w phi[x - w, y - w] - phi[y, w]) / x
#
# (exp[x, y, w] = e^w exp[x - w, y - w, 0]), whose only removable singularity is x = 0, i.e.
# all three points near 0: confluent points elsewhere (lam -> 0 at any theta makes a_s = d_s)
# only reach the first divided difference, whose own kernel has its only singularity at 0
# too.  Near 0 the three-variable series sum_k h_k(x, y, w)/(k+3)! (h_k the complete
# symmetric polynomials, |h_k| <= C(k+2, 2) r^k) is used, order and switch derived like
# divided_branch: the closed form only where it loses <= LOSS_BITS bits on the triples the
# kernel evaluates, the series where its remainder bound is below half an ulp.

phi_divided2 = sp.Function("phi_divided2")
RADIUS2 = sp.Symbol("PHI_DIVIDED2_SERIES_RADIUS")
_S = (-1, 0, 1)


def _triple_families() -> list[tuple[str, int, int, int]]:
    """The triples the curvature kernels evaluate: ("add", s, t, r) is (a_s, d_t, d_r),
    ("aad", s, t, r) is (a_s, a_t, d_r), ("ooo", s, t, r) is (o_s, o_t, o_r) (the fit's
    translation kernel); conjugates (-s, -t, -r) left out."""
    out = []
    for kind in ("add", "aad", "ooo"):
        for s in _S:
            for t in _S:
                for r in _S:
                    if (s, t, r) >= (0, 0, 0):
                        out.append((kind, s, t, r))
    return out


def _triples_np(lam: np.ndarray, th: np.ndarray) -> np.ndarray:
    """(3, F, n) complex points of every family at the given (lam, theta) arrays."""
    pts = []
    for kind, s, t, r in _triple_families():
        a = lambda k: -lam - 1j * k * th  # noqa: E731
        d = lambda k: -1j * k * th + 0 * lam  # noqa: E731
        o = lambda k: lam + 1j * k * th  # noqa: E731
        if kind == "ooo":
            pts.append((o(s), o(t), o(r)))
            continue
        first, second = a(s), (d(t) if kind == "add" else a(t))
        pts.append((first, second, d(r)))
    return np.moveaxis(np.array(pts), 1, 0)


def _h_series_np(pts: np.ndarray, order: int, shift: int) -> np.ndarray:
    """sum_{k < order} h_k(points)/(k + shift)! (float64; the points have |.| <= 3)."""
    h = [np.ones_like(pts[0])]
    for _ in range(1, order):
        h.append(np.zeros_like(pts[0]))
    for x in pts:  # h_k(x_1..x_j) = h_k(x_1..x_{j-1}) + x_j h_{k-1}(x_1..x_j)
        for k in range(1, order):
            h[k] = h[k] + x * h[k - 1]
    return sum(h[k] / math.factorial(k + shift) for k in range(order))


def _second_divided_np(pts: np.ndarray) -> np.ndarray:
    """phi[x, y, w] by its (converging) series, 80 terms: exact to rounding for |.| <= 4."""
    return _h_series_np(pts, 80, 3)


def _kappa2_np(pts: np.ndarray) -> np.ndarray:
    """Cancellation of (e^w phi[x - w, y - w] - phi[y, w])/x, |x| the largest point."""
    order = np.argsort(-np.abs(pts), axis=0, kind="stable")
    x, y, w = np.take_along_axis(pts, order, axis=0)
    first = np.abs(np.exp(w) * _h_series_np(np.stack([x - w, y - w]), 80, 2))
    second = np.abs(_h_series_np(np.stack([y, w]), 80, 2))
    return (first + second) / np.abs(x * _second_divided_np(pts))


def _triples_at(r: float) -> np.ndarray:
    """Triples of every family with max |point| = r, on a grid of directions (lam, theta)."""
    a = np.pi * (np.arange(25) + 0.5) / 25
    lam = np.concatenate([r * np.cos(a), r * np.cos(a)])
    th = np.concatenate([r * np.sin(a), np.full(25, r)])
    pts = _triples_np(lam, th).reshape(3, -1)
    scale = r / np.abs(pts).max(axis=0)
    return pts * scale


def _max_kappa2(r: float) -> float:
    return float(_kappa2_np(_triples_at(r)).max())


def _min_divided2(r: float) -> float:
    return min(
        float(np.abs(_second_divided_np(_triples_at(r * i / 12))).min()) for i in range(1, 13)
    )


def _remainder2(order: int, r: float) -> float:
    """Tail sum_{k >= order} C(k+2, 2) r^k/(k+3)! relative to min |phi[x, y, w]|."""
    tail = mp.mpf(0)
    for k in range(order, order + 80):
        tail += mp.binomial(k + 2, 2) * mp.mpf(r) ** k / mp.factorial(k + 3)
    return float(tail / (mp.mpf(_min_divided2(r)) * 15 / 16))


def _largest_float(pred: Callable[[float], bool], lo: float, hi: float) -> float:
    assert pred(lo) and not pred(hi)
    for _ in range(30):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if pred(mid) else (lo, mid)
    return lo


@functools.cache
def divided2_branch() -> KS.SeriesBranch:
    """Series order and switch radius of phi[x, y, w] (same two criteria as divided_branch;
    kappa and the minimum of |phi[x, y, w]| in float64, which is ample for a ratio)."""
    limit = 2.0**KS.LOSS_BITS
    half = float(KS.HALF_ULP)
    rho = _largest_float(lambda r: _max_kappa2(r) > limit, 1e-3, 4.0)
    order = 1
    while _remainder2(order, rho) > half:
        order += 1
    radius = _largest_float(lambda r: _remainder2(order, r) <= half, rho, 2 * rho)
    return KS.SeriesBranch(
        name="phi_divided2",
        coefficients=tuple(sp.Rational(1, sp.factorial(k + 3)) for k in range(order)),
        radius=radius,
        rho=rho,
        kappa_at_radius=_max_kappa2(radius),
        remainder_at_radius=_remainder2(order, radius),
    )


def _h_series_sym(points: tuple, order: int) -> sp.Expr:
    """sum_{k < order} h_k(points)/(k+3)!, h_k by the recurrence over the points."""
    h: list[sp.Expr] = [sp.Integer(1)] + [sp.Integer(0)] * (order - 1)
    for x in points:
        for k in range(1, order):
            h[k] = h[k] + x * h[k - 1]
    return sum(h[k] * sp.Rational(1, sp.factorial(k + 3)) for k in range(order))


def _h_series_horner(points: tuple, order: int) -> sp.Expr:
    """The same polynomial as :func:`_h_series_sym`, evaluated without powers.

    ``sum_k c_k h_k(x, y, w) = sum_{a+b+d<order} c_{a+b+d} x^a y^b w^d``: with
    ``g_0(n) = c_n`` and ``g_j(n) = g_{j-1}(n) + p_j g_j(n+1)`` (Horner in each point in
    turn), the sum is ``g_3(0)``; 3 (order - 1) multiply-adds.
    """
    g: list[sp.Expr] = [sp.Rational(1, sp.factorial(k + 3)) for k in range(order)]
    for x in points:
        acc: list[sp.Expr] = [sp.Integer(0)] * order
        acc[-1] = g[-1]
        for n in range(order - 2, -1, -1):
            acc[n] = g[n] + x * acc[n + 1]
        g = acc
    return g[0]


def _check_horner_series(order: int) -> None:
    """The power-free form of the phi[x, y, w] series is the series (expanded, symbolic)."""
    x, y, w = sp.symbols("x y w")
    diff = sp.expand(_h_series_horner((x, y, w), order) - _h_series_sym((x, y, w), order))
    assert diff == 0, diff


def _divided2_kernel(branch: KS.SeriesBranch) -> K.Kernel:
    """phi[x, y, w]: the series for max |.| <= radius, the identity about the largest else."""
    x, y, w, f = sp.symbols("x y w f")
    b1, o1, big, m1, m2 = sp.symbols("b1 o1 big m1 m2")
    ax, ay, aw, ab = sp.symbols("abs_x abs_y abs_w abs_b", real=True)
    closed = K.quotient(sp.exp(m2) * phi_divided(big - m2, m1 - m2) - phi_divided(m1, m2), big)
    return K.Kernel(
        name="phi_divided2_wide",
        summary=f"phi[x, y, w], series for max(|x|, |y|, |w|) <= {RADIUS2}.",
        source="derivations.jacobians.divided2_branch",
        inputs=(x, y, w),
        steps=(
            (ax, sp.Abs(x)),
            (ay, sp.Abs(y)),
            (aw, sp.Abs(w)),
            K.Branch(sp.Ge(ax, ay), (b1, o1, ab), (x, y, ax), (y, x, ay)),
            K.Branch(sp.Ge(ab, aw), (big, m1, m2), (b1, o1, w), (w, b1, o1)),
            K.Branch(
                sp.And(sp.Le(ab, RADIUS2), sp.Le(aw, RADIUS2)),
                (f,),
                (_h_series_horner((big, m1, m2), branch.order),),
                (closed,),
            ),
        ),
        outputs=(f,),
        output_names=("f",),
        constants={RADIUS2.name: branch.radius},
    )


#: Order of the short series of phi[x, y, w] (a speed choice: its radius, derived below,
#: covers chart steps of up to about 0.7 rad, typical of keyframe sequences; the full
#: series has order 25 for radius 2.36).
LOW_ORDER2 = 16
RADIUS2_LOW = sp.Symbol("PHI_DIVIDED2_LOW_ORDER_RADIUS")
phi_divided2_wide = sp.Function("phi_divided2_wide")


@functools.cache
def divided2_low_radius() -> float:
    """Largest radius where the order-LOW_ORDER2 series of phi[x, y, w] has its remainder
    bound below half an ulp (the criterion of the full series' own switch)."""
    half = float(KS.HALF_ULP)
    return _largest_float(
        lambda r: _remainder2(LOW_ORDER2, r) <= half, 1e-3, divided2_branch().radius
    )


def _divided2_tier_kernel() -> K.Kernel:
    """phi[x, y, w]: the order-LOW_ORDER2 series within its radius (the points as given:
    the series is symmetric), else :func:`_divided2_kernel` (order 25, or the identity)."""
    x, y, w, f = sp.symbols("x y w f")
    ax, ay, aw = sp.symbols("abs_x abs_y abs_w", real=True)
    return K.Kernel(
        name="phi_divided2",
        summary=(
            f"phi[x, y, w]: a series of order {LOW_ORDER2} for max(|x|, |y|, |w|) <= "
            f"{RADIUS2_LOW}, else phi_divided2_wide."
        ),
        source="derivations.jacobians.divided2_low_radius",
        inputs=(x, y, w),
        steps=(
            (ax, sp.Abs(x)),
            (ay, sp.Abs(y)),
            (aw, sp.Abs(w)),
            K.Branch(
                sp.And(sp.Le(ax, RADIUS2_LOW), sp.Le(ay, RADIUS2_LOW), sp.Le(aw, RADIUS2_LOW)),
                (f,),
                (_h_series_horner((x, y, w), LOW_ORDER2),),
                (phi_divided2_wide(x, y, w),),
            ),
        ),
        outputs=(f,),
        output_names=("f",),
        constants={RADIUS2_LOW.name: divided2_low_radius()},
    )


# --- coincident points: phi[z, z] = phi'(z) and phi[z, z, z] = phi''(z)/2 ----------------
#
# The divided differences at one point repeated are functions of one variable: the series
# above with every point equal (h_k(z, z) = (k + 1) z^k, h_k(z, z, z) = C(k + 2, 2) z^k, so
# one Horner pass of the same order instead of two or three), and the identities above with
# equal points, (e^z - phi(z))/z and (e^z phi[0, 0] - phi[z, z])/z, phi[0, 0] = 1/2.  The
# orders and switch radii are those of phi[x, y] and phi[x, y, w]: their derivations cover
# every pair and triple the kernels evaluate, the coincident ones included (the bound
# |h_k| <= C(k + d - 1, d - 1) r^k is attained there).

phi_confluent = sp.Function("phi_confluent")
phi_confluent2 = sp.Function("phi_confluent2")
phi_confluent2_wide = sp.Function("phi_confluent2_wide")


def _confluent_series(points: int, order: int, z: sp.Expr) -> sp.Expr:
    """sum_{k < order} h_k(z, ..., z)/(k + points)! (points = 2 or 3), Horner in z."""
    coefficients = [
        sp.binomial(k + points - 1, points - 1) / sp.factorial(k + points) for k in range(order)
    ]
    return sp.horner(sum(c * z**k for k, c in enumerate(coefficients)), wrt=z)


def _check_confluent_series() -> None:
    """The one-variable series are the two- and three-point series at equal points."""
    z = sp.Symbol("z")
    order, order2 = divided_branch().order, divided2_branch().order
    pair = _divided_polynomial(order, z, z, horner=False)
    assert sp.expand(_confluent_series(2, order, z) - pair) == 0
    for n in (order2, LOW_ORDER2):
        assert sp.expand(_confluent_series(3, n, z) - _h_series_sym((z, z, z), n)) == 0


def _one_point_kernel(
    name: str,
    summary: str,
    source: str,
    radius: tuple[sp.Symbol, float],
    series: Callable,
    closed: Callable,
) -> K.Kernel:
    """A kernel f(z): ``series(z)`` for |z| <= radius, else ``closed(z)``."""
    z, f = sp.Symbol("z"), sp.Symbol("f")
    return K.Kernel(
        name=name,
        summary=f"{summary}, series for |z| <= {radius[0]}.",
        source=source,
        inputs=(z,),
        steps=(K.Branch(sp.Le(sp.Abs(z), radius[0]), (f,), (series(z),), (closed(z),)),),
        outputs=(f,),
        output_names=("f",),
        constants={radius[0].name: radius[1]},
    )


def _confluent_kernels() -> tuple[K.Kernel, ...]:
    """phi_confluent (phi[z, z]), phi_confluent2_wide and phi_confluent2 (phi[z, z, z], two
    series tiers as phi_divided2 and phi_divided2_wide)."""
    branch, branch2 = divided_branch(), divided2_branch()
    pair = _one_point_kernel(
        "phi_confluent",
        "phi[z, z] = phi'(z)",
        "derivations.jacobians.divided_branch (coincident points)",
        (RADIUS, branch.radius),
        lambda v: _confluent_series(2, branch.order, v),
        lambda v: K.quotient(sp.exp(v) - K.phi(v), v),
    )
    wide = _one_point_kernel(
        "phi_confluent2_wide",
        "phi[z, z, z] = phi''(z)/2",
        "derivations.jacobians.divided2_branch (coincident points)",
        (RADIUS2, branch2.radius),
        lambda v: _confluent_series(3, branch2.order, v),
        lambda v: K.quotient(sp.exp(v) / 2 - phi_confluent(v), v),
    )
    tiers = _one_point_kernel(
        "phi_confluent2",
        f"phi[z, z, z]: order {LOW_ORDER2} (else phi_confluent2_wide)",
        "derivations.jacobians.divided2_low_radius (coincident points)",
        (RADIUS2_LOW, divided2_low_radius()),
        lambda v: _confluent_series(3, LOW_ORDER2, v),
        phi_confluent2_wide,
    )
    return pair, wide, tiers


class _Coefficients:
    """Steps computing each divided difference once; a conjugate key reuses (re, -im)."""

    def __init__(self, lam: sp.Symbol, th: sp.Symbol) -> None:
        self.lam, self.th = lam, th
        # d_0 = 0 must reach the scalar kernels as an array (they index by masks): a
        # branch with equal sides is the generator's way to allocate it.
        self.zero = sp.Symbol("zero", real=True)
        self.steps: list[K.Step] = [
            K.Branch(sp.Ge(th, 0), (self.zero,), (sp.Integer(0),), (sp.Integer(0),))
        ]
        self.parts: dict[tuple, tuple] = {}

    def point(self, kind: str, s: int) -> sp.Expr:
        """a_s = -lam - i s theta, d_s = -i s theta (of -ad), o_s = lam + i s theta (of
        Omega = lam I + [w])."""
        if kind == "d" and s == 0:
            return self.zero
        if kind == "o":
            return self.lam + sp.I * s * self.th
        return (-self.lam if kind == "a" else 0) - sp.I * s * self.th

    def get(self, key: tuple) -> tuple:
        """key = tuple of (kind, s) points, kind 'a' (a_s) or 'd' (d_s)."""
        key = tuple(sorted(key))
        conj = tuple(sorted((k, -s) for k, s in key))
        if key in self.parts:
            return self.parts[key]
        if conj in self.parts:
            re_, im_ = self.parts[conj]
            return (re_, -im_)
        name = "c_" + "".join(f"{k}{'m0p'[s + 1]}" for k, s in key)
        pts = [self.point(k, s) for k, s in key]
        if len(set(key)) == 1:  # one point repeated: the one-variable kernels
            value = (phi_confluent if len(pts) == 2 else phi_confluent2)(pts[0])
        else:
            value = (phi_divided if len(pts) == 2 else phi_divided2)(*pts)
        c = sp.Symbol(name)
        re_, im_ = sp.symbols(f"{name}_re {name}_im", real=True)
        self.steps += [(c, value), (re_, sp.re(c)), (im_, sp.im(c))]
        self.parts[key] = (re_, im_)
        return self.parts[key]


class _Vectors:
    """Intermediate complex 3-vectors of the contraction, each assigned once (shared)."""

    def __init__(self, n: tuple) -> None:
        self.n = sp.Matrix(n)
        self.steps: list[K.Step] = []
        self.cache: dict[tuple, sp.Matrix] = {}

    def _store(self, key: tuple, expr: sp.Matrix) -> sp.Matrix:
        syms = sp.symbols(f"v{len(self.cache)}_0:3")
        self.steps += [(sym, e) for sym, e in zip(syms, expr, strict=True)]
        self.cache[key] = sp.Matrix(syms)
        return self.cache[key]

    def proj(self, s: int, key: tuple, v: sp.Matrix) -> sp.Matrix:
        """P_s v: P_0 = n n^T, P_+- = (I - n n^T -+ i [n])/2."""
        k = ("P", s, key)
        if k not in self.cache:
            along = self.n * self.n.dot(v)
            expr = along if s == 0 else ((v - along) - s * sp.I * self.n.cross(v)) / 2
            self._store(k, expr)
        return self.cache[k]

    def apply(self, name: str, mat: sp.Matrix, key: tuple, v: sp.Matrix) -> sp.Matrix:
        k = (name, key)
        if k not in self.cache:
            self._store(k, mat * v)
        return self.cache[k]


def _chain(coef: _Coefficients, vecs: _Vectors, keys: Callable, mats: tuple, v: tuple) -> sp.Matrix:
    """sum over (s, t[, r]) of c P_s T1 P_t [T2 P_r] v, conjugate pairs as 2 Re; mats and v
    are (name, matrix) pairs so shared partial products are computed once."""
    depth = len(mats) + 1
    total = sp.zeros(3, 1)
    for idx in itertools.product(_S, repeat=depth):
        neg = tuple(-i for i in idx)
        if neg < idx:
            continue  # the conjugate partner, counted as 2 Re of this term
        key: tuple = (v[0],)
        vec = vecs.proj(idx[-1], key, v[1])
        key = (idx[-1], *key)
        for (name, mat), s in zip(mats[::-1], idx[-2::-1], strict=True):
            vec = vecs.apply(name, mat, key, vec)
            key = (name, *key)
            vec = vecs.proj(s, key, vec)
            key = (s, *key)
        re_, im_ = coef.get(keys(*idx))
        weight = 1 if neg == idx else 2
        total += weight * vec.applyfunc(lambda e, re_=re_, im_=im_: (re_ + sp.I * im_) * e)
    return total


class _CurvatureTerms:
    """The pieces of N(xi, eta) = (D J_r(xi)[eta]) eta, one _chain each (see above), over one
    shared set of divided-difference coefficients; a kernel built from them gets its own
    unit-axis and intermediate-vector steps."""

    def __init__(self) -> None:
        self.u, self.w = K._syms("u0:3"), K._syms("w0:3")
        (self.lam,), (self.th,) = K._syms("lam"), K._syms("theta")
        self.e = K._syms("e0:7")
        self.coef = _Coefficients(self.lam, self.th)

    def start(self) -> tuple[list, _Vectors]:
        steps, _, n = K._unit_axis(self.w, "n", norm=self.th)
        return list(steps), _Vectors(n)

    def operators(self) -> dict[str, tuple[str, sp.Matrix]]:
        """A' = -(lam' I + [w']), D' = -[w'] (eta's parts) and B = -[u] (xi's)."""
        e = self.e
        return {
            "Ap": ("Ap", -(e[6] * sp.eye(3) + hat3(e[3:6]))),
            "Dp": ("Dp", -hat3(e[3:6])),
            "B": ("B", -hat3(self.u)),
        }

    def u_linear(self, vecs: _Vectors, du: tuple[str, sp.Matrix], bp: tuple) -> sp.Matrix:
        """The terms of N_u linear in u' (u' as the vector du and inside B' = bp)."""
        c, op, dl = self.coef, self.operators(), self.e[6]
        dw = ("dw", sp.Matrix(self.e[3:6]))
        out = _chain(c, vecs, lambda s, t: (("a", s), ("a", t)), (op["Ap"],), du)
        out += _chain(c, vecs, lambda s, t: (("a", s), ("d", t)), (bp,), dw)
        out += dl * _chain(c, vecs, lambda s: (("a", s), ("d", 0)), (), du)
        return out

    def u_rest(self, vecs: _Vectors) -> sp.Matrix:
        """The terms of N_u free of u' (quadratic in (w', lam'))."""
        c, op, dl = self.coef, self.operators(), self.e[6]
        dw, vu = ("dw", sp.Matrix(self.e[3:6])), ("u", sp.Matrix(self.u))
        keys3 = lambda s, t, r: (("a", s), ("d", t), ("d", r))  # noqa: E731
        out = _chain(c, vecs, keys3, (op["B"], op["Dp"]), dw)
        out += _chain(
            c, vecs, lambda s, t, r: (("a", s), ("a", t), ("d", r)), (op["Ap"], op["B"]), dw
        )
        out += dl * _chain(c, vecs, lambda s, t: (("a", s), ("a", t), ("d", 0)), (op["Ap"],), vu)
        return out

    def w_part(self, vecs: _Vectors) -> sp.Matrix:
        """N_w, quadratic in w'."""
        dw = ("dw", sp.Matrix(self.e[3:6]))
        keys = lambda s, t: (("d", s), ("d", t))  # noqa: E731
        return _chain(self.coef, vecs, keys, (self.operators()["Dp"],), dw)

    def parts(self) -> tuple[sp.Symbol, ...]:
        return tuple(p for pair in self.coef.parts.values() for p in pair)


def _rotation_real_form(terms: _CurvatureTerms) -> tuple[list, list[sp.Expr]]:
    """N_w in real form: steps and the 3 outputs.

    N_w(b) (b = w') is quadratic in b and equivariant under rotations about the axis n, so
    it is ``k1 (n.b) n x b + k2 (n.b)^2 n + k3 (n.b) b + k4 |b|^2 n`` (the plane part of a
    quadratic equivariant map is (n.b) times a linear one, the axial part a combination of
    (n.b)^2 and |b|^2).  The k's are read off the spectral chain at n = e_3, and the form
    is asserted to equal the chain there, symbolically; at general n the check
    ``jacobian-curvature-split`` compares the kernels numerically.
    """
    steps, vecs = terms.start()
    chain = terms.w_part(vecs)
    env: dict = {}
    for target, expr in vecs.steps:
        env[target] = expr.xreplace(env)
    axis = dict(zip(K._syms("n0:3"), (0, 0, 1), strict=True))
    at_e3 = [sp.expand(sp.re(sp.expand(c.xreplace(env).xreplace(axis)))) for c in chain]
    b0, b1, b2 = terms.e[3:6]
    k1 = -at_e3[0].coeff(b1).coeff(b2)
    k3 = at_e3[0].coeff(b0).coeff(b2)
    k4 = at_e3[2].coeff(b0, 2)
    k2 = at_e3[2].coeff(b2, 2) - k3 - k4
    form = [
        -k1 * b2 * b1 + k3 * b2 * b0,
        k1 * b2 * b0 + k3 * b2 * b1,
        (k2 + k3) * b2**2 + k4 * (b0**2 + b1**2 + b2**2),
    ]
    assert all(sp.expand(f - c) == 0 for f, c in zip(form, at_e3, strict=True))
    ks = sp.symbols("k1:5", real=True)
    n, b = sp.Matrix(K._syms("n0:3")), sp.Matrix(terms.e[3:6])
    nb, bb = sp.symbols("nb bb", real=True)
    steps += [*zip(ks, (k1, k2, k3, k4), strict=True), (nb, n.dot(b)), (bb, b.dot(b))]
    out = ks[0] * nb * n.cross(b) + (ks[1] * nb**2 + ks[3] * bb) * n + ks[2] * nb * b
    return steps, list(out)


def _rotation_jacobian(terms: _CurvatureTerms, steps: list, rot: list) -> tuple[list, list]:
    """d N_w / d b (b = w'), row major, from the real form of :func:`_rotation_real_form`:
    its (n.b) and |b|^2 steps substituted, then differentiated (N_w is quadratic in b, so
    N_w(b + d) - N_w(b - d) = 2 (d N_w / d b) d exactly; checked in
    jacobian-curvature-split).  The fit's chord iteration preconditions with it."""
    nb, bb = sp.symbols("nb bb", real=True)
    n, b = sp.Matrix(K._syms("n0:3")), sp.Matrix(terms.e[3:6])
    sub = {nb: n.dot(b), bb: b.dot(b)}
    out = [sp.diff(c.xreplace(sub), bj) for c in rot for bj in terms.e[3:6]]
    kept = [st for st in steps if isinstance(st, K.Branch) or st[0] not in sub]
    return kept, out


# --- the fit's translation part, from the 4x4 representation ----------------------------
#
# exp(xi) = [[M, F u], [0, 1]] with Omega = lam I + [w], M = exp(Omega) and F = phi(Omega)
# (= V).  Along p(t) the body velocity's u part is eta_u = M^-1 (F' u + F u'), so
#
#   eta_u' = -Omega_eta eta_u + M^-1 (F'' u + 2 F' u' + F u''),
#
# Omega_eta = M^-1 M' = eta_lam I + [eta_w] (the body velocity's rotation part).  With
# E = Omega' = lam' I + [w'], F' = D phi(Omega)[E] and F'' = D^2 phi(Omega)[E, E] +
# D phi(Omega)[Omega'']; the terms in p'' make up J_r p'', so N_u, the u part of
# (D J_r(p)[p']) p', is
#
#   N_u = -Omega_eta eta_u + 2 M^-1 (K u + D u'),
#   D = D phi(Omega)[E] = sum phi[o_s, o_t] P_s E P_t,
#   K = D^2 phi(Omega)[E, E] / 2 = sum phi[o_s, o_t, o_r] P_s E P_t E P_r
#
# (Daleckii-Krein in the eigenbasis of Omega, eigenvalues o_s = lam + i s theta, projectors
# P_s as above).  As eta_u = J_uu u' + M^-1 D u (J_uu = M^-1 F = sum phi(-o_s) P_s), N_u is
# affine in u':
#
#   N_u = L u' + n_0,   L = 2 M^-1 D - Omega_eta J_uu,   n_0 = 2 M^-1 K u - Omega_eta M^-1 D u.
#
# The divided differences are at the three points o_s; D and K u keep only their nonzero
# blocks (below), which take 3 pairs and 5 triples, against the 33 divided differences at
# the six eigenvalues of -ad that the contraction uses.  M^-1 = sum e^{-o_s} P_s is not
# applied as a matrix: each coefficient of M^-1 D and M^-1 K u is e^{-o_s} times that of D
# or K u, s the term's leftmost projector (one rounding per coefficient instead of a 3x3
# product after the sums; :class:`_LeftWeighted`).  Checked against the contraction
# (jacobian-curvature-split, 50 digits).


def _d_real_form(
    coef: _Coefficients, n: tuple, e: tuple, left: _LeftWeighted | None = None
) -> sp.Matrix:
    """D = D phi(Omega)[E] (E = lam' I + [w'], q = w') in real form.

    With |n| = 1, [n] P_t = i t P_t and [q_perp] (q_perp = q - (n.q) n) maps the axis to
    the plane and the plane to the axis, so of sum phi[o_s, o_t] P_s E P_t only the
    diagonal terms (lam' I + (n.q) [n]) and the axis-plane terms of [q_perp] remain:

        D = lam' S(phi[o_s, o_s]) + (n.q) (-Im c_pp (I - n n^T) + Re c_pp [n])
            + n (Re c_0p m + Im c_0p q_perp)^T + (Im c_0p q_perp - Re c_0p m) n^T
            + Re c_pp (1 - n.n) [q],

    S(f) = f_0 n n^T + Re f_+ (I - n n^T) + Im f_+ [n], m = n x q, c_pp = phi[o_+, o_+],
    c_0p = phi[o_0, o_+].  At theta = 0 the axis n is 0 (as :func:`K._unit_axis` makes it),
    all points coincide and the last term gives phi'(lam) [q].  phi[o_+, o_-] does not
    enter.  With ``left`` (:class:`_LeftWeighted`) each coefficient is the product w_s c
    for s the term's leftmost projector P_s: the form of S(w) D.  Asserted equal to the
    spectral sum (:func:`_check_real_forms`).
    """
    nv, q = sp.Matrix(n), sp.Matrix(e[3:6])
    cf = left or (lambda s, key, real=False: coef.get(key))
    c00, _ = cf(0, (("o", 0), ("o", 0)), real=True)
    pr, pi = cf(1, (("o", 1), ("o", 1)))
    zr0, zi0 = cf(0, (("o", 0), ("o", 1)))  # the axis-row term P_0 Q P_+
    zrp, zip_ = cf(1, (("o", 0), ("o", 1)))  # the axis-column term P_+ Q P_0
    nq = nv.dot(q)
    m, qp = nv.cross(q), q - nq * nv
    plane = sp.eye(3) - nv * nv.T
    return (
        e[6] * K._spectral_matrix(c00, pr, pi, n)
        + nq * (-pi * plane + pr * hat3(n))
        + nv * (zr0 * m + zi0 * qp).T
        + (zip_ * qp - zrp * m) * nv.T
        + pr * (1 - nv.dot(nv)) * hat3(e[3:6])
    )


class _LeftWeighted:
    """Coefficients premultiplied by the weight of a term's leftmost projector: for the
    term P_s X with coefficient c, ``w_s c`` (w_0 real, w_-s = conj w_s), each product a
    step of its own, so that S(w) times a real form (S as in :func:`_d_real_form`) is the
    same form with these coefficients and costs no matrix product.  With w_s = e^{-o_s},
    S(w) = M^-1 = exp(-Omega)."""

    def __init__(self, coef: _Coefficients, w0: sp.Expr, w_re: sp.Expr, w_im: sp.Expr) -> None:
        self.coef, self.w = coef, {0: (w0, sp.Integer(0)), 1: (w_re, w_im), -1: (w_re, -w_im)}
        self.steps: list[K.Step] = []
        self.parts: dict[tuple, tuple] = {}

    def __call__(self, s: int, key: tuple, real: bool = False) -> tuple:
        """(re, im) of w_s c_key; ``real``: only the real part is used (im is 0)."""
        c = self.coef.get(key)
        if (s, c, real) not in self.parts:
            name = f"{c[0].name.removesuffix('_re')}_l{'m0p'[s + 1]}"
            re_, im_ = sp.symbols(f"{name}_re {name}_im", real=True)
            product = _cmul(self.w[s], c)
            self.steps.append((re_, product[0]))
            if real:
                im_ = sp.Integer(0)
            else:
                self.steps.append((im_, product[1]))
            self.parts[(s, c, real)] = (re_, im_)
        return self.parts[(s, c, real)]


def _k_structured(
    coef: _Coefficients, n: tuple, e: tuple, u: tuple, left: _LeftWeighted | None = None
) -> sp.Matrix:
    """K u = sum phi[o_s, o_t, o_r] P_s E P_t E P_r u with only its nonzero blocks.

    Split E = Delta + Q, Delta = lam' I + (n.q) [n] (P_s Delta = e_s P_s, e_s = lam' + i s
    (n.q)) and Q = [q_perp], which maps the axis to the plane and back (|n| = 1).  Then
    P_s E P_t is e_s P_s for s = t and P_s Q P_t for {s, t} = {0, +-}, else 0, and

        K u = sum_s c_sss e_s^2 u_s + sum_{{s, r} = {0, +-}} (e_s c_ssr + e_r c_srr) P_s Q u_r
              + sum_{s, r in +-} c_s0r P_s Q P_0 Q u_r + sum_{t in +-} c_0t0 P_0 Q P_t Q u_0,

    u_s = P_s u; conjugate terms as 2 Re.  phi[o_+, o_+, o_-] does not enter.  At theta = 0
    (n = 0) every point is lam, the projector sums give c q_lam^2 u, and the last term,
    zero for |n| = 1, adds the rest of c E^2 u.  ``left`` as for :func:`_d_real_form`.
    Asserted equal to the spectral sum (:func:`_check_real_forms`).
    """
    nv, q, uv = sp.Matrix(n), sp.Matrix(e[3:6]), sp.Matrix(u)
    ql, nq = e[6], nv.dot(q)
    qp = q - nq * nv

    def p0(y: sp.Matrix) -> sp.Matrix:
        return nv * nv.dot(y)

    def pp(y: sp.Matrix) -> sp.Matrix:
        return ((y - p0(y)) - sp.I * nv.cross(y)) / 2

    def pm(y: sp.Matrix) -> sp.Matrix:
        return ((y - p0(y)) + sp.I * nv.cross(y)) / 2

    def cq(y: sp.Matrix) -> sp.Matrix:
        return qp.cross(y)

    cf = left or (lambda s, key, real=False: coef.get(key))

    def c(s: int, *idx: int) -> sp.Expr:
        """The coefficient of points idx in a term whose leftmost projector is P_s."""
        re_, im_ = cf(s, tuple(("o", i) for i in idx), real=not any(idx))
        return re_ + sp.I * im_

    ep = ql + sp.I * nq
    u0, up = p0(uv), pp(uv)
    axial = c(0, 0, 0, 0) * ql**2 * u0  # the real s = t = r = 0 term: halved for the 2 Re
    terms = (
        axial / 2
        + c(1, 1, 1, 1) * ep**2 * up
        + (ql * c(0, 0, 0, 1) + ep * c(0, 0, 1, 1)) * p0(cq(up))
        + (ep * c(1, 0, 1, 1) + ql * c(1, 0, 0, 1)) * pp(cq(u0))
        + c(1, 0, 1, 1) * pp(cq(p0(cq(up))))
        + c(-1, -1, 0, 1) * pm(cq(p0(cq(up))))
        + c(0, 0, 0, 1) * p0(cq(pp(cq(u0))))
    )
    degenerate = (
        sp.re(c(1, 1, 1, 1)) * (1 - nv.dot(nv)) * (2 * ql * q.cross(uv) + q.cross(q.cross(uv)))
    )
    return 2 * terms.applyfunc(sp.re) + degenerate


def _check_real_forms(terms: _CurvatureTerms) -> None:
    """The forms of D and K u with only their nonzero blocks equal the spectral sums
    sum phi[o_s, o_t] P_s E P_t and sum phi[o_s, o_t, o_r] P_s E P_t E P_r u, symbolically:
    at n = e_3 for every (q, lam', u) and coefficient values (both sides are covariant
    under rotations, so this is every unit n), and at n = 0 with the coefficients of
    coincident points (theta = 0: every divided difference real and equal); and the
    left-weighted forms (:class:`_LeftWeighted`) equal S(w) times the sums, for free
    weights (equal and real at n = 0)."""
    coef = _Coefficients(terms.lam, terms.th)
    n_syms = K._syms("n0:3")
    vecs = _Vectors(n_syms)
    big_e = ("E", terms.e[6] * sp.eye(3) + hat3(terms.e[3:6]))
    pairs = lambda s, t: (("o", s), ("o", t))  # noqa: E731
    triples = lambda s, t, r: (("o", s), ("o", t), ("o", r))  # noqa: E731
    cols = [
        _chain(coef, vecs, pairs, (big_e,), (f"x{j}", sp.Matrix([int(i == j) for i in range(3)])))
        for j in range(3)
    ]
    k_chain = _chain(coef, vecs, triples, (big_e, big_e), ("u", sp.Matrix(terms.u)))
    d_chain = sp.Matrix.hstack(*cols)
    # The left-weighted forms against S(w) times the sums, weights free.
    w0, w_re, w_im = sp.symbols("w0 w_re w_im", real=True)
    left = _LeftWeighted(coef, w0, w_re, w_im)
    s_w = K._spectral_matrix(w0, w_re, w_im, n_syms)
    d_left = _d_real_form(coef, n_syms, terms.e, left) * sp.eye(3)
    k_left = _k_structured(coef, n_syms, terms.e, terms.u, left)
    products = dict(left.steps)
    forms = (
        (d_chain, _d_real_form(coef, n_syms, terms.e)),
        (k_chain, _k_structured(coef, n_syms, terms.e, terms.u)),
        (s_w * d_chain, d_left.xreplace(products)),
        (s_w * k_chain, k_left.xreplace(products)),
    )
    for axis in ((0, 0, 1), (0, 0, 0)):
        sub: dict = dict(zip(n_syms, axis, strict=True))
        if not any(axis):
            (c0,) = coef.parts[(("o", 0), ("o", 0))][:1]
            (c1,) = coef.parts[(("o", 0), ("o", 0), ("o", 0))][:1]
            for key, (re_, im_) in coef.parts.items():
                sub[re_], sub[im_] = (c0 if len(key) == 2 else c1), 0
            sub[w_re], sub[w_im] = w0, 0  # every weight e^{-lam} at theta = 0
        env = dict(sub)
        for target, expr in vecs.steps:  # the chain's vectors at this axis
            env[target] = sp.expand(expr.xreplace(env))
        for chain, form in forms:
            diff = chain.xreplace(env) - form.xreplace(sub)
            assert all(sp.expand(sp.re(sp.expand(x))) == 0 for x in diff), (axis, diff)


def _spectral_values(name: str) -> tuple[sp.Expr, sp.Symbol, sp.Symbol]:
    """(axis value, Re, Im of the plane value) of a function of Omega or [w] as the fit
    coefficients name them: ``<f>_a0``, ``<f>_ap_re``, ``<f>_ap_im`` for f(-o_s) (o_s =
    lam + i s theta), and 1, ``<f>_dp_re``, ``<f>_dp_im`` for f(-i s theta), f = phi, psi."""
    axis = sp.Integer(1) if name.endswith("_d") else sp.Symbol(f"{name}0", real=True)
    return (axis, *sp.symbols(f"{name}p_re {name}p_im", real=True))


#: phi(-lam), Re and Im phi(-lam - i theta): the fit-coefficient kernel's outputs that make
#: J_uu = sum phi(-o_s) P_s in the translation kernel.
_PHI_A = _spectral_values("phi_a")
#: The right Jacobian's diagonal blocks: J_uu = phi(-Omega) = sum phi(-o_s) P_s, J_ww =
#: phi(-[w]) = sum phi(-i s theta) P_s (phi(0) = 1 on the axis), and their inverses, psi
#: (= 1/phi) at the same points (J_r is block triangular with these diagonal blocks).
_DIAGONAL_BLOCKS = {
    "juu": ("phi_a", K.phi),
    "juu_inv": ("psi_a", K.psi),
    "jww": ("phi_d", K.phi),
    "jww_inv": ("psi_d", K.psi),
}


def _translation_affine(terms: _CurvatureTerms, coef: _Coefficients) -> tuple[list, list, tuple]:
    """Steps, the outputs (L row major, n_0, then J_ur (w', lam'), which the fit needs as
    well) and the body-velocity inputs of the fit's translation kernel (see above); its
    coefficients go to ``coef``."""
    steps, _ = terms.start()
    e, n = terms.e, sp.Matrix(K._syms("n0:3"))
    b = K._syms("b3:7")
    ex, ct, st = sp.symbols("exp_mlam cos_theta sin_theta", real=True)
    steps += [(ex, sp.exp(-terms.lam)), (ct, sp.cos(terms.th)), (st, sp.sin(terms.th))]
    axis = tuple(n)
    # M^-1 D and M^-1 K u, M^-1 = S(e^{-o_s}) folded into the coefficients.
    left = _LeftWeighted(coef, ex, ex * ct, -ex * st)
    k_u = _k_structured(coef, axis, e, terms.u, left)
    d_mat = _d_real_form(coef, axis, e, left)
    steps += left.steps
    k_syms = sp.symbols("k0:3", real=True)
    steps += list(zip(k_syms, k_u, strict=True))
    d_syms = sp.symbols("d0:9", real=True)
    steps += list(zip(d_syms, d_mat, strict=True))
    d_mat = sp.Matrix(3, 3, d_syms)
    j_uu = K._spectral_matrix(*_PHI_A, axis)
    omega_eta = b[3] * sp.eye(3) + hat3(b[:3])
    l_mat = 2 * d_mat - omega_eta * j_uu
    j_ur_e = d_mat * sp.Matrix(terms.u)  # J_ur (w', lam') (see _jacobian_ur_times)
    n_0 = 2 * sp.Matrix(k_syms) - omega_eta * j_ur_e
    return steps, [*l_mat, *n_0, *j_ur_e], b


def _fit_coefficient_steps(coef: _Coefficients, lam: sp.Symbol, th: sp.Symbol) -> list:
    """phi and psi at -lam and -lam - i theta, and at -i theta (the values of
    _DIAGONAL_BLOCKS, for J_uu, J_ww and their inverses), then the divided differences."""
    steps: list[K.Step] = []
    for name, fn in _DIAGONAL_BLOCKS.values():
        axis, re_, im_ = _spectral_values(name)
        plane = sp.Symbol(f"{name}p")
        if name.endswith("_a"):
            steps.append((axis, fn(-lam)))
            steps.append((plane, fn(-lam - sp.I * th)))
        else:
            steps.append((plane, fn(-sp.I * th)))
        steps += [(re_, sp.re(plane)), (im_, sp.im(plane))]
    return [*steps, *coef.steps]


def _fit_value_symbols() -> tuple[sp.Symbol, ...]:
    """The real outputs of the fit-coefficient kernel before its divided differences."""
    out: list[sp.Symbol] = []
    for name, _ in _DIAGONAL_BLOCKS.values():
        out += [v for v in _spectral_values(name) if isinstance(v, sp.Symbol)]
    return tuple(out)


def _fit_jacobian_outputs(axis: tuple) -> tuple[list, list[str]]:
    """The diagonal blocks J_uu, J_uu^-1, J_ww, J_ww^-1 (row major) and their names."""
    outputs, names = [], []
    for block, (name, _) in _DIAGONAL_BLOCKS.items():
        mat = K._spectral_matrix(*_spectral_values(name), axis)
        outputs += list(mat)
        names += [f"{block}{i}{j}" for i in range(3) for j in range(3)]
    return outputs, names


def _jacobian_ur_times(terms: _CurvatureTerms, coef: _Coefficients) -> tuple[list, list, tuple]:
    """Steps, outputs and direction inputs of J_ur a, the (u, (w, lam)) block of J_r times
    a = (a_w, a_lam): from the 4x4 form (above), the u part of the body velocity along
    xi + t a is M^-1 D phi(Omega)[a_lam I + [a_w]] u (the u' part is J_uu u')."""
    steps, _ = terms.start()
    axis = K._syms("n0:3")
    a = K._syms("a3:7")
    ex, ct, st = sp.symbols("exp_mlam cos_theta sin_theta", real=True)
    steps += [(ex, sp.exp(-terms.lam)), (ct, sp.cos(terms.th)), (st, sp.sin(terms.th))]
    direction = (sp.Integer(0),) * 3 + a
    left = _LeftWeighted(coef, ex, ex * ct, -ex * st)  # M^-1 D, as in _translation_affine
    d_u = _d_real_form(coef, axis, direction, left) * sp.Matrix(terms.u)
    return [*steps, *left.steps], list(d_u), a


@functools.cache
def curvature_kernels() -> tuple[K.Kernel, ...]:
    """(coefficients, contraction, rotation part, fit coefficients, translation part affine
    in u', the fit's diagonal Jacobian blocks, J_ur times a direction).

    The divided differences N needs depend on (lam, theta) only: one kernel, computed once
    per chart point.  The contraction with the axis, u and eta is another (called for each
    eta).  The last three split N for the "c2" fit: ``N_w`` depends on w' only, and ``N_u``
    is affine in u', ``N_u = L u' + n_0`` with L (3x3) and n_0 functions of xi, (w', lam')
    and the body velocity's (w, lam) part, so the translation velocities solve a linear
    system once the rotation ones are known; their coefficients (fewer: the translation
    part comes from the 4x4 representation, above) are a kernel of their own.
    """
    terms = _CurvatureTerms()
    u, w, th, e = terms.u, terms.w, terms.th, terms.e
    steps, vecs = terms.start()
    du = ("du", sp.Matrix(e[:3]))
    top = terms.u_linear(vecs, du, ("Bp", -hat3(e[:3]))) + terms.u_rest(vecs)
    mid = terms.w_part(vecs)
    steps += vecs.steps
    rot_steps, rot = _rotation_real_form(terms)
    rjac_steps, rjac = _rotation_jacobian(terms, rot_steps, rot)
    # Every key is in terms.coef now: the coefficient kernel computes them all; the
    # contraction takes those its steps use (named as the coefficient kernel's outputs).
    parts = terms.parts()

    def used(kernel_steps: list, outputs: list, among: tuple) -> tuple[sp.Symbol, ...]:
        exprs = [*outputs, *(e for st in kernel_steps for e in K.step_expressions(st))]
        free = set().union(*(sp.sympify(x).free_symbols for x in exprs))
        return tuple(q for q in among if q in free)

    # The fit's coefficients: the rotation kernel's, then the translation kernel's.
    fit = _Coefficients(terms.lam, th)
    rot_used = set(used(rot_steps, rot, parts))
    for key, pair in terms.coef.parts.items():
        if set(pair) & rot_used:
            fit.get(key)
    aff_steps, aff, body = _translation_affine(terms, fit)
    ur_steps, ur, direction = _jacobian_ur_times(terms, fit)
    fit_steps = _fit_coefficient_steps(fit, terms.lam, th)
    fit_parts = (*_fit_value_symbols(), *(p for pair in fit.parts.values() for p in pair))
    jac_steps, _, axis = K._unit_axis(w, "n", norm=th)
    jac_out, jac_names = _fit_jacobian_outputs(axis)

    coefficients = K.Kernel(
        name="sim3_curvature_coefficients",
        summary="The divided differences of phi that (D J_r(xi)[eta]) eta needs (re, im).",
        source="derivations.jacobians.curvature_kernels",
        inputs=(th, terms.lam),
        steps=tuple(terms.coef.steps),
        outputs=parts,
        output_names=tuple(p.name for p in parts),
    )

    def fed(
        name: str,
        what: str,
        source: str,
        kernel_steps: list,
        outputs: list,
        names: tuple[str, ...],
        before: tuple,
        after: tuple,
        by: str = "sim3_curvature_fit_coefficients",
    ) -> K.Kernel:
        """A kernel fed by coefficient kernel ``by``: inputs ``before``, then the outputs
        of ``by`` its steps use (named alike), then ``after``."""
        among = parts if by == "sim3_curvature_coefficients" else fit_parts
        return K.Kernel(
            name=name,
            summary=f"{what}, from the outputs of {by}(theta, lam) that it uses (named alike).",
            source=f"derivations.jacobians.curvature_kernels ({source})",
            inputs=(*before, *used(kernel_steps, outputs, among), *after),
            steps=tuple(kernel_steps),
            outputs=tuple(outputs),
            output_names=names,
        )

    contraction = fed(
        "sim3_right_jacobian_curvature",
        "(D J_r(xi)[eta]) eta, components (u, w) (the lam component is 0), theta = |w|",
        "second divided differences",
        steps,
        [sp.re(v) for v in [*top, *mid]],
        ("n0", "n1", "n2", "n3", "n4", "n5"),
        (*u, *w, th),
        e,
        by="sim3_curvature_coefficients",
    )
    rotation = fed(
        "sim3_curvature_rotation",
        "The w components of (D J_r(xi)[eta]) eta (they depend on w' only)",
        "the D-D terms, real form",
        rot_steps,
        rot,
        ("n3", "n4", "n5"),
        (*w, th),
        e[3:6],
    )
    rotation_jacobian = fed(
        "sim3_curvature_rotation_jacobian",
        "d N_w / d w' (3x3, row major) of the w components N_w of (D J_r(xi)[eta]) eta "
        "at eta's w part",
        "derivative of the real form",
        rjac_steps,
        rjac,
        tuple(f"g{i}{j}" for i in range(3) for j in range(3)),
        (*w, th),
        e[3:6],
    )
    fit_coefficients = K.Kernel(
        name="sim3_curvature_fit_coefficients",
        summary=(
            "phi and psi at -lam, -lam - i theta and -i theta, and the divided differences "
            "of phi that the rotation, translation-affine and fit-Jacobian kernels need "
            "(re, im)."
        ),
        source="derivations.jacobians.curvature_kernels (the fit's split)",
        inputs=(th, terms.lam),
        steps=tuple(fit_steps),
        outputs=fit_parts,
        output_names=tuple(p.name for p in fit_parts),
    )
    affine = fed(
        "sim3_curvature_translation_affine",
        "L (3x3, row major) and n_0 with N_u = L u' + n_0, N_u the u components of "
        "(D J_r(xi)[eta]) eta, eta = (u', w', lam'), b = (b3..b6) the (w, lam) part "
        "of the body velocity J_r(xi) eta",
        "from the 4x4 representation",
        aff_steps,
        [sp.re(v) for v in aff],
        (
            *(f"l{i}{j}" for i in range(3) for j in range(3)),
            *("m0", "m1", "m2", "j0", "j1", "j2"),
        ),
        (*u, *w, th, terms.lam),
        (*e[3:7], *body),
    )
    fit_jacobians = fed(
        "sim3_fit_jacobians",
        "The diagonal blocks of J_r(xi) and J_r(xi)^-1: J_uu = phi(-Omega), J_uu^-1, "
        "J_ww = phi(-[w]), J_ww^-1 (each 3x3 row major; the lam block is 1)",
        "the fit's Jacobian blocks",
        list(jac_steps),
        list(jac_out),
        tuple(jac_names),
        (*w, th),
        (),
    )
    jacobian_ur = fed(
        "sim3_jacobian_ur_times",
        "J_ur a, the (u, (w, lam)) block of J_r(xi) times a = (a3..a6), from the 4x4 "
        "representation",
        "the fit's Jacobian blocks",
        ur_steps,
        [sp.re(v) for v in ur],
        ("j0", "j1", "j2"),
        (*u, *w, th, terms.lam),
        tuple(direction),
    )
    return (
        coefficients,
        contraction,
        rotation,
        fit_coefficients,
        affine,
        fit_jacobians,
        jacobian_ur,
        rotation_jacobian,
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
        _divided2_kernel(divided2_branch()),
        _divided2_tier_kernel(),
        *_confluent_kernels(),
        *curvature_kernels(),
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
        "phi_divided2": divided2_mp,
        "phi_confluent": lambda v: _dd_mp(v, v),
        "phi_confluent2": lambda v: divided2_mp(v, v, v),
        "phi_confluent2_wide": lambda v: divided2_mp(v, v, v),
        "phi_divided2_wide": divided2_mp,
        "hypot": mp.hypot,
        "quotient": lambda a, b: a / b,
        "re": mp.re,
        "im": mp.im,
    }


def _compiled_mp(kernel: K.Kernel) -> Callable[..., list]:
    """The kernel as one mpmath function, lambdified once: its steps become the
    assignments of the function's body in order (a branch a conditional expression, so
    the side not taken is not evaluated)."""
    key = id(kernel)
    if key not in _COMPILED:
        body: list[tuple[sp.Symbol, sp.Expr]] = []
        for step in kernel.steps:
            if isinstance(step, K.Branch):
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


_COMPILED: dict[int, tuple[K.Kernel, Callable[..., list]]] = {}


def evaluate_mp(kernel: K.Kernel, args: list) -> list:
    """Run a kernel in mpmath arithmetic, scalar functions from their definitions."""
    return list(_compiled_mp(kernel)(*args))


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


def _check_against_series() -> tuple[str, dict[str, str]]:
    """The J_r and J_r^-1 kernels == the series of -ad at 50 digits; the text and the LaTeX
    of the definition, of the kernels' matrices and of the measured error."""
    worst = mp.mpf(0)
    kj, ki = generated_kernels()[2:4]
    points = (*CHECK_POINTS, *_near_switch_points())
    with mp.workdps(50):
        for vals in points:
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
    text = f"J_r and J_r^-1 J_r - I vs the 50-digit series: max {mp.nstr(worst, 3)}"
    return text, _jacobian_latex(kj, ki, worst, len(points))


def _as_printed(expr: sp.Basic) -> sp.Basic:
    """The kernels' symbol lam shown as lambda, the module docstring's and the paper's name."""
    return expr.subs(K._syms("lam")[0], LAMBDA)


def _jacobian_latex(kj: K.Kernel, ki: K.Kernel, worst: mp.mpf, points: int) -> dict[str, str]:
    """The definition, the coefficients the kernels compute, and their 7x7 outputs with
    the axis n = e_3 (the general axis only rotates the blocks; all 49 are checked)."""
    xi, k = sp.Symbol("xi", commutative=False), sp.Symbol("k", integer=True, nonnegative=True)
    m, jr = sp.Symbol("M", commutative=False), sp.Function("J_r")
    axis = dict(zip(K._syms("n0:3"), (0, 0, 1), strict=True))
    names = ("phi_a0", "phi_ap", "phi_dp", "psi_a0", "psi_ap", "psi_dp", "c00", "c10")
    names += ("c01", "c11", "c1m")
    coefs = {
        step[0].name: _as_printed(sp.Eq(*step))
        for kernel in (kj, ki)
        for step in kernel.steps
        if not isinstance(step, K.Branch) and step[0].name in names
    }

    def at_axis(kernel: K.Kernel) -> str:
        mat = sp.Matrix(7, 7, kernel.outputs).subs(axis).applyfunc(sp.factor)
        return sp.latex(mat, mat_delim="(")

    return {
        "definition, M = -ad(xi)": sp.latex(
            sp.Eq(jr(xi), sp.Sum(m**k / sp.factorial(k + 1), (k, 0, sp.oo)))
        )
        + r",\quad "
        + sp.latex(sp.Eq(jr(xi) ** -1, K.psi(m))),
        "the coefficients the kernels compute (re, im in the matrices: their real and "
        "imaginary parts)": (r",\quad ".join(sp.latex(coefs[name]) for name in names)),
        "right Jacobian, kernel output with the axis n = (0, 0, 1)": at_axis(kj),
        "its inverse, kernel output with the axis n = (0, 0, 1)": at_axis(ki),
        f"max over {points} points of the relative 1-norm error of the Jacobian and the "
        "1-norm of (inverse times series - I), 50 digits": sp.latex(sp.Float(worst, 3)),
    }


def _check_velocity_against_expm() -> tuple[str, dict[str, str]]:
    """J_r(xi) eta == vee(exp(xi)^-1 d/dt exp(xi + t eta)) (mp.expm, mp.diff); the text and
    the LaTeX of the statement, the points and the measured error."""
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
    xi_s, eta_s, t = sp.symbols("xi eta t", commutative=False)
    hat, vee, jr = sp.Function("hat"), sp.Function("vee"), sp.Function("J_r")
    velocity = sp.Subs(sp.Derivative(sp.exp(hat(xi_s + t * eta_s)), t), t, 0)
    latex = {
        "statement: the right Jacobian gives the body velocity of exp": sp.latex(
            sp.Eq(jr(xi_s) * eta_s, vee(sp.exp(hat(xi_s)) ** -1 * velocity))
        ),
        "points xi (rows) and eta": sp.latex(sp.Matrix(CHECK_POINTS[:3]), mat_delim="(")
        + r",\quad "
        + sp.latex(
            sp.Eq(eta_s, sp.Matrix([[float(v) for v in eta]]), evaluate=False), mat_delim="("
        ),
        "max componentwise error against mp.expm differentiated by mp.diff (30 digits)": sp.latex(
            sp.Float(worst, 3)
        ),
    }
    return f"J_r eta vs numerical derivative of mp.expm: max {mp.nstr(worst, 3)}", latex


def divided2_mp(x: mp.mpc, y: mp.mpc, w: mp.mpc) -> mp.mpc:
    """phi[x, y, w] = sum_k h_k(x, y, w)/(k+3)! (entire; summed to the working precision)."""
    total, k = mp.mpf(1) / 6, 0
    big = max(abs(x), abs(y), abs(w), 1)
    h1, h2, h3 = mp.mpf(1), mp.mpf(1), mp.mpf(1)  # h_k(x), h_k(x, y), h_k(x, y, w)
    while True:
        k += 1
        h1 = x * h1
        h2 = h1 + y * h2
        h3 = h2 + w * h3
        total += h3 / mp.factorial(k + 3)
        bound = mp.binomial(k + 2, 2) * big**k / mp.factorial(k + 3)
        if k > 8 and bound < abs(total) * mp.mpf(10) ** (-mp.mp.dps - 5):
            return total


def series_curvature_mp(xi: list, eta: list, terms: int = 150) -> list:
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


def _curvature_coefficients_mp(xi: list, kc: K.Kernel | None = None) -> tuple[mp.mpf, dict]:
    """theta and a coefficient kernel's outputs by symbol, in mpmath (default: the
    contraction's)."""
    kc = kc or curvature_kernels()[0]
    th = mp.sqrt(xi[3] ** 2 + xi[4] ** 2 + xi[5] ** 2)
    values = [mp.re(c) for c in evaluate_mp(kc, [th, xi[6]])]
    return th, dict(zip(kc.outputs, values, strict=True))


def _run_curvature_mp(kernel: K.Kernel, before: list, coefs: dict, after: list) -> list:
    """kernel(*before, *the coefficients it takes, *after) in mpmath (real parts)."""
    taken = [coefs[q] for q in kernel.inputs if q in coefs]
    return [mp.re(v) for v in evaluate_mp(kernel, [*before, *taken, *after])]


def _curvature_mp(xi: list, eta: list) -> list:
    """The generated pair of kernels, run in mpmath."""
    th, coefs = _curvature_coefficients_mp(xi)
    return _run_curvature_mp(curvature_kernels()[1], [*xi[:6], th], coefs, eta)


def _check_curvature_against_series() -> tuple[str, dict[str, str]]:
    """The curvature kernels == the differentiated series of -ad (50 digits), at the check
    points and on both sides of the phi[x, y, w] switch; the text and the LaTeX."""
    r2 = divided2_branch().radius
    extra = [
        (
            0.5,
            -1.0,
            0.25,
            r2 * f * 0.6 * mp.sin(a),
            0.0,
            r2 * f * 0.8 * mp.sin(a),
            r2 * f * mp.cos(a),
        )
        for f in (1 - 1e-9, 1 + 1e-9)
        for a in (0.4, 1.5)
    ]
    worst = mp.mpf(0)
    with mp.workdps(50):
        eta = [mp.mpf(v) for v in CURVATURE_ETA]
        for vals in (*CHECK_POINTS[::2], *extra[::2]):
            xi = [mp.mpf(v) for v in vals]
            ref = series_curvature_mp(xi, eta)
            got = _curvature_mp(xi, eta)
            scale = max(abs(r) for r in ref)
            worst = max(worst, max(abs(g - r) for g, r in zip(got, ref[:6], strict=True)) / scale)
            assert abs(ref[6]) < mp.mpf(10) ** -45
    assert worst < mp.mpf(10) ** -35, worst
    text = f"(D J_r[eta]) eta vs the differentiated 50-digit series: max {mp.nstr(worst, 3)}"
    return text, _curvature_latex(worst)


def _check_curvature_split() -> tuple[str, dict[str, str]]:
    """The rotation and affine kernels reproduce the contraction (50 digits): N_w from w'
    alone, N_u = L u' + n_0 (L, n_0 from the 4x4 representation, given the body velocity's
    rotation part from the series J_r); the text and the LaTeX of the split."""
    _, kn, kr, kf, ka = curvature_kernels()[:5]
    kg = curvature_kernels()[7]
    worst = mp.mpf(0)
    with mp.workdps(50):
        etas = ([mp.mpf(v) for v in CURVATURE_ETA], [mp.mpf(v) / 3 for v in CURVATURE_ETA[::-1]])
        for vals in (*CHECK_POINTS, *_near_switch_points()):
            xi = [mp.mpf(v) for v in vals]
            th, coefs = _curvature_coefficients_mp(xi)
            _, fit = _curvature_coefficients_mp(xi, kf)
            jac = series_jacobian_mp(xi)
            for eta in etas:
                full = _run_curvature_mp(kn, [*xi[:6], th], coefs, eta)
                rot = _run_curvature_mp(kr, [*xi[3:6], th], fit, eta[3:6])
                body = list(jac * mp.matrix(eta))[3:7]
                aff = _run_curvature_mp(ka, [*xi[:6], th, xi[6]], fit, [*eta[3:7], *body])
                n_u = [
                    sum(aff[3 * i + j] * eta[j] for j in range(3)) + aff[9 + i] for i in range(3)
                ]
                scale = max(abs(v) for v in full)
                err = max(abs(a - b) for a, b in zip([*n_u, *rot], full, strict=True))
                worst = max(worst, err / scale)
                # d N_w/d w' (the chord iteration's): N_w quadratic, so the central
                # difference with step d is exact.
                d = [mp.mpf(v) / 7 for v in (0.3, -0.8, 0.5)]
                plus = [a + b for a, b in zip(eta[3:6], d, strict=True)]
                minus = [a - b for a, b in zip(eta[3:6], d, strict=True)]
                rp = _run_curvature_mp(kr, [*xi[3:6], th], fit, plus)
                rm = _run_curvature_mp(kr, [*xi[3:6], th], fit, minus)
                g = _run_curvature_mp(kg, [*xi[3:6], th], fit, eta[3:6])
                for i in range(3):
                    diff = (rp[i] - rm[i]) / 2 - sum(g[3 * i + j] * d[j] for j in range(3))
                    worst = max(worst, abs(diff) / scale)
    assert worst < mp.mpf(10) ** -40, worst
    points = len(CHECK_POINTS) + len(_near_switch_points())
    text = (
        f"N_w(xi, w') and N_u = L u' + n_0 (L, n_0 from xi, w', lam' and the body velocity; "
        "D and K u by their nonzero blocks, equal to the full sums symbolically) "
        "and d N_w/d w' (central differences of the quadratic N_w) "
        f"== the contraction at {points} points, 2 directions: max {mp.nstr(worst, 3)}"
    )
    nc = {"commutative": False}
    lmat, n0, nu, ud, u = (sp.Symbol(x, **nc) for x in ("L", "n_0", "N_u", "u'", "u"))
    m, om, eta_u = sp.Symbol("M", **nc), sp.Symbol(r"\Omega_\eta", **nc), sp.Symbol("eta_u", **nc)
    dd, kk, jj = sp.Symbol("D", **nc), sp.Symbol("K", **nc), sp.Symbol("J_uu", **nc)
    s_, t_, r_ = sp.symbols("s t r")
    o, p_, e_ = sp.Function("o"), sp.Function("P", commutative=False), sp.Symbol("E", **nc)
    phi_f = sp.Function("phi")
    return text, {
        "N_u from exp(xi) = [[M, phi(Omega) u], [0, 1]], Omega = lam I + [w]": sp.latex(
            sp.Eq(nu, -om * eta_u + 2 * m**-1 * (kk * u + dd * ud))
        ),
        "D = D phi(Omega)[Omega'], K = D^2 phi(Omega)[Omega', Omega']/2, o_s = lam + i s theta": (
            sp.latex(
                sp.Eq(
                    dd,
                    sp.Sum(phi_f(o(s_), o(t_)) * p_(s_) * e_ * p_(t_), (t_, -1, 1), (s_, -1, 1)),
                )
            )
            + r",\quad "
            + sp.latex(
                sp.Eq(
                    kk,
                    sp.Sum(
                        phi_f(o(s_), o(t_), o(r_)) * p_(s_) * e_ * p_(t_) * e_ * p_(r_),
                        (r_, -1, 1),
                        (t_, -1, 1),
                        (s_, -1, 1),
                    ),
                )
            )
        ),
        "split": sp.latex(sp.Eq(nu, lmat * ud + n0))
        + r",\quad "
        + sp.latex(sp.Eq(lmat, 2 * m**-1 * dd - om * jj))
        + r",\quad "
        + sp.latex(sp.Eq(n0, 2 * m**-1 * kk * u - om * m**-1 * dd * u)),
        "max relative difference (50 digits)": sp.latex(sp.Float(worst, 3)),
    }


def _check_fit_jacobians() -> tuple[str, dict[str, str]]:
    """The fit's Jacobian kernels reproduce J_r and J_r^-1 (the 50-digit series and its
    inverse): the block structure they rely on (zero (w/lam, u) blocks, no w-lam
    coupling, lam block 1), the diagonal blocks, J_ur a for two directions and the affine
    kernel's J_ur (w', lam'); the text and the LaTeX of the blocks."""
    _, _, _, kf, ka, kj, kur = curvature_kernels()[:7]
    worst, structure = mp.mpf(0), mp.mpf(0)
    wl = slice(3, 7)
    with mp.workdps(50):
        dirs = ([mp.mpf(v) for v in CURVATURE_ETA], [mp.mpf(v) / 3 for v in CURVATURE_ETA[::-1]])
        for vals in (*CHECK_POINTS, *_near_switch_points()):
            xi = [mp.mpf(v) for v in vals]
            jac = series_jacobian_mp(xi)
            inv = mp.inverse(jac)
            for mat in (jac, inv):
                off = [mat[i, j] for i in range(3, 7) for j in range(3)]
                off += [mat[6, j] for j in range(3, 6)] + [mat[i, 6] for i in range(3, 6)]
                structure = max(structure, *(abs(v) for v in off), abs(mat[6, 6] - 1))
            th, fit = _curvature_coefficients_mp(xi, kf)
            blocks = _run_curvature_mp(kj, [*xi[3:6], th], fit, [])
            for k, (mat, lo) in enumerate(((jac, 0), (inv, 0), (jac, 3), (inv, 3))):
                scale = mp.mnorm(mat, 1)
                for i in range(3):
                    for j in range(3):
                        err = abs(blocks[9 * k + 3 * i + j] - mat[lo + i, lo + j])
                        worst = max(worst, err / scale)
            scale = mp.mnorm(jac, 1)
            for eta in dirs:
                ref = [sum(jac[i, 3 + j] * eta[3 + j] for j in range(4)) for i in range(3)]
                ur = _run_curvature_mp(kur, [*xi[:6], th, xi[6]], fit, eta[wl])
                body = list(jac * mp.matrix(eta))[wl]
                aff = _run_curvature_mp(ka, [*xi[:6], th, xi[6]], fit, [*eta[wl], *body])
                for got in (ur, aff[12:15]):
                    err = max(abs(g - r) for g, r in zip(got, ref, strict=True))
                    worst = max(worst, err / scale / max(abs(v) for v in eta[wl]))
    assert structure < mp.mpf(10) ** -45, structure
    assert worst < mp.mpf(10) ** -40, worst
    points = len(CHECK_POINTS) + len(_near_switch_points())
    text = (
        "J_r and J_r^-1 block triangular with lam block 1 (off-structure entries "
        f"<= {mp.nstr(structure, 3)}); J_uu, J_uu^-1, J_ww, J_ww^-1 and J_ur a (2 "
        f"directions, both kernels) == the series at {points} points: max {mp.nstr(worst, 3)}"
    )
    nc = {"commutative": False}
    jr, juu, jur, jww = (sp.Symbol(x, **nc) for x in ("J_r", "J_uu", "J_ur", "J_ww"))
    m, om, a_w, a_l, uu = (sp.Symbol(x, **nc) for x in ("M", r"\Omega", "a_w", "a_lam", "u"))
    phi_f, hat_f, dphi = sp.Function("phi"), sp.Function("hat"), sp.Function(r"D\phi")
    lam = sp.Symbol("lam")
    return text, {
        "blocks": sp.latex(
            sp.Eq(
                jr,
                sp.Matrix([[juu, jur], [0, sp.Symbol(r"J_{\omega\omega} \oplus 1")]]),
                evaluate=False,
            )
        ),
        "diagonal": sp.latex(sp.Eq(juu, phi_f(-om)))
        + r",\quad "
        + sp.latex(sp.Eq(jww, phi_f(-hat_f(sp.Symbol("w")))))
        + r",\quad "
        + sp.latex(sp.Eq(om, lam + hat_f(sp.Symbol("w")))),
        "J_ur a from the 4x4 form": sp.latex(
            sp.Eq(jur * sp.Symbol("a"), m**-1 * dphi(om) * (a_l + hat_f(a_w)) * uu)
        ),
        "max relative difference (50 digits)": sp.latex(sp.Float(worst, 3)),
    }


def _curvature_latex(worst: mp.mpf) -> dict[str, str]:
    """The definition series_curvature_mp sums, the divided differences the coefficient
    kernel computes (two of them shown), eta and the measured error."""
    xi, eta = sp.symbols("xi eta", commutative=False)
    m, e = sp.symbols("M E", commutative=False)
    k = sp.Symbol("k", integer=True, positive=True)
    y, n = sp.Function("y", commutative=False), sp.Function("N")
    steps = [
        _as_printed(sp.Eq(*step))
        for step in curvature_kernels()[0].steps
        if not isinstance(step, K.Branch) and step[1].func in (phi_divided, phi_divided2)
    ]
    examples = [next(q for q in steps if q.rhs.func is f) for f in (phi_divided, phi_divided2)]
    return {
        "definition, M = -ad(xi), E = -ad(eta)": sp.latex(
            sp.Eq(n(xi, eta), sp.Sum(y(k) / sp.factorial(k + 1), (k, 1, sp.oo)))
        )
        + r",\quad "
        + sp.latex(sp.Eq(y(1), e * eta))
        + r",\quad "
        + sp.latex(sp.Eq(y(k + 1), m * y(k) + e * m**k * eta)),
        f"{len(steps)} divided differences per (lam, theta) (coefficient kernel), e.g.": (
            r",\quad ".join(sp.latex(q) for q in examples)
        ),
        "eta": sp.latex(sp.Matrix([CURVATURE_ETA]), mat_delim="("),
        "max |N - series| / max |series| (50 digits)": sp.latex(sp.Float(worst, 3)),
    }


def _switch_latex(branch: KS.SeriesBranch) -> dict[str, str]:
    """The derived truncation order and switch radius, and the two criteria at the switch."""
    n, r_star, rho = sp.Symbol("N"), sp.Symbol("r^*"), sp.Symbol("rho")
    remainder, kappa = sp.Function("remainder"), sp.Function("kappa")
    return {
        "truncation order and switch radius (derived)": sp.latex(sp.Eq(n, branch.order))
        + r",\quad "
        + sp.latex(sp.Eq(r_star, sp.Float(branch.radius, 4))),
        f"closed form loses > {KS.LOSS_BITS} bits below rho; remainder bound and "
        "cancellation at the switch": sp.latex(sp.Eq(rho, sp.Float(branch.rho, 4)))
        + r",\quad "
        + sp.latex(sp.Eq(remainder(r_star), sp.Float(branch.remainder_at_radius, 3)))
        + r",\quad "
        + sp.latex(sp.Eq(kappa(r_star), sp.Float(branch.kappa_at_radius, 3))),
    }


def _divided2_latex(branch: KS.SeriesBranch) -> dict[str, str]:
    """The series and closed form of the phi_divided2 kernel, with its switch."""
    x, y, w, t = sp.symbols("x y w t")
    k, n = sp.Symbol("k", integer=True, nonnegative=True), sp.Symbol("N")
    h = sp.Function("h_k")
    kernel = generated_kernels()[4]
    order, switch = kernel.steps[-2], kernel.steps[-1]
    # The closed form as the kernel evaluates it, its points renamed (x the largest).
    closed = switch.else_exprs[0].replace(K.quotient, lambda a, b: a / b)
    closed = closed.subs(dict(zip(order.targets, (x, y, w), strict=True)), simultaneous=True)
    head = sp.collect(sp.expand(_h_series_sym((t * x, t * y, t * w), 3)), t)
    return {
        "series branch, N total degrees (h the complete symmetric polynomials)": sp.latex(
            sp.Eq(phi_divided2(x, y, w), sp.Sum(h(x, y, w) / sp.factorial(k + 3), (k, 0, n - 1)))
        ),
        "series at (t x, t y, t w), first terms": sp.latex(head + sp.O(t**3)),
        "closed form beyond the switch (|x| the largest)": sp.latex(
            sp.Eq(phi_divided2(x, y, w), closed)
        ),
        **_switch_latex(branch),
    }


def checks() -> list[Check]:
    """Derive the series branch and check the Jacobian kernels against their definition."""
    b, b2 = divided_branch(), divided2_branch()
    assert b.kappa_at_radius <= 2**KS.LOSS_BITS and b.remainder_at_radius <= float(KS.HALF_ULP)
    assert b2.kappa_at_radius <= 2**KS.LOSS_BITS
    assert b2.remainder_at_radius <= float(KS.HALF_ULP)
    identity, identity_latex = _check_identity()
    coefficients, series_latex = _check_series_coefficients(b.order)
    jacobian, jacobian_latex = _check_against_series()
    velocity, velocity_latex = _check_velocity_against_expm()
    curvature, curvature_latex = _check_curvature_against_series()
    _check_real_forms(_CurvatureTerms())
    split, split_latex = _check_curvature_split()
    fit_jacobians, fit_jacobians_latex = _check_fit_jacobians()
    _check_horner_series(b2.order)
    _check_horner_series(LOW_ORDER2)
    _check_confluent_series()
    return [
        Check(
            "jacobian-divided-identity",
            "divided difference of phi",
            "derived",
            identity,
            latex=identity_latex,
        ),
        Check(
            "jacobian-divided-series",
            "series branch of phi[x, y]",
            "derived",
            f"{coefficients}; {b.order} total degrees for "
            f"max(|x|,|y|) <= {b.radius!r} (closed form loses > {KS.LOSS_BITS} bits below "
            f"{b.rho:.4g}; remainder {b.remainder_at_radius:.2e}, cancellation "
            f"{b.kappa_at_radius:.3g} at the switch)",
            latex={**series_latex, **_switch_latex(b)},
        ),
        Check(
            "jacobian-series",
            "J_r, J_r^-1 == series of -ad",
            "derived",
            jacobian,
            latex=jacobian_latex,
        ),
        Check("jacobian-expm", "J_r == d exp", "derived", velocity, latex=velocity_latex),
        Check(
            "jacobian-divided2-series",
            "series branch of phi[x, y, w]",
            "derived",
            f"{b2.order} total degrees for max |.| <= {b2.radius!r} (closed form loses > "
            f"{KS.LOSS_BITS} bits below {b2.rho:.4g}; remainder {b2.remainder_at_radius:.2e}, "
            f"cancellation {b2.kappa_at_radius:.3g} at the switch); within "
            f"{divided2_low_radius()!r} the series of {LOW_ORDER2} degrees (remainder "
            f"{_remainder2(LOW_ORDER2, divided2_low_radius()):.2e}); evaluated power-free, "
            "Horner in each point in turn (equal to the series, expanded); at one point "
            "repeated (phi[z, z], phi[z, z, z]) one-variable series of the same orders and "
            "radii, equal to these at equal points",
            latex=_divided2_latex(b2),
        ),
        Check(
            "jacobian-curvature",
            "(D J_r[eta]) eta == derivative of the series",
            "derived",
            curvature,
            latex=curvature_latex,
        ),
        Check(
            "jacobian-curvature-split",
            "N_w from w' alone, N_u affine in u' (4x4 form)",
            "derived",
            split,
            latex=split_latex,
        ),
        Check(
            "jacobian-fit-blocks",
            "the fit's J_r blocks: diagonal, J_ur a (4x4 form)",
            "derived",
            fit_jacobians,
            latex=fit_jacobians_latex,
        ),
    ]
