"""The remaining claims of Sections V-VII, checked numerically or symbolically.

Section VI: eq. (39) (the inner product), the worked example (34)-(38), eq. (42) (the
2 pi - theta log), the length of gamma(t) = exp((1-t) B1 + t B2) (printed: ||B2 - B1||),
the C^2 claim at junctions (eq. (43)), and, from :mod:`derivations.branch_rule`, the
branch rule (does it minimise ||B_{i+1} - B_i||?) and the subsequence rule; Section V: the
half-turn case of Thm. 5.2 and its citation; Section VII: the figure captions.  Angular
velocities are body velocities R^T dR/dt = (J_r(x) dx/dt)^, J_r the right Jacobian of
SO(3), computed at 30 digits and cross-checked against numerical differentiation of
mpmath's expm.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import mpmath as mp
import sympy as sp

from derivations._algebra import matrix_is_zero
from derivations._render import Norm, measured, measured_row
from derivations._report import Check, Erratum, Noted
from derivations.branch_rule import (
    check_branch_chained_reading,
    check_branch_rule_minimal,
    check_branch_translation,
    check_subsequence_rule,
)
from derivations.common import hat3, tex, theta
from derivations.rodrigues import rodrigues_coefficients, rodrigues_matrix

DPS = 30
MpVec = Any  # mpmath column matrix


def _hat(v: MpVec) -> Any:
    return mp.matrix([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])


def _vec(*xs: Any) -> MpVec:
    return mp.matrix([mp.mpf(x) for x in xs])


def right_jacobian(x: MpVec) -> Any:
    """J_r(x) = I - (1 - cos t)/t^2 hat(x) + (t - sin t)/t^3 hat(x)^2, t = |x| > 0."""
    th, hx = mp.norm(x), _hat(x)
    return mp.eye(3) - (1 - mp.cos(th)) / th**2 * hx + (th - mp.sin(th)) / th**3 * hx * hx


def body_velocity_numeric(x: MpVec, v: MpVec) -> MpVec:
    """vee(exp(x)^T d/dt exp(x + t v) at t = 0), by mpmath numerical differentiation."""
    rot = mp.expm(_hat(x))
    d = mp.matrix(3, 3)
    for i in range(3):
        for j in range(3):
            d[i, j] = mp.diff(lambda s, i=i, j=j: mp.expm(_hat(x + s * v))[i, j], 0)
    w = rot.T * d
    return mp.matrix([w[2, 1], w[0, 2], w[1, 0]])


def curve_length(b1: MpVec, b2: MpVec) -> Any:
    """Length of t -> exp((1-t) B1 + t B2) in the bi-invariant metric of eq. (39)."""
    dv = b2 - b1
    return mp.quad(lambda s: mp.norm(right_jacobian(b1 + s * dv) * dv), [0, 1])


def _fmt(v: MpVec) -> str:
    return "(" + ", ".join(f"{float(x):.4f}" for x in v) + ")"


# --- what the report renders (LaTeX from SymPy objects) ------------------------------


def _right_jacobian_formula() -> sp.Eq:
    """J_r(x) of :func:`right_jacobian` as a SymPy expression (theta = |x|)."""
    xh, eye = sp.symbols(r"\hat{x} I", commutative=False)
    jr = eye - (1 - sp.cos(theta)) / theta**2 * xh + (theta - sp.sin(theta)) / theta**3 * xh**2
    return sp.Eq(sp.Function("J_r", commutative=False)(sp.Symbol("x")), jr)


# --- Section VI --------------------------------------------------------------------


def printed_inner_product(b1: sp.Matrix, b2: sp.Matrix) -> sp.Expr:
    """Eq. (39) as printed, its second form: <B1, B2> = -1/2 tr(B1 B2)."""
    return -(b1 * b2).trace() / 2


def check_inner_product(printed: Callable[..., sp.Expr] = printed_inner_product) -> Check:
    """Eq. (39): -1/2 tr(hat(u) hat(v)) = 1/2 tr(hat(u)^T hat(v)) = u . v.

    ``printed`` is the printed form checked (a hook for the mutation tests)."""
    u, v = sp.symbols("x1 x2 x3", real=True), sp.symbols("y1 y2 y3", real=True)
    hu, hv = hat3(u), hat3(v)
    dot = sum(a * b for a, b in zip(u, v, strict=True))
    minus_half_tr = sp.expand(printed(hu, hv))
    half_tr = sp.expand((hu.T * hv).trace() / 2)
    assert sp.expand(minus_half_tr - dot) == 0
    assert sp.expand(half_tr - dot) == 0
    b1, b2 = sp.MatrixSymbol("B_1", 3, 3), sp.MatrixSymbol("B_2", 3, 3)
    return Check(
        "eq39-inner-product",
        "Eq. (39): <B1, B2> = -1/2 tr(B1 B2) = a1 a2 + b1 b2 + c1 c2",
        "verified",
        "polynomial identity",
        latex={
            "paper (39)": tex(
                sp.Eq(sp.Trace(b1.T * b2) / 2, -sp.Trace(b1 * b2) / 2, evaluate=False)
            ),
            "B1 = hat(x), B2 = hat(y) as in (40)": tex(sp.Eq(b1, hu))
            + r",\quad "
            + tex(sp.Eq(b2, hv)),
            "computed": tex(sp.Eq(sp.Trace(b1.T * b2) / 2, half_tr, evaluate=False))
            + r",\quad "
            + tex(sp.Eq(-sp.Trace(b1 * b2) / 2, minus_half_tr, evaluate=False)),
        },
    )


def check_example_34_38(b2_prime: sp.Expr = 4 * sp.pi / 3) -> Check:
    """(34)-(38): 4 pi/3 e_z is a log of R2; the midpoints pass through I resp. a half-turn.

    ``b2_prime`` is the angle printed in (37) (a hook for the mutation tests)."""

    def rot(ang: sp.Expr) -> sp.Matrix:  # rotation by ang about e_z, from Rodrigues (15)
        return rodrigues_matrix(ang * hat3((0, 0, 1)), abs(ang))

    t_mid = sp.Rational(1, 2)
    b1 = 2 * sp.pi / 3
    assert sp.simplify(rot(-b1) - rot(b2_prime)) == sp.zeros(3, 3)  # (34), (37): same R2
    assert (1 - 2 * t_mid) * b1 == 0  # (35)-(36): the principal interpolant reaches I
    assert (1 + t_mid) * b1 == sp.pi and rot(sp.pi) == sp.diag(-1, -1, 1)  # (38): half-turn
    tt, ez = sp.Symbol("t"), sp.Symbol(r"\hat{e}_z")
    r_of = sp.Function("R")
    return Check(
        "sec6-example",
        "Eqs. (34)-(38): the 2 pi/3 -> 4 pi/3 example",
        "verified",
        "B2' = (4 pi/3) hat(e_z) is a log of R2; the principal interpolant passes "
        "through I, the other through the half-turn about e_z",
        latex={
            "paper (34), (37)": tex(sp.Eq(sp.Symbol("B_1"), b1 * ez))
            + r",\quad "
            + tex(sp.Eq(sp.Symbol("B_2"), -b1 * ez))
            + r",\quad "
            + tex(sp.Eq(sp.Symbol("B'_2"), 4 * sp.pi / 3 * ez)),
            "R2 by (15) from B2 and from B2'": tex(sp.Eq(r_of(-b1 * ez), rot(-b1), evaluate=False))
            + r",\quad "
            + tex(sp.Eq(r_of(4 * sp.pi / 3 * ez), rot(4 * sp.pi / 3), evaluate=False)),
            "angle of (35)-(36) at t = 1/2 (R = I)": tex(
                sp.Eq(sp.Subs((1 - 2 * tt) * b1, tt, t_mid), (1 - 2 * t_mid) * b1)
            ),
            "angle of (38) at t = 1/2": tex(
                sp.Eq(sp.Subs((1 + tt) * b1, tt, t_mid), (1 + t_mid) * b1)
            ),
            "the half-turn": tex(sp.Eq(r_of(sp.pi * ez), rot(sp.pi), evaluate=False)),
        },
    )


def printed_eq42(th: sp.Expr) -> sp.Expr:
    """Eq. (42) as printed: B'' = -(2 pi - theta) B'/theta, as the factor of hat(n)."""
    return -(2 * sp.pi - th)


