"""The fit's translation part of the curvature, from the 4x4 representation of exp.

exp(xi) = [[M, F u], [0, 1]] with Omega = lam I + [w], M = exp(Omega) and F = phi(Omega)
(= V).  Along p(t) the body velocity's u part is eta_u = M^-1 (F' u + F u'), so

  eta_u' = -Omega_eta eta_u + M^-1 (F'' u + 2 F' u' + F u''),

Omega_eta = M^-1 M' = eta_lam I + [eta_w] (the body velocity's rotation part).  With
E = Omega' = lam' I + [w'], F' = D phi(Omega)[E] and F'' = D^2 phi(Omega)[E, E] +
D phi(Omega)[Omega'']; the terms in p'' make up J_r p'', so N_u, the u part of
(D J_r(p)[p']) p', is

  N_u = -Omega_eta eta_u + 2 M^-1 (K u + D u'),
  D = D phi(Omega)[E] = sum phi[o_s, o_t] P_s E P_t,
  K = D^2 phi(Omega)[E, E] / 2 = sum phi[o_s, o_t, o_r] P_s E P_t E P_r

(Daleckii-Krein in the eigenbasis of Omega, eigenvalues o_s = lam + i s theta, projectors
P_s as above).  As eta_u = J_uu u' + M^-1 D u (J_uu = M^-1 F = sum phi(-o_s) P_s), N_u is
affine in u':

  N_u = L u' + n_0,   L = 2 M^-1 D - Omega_eta J_uu,   n_0 = 2 M^-1 K u - Omega_eta M^-1 D u.

The divided differences are at the three points o_s; D and K u keep only their nonzero
blocks (below), which take 3 pairs and 5 triples, against the 33 divided differences at
the six eigenvalues of -ad that the contraction uses.  M^-1 = sum e^{-o_s} P_s is not
applied as a matrix: each coefficient of M^-1 D and M^-1 K u is e^{-o_s} times that of D
or K u, s the term's leftmost projector (one rounding per coefficient instead of a 3x3
product after the sums; :class:`_LeftWeighted`).  Checked against the contraction
(jacobian-curvature-split, 50 digits).

"""

from __future__ import annotations

from typing import Any

import sympy as sp

from derivations import kernels as K
from derivations import theorem43
from derivations.codegen.ir import Assignment, Step
from derivations.common import hat3, real_symbols
from derivations.curvature_terms import Coefficients, CurvatureTerms, Vectors, chain
from derivations.right_jacobian import cmul


