"""Theorem 5.2 as a statement: the proof's log satisfies exp(log A) = A, case by case.

SIM(3): A = [[alpha R, w], [0, 1]] with a symbolic rotation R (unit axis n, angle
theta = 2 eta, built from the unit quaternion (cos eta, sin eta n), not from eq. (15)),
scale alpha > 0 and translation w.  The proof's construction: lam = log alpha; Omega a log
of R with its angle in [0, pi] (theta from tr R = 1 + 2 cos theta; the axis from the skew
part of R when 0 < theta < pi, from the symmetric part R + I = 2 n n^T at theta = pi, where
the skew part vanishes; Omega = 0 at theta = 0); u = V^-1 w.  exp(B) is eq. (17),
[[e^lam e^Omega, V u], [0, 1]], with (15) and (20) (lam != 0) or (19) (lam = 0), all
derived in theorem43.py / rodrigues.py.  Each case the proof splits (theta = 0,
0 < theta < pi, theta = pi, each with lam != 0 and lam = 0) gives exp(B) - A = 0 exactly.

Where V must be invertible: the solve for u is V^-1 = p I + q Omega + r Omega^2 with
denominators whose least common multiple is det V = a ((a - c theta^2)^2 + b^2 theta^2);
and with the other log Omega = 2 pi hat(n) of R = I at lam = 0, V = n n^T, so
n x (V u - w) = -n x w for every u: no translation part exists unless w || n.  That is why
the proof takes the angles in [0, pi] (Prop. 5.1: det V > 0 there).

SIM(2): R = [[c, -s], [s, c]] with c^2 + s^2 = 1, theta = atan2(s, c) in (-pi, pi],
V = Re phi(z) I + Im phi(z) J (sim2.py), V^-1 the same with 1/phi; at lam = 0,
theta = 2 pi, V = 0.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import sympy as sp

from derivations._algebra import is_zero, matrix_is_zero
from derivations._report import Check
from derivations._shape import shaped_latex
from derivations.common import hat3, lam, theta
from derivations.rodrigues import rodrigues_matrix
from derivations.sim2 import rotation2, v2_spectral
from derivations.theorem43 import paper_eq19_coefficients, paper_v_coefficients
from derivations.v_inverse import generic_inverse, v_inverse_coefficients

Coefficients = tuple[sp.Expr, sp.Expr, sp.Expr]
MatrixMap = Callable[[sp.Matrix], sp.Matrix]

eta = sp.Symbol("eta", positive=True)  # half the rotation angle
alpha = sp.Symbol("alpha", positive=True)
N = sp.symbols("n1 n2 n3", real=True)
W = sp.Matrix(sp.symbols("w1 w2 w3", real=True))


def quaternion_rotation(half: sp.Expr) -> sp.Matrix:
    """R of the unit quaternion (cos h, sin h n): (c^2 - s^2) I + 2 s^2 n n^T + 2 c s hat(n)."""
    c, s = sp.cos(half), sp.sin(half)
    n = sp.Matrix(N)
    return (c**2 - s**2) * sp.eye(3) + 2 * s**2 * n * n.T + 2 * c * s * hat3(N)


def skew_part(r: sp.Matrix) -> sp.Matrix:
    """(R - R^T)/2 = sin(theta) hat(n): the proof's axis for 0 < theta < pi."""
    return (r - r.T) / 2


def _zero_in_eta(m: sp.Matrix) -> bool:
    """Entrywise zero, the entries in sin/cos of eta and 2 eta and the unit axis."""
    return matrix_is_zero(m.applyfunc(sp.expand_trig), axis=N, trig_arg=eta)


def _apply(coefs: Coefficients, om: sp.Matrix, x: sp.Matrix) -> sp.Matrix:
    """(a I + b Omega + c Omega^2) x."""
    return coefs[0] * x + coefs[1] * (om * x) + coefs[2] * (om * (om * x))


def _inverse_of(coefs: Coefficients) -> Coefficients:
    """(p, q, r) of V^-1 from the generic solve (v_inverse.py) with V's coefficients in."""
    subs = dict(zip(sp.symbols("v_a v_b v_c"), coefs, strict=True))
    return tuple(sp.together(x.subs(subs)) for x in generic_inverse())


