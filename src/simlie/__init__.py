"""simlie: symbolically verified exp and log for the similarity groups SIM(n).

Public names::

    exp, log            sim(n) <-> SIM(n) for every n (n = 3 and 2 in closed form)
    log_branch          every logarithm of SIM(3): angle theta + 2 k pi
    v_condition, ...    invertibility of V from its derived eigenvalues (Prop. 5.1)
    compose, inverse,   SIM(3) as a group (simlie.group): act, adjoint, geodesic, parts
    from_parts, ...     (scale, log_scale, rotation, translation), constructors
    hat, vee            7-vectors (u, w, lam) <-> 4x4 sim(3) matrices
    v_matrix, v_inverse V(omega, lam) of Theorem 4.3 and its inverse
    SimSpline           interpolation of keyframes in SIM(3) (paper's method, and C2)
    diagnostics         what a spline really delivers (jumps at knots, length, ...)
    right_jacobian, ... the differential of exp (simlie.jacobians): J_r, J_r^-1, ad
    compose_jacobians,  Jacobians of compose, inverse, act (right or left perturbations)
    left_jacobian, ...  and J_l, J_l^-1 of exp (simlie.group_jacobians)
    align               least-squares similarity of two point sets (Umeyama), batched

Every exception and warning class is in ``simlie.errors``; all but the command line's
are also exported here.  See ``simlie.sim3`` for the conventions.
"""

from simlie.alignment import Alignment, align
from simlie.errors import (
    AngleOverflowError,
    BackendUnavailableError,
    DegenerateAlignmentError,
    DTypeError,
    HalfTurnWarning,
    KnotError,
    NonFiniteError,
    NotInAlgebraError,
    NotInGroupError,
    OutOfRangeError,
    ParameterError,
    ResultOverflowError,
    ShapeError,
    SimlieError,
    SingularVError,
    SplineConvergenceError,
)
from simlie.group import (
    act,
    adjoint,
    compose,
    from_parts,
    geodesic,
    inverse,
    log_scale,
    rotation,
    scale,
    to_quaternion_xyzw,
    translation,
)
from simlie.group_jacobians import (
    act_jacobians,
    compose_jacobians,
    inverse_jacobian,
    left_jacobian,
    left_jacobian_inverse,
)
from simlie.interpolate import SimSpline, SplineDiagnostics, diagnostics
from simlie.jacobians import ad_matrix, right_jacobian, right_jacobian_inverse
from simlie.sim3 import DEFAULT_TOL, hat, v_inverse, v_matrix, vee
from simlie.simn import exp, is_v_invertible, log, log_branch, v_condition, v_eigenvalues

__version__ = "0.1.0"

__all__ = [
    "DEFAULT_TOL",
    "Alignment",
    "AngleOverflowError",
    "BackendUnavailableError",
    "DTypeError",
    "DegenerateAlignmentError",
    "HalfTurnWarning",
    "KnotError",
    "NonFiniteError",
    "NotInAlgebraError",
    "NotInGroupError",
    "OutOfRangeError",
    "ParameterError",
    "ResultOverflowError",
    "ShapeError",
    "SimSpline",
    "SimlieError",
    "SingularVError",
    "SplineConvergenceError",
    "SplineDiagnostics",
    "act",
    "act_jacobians",
    "ad_matrix",
    "adjoint",
    "align",
    "compose",
    "compose_jacobians",
    "diagnostics",
    "exp",
    "from_parts",
    "geodesic",
    "hat",
    "inverse",
    "inverse_jacobian",
    "is_v_invertible",
    "left_jacobian",
    "left_jacobian_inverse",
    "log",
    "log_branch",
    "log_scale",
    "right_jacobian",
    "right_jacobian_inverse",
    "rotation",
    "scale",
    "to_quaternion_xyzw",
    "translation",
    "v_condition",
    "v_eigenvalues",
    "v_inverse",
    "v_matrix",
    "vee",
]
