"""The least-squares similarity between two point sets (Umeyama 1991): closed form,
uniqueness, sensitivity.  Not in the paper; ``simlie.align`` implements it.

Problem: given points ``p_i, q_i`` (i = 1..N) and weights ``w_i >= 0``, minimise

    E(s, R, t) = sum_i w_i |q_i - s R p_i - t|^2     over s > 0 (or s = 1), R in SO(3), t.

With ``W = sum w_i``, the weighted means ``mu_p, mu_q``, the centred points
``p'_i = p_i - mu_p``, ``q'_i = q_i - mu_q``, ``sigma_p^2 = sum w_i |p'_i|^2`` (likewise
``sigma_q``) and the cross-covariance ``H = sum w_i q'_i p'_i^T``:

* :func:`check_translation_scale`: dE/dt = 0 gives ``t = mu_q - s R mu_p``; then
  dE/ds = 0 gives ``s = tr(R^T H) / sigma_p^2`` and the reduced objective
  ``sigma_q^2 - tr(R^T H)^2 / sigma_p^2`` (``sigma_q^2 + sigma_p^2 - 2 tr(R^T H)`` with
  s = 1): both fits maximise ``tr(R^T H)`` over SO(3).  Derived with symbolic points.
* :func:`check_horn_form`: ``tr(R(q)^T H) = q^T N(H) q / |q|^2`` for the rotation of a
  quaternion q, with N(H) the symmetric 4x4 matrix of Horn (1987), derived here as the
  Hessian of the quadratic form.  The maximum over SO(3) is N's largest eigenvalue.
* :func:`check_uniqueness`: write ``H = U' D' V'^T`` with ``U', V'`` in SO(3) and
  ``D' = diag(sigma_1, sigma_2, d sigma_3)``, ``sigma_1 >= sigma_2 >= sigma_3 >= 0`` the
  singular values and ``d = sign det H`` (the SVD's ``det U det V``; either sign when
  ``sigma_3 = 0``).  N(D') has eigenvalues ``a+b+c, a-b-c, -a+b-c, -a-b+c`` at
  ``(a, b, c) = diag D'`` on the quaternions 1, i, j, k; so the maximiser is
  ``R = U' V'^T = U diag(1, 1, d) V^T`` and its gap to the next eigenvalue is
  ``2 g`` with ``g = sigma_2 + d sigma_3``.  **R is unique iff g > 0**: rank H >= 2 when
  det H >= 0, and ``sigma_2 > sigma_3`` when det H < 0 (a reflection would fit better and
  the two smallest singular values must differ).  Collinear or coincident points give
  ``sigma_2 = sigma_3 = 0``.
* :func:`check_perturbation`: at the optimum ``K = R^T H`` is symmetric with eigenvalues
  ``k = (sigma_1, sigma_2, d sigma_3)``; H -> H + E moves R to ``R (I + Omega)`` with
  ``Omega_ij = (F_ij) / (k_i + k_j)``, ``F = R^T E - E^T R`` (first order).  The smallest
  ``k_i + k_j`` is g, so the rotation angle moves by at most ``sqrt(2) |E|_F / g``; the
  maximum ``tr(K)`` (hence s) moves by ``tr(R^T E)`` only.
* :func:`check_examples`: exact rational problems with a known rational SVD (a generic
  one, a forced reflection, a coplanar and a collinear cloud, a reflection with
  ``sigma_2 = sigma_3``): the closed form's (s, R, t) makes the gradient of E vanish
  exactly, tr(R^T H) is the largest root of N(H)'s characteristic polynomial (the global
  maximum), and that root is simple exactly when g > 0.

Rounding (the bound ``simlie.align`` documents and ``tests/test_align.py`` holds): with
pairwise sums of depth ``L = ceil(log2 N)`` and the centring of ``simlie.align``, the
computed H is the exact one of data whose centred points are perturbed by at most
``u |p'_i| + gamma mean|p'|`` (u = eps/2), so that ``|delta H|_F <= eta_N sigma_p sigma_q``
with ``eta_N = (3 L + 70) eps``: ``(3 L + 6) eps`` from the sums and the centring, and
``64 eps |H|_2`` for the backward error of LAPACK's 3x3 SVD (not derived: measured at up
to 49 eps on matrices with spread singular values, ``tests/test_align.py``).  Singular
values move by at most ``|delta H|_2``, so g is certified positive when the computed g
exceeds ``2 eta_N sigma_p sigma_q``: below that the fit is refused
as numerically degenerate.  Above it the rotation angle is within
``sqrt(2) eta_N kappa + 16 eps`` of the exact one, ``kappa = sigma_p sigma_q / g``.
"""

