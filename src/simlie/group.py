"""SIM(3) as a group: compose, inverse, act, the parts, constructors, Adjoint, geodesic.

Conventions
-----------
An element is ``A = [[alpha*R, t], [0, 0, 0, 1]]`` acting as ``x -> alpha R x + t``
(:mod:`simlie.sim3`); its 7-vector tangent basis is ``xi = (u, w, lam)`` (Sophus' order).
Quaternions are **scalar-last** ``(x, y, z, w)``, as SciPy's ``Rotation.as_quat``, and the
arguments that take or give them say so in their name (``quaternion_xyzw``); Sophus and
Eigen store ``(x, y, z, w)`` too but construct from ``(w, x, y, z)``.

Every input element is checked to be in SIM(3) by the rule of :func:`simlie.log` (bottom
row within ``tol``, orthogonality defect of the 3x3 block within ``tol``, positive
determinant).  :func:`compose` and :func:`act` then use the matrices as given (``a @ b``);
:func:`inverse`, :func:`adjoint` and the parts use the *nearest similarity*
``[[alpha R, t], [0, 1]]`` of :func:`simlie.log` (``R`` the polar factor of the block,
``alpha = tr(R^T M)/3``), which for an exact similarity is the element itself.  The scale
is carried as ``alpha = m 2^e`` (``m`` near 1, ``e`` an integer), as the log does, so
that no ``alpha^2`` or ``alpha^3`` is formed: the inverse is exact in log-scale for every
block the float range holds.

Modules
-------
The names live in private modules by concern and are re-exported here and by
:mod:`simlie`: ``simlie._group_ops`` (compose, inverse, act), ``simlie._group_parts``
(the parts and :func:`from_parts`), ``simlie._group_adjoint`` (the Adjoint, the geodesic),
with their shared plumbing (checked input, broadcasting, the nearest similarity) in
``simlie._group_core``.

Jacobians
---------
Public in :mod:`simlie.group_jacobians` (:func:`simlie.compose_jacobians`,
:func:`simlie.inverse_jacobian`, :func:`simlie.act_jacobians`, :func:`simlie.left_jacobian`,
:func:`simlie.left_jacobian_inverse`), derived in ``derivations/adjoint.py`` and
``derivations/group_jacobians.py`` and generated, with their perturbation convention
(right ``f(A exp(xi)) = f(A) exp(J xi)`` as Sola et al.'s "micro Lie theory", or left).
"""

from simlie._group_adjoint import adjoint, geodesic
from simlie._group_ops import act, compose, inverse
from simlie._group_parts import (
    from_parts,
    log_scale,
    rotation,
    scale,
    to_quaternion_xyzw,
    translation,
)

__all__ = [
    "act",
    "adjoint",
    "compose",
    "from_parts",
    "geodesic",
    "inverse",
    "log_scale",
    "rotation",
    "scale",
    "to_quaternion_xyzw",
    "translation",
]