def _d_real_form(
    coef: Coefficients, n: tuple[Any, ...], e: tuple[Any, ...], left: _LeftWeighted | None = None
) -> sp.Matrix:
    """D = D phi(Omega)[E] (E = lam' I + [w'], q = w') in real form.

    With |n| = 1, [n] P_t = i t P_t and [q_perp] (q_perp = q - (n.q) n) maps the axis to
    the plane and the plane to the axis, so of sum phi[o_s, o_t] P_s E P_t only the
    diagonal terms (lam' I + (n.q) [n]) and the axis-plane terms of [q_perp] remain:

        D = lam' S(phi[o_s, o_s]) + (n.q) (-Im c_pp (I - n n^T) + Re c_pp [n])
            + n (Re c_0p m + Im c_0p q_perp)^T + (Im c_0p q_perp - Re c_0p m) n^T
            + Re c_pp (1 - n.n) [q],

    S(f) = f_0 n n^T + Re f_+ (I - n n^T) + Im f_+ [n], m = n x q, c_pp = phi[o_+, o_+],
    c_0p = phi[o_0, o_+].  At theta = 0 the axis n is 0 (as
    :func:`derivations.common.unit_axis_steps` makes it), all points coincide and the last
    term gives phi'(lam) [q].  phi[o_+, o_-] does not enter.  With ``left``
    (:class:`_LeftWeighted`) each coefficient is the product w_s c for s the term's
    leftmost projector P_s: the form of S(w) D.  Asserted equal to the spectral sum
    (:func:`check_real_forms`).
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
        e[6] * theorem43.spectral_matrix(c00, pr, pi, n)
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

    def __init__(self, coef: Coefficients, w0: sp.Expr, w_re: sp.Expr, w_im: sp.Expr) -> None:
        self.coef, self.w = coef, {0: (w0, sp.Integer(0)), 1: (w_re, w_im), -1: (w_re, -w_im)}
        self.steps: list[Assignment] = []
        self.parts: dict[tuple[Any, ...], tuple[Any, ...]] = {}

    def __call__(self, s: int, key: tuple[Any, ...], real: bool = False) -> tuple[Any, ...]:
        """(re, im) of w_s c_key; ``real``: only the real part is used (im is 0)."""
        c = self.coef.get(key)
        if (s, c, real) not in self.parts:
            name = f"{c[0].name.removesuffix('_re')}_l{'m0p'[s + 1]}"
            re_, im_ = sp.symbols(f"{name}_re {name}_im", real=True)
            product = cmul(self.w[s], c)
            self.steps.append((re_, product[0]))
            if real:
                im_ = sp.Integer(0)
            else:
                self.steps.append((im_, product[1]))
            self.parts[(s, c, real)] = (re_, im_)
        return self.parts[(s, c, real)]


def _k_structured(
    coef: Coefficients,
    n: tuple[Any, ...],
    e: tuple[Any, ...],
    u: tuple[Any, ...],
    left: _LeftWeighted | None = None,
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
    Asserted equal to the spectral sum (:func:`check_real_forms`).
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


def check_real_forms(terms: CurvatureTerms) -> None:
    """The forms of D and K u with only their nonzero blocks equal the spectral sums
    sum phi[o_s, o_t] P_s E P_t and sum phi[o_s, o_t, o_r] P_s E P_t E P_r u, symbolically:
    at n = e_3 for every (q, lam', u) and coefficient values (both sides are covariant
    under rotations, so this is every unit n), and at n = 0 with the coefficients of
    coincident points (theta = 0: every divided difference real and equal); and the
    left-weighted forms (:class:`_LeftWeighted`) equal S(w) times the sums, for free
    weights (equal and real at n = 0)."""
    coef = Coefficients(terms.lam, terms.th)
    n_syms = real_symbols("n0:3")
    vecs = Vectors(n_syms)
    big_e = ("E", terms.e[6] * sp.eye(3) + hat3(terms.e[3:6]))
    pairs = lambda s, t: (("o", s), ("o", t))  # noqa: E731
    triples = lambda s, t, r: (("o", s), ("o", t), ("o", r))  # noqa: E731
    cols = [
        chain(coef, vecs, pairs, (big_e,), (f"x{j}", sp.Matrix([int(i == j) for i in range(3)])))
        for j in range(3)
    ]
    k_chain = chain(coef, vecs, triples, (big_e, big_e), ("u", sp.Matrix(terms.u)))
    d_chain = sp.Matrix.hstack(*cols)
    # The left-weighted forms against S(w) times the sums, weights free.
    w0, w_re, w_im = sp.symbols("w0 w_re w_im", real=True)
    left = _LeftWeighted(coef, w0, w_re, w_im)
    s_w = theorem43.spectral_matrix(w0, w_re, w_im, n_syms)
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
        sub: dict[Any, Any] = dict(zip(n_syms, axis, strict=True))
        if not any(axis):
            (c0,) = coef.parts[(("o", 0), ("o", 0))][:1]
            (c1,) = coef.parts[(("o", 0), ("o", 0), ("o", 0))][:1]
            for key, (re_, im_) in coef.parts.items():
                sub[re_], sub[im_] = (c0 if len(key) == 2 else c1), 0
            sub[w_re], sub[w_im] = w0, 0  # every weight e^{-lam} at theta = 0
        env = dict(sub)
        for target, expr in vecs.steps:  # the chain's vectors at this axis
            env[target] = sp.expand(expr.xreplace(env))
        for spectral, form in forms:
            diff = spectral.xreplace(env) - form.xreplace(sub)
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


def translation_affine(
    terms: CurvatureTerms, coef: Coefficients
) -> tuple[list[Any], list[Any], tuple[Any, ...]]:
    """Steps, the outputs (L row major, n_0, then J_ur (w', lam'), which the fit needs as
    well) and the body-velocity inputs of the fit's translation kernel (see above); its
    coefficients go to ``coef``."""
    steps, _ = terms.start()
    e, n = terms.e, sp.Matrix(real_symbols("n0:3"))
    b = real_symbols("b3:7")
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
    j_uu = theorem43.spectral_matrix(*_PHI_A, axis)
    omega_eta = b[3] * sp.eye(3) + hat3(b[:3])
    l_mat = 2 * d_mat - omega_eta * j_uu
    j_ur_e = d_mat * sp.Matrix(terms.u)  # J_ur (w', lam') (see jacobian_ur_times)
    n_0 = 2 * sp.Matrix(k_syms) - omega_eta * j_ur_e
    return steps, [*l_mat, *n_0, *j_ur_e], b


def fit_coefficient_steps(coef: Coefficients, lam: sp.Symbol, th: sp.Symbol) -> list[Any]:
    """phi and psi at -lam and -lam - i theta, and at -i theta (the values of
    _DIAGONAL_BLOCKS, for J_uu, J_ww and their inverses), then the divided differences."""
    steps: list[Step] = []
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


def fit_value_symbols() -> tuple[sp.Symbol, ...]:
    """The real outputs of the fit-coefficient kernel before its divided differences."""
    out: list[sp.Symbol] = []
    for name, _ in _DIAGONAL_BLOCKS.values():
        out += [v for v in _spectral_values(name) if isinstance(v, sp.Symbol)]
    return tuple(out)


def fit_jacobian_outputs(axis: tuple[Any, ...]) -> tuple[list[Any], list[str]]:
    """The diagonal blocks J_uu, J_uu^-1, J_ww, J_ww^-1 (row major) and their names."""
    outputs, names = [], []
    for block, (name, _) in _DIAGONAL_BLOCKS.items():
        mat = theorem43.spectral_matrix(*_spectral_values(name), axis)
        outputs += list(mat)
        names += [f"{block}{i}{j}" for i in range(3) for j in range(3)]
    return outputs, names


def jacobian_ur_times(
    terms: CurvatureTerms, coef: Coefficients
) -> tuple[list[Any], list[Any], tuple[Any, ...]]:
    """Steps, outputs and direction inputs of J_ur a, the (u, (w, lam)) block of J_r times
    a = (a_w, a_lam): from the 4x4 form (above), the u part of the body velocity along
    xi + t a is M^-1 D phi(Omega)[a_lam I + [a_w]] u (the u' part is J_uu u')."""
    steps, _ = terms.start()
    axis = real_symbols("n0:3")
    a = real_symbols("a3:7")
    ex, ct, st = sp.symbols("exp_mlam cos_theta sin_theta", real=True)
    steps += [(ex, sp.exp(-terms.lam)), (ct, sp.cos(terms.th)), (st, sp.sin(terms.th))]
    direction = (sp.Integer(0),) * 3 + a
    left = _LeftWeighted(coef, ex, ex * ct, -ex * st)  # M^-1 D, as in translation_affine
    d_u = _d_real_form(coef, axis, direction, left) * sp.Matrix(terms.u)
    return [*steps, *left.steps], list(d_u), a