def check_eq42(printed: Callable[[sp.Expr], sp.Expr] = printed_eq42) -> Check:
    """Eq. (42): B'' = -(2 pi - theta) B'/theta is another log of the same rotation.

    ``printed`` gives B'' as a multiple of hat(n) (a hook for the mutation tests)."""
    n = sp.symbols("n1 n2 n3", real=True)
    nhat = hat3(n)
    r1 = rodrigues_matrix(theta * nhat)
    r2 = rodrigues_matrix(printed(theta) * nhat, 2 * sp.pi - theta)
    assert matrix_is_zero(sp.expand_trig(r1 - r2), axis=n)
    # The same two matrices in the basis I, hat(n), hat(n)^2 (coefficients of (15)).
    big_a, big_b = rodrigues_coefficients()
    nh, eye = sp.symbols(r"\hat{n} I", commutative=False)
    angle = 2 * sp.pi - theta

    def rodrigues_in_n(ang: sp.Expr, signed: sp.Expr) -> sp.Expr:
        coef_a = sp.simplify(big_a.subs(theta, ang) * signed)
        coef_b = sp.simplify(big_b.subs(theta, ang) * signed**2)
        return eye + coef_a * nh + coef_b * nh**2

    b_one, b_two = sp.symbols("B' B''")
    return Check(
        "eq42-second-log",
        "Eq. (42): exp(B'') = exp(B')",
        "verified",
        "Rodrigues of -(2 pi - theta) n equals Rodrigues of theta n (unit axis)",
        latex={
            "paper (42)": tex(sp.Eq(b_two, -angle * b_one / theta)),
            "by (15), B' = theta hat(n)": tex(sp.Eq(sp.exp(b_one), rodrigues_in_n(theta, theta))),
            "by (15), B'' = -(2 pi - theta) hat(n)": tex(
                sp.Eq(sp.exp(b_two), rodrigues_in_n(angle, -angle))
            ),
        },
    )


