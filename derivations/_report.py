"""Records that derivations return, and the errata they find."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

Status = Literal["verified", "erratum", "derived"]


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
class Check:
    """One line of the derivation report.

    ``status`` is ``"verified"`` when the paper's printed statement was derived
    and found equal, ``"derived"`` when the result is not in the paper (e.g. the
    closed form of V^-1) and was derived and self-checked, and ``"erratum"``
    when the printed statement is wrong; then ``erratum`` says how.
    """

    key: str
    title: str
    status: Status
    detail: str = ""
    erratum: Erratum | None = field(default=None, compare=False)
    latex: dict[str, str] = field(default_factory=dict, compare=False)