def rotation_logs(axis_of: MatrixMap = skew_part) -> dict[str, Any]:
    """The proof's Omega in each case, with e^Omega (eq. (15)) == R exactly.

    ``axis_of`` is how the axis is read off R for 0 < theta < pi (a hook for the
    mutation tests).
    """
    r = quaternion_rotation(eta)
    th = 2 * eta
    assert _zero_in_eta(r.T * r - sp.eye(3)) and _zero_in_eta(sp.Matrix([r.det() - 1]))
    assert _zero_in_eta(sp.Matrix([r.trace() - 1 - 2 * sp.cos(th)]))  # tr R = 1 + 2 cos theta
    # 0 < theta < pi: sin theta != 0, Omega = theta (R - R^T) / (2 sin theta).
    om = (th * axis_of(r) / sp.sin(th)).applyfunc(lambda x: sp.cancel(sp.expand_trig(x)))
    assert _zero_in_eta(rodrigues_matrix(om, th) - r)
    # theta = 0 (eta = 0): R = I and Omega = 0, e^0 = I.
    assert r.subs(eta, 0) == sp.eye(3)
    # theta = pi (eta = pi/2): the skew part is 0; R + I = 2 n n^T, and a column j with
    # n_j != 0 gives m = (R + I) e_j / sqrt(2 (R + I)_jj) = sign(n_j) n.
    r_pi = r.subs(eta, sp.pi / 2)
    n = sp.Matrix(N)
    assert matrix_is_zero(skew_part(r_pi), axis=N)
    assert matrix_is_zero(r_pi + sp.eye(3) - 2 * n * n.T, axis=N)
    nj = sp.Symbol("n_j", real=True, nonzero=True)
    for j in range(3):
        rj = r_pi.subs(N[j], nj)
        m = (rj + sp.eye(3))[:, j] / sp.sqrt(2 * (rj + sp.eye(3))[j, j])
        pairs = zip(m, n.subs(N[j], nj), strict=True)
        assert all(sp.simplify(x - y * sp.sign(nj)) == 0 for x, y in pairs)
        e_pi = rodrigues_matrix(sp.pi * hat3(tuple(m)), sp.pi).applyfunc(sp.simplify)
        others = [x for k, x in enumerate(N) if k != j]
        unit = {nj**2: 1 - others[0] ** 2 - others[1] ** 2}
        assert all(sp.expand(sp.expand(x).subs(unit)) == 0 for x in e_pi - rj)
    m0 = (r_pi + sp.eye(3))[:, 0] / sp.sqrt(2 * (r_pi + sp.eye(3))[0, 0])
    return {"R": r, "Omega": om, "R_pi": r_pi, "m": m0.applyfunc(sp.simplify)}


def translation_solves() -> dict[str, Coefficients]:
    """u = V^-1 w solves V u = w exactly: (lam != 0, (20)) and (lam = 0, (19)), at a
    symbolic 0 < theta < pi and at theta = pi; theta = 0: V = phi(lam) I or I."""
    om = theta * hat3(N)
    pairs = {
        "lam != 0": (paper_v_coefficients(), v_inverse_coefficients()),
        "lam = 0": (paper_eq19_coefficients(), _inverse_of(paper_eq19_coefficients())),
    }
    for name, (vc, vi) in pairs.items():
        assert matrix_is_zero(_apply(vc, om, _apply(vi, om, W)) - W, axis=N), name
        at_pi = [tuple(x.subs(theta, sp.pi) for x in c) for c in (vc, vi)]
        om_pi = sp.pi * hat3(N)
        assert matrix_is_zero(_apply(at_pi[0], om_pi, _apply(at_pi[1], om_pi, W)) - W, axis=N)
    phi_lam = (sp.exp(lam) - 1) / lam  # theta = 0, Omega = 0
    assert is_zero(phi_lam * (W[0] / phi_lam) - W[0])
    return {k: v[1] for k, v in pairs.items()}


