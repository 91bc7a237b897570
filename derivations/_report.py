"""Records that derivations return, and the errata they find."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

Status = Literal["verified", "erratum", "derived", "noted"]
#: How a caption of ``Check.latex`` starts when it shows what the paper prints ("paper (24)",
#: "paper, Prop. 4.1"; not "paper's method", a measurement of simlie's reconstruction).
PRINTED = ("paper (", "paper, ")


@dataclass(frozen=True)
class Erratum:
    """A statement of the paper that the derivations refute.

    Attributes
    ----------
    key : str
        Short stable identifier, e.g. ``"eigenvalues-of-V"``.
    location : str
        Where the paper says it (section, equation, figure).
    paper_claim : str
        What the paper prints, paraphrased in plain text.
    derived : str
        What is derived or measured instead (with the figures).
    check : str
        The function (``module.function``) or test that shows it.
    """

    key: str
    location: str
    paper_claim: str
    derived: str
    check: str


@dataclass(frozen=True)
class Noted:
    """A slip of the text that is recorded but is not a check: nothing in it can fail.

    Misprinted letters, a citation of a statement that does not exist, a caption that
    disagrees with the text, an ambiguous notation: what the paper prints is read and
    compared by eye, and the record says so instead of counting an assertion on a
    transcription as a verification.

    Attributes
    ----------
    key, location : str
        As for :class:`Erratum`.
    paper_text : str
        What the paper prints (quoted or paraphrased).
    reading : str
        How it should read, and any figures that go with it.
    source : str
        Where the record is made (``module.function``).
    """

    key: str
    location: str
    paper_text: str
    reading: str
    source: str


@dataclass(frozen=True)
class Check:
    """One line of the derivation report.

    ``status`` is ``"verified"`` when the paper's printed statement was derived
    and found equal, ``"derived"`` when the result is not in the paper (e.g. the
    closed form of V^-1) and was derived and self-checked, and ``"erratum"``
    when the printed statement is wrong; then ``erratum`` says how.  ``"noted"``
    records a slip of the text (``note`` says which); it is not a check and the
    report does not count it as one.

    ``latex`` holds the check's objects as LaTeX (``sympy.latex``), by caption.  A
    caption that starts with ``"paper"`` ("paper (24)", "paper (Sec. V, Prop. 5.1)") holds
    what the paper prints, built from the module's printed-form function that the check
    compares with (never retyped): :attr:`printed`; the others what was derived or
    computed: :attr:`derived`.  The docs set the two side by side.
    """

    key: str
    title: str
    status: Status
    detail: str = ""
    erratum: Erratum | None = field(default=None, compare=False)
    note: Noted | None = field(default=None, compare=False)
    latex: dict[str, str] = field(default_factory=dict, compare=False)

    @property
    def printed(self) -> dict[str, str]:
        """The entries of :attr:`latex` that show what the paper prints."""
        return {k: v for k, v in self.latex.items() if k.startswith(PRINTED)}

    @property
    def derived(self) -> dict[str, str]:
        """The entries of :attr:`latex` that show what was derived or computed."""
        return {k: v for k, v in self.latex.items() if not k.startswith(PRINTED)}
