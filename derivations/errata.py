"""The errata found by the derivations, and the slips of the text they note, as data."""

from __future__ import annotations

import importlib
from collections.abc import Iterable

from derivations._report import Check, Erratum, Noted

MODULES = (
    "integrals",
    "rodrigues",
    "theorem43",
    "v_inverse",
    "invertibility",
    "theorem52",
    "paper_series",
    "paper_claims",
    "interp_claims",
    "hermite",
    "kernel_series",
    "jacobians",
    "sim2",
    "kernels",
)


def all_checks() -> list[Check]:
    """Every module's checks(), in MODULES order."""
    out: list[Check] = []
    for name in MODULES:
        out.extend(importlib.import_module(f"derivations.{name}").checks())
    return out


def collect(checks: Iterable[Check] | None = None) -> list[Erratum]:
    """Errata recorded by the checks, first occurrence of each key, in module order.

    Pass ``checks`` (e.g. from a report run) to avoid re-running all derivations (~30 s).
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
