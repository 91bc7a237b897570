"""Every derivation's checks run in the suite; errata are well-formed data."""

from __future__ import annotations

import importlib

import pytest

from derivations.errata import MODULES, collect


@pytest.fixture(scope="module")
def all_checks() -> dict[str, list]:
    return {name: importlib.import_module(f"derivations.{name}").checks() for name in MODULES}


@pytest.mark.parametrize("name", MODULES)
def test_derivation_checks(all_checks: dict[str, list], name: str) -> None:
    checks = all_checks[name]
    assert checks, f"{name}.checks() returned nothing"
    for c in checks:
        assert c.status in ("verified", "derived", "erratum"), c
        assert (c.status == "erratum") == (c.erratum is not None), c


def test_errata_found(all_checks: dict[str, list]) -> None:
    errata = collect([c for cs in all_checks.values() for c in cs])
    keys = {e.key for e in errata}
    # The derivations must find the eigenvalue slip of Section V and the C2 claim.
    assert {"eigenvalues-of-V", "c2-at-junctions", "curve-length"} <= keys
    for e in errata:
        assert e.paper_claim and e.derived and e.check, e