from __future__ import annotations

from functools import cache

import sympy as sp

from derivations._report import Check
from derivations.common import tex


def quaternion_rotation(q: tuple[sp.Expr, ...]) -> sp.Matrix:
    """|q|^2 R(q) for q = (q0, q1, q2, q3): the rotation of q times |q|^2 (quadratic)."""
    q0, q1, q2, q3 = q
    return sp.Matrix(
        [
            [q0**2 + q1**2 - q2**2 - q3**2, 2 * (q1 * q2 - q0 * q3), 2 * (q1 * q3 + q0 * q2)],
            [2 * (q1 * q2 + q0 * q3), q0**2 - q1**2 + q2**2 - q3**2, 2 * (q2 * q3 - q0 * q1)],
            [2 * (q1 * q3 - q0 * q2), 2 * (q2 * q3 + q0 * q1), q0**2 - q1**2 - q2**2 + q3**2],
        ]
    )


def _zero(m: sp.Matrix | sp.Expr) -> bool:
    """Whether every entry (rational in its symbols) is identically zero."""
    entries = m if isinstance(m, sp.MatrixBase) else [m]
    return all(sp.expand(sp.numer(sp.together(x))) == 0 for x in entries)


def _moments(
    ps: list[sp.Matrix], qs: list[sp.Matrix], ws: list[sp.Expr]
) -> tuple[sp.Expr, sp.Matrix, sp.Matrix, sp.Expr, sp.Expr, sp.Matrix]:
    """(W, mu_p, mu_q, sigma_p^2, sigma_q^2, H) of the weighted point sets."""
    w = sum(ws)
    mu_p = sum((wi * p for wi, p in zip(ws, ps, strict=True)), sp.zeros(3, 1)) / w
    mu_q = sum((wi * q for wi, q in zip(ws, qs, strict=True)), sp.zeros(3, 1)) / w
    cp = [p - mu_p for p in ps]
    cq = [q - mu_q for q in qs]
    sp2 = sum(wi * (p.T * p)[0] for wi, p in zip(ws, cp, strict=True))
    sq2 = sum(wi * (q.T * q)[0] for wi, q in zip(ws, cq, strict=True))
    h = sum((wi * q * p.T for wi, p, q in zip(ws, cp, cq, strict=True)), sp.zeros(3, 3))
    return w, mu_p, mu_q, sp2, sq2, h


def _objective(
    ps: list[sp.Matrix],
    qs: list[sp.Matrix],
    ws: list[sp.Expr],
    s: sp.Expr,
    r: sp.Matrix,
    t: sp.Matrix,
) -> sp.Expr:
    """E(s, R, t) = sum w_i |q_i - s R p_i - t|^2."""
    out = sp.Integer(0)
    for wi, p, q in zip(ws, ps, qs, strict=True):
        e = q - s * r * p - t
        out += wi * (e.T * e)[0]
    return out


@cache
def _symbolic_problem() -> tuple[list[sp.Matrix], list[sp.Matrix], list[sp.Symbol]]:
    """Three symbolic points p_i, q_i and weights w_i (the identities are linear in the
    terms of the sums, so three terms are as general as N)."""
    ps = [sp.Matrix(sp.symbols(f"p{i}_1:4", real=True)) for i in range(3)]
    qs = [sp.Matrix(sp.symbols(f"q{i}_1:4", real=True)) for i in range(3)]
    ws = list(sp.symbols("w0:3", positive=True))
    return ps, qs, ws