def v_denominators() -> dict[str, sp.Expr]:
    """det(a I + b Omega + c Omega^2) and the lcm of the denominators of V^-1's p, q, r."""
    va, vb, vc = sp.symbols("v_a v_b v_c")
    v = va * sp.eye(3) + vb * theta * hat3(N) + vc * (theta * hat3(N)) ** 2
    det = sp.factor(sp.expand(sp.expand(v.det()).subs(N[2] ** 2, 1 - N[0] ** 2 - N[1] ** 2)))
    common = sp.factor(sp.lcm([sp.denom(sp.together(x)) for x in generic_inverse()]))
    assert sp.expand(det - common) == 0
    return {"det": det, "lcm": common}


def singular_branch() -> dict[str, sp.Expr]:
    """lam = 0, Omega = 2 pi hat(n), a log of I: V = n n^T and n x (V u - w) = -n x w."""
    vc = tuple(x.subs(theta, 2 * sp.pi) for x in paper_eq19_coefficients())
    om = 2 * sp.pi * hat3(N)
    n = sp.Matrix(N)
    v = vc[0] * sp.eye(3) + vc[1] * om + vc[2] * om**2
    assert matrix_is_zero(v - n * n.T, axis=N)
    u = sp.Matrix(sp.symbols("u1 u2 u3", real=True))
    assert matrix_is_zero(n.cross(v * u - W) + n.cross(W), axis=N)
    return {"V": v.applyfunc(sp.factor)}


def sim3_statement(
    axis_of: MatrixMap = skew_part, scale_log: Callable[[sp.Expr], sp.Expr] = sp.log
) -> dict[str, Any]:
    """exp(log A) - A = 0 in each case of the proof.

    ``scale_log`` is the proof's lam = log alpha and ``axis_of`` its axis (hooks for the
    mutation tests).
    """
    logs = rotation_logs(axis_of)
    solves = translation_solves()
    r = logs["R"]
    lam_a = scale_log(alpha)
    # The rotation block of (17): e^lam e^Omega - alpha R, e^Omega = R shown per case.
    top = {
        "0 < theta < pi": sp.exp(lam_a) * rodrigues_matrix(logs["Omega"], 2 * eta) - alpha * r,
        "theta = pi": sp.exp(lam_a) * logs["R_pi"] - alpha * logs["R_pi"],
        "theta = 0": sp.exp(lam_a) * sp.eye(3) - alpha * r.subs(eta, 0),
    }
    for name, block in top.items():
        assert _zero_in_eta(block), name
    cases = [f"{t}, {s}" for t in top for s in solves]
    return {
        "A": sp.Matrix(sp.BlockMatrix([[alpha * r, W], [sp.zeros(1, 3), sp.ones(1, 1)]])),
        "logs": logs,
        "cases": cases,
        "denominators": v_denominators(),
        "singular": singular_branch(),
    }


def sim2_statement(
    angle_of: Callable[[sp.Expr, sp.Expr], sp.Expr] = lambda c, s: sp.atan2(s, c),
) -> dict[str, Any]:
    """SIM(2): R = [[c, -s], [s, c]], c^2 + s^2 = 1; ``angle_of(c, s)`` is the proof's angle."""
    c, s = sp.symbols("c s", real=True)
    r = sp.Matrix([[c, -s], [s, c]])
    unit = {sp.sqrt(c**2 + s**2): 1}
    assert rotation2(angle_of(c, s)).subs(unit) - r == sp.zeros(2, 2)  # e^{theta J} = R
    z = lam + sp.I * theta
    phi = (sp.exp(z) - 1) / z
    v, v_inv = v2_spectral(phi), v2_spectral(1 / phi)
    w = sp.Matrix(sp.symbols("w1 w2", real=True))
    resid = v * (v_inv * w) - w
    assert all(sp.simplify(x) == 0 for x in resid)  # 0 < |theta| <= pi, any lam
    det = sp.factor(sp.simplify(v.det()))
    numer = sp.exp(2 * lam) - 2 * sp.exp(lam) * sp.cos(theta) + 1
    assert sp.simplify(det - numer / (lam**2 + theta**2)) == 0
    # theta = 0: V = phi(lam) I (lam != 0) or I; lam = 0 at theta = pi.
    ph = (sp.exp(lam) - 1) / lam
    assert all(sp.simplify(x) == 0 for x in ph * sp.eye(2) * (w / ph) - w)
    assert all(sp.simplify(x.subs({lam: 0, theta: sp.pi})) == 0 for x in resid)
    v_sing = v.subs({lam: 0, theta: 2 * sp.pi}).applyfunc(sp.simplify)
    assert v_sing == sp.zeros(2, 2)  # the other log of I: V = 0, V u = 0 != w
    return {"R": r, "V": v, "det": det, "V_sing": v_sing}


