"""Input checking shared by the public functions."""

from __future__ import annotations

from typing import Any

import numpy as np
from numpy.typing import NDArray

from simlie._errors import DTypeError, NonFiniteError, ShapeError

FloatArray = NDArray[np.float64]


def as_float_array(x: Any, trailing: tuple[int, ...], name: str) -> FloatArray:
    """``x`` as a float64 array whose last dimensions are ``trailing``.

    Integers and lower-precision floats are converted; booleans, complex numbers, objects
    and strings are refused, as are NaN and infinity.
    """
    arr = np.asarray(x)
    if arr.dtype == np.bool_ or arr.dtype.kind not in "iuf":
        raise DTypeError(f"{name} must hold real numbers, got dtype {arr.dtype}")
    want = "(..., " + ", ".join(map(str, trailing)) + ")"
    if arr.ndim < len(trailing) or arr.shape[arr.ndim - len(trailing) :] != trailing:
        raise ShapeError(f"{name} must have shape {want}, got {arr.shape}")
    arr = arr.astype(np.float64, copy=False)
    bad = ~np.isfinite(arr)
    if bad.any():
        where = first_index(bad.reshape(*arr.shape[: arr.ndim - len(trailing)], -1).any(axis=-1))
        raise NonFiniteError(f"{name}{where} holds NaN or infinity")
    return arr


def first_index(mask: NDArray[np.bool_]) -> str:
    """' at batch element (i, j, ...)' for the first True of a batch mask ('' for no batch)."""
    if mask.ndim == 0:
        return ""
    idx = tuple(int(i) for i in np.argwhere(mask)[0])
    return f" at batch element {idx}"


def require(ok: Any, error: type[Exception], message: str) -> None:
    """Raise ``error(message + location)`` for the first element where ``ok`` is False."""
    ok = np.asarray(ok, dtype=bool)
    if not ok.all():
        raise error(message.format(where=first_index(~ok)))


class Rows:
    """Where a 1-D run of batch elements sits in the caller's batch.

    Batches are processed in runs of consecutive elements (flattened, C order); a run
    starting at flat index ``offset`` of a batch of shape ``batch`` reports its first bad
    element in the caller's coordinates.
    """

    __slots__ = ("batch", "offset")

    def __init__(self, batch: tuple[int, ...], offset: int = 0) -> None:
        self.batch = batch
        self.offset = offset

    def require(self, ok: Any, error: type[Exception], message: str) -> None:
        """:func:`require` for a 1-D mask over this run's elements."""
        ok = np.asarray(ok, dtype=bool)
        if not ok.all():
            flat = self.offset + int(np.argmin(ok))
            where = (
                f" at batch element {tuple(int(i) for i in np.unravel_index(flat, self.batch))}"
                if self.batch
                else ""
            )
            raise error(message.format(where=where))