def check_translation_scale() -> Check:
    # R enters E only through the rotated points R p_i, whose moments are R mu_p,
    # sigma_p (|R x| = |x|) and H R^T (tr(H R^T) = tr(R^T H)): derive with general points
    # standing for R p_i, i.e. R = I, and substitute back.
    ps, qs, ws = _symbolic_problem()
    s = sp.Symbol("s", positive=True)
    t = sp.Matrix(sp.symbols("t1:4", real=True))
    _, mu_p, mu_q, sp2, sq2, h = _moments(ps, qs, ws)
    eye = sp.eye(3)
    e = _objective(ps, qs, ws, s, eye, t)
    t_star = sp.solve([sp.diff(e, ti) for ti in t], list(t), dict=True)
    assert len(t_star) == 1
    assert _zero(t.subs(t_star[0]) - (mu_q - s * mu_p)), "t* is not mu_q - s R mu_p"
    e_t = _objective(ps, qs, ws, s, eye, mu_q - s * mu_p)
    trace = h.trace()
    # E(s) = sigma_q^2 - 2 s tr(R^T H) + s^2 sigma_p^2: a parabola in s.
    assert _zero(e_t - (sq2 - 2 * s * trace + s**2 * sp2)), "E(t*) is not the parabola"
    # The parabola's minimum, in opaque symbols for its coefficients (sigma_p^2 > 0).
    a2, b1, c0 = sp.symbols("A B C", positive=True)
    parabola = c0 - 2 * s * b1 + s**2 * a2
    s_star = sp.solve(sp.diff(parabola, s), s)
    assert s_star == [b1 / a2] and sp.diff(parabola, s, 2) == 2 * a2
    assert _zero(parabola.subs(s, b1 / a2) - (c0 - b1**2 / a2))
    assert _zero(parabola.subs(s, 1) - (c0 + a2 - 2 * b1))
    sym = {n: sp.Symbol(n) for n in ("mu_p", "mu_q", "H", "sigma_p", "sigma_q")}
    tr_rh = sp.Function(r"\operatorname{tr}")(sp.Symbol("R^{T}") * sym["H"])
    return Check(
        "align-translation-scale",
        "Umeyama: t = mu_q - s R mu_p, s = tr(R^T H)/sigma_p^2, both fits maximise tr(R^T H)",
        "derived",
        "E = sum w |q - s R p - t|^2 for three symbolic weighted points (every identity is "
        "a sum over points), the points standing for R p (whose moments are R mu_p, "
        "sigma_p and H R^T): grad_t E = 0 has the one "
        "solution mu_q - s R mu_p; E(t*) = sigma_q^2 - 2 s tr(R^T H) + s^2 sigma_p^2, "
        "minimal at s = tr(R^T H)/sigma_p^2 with value sigma_q^2 - tr(R^T H)^2/sigma_p^2; "
        "at s = 1 it is sigma_q^2 + sigma_p^2 - 2 tr(R^T H); exact rational identities",
        latex={
            "translation": tex(
                sp.Eq(sp.Symbol("t"), sym["mu_q"] - sp.Symbol("s") * sp.Symbol("R") * sym["mu_p"])
            ),
            "scale": tex(sp.Eq(sp.Symbol("s"), tr_rh / sym["sigma_p"] ** 2)),
            "reduced": tex(
                sp.Eq(sp.Symbol(r"E_{\min}"), sym["sigma_q"] ** 2 - tr_rh**2 / sym["sigma_p"] ** 2)
            ),
        },
    )


def horn_matrix(h: sp.Matrix) -> sp.Matrix:
    """N(H): the symmetric 4x4 matrix with q^T N q = |q|^2 tr(R(q)^T H), derived as half
    the Hessian of that quadratic form in q."""
    q = sp.symbols("hq0:4", real=True)
    form = sp.expand(sum((quaternion_rotation(q).T * h)[i, i] for i in range(3)))
    return sp.hessian(form, q) / 2


def check_horn_form() -> Check:
    h = sp.Matrix(3, 3, sp.symbols("h1:10", real=True))
    n = horn_matrix(h)
    q = sp.symbols("q0:4", real=True)
    qv = sp.Matrix(q)
    form = sum((quaternion_rotation(q).T * h)[i, i] for i in range(3))
    assert n == n.T
    assert _zero((qv.T * n * qv)[0] - form)
    # The trace is tr H's: the eigenvalues of N sum to 0 only through that.
    assert _zero(n.trace())
    hs = sp.Matrix(3, 3, lambda i, j: sp.Symbol(f"H_{{{i + 1}{j + 1}}}"))
    return Check(
        "align-horn-form",
        "tr(R(q)^T H) = q^T N(H) q / |q|^2 (Horn's 4x4 symmetric matrix, derived)",
        "derived",
        "N = half the Hessian in q of |q|^2 tr(R(q)^T H), R(q) the rotation of a quaternion "
        "(every rotation); the identity q^T N q = |q|^2 tr(R^T H) holds as a polynomial "
        "identity in the 9 entries of H and the 4 of q, and N is traceless: the maximum of "
        "tr(R^T H) over SO(3) is N's largest eigenvalue, at its eigenvector",
        latex={"horn": r"N(H) = " + tex(horn_matrix(hs))},
    )