def printed_length(b1: MpVec, b2: MpVec) -> Any:
    """Sec. VI as printed: L(gamma) = ||B2 - B1||."""
    return mp.norm(b2 - b1)


def length_figures(printed: Callable[[MpVec, MpVec], Any] = printed_length) -> dict[str, Any]:
    """Length of gamma for a non-commuting and for a parallel pair, against ||B2 - B1||.

    ``printed`` is the claimed length (a hook for the mutation tests)."""
    with mp.workdps(DPS):
        b1, b2 = _vec(2, 0, 0), _vec(0, 2, 0)
        # J_r from the closed form agrees with differentiating expm.
        for s in (mp.mpf("0.25"), mp.mpf("0.7")):
            x = b1 + s * (b2 - b1)
            diff = right_jacobian(x) * (b2 - b1) - body_velocity_numeric(x, b2 - b1)
            assert mp.norm(diff) < mp.mpf(10) ** (-DPS + 8)
        skew_len, skew_norm = curve_length(b1, b2), printed(b1, b2)
        p1, p2 = _vec("0.5", "0.5", 0), _vec("1.5", "1.5", 0)
        par_len, par_norm = curve_length(p1, p2), printed(p1, p2)
        assert skew_len < skew_norm - mp.mpf("0.1")
        assert abs(par_len - par_norm) < mp.mpf(10) ** (-DPS + 5)
        return {
            "B1": b1,
            "B2": b2,
            "length": skew_len,
            "norm": skew_norm,
            "P1": p1,
            "P2": p2,
            "par_length": par_len,
            "par_norm": par_norm,
        }


