"""The errata found by the derivations, and the slips of the text they note, as data."""

from __future__ import annotations

from collections.abc import Iterable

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
