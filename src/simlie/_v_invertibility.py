"""Invertibility of V(lam, Omega) from its derived eigenvalues (Prop. 5.1), any n.

:func:`v_eigenvalues`, :func:`v_condition` and :func:`is_v_invertible` are public as
``simlie.simn.*`` (and at the top level); they are defined here to keep
:mod:`simlie.simn` to the exp and log of every n.  Internal module: ``__all__`` is its
interface.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from simlie import sim3
from simlie._generated import sim3 as _k3
from simlie._layout import flat
from simlie._precise import norm3
from simlie._validate import (
    FloatArray,
    as_array,
    as_float_array,
    check_tol,
    require,
)
from simlie.errors import (
    NotInAlgebraError,
    ResultOverflowError,
    ShapeError,
)

__all__ = ["is_v_invertible", "v_condition", "v_eigenvalues"]

DEFAULT_TOL = sim3.DEFAULT_TOL
_EPS = float(np.finfo(np.float64).eps)


def _skew_input(omega: Any, lam: Any, tol: float) -> tuple[FloatArray, FloatArray, int]:
    tol = check_tol(tol)
    shape = as_array(omega, "Omega").shape
    if len(shape) < 2 or shape[-1] != shape[-2] or shape[-1] < 1:
        raise ShapeError(f"Omega must have shape (..., n, n), got {shape}")
    om = as_float_array(omega, tuple(shape[-2:]), "Omega")
    lm = as_float_array(lam, (), "lam")
    try:
        batch = np.broadcast_shapes(om.shape[:-2], lm.shape)
    except ValueError:
        raise ShapeError(f"Omega {om.shape} and lam {lm.shape} do not broadcast") from None
    n = shape[-1]
    omt = np.swapaxes(om, -1, -2)
    sym = np.abs(sim3.half_sum(om, omt)).max(axis=(-2, -1))
    with np.errstate(over="ignore"):  # tol * size may overflow to inf: then no bound
        bound = tol * np.abs(om).max(axis=(-2, -1))
    require(
        sym <= bound,
        NotInAlgebraError,
        f"Omega{{where}} is not skew-symmetric (beyond tol={tol:g} relative)",
    )
    om = np.broadcast_to(sim3.half_sum(om, -omt), (*batch, n, n))
    return om, np.broadcast_to(lm, batch), n


def _angles(om: FloatArray, lm: FloatArray, n: int) -> Any:
    """mu (..., n): the eigenvalues of Omega are i mu (exact entries for n = 2, |omega| in
    double-double for n = 3, eigvalsh(i Omega) for n >= 4)."""
    if n == 1:
        mu = np.zeros((*lm.shape, 1))
    elif n == 2:
        th = om[..., 1, 0]
        mu = np.stack([th, -th], axis=-1)
    elif n == 3:
        th, _ = norm3(*(flat(om[..., i, j]) for i, j in ((2, 1), (0, 2), (1, 0))))
        th = th.reshape(lm.shape)
        mu = np.stack([np.zeros_like(th), th, -th], axis=-1)
    else:
        mu = -np.linalg.eigvalsh(1j * om)
    return mu


def v_eigenvalues(omega: Any, lam: Any, *, tol: float = DEFAULT_TOL) -> Any:
    """The eigenvalues of ``V = int_0^1 e^(lam t) e^(t Omega) dt`` (Prop. 5.1, derived).

    Parameters
    ----------
    omega : array_like, shape (..., n, n)
        Skew matrices ``Omega`` (for SIM(3), ``hat3(omega)``).
    lam : array_like, shape (...)
        Log-scales, broadcast against ``omega[..., 0, 0]``.
    tol : float
        Skew-symmetry tolerance, relative to ``max|Omega|``.

    Returns
    -------
    eig : ndarray of complex, shape (..., n)
        ``phi(lam + i mu_j)`` for the eigenvalues ``i mu_j`` of ``Omega``
        (``phi(z) = (e^z - 1)/z``, ``phi(0) = 1``): ``phi(lam)`` on the kernel of
        ``Omega``, ``phi(lam +- i theta_j)`` on the rotation planes.  Not 1 and
        ``lam +- i theta_j`` as Section V of the paper says (erratum "eigenvalues-of-V").
        The angles are exact input entries for n = 2, ``|omega|`` for n = 3, and from
        ``numpy.linalg.eigvalsh(i Omega)`` for n >= 4.

    Raises
    ------
    ResultOverflowError
        Where an eigenvalue overflows float64 (``lam`` beyond about 709.78 plus
        ``ln |lam + i mu|``); :func:`v_condition` does not (``e^lam`` cancels there).
    NotInAlgebraError, ShapeError, DTypeError, NonFiniteError, ParameterError
        For a non-skew ``omega`` or malformed input.

    Examples
    --------
    >>> import numpy as np
    >>> from simlie import simn
    >>> om = np.array([[0.0, -2 * np.pi], [2 * np.pi, 0.0]])
    >>> bool(np.abs(simn.v_eigenvalues(om, 0.0)).max() < 1e-15)  # V singular, Prop. 5.1
    True
    """
    om, lm, n = _skew_input(omega, lam, tol)
    mu = _angles(om, lm, n)
    zz = np.broadcast_to(lm[..., None], mu.shape) + 1j * mu
    with np.errstate(over="ignore", invalid="ignore"):
        eig = _k3.phi(flat(zz)).reshape(mu.shape)
    require(
        np.isfinite(eig).all(axis=-1),
        ResultOverflowError,
        "the eigenvalues of V{where} overflow float64 (phi(lam + i mu) ~ e^lam / |lam + i mu|)",
    )
    return eig


def v_condition(omega: Any, lam: Any, *, tol: float = DEFAULT_TOL) -> FloatArray:
    """2-norm condition number of V(lam, Omega), from its derived eigenvalues.

    V is a normal matrix (a function of the normal ``lam I + Omega``), so
    ``cond_2(V) = max_j |phi(z_j)| / min_j |phi(z_j)|`` over the eigenvalues of
    :func:`v_eigenvalues`; no inverse is formed.

    Parameters
    ----------
    omega : array_like, shape (..., n, n)
        Skew matrices.
    lam : array_like, shape (...)
        Log-scales.
    tol : float
        Skew-symmetry tolerance.

    Returns
    -------
    cond : ndarray, shape (...)
        ``>= 1``; ``inf`` where an eigenvalue is exactly 0 or the ratio overflows.  Finite
        for every log-scale, also where the eigenvalues themselves overflow (``lam`` beyond
        about 709.78): the common factor ``e^lam`` cancels in the ratio.

    Examples
    --------
    >>> import numpy as np
    >>> from simlie import simn
    >>> om = np.zeros((4, 4)); om[0, 1], om[1, 0] = -2.0, 2.0
    >>> float(simn.v_condition(om, 0.0)) > 1.0
    True
    """
    om, lm, n = _skew_input(omega, lam, tol)
    mu = _angles(om, lm, n)
    zz = np.broadcast_to(lm[..., None], mu.shape) + 1j * mu
    # phi(z) = e^z phi(-z), and every z_j has the same real part lam: the factor e^lam
    # cancels in the ratio, so for lam > 0 the moduli |phi(-z_j)| give cond without the
    # overflow of phi(z_j) (lam beyond ~709.78).
    zz = np.where(np.real(zz) > 0, -zz, zz)
    mag = np.abs(_k3.phi(flat(zz)).reshape(mu.shape))
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        cond = mag.max(axis=-1) / mag.min(axis=-1)
    out: FloatArray = np.where(mag.min(axis=-1) > 0, cond, np.inf)
    return out


def is_v_invertible(
    omega: Any, lam: Any, *, rtol: float = 4 * _EPS, tol: float = DEFAULT_TOL
) -> Any:
    """Whether V(lam, Omega) is invertible to float64 precision (Prop. 5.1).

    V is singular exactly when an eigenvalue ``z_j = lam + i mu_j`` of ``lam I + Omega``
    lies in ``2 pi i Z \\ {0}`` (its eigenvalue ``phi(z_j)`` vanishes).  A float angle is
    never exactly such a multiple, so V counts as singular when some ``z_j`` is within
    relative distance ``rtol`` of that set (``|z_j - 2 pi i k| <= rtol |z_j|``, k != 0): the
    rounding of the inputs then decides whether V is invertible.  This is not the condition
    number: for n = 2, V is conformal (``cond = 1``) even next to its singular points.

    Parameters
    ----------
    omega : array_like, shape (..., n, n)
        Skew matrices.
    lam : array_like, shape (...)
        Log-scales.
    rtol : float
        Relative distance from the singular set below which V counts as singular.
    tol : float
        Skew-symmetry tolerance.

    Returns
    -------
    ok : ndarray of bool, shape (...)

    Examples
    --------
    >>> import numpy as np
    >>> from simlie import simn
    >>> om = np.zeros((3, 3)); om[0, 1], om[1, 0] = -2 * np.pi, 2 * np.pi
    >>> simn.is_v_invertible(om, [0.0, 0.1])
    array([False,  True])
    """
    rtol = check_tol(rtol, "rtol")
    om, lm, n = _skew_input(omega, lam, tol)
    mu = _angles(om, lm, n)
    k = np.rint(mu / (2 * np.pi))
    k = np.where(k == 0, np.where(mu >= 0, 1.0, -1.0), k)
    dist = np.hypot(lm[..., None], mu - 2 * np.pi * k)
    with np.errstate(over="ignore"):  # a huge rtol: the bound is inf, V counts as singular
        out = (dist > rtol * np.hypot(lm[..., None], mu)).all(axis=-1)
    return out