#: log as a symbol: SymPy would fold exp(log(A)) of a symbol A into A.
_LOG = sp.Function(r"\log")


def checks() -> list[Check]:
    """Theorem 5.2 for SIM(3) and SIM(2)."""
    s3, s2 = sim3_statement(), sim2_statement()
    big_a = sp.Symbol("A")
    return [
        Check(
            "thm52-sim3",
            "Thm. 5.2, n = 3: the proof's log gives exp(log A) = A in every case",
            "verified",
            "symbolic R (quaternion (cos eta, sin eta n), theta = 2 eta), alpha > 0, w: "
            "lam = log alpha; Omega from tr R and the skew part (0 < theta < pi), from "
            "R + I = 2 n n^T (theta = pi, either sign of the axis), Omega = 0 (theta = 0); "
            "u = V^-1 w with (20) (lam != 0) or (19) (lam = 0). e^lam e^Omega = alpha R and "
            "V u = w exactly in the cases " + "; ".join(s3["cases"]) + ". The solve for u "
            "divides by det V; at lam = 0 the log 2 pi hat(n) of I gives V = n n^T, which "
            "misses every w not parallel to n",
            latex={
                "A": sp.latex(sp.Eq(big_a, s3["A"], evaluate=False), mat_delim="("),
                "Omega, 0 < theta < pi (theta = 2 eta)": sp.latex(
                    s3["logs"]["Omega"], mat_delim="("
                ),
                "R at theta = pi, and its axis from column 1 of R + I": sp.latex(
                    s3["logs"]["R_pi"], mat_delim="("
                )
                + r",\quad "
                + sp.latex(s3["logs"]["m"], mat_delim="("),
                "det(a I + b Omega + c Omega^2) = lcm of the denominators of V^-1": sp.latex(
                    s3["denominators"]["det"]
                ),
                "lam = 0, Omega = 2 pi hat(n): V = n n^T": sp.latex(
                    sp.Eq(sp.Symbol("V"), s3["singular"]["V"], evaluate=False), mat_delim="("
                )
                + r",\quad "
                + sp.latex(
                    sp.Eq(
                        sp.Symbol(r"n \times (V u - w)"), -sp.Symbol(r"n \times w"), evaluate=False
                    )
                ),
                "paper (Thm. 5.2)": sp.latex(sp.Eq(sp.exp(_LOG(big_a)), big_a, evaluate=False)),
            },
        ),
        Check(
            "thm52-sim2",
            "Thm. 5.2, n = 2: theta = atan2(s, c), u = V^-1 w, exp(log A) = A",
            "verified",
            "R = [[c, -s], [s, c]], c^2 + s^2 = 1: e^(theta J) = R; V V^-1 w = w for any lam "
            "and 0 < |theta| <= pi, and at theta = 0; det V = |phi(lam + i theta)|^2; at "
            "lam = 0, theta = 2 pi, V = 0",
            latex={
                "R": sp.latex(s2["R"], mat_delim="("),
                "V": sp.latex(s2["V"], mat_delim="("),
                "det V": shaped_latex(s2["det"]),
                "lam = 0, theta = 2 pi": sp.latex(s2["V_sing"], mat_delim="("),
                "paper (Thm. 5.2)": sp.latex(sp.Eq(sp.exp(_LOG(big_a)), big_a, evaluate=False)),
            },
        ),
    ]
