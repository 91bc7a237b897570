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
Derived in ``derivations/adjoint.py`` (checks ``adjoint-sim3``, ``adjoint-jacobians``) and
given by :func:`adjoint`.  *Right* perturbations ``f(A exp(xi)) = f(A) exp(J xi)`` to first
order (the convention of Sola et al., "A micro Lie theory"), *left* ones
``f(exp(xi) A) = exp(J xi) f(A)``:

* ``compose(a, b)``: ``adjoint(inverse(b))`` in ``a`` and the identity in ``b`` (right);
  the identity in ``a`` and ``adjoint(a)`` in ``b`` (left);
* ``inverse(a)``: ``-adjoint(a)`` (right), ``-adjoint(inverse(a))`` (left);
* ``act(a, p)`` with ``q = act(a, p)``: ``alpha R [I, -hat3(p), p]`` (3x7, right),
  ``[I, -hat3(q), q]`` (left), and ``alpha R`` in ``p``.

A left Jacobian is ``adjoint(f(A))`` times the right one times ``adjoint(inverse(A))``.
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
