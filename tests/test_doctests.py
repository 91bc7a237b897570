"""The Examples sections of the public docstrings run and give what they show."""

from __future__ import annotations

import doctest

import pytest

import simlie._log_branch
import simlie._v_invertibility
import simlie.backend
import simlie.conventions
import simlie.errors
import simlie.interpolate
import simlie.jacobians
import simlie.sim3
import simlie.simn

MODULES = [
    simlie.sim3,
    simlie.simn,
    simlie._log_branch,  # simn.log_branch
    simlie._v_invertibility,  # simn.v_eigenvalues, v_condition, is_v_invertible
    simlie.interpolate,
    simlie.jacobians,
    simlie.backend,
    simlie.conventions,
    simlie.errors,
]


@pytest.mark.parametrize("module", MODULES)
def test_docstring_examples(module: object) -> None:
    result = doctest.testmod(module, optionflags=doctest.ELLIPSIS | doctest.NORMALIZE_WHITESPACE)
    assert result.attempted > 0, "no examples found"
    assert result.failed == 0, f"{result.failed} of {result.attempted} examples failed"
