"""The errata found by the derivations, and the slips of the text they note, as data."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from dataclasses import dataclass
from typing import Any, Literal

from derivations import _cache
from derivations._modules import MODULES as MODULES
from derivations._report import Check, Erratum, Noted


def all_checks(*, fresh: bool = False) -> list[Check]:
    """Every module's checks(), in MODULES order, through :mod:`derivations._cache`
    (``fresh``: computed anew, and the cache refreshed)."""
    out: list[Check] = []
    for name in MODULES:
        out.extend(_cache.module_checks(name, fresh=fresh))
    return out


def collect(checks: Iterable[Check] | None = None) -> list[Erratum]:
    """Errata recorded by the checks, first occurrence of each key, in module order.

    Pass ``checks`` (e.g. from a report run) to avoid reading them again;
    otherwise they come from the cache (computed there if missing, a few minutes).
    """
    seen: dict[str, Erratum] = {}
    for check in all_checks() if checks is None else checks:
        if check.status == "erratum":
            assert check.erratum is not None, check.key
            seen.setdefault(check.erratum.key, check.erratum)
    return list(seen.values())


def noted(checks: Iterable[Check] | None = None) -> list[Noted]:
    """Slips of the text recorded as ``noted`` (not checks), first of each key, in order."""
    seen: dict[str, Noted] = {}
    for check in all_checks() if checks is None else checks:
        if check.status == "noted":
            assert check.note is not None, check.key
            seen.setdefault(check.note.key, check.note)
    return list(seen.values())


# --- the errata as a paper reader cites them ------------------------------------------------

Severity = Literal["mathematical error", "imprecision", "typo"]

#: What each severity means, as the errata page says it.
SEVERITIES: dict[str, str] = {
    "mathematical error": "a statement or equation that is false as printed",
    "imprecision": "true in intent, but the printed range, rule or wording is wrong or incomplete",
    "typo": "a wrong letter, number or word; nothing mathematical depends on it",
}


@dataclass(frozen=True)
class Citation:
    """An erratum or a noted slip, as a reader of the paper cites it.

    Attributes
    ----------
    key : str
        The key of the :class:`~derivations._report.Erratum` or
        :class:`~derivations._report.Noted` it describes.
    section : str
        The paper's section (and paragraph) where the passage is.
    equation : str
        The numbered equation, proposition, theorem or figure concerned ("" if none).
    quotes : tuple of str
        The paper's words, exactly (reStructuredText; the paper's formulas, flattened in its
        text, retyped as ``:math:`` roles).
    correction : str
        What holds instead, in words (reStructuredText).
    formula : str
        The correction as a display formula (LaTeX), "" when it is a matter of words.
    severity : str
        One of :data:`SEVERITIES`.
    reconstruction : str
        Non-empty when the check measures simlie's reconstruction of a construction the
        paper describes but does not print: what was reconstructed.
    """

    key: str
    section: str
    equation: str
    quotes: tuple[str, ...]
    correction: str
    formula: str
    severity: Severity
    reconstruction: str = ""


_RULE = (
    "Then, we pick for the log of :math:`R_{i+1}` the matrix :math:`B_{i+1}` among "
    ":math:`B'_{i+1}` and :math:`B''_{i+1}` which minimizes "
    r":math:`-\frac{1}{2} \operatorname{tr}((B_{i+1} - B_i)^2)`."
)

CITATIONS: tuple[Citation, ...] = (
    Citation(
        "eigenvalues-of-V",
        "Section V, the paragraph before Proposition 5.1",
        "Proposition 5.1",
        (
            r"Therefore, the eigenvalues of :math:`V` are 1 and :math:`\lambda \pm i\theta_j`, "
            r"for :math:`j = 1, \dots, m`.",
        ),
        r"The eigenvalues of :math:`V` are :math:`\varphi(z)` at the eigenvalues "
        r":math:`z` of :math:`\Gamma = \lambda I + \Omega`, as the paragraph's own eq. (27) "
        r"gives; :math:`\lambda \pm i\theta_j` are eigenvalues of :math:`\Gamma`, not of "
        r":math:`V`, and 1 is one only if :math:`\lambda = 0`.  The conclusion (when "
        ":math:`V` is singular) stands.",
        r"\operatorname{spec} V = \{\varphi(\lambda)\ (\text{if } 2m < n)\} \cup "
        r"\{\varphi(\lambda \pm i\theta_j) : j = 1, \dots, m\}, \qquad "
        r"\varphi(z) = \frac{e^z - 1}{z},\ \varphi(0) = 1",
        "mathematical error",
    ),
    Citation(
        "curve-length",
        "Section VI, after eq. (41)",
        "Eq. (41)",
        (
            r"We have :math:`\gamma(0) = R_1` and :math:`\gamma(1) = R_2`, and it can be "
            r"easily shown that the length :math:`L(\gamma)` of the curve :math:`\gamma` is "
            r":math:`L(\gamma) = \int_0^1 \langle \gamma'(t), \gamma'(t) \rangle^{1/2}\, dt "
            r"= \| B_2 - B_1 \|`.",
        ),
        r"The body velocity of :math:`\gamma` is :math:`J_r(x(t))\,(b_2 - b_1)`, with "
        r":math:`x(t) = (1 - t) b_1 + t b_2` and :math:`J_r` the right Jacobian of exp, "
        r"which shortens directions across the axis by :math:`2|\sin(\theta/2)|/\theta`: "
        r":math:`\|B_2 - B_1\|` is an upper bound of the length, attained when "
        r":math:`B_1, B_2` are parallel; the rule that follows minimises this bound, a proxy.",
        r"L(\gamma) = \int_0^1 \| J_r(x(t))\,(b_2 - b_1) \|\, dt \;\le\; \| B_2 - B_1 \|",
        "mathematical error",
    ),
    Citation(
        "c2-at-junctions",
        "Section VI, the paragraph of eq. (43); announced in Section III",
        "Eq. (43)",
        (
            "Since we apply the exponential map to all these logs and since "
            r":math:`e^{Y_{m_1}} = e^{X_{m_1}}, e^{Y_{m_1+m_2}} = e^{X_{m_1+m_2}}, \dots` (43) "
            r"in the end, we obtain :math:`C^2` continuous interpolating splines in "
            r":math:`\mathrm{SIM}(3)`.",
        ),
        r"Equal values of :math:`e^Y` and :math:`e^X` do not give equal velocities: the "
        r"body velocity is :math:`J_r` of the log times the log's velocity, and "
        r":math:`J_r(Y) \ne J_r(X)` when :math:`Y \ne X`.  The spliced motion is "
        r":math:`C^0` at the junctions, not :math:`C^2`.",
        r"\omega(t_{m_1}^-) = J_r(Y_{m_1})\, \dot y \;\ne\; J_r(X_{m_1})\, \dot y "
        r"= \omega(t_{m_1}^+) \quad \text{although } e^{Y_{m_1}} = e^{X_{m_1}}",
        "mathematical error",
    ),
    Citation(
        "c2-full-spline",
        "Section VI, the paragraph of eq. (43); Section III",
        "Eq. (43)",
        (
            "Since the exponential map removes the discontinuities, we obtain "
            r":math:`C^2`-continuous motions in :math:`\mathrm{SIM}(3)`.",
            r"To handle splines with :math:`C^0` discontinuities, we derive slightly "
            "different equations to compute the de Boor control points, inspired by the "
            "derivation in Section 6.8 of Gallier [5].",
        ),
        "On whole splines through the paper's junctions the body velocity and acceleration "
        'jump at every junction; ``method="c2"`` (simlie\'s own fit, :math:`C^2` in the '
        "group) removes the jumps at every knot.",
        r"\max_{\text{junctions}} \frac{|\Delta v(t_k)|}{|v(t_k)|} \gg \varepsilon "
        r"\quad\text{(paper's construction)}, \qquad "
        r"\max_{\text{knots}} \frac{|\Delta v(t_k)|}{|v(t_k)|} \approx \varepsilon "
        r"\quad\text{(c2)}",
        "mathematical error",
        reconstruction="The paper describes its spliced splines (jumps at the junctions, "
        "first and second derivatives matched there, de Boor control points after Gallier's "
        "Section 6.8) but prints neither the equations nor code.  The figures measure "
        'simlie\'s reconstruction of that construction (``SimSpline(..., method="paper")``'
        "), not a spline the paper gives; the single-junction erratum above "
        "(``c2-at-junctions``) needs no reconstruction.",
    ),
    Citation(
        "branch-rule-translation",
        "Section VI, before eq. (39) and after eq. (42)",
        "Eq. (42)",
        (
            "The problem really has to do with computing the logarithm of the rotation part "
            r":math:`R_i` of a transformation :math:`A_i \in \mathrm{SIM}(3)`.",
            _RULE,
        ),
        "The rule looks at rotations only, but the branch it picks fixes :math:`V` and "
        r"hence the translation part :math:`u = V^{-1} w` of the log: near a half-turn "
        r"with :math:`\lambda = 0` it picks the :math:`2\pi - \theta` branch, where "
        r":math:`V` is nearly singular and :math:`|u|` grows like :math:`2\pi/\theta`, and "
        "the interpolated translation makes a long excursion.  A choice of branch has to "
        "weigh the translation part too.",
        r"\left|\varphi\bigl(i(2\pi - \theta)\bigr)\right| = "
        r"\frac{2 \sin(\theta/2)}{2\pi - \theta} \quad\Rightarrow\quad "
        r"|u| = |V^{-1} w| \approx \frac{2\pi}{\theta}\, |w| \quad (\lambda = 0)",
        "imprecision",
    ),
    Citation(
        "subsequence-range",
        "Section VI, the construction of the subsequences",
        "",
        (
            r"Next, we form the longest subsequence :math:`(X_0, Y_1, \dots, Y_{m_1})` such "
            r"that :math:`Y_i = X_i` for :math:`i = 1, \dots, m_1`;",
        ),
        r"The first subsequence ends at the junction :math:`m_1`, where "
        r":math:`Y_{m_1} \ne X_{m_1}` (as the next paragraph says): the range stops one "
        "short.",
        r"Y_i = X_i \quad (i = 1, \dots, m_1 - 1), \qquad Y_{m_1} \ne X_{m_1}",
        "imprecision",
    ),
    Citation(
        "half-turn",
        "Section V, proof of Theorem 5.2, Case 2",
        "Theorem 5.2",
        (r"In fact, we may assume that :math:`0 < \theta_j < \pi`.",),
        r"A half-turn, such as :math:`R = \operatorname{diag}(1, -1, -1)`, has no log with "
        r":math:`0 < \theta < \pi` (its trace forces :math:`\theta = \pi`); the angles must "
        r"be allowed up to :math:`\pi`.  :math:`V` stays invertible there.",
        r"0 < \theta_j \le \pi",
        "imprecision",
    ),
    Citation(
        "proposition-4.3",
        "Section V, proof of Theorem 5.2, before eq. (31)",
        "Eq. (31)",
        (r"From Proposition 4.3, we have :math:`e^\Gamma = e^\lambda e^\Omega.` (31)",),
        "The paper has Propositions 4.1 and 4.2 and Theorem 4.3, no Proposition 4.3; "
        r":math:`e^{\lambda I + \Omega} = e^\lambda e^\Omega` is Proposition 4.2 (eq. (8)).",
        r"e^\Gamma = e^\lambda e^\Omega \quad \text{(Proposition 4.2, eq. (8))}",
        "typo",
    ),
    Citation(
        "thm52-w-not-u",
        "Section V, proof of Theorem 5.2, after eq. (28)",
        "Eq. (28)",
        (
            r"where :math:`\alpha \in \mathbb{R}_+`, :math:`R \in SO(n)` and "
            r":math:`u \in \mathbb{R}^n`, we must show",
        ),
        r"The translation of :math:`A` in eq. (28) is :math:`w`; :math:`u` is the unknown "
        r"of eq. (33), :math:`V u = w`.",
        r"\alpha \in \mathbb{R}_+,\quad R \in SO(n),\quad w \in \mathbb{R}^n",
        "typo",
    ),
    Citation(
        "log-triple-alpha",
        "Section VI, the paragraph after eq. (42)",
        "",
        (
            r"Similarly, each log :math:`X \in \mathrm{sim}(3)` is a triple "
            r":math:`(B, \alpha, v)`, where :math:`B \in \mathrm{so}(3)`, "
            r":math:`\alpha \in \mathbb{R}`, and :math:`v \in \mathbb{R}^3`.",
        ),
        r"The scalar part of a log is :math:`\lambda = \ln \alpha` (the paragraph itself "
        r"computes :math:`\lambda_i = \log(\alpha_i)`).",
        r"X = (B, \lambda, v), \quad \lambda = \ln \alpha \in \mathbb{R}",
        "typo",
    ),
    Citation(
        "fig1-caption",
        "Section VII and the caption of Fig. 1",
        "Fig. 1",
        (
            "In Fig. 1, we interpolate the motion of the toroidal object between two deformations",
            "Fig. 1: Interpolation of the motion of a toroidal object between three given "
            "deformations.",
        ),
        "The text and the caption disagree on the number of deformations (two or three); "
        "the figure alone cannot say which is meant.",
        "",
        "typo",
    ),
    Citation(
        "fig2-object",
        "Section VII and the caption of Fig. 2",
        "Fig. 2",
        (
            "We used a toroidal object in Fig. 1 and Fig. 2.",
            "Fig. 2: Interpolation of an elliptical model of the earth between three deformations.",
        ),
        "Fig. 2 shows the earth model (as Fig. 3 does), not the torus.",
        "",
        "typo",
    ),
    Citation(
        "branch-rule-chained-reading",
        "Section VI, after eq. (42)",
        "Eq. (42)",
        (
            r"we compute the principal logs :math:`B_i` and :math:`B'_{i+1}` of :math:`R_i` "
            r"and :math:`R_{i+1}`",
            _RULE,
        ),
        r"The letter :math:`B_{i+1}` also names the log picked at step :math:`i + 1`, which "
        r"invites reading :math:`B_i` as the log picked one step before; the paper's "
        r"construction (the pairs :math:`(X_i, Y_{i+1})`) compares with the principal log "
        r"of :math:`R_i`, and under that reading the rule is minimal (check "
        "``branch-rule-minimal``).  The other reading would not minimise.",
        "",
        "imprecision",
    ),
)


#: Short titles (the errata page's headings and its sidebar).
TITLES: dict[str, str] = {
    "eigenvalues-of-V": "The eigenvalues of V",
    "curve-length": "The length of the curve (41)",
    "c2-at-junctions": "C² motion at a junction",
    "c2-full-spline": "C² motion along whole splines",
    "branch-rule-translation": "The branch rule and the translation",
    "subsequence-range": "The range of the first subsequence",
    "half-turn": "Half-turns in the proof of Theorem 5.2",
    "proposition-4.3": "“Proposition 4.3”",
    "thm52-w-not-u": "The translation of A in (28)",
    "log-triple-alpha": "The scalar part of a log",
    "fig1-caption": "Fig. 1: two or three deformations",
    "fig2-object": "Fig. 2: torus or earth model",
    "branch-rule-chained-reading": "Which B_i the branch rule compares with",
}


def citation(key: str) -> Citation:
    """The :class:`Citation` of an erratum or noted slip (``KeyError`` if none)."""
    for c in CITATIONS:
        if c.key == key:
            return c
    raise KeyError(f"no citation for erratum or slip {key!r} in derivations.errata.CITATIONS")


# --- the evidence, as small tables (computed by the derivations' own figure functions) ----

#: A table: its header and its rows, cells in reStructuredText.
Table = tuple[list[str], list[list[str]]]


def _vec(v: Any, digits: int = 4) -> str:
    return "(" + ", ".join(f"{float(x):.{digits}f}" for x in v) + ")"


def _complex(z: complex) -> str:
    if not z.imag:
        return f"{z.real:.6f}"
    sign = "+" if z.imag > 0 else "-"
    return f"{z.real:.6f} {sign} {abs(z.imag):.6f}i"


def _eigenvalue_table() -> Table:
    from derivations.invertibility import erratum_figures

    f = erratum_figures()
    cols = [
        sorted(f[k], key=lambda z: (z.imag, z.real)) for k in ("printed", "derived", "eig_of_V")
    ]
    header = [
        r"printed: 1, :math:`\lambda \pm i\theta`",
        r"derived: :math:`\varphi(\lambda)`, :math:`\varphi(\lambda \pm i\theta)`",
        ":math:`\\operatorname{eig} V`, :math:`V` from the exponential of the block matrix",
    ]
    rows = [[_complex(c[i]) for c in cols] for i in range(len(cols[0]))]
    return header, rows


def _length_table() -> Table:
    from derivations.paper_claims import length_figures

    f = length_figures()
    header = [
        "pair",
        ":math:`b_1`",
        ":math:`b_2`",
        r"length :math:`L(\gamma)`",
        r"printed :math:`\|B_2 - B_1\|`",
    ]
    rows = [
        [name, _vec(p), _vec(q), f"{float(f[length]):.6f}", f"{float(f[norm]):.6f}"]
        for name, p, q, length, norm in (
            ("not parallel", f["B1"], f["B2"], "length", "norm"),
            ("parallel", f["P1"], f["P2"], "par_length", "par_norm"),
        )
    ]
    return header, rows


def _junction_table() -> Table:
    from derivations.paper_claims import junction_figures

    f = junction_figures()
    header = [
        "side of the junction",
        "log",
        r"log-space velocity :math:`\dot y`",
        r"body angular velocity :math:`J_r(\cdot)\,\dot y`",
    ]
    rows = [
        [r"left, :math:`Y = X - 2\pi e_z`", _vec(f["Y"]), _vec(f["v"]), _vec(f["wY"])],
        ["right, :math:`X`", _vec(f["X"]), _vec(f["v"]), _vec(f["wX"])],
        ["jump", "", "0", f"{float(f['gap']):.4f}"],
    ]
    return header, rows


def _translation_table() -> Table:
    from derivations.branch_rule import translation_figures

    f = translation_figures("paper")
    header = [
        r"step :math:`\pi - \theta`, :math:`\theta` =",
        r":math:`|u|` of the picked log",
        r":math:`\operatorname{cond} V`",
        "largest translation: paper's rule",
        "principal logs",
        '``"c2"``',
    ]
    rows = [
        [
            f"{r['theta']:g}",
            f"{r['u']:.4g}",
            f"{r['cond']:.4g}",
            f"{r['path']['paper'][0]:.4g}",
            f"{r['path']['principal'][0]:.4g}",
            f"{r['path']['c2'][0]:.4g}",
        ]
        for r in f["rows"]
    ]
    return header, rows


def _subsequence_table() -> Table:
    import numpy as np

    from derivations.branch_rule import _about_z
    from simlie import log, vee
    from simlie.interpolate import choose_logs

    angles = [0.5, 1.5, 2.8, 4.0]
    x = vee(log(_about_z(angles)))
    y, junctions, _ = choose_logs(x)
    header = [":math:`i`", "rotation angle", r":math:`Y_i` (rule)", r":math:`X_i` (principal)"]
    rows = []
    for i, a in enumerate(angles):
        mark = " (junction :math:`m_1`)" if i in set(np.asarray(junctions).tolist()) else ""
        rows.append([f"{i}{mark}", f"{a:g}", f"{y[i, 5]:.4f}", f"{x[i, 5]:.4f}"])
    return header, rows


def _half_turn_table() -> Table:
    import sympy as sp

    theta = sp.Symbol("theta", real=True)
    trace = -1  # of diag(1, -1, -1)
    header = [r"angles allowed", r"solutions of :math:`1 + 2\cos\theta = \operatorname{tr} R = -1`"]
    rows = []
    for label, interval in (
        (r"printed, :math:`0 < \theta < \pi`", sp.Interval.open(0, sp.pi)),
        (r":math:`0 < \theta \le \pi`", sp.Interval.Lopen(0, sp.pi)),
    ):
        sol = sp.solveset(sp.Eq(1 + 2 * sp.cos(theta), trace), theta, interval)
        rows.append([label, f":math:`{sp.latex(sol)}`"])
    return header, rows


def _spline_table() -> Table:
    from derivations.interp_claims import spline_figures

    f = spline_figures()
    header = [
        "method",
        "junctions",
        "velocity jump at junctions",
        "acceleration jump at junctions",
        "velocity / acceleration jump elsewhere",
        "keyframe error",
    ]
    rows = [
        [
            f'``"{m}"``',
            ", ".join(str(j) for j in f[m]["junctions"]) or "none",
            f"{f[m]['v_junction']:.3g}",
            f"{f[m]['a_junction']:.3g}",
            f"{f[m]['v_other']:.2g} / {f[m]['a_other']:.2g}",
            f"{f[m]['keyframe_error']:.2g}",
        ]
        for m in ("paper", "principal", "c2")
    ]
    return header, rows


_EVIDENCE: dict[str, Callable[[], Table]] = {
    "eigenvalues-of-V": _eigenvalue_table,
    "curve-length": _length_table,
    "c2-at-junctions": _junction_table,
    "branch-rule-translation": _translation_table,
    "subsequence-range": _subsequence_table,
    "half-turn": _half_turn_table,
    "c2-full-spline": _spline_table,
}


def evidence_tables(*, fresh: bool = False) -> dict[str, Table]:
    """Erratum key -> its evidence table, from the derivations' figure functions (a few
    seconds; through :mod:`derivations._cache`)."""
    return _cache.cached(
        "errata-evidence", lambda: {k: f() for k, f in _EVIDENCE.items()}, fresh=fresh
    )
