"""Output encodings of the ``simlie`` command line: ``.npy``, JSON and CSV, in chunks.

An output computed piece by piece (``simlie interpolate``) is encoded chunk by chunk
(:func:`encode_cells`, :func:`encode_motion`) and never held whole in memory; the bytes
are those ``np.save`` and ``json.dumps`` would write for the whole array.  Internal:
``__all__`` is the interface of :mod:`simlie.cli` and of the tests.
"""

from __future__ import annotations

import io
import json
from collections.abc import Callable, Iterable, Iterator
from typing import Any

import numpy as np

from simlie._validate import FloatArray

__all__ = [
    "MOTION_COLUMNS",
    "MOTION_DTYPE",
    "Chunks",
    "encode",
    "encode_cells",
    "encode_motion",
    "npy_header",
]

#: One pass over an output, in flat chunks (a fresh iterator each call).
Chunks = Callable[[], Iterator[FloatArray]]


def _floats(values: Iterable[Any]) -> str:
    return ",".join(repr(float(v)) for v in values)


def npy_header(shape: tuple[int, ...], dtype: np.dtype[Any]) -> bytes:
    """The ``.npy`` header ``np.save`` writes for a C-ordered array of this shape and dtype."""
    header = {
        "descr": np.lib.format.dtype_to_descr(dtype),
        "fortran_order": False,
        "shape": shape,
    }
    buf = io.BytesIO()
    np.lib.format.write_array_header_1_0(buf, header)
    return buf.getvalue()


def _json_nested(
    batch: tuple[int, ...], cells: Iterable[FloatArray], top_sep: str
) -> Iterator[bytes]:
    """``json.dumps`` of an array of shape ``batch + cell``, from flat chunks of cells.

    Items of the first axis are separated by ``top_sep``, all others by ``", "`` (as
    ``json.dumps``).  No trailing newline.
    """
    if 0 in batch:
        yield json.dumps(np.zeros(batch).tolist()).encode()
        return
    ndim = len(batch)
    index = [0] * ndim  # of the cell written last
    parts = ["[" * ndim]
    first = True
    for chunk in cells:
        for cell in chunk:
            if not first:  # advance the index; close and reopen the axes that wrapped
                axis, wrapped = ndim - 1, 0
                index[axis] += 1
                while axis > 0 and index[axis] == batch[axis]:
                    index[axis] = 0
                    axis -= 1
                    index[axis] += 1
                    wrapped += 1
                sep = top_sep if axis == 0 else ", "
                parts.append("]" * wrapped + sep + "[" * wrapped)
            first = False
            parts.append(json.dumps(cell.tolist()))
        yield "".join(parts).encode()
        parts.clear()
    yield ("]" * ndim).encode()


def encode_cells(
    shape: tuple[int, ...], cell_ndim: int, cells: Iterable[FloatArray], fmt: str
) -> Iterator[bytes]:
    """The bytes of a float array of ``shape`` in ``fmt``, from flat chunks of its cells.

    Parameters
    ----------
    shape : tuple of int
        Shape of the whole array, ``batch + cell``.
    cell_ndim : int
        How many trailing axes one cell spans (2 for matrices, 1 for 7-vectors).
    cells : iterable of arrays (k, *cell)
        The cells in C order, in chunks of any length ``k``.
    fmt : {"npy", "json", "csv"}
        ``.npy`` (the bytes ``np.save`` writes), JSON (``[item,\\n item, ...]`` over the
        first axis, nested lists within) or CSV (one cell per row, flattened).

    Yields
    ------
    bytes
        About one chunk's encoding at a time.
    """
    batch, cell = shape[: len(shape) - cell_ndim], shape[len(shape) - cell_ndim :]
    if fmt == "npy":
        yield npy_header(shape, np.dtype(np.float64))
        for chunk in cells:
            yield np.ascontiguousarray(chunk, dtype=np.float64).tobytes()
    elif fmt == "json":
        if not batch:  # one cell: the first axis is its own
            batch, cells = cell[:1], (np.reshape(chunk, cell) for chunk in cells)
        yield from _json_nested(batch, cells, ",\n ")
        yield b"\n"
    else:
        width = int(np.prod(cell, dtype=np.int64))
        for chunk in cells:
            rows = np.reshape(chunk, (-1, width))
            yield "".join(_floats(row) + "\n" for row in rows).encode()


def encode(arr: FloatArray, fmt: str, cell_ndim: int) -> Iterator[bytes]:
    """The bytes of a whole array ``arr`` in ``fmt`` (see :func:`encode_cells`)."""
    cell = arr.shape[arr.ndim - cell_ndim :]
    return encode_cells(arr.shape, cell_ndim, [arr.reshape(-1, *cell)], fmt)


MOTION_DTYPE = np.dtype([("t", "f8"), ("frame", "f8", (4, 4)), ("velocity", "f8", (7,))])
MOTION_COLUMNS = (
    ["t"]
    + [f"a{i}{j}" for i in range(4) for j in range(4)]
    + ["v_u0", "v_u1", "v_u2", "v_w0", "v_w1", "v_w2", "v_lam"]
)


def encode_motion(
    shape: tuple[int, ...], times: Chunks, frames: Chunks, velocities: Chunks | None, fmt: str
) -> Iterator[bytes]:
    """Sampled motion: frames alone as matrices, or (t, frame, velocity) records.

    ``times()``, ``frames()`` and ``velocities()`` each start a pass over the samples (flat,
    in chunks of equal lengths): JSON's three lists take three passes, CSV and ``.npy``
    one.  Frames alone keep the times' ``shape``; records are flat.
    """
    if velocities is None:
        yield from encode_cells((*shape, 4, 4), 2, frames(), fmt)
        return
    count = int(np.prod(shape, dtype=np.int64))
    if fmt == "json":
        yield b'{"times": '
        yield from _json_nested((count,), times(), ", ")
        yield b',\n "frames": '
        yield from _json_nested((count,), frames(), ", ")
        yield b',\n "velocities": '
        yield from _json_nested((count,), velocities(), ", ")
        yield b"}\n"
        return
    if fmt == "npy":
        yield npy_header((count,), MOTION_DTYPE)
    else:
        yield ("# " + ",".join(MOTION_COLUMNS) + "\n").encode()
    for t, f, v in zip(times(), frames(), velocities(), strict=True):
        if fmt == "npy":
            rec = np.zeros(t.shape[0], dtype=MOTION_DTYPE)
            rec["t"], rec["frame"], rec["velocity"] = t, f, v
            yield rec.tobytes()
        else:
            table = np.concatenate([t[:, None], f.reshape(-1, 16), v], axis=1)
            yield "".join(_floats(row) + "\n" for row in table).encode()