def check_uniqueness() -> Check:
    a, b, c = sp.symbols("a b c", real=True)
    n = horn_matrix(sp.diag(a, b, c))
    eig = n.eigenvals()
    expected = {a + b + c: 1, a - b - c: 1, -a + b - c: 1, -a - b + c: 1}
    assert {sp.expand(k): v for k, v in eig.items()} == expected, eig
    # Eigenvectors: the quaternions 1, i, j, k (R = I and the half-turns about the axes).
    for k, lam in enumerate((a + b + c, a - b - c, -a + b - c, -a - b + c)):
        e = sp.zeros(4, 1)
        e[k] = 1
        assert _zero(n * e - lam * e)
    # With a >= b >= |c| (a = sigma_1, b = sigma_2, c = d sigma_3): put a = b + x,
    # b = |c| + y (x, y >= 0), c = +-z (z >= 0); the top is a + b + c and the smallest of
    # its three gaps is 2 (b + c).
    x, y, z = sp.symbols("x y z", nonnegative=True)
    g = sp.Symbol("g")

    def nonnegative(expr: sp.Expr) -> bool:
        """A polynomial in x, y, z >= 0 with nonnegative coefficients."""
        return all(coef >= 0 for coef in sp.Poly(sp.expand(expr), x, y, z).coeffs())

    for sign in (1, -1):
        cc = sign * z
        bb = z + y
        vals = {a: bb + x, b: bb, c: cc}
        top = (a + b + c).subs(vals)
        gaps = [sp.expand(top - lam.subs(vals)) for lam in list(expected)[1:]]
        assert sp.expand(gaps[0] - 2 * (bb + cc)) == 0
        assert all(nonnegative(gap) and nonnegative(gap - gaps[0]) for gap in gaps), gaps
    s1, s2, s3, dd = sp.symbols(r"\sigma_1 \sigma_2 \sigma_3 d")
    return Check(
        "align-uniqueness",
        "R = U diag(1, 1, det U det V) V^T, unique iff g = sigma_2 + d sigma_3 > 0",
        "derived",
        "N(diag(a, b, c)) has the simple eigenvalues a+b+c, a-b-c, -a+b-c, -a-b+c on the "
        "quaternions 1, i, j, k; with (a, b, c) = (sigma_1, sigma_2, d sigma_3) (the SVD "
        "with its signs moved into the third value, d = det U det V) the largest is "
        "a+b+c, at R = I in that frame, and its smallest gap is 2 (sigma_2 + d sigma_3) "
        "(every gap a polynomial with nonnegative coefficients under a >= b >= |c|): R is "
        "unique iff rank H >= 2 when det H >= 0 and sigma_2 > sigma_3 when det H < 0",
        latex={
            "rotation": tex(
                sp.Eq(
                    sp.Symbol("R"),
                    sp.Symbol("U") * sp.diag(1, 1, dd) * sp.Symbol("V^{T}"),
                )
            ),
            "gap": tex(sp.Eq(g, s2 + dd * s3)) + r",\quad \sigma_1 \ge \sigma_2 \ge \sigma_3",
            "max": tex(sp.Eq(sp.Symbol(r"\max \operatorname{tr}(R^{T} H)"), s1 + s2 + dd * s3)),
        },
    )


