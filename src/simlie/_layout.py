"""How SIM(3) batches are laid out for the kernels, and the float64 limits of ``e^lam``.

Shared by :mod:`simlie.sim3`, :mod:`simlie.simn` and the spline, so that each is defined
once.  Internal: the names in ``__all__`` are the interface those modules and the tests
use (CONTRIBUTING.md, "Internal interfaces").

The kernels work on *entry rows*: the 16 entries of each 4x4 matrix of a flattened batch
as 16 contiguous rows of length k (entry ``4 i + j`` is row ``i``, column ``j``), so that
every generated expression runs over contiguous 1-D arrays.  A batch is taken in runs of
:data:`CHUNK` elements, short enough for a run's temporaries to stay in cache.
"""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

import numpy as np

from simlie._validate import FloatArray, Rows

__all__ = [
    "BLOCK",
    "CHUNK",
    "GROUP_TOP",
    "LOG_MAX",
    "LOG_UNDER",
    "algebra_rows",
    "all_finite",
    "entry_rows",
    "entry_runs",
    "flat",
    "group_rows",
]

#: e^lam is finite for lam <= LOG_MAX (float64).
LOG_MAX = float(np.log(np.finfo(np.float64).max))
#: e^lam rounds to 0 below -1075 ln 2 (half the smallest subnormal); this bound is just
#: above it, so e^lam >= 2^-1074 for lam >= LOG_UNDER.
LOG_UNDER = -745.13

#: Batch elements per pass of exp and log.  One pass makes tens of temporaries of this
#: length; beyond the core's cache they cost memory traffic, and time per element grew by
#: 1.5-2x from 10^4 to 10^6 elements (benchmarks/bench_sim3.py --chunk sweeps this).
CHUNK = 8192

#: The entry rows of the 3x3 block, row-major.
BLOCK = (0, 1, 2, 4, 5, 6, 8, 9, 10)
#: The entry row of each of the 12 outputs of a group kernel: the 3x3 block row-major,
#: then the translation column.
GROUP_TOP = (*BLOCK, 3, 7, 11)


def flat(a: Any) -> Any:
    """``a`` as a contiguous 1-D array (a view where it already is one)."""
    return np.ascontiguousarray(a).reshape(-1)


def entry_rows(x: FloatArray) -> FloatArray:
    """The 16 entries of each 4x4 matrix of ``x`` (..., 4, 4) as 16 contiguous rows
    (16, k) over the flattened batch."""
    return np.ascontiguousarray(x.reshape(-1, 16).T)


def entry_runs(arr: FloatArray, chunk: int = CHUNK) -> Iterator[tuple[slice, FloatArray, Rows]]:
    """Runs of ``chunk`` elements of ``arr`` (..., 4, 4): the run's slice of the flattened
    batch, its entry rows (16, k) and where it sits in the batch (one empty run if the
    batch is empty)."""
    rows = arr.reshape(-1, 16)
    for start in range(0, max(rows.shape[0], 1), chunk):
        run = slice(start, start + chunk)
        yield run, np.ascontiguousarray(rows[run].T), Rows(arr.shape[:-2], start)


def group_rows(top: tuple[FloatArray, ...]) -> FloatArray:
    """Entry rows (16, k) of ``[[a, t], [0, 0, 0, 1]]`` from the 12 outputs (k,) of a
    group kernel (``a`` row-major, then ``t``: :data:`GROUP_TOP`)."""
    out = np.zeros((16, top[0].shape[0]))
    for k, value in zip(GROUP_TOP, top, strict=True):
        out[k] = value
    out[15] = 1.0
    return out


def algebra_rows(parts: tuple[FloatArray, ...]) -> FloatArray:
    """Entry rows (16, k) of ``hat(u0, u1, u2, w0, w1, w2, lam)`` from seven arrays (k,)."""
    u0, u1, u2, w0, w1, w2, lam = parts
    out = np.zeros((16, u0.shape[0]))
    for k, value in (
        (0, lam), (1, -w2), (2, w1), (3, u0),
        (4, w2), (5, lam), (6, -w0), (7, u1),
        (8, -w1), (9, w0), (10, lam), (11, u2),
    ):  # fmt: skip
        out[k] = value
    return out


def all_finite(parts: tuple[FloatArray, ...]) -> FloatArray:
    """Where every one of the arrays ``parts`` (all of one shape) is finite."""
    ok = np.isfinite(parts[0])
    for part in parts[1:]:
        ok &= np.isfinite(part)
    return ok
