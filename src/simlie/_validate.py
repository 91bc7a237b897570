"""Input checking shared by the public functions.

Data arrays are converted by :func:`float_input` (ragged nested lists, booleans, complex
numbers and strings refused, NaN and infinity refused); the tolerance and the branch
index of :func:`simlie.log_branch` by :func:`check_tol` and :func:`check_integers`.
Membership messages gain :func:`precision_note` when the input was stored in a format
whose rounding alone can exceed the tolerance.

Internal: the names in ``__all__`` are the interface the other modules and the tests
use (CONTRIBUTING.md, "Internal interfaces").
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Callable
from decimal import Decimal
from typing import Any

import numpy as np
from numpy.typing import NDArray

from simlie.errors import DTypeError, NonFiniteError, ParameterError, ShapeError

__all__ = [
    "FloatArray",
    "Rows",
    "as_array",
    "as_float_array",
    "check_integers",
    "check_tol",
    "first_index",
    "float_input",
    "no_hint",
    "precision_note",
    "require",
    "vector_hint",
]

FloatArray = NDArray[np.float64]

_INT64 = np.iinfo(np.int64)


def as_array(x: Any, name: str) -> NDArray[Any]:
    """``np.asarray(x)``, with a ragged nested sequence refused as a :class:`ShapeError`
    that says where the rows first differ (NumPy's own message names no element)."""
    try:
        return np.asarray(x)
    except ValueError:
        where = _first_ragged(x, name)
        raise ShapeError(
            f"{name} is a ragged nested sequence, not an array: {where or 'its rows differ'}"
        ) from None


def _first_ragged(x: Any, name: str) -> str:
    """Where the nesting of ``x`` first stops being rectangular, level by level."""
    level: list[tuple[tuple[int, ...], Any]] = [((), x)]
    while level:
        seqs = [(p, v) for p, v in level if _is_sequence(v)]
        if not seqs:
            return ""
        if len(seqs) != len(level):
            scalar = next(p for p, v in level if not _is_sequence(v))
            where = _label(name, seqs[0][0])
            return f"{where} is a sequence where {_label(name, scalar)} is a number"
        first = len(seqs[0][1])
        for p, v in seqs:
            if len(v) != first:
                return (
                    f"{_label(name, p)} has {len(v)} entries where "
                    f"{_label(name, seqs[0][0])} has {first}"
                )
        level = [((*p, i), item) for p, v in seqs for i, item in enumerate(v)]
    return ""


def _label(name: str, path: tuple[int, ...]) -> str:
    return name + "".join(f"[{i}]" for i in path)


def _is_sequence(v: Any) -> bool:
    return isinstance(v, (list, tuple)) or (isinstance(v, np.ndarray) and v.ndim > 0)


def no_hint(shape: tuple[int, ...]) -> str:
    """No hint for a shape error."""
    return ""


def _all_finite(arr: FloatArray) -> bool:
    """Whether every entry of a float64 array is finite, by one summation: a NaN or an
    infinity makes the sum NaN or infinite, so a finite sum proves every entry finite (a
    sum that overflows answers False, and the caller checks entry by entry)."""
    with np.errstate(over="ignore", invalid="ignore"):
        return bool(np.isfinite(np.add.reduce(arr, axis=None)))


def float_input(
    x: Any,
    trailing: tuple[int, ...],
    name: str,
    hint: Callable[[tuple[int, ...]], str] = no_hint,
) -> tuple[FloatArray, np.dtype[Any]]:
    """``x`` as a float64 array whose last dimensions are ``trailing``, and the dtype it
    came in.

    Integers and other-precision floats are converted; booleans, complex numbers, strings
    and objects (exact Python numbers too, with a pointer to the conversion) are refused,
    as are NaN, infinity, values beyond the float64 range (long double), masked entries
    of a masked array and ragged nested sequences.  ``hint(shape)`` is appended to the
    shape error (a pointer to the function the caller probably meant).
    """
    arr = as_array(x, name)
    if arr.dtype == object:
        raise DTypeError(_object_message(arr, name))
    if arr.dtype == np.bool_ or arr.dtype.kind not in "iuf":
        raise DTypeError(f"{name} must hold real numbers, got dtype {arr.dtype}")
    want = "(..., " + ", ".join(map(str, trailing)) + ")"
    if arr.ndim < len(trailing) or arr.shape[arr.ndim - len(trailing) :] != trailing:
        raise ShapeError(f"{name} must have shape {want}, got {arr.shape}{hint(arr.shape)}")
    batch = arr.shape[: arr.ndim - len(trailing)]

    def per_element(mask: NDArray[np.bool_]) -> str:
        return first_index(np.asarray(mask.reshape(*batch, -1).any(axis=-1)))

    if isinstance(x, np.ma.MaskedArray) and np.ma.getmaskarray(x).any():
        # np.asarray keeps the data under the mask, which is no value of the user's.
        where = per_element(np.ma.getmaskarray(x))
        raise NonFiniteError(f"{name}{where} has masked (missing) entries")
    dtype = arr.dtype
    if dtype == np.float64 and _all_finite(arr):
        return arr, dtype
    finite_in = np.isfinite(arr)
    with np.errstate(over="ignore"):  # long double beyond float64: inf, reported below
        arr = arr.astype(np.float64, copy=False)
    bad = ~np.isfinite(arr)
    if bad.any():
        beyond = bad & finite_in
        if beyond.any():
            where = per_element(beyond)
            raise NonFiniteError(
                f"{name}{where} holds a value beyond the float64 range (|x| > 1.8e308)"
            )
        raise NonFiniteError(f"{name}{per_element(bad)} holds NaN or infinity")
    return arr, dtype


def _object_message(arr: NDArray[Any], name: str) -> str:
    """Why an object array is refused, and for one of exact Python numbers (``Fraction``,
    ``Decimal``, integers beyond int64) how to pass it: NumPy makes such arrays, and
    their values are real, so 'must hold real numbers' alone would mislead."""
    flat = arr.reshape(-1)
    if flat.size == 0 or not all(_is_real_number(v) for v in flat):
        return f"{name} must hold real numbers, got dtype object"
    kinds = sorted({type(v).__name__ for v in flat})
    return (
        f"{name} is an object array of Python numbers ({', '.join(kinds)}), not a numeric "
        f"array: convert it first, e.g. numpy.asarray({name}, dtype=float)"
    )


def _is_real_number(v: Any) -> bool:
    if isinstance(v, (bool, np.bool_)):
        return False
    return isinstance(v, (numbers.Real, Decimal))


def as_float_array(x: Any, trailing: tuple[int, ...], name: str) -> FloatArray:
    """:func:`float_input` without the original dtype."""
    return float_input(x, trailing, name)[0]


def vector_hint(shape: tuple[int, ...]) -> str:
    """For a ``(..., 7)`` array given where a matrix is expected: how to make one."""
    if len(shape) >= 1 and shape[-1] == 7 and (len(shape) == 1 or shape[-2] != 7):
        return (
            " (a 7-vector xi = (u, w, lam) is a tangent vector: simlie.hat(xi) makes it the"
            " 4x4 sim(3) matrix that exp takes, as in simlie.exp(simlie.hat(xi)))"
        )
    return ""


def check_tol(tol: Any, name: str = "tol") -> float:
    """``tol`` as a float after checking that it is a real number, finite and >= 0.

    Python and NumPy real numbers are accepted (``Fraction`` and ``Decimal`` included);
    booleans, complex numbers, strings, arrays and ``numpy.ma.masked`` are not.
    """
    if tol is np.ma.masked or isinstance(tol, np.ma.MaskedArray):
        raise ParameterError(f"{name} must be a real number, got a masked value")
    if _is_real_number(tol):
        try:
            value = float(tol)
        except OverflowError:  # an integer beyond the float64 range
            value = math.inf
        except ValueError:  # a signalling Decimal NaN
            value = math.nan
    else:
        arr = np.asarray(tol)
        if arr.ndim != 0 or arr.dtype == np.bool_ or arr.dtype.kind not in "iuf":
            raise ParameterError(f"{name} must be a real number, got {tol!r}")
        value = float(arr)
    if not (math.isfinite(value) and value >= 0):
        raise ParameterError(
            f"{name} must be finite and >= 0 (it bounds a relative deviation; 0 asks for "
            f"exact membership), got {value!r}"
        )
    return value + 0.0  # -0.0 as 0.0 (messages print it)


def precision_note(dtype: np.dtype[Any], tol: float, name: str) -> str:
    """A note for membership errors on data stored in fewer than 64 bits.

    Rounding each entry of an exact similarity block ``alpha R`` (``|entries| <= alpha``)
    to unit roundoff ``u`` moves each entry of ``M^T M / alpha^2`` by at most
    ``2 sqrt(3) u`` (first order), and the scale estimate by as much again: a defect of
    about ``7 u < 4 eps``.  The algebra's deviation is at most ``2 u`` of the block.  So
    when ``4 eps`` of the input format exceeds ``tol``, its rounding alone can fail the
    check.
    """
    if dtype.kind != "f" or dtype.itemsize >= 8:
        return ""
    eps = float(np.finfo(dtype).eps)
    if 4 * eps <= tol:
        return ""
    return (
        f"; {name} was given as {dtype} (eps = {eps:.3g}), whose rounding alone can exceed "
        f"tol={tol:g}: precision is the likely cause (pass float64 data, or tol >= "
        f"{4 * eps:.2g})"
    )


def check_integers(k: Any, batch: tuple[int, ...], name: str) -> NDArray[np.int64]:
    """``k`` (Python or NumPy integers) as int64 broadcast to ``batch``.

    Refuses floats, booleans and other non-integers, and integers outside the int64 range
    (which NumPy's ``astype`` would wrap around), naming the first offending element.
    """
    kk = as_array(k, name)
    if kk.dtype == object:
        flat = kk.reshape(-1)
        ok = [isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in flat]
        if not all(ok):
            bad = flat[ok.index(False)]
            raise DTypeError(f"{name} must hold integers, got {type(bad).__name__} {bad!r}")
        values = [int(v) for v in flat]
        fits = np.array([_INT64.min <= v <= _INT64.max for v in values], dtype=bool)
        _require_fits(fits.reshape(kk.shape), kk.reshape(-1), name)
        kk = np.array(values, dtype=np.int64).reshape(kk.shape)
    elif kk.dtype == np.bool_ or kk.dtype.kind not in "iu":
        raise DTypeError(f"{name} must hold integers, got dtype {kk.dtype}")
    elif kk.dtype.kind == "u" and kk.dtype.itemsize >= 8:
        _require_fits(kk <= np.uint64(_INT64.max), kk.reshape(-1), name)
    try:
        return np.broadcast_to(kk.astype(np.int64), batch)
    except ValueError:
        raise ShapeError(
            f"{name} of shape {kk.shape} does not broadcast to the batch {batch}"
        ) from None


def _require_fits(fits: NDArray[np.bool_], flat: NDArray[Any], name: str) -> None:
    if not fits.all():
        value = flat[int(np.argmin(fits.reshape(-1)))]
        raise ParameterError(
            f"{name}{first_index(~fits)} = {int(value)} does not fit in a 64-bit signed integer"
        )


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
