"""The steps of ``simlie interpolate``: keyframes in, a fitted spline, its sample times.

The keyframes and their times are read and checked (every error names the file and the
row or element), the spline is fitted with any RuntimeWarning of the fit refused, and the
sample times are produced a slice of :data:`CHUNK` at a time (equally spaced times bit for
bit as ``np.linspace``, :func:`linspace_part`), so that a large ``--samples`` streams.
Internal: ``__all__`` is the interface of :mod:`simlie.cli` and of the tests.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from typing import TYPE_CHECKING, Any

import numpy as np

from simlie._cli_exits import CLIError
from simlie._cli_located import apply_located, checked, error_code, first_failure
from simlie._cli_read import Kind, Loaded, read_array
from simlie._cli_stderr import PROG, note
from simlie._validate import FloatArray
from simlie.errors import SimlieError

if TYPE_CHECKING:
    from simlie.interpolate import Method

__all__ = [
    "CHUNK",
    "MAX_SAMPLES",
    "Samples",
    "evaluate_located",
    "fit_spline",
    "linspace_part",
    "read_keyframes",
    "read_knot_times",
    "times_at",
]

#: Samples evaluated per step of ``interpolate`` (one progress update, one write each).
CHUNK = 4096
#: The most samples: past 2^53 the sample indices, floats in linspace, are no longer
#: distinct (and the sample count no longer fits the int64 products of the shapes).
MAX_SAMPLES = 2**53


def linspace_part(lo: float, hi: float, num: int, start: int, stop: int) -> FloatArray:
    """``np.linspace(lo, hi, num)[start:stop]``, bit for bit, without the other samples.

    The same operations as NumPy's ``linspace`` (index times step plus ``lo``; the last
    sample set to ``hi``), so that streaming changes no output.
    """
    y = np.arange(start, stop, dtype=np.float64)
    delta = hi - lo
    div = num - 1
    if div > 0:
        step = delta / div
        if step == 0:  # subnormal step: NumPy divides first (gh-5437)
            y /= div
            y *= delta
        else:
            y *= step
    else:
        y = y * delta
    y += lo
    if num > 1 and stop == num and stop > start:
        y[-1] = hi
    return y


@dataclass(frozen=True)
class Samples:
    """The sample times of ``interpolate``, produced a slice at a time."""

    shape: tuple[int, ...]
    part: Callable[[int, int], FloatArray]  # the flat times [start, stop)
    where: Callable[[int], str]  # flat index -> "t.json: element [3]" / "sample 4"
    extremes: tuple[int, ...]  # flat indices of the earliest and the latest time

    @property
    def count(self) -> int:
        return int(np.prod(self.shape, dtype=np.int64))

    def chunks(self) -> Iterator[FloatArray]:
        for start in range(0, self.count, CHUNK):
            yield self.part(start, min(start + CHUNK, self.count))


def read_keyframes(path: str, fmt: str | None, vectors: bool, tol: float, hint: str) -> Loaded:
    """The keyframes of ``path`` as SIM(3) matrices ``(m+1, 4, 4)``, each a member (``tol``).

    With ``vectors`` the file holds sim(3) 7-vectors xi, and the keyframes are exp(hat(xi)).
    """
    import simlie

    kind: Kind = "vectors" if vectors else "matrices"
    loaded = read_array(path, fmt, kind, hint)
    if vectors:
        loaded.array = apply_located(lambda v: simlie.exp(simlie.hat(v)), loaded, kind)
    keys = loaded.array
    if keys.shape[-2:] != (4, 4) or keys.ndim != 3 or keys.shape[0] < 2:
        raise CLIError(
            f"{loaded.name}: keyframes must be at least two 4x4 SIM(3) matrices, shape "
            f"(m+1, 4, 4); got {keys.shape}"
        )
    apply_located(lambda a: simlie.log(a, tol=tol), loaded, "matrices")  # locate non-members
    return loaded


def read_knot_times(path: str, count: int) -> FloatArray:
    """The ``count`` keyframe times of ``path``, checked to increase strictly."""
    knot_file = read_array(path, None, "times")
    knots = knot_file.array.reshape(-1)
    if knots.shape[0] != count:
        raise CLIError(f"{knot_file.name}: {knots.shape[0]} knot times for {count} keyframes")
    not_increasing = knots[1:] <= knots[:-1]  # not np.diff: 1e308 - (-1e308) overflows
    if not_increasing.any():
        i = int(np.argmax(not_increasing)) + 1
        raise CLIError(f"{knot_file.where((i,))}: knot times must be strictly increasing")
    return knots


def fit_spline(
    loaded: Loaded, knots: FloatArray | None, method: Method, extrapolate: bool, tol: float
) -> Any:
    """The SimSpline through the keyframes of ``loaded``; its warnings noted on stderr.

    A RuntimeWarning during the fit (an overflow) means a wrong spline: it is an error.
    """
    import simlie

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            spline = simlie.SimSpline(
                loaded.array, knots, method=method, extrapolate=extrapolate, tol=tol
            )
        except SimlieError as exc:
            raise CLIError(f"{loaded.name}: {exc}", error_code(exc)) from None
    for w in caught:
        if issubclass(w.category, RuntimeWarning):  # an overflow in the fit: a wrong spline
            raise CLIError(
                f"{loaded.name}: numerical failure while fitting the spline ({w.message}); "
                "refusing to write a result that may be wrong",
                1,
            )
    for w in caught:
        note(f"{PROG} interpolate: warning: {w.message}")
    return spline


def times_at(times_file: Loaded, lo: float, hi: float, extrapolate: bool) -> Samples:
    """The sample times read from a file (any shape), inside ``[lo, hi]`` unless
    ``extrapolate``."""
    t = times_file.array
    if not extrapolate:
        bad = (t < lo) | (t > hi)
        if bad.any():
            index = tuple(int(i) for i in np.argwhere(bad)[0])
            raise CLIError(
                f"{times_file.where(index)}: time {float(t[index]):g} is outside the knot "
                f"range [{lo:g}, {hi:g}] (pass --extrapolate)"
            )
    flat = t.reshape(-1)

    def element(i: int) -> str:
        return times_file.where(tuple(int(j) for j in np.unravel_index(i, t.shape)))

    ends = (int(np.argmin(flat)), int(np.argmax(flat))) if flat.size else ()
    return Samples(t.shape, lambda a, b: flat[a:b], element, ends)


def evaluate_located(
    func: Callable[[FloatArray], FloatArray], part: FloatArray, start: int, samples: Samples
) -> FloatArray:
    """``func(part)``, the times ``part`` being samples ``start, ...``; errors name the time."""
    func = checked(func)
    try:
        return func(part)
    except SimlieError as exc:
        first: SimlieError = exc
    i = first_failure(func, part)
    try:
        func(part[i : i + 1])
    except SimlieError as exc:
        first = exc
    where = samples.where(start + i)
    raise CLIError(f"{where}: at time {float(part[i]):g}: {first}", error_code(first)) from None
