"""Library calls of the ``simlie`` command line, their errors located at the first bad element.

A batch is evaluated vectorized; only when it fails is the first failing element found, by
bisection over the batch (each half evaluated vectorized, about twice the cost of the
successful call), so that the one line on stderr names the file and the row or element.
A floating-point RuntimeWarning inside the library counts as a failure (:func:`checked`).
Internal: ``__all__`` is the interface of :mod:`simlie.cli` and of the tests.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable

import numpy as np

from simlie._cli_exits import CLIError
from simlie._cli_read import Kind, Loaded, trailing
from simlie._validate import FloatArray
from simlie.errors import NumericalFailure, SimlieError, SplineConvergenceError

__all__ = [
    "apply_located",
    "checked",
    "error_code",
    "first_failure",
]


def checked(func: Callable[[FloatArray], FloatArray]) -> Callable[[FloatArray], FloatArray]:
    """``func`` with NumPy's RuntimeWarnings turned into :class:`NumericalFailure`.

    Such a warning means an overflow or an invalid operation inside the library: the
    result may be silently wrong, so it is refused rather than written.
    """

    def call(x: FloatArray) -> FloatArray:
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)
            try:
                return func(x)
            except RuntimeWarning as exc:
                raise NumericalFailure(
                    f"numerical failure ({exc}); refusing to write a result that may be wrong"
                ) from None

    return call


def error_code(exc: SimlieError) -> int:
    """The exit status of a library error: 1 if the computation failed, 2 for bad input."""
    return 1 if isinstance(exc, SplineConvergenceError | NumericalFailure) else 2


def first_failure(func: Callable[[FloatArray], FloatArray], part: FloatArray) -> int:
    """Index of the first element of ``part`` (along axis 0) on which ``func`` raises.

    By bisection, each half evaluated vectorized (about twice the cost of one call).
    """
    lo, hi = 0, part.shape[0]
    while hi - lo > 1:  # a failure lies in [lo, hi)
        mid = (lo + hi) // 2
        try:
            func(part[lo:mid])
            lo = mid
        except SimlieError:
            hi = mid
    return lo


def apply_located(
    func: Callable[[FloatArray], FloatArray], loaded: Loaded, kind: Kind
) -> FloatArray:
    """``func(loaded.array)``; a :class:`SimlieError` is reported at the first bad element.

    The element is found by bisection over the batch (each half evaluated vectorized), so a
    failure costs about twice the successful call.  A floating-point RuntimeWarning counts
    as a failure (:func:`checked`).
    """
    func = checked(func)
    arr = loaded.array
    try:
        return func(arr)
    except SimlieError as exc:
        first_error: SimlieError = exc
    axes = trailing(kind)
    batch = arr.shape[: arr.ndim - axes]
    if not batch:
        raise CLIError(f"{loaded.name}: {first_error}", error_code(first_error)) from None
    flat = arr.reshape(-1, *arr.shape[arr.ndim - axes :])
    lo = first_failure(func, flat)
    try:
        func(flat[lo])
    except SimlieError as exc:
        index = tuple(int(i) for i in np.unravel_index(lo, batch))
        raise CLIError(f"{loaded.where(index)}: {exc}", error_code(exc)) from None
    raise CLIError(f"{loaded.name}: {first_error}", error_code(first_error)) from None
