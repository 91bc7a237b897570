"""Evaluation helpers of :class:`simlie.interpolate.SimSpline` (internal): locating times
on the knots, the c2 pieces' Hermite jet, and the log-scale recomposition of the points
whose direct product is not representable; where an evaluation failed, in words.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
from numpy.typing import NDArray

from simlie._c2fit import hermite_value
from simlie._evaluate import LOG_OVER, LogScaleBases, halved_product, recompose
from simlie._layout import all_finite
from simlie._validate import FloatArray, as_float_array, first_index
from simlie.errors import OutOfRangeError, ResultOverflowError


def locate(times: FloatArray, t: Any, extrapolate: bool) -> tuple[FloatArray, Any, FloatArray]:
    """``t`` as a float array, the segment of each time (the right one at a knot, the end
    ones outside) and the local time in it; :class:`OutOfRangeError` for a time outside
    ``[times[0], times[-1]]`` unless ``extrapolate``."""
    tt = as_float_array(t, (), "t")
    lo, hi = times[0], times[-1]
    outside = (tt < lo) | (tt > hi)
    if not extrapolate and outside.any():
        where = first_index(outside)
        value = float(tt[np.unravel_index(int(np.argmax(outside)), tt.shape)])
        raise OutOfRangeError(
            f"t{where} = {value:g} is outside [{lo:g}, {hi:g}] (pass extrapolate=True "
            "to continue the end pieces)"
        )
    idx = np.clip(np.searchsorted(times, tt, side="right") - 1, 0, len(times) - 2)
    return tt, idx, tt - times[idx]


def point_text(h: FloatArray, seg: Any, tau: Any) -> str:
    """'segment i, local time tau', and whether that is an extrapolation (``h`` the knot
    spacings)."""
    seg, tau = int(seg), float(tau)
    outside = tau < 0 or tau > h[seg]
    return f"segment {seg}, local time {tau:g}" + (" (extrapolated)" if outside else "")


def refuse_chart(p: FloatArray, where: Callable[[int], str]) -> None:
    """Raise for the first chart point of ``p`` (7, k) whose exp is not a finite
    similarity: ResultOverflowError where the chart itself overflows (far
    extrapolation: the caller's t is finite; ``where(j)`` names point j), else nothing:
    the caller raises what :func:`simlie.exp` raises."""
    k = int(np.argmin(np.isfinite(p).all(axis=0)))
    if not np.isfinite(p[:, k]).all():
        raise ResultOverflowError(f"the spline's chart overflows float64 at {where(k)}")


def hermite_parameter(s: FloatArray, rev: Any) -> tuple[FloatArray, FloatArray]:
    """The Hermite parameter and its complement ``(s, 1 - s)`` of a c2 piece at ``s =
    tau / h``, swapped on pieces based at their right keyframe (``rev``: the piece's
    own time runs from that keyframe, ``h - tau``); each is 0 exactly at its end."""
    t = 1 - s
    return np.where(rev, t, s), np.where(rev, s, t)


def hermite_jet(
    r: FloatArray, v: FloatArray, q: FloatArray, s: FloatArray, t: FloatArray, h: FloatArray
) -> tuple[FloatArray, FloatArray, FloatArray]:
    """P, dP/ds / h and d^2P/ds^2 / h^2 of the c2 piece :func:`hermite_value` at ``s``
    (``t = 1 - s``), in the piece's own time."""
    p = hermite_value(r, v, q, s, t, h)
    dp = 6 * s * t * (r / h) + t * (1 - 3 * s) * v + s * (3 * s - 2) * q
    ddp = ((6 - 12 * s) * (r / h) + (6 * s - 4) * v + (6 * s - 2) * q) / h
    return p, dp, ddp


def log_scale_rows(
    top: tuple[FloatArray, ...],
    redo: NDArray[np.bool_],
    bases: tuple[FloatArray, LogScaleBases],
    points: tuple[NDArray[np.intp], FloatArray],
    where: Callable[[int], str],
) -> tuple[FloatArray, ...]:
    """``top`` (entry rows of k points) with the points ``redo`` (k,) composed in
    log-scale (:func:`recompose`), from the bases' entry rows and log-scale forms
    (``bases``) and the points' segments and chart points (``points``: (k,), (7, k));
    ``where(j)`` names point j in errors."""
    base_rows, log_bases = bases
    idx, p = points
    out = [np.array(row, dtype=np.float64) for row in top]
    # Chart points whose own e^lam overflows: the product in two halves.
    halve = redo & (p[6] > LOG_OVER)
    if halve.any():
        at = np.flatnonzero(halve)
        again = halved_product(base_rows, idx[at], p[:, at])
        for row, value in zip(out, again, strict=True):
            row[at] = value
        redo = redo & ~(halve & all_finite(tuple(out)))
    at = np.flatnonzero(redo)
    if at.size:
        again = recompose(
            log_bases, [row[at] for row in out], (idx[at], p[:, at]), lambda k: where(at[k])
        )
        for row, value in zip(out, again, strict=True):
            row[at] = value
    return tuple(out)
