"""Every derivation's checks run in the suite; errata and noted slips are well-formed data.

This file is the suite's real run of the derivations: every module's ``checks()`` is
computed here (``fresh``, never read from :mod:`derivations._cache`) and the results are
stored in the cache, which the docs build of ``tests/test_docs.py`` then reads (the two
files share an xdist group, so they run on one worker, this one first).
"""

from __future__ import annotations

import pytest

from derivations import _cache
from derivations.errata import MODULES, collect, noted

pytestmark = pytest.mark.xdist_group("derivations-then-docs")


@pytest.fixture(scope="module")
def all_checks() -> dict[str, list]:
    # The docs' tables too (free here: the checks have computed them in this process).
    return _cache.docs_results(fresh=True)


@pytest.mark.parametrize("name", MODULES)
def test_derivation_checks(all_checks: dict[str, list], name: str) -> None:
    checks = all_checks[name]
    assert any(c.status != "noted" for c in checks), f"{name}.checks() checked nothing"
    for c in checks:
        assert c.status in ("verified", "derived", "erratum", "noted"), c
        assert (c.status == "erratum") == (c.erratum is not None), c
        assert (c.status == "noted") == (c.note is not None), c


def test_errata_found(all_checks: dict[str, list]) -> None:
    flat = [c for cs in all_checks.values() for c in cs]
    errata = collect(flat)
    keys = {e.key for e in errata}
    # The derivations must find the eigenvalue slip of Section V and the C2 claim; the
    # branch rule's erratum is the translation one (the rule is minimal in rotation).
    assert {"eigenvalues-of-V", "c2-at-junctions", "curve-length"} <= keys
    assert "branch-rule-translation" in keys and "branch-rule-not-minimal" not in keys
    assert any(c.key == "branch-rule-minimal" and c.status == "verified" for c in flat)
    for e in errata:
        assert e.paper_claim and e.derived and e.check, e


def test_noted_slips_are_not_checks(all_checks: dict[str, list]) -> None:
    flat = [c for cs in all_checks.values() for c in cs]
    slips = {n.key for n in noted(flat)}
    assert {
        "fig1-caption",
        "fig2-object",
        "proposition-4.3",
        "thm52-w-not-u",
        "log-triple-alpha",
        "branch-rule-chained-reading",
    } <= slips
    assert not slips & {e.key for e in collect(flat)}
    for n in noted(flat):
        assert n.paper_text and n.reading and n.source, n


def test_mutations_cover_the_checks(all_checks: dict[str, list]) -> None:
    # tests/test_mutations.py mutates every check of the modules it covers.
    from test_mutations import COVERED, MUTATIONS, NOT_MUTATED

    keys = {c.key for name in COVERED for c in all_checks[name] if c.status != "noted"}
    listed = set(MUTATIONS) | set(NOT_MUTATED)
    assert keys == listed, (keys - listed, listed - keys)
