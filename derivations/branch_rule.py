"""The branch rule of Section VI (after eq. (42)), measured under both readings of it.

The passage computes "the principal logs B_i and B'_{i+1} of R_i and R_{i+1}" and picks
"for the log of R_{i+1} the matrix B_{i+1} among B'_{i+1} and B''_{i+1} which minimizes
-1/2 tr((B_{i+1} - B_i)^2)"; the next paragraph forms the pairs (X_i, Y_{i+1}) "where the
rotation part of Y_{i+1} is computed from the rotation part of X_i", X_i principal.
Reading A (the paper's, and simlie.interpolate.choose_logs): B_i is R_i's principal log.
The letter B_{i+1} also names the picked log, so the sentence alone admits reading B:
compare with the log picked one step before.  Both are measured here, with what the
rule's rotation-only choice does to the translation, and the range of the subsequence
rule.  The checks are part of :mod:`derivations.paper_claims`' report.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable
from typing import Any

import mpmath as mp
import numpy as np
import sympy as sp

from derivations._render import Norm, measured, measured_row
from derivations._report import Check, Erratum, Noted
from derivations.common import tex
from simlie import exp, hat, log, vee
from simlie.interpolate import SimSpline, choose_logs
from simlie.sim3 import v_matrix

#: Working precision (digits) of reading B's angles.
DPS = 30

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
                    Norm(sp.Symbol("B") - sp.Symbol("B_i")),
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
        "k 1.9 about e_z: Y_i (angles)": tex(measured_row(f["wrap"]["arrival"], 5)),
        "its steps, and the nearest logs' steps": tex(measured_row(f["wrap"]["steps"], 5))
        + r",\quad "
        + tex(measured_row(f["wrap"]["best"], 5)),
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
        "branch_rule.chained_figures",
    )
    latex = {
        "chained reading, k 1.9 about e_z (angles)": tex(measured_row(f["wrap"]["chosen"], 5)),
        "its steps, and the nearest logs' steps": tex(measured_row(f["wrap"]["steps"], 5))
        + r",\quad "
        + tex(measured_row(f["wrap"]["best"], 5)),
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
        "branch_rule.translation_figures",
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
            sp.Matrix(
                [[measured(r["theta"], 2) for r in rows], [measured(r["u"], 5) for r in rows]]
            )
        ),
        "largest translation of the paper's spline by theta": tex(
            sp.Matrix([[measured(r["path"][method][0], 5) for r in rows]])
        ),
        "the same keyframes, principal logs and c2": tex(
            sp.Matrix(
                [
                    [measured(r["path"]["principal"][0], 5) for r in rows],
                    [measured(r["path"]["c2"][0], 5) for r in rows],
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
        "branch_rule.check_subsequence_rule",
    )
    latex = {
        "paper (Sec. VI), for i = 1, ..., m1": tex(sp.Eq(sp.Symbol("Y_i"), sp.Symbol("X_i"))),
        "rotation angles": tex(measured_row(angles, 4)),
        "Y_i (the rule), X_i (principal), i = 0..3": tex(
            sp.Eq(sp.Symbol("Y_i"), measured_row(chosen), evaluate=False)
        )
        + r",\quad "
        + tex(sp.Eq(sp.Symbol("X_i"), measured_row(principal), evaluate=False)),
        "at i = m1 = 3": tex(sp.Eq(sp.Symbol(f"Y_{m1}"), measured(chosen[m1])))
        + r"\neq "
        + tex(sp.Eq(sp.Symbol(f"X_{m1}"), measured(principal[m1]))),
    }
    return Check(
        "subsequence-range",
        "Sec. VI: 'Y_i = X_i for i = 1, ..., m1'",
        "erratum",
        derived,
        err,
        latex=latex,
    )