def check_length() -> Check:
    f = length_figures()
    derived = (
        f"L(gamma) = int_0^1 |J_r(x(t)) (b2 - b1)| dt <= ||B2 - B1||, equality iff B1, B2 "
        f"parallel. B1 = {_fmt(f['B1'])}, B2 = {_fmt(f['B2'])}: L = {float(f['length']):.6f} "
        f"< ||B2 - B1|| = {float(f['norm']):.6f}; parallel B1 = {_fmt(f['P1'])}, "
        f"B2 = {_fmt(f['P2'])}: L = {float(f['par_length']):.6f} = {float(f['par_norm']):.6f}"
    )
    err = Erratum(
        "curve-length",
        "Section VI, after eq. (41)",
        "the curve gamma(t) = exp((1-t) B1 + t B2) has length L(gamma) = ||B2 - B1||",
        derived + "; ||B2 - B1|| is an upper bound (a proxy), not the length",
        "paper_claims.length_figures",
    )
    gamma, tt = sp.Function("gamma"), sp.Symbol("t")
    b1, b2 = sp.symbols("B_1 B_2", commutative=False)
    length = sp.Function("L")(gamma(tt))
    jr = sp.Function("J_r", commutative=False)(sp.Function("x")(tt))
    latex = {
        "paper (Sec. VI, after (41))": tex(sp.Eq(length, Norm(b2 - b1))),
        "derived, x(t) = (1 - t) b1 + t b2": tex(
            sp.Eq(length, sp.Integral(Norm(jr * (b2 - b1)), (tt, 0, 1)))
        ),
        "right Jacobian": tex(_right_jacobian_formula()),
        f"measured, B1 = {_fmt(f['B1'])}, B2 = {_fmt(f['B2'])}": tex(
            sp.Eq(length, measured(f["length"]))
        )
        + r",\quad "
        + tex(sp.Eq(Norm(b2 - b1), measured(f["norm"]), evaluate=False)),
        f"measured, parallel B1 = {_fmt(f['P1'])}, B2 = {_fmt(f['P2'])}": tex(
            sp.Eq(length, measured(f["par_length"]))
        )
        + r",\quad "
        + tex(sp.Eq(Norm(b2 - b1), measured(f["par_norm"]), evaluate=False)),
    }
    return Check(
        "curve-length", "Sec. VI: L(gamma) = ||B2 - B1||", "erratum", derived, err, latex=latex
    )


def junction_figures(jump: Any = None) -> dict[str, Any]:
    """Body angular velocities at a junction: exp(X) = exp(Y), same log-space velocity.

    ``jump``: Y = X - jump e_z (default 2 pi; a hook for the mutation tests, where 0 makes
    the junction continuous and the claim true)."""
    with mp.workdps(DPS):
        x = _vec(0, 0, "2.5")
        y = x - _vec(0, 0, 2 * mp.pi if jump is None else jump)
        v = _vec("0.3", "-0.2", "0.1")
        assert mp.norm(mp.expm(_hat(x)) - mp.expm(_hat(y))) < mp.mpf(10) ** (-DPS + 3)
        wx, wy = right_jacobian(x) * v, right_jacobian(y) * v
        for p, w in ((x, wx), (y, wy)):
            assert mp.norm(w - body_velocity_numeric(p, v)) < mp.mpf(10) ** (-DPS + 8)
        assert mp.norm(wx - wy) > mp.mpf("0.1")
        return {"X": x, "Y": y, "v": v, "wX": wx, "wY": wy, "gap": mp.norm(wx - wy)}


def check_junction() -> Check:
    f = junction_figures()
    derived = (
        f"X = {_fmt(f['X'])}, Y = X - 2 pi e_z = {_fmt(f['Y'])} (exp X = exp Y), common "
        f"log-space velocity v = {_fmt(f['v'])}: body angular velocity J_r(X) v = "
        f"{_fmt(f['wX'])}, J_r(Y) v = {_fmt(f['wY'])} (difference {float(f['gap']):.4f}); "
        "the group velocity jumps, so the motion is only C^0 at junctions"
    )
    err = Erratum(
        "c2-at-junctions",
        "Section VI, eq. (43) and Section III",
        "splines with jumps at junctions but equal first and second derivatives give "
        "C^2 motions in SIM(3), since exp(Y_m1) = exp(X_m1)",
        derived,
        "paper_claims.junction_figures",
    )
    xs, ys = sp.Symbol("X"), sp.Symbol("Y")
    jr, vs = sp.Function("J_r", commutative=False), sp.Symbol("v", commutative=False)
    latex = {
        "paper (43)": tex(
            sp.Eq(sp.exp(sp.Symbol("Y_{m_1}")), sp.exp(sp.Symbol("X_{m_1}")), evaluate=False)
        ),
        "body angular velocity": tex(sp.Eq(sp.Symbol("omega"), jr(sp.Symbol("x")) * vs)),
        "right Jacobian": tex(_right_jacobian_formula()),
        "the junction": r",\quad ".join(
            tex(sp.Eq(sym, measured_row(f[key]).T, evaluate=False))
            for sym, key in ((xs, "X"), (ys, "Y"), (vs, "v"))
        ),
        "measured": tex(sp.Eq(jr(xs) * vs, measured_row(f["wX"]).T, evaluate=False))
        + r",\quad "
        + tex(sp.Eq(jr(ys) * vs, measured_row(f["wY"]).T, evaluate=False)),
        "jump": tex(sp.Eq(Norm(jr(xs) * vs - jr(ys) * vs), measured(f["gap"]), evaluate=False)),
    }
    return Check(
        "c2-at-junctions",
        "Sec. VI: C^2 continuity at junctions",
        "erratum",
        derived,
        err,
        latex=latex,
    )


