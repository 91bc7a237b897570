"""Shim: the errors now live in the public :mod:`simlie.errors`.

Kept until interpolate.py is migrated (it imports from here); then delete this file.
"""

from simlie.errors import (
    AngleOverflowError,
    DTypeError,
    NonFiniteError,
    NotInAlgebraError,
    NotInGroupError,
    ParameterError,
    ResultOverflowError,
    ShapeError,
    SimlieError,
    SingularVError,
)

__all__ = [
    "AngleOverflowError",
    "DTypeError",
    "NonFiniteError",
    "NotInAlgebraError",
    "NotInGroupError",
    "ParameterError",
    "ResultOverflowError",
    "ShapeError",
    "SimlieError",
    "SingularVError",
]
