"""The plumbing of :mod:`simlie.group`: checked input, broadcasting, the nearest similarity.

Private: the group's modules (``_group_ops``, ``_group_parts``, ``_group_adjoint``,
``group_jacobians``) share these helpers; the conventions are :mod:`simlie.group`'s.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from simlie._generated import sim3_group as _kg
from simlie._layout import CHUNK, entry_runs
from simlie._precise import log_mean_diag
from simlie._rotation import nearest_rotation, polar_iterations
from simlie._validate import FloatArray, check_tol, float_input, precision_note, require
from simlie.errors import NotInGroupError, ResultOverflowError, ShapeError
from simlie.sim3 import _member_rows, require_in_group

_EPS = float(np.finfo(np.float64).eps)
_LN2 = float(np.log(2.0))


def _element(a: Any, name: str, tol: float) -> FloatArray:
    """``a`` as float64 (..., 4, 4), every element checked to be in SIM(3) as by log."""
    arr, dtype = float_input(a, (4, 4), name)
    try:
        require_in_group(arr, tol, precision_note(dtype, tol, name))
    except NotInGroupError as err:
        # log's messages call the element A; here it has the caller's argument name.
        message = str(err)
        raise NotInGroupError(name + message[1:] if message.startswith("A") else message) from None
    return arr


def _broadcast(name_a: str, a: tuple[int, ...], name_b: str, b: tuple[int, ...]) -> tuple[int, ...]:
    try:
        return np.broadcast_shapes(a, b)
    except ValueError:
        raise ShapeError(f"the batches of {name_a} {a} and {name_b} {b} do not broadcast") from None


def _finite(out: FloatArray, core: int, what: str) -> FloatArray:
    """``out`` (batch + ``core`` trailing dims) after refusing a non-finite element."""
    ok = np.isfinite(out).all(axis=tuple(range(out.ndim - core, out.ndim)))
    require(ok, ResultOverflowError, what + "{where} overflows float64")
    return out


class _Similarity:
    """The nearest similarity of each element: ``R`` (k, 3, 3), ``alpha = m 2^e`` with
    ``m`` (k,) near 1 and ``e`` (k,) integer-valued, and ``lam = ln alpha`` (k,)."""

    __slots__ = ("e", "lam", "m", "r")

    def __init__(self, arr: FloatArray, tol: float) -> None:
        k = int(np.prod(arr.shape[:-2]))
        self.r = np.empty((k, 3, 3))
        self.m, self.e, self.lam = np.empty(k), np.empty(k), np.empty(k)
        for run, rows_e, rows in entry_runs(arr, CHUNK):
            expo, m1, defect, s1 = _member_rows(rows_e, tol, rows, "")
            worst = float(defect.max()) if defect.size else 0.0
            r = nearest_rotation(m1, s1, polar_iterations(worst))
            self.r[run] = np.stack(r, axis=-1).reshape(-1, 3, 3)
            # tr(R^T M1)/3: M1 = M 2^-e has largest entry near 1, so this is near 1 too.
            self.m[run] = sum(ri * mi for ri, mi in zip(r, m1, strict=True)) / 3
            self.e[run] = expo
            self.lam[run] = expo * _LN2 + log_mean_diag(r, m1)


def _parts(a: Any, tol: float) -> tuple[FloatArray, _Similarity]:
    tol = check_tol(tol)
    arr = _element(a, "A", tol)
    return arr, _Similarity(arr, tol)


def _ldexp(x: FloatArray, e: FloatArray) -> FloatArray:
    """``x 2^e`` with one rounding (``e`` integer-valued; overflow gives inf, checked)."""
    with np.errstate(over="ignore"):
        out: FloatArray = np.ldexp(x, e.astype(np.int64))
    return out


def _kernel(
    kernel: Callable[..., Any], args: list[FloatArray], shape: tuple[int, int]
) -> FloatArray:
    """A generated kernel on 1-D arguments of length k: its outputs as (k, *shape)."""
    k = len(args[0]) if args else 0
    with np.errstate(over="ignore", invalid="ignore"):
        outs = kernel(*args)
    cols = [np.broadcast_to(np.asarray(o, dtype=np.float64), (k,)) for o in outs]
    return np.stack(cols, axis=-1).reshape(k, *shape)


def _scaled_parts(arr: FloatArray, tol: float) -> tuple[list[FloatArray], list[FloatArray]]:
    """The kernels' arguments of the nearest similarities of ``arr`` (..., 4, 4): the 9
    entries of ``alpha R`` then R then 3 of t, and the same with ``R^T/alpha`` first."""
    sim = _Similarity(arr, tol)
    m = _ldexp(sim.r * sim.m[:, None, None], sim.e[:, None, None])
    n = _ldexp(np.swapaxes(sim.r, -1, -2) / sim.m[:, None, None], -sim.e[:, None, None])
    rest = [*sim.r.reshape(-1, 9).T, *arr.reshape(-1, 4, 4)[:, :3, 3].T]
    return [*m.reshape(-1, 9).T, *rest], [*n.reshape(-1, 9).T, *rest]


def adjoint_matrices(arr: FloatArray, tol: float) -> FloatArray:
    """Ad of the nearest similarities of checked elements (..., 4, 4), by the generated
    kernel; not checked for overflow (the callers name what overflows)."""
    by_m, _ = _scaled_parts(arr, tol)
    return _kernel(_kg.sim3_adjoint, by_m, (7, 7)).reshape(*arr.shape[:-2], 7, 7)