# --- Section V ---------------------------------------------------------------------


#: Thm. 5.2, Case 2 as printed: "we may assume that 0 < theta_j < pi".
PRINTED_ANGLES = sp.Interval.open(0, sp.pi)


def check_half_turn(printed: sp.Interval = PRINTED_ANGLES) -> Check:
    """R = diag(1, -1, -1) has no log with 0 < theta < pi; pi hat(e_x) is one.

    ``printed`` is the printed range of the angles (a hook for the mutation tests)."""
    r = sp.diag(1, -1, -1)
    assert rodrigues_matrix(sp.pi * hat3((1, 0, 0)), sp.pi) == r
    # A rotation by theta has trace 1 + 2 cos theta, and its eigenvalues are 1, e^{+-i theta}.
    assert r.trace() == -1
    assert sp.solveset(1 + 2 * sp.cos(theta) + 1, theta, printed) == sp.S.EmptySet
    assert sp.solveset(1 + 2 * sp.cos(theta) + 1, theta, sp.Interval(0, sp.pi)) == {sp.pi}
    assert r.eigenvals() == {1: 1, -1: 2}
    derived = (
        "R = diag(1, -1, -1): tr R = -1 = 1 + 2 cos theta forces theta = pi; "
        "exp(pi hat(e_x)) = R. The angles must be allowed in (0, pi]"
    )
    err = Erratum(
        "half-turn",
        "Proof of Theorem 5.2, Case 2",
        "we may assume that 0 < theta_j < pi",
        derived,
        "paper_claims.check_half_turn",
    )
    cond = sp.Eq(1 + 2 * sp.cos(theta), r.trace())
    latex = {
        "paper (Thm. 5.2, Case 2)": tex(sp.Contains(theta, printed)),
        "R and its log by (15)": tex(sp.Eq(sp.Symbol("R"), r, evaluate=False))
        + r",\quad "
        + tex(
            sp.Eq(
                sp.exp(sp.pi * sp.Symbol(r"\hat{e}_x")),
                rodrigues_matrix(sp.pi * hat3((1, 0, 0)), sp.pi),
                evaluate=False,
            )
        ),
        "tr R = 1 + 2 cos theta": tex(
            sp.Eq(
                sp.ConditionSet(theta, cond, printed),
                sp.solveset(1 + 2 * sp.cos(theta) + 1, theta, printed),
                evaluate=False,
            )
        )
        + r",\quad "
        + tex(
            sp.Eq(
                sp.ConditionSet(theta, cond, sp.Interval(0, sp.pi)),
                sp.solveset(1 + 2 * sp.cos(theta) + 1, theta, sp.Interval(0, sp.pi)),
                evaluate=False,
            )
        ),
    }
    return Check(
        "half-turn",
        "Thm. 5.2: 'we may assume 0 < theta_j < pi'",
        "erratum",
        derived,
        err,
        latex=latex,
    )


# --- slips of the text: noted, not checks ----------------------------------------------
#
# Each of these compares what the paper prints with another place of the paper, read by
# eye; an assertion on a transcription cannot fail, so they are recorded as "noted".


def _noted(key: str, title: str, note: Noted, latex: dict[str, str]) -> Check:
    return Check(key, title, "noted", note.reading, note=note, latex=latex)


