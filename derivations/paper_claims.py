"""The remaining claims of Sections V-VII, checked numerically or symbolically.

Section VI: eq. (39) (the inner product), the worked example (34)-(38), eq. (42) (the
2 pi - theta log), the length of gamma(t) = exp((1-t) B1 + t B2) (printed: ||B2 - B1||),
the branch rule (does it minimise ||B_{i+1} - B_i||?), the C^2 claim at junctions
(eq. (43)) and the subsequence rule; Section V: the half-turn case of Thm. 5.2 and its
citation; Section VII: the figure captions.  Angular velocities are body velocities
R^T dR/dt = (J_r(x) dx/dt)^, J_r the right Jacobian of SO(3), computed at 30 digits and
cross-checked against numerical differentiation of mpmath's expm.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from typing import Any

import mpmath as mp
import numpy as np
import sympy as sp

from derivations._algebra import matrix_is_zero
from derivations._report import Check, Erratum, Noted
from derivations.common import hat3, tex, theta
from derivations.rodrigues import rodrigues_coefficients, rodrigues_matrix
from simlie import exp, hat, log, vee
from simlie.interpolate import SimSpline, choose_logs
from simlie.sim3 import v_matrix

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


class _Norm(sp.Function):  # type: ignore[misc]  # SymPy is untyped (Any)
    """||x||, for rendering only."""

    nargs = 1

    def _latex(self, printer: Any) -> str:
        return rf"\left\| {printer._print(self.args[0])} \right\|"


def _num(x: Any, digits: int = 6) -> sp.Float:
    """A measured number (mpmath or float) as a SymPy Float with ``digits`` digits."""
    return sp.Float(float(x), digits)


def _row(xs: Any, digits: int = 5) -> sp.Matrix:
    """A measured vector or list as a SymPy row matrix."""
    return sp.Matrix([[_num(x, digits) for x in xs]])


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
        "paper (Sec. VI, after (41))": tex(sp.Eq(length, _Norm(b2 - b1))),
        "derived, x(t) = (1 - t) b1 + t b2": tex(
            sp.Eq(length, sp.Integral(_Norm(jr * (b2 - b1)), (tt, 0, 1)))
        ),
        "right Jacobian": tex(_right_jacobian_formula()),
        f"measured, B1 = {_fmt(f['B1'])}, B2 = {_fmt(f['B2'])}": tex(
            sp.Eq(length, _num(f["length"]))
        )
        + r",\quad "
        + tex(sp.Eq(_Norm(b2 - b1), _num(f["norm"]), evaluate=False)),
        f"measured, parallel B1 = {_fmt(f['P1'])}, B2 = {_fmt(f['P2'])}": tex(
            sp.Eq(length, _num(f["par_length"]))
        )
        + r",\quad "
        + tex(sp.Eq(_Norm(b2 - b1), _num(f["par_norm"]), evaluate=False)),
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
            tex(sp.Eq(sym, _row(f[key]).T, evaluate=False))
            for sym, key in ((xs, "X"), (ys, "Y"), (vs, "v"))
        ),
        "measured": tex(sp.Eq(jr(xs) * vs, _row(f["wX"]).T, evaluate=False))
        + r",\quad "
        + tex(sp.Eq(jr(ys) * vs, _row(f["wY"]).T, evaluate=False)),
        "jump": tex(sp.Eq(_Norm(jr(xs) * vs - jr(ys) * vs), _num(f["gap"]), evaluate=False)),
    }
    return Check(
        "c2-at-junctions",
        "Sec. VI: C^2 continuity at junctions",
        "erratum",
        derived,
        err,
        latex=latex,
    )


# --- the branch rule (Sec. VI, after eq. (42)) ----------------------------------------
#
# The passage computes "the principal logs B_i and B'_{i+1} of R_i and R_{i+1}" and picks
# "for the log of R_{i+1} the matrix B_{i+1} among B'_{i+1} and B''_{i+1} which minimizes
# -1/2 tr((B_{i+1} - B_i)^2)"; the next paragraph forms the pairs (X_i, Y_{i+1}) "where the
# rotation part of Y_{i+1} is computed from the rotation part of X_i", X_i principal.
# Reading A (the paper's, and simlie.interpolate.choose_logs): B_i is R_i's principal log.
# The letter B_{i+1} also names the picked log, so the sentence alone admits reading B:
# compare with the log picked one step before.  Both are measured here.

#: A branch rule as simlie.interpolate.choose_logs: principal logs (m+1, 7) -> (arrival
#: logs, junctions, offsets).  The checks run the library's (reading A); the mutation tests
#: pass one that keeps the principal logs and watch them fail.
Rule = Callable[[np.ndarray], tuple[np.ndarray, Any, np.ndarray]]


def keyframes(rotvecs: Any, translations: Any = None, lams: Any = None) -> np.ndarray:
    """SIM(3) keyframes exp(hat(0, omega_i, lam_i)) with their translation set to w_i.

    Parameters
    ----------
    rotvecs : array_like, shape (m, 3)
        Rotation vectors (any angle; only the rotation matters).
    translations, lams : array_like, shape (m, 3) and (m,), optional
        Translations w_i (default 0) and scale logs lam_i (default 0).
    """
    om = np.asarray(rotvecs, dtype=float)
    xi = np.zeros((om.shape[0], 7))
    xi[:, 3:6] = om
    if lams is not None:
        xi[:, 6] = lams
    keys = exp(hat(xi))
    if translations is not None:
        keys[:, :3, 3] = translations
    return keys


def nearest_branch_distance(prev: np.ndarray, rotvec: np.ndarray, kmax: int = 3) -> float:
    """min over k of |prev - (theta + 2 k pi) n|, rotvec = theta n principal (theta > 0)."""
    th = float(np.linalg.norm(rotvec))
    n = rotvec / th
    return min(
        float(np.linalg.norm(prev - (th + 2 * k * np.pi) * n)) for k in range(-kmax, kmax + 1)
    )


def rule_vs_nearest(keys: np.ndarray, rule: Rule = choose_logs) -> dict[str, np.ndarray]:
    """Reading A: the step |rot(Y_{i+1}) - rot(X_i)| of ``rule`` and the nearest-branch step;
    angles about e_z of X_i and Y_i, and how often the rule left the principal log."""
    x = vee(log(keys))
    y = rule(x)[0]
    steps = np.linalg.norm(y[1:, 3:6] - x[:-1, 3:6], axis=-1)
    best = np.array(
        [
            nearest_branch_distance(x[i, 3:6], x[i + 1, 3:6])
            if np.linalg.norm(x[i + 1, 3:6]) > 0
            else min(np.linalg.norm(x[i, 3:6]), 2 * np.pi - np.linalg.norm(x[i, 3:6]))
            for i in range(len(x) - 1)
        ]
    )
    picked = int(np.sum(np.linalg.norm(y[:, 3:6] - x[:, 3:6], axis=-1) > 1e-9))
    return {
        "principal": x[:, 5],
        "arrival": y[:, 5],
        "steps": steps,
        "best": best,
        "picked": picked,
    }


def _about_z(angles: list[float]) -> np.ndarray:
    return keyframes([[0.0, 0.0, a] for a in angles])


def _random_rotvecs(rng: np.random.Generator, m: int) -> np.ndarray:
    axes = rng.normal(size=(m, 3))
    axes /= np.linalg.norm(axes, axis=-1, keepdims=True)
    angles = rng.uniform(0, np.pi, m)
    # Every fourth key is a near half-turn, where B'' is picked most often.
    angles[::4] = np.pi - 10.0 ** rng.uniform(-9, -1, angles[::4].size)
    return axes * angles[:, None]


def nearest_branch_lemma() -> dict[str, sp.Expr]:
    """Exact: with |B_i| <= pi, the log of R_{i+1} nearest to B_i is B' or B'' (k = 0, -1).

    The logs of a rotation by theta in (0, pi] about n are (theta + 2 k pi) n, k in Z; with
    s = n . B_i in [-pi, pi], |B_i - (theta + 2 k pi) n|^2 = |B_i|^2 - s^2 + (s - theta -
    2 k pi)^2, so only (s - theta - 2 k pi)^2 depends on k.  Returned: its excess over
    k = 0 for k = 1 + j and over k = -1 for k = -2 - j (j >= 0), with s and theta written
    through non-negative slacks, factored (positive), and the same for R = I (logs 2 k pi m,
    |m| = 1, against B = 0; non-negative, zero only at |B_i| = pi).
    """
    j = sp.Symbol("j", integer=True, nonnegative=True)
    p, q = sp.symbols("p q", nonnegative=True)
    s_, th, r = sp.symbols("s theta r", real=True)

    def sq(k: Any) -> Any:
        return (s_ - th - 2 * k * sp.pi) ** 2

    up = sp.factor(sp.expand((sq(1 + j) - sq(0)).subs({s_: sp.pi - p})))  # s = pi - p
    down = sp.factor(sp.expand((sq(-2 - j) - sq(-1)).subs({s_: p - sp.pi, th: sp.pi - q})))
    # R = I: |B - 2 k pi m|^2 - |B|^2 >= (2 |k| pi - |B|)^2 - |B|^2, |B| = r = pi - p.
    ident = sp.factor(sp.expand(((2 * (1 + j) * sp.pi - r) ** 2 - r**2).subs(r, sp.pi - p)))
    thp = sp.Symbol("theta", positive=True)
    up = up.subs(th, thp)
    assert up.is_positive, up  # k >= 1 is farther than B' (theta > 0)
    assert down.subs(th, thp).is_positive, down  # k <= -2 is farther than B''
    assert ident.is_nonnegative, ident  # B = 0 is a nearest log of I
    return {"up": up, "down": down, "identity": ident}


def minimality_figures(rule: Rule = choose_logs) -> dict[str, Any]:
    """Reading A on steady rotations about e_z and on 400 random keys (a quarter near pi)."""
    lemma = nearest_branch_lemma()
    wrap = rule_vs_nearest(_about_z([k * 1.9 for k in range(5)]), rule)
    reset = rule_vs_nearest(_about_z([k * 2 * np.pi / 3 for k in range(4)]), rule)
    rng = np.random.default_rng(20261217)
    rand = rule_vs_nearest(keyframes(_random_rotvecs(rng, 400)), rule)
    excess = max(float(np.max(f["steps"] - f["best"])) for f in (wrap, reset, rand))
    picked = rand["picked"]
    assert excess <= 1e-12, excess  # every step is the nearest branch's
    return {"lemma": lemma, "wrap": wrap, "reset": reset, "excess": excess, "picked": picked}


def chained_choice(angles: list[Any]) -> list[Any]:
    """Reading B, about e_z by signed angles: compare with the log picked one step before."""
    chosen = [mp.atan2(mp.sin(angles[0]), mp.cos(angles[0]))]
    for ang in angles[1:]:
        prin = mp.atan2(mp.sin(ang), mp.cos(ang))
        if abs(prin) < mp.mpf(10) ** (-DPS + 5):
            chosen.append(mp.mpf(0))
            continue
        other = -(2 * mp.pi - abs(prin)) * mp.sign(prin)
        chosen.append(min((prin, other), key=lambda c: abs(c - chosen[-1])))
    return chosen


def _chained_vs_nearest(angles: list[Any]) -> dict[str, list[Any]]:
    chosen = chained_choice(angles)
    steps = [abs(b - a) for a, b in itertools.pairwise(chosen)]
    best = [  # the log of R_{i+1} nearest to the picked one, over theta + 2 k pi
        min(abs(ang + 2 * k * mp.pi - c) for k in range(-3, 4))
        for ang, c in zip(angles[1:], chosen, strict=False)
    ]
    return {"angles": angles, "chosen": chosen, "steps": steps, "best": best}


def chained_figures() -> dict[str, Any]:
    """Reading B: the 1.9 and 2 pi/3 sequences (last step not minimal) and how near 2 pi
    the picked angle can go: steps of 2.09 about e_z pick 6.27 (V's condition at lam = 0)."""
    with mp.workdps(DPS):
        reset = _chained_vs_nearest([k * 2 * mp.pi / 3 for k in range(4)])
        wrap = _chained_vs_nearest([k * mp.mpf("1.9") for k in range(5)])
        for f in (reset, wrap):
            assert f["steps"][-1] - f["best"][-1] > 1  # the last step is not the minimum
        near = chained_choice([k * mp.mpf("2.09") for k in range(4)])
    angle = float(near[-1])
    cond = float(np.linalg.cond(v_matrix(np.array([0.0, 0.0, angle]), 0.0)))
    prin = rule_vs_nearest(_about_z([k * 2.09 for k in range(4)]))["arrival"]
    cond_a = float(np.linalg.cond(v_matrix(np.array([0.0, 0.0, prin[-1]]), 0.0)))
    assert cond > 100 * cond_a
    return {
        "reset": reset,
        "wrap": wrap,
        "near": near,
        "cond_b": cond,
        "angle_a": prin[-1],
        "cond_a": cond_a,
    }


#: The near-half-turn pairs of :func:`translation_figures`: R_0 by pi - theta/2 about e_z,
#: R_1 by theta about -e_z, w_1 = e_x; the rule picks B'' (angle 2 pi - theta about e_z).
THETAS = (1e-1, 1e-2, 1e-3, 1e-4)
LAMS = (1e-3, 1e-2, 1e-1, 1.0)


def _abs_phi(lam_val: float, angle: float) -> float:
    """|phi(lam + i angle)|, phi(z) = (e^z - 1)/z (|z| >= pi here: no cancellation)."""
    z = complex(lam_val, angle)
    return float(abs((np.exp(z) - 1) / z))


def _pair(theta: float, lam1: float = 0.0) -> np.ndarray:
    return keyframes(
        [[0, 0, np.pi - theta / 2], [0, 0, -theta]], [[0, 0, 0], [1.0, 0, 0]], [0, lam1]
    )


def _path(keys: np.ndarray, method: str) -> tuple[float, float]:
    """Largest translation norm and translation path length of the spline on [0, 1]."""
    w = SimSpline(keys, method=method)(np.linspace(0, 1, 2001))[:, :3, 3]  # type: ignore[arg-type]
    return float(np.linalg.norm(w, axis=-1).max()), float(
        np.linalg.norm(np.diff(w, axis=0), axis=-1).sum()
    )


def translation_figures(method: str = "paper") -> dict[str, Any]:
    """What the rotation-only choice does to u = V^-1 w and to the path (reading A).

    ``method`` is the SimSpline method measured (the paper's; a hook for the mutation
    tests).  Per theta of :data:`THETAS` (lam = 0): the two arcs pi +- theta/2, |u| of the
    arrival log against 2 pi/theta, cond(V), the spline's largest translation and
    translation path length for the method and for "principal" and "c2"; per lam_1 of
    :data:`LAMS` at theta = 1e-3: |u| and the largest translation.
    """
    rows = []
    for th in THETAS:
        keys = _pair(th)
        s = SimSpline(keys, method=method)  # type: ignore[arg-type]
        y = s.arrival_logs[1]
        x = s.logs
        arcs = (
            float(np.linalg.norm(x[1, 3:6] - x[0, 3:6])),
            float(np.linalg.norm(y[3:6] - x[0, 3:6])),
        )
        row: dict[str, Any] = {
            "theta": th,
            "arcs": arcs,
            "u": float(np.linalg.norm(y[:3])),
            "cond": float(np.linalg.cond(v_matrix(y[3:6], y[6]))),
            "path": {m: _path(keys, m) for m in (method, "principal", "c2")},
        }
        rows.append(row)
        # The picked branch is the shorter arc (by theta) and costs |u| ~ 2 pi / theta.
        assert abs(arcs[0] - arcs[1] - th) < 1e-12 and list(s.junctions) == [1]
        # w_1 = e_x is normal to the axis, where V acts as phi(lam + i (2 pi - theta)):
        # |u| = 1/|phi|, and |phi| = 2 sin(theta/2)/(2 pi - theta) at lam = 0 (to rounding).
        assert abs(row["u"] * _abs_phi(y[6], 2 * np.pi - th) - 1) < 1e-9, row
        assert abs(row["u"] * 2 * np.sin(th / 2) / (2 * np.pi - th) - 1) < 1e-9, row
        assert row["cond"] > 0.9 * 2 * np.pi / th
        assert row["path"][method][0] > 0.5 / th  # translation excursion ~ 0.95/theta
        assert max(row["path"]["principal"][0], row["path"]["c2"][0]) <= 1 + 1e-12
    lam_rows = []
    for lv in LAMS:
        s = SimSpline(_pair(1e-3, lv), method=method)  # type: ignore[arg-type]
        y = s.arrival_logs[1]
        lam_rows.append(
            {"lam": lv, "u": float(np.linalg.norm(y[:3])), "max": _path(_pair(1e-3, lv), method)[0]}
        )
    # |u| = 1/|phi(lam + i (2 pi - theta))|, about 2 pi/|lam + i theta| for small lam.
    for r in lam_rows:
        assert abs(r["u"] * _abs_phi(r["lam"], 2 * np.pi - 1e-3) - 1) < 1e-9, r
    assert all(a["u"] > b["u"] for a, b in itertools.pairwise(lam_rows))
    return {"rows": rows, "lams": lam_rows}


def check_branch_rule_minimal(rule: Rule = choose_logs) -> Check:
    f = minimality_figures(rule)

    def fl(xs: Any) -> str:
        return "(" + ", ".join(f"{float(x):.4f}" for x in xs) + ")"

    derived = (
        "Read as printed (B_i the principal log of R_i; the pairs (X_i, Y_{i+1}) of the next "
        "paragraph), as simlie.interpolate.choose_logs does: the logs of R_{i+1} are "
        "(theta + 2 k pi) n, and with |B_i| <= pi every k >= 1 is farther than B' and every "
        "k <= -2 farther than B'' (exact, the excesses factored with non-negative slacks); "
        "B = 0 is a nearest log of I. Measured: rotations k 1.9 about e_z give Y = "
        f"{fl(f['wrap']['arrival'])}, steps {fl(f['wrap']['steps'])}; k 2 pi/3 give Y = "
        f"{fl(f['reset']['arrival'])}, steps {fl(f['reset']['steps'])}; 400 random keys "
        f"(a quarter near a half-turn; B'' picked {f['picked']} times): every step is the "
        f"nearest branch's (largest excess {f['excess']:.1e})"
    )
    lem = f["lemma"]
    sq = sp.Function("d")
    latex = {
        "paper (Sec. VI, after (42))": tex(
            sp.Eq(
                sp.Symbol("B_{i+1}"),
                sp.Function("argmin")(
                    _Norm(sp.Symbol("B") - sp.Symbol("B_i")),
                    sp.FiniteSet(sp.Symbol("B'_{i+1}"), sp.Symbol("B''_{i+1}")),
                ),
            )
        ),
        "d(k) = (s - theta - 2 k pi)^2, s = n . B_i = pi - p, k = 1 + j": tex(
            sp.Eq(sq(1 + sp.Symbol("j")) - sq(0), lem["up"], evaluate=False)
        ),
        "s = p - pi, theta = pi - q, k = -2 - j": tex(
            sp.Eq(sq(-2 - sp.Symbol("j")) - sq(-1), lem["down"], evaluate=False)
        ),
        "R = I, |B_i| = pi - p, k = 1 + j": tex(lem["identity"]),
        "k 1.9 about e_z: Y_i (angles)": tex(_row(f["wrap"]["arrival"], 5)),
        "its steps, and the nearest logs' steps": tex(_row(f["wrap"]["steps"], 5))
        + r",\quad "
        + tex(_row(f["wrap"]["best"], 5)),
    }
    return Check(
        "branch-rule-minimal",
        "Sec. VI: the rule picks the log of R_{i+1} nearest to the principal log of R_i",
        "verified",
        derived,
        latex=latex,
    )


def check_branch_chained_reading() -> Check:
    f = chained_figures()

    def fl(xs: list[Any]) -> str:
        return "(" + ", ".join(f"{float(x):.4f}" for x in xs) + ")"

    parts = [
        f"angles {fl(g['angles'])}: it picks {fl(g['chosen'])}, steps {fl(g['steps'])}, "
        f"while the nearest logs give {fl(g['best'])}"
        for g in (f["wrap"], f["reset"])
    ]
    reading = (
        "read with B_i the log picked one step before (the letter B_{i+1} names the picked "
        "log), the rule would not minimise: " + "; ".join(parts) + f". It also drifts "
        f"toward 2 pi: steps of 2.09 about e_z pick {float(f['near'][-1]):.4f} "
        f"(cond V = {f['cond_b']:.0f} at lam = 0), where the paper's reading picks "
        f"{f['angle_a']:.4f} (cond V = {f['cond_a']:.2f}). The pairs (X_i, Y_(i+1)) of the "
        "next paragraph exclude this reading"
    )
    note = Noted(
        "branch-rule-chained-reading",
        "Section VI, after eq. (42)",
        "we pick for the log of R_{i+1} the matrix B_{i+1} among B'_{i+1} and B''_{i+1} which "
        "minimizes -1/2 tr((B_{i+1} - B_i)^2), B_i 'the principal log' of R_i",
        reading,
        "paper_claims.chained_figures",
    )
    latex = {
        "chained reading, k 1.9 about e_z (angles)": tex(_row(f["wrap"]["chosen"], 5)),
        "its steps, and the nearest logs' steps": tex(_row(f["wrap"]["steps"], 5))
        + r",\quad "
        + tex(_row(f["wrap"]["best"], 5)),
    }
    return Check(
        "branch-rule-chained-reading",
        "Sec. VI: the letter B_{i+1} read as the log picked before",
        "noted",
        reading,
        note=note,
        latex=latex,
    )


def check_branch_translation(method: str = "paper") -> Check:
    f = translation_figures(method)
    rows = f["rows"]

    def row_text(r: dict[str, Any]) -> str:
        mx, ln = r["path"][method]
        pm, pl = r["path"]["principal"]
        return (
            f"theta = {r['theta']:g}: arcs {r['arcs'][0]:.5f} (B') and {r['arcs'][1]:.5f} "
            f"(B'', picked), |u| = {r['u']:.4g}, cond V = {r['cond']:.4g}, largest "
            f"translation {mx:.4g} (principal {pm:.4g}, c2 {r['path']['c2'][0]:.4g}), "
            f"translation path {ln:.4g} (principal {pl:.4g})"
        )

    derived = (
        "The rule looks at rotations only, but the branch it picks fixes V and hence "
        "u = V^-1 w. Keyframes R_0 = rotation by pi - theta/2 about e_z, R_1 = rotation by "
        "theta about -e_z, w_0 = 0, w_1 = e_x, lam = 0 (a step of nearly a half-turn): the "
        "rule picks B'' (angle 2 pi - theta), where |phi(i(2 pi - theta))| = 2 sin(theta/2)/"
        "(2 pi - theta), so |u| ~ 2 pi/theta while the rotation gains theta. SimSpline "
        "(method 'paper'): " + "; ".join(row_text(r) for r in rows) + ". A scale change "
        "bounds it, |u| ~ 2 pi/|lam + i theta|: at theta = 1e-3, "
        + ", ".join(
            f"lam_1 = {r['lam']:g}: |u| = {r['u']:.4g}, largest {r['max']:.3g}" for r in f["lams"]
        )
        + ". The excursion is confined to near-half-turn steps with lam near 0"
    )
    err = Erratum(
        "branch-rule-translation",
        "Section VI, 'The problem really has to do with computing the logarithm of the "
        "rotation part' and the rule after eq. (42)",
        "the intended motion minimises the length of t -> exp((1-t) X_1 + t X_2) in SIM(3); "
        "the problem is the log of the rotation part, so the branch of R_{i+1}'s log is "
        "picked by the rotation distance alone",
        derived,
        "paper_claims.translation_figures",
    )
    th_s, u_s = sp.Symbol("theta"), sp.Symbol("u")
    latex = {
        "eigenvalues of V at the picked branch (lam = 0)": tex(
            sp.Eq(
                sp.Abs(sp.Function(r"\varphi")(sp.I * (2 * sp.pi - th_s))),
                2 * sp.sin(th_s / 2) / (2 * sp.pi - th_s),
            )
        ),
        "measured |u| of Y_1 by theta": tex(
            sp.Matrix([[_num(r["theta"], 2) for r in rows], [_num(r["u"], 5) for r in rows]])
        ),
        "largest translation of the paper's spline by theta": tex(
            sp.Matrix([[_num(r["path"][method][0], 5) for r in rows]])
        ),
        "the same keyframes, principal logs and c2": tex(
            sp.Matrix(
                [
                    [_num(r["path"]["principal"][0], 5) for r in rows],
                    [_num(r["path"]["c2"][0], 5) for r in rows],
                ]
            )
        ),
        "translation of Y": tex(sp.Eq(u_s, sp.Symbol("V^{-1}") * sp.Symbol("w"))),
    }
    return Check(
        "branch-rule-translation",
        "Sec. VI: the branch rule ignores the translation part of the log",
        "erratum",
        derived,
        err,
        latex=latex,
    )


def check_subsequence_rule(claimed_last: Callable[[int], int] = lambda m1: m1) -> Check:
    """Junction index of the paper's own construction, on angles 0.5, 1.5, 2.8, 4.0.

    ``claimed_last(m1)`` is the last index of the printed range "i = 1, ..., m1" (a hook
    for the mutation tests: ``m1 - 1`` is what the construction needs).
    """
    angles = [0.5, 1.5, 2.8, 4.0]
    x = vee(log(_about_z(angles)))
    y, junctions, _ = choose_logs(x)
    chosen, principal = y[:, 5], x[:, 5]
    m1 = int(junctions[0])
    claimed = range(1, claimed_last(m1) + 1)
    assert m1 == 3 and list(junctions) == [3]
    assert not all(abs(chosen[i] - principal[i]) < 1e-15 for i in claimed)
    derived = (
        f"rotations about e_z by {', '.join(str(a) for a in angles)}, simlie's choose_logs: "
        f"Y_i = X_i for i = 1, 2 and Y_3 = {chosen[3]:.4f} != X_3 = {principal[3]:.4f}, so the "
        "first subsequence ends at the junction m1 = 3 where Y_m1 != X_m1 (as the text says "
        "later); the range must be i = 1, ..., m1 - 1"
    )
    err = Erratum(
        "subsequence-range",
        "Section VI, construction of the subsequences",
        "the longest subsequence (X_0, Y_1, ..., Y_m1) such that Y_i = X_i for i = 1, ..., m1",
        derived,
        "paper_claims.check_subsequence_rule",
    )
    latex = {
        "paper (Sec. VI), for i = 1, ..., m1": tex(sp.Eq(sp.Symbol("Y_i"), sp.Symbol("X_i"))),
        "rotation angles": tex(_row(angles, 4)),
        "Y_i (the rule), X_i (principal), i = 0..3": tex(
            sp.Eq(sp.Symbol("Y_i"), _row(chosen), evaluate=False)
        )
        + r",\quad "
        + tex(sp.Eq(sp.Symbol("X_i"), _row(principal), evaluate=False)),
        "at i = m1 = 3": tex(sp.Eq(sp.Symbol(f"Y_{m1}"), _num(chosen[m1])))
        + r"\neq "
        + tex(sp.Eq(sp.Symbol(f"X_{m1}"), _num(principal[m1]))),
    }
    return Check(
        "subsequence-range",
        "Sec. VI: 'Y_i = X_i for i = 1, ..., m1'",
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
