"""Errors and warnings of :mod:`simlie.interpolate` (all errors derive from SimlieError)."""

from __future__ import annotations

from simlie._errors import SimlieError


class KnotError(SimlieError):
    """The knot times are not strictly increasing."""


class OutOfRangeError(SimlieError):
    """A spline was evaluated outside ``[t_0, t_m]`` with ``extrapolate=False``."""


class SplineConvergenceError(SimlieError, ArithmeticError):
    """The iteration for the knot velocities of ``method="c2"`` did not converge.

    Parameters
    ----------
    message : str
    iterations : int, optional
        Iterations done (the cap ``max_iter``).
    residual : float, optional
        The last update of the knot velocities, relative to the velocity scale (the
        iteration stops below ``64 eps``).

    Attributes
    ----------
    iterations : int or None
    residual : float or None
    """

    def __init__(
        self, message: str, *, iterations: int | None = None, residual: float | None = None
    ) -> None:
        super().__init__(message)
        self.iterations = iterations
        self.residual = residual


class HalfTurnWarning(UserWarning):
    """Consecutive keyframes differ by a rotation of exactly pi: the short way is ambiguous.

    The spline then follows the axis that :func:`simlie.log` returns at a half-turn (the
    sign making the largest axis component positive), deterministically.
    """
