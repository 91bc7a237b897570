# ruff: noqa: E501  (a table: the LaTeX of one numbered item of the paper a line)
"""What the paper numbers: its equations (1)-(43) and its propositions and theorems.

This is a description of the paper's layout (where each numbered item is, what it is), read
from the paper's text; it holds no verdict.  Verdicts come from the derivations' checks,
which name the equations they check in their titles (``simlie_pages.references``).
"""

from __future__ import annotations

from typing import NamedTuple


class Numbered(NamedTuple):
    """One numbered item of the paper."""

    label: str  # "Eq. (20)", "Theorem 4.3"
    section: str  # the paper's section, "IV"
    what: str  # what it states, in words (reStructuredText)
    part_of: str = ""  # the statement (or proof) it belongs to


#: The paper's numbered equations, in order: (1) to (43), none missing.
EQUATIONS: tuple[Numbered, ...] = (
    Numbered("Eq. (1)", "II", r"the rotation group :math:`SO(n)`"),
    Numbered(
        "Eq. (2)",
        "II",
        r"a similarity as the matrix :math:`\left(\begin{smallmatrix} \alpha R & u \\ 0 & 1 \end{smallmatrix}\right)`",
    ),
    Numbered("Eq. (3)", "III", r"the Lie algebra :math:`\mathrm{sim}(n)`"),
    Numbered(
        "Eq. (4)",
        "IV",
        r":math:`B = \left(\begin{smallmatrix} \Gamma & u \\ 0 & 0 \end{smallmatrix}\right)`",
        "Proposition 4.1",
    ),
    Numbered(
        "Eq. (5)",
        "IV",
        r":math:`e^B = \left(\begin{smallmatrix} e^\Gamma & V u \\ 0 & 1 \end{smallmatrix}\right)`",
        "Proposition 4.1",
    ),
    Numbered("Eq. (6)", "IV", r"the powers :math:`B^n`", "Proposition 4.1 (proof)"),
    Numbered(
        "Eq. (7)", "IV", r":math:`B` with :math:`\Gamma = \lambda I + \Omega`", "Proposition 4.2"
    ),
    Numbered(
        "Eq. (8)",
        "IV",
        r":math:`e^B = \left(\begin{smallmatrix} e^\lambda e^\Omega & V u \\ 0 & 1 \end{smallmatrix}\right)`",
        "Proposition 4.2",
    ),
    Numbered("Eq. (9)", "IV", r":math:`V` as a series and as an integral", "Proposition 4.2"),
    Numbered("Eq. (10)", "IV", r":math:`B \in \mathrm{sim}(n)`"),
    Numbered("Eq. (11)", "IV", r":math:`e^B \in SIM(n)`"),
    Numbered("Eq. (12)", "IV", r":math:`V` for :math:`\mathrm{sim}(n)`, as (9)"),
    Numbered("Eq. (13)", "IV", r"the integral :math:`\int_0^1 e^{\lambda t} e^{t\Omega}\,dt`"),
    Numbered("Eq. (14)", "IV", r":math:`\Omega \in \mathrm{so}(3)` from :math:`(a, b, c)`"),
    Numbered("Eq. (15)", "IV", "Rodrigues' formula for :math:`e^\\Omega`"),
    Numbered("Eq. (16)", "IV", r":math:`B \in \mathrm{sim}(3)`", "Theorem 4.3"),
    Numbered(
        "Eq. (17)",
        "IV",
        r":math:`e^B = \left(\begin{smallmatrix} e^\lambda e^\Omega & V u \\ 0 & 1 \end{smallmatrix}\right)`",
        "Theorem 4.3",
    ),
    Numbered("Eq. (18)", "IV", r":math:`\Omega` from :math:`(a, b, c)`", "Theorem 4.3"),
    Numbered("Eq. (19)", "IV", r":math:`V` for :math:`\theta \ne 0, \lambda = 0`", "Theorem 4.3"),
    Numbered("Eq. (20)", "IV", r":math:`V` for :math:`\theta \ne 0, \lambda \ne 0`", "Theorem 4.3"),
    Numbered("Eq. (21)", "IV", r":math:`V` for :math:`\theta = 0`", "Theorem 4.3 (proof)"),
    Numbered(
        "Eq. (22)", "IV", r":math:`V` as integrals of sines and cosines", "Theorem 4.3 (proof)"
    ),
    Numbered(
        "Eq. (23)",
        "IV",
        r"the primitive of :math:`e^{(\lambda + i\theta)t}`",
        "Theorem 4.3 (proof)",
    ),
    Numbered(
        "Eq. (24)", "IV", r":math:`\int_0^1 e^{\lambda t} \sin\theta t\,dt`", "Theorem 4.3 (proof)"
    ),
    Numbered(
        "Eq. (25)", "IV", r":math:`\int_0^1 e^{\lambda t} \cos\theta t\,dt`", "Theorem 4.3 (proof)"
    ),
    Numbered(
        "Eq. (26)", "IV", r":math:`V` assembled from (24) and (25), as (20)", "Theorem 4.3 (proof)"
    ),
    Numbered("Eq. (27)", "V", r"the series of :math:`(e^z - 1)/z`"),
    Numbered(
        "Eq. (28)",
        "V",
        r"a similarity :math:`A = \left(\begin{smallmatrix} \alpha R & w \\ 0 & 1 \end{smallmatrix}\right)`",
        "Theorem 5.2 (proof)",
    ),
    Numbered(
        "Eq. (29)",
        "V",
        r"the log sought, :math:`B = \left(\begin{smallmatrix} \Gamma & u \\ 0 & 0 \end{smallmatrix}\right)`",
        "Theorem 5.2 (proof)",
    ),
    Numbered("Eq. (30)", "V", r":math:`A = e^B`", "Theorem 5.2 (proof)"),
    Numbered("Eq. (31)", "V", r":math:`e^\Gamma = e^\lambda e^\Omega`", "Theorem 5.2 (proof)"),
    Numbered("Eq. (32)", "V", r":math:`e^\lambda e^\Omega = \alpha R`", "Theorem 5.2 (proof)"),
    Numbered("Eq. (33)", "V", r":math:`V u = w`", "Theorem 5.2 (proof)"),
    Numbered("Eq. (34)", "VI", r"the example's logs :math:`B_1 = \frac{2\pi}{3}\hat e_z = -B_2`"),
    Numbered("Eq. (35)", "VI", r"their affine interpolation :math:`(1 - 2t) B_1`"),
    Numbered("Eq. (36)", "VI", r":math:`R(t) = e^{(1-2t)B_1}`, through the identity"),
    Numbered("Eq. (37)", "VI", r"the :math:`4\pi/3` log :math:`B_2'`"),
    Numbered("Eq. (38)", "VI", r":math:`(1 - t)B_1 + tB_2'`, through the half-turn"),
    Numbered("Eq. (39)", "VI", r"the inner product :math:`-\frac12 \mathrm{tr}(B_1 B_2)`"),
    Numbered("Eq. (40)", "VI", r":math:`B \in \mathrm{so}(3)` from :math:`(a, b, c)`"),
    Numbered("Eq. (41)", "VI", r"the curve :math:`\gamma(t) = e^{(1-t)B_1 + tB_2}`"),
    Numbered("Eq. (42)", "VI", r"the second log :math:`B''_{i+1}` of :math:`R_{i+1}`"),
    Numbered("Eq. (43)", "VI", r":math:`e^{Y_{m_1}} = e^{X_{m_1}}, \dots` at the junctions"),
)

#: The paper's propositions and theorems (it has no lemmas or corollaries).
STATEMENTS: tuple[Numbered, ...] = (
    Numbered(
        "Proposition 4.1",
        "IV",
        r":math:`e^B` for :math:`B = \left(\begin{smallmatrix} \Gamma & u \\ 0 & 0 \end{smallmatrix}\right)`, eqs. (4)-(6)",
    ),
    Numbered(
        "Proposition 4.2", "IV", r"the same for :math:`\Gamma = \lambda I + \Omega`, eqs. (7)-(9)"
    ),
    Numbered(
        "Theorem 4.3",
        "IV",
        r"the closed form of :math:`e^B` on :math:`\mathrm{sim}(3)`, eqs. (16)-(26)",
    ),
    Numbered("Proposition 5.1", "V", r"when :math:`V` is invertible"),
    Numbered("Theorem 5.2", "V", r"exp is onto :math:`SIM(n)`; the log, eqs. (28)-(33)"),
)

#: Other names the checks' titles use for the statements.
ALIASES = {
    "Proposition": ("Proposition", "Prop."),
    "Theorem": ("Theorem", "Thm."),
}
