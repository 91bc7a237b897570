"""Exceptions raised by simlie.  All derive from :class:`SimlieError` (a ValueError)."""

from __future__ import annotations


class SimlieError(ValueError):
    """Base class of simlie's errors on bad input or unrepresentable results."""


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
    not finite, a branch index ``k`` that is not an integer or does not fit in 64 bits)."""


class AngleOverflowError(ResultOverflowError):
    """The rotation angle ``theta = |omega|`` exceeds the largest float64 (each component
    finite, the norm not): simlie's documented limit for exp, V and V^-1 (the angle
    reduction needs theta)."""
