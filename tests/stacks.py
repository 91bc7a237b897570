"""Import the optional stacks (PyTorch, JAX, Dask, the peers) for tests/test_stack_*.py.

In the default suite (``make test``) a test module whose stack is not installed is skipped
and says which package it wants.  In ``make test-stacks`` (``SIMLIE_REQUIRE_STACKS=1``) the
same absence is an error: that job exists to run these tests, so none may skip.
"""

from __future__ import annotations

import importlib
import os
from types import ModuleType

import pytest


def require(name: str) -> ModuleType:
    """Return the module `name`, or skip the calling test module (fail in the stacks job)."""
    if os.environ.get("SIMLIE_REQUIRE_STACKS") == "1":
        return importlib.import_module(name)
    return pytest.importorskip(name, reason=f"needs {name} (make test-stacks installs it)")
