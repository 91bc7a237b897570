"""Errors and warnings of :mod:`simlie.interpolate` (all errors derive from SimlieError)."""

from __future__ import annotations

from simlie._errors import SimlieError


class KnotError(SimlieError):
    """The knot times are not strictly increasing, or their spacing is out of range."""


class OutOfRangeError(SimlieError):
    """A spline was evaluated outside ``[t_0, t_m]`` with ``extrapolate=False``."""


class SplineConvergenceError(SimlieError, ArithmeticError):
    """The knot velocities of ``method="c2"`` were not found, or the fit failed its check.

    Parameters
    ----------
    message : str
        What stopped, where, and what to do.
    iterations : int, optional
        Newton iterations done.
    residual : float, optional
        The largest residual of the knot velocities' system, relative to the magnitudes
        it is computed from (the iteration stops below ``32 eps``), or the measure that
        failed the fit's self-check.
    knot : int, optional
        The knot where that residual (or failed measure) is largest.

    Attributes
    ----------
    iterations, residual, knot : int, float, int or None
    """

    def __init__(
        self,
        message: str,
        *,
        iterations: int | None = None,
        residual: float | None = None,
        knot: int | None = None,
    ) -> None:
        super().__init__(message)
        self.iterations = iterations
        self.residual = residual
        self.knot = knot


class HalfTurnWarning(UserWarning):
    """Consecutive keyframes differ by a rotation of exactly pi: the short way is ambiguous.

    The spline then follows the axis that :func:`simlie.log` returns at a half-turn (the
    sign making the largest axis component positive), deterministically.
    """
