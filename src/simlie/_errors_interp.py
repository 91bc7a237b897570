"""Shim: the spline's errors and warning now live in the public :mod:`simlie.errors`.

Kept until interpolate.py is migrated (it imports from here); then delete this file.
"""

from simlie.errors import (
    HalfTurnWarning,
    KnotError,
    OutOfRangeError,
    SplineConvergenceError,
)

__all__ = ["HalfTurnWarning", "KnotError", "OutOfRangeError", "SplineConvergenceError"]