def note_citation() -> Check:
    """'From Proposition 4.3, e^Gamma = e^lam e^Omega' (eq. (31)): that is Prop. 4.2."""
    note = Noted(
        "proposition-4.3",
        "Proof of Theorem 5.2, before eq. (31)",
        "From Proposition 4.3, we have e^Gamma = e^lam e^Omega",
        "the paper numbers Propositions 4.1, 4.2 and Theorem 4.3, and no Proposition 4.3; "
        "e^{lam I + Omega} = e^lam e^Omega is Proposition 4.2 (eq. (8)), derived in "
        "theorem43.py",
        "paper_claims.note_citation",
    )
    gam, lm, om_s = sp.symbols(r"Gamma lambda \Omega")
    latex = {
        "paper (31), 'from Proposition 4.3'": tex(
            sp.Eq(sp.exp(gam), sp.exp(lm) * sp.exp(om_s), evaluate=False)
        ),
    }
    return _noted("proposition-4.3", "Thm. 5.2 proof cites 'Proposition 4.3'", note, latex)


def note_thm52_letters() -> Check:
    """Eq. (28) names the translation w, the sentence after it says u in R^n."""
    note = Noted(
        "thm52-w-not-u",
        "Proof of Theorem 5.2, after eq. (28)",
        "where alpha in R+, R in SO(n) and u in R^n",
        "A of eq. (28) has translation w and eq. (33) solves V u = w; 'u in R^n' in the "
        "sentence after (28) should read 'w in R^n'",
        "paper_claims.note_thm52_letters",
    )
    alpha, big_r, w, u, v, big_a = sp.symbols("alpha R w u V A", commutative=False)
    gam = sp.Symbol("Gamma", commutative=False)
    latex = {
        "paper (28)": tex(sp.Eq(big_a, sp.Matrix([[alpha * big_r, w], [0, 1]]), evaluate=False)),
        "paper (29)": tex(sp.Eq(sp.Symbol("B"), sp.Matrix([[gam, u], [0, 0]]), evaluate=False)),
        "paper (33)": tex(sp.Eq(v * u, w)),
    }
    return _noted(
        "thm52-w-not-u", "Thm. 5.2 proof: 'u in R^n' for the translation of A", note, latex
    )


def note_log_triple() -> Check:
    """Sec. VI: 'each log X in sim(3) is a triple (B, alpha, v), alpha in R'."""
    note = Noted(
        "log-triple-alpha",
        "Section VI, paragraph after eq. (42)",
        "each log X in sim(3) is a triple (B, alpha, v), where B in so(3), alpha in R",
        "the scalar part of a log is lam = ln(alpha) (the sentence before says lam_i = "
        "log(alpha_i)); the triple should read (B, lam, v) with lam in R",
        "paper_claims.note_log_triple",
    )
    b, v, alpha_s = sp.symbols("B v alpha")
    lam_s = sp.Symbol("lambda")
    latex = {
        "paper (Sec. VI)": tex(sp.Tuple(b, alpha_s, v)),
        "should read": tex(sp.Tuple(b, lam_s, v)) + r",\quad " + tex(sp.Eq(lam_s, sp.log(alpha_s))),
    }
    return _noted("log-triple-alpha", "Sec. VI: log triple (B, alpha, v)", note, latex)


def note_fig1_caption() -> Check:
    note = Noted(
        "fig1-caption",
        "Fig. 1 caption vs. Section VII",
        "Interpolation of the motion of a toroidal object between three given deformations",
        "Sec. VII says Fig. 1 interpolates 'between two deformations'; the caption says three",
        "paper_claims.note_fig1_caption",
    )
    return _noted("fig1-caption", "Fig. 1: two or three deformations", note, {})


def note_fig2_object() -> Check:
    note = Noted(
        "fig2-object",
        "Section VII, first paragraph, vs. Fig. 2 caption",
        "a toroidal object is used in Fig. 1 and Fig. 2",
        "Sec. VII: 'We used a toroidal object in Fig. 1 and Fig. 2'; Fig. 2's caption: "
        "'an elliptical model of the earth' (the earth model is also Fig. 3's)",
        "paper_claims.note_fig2_object",
    )
    return _noted("fig2-object", "Fig. 2: torus or earth model", note, {})


def checks() -> list[Check]:
    """All remaining claims, then the noted slips."""
    return [
        check_inner_product(),
        check_example_34_38(),
        check_eq42(),
        check_length(),
        check_junction(),
        check_branch_rule_minimal(),
        check_branch_chained_reading(),
        check_branch_translation(),
        check_subsequence_rule(),
        check_half_turn(),
        note_citation(),
        note_thm52_letters(),
        note_log_triple(),
        note_fig1_caption(),
        note_fig2_object(),
    ]
