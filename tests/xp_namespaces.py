"""The array namespaces simlie.xp is tested on, for tests/test_stack_xp*.py.

Each namespace is ``(name, to_array, to_numpy)``.  NumPy is always there (with
array-api-compat, the ``xp`` extra); array-api-strict where installed (the strictest
reading of the standard, in the ``stacks`` extra); PyTorch and JAX through
``tests.stacks.require`` (skipped in the default suite, required in ``make test-stacks``).
JAX is switched to float64 (``jax_enable_x64``) on import.
"""

from __future__ import annotations

import importlib.util
import os
from collections.abc import Callable
from typing import Any

import numpy as np

from tests.stacks import require

REQUIRED = os.environ.get("SIMLIE_REQUIRE_STACKS") == "1"

Namespace = tuple[str, Callable[[np.ndarray], Any], Callable[[Any], np.ndarray]]


def _numpy() -> Namespace:
    require("array_api_compat")
    return ("numpy", np.asarray, np.asarray)


def _strict() -> Namespace | None:
    # in make test-stacks (the ``stacks`` extra carries it) its absence is an error
    if importlib.util.find_spec("array_api_strict") is None and not REQUIRED:
        return None
    xs = require("array_api_strict")

    return ("array_api_strict", xs.asarray, np.asarray)


def torch_namespace() -> Namespace:
    torch = require("torch")
    return ("torch", torch.asarray, lambda t: t.detach().cpu().numpy())


def jax_namespace() -> Namespace:
    jax = require("jax")
    jax.config.update("jax_enable_x64", True)
    import jax.numpy as jnp

    return ("jax", jnp.asarray, np.asarray)


def value_namespaces() -> list[Namespace]:
    """NumPy (and array-api-strict where installed): no optional stack needed."""
    strict = _strict()
    return [_numpy(), *([strict] if strict else [])]
