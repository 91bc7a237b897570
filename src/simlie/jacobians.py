"""The differential of exp on sim(3): ``ad``, the right Jacobian and its inverse.

``exp(xi)^-1 d/dt exp(xi + t eta)|_0 = hat(J_r(xi) eta)``: body velocities of curves
``exp(P(t))`` are ``J_r(P) P'``, which is how :class:`simlie.SimSpline` computes its
velocities and fits its C^2 knot velocities.  Closed forms generated from
``derivations/jacobians.py`` (spectral form of ``phi(-ad)`` and ``psi(-ad)``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from simlie._kernels import generated_jacobian
from simlie._validate import FloatArray, as_float_array, require
from simlie.errors import ResultOverflowError
from simlie.sim3 import hat3

__all__ = ["ad_matrix", "right_jacobian", "right_jacobian_inverse"]


def ad_matrix(xi: Any) -> FloatArray:
    """The 7x7 matrix of ``ad_xi = [xi, .]`` on sim(3), in (u, omega, lam) coordinates.

    From ``[(G, u), (G', u')] = ([G, G'], G u' - G' u)`` with ``G = lam I + hat3(omega)``:
    ``ad = [[lam I + hat3(omega), hat3(u), -u], [0, hat3(omega), 0], [0, 0, 0]]``.

    Parameters
    ----------
    xi : array_like, shape (..., 7)

    Returns
    -------
    ad : ndarray, shape (..., 7, 7)

    Raises
    ------
    ShapeError, DTypeError, NonFiniteError
        ``xi`` not of shape (..., 7), not real, or holding NaN or infinity.

    Examples
    --------
    >>> import numpy as np, simlie
    >>> x, y = np.arange(7.0), np.ones(7)
    >>> X, Y = simlie.hat(x), simlie.hat(y)
    >>> bool(np.allclose(simlie.hat(simlie.ad_matrix(x) @ y), X @ Y - Y @ X))
    True
    """
    v = as_float_array(xi, (7,), "xi")
    u, w, lam = v[..., :3], v[..., 3:6], v[..., 6]
    out = np.zeros((*v.shape[:-1], 7, 7))
    hw = hat3(w)
    out[..., :3, :3] = hw + lam[..., None, None] * np.eye(3)
    out[..., :3, 3:6] = hat3(u)
    out[..., :3, 6] = -u
    out[..., 3:6, 3:6] = hw
    return out


def right_jacobian(xi: Any) -> FloatArray:
    """The right Jacobian of exp on sim(3): ``J_r(xi) = sum_k (-ad_xi)^k / (k+1)!``.

    ``exp(xi)^-1 d/dt exp(xi + t eta)|_0 = hat(J_r(xi) eta)`` (body frame).  Closed
    block-triangular spectral form generated from ``derivations/jacobians.py``.

    Parameters
    ----------
    xi : array_like, shape (..., 7)

    Returns
    -------
    J : ndarray, shape (..., 7, 7)

    Raises
    ------
    ShapeError, DTypeError, NonFiniteError
        ``xi`` not of shape (..., 7), not real, or holding NaN or infinity.
    ResultOverflowError
        An entry of ``J`` is beyond the float64 range (e.g. ``lam <= -717``, where
        ``phi(-lam) = (e^-lam - 1) / -lam`` exceeds 1.8e308), naming the batch element.

    Examples
    --------
    >>> import numpy as np, simlie
    >>> x = np.array([1.0, 2, 3, 0.1, -0.2, 0.3, 0.5])
    >>> bool(np.allclose(simlie.right_jacobian(x) @ x, x))  # ad_x x = 0
    True
    """
    return _checked(xi, inverse=False)


def right_jacobian_inverse(xi: Any) -> FloatArray:
    """``J_r(xi)^-1 = psi(-ad_xi)``, shape (..., 7, 7), in closed form (generated).

    Raises the errors of :func:`right_jacobian`; ``ResultOverflowError`` also where the
    kernel's float64 intermediates overflow although the result may be representable
    (``lam`` below about -709.78, where ``e^-lam`` does).

    Examples
    --------
    >>> import numpy as np, simlie
    >>> x = np.array([1.0, 2, 3, 0.1, -0.2, 0.3, 0.5])
    >>> bool(np.allclose(simlie.right_jacobian_inverse(x) @ simlie.right_jacobian(x), np.eye(7)))
    True
    """
    return _checked(xi, inverse=True)


def _checked(xi: Any, inverse: bool) -> FloatArray:
    """The generated J_r or J_r^-1 of validated input, refused where not finite (the
    kernels' float64 intermediates overflow exactly where the result does)."""
    v = as_float_array(xi, (7,), "xi")
    out = generated_jacobian(v, inverse=inverse)
    name = "right_jacobian_inverse" if inverse else "right_jacobian"
    finite = np.isfinite(out).all(axis=(-2, -1))
    require(finite, ResultOverflowError, name + "(xi){where} overflows float64")
    return out