def perturbed_rotation_generator() -> sp.Matrix:
    """Omega of R(eps) = I + eps Omega + O(eps^2) maximising tr(R^T (K + eps E)) for
    K = diag(k1, k2, k3) (the optimum in its own frame), from the first-order stationarity
    condition: the skew part of R^T H vanishes."""
    k = sp.symbols("k1:4", real=True)
    e = sp.Matrix(3, 3, sp.symbols("e1:10", real=True))
    o = sp.symbols("o1:4", real=True)
    omega = sp.Matrix([[0, -o[2], o[1]], [o[2], 0, -o[0]], [-o[1], o[0], 0]])
    eps = sp.Symbol("epsilon")
    m = (sp.eye(3) + eps * omega).T * (sp.diag(*k) + eps * e)
    first = (m - m.T).diff(eps).subs(eps, 0)
    sol = sp.solve([first[1, 2], first[0, 2], first[0, 1]], o, dict=True)
    assert len(sol) == 1
    return omega.subs(sol[0]).applyfunc(sp.factor)


def check_perturbation() -> Check:
    k = sp.symbols("k1:4", real=True)
    e = sp.Matrix(3, 3, sp.symbols("e1:10", real=True))
    omega = perturbed_rotation_generator()
    f = e - e.T  # R^T E - E^T R at R = I
    for i in range(3):
        for j in range(3):
            if i != j:
                assert _zero(omega[i, j] - f[i, j] / (k[i] + k[j])), (i, j)
    # The maximum moves by tr(E) to first order: d/d eps tr(R(eps)^T (K + eps E)) at 0.
    eps = sp.Symbol("epsilon")
    r = sp.eye(3) + eps * omega
    val = (r.T * (sp.diag(*k) + eps * e)).trace()
    assert _zero(val.diff(eps).subs(eps, 0) - e.trace())
    ki, kj, fij = sp.symbols("k_i k_j F_ij")
    return Check(
        "align-perturbation",
        "H -> H + E turns R by Omega_ij = F_ij / (k_i + k_j): angle <= sqrt(2) |E|_F / g",
        "derived",
        "K = diag(k) is the optimum's R^T H in its eigenframe; R = I + eps Omega keeps the "
        "skew part of R^T (K + eps E) zero to first order iff Omega_ij = (E_ij - E_ji)/"
        "(k_i + k_j) (solved by SymPy, unique); the maximum moves by tr E.  The smallest "
        "k_i + k_j is g = sigma_2 + d sigma_3, and |E - E^T|_F <= 2 |E|_F, so the angle "
        "|Omega|_F / sqrt(2) is at most sqrt(2) |E|_F / g",
        latex={
            "omega": tex(sp.Eq(sp.Symbol(r"\Omega_{ij}"), fij / (ki + kj))),
            "bound": r"\theta \le \frac{\sqrt{2}\,\lVert E \rVert_F}{\sigma_2 + d\,\sigma_3}",
        },
    )


# --- exact rational examples --------------------------------------------------------------


def _rational_rotation(q: tuple[int, int, int, int]) -> sp.Matrix:
    qq = sum(sp.Integer(x) ** 2 for x in q)
    return quaternion_rotation(tuple(sp.Integer(x) for x in q)) / qq


#: (name, diag D' = (sigma_1, sigma_2, d sigma_3), whether the rotation is unique)
EXAMPLES: tuple[tuple[str, tuple[sp.Rational, ...], bool], ...] = (
    ("generic", (sp.Integer(5), sp.Integer(3), sp.Integer(1)), True),
    ("reflection forced", (sp.Integer(5), sp.Integer(3), sp.Integer(-1)), True),
    ("coplanar", (sp.Integer(5), sp.Integer(3), sp.Integer(0)), True),
    ("collinear", (sp.Integer(5), sp.Integer(0), sp.Integer(0)), False),
    ("reflection, sigma_2 = sigma_3", (sp.Integer(5), sp.Integer(2), sp.Integer(-2)), False),
)


def example_problem(
    diag: tuple[sp.Rational, ...],
) -> tuple[list[sp.Matrix], list[sp.Matrix], sp.Matrix, sp.Matrix]:
    """Rational points with H = U' diag V'^T exactly: p = +-V' e_k + o_p, q = +-U' D' e_k / 2
    + o_q (six points, weight 1); returns (ps, qs, U', V')."""
    u = _rational_rotation((1, 2, -1, 3))
    v = _rational_rotation((2, -1, 1, 1))
    o_p = sp.Matrix([sp.Rational(7, 2), -2, 5])
    o_q = sp.Matrix([-1, sp.Rational(3, 4), 2])
    d = sp.diag(*diag)
    ps, qs = [], []
    for k in range(3):
        for sign in (1, -1):
            ps.append(o_p + sign * v[:, k])
            qs.append(o_q + sign * u * d[:, k] / 2)
    return ps, qs, u, v


