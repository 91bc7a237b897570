"""The right Jacobian of exp on sim(3) and its inverse, in closed spectral form.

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

The inverse needs no new function: ``J_r^-1 = psi(M)``, and in the same spectral basis
``V(-w, -lam)^-1 = psi(A)``, ``V(-w, 0)^-1 = psi(D)`` and

    J_r^-1 = [[psi(A), -sum_{s,t} psi(a_s) phi[a_s, d_t] psi(d_t) P_s B P_t,
               -psi(A) g(A) u], [0, psi(D), 0], [0, 0, 1]]

(the block-triangular inverse, with each product diagonal in the shared eigenbasis).
The divided differences are :mod:`derivations.divided`'s.
"""

from __future__ import annotations

import functools
from typing import Any

import sympy as sp

from derivations import kernels as K
from derivations import theorem43
from derivations.codegen.ir import Kernel, Step
from derivations.common import hat3, real_symbols, unit_axis_steps
from derivations.divided import g_phi, phi_divided


def _projectors(n: tuple[Any, ...]) -> tuple[sp.Matrix, sp.Matrix, sp.Matrix]:
    """P_0, Re P_+, Im P_+ of hat3(n) (|n| = 1; all zero but Re P_+ = I/2 at n = 0)."""
    nv = sp.Matrix(n)
    p0 = nv * nv.T
    return p0, (sp.eye(3) - p0) / 2, -hat3(n) / 2


def cmul(a: tuple[Any, Any], b: tuple[Any, Any]) -> tuple[Any, Any]:
    """(re, im) of the product of two complex numbers given as (re, im) pairs."""
    return (a[0] * b[0] - a[1] * b[1], a[0] * b[1] + a[1] * b[0])


def _divided_operator(coef: dict[Any, Any], n: tuple[Any, ...], u: tuple[Any, ...]) -> sp.Matrix:
    """sum_{s,t} c_{st} P_s B P_t, B = -hat3(u), c_{-s,-t} = conj(c_{st}); coef maps
    (s, t) in {(0,0), (0,1), (1,0), (1,1), (1,-1)} to (re, im) pairs."""
    p0, pr, pi = _projectors(n)
    b = -hat3(u)
    proj = {0: (p0, sp.zeros(3)), 1: (pr, pi), -1: (pr, -pi)}

    def mat_mul(a: tuple[Any, ...], c: tuple[Any, ...]) -> tuple[Any, ...]:
        return (a[0] * c[0] - a[1] * c[1], a[0] * c[1] + a[1] * c[0])

    out = coef[(0, 0)][0] * p0 * b * p0
    for s, t in ((0, 1), (1, 0), (1, 1), (1, -1)):
        m_re, m_im = mat_mul(mat_mul(proj[s], (b, sp.zeros(3))), proj[t])
        cr, ci = coef[(s, t)]
        out += 2 * (cr * m_re - ci * m_im)
    return out


def _coefficient_steps(
    lam: sp.Symbol, th: sp.Symbol, inverse: bool
) -> tuple[list[Step], dict[str, tuple[Any, Any]]]:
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
    steps: list[Step] = []
    parts: dict[str, tuple[Any, Any]] = {}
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


def _spectral(parts: tuple[Any, ...], axis: sp.Expr, n: tuple[Any, ...]) -> sp.Matrix:
    return theorem43.spectral_matrix(axis, parts[0], parts[1], n)


def _jacobian_blocks(inverse: bool) -> tuple[tuple[Any, ...], list[Any], sp.Matrix]:
    u, w, (lam,) = real_symbols("u0:3"), real_symbols("w0:3"), real_symbols("lam")
    (th,) = real_symbols("theta")
    steps, _, n = unit_axis_steps(w, "n", norm=th)
    coef_steps, p = _coefficient_steps(lam, th, inverse)
    steps += coef_steps
    one = (sp.Integer(1), sp.Integer(0))
    c = {(0, 0): p["c00"], (0, 1): p["c01"], (1, 0): p["c10"], (1, 1): p["c11"]}
    c[(1, -1)] = p["c1m"]
    if not inverse:
        a_blk = _spectral(p["phi_ap"], p["phi_a0"][0], n)
        d_blk = _spectral(p["phi_dp"], sp.Integer(1), n)
        lam_col = theorem43.spectral_apply(p["c00"][0], *p["c10"], n, u)
        x_blk = _divided_operator(c, n, u)
    else:
        a_blk = _spectral(p["psi_ap"], p["psi_a0"][0], n)
        d_blk = _spectral(p["psi_dp"], sp.Integer(1), n)
        # psi_a[-1] is never read: the conjugate pairs (-s, -t) are not among the keys.
        psi_a = {0: (p["psi_a0"][0], sp.Integer(0)), 1: p["psi_ap"]}
        psi_d = {0: one, 1: p["psi_dp"], -1: (p["psi_dp"][0], -p["psi_dp"][1])}
        cc = {
            (s, t): tuple(-v for v in cmul(cmul(psi_a[s], val), psi_d[t]))
            for (s, t), val in c.items()
        }
        x_blk = _divided_operator(cc, n, u)
        ag = cmul(p["psi_ap"], p["c10"])
        lam_col = [-v for v in theorem43.spectral_apply(p["psi_a0"][0] * p["c00"][0], *ag, n, u)]
    jac = sp.zeros(7, 7)
    jac[:3, :3] = a_blk
    jac[:3, 3:6] = x_blk
    jac[3:6, 3:6] = d_blk
    for i in range(3):
        jac[i, 6] = lam_col[i]
    jac[6, 6] = 1
    return (*u, *w, th, lam), steps, jac


def _jacobian_kernel(inverse: bool) -> Kernel:
    inputs, steps, jac = _jacobian_blocks(inverse)
    what = "J_r(xi)^-1 = psi(-ad_xi)" if inverse else "J_r(xi) = phi(-ad_xi)"
    return Kernel(
        name="sim3_right_jacobian_inverse" if inverse else "sim3_right_jacobian",
        summary=f"{what}, 7x7 row major, theta = |w|.",
        source="derivations.right_jacobian (block-triangular spectral form)",
        inputs=inputs,
        steps=tuple(steps),
        outputs=tuple(jac[i, j] for i in range(7) for j in range(7)),
        output_names=tuple(f"j{i}{j}" for i in range(7) for j in range(7)),
    )


@functools.cache
def kernels() -> tuple[Kernel, Kernel]:
    """J_r and J_r^-1, 7x7 row major."""
    return _jacobian_kernel(inverse=False), _jacobian_kernel(inverse=True)
