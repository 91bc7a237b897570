"""Every exception and warning simlie raises, in one public module (as ``numpy.exceptions``).

All errors derive from :class:`SimlieError`, itself a ``ValueError``: ``except
simlie.SimlieError`` catches any of them, and code written against plain ``ValueError``
keeps working.  Several also derive from the built-in exception that names their kind, so
that code catching the built-in keeps catching them (multiple inheritance)::

    ValueError
    └── SimlieError
        ├── ShapeError                  an array has the wrong shape
        ├── DTypeError                  (also TypeError) not a real numeric array
        ├── NonFiniteError              NaN or infinity in the input
        ├── NotInAlgebraError           not in sim(n) within tol
        ├── NotInGroupError             not in SIM(n) within tol
        ├── SingularVError              (also ArithmeticError) V is singular
        ├── ResultOverflowError         (also OverflowError) not representable in float64
        │   └── AngleOverflowError      |omega| beyond the largest float64
        ├── ParameterError              a parameter (tol, k, a backend name) out of range
        ├── DegenerateAlignmentError    align: the best rotation is not unique
        ├── KnotError                   knot times not increasing or badly spaced
        ├── OutOfRangeError             a spline evaluated outside its knots
        ├── SplineConvergenceError      (also ArithmeticError) the C2 fit did not converge
        ├── BackendUnavailableError     (also RuntimeError) the C backend cannot be built
        └── NumericalFailure            the command line refused a RuntimeWarning's result

    UserWarning
    └── HalfTurnWarning                 consecutive keyframes a half-turn apart

All but :class:`NumericalFailure` are also exported by ``simlie`` itself
(``simlie.NotInGroupError``, ...), and :class:`BackendUnavailableError` by
:mod:`simlie.backend`, where it was defined before.  The command line's own exit-status
carriers (``CLIError``, and ``Terminated`` for SIGTERM and SIGHUP, a ``BaseException`` as
``KeyboardInterrupt`` is) never leave :func:`simlie.cli.main` and live with it.

Examples
--------
>>> import numpy as np, simlie
>>> from simlie.errors import NotInGroupError
>>> try:
...     simlie.log(np.diag([1.0, 1.0, -1.0, 1.0]))  # a reflection
... except NotInGroupError as exc:
...     print(type(exc).__name__, isinstance(exc, ValueError))
NotInGroupError True
"""

from __future__ import annotations

__all__ = [
    "AngleOverflowError",
    "BackendUnavailableError",
    "DTypeError",
    "DegenerateAlignmentError",
    "HalfTurnWarning",
    "KnotError",
    "NonFiniteError",
    "NotInAlgebraError",
    "NotInGroupError",
    "NumericalFailure",
    "OutOfRangeError",
    "ParameterError",
    "ResultOverflowError",
    "ShapeError",
    "SimlieError",
    "SingularVError",
    "SplineConvergenceError",
]


class SimlieError(ValueError):
    """Base class of simlie's errors on bad input or unrepresentable results."""


# --- input and results of the SIM(n) functions --------------------------------------------


class ShapeError(SimlieError):
    """An array has the wrong shape (e.g. not ``(..., 4, 4)``)."""


class DTypeError(SimlieError, TypeError):
    """An array is not real numeric (complex, object, string, boolean)."""


class NonFiniteError(SimlieError):
    """An input holds NaN or infinity."""


class NotInAlgebraError(SimlieError):
    """A matrix is not in sim(n) within the tolerance."""


class NotInGroupError(SimlieError):
    """A matrix is not in SIM(n) within the tolerance."""


class SingularVError(SimlieError, ArithmeticError):
    """V(omega, lambda) is singular (lambda = 0 and a rotation angle in 2 pi Z \\ {0})."""


class ResultOverflowError(SimlieError, OverflowError):
    """The result is not representable in float64 (overflow, or a scale underflowing to 0)."""


class ParameterError(SimlieError):
    """A parameter other than the data is out of its domain (a ``tol`` that is negative or
    not finite, a branch index ``k`` that is not an integer or does not fit in 64 bits, an
    unknown backend name)."""


class AngleOverflowError(ResultOverflowError):
    """The rotation angle ``theta = |omega|`` exceeds the largest float64 (each component
    finite, the norm not): simlie's documented limit for exp, V and V^-1 (the angle
    reduction needs theta)."""


class DegenerateAlignmentError(SimlieError):
    """:func:`simlie.align` cannot determine the best rotation: fewer than 3 points of
    positive weight, all points of P or of Q equal, collinear points, or a centred
    cross-covariance whose ``sigma_2 + d sigma_3`` is not above rounding (rank < 2, or a
    forced reflection with its two smallest singular values equal).  The message names
    the batch element and the reason."""


# --- interpolation ------------------------------------------------------------------------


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


# --- environment and command line ---------------------------------------------------------


class BackendUnavailableError(SimlieError, RuntimeError):
    """The C backend cannot be used here: no C compiler, or the kernel did not build.

    Raised by :func:`simlie.backend.set_backend`.  A ``RuntimeError`` as before it joined
    the hierarchy (code catching that keeps working), and a :class:`SimlieError`.
    """


class NumericalFailure(SimlieError):
    """A computation raised a floating-point RuntimeWarning (overflow, invalid value).

    Raised by the command line (:mod:`simlie.cli`), which refuses to write a result that
    may be silently wrong; it exits with status 1.
    """