def _top_root(h: sp.Matrix) -> tuple[sp.Expr, int]:
    """The largest eigenvalue of N(H) and its multiplicity, exactly (real roots of the
    rational characteristic polynomial)."""
    lam = sp.Symbol("lam")
    poly = sp.Poly(horn_matrix(h).charpoly(lam).as_expr(), lam)
    roots = sp.real_roots(poly)
    top = max(roots)
    return top, sum(1 for r in roots if r == top)


def check_examples() -> Check:
    for name, diag, unique in EXAMPLES:
        ps, qs, u, v = example_problem(diag)
        ws = [sp.Integer(1)] * len(ps)
        _, mu_p, mu_q, sp2, sq2, h = _moments(ps, qs, ws)
        assert _zero(h - u * sp.diag(*diag) * v.T), name
        r = u * v.T  # the closed form, U' V'^T = U diag(1, 1, d) V^T
        s_opt = sum(diag) / sp2
        t_opt = mu_q - s_opt * r * mu_p
        assert sp.expand((r.T * h).trace() - sum(diag)) == 0
        # Direct minimisation, (i): the gradient of E vanishes at the closed form: in t
        # (-2 sum w e_i), in s (-2 sum w e_i^T R p_i) and along the three rotations
        # R (I + eps hat(e_k)) of SO(3)'s tangent space (-2 s sum w e_i^T R hat(e_k) p_i),
        # e_i = q_i - s R p_i - t the residuals.
        res = [qi - s_opt * r * pi - t_opt for pi, qi in zip(ps, qs, strict=True)]
        directions = [sp.Matrix(3, 3, lambda i, j, k=k: _levi_civita(i, k, j)) for k in range(3)]
        grad = [sum((ei for ei in res), sp.zeros(3, 1))]
        grad.append(sp.Matrix([sum((ei.T * r * pi)[0] for ei, pi in zip(res, ps, strict=True))]))
        for omega in directions:
            rot = sum((ei.T * r * omega * pi)[0] for ei, pi in zip(res, ps, strict=True))
            grad.append(sp.Matrix([rot]))
        assert all(_zero(gx) for gx in grad), (name, grad)
        # ... and E there is the reduced objective sigma_q^2 - tr(R^T H)^2 / sigma_p^2.
        e_min = _objective(ps, qs, ws, s_opt, r, t_opt)
        assert _zero(e_min - (sq2 - sum(diag) ** 2 / sp2)), name
        # (ii) the global maximum of tr(R^T H) over SO(3) is N(H)'s largest root; it is
        # attained by the closed form, and it is simple iff g > 0.
        top, mult = _top_root(h)
        assert sp.simplify(top - sum(diag)) == 0, name
        g = diag[1] + diag[2]
        assert (mult == 1) == unique == (g > 0), (name, mult, g)
    return Check(
        "align-examples",
        "Exact rational problems: the closed form is the global minimum; unique iff g > 0",
        "derived",
        "five rational point sets (6 points, offsets) with a known rational SVD of H: "
        + ", ".join(n for n, _, _ in EXAMPLES)
        + "; the gradient of E in (s, t) and along SO(3) (R (I + eps hat(e_k))) vanishes "
        "exactly at the closed form, "
        "tr(R^T H) there equals the largest real root of N(H)'s characteristic polynomial "
        "(the global maximum over SO(3)), and that root is simple exactly in the cases "
        "with g = sigma_2 + d sigma_3 > 0 (double for the collinear cloud and for the "
        "reflection with sigma_2 = sigma_3)",
    )


def _levi_civita(i: int, j: int, k: int) -> int:
    """The Levi-Civita symbol: hat(e_k)[i, j] = epsilon_ikj (hat(v) x = v x x)."""
    return int(sp.LeviCivita(i, j, k))


def checks() -> list[Check]:
    """Derive the Umeyama closed form, its uniqueness rule and its sensitivity."""
    return [
        check_translation_scale(),
        check_horn_form(),
        check_uniqueness(),
        check_perturbation(),
        check_examples(),
    ]
