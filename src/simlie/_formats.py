"""File formats and output destinations of the ``simlie`` command line.

Reading: ``.npy``, JSON (nested lists) and CSV (one flattened matrix or one 7-vector per
row), validated, with errors that name the file and the row or element.

Writing: the same formats, encoded in chunks (:func:`encode_cells`), so that an output
computed piece by piece (``simlie interpolate``) is never held whole in memory.  Where the
bytes go is decided once (:func:`destination`):

- a regular file, or a path that does not exist yet: a temporary file beside it, renamed
  onto it when complete (a failure or a signal leaves the old file as it was);
- stdout, ``/dev/stdout``, ``/dev/fd/N``, ``/proc/self/fd/N``: the process's own
  descriptor, written in place (a shell's ``>>`` keeps appending);
- anything else (a character or block device, a FIFO, a socket, another process's
  descriptor), after following symbolic links: opened and written in place, never replaced.

Every failure is a :class:`CLIError`: one line for stderr and an exit status.
"""

from __future__ import annotations

import contextlib
import csv
import errno
import io
import json
import math
import os
import re
import select
import signal
import stat
import sys
import tempfile
import threading
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import FrameType
from typing import Any, Literal

import numpy as np

from simlie._validate import FloatArray

__all__ = [
    "CLIError",
    "Destination",
    "Loaded",
    "Terminated",
    "destination",
    "emit",
    "encode",
    "encode_cells",
    "encode_motion",
    "read_array",
    "signals_raise",
    "write_atomic",
]

STDIO = "-"
EXTENSIONS = {".npy": "npy", ".json": "json", ".csv": "csv"}
#: The most dimensions a NumPy array can have (NPY_MAXDIMS), so the deepest JSON nesting.
MAX_DIMS = 64

Kind = Literal["matrices", "vectors", "times"]
Locate = Callable[[tuple[int, ...]], str]
#: One pass over an output, in flat chunks (a fresh iterator each call).
Chunks = Callable[[], Iterator[FloatArray]]


class CLIError(Exception):
    """A one-line error for stderr, with the exit status to return."""

    def __init__(self, message: str, code: int = 2) -> None:
        super().__init__(" ".join(message.split()))
        self.code = code


# --------------------------------------------------------------------------------------
# Reading


@dataclass
class Loaded:
    """A validated float array read from a file, and how to name its elements."""

    array: FloatArray
    name: str
    locate: Locate  # batch index -> "row 3" / "element [2]" ('' for no batch)

    def where(self, index: tuple[int, ...]) -> str:
        place = self.locate(index)
        return f"{self.name}: {place}" if place else self.name


def display(path: str) -> str:
    return "<stdin>" if path == STDIO else path


def format_of(
    path: str, given: str | None, role: str, explicit: str | None = None, default: str = "json"
) -> str:
    """The format of ``path``.

    A known extension decides (``explicit``, i.e. ``--output-format``, must agree with it);
    otherwise ``explicit``, then ``given`` (``--format``), then for stdin/stdout ``default``.
    """
    if path == STDIO:
        return explicit or given or default
    ext = Path(path).suffix.lower()
    fmt = EXTENSIONS.get(ext)
    if fmt is None:
        if explicit or given:
            return explicit or given or default
        shown = f"'{ext}'" if ext else "no extension"
        raise CLIError(
            f"{path}: unknown {role} format ({shown}; expected .npy, .json or .csv, "
            "or pass --format)"
        )
    if explicit is not None and explicit != fmt:
        raise CLIError(f"{path}: the extension says {fmt} but --output-format says {explicit}")
    return fmt


def _read_bytes(path: str) -> bytes:
    if path == STDIO:
        if sys.stdin is None:  # started with stdin closed
            raise CLIError("stdin is closed: pass an INPUT file", 1)
        stream = getattr(sys.stdin, "buffer", None)
        try:
            return sys.stdin.read().encode() if stream is None else bytes(stream.read())
        except OSError as exc:
            raise CLIError(f"<stdin>: cannot read: {exc.strerror or exc}", 1) from None
    try:
        return Path(path).read_bytes()
    except OSError as exc:
        raise CLIError(f"{path}: cannot read: {exc.strerror or exc}") from None


def _decode(raw: bytes, name: str) -> str:
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise CLIError(f"{name}: not UTF-8 text (byte {exc.start}); is it a .npy file?") from None


def _check_npy_header(raw: bytes, name: str) -> None:
    """Refuse object arrays and data shorter than the header declares, before loading.

    ``np.load`` allocates the declared shape before reading: a header claiming terabytes
    would be reported as running out of memory instead of as a truncated file.
    """
    buf = io.BytesIO(raw)
    fmt = np.lib.format
    try:
        version = fmt.read_magic(buf)
        read_header = fmt.read_array_header_1_0 if version == (1, 0) else fmt.read_array_header_2_0
        shape, _, dtype = read_header(buf)
    except (ValueError, OSError, EOFError) as exc:
        raise CLIError(f"{name}: not a valid .npy file ({exc})") from None
    if dtype.hasobject:
        raise CLIError(
            f"{name}: holds Python objects (dtype {dtype}), which only unpickling could "
            "read; simlie reads arrays of numbers only"
        )
    declared = math.prod(shape) * dtype.itemsize
    present = len(raw) - buf.tell()
    if present < declared:
        raise CLIError(
            f"{name}: truncated .npy file: its header declares shape {shape} of {dtype} "
            f"({declared} bytes of data), but only {present} bytes follow"
        )


def _parse_npy(raw: bytes, name: str) -> tuple[Any, Locate]:
    if not raw.startswith(b"\x93NUMPY"):
        raise CLIError(f"{name}: not a .npy file (no NUMPY header)")
    _check_npy_header(raw, name)
    try:
        arr = np.load(io.BytesIO(raw), allow_pickle=False)
    except (ValueError, OSError, EOFError) as exc:
        raise CLIError(f"{name}: not a valid .npy file ({exc})") from None
    if not isinstance(arr, np.ndarray):
        raise CLIError(f"{name}: not a .npy array")
    if arr.dtype.names is not None or arr.dtype == np.bool_ or arr.dtype.kind not in "iuf":
        raise CLIError(f"{name}: must hold real numbers, got dtype {arr.dtype}")

    def locate(index: tuple[int, ...]) -> str:
        return f"element {index}" if index else ""

    return arr, locate


def _json_path(path: Sequence[int]) -> str:
    return "element " + "".join(f"[{i}]" for i in path)


def _json_shape(node: Any, path: tuple[int, ...], name: str) -> tuple[int, ...]:
    """Shape of a regular nested list of numbers (errors name the element)."""
    if isinstance(node, list) and len(path) == MAX_DIMS:
        raise CLIError(
            f"{name}: {_json_path(path)}: lists nested deeper than {MAX_DIMS} levels "
            "(the most dimensions an array can have)"
        )
    if isinstance(node, list):
        if not node:
            where = f"{_json_path(path)}: " if path else ""
            raise CLIError(f"{name}: {where}empty list")
        first = _json_shape(node[0], (*path, 0), name)
        for i, child in enumerate(node[1:], start=1):
            shape = _json_shape(child, (*path, i), name)
            if shape != first:
                raise CLIError(
                    f"{name}: {_json_path((*path, i))}: shape {shape} differs from "
                    f"{_json_path((*path, 0))}'s {first} (ragged nesting)"
                )
        return (len(node), *first)
    if isinstance(node, bool) or not isinstance(node, int | float):
        shown = _shorten(json.dumps(node))
        where = f"{_json_path(path)}: " if path else ""
        raise CLIError(f"{name}: {where}not a number: {shown}")
    return ()


class _Overflow(Exception):
    """A JSON number beyond float64's range (raised by :func:`_json_number`)."""


def _json_number(text: str) -> float:
    """A JSON number literal as a float; never through ``int`` (limited to 4300 digits)."""
    value = float(text)
    if math.isinf(value):
        raise _Overflow(text)
    return value


def _shorten(text: str) -> str:
    return text if len(text) <= 30 else text[:27] + "..."


def _parse_json(raw: bytes, name: str) -> tuple[Any, Locate]:
    text = _decode(raw, name)
    try:
        data = json.loads(text, parse_float=_json_number, parse_int=_json_number)
    except _Overflow as exc:
        raise CLIError(f"{name}: the number {_shorten(str(exc))} overflows float64") from None
    except json.JSONDecodeError as exc:
        raise CLIError(
            f"{name}: invalid JSON at line {exc.lineno} column {exc.colno}: {exc.msg}"
        ) from None
    except RecursionError:
        raise CLIError(f"{name}: JSON nested too deeply") from None
    _json_shape(data, (), name)
    arr = np.array(data, dtype=np.float64)

    def locate(index: tuple[int, ...]) -> str:
        return _json_path(index) if index else ""

    return arr, locate


def _parse_csv(raw: bytes, name: str) -> tuple[Any, list[int]]:
    """A 2-D table of floats and the 1-based file line of each row.

    Blank lines and lines starting with ``#`` are skipped.
    """
    text = _decode(raw, name)
    rows: list[list[float]] = []
    lines: list[int] = []
    for lineno, line in enumerate(text.splitlines(), start=1):
        if not line.strip() or line.lstrip().startswith("#"):
            continue
        try:
            (cells,) = csv.reader([line])
        except csv.Error as exc:
            raise CLIError(f"{name}: {row_label(len(rows), lineno)}: bad CSV ({exc})") from None
        row: list[float] = []
        label = row_label(len(rows), lineno)
        for col, cell in enumerate(cells, start=1):
            try:
                value = float(cell)
            except ValueError:
                shown = _shorten(cell.strip())
                raise CLIError(f"{name}: {label}: column {col}: not a number: {shown!r}") from None
            if math.isinf(value) and "inf" not in cell.lower():  # 1e400, not "inf"
                shown = _shorten(cell.strip())
                raise CLIError(f"{name}: {label}: column {col}: {shown} overflows float64")
            row.append(value)
        if rows and len(row) != len(rows[0]):
            raise CLIError(
                f"{name}: {label}: {len(row)} values, but {row_label(0, lines[0])} has "
                f"{len(rows[0])}"
            )
        rows.append(row)
        lines.append(lineno)
    if not rows:
        raise CLIError(f"{name}: no data rows")
    return np.array(rows, dtype=np.float64), lines


def row_label(row: int, line: int) -> str:
    """'row 3' (1-based), with the file line when comments make them differ."""
    return f"row {row + 1}" if row + 1 == line else f"row {row + 1} (line {line})"


def _describe(kind: Kind) -> str:
    return {
        "matrices": "matrices of shape (..., n+1, n+1), n >= 1",
        "vectors": "sim(3) 7-vectors (u0, u1, u2, w0, w1, w2, lam) of shape (..., 7)",
        "times": "numbers",
    }[kind]


def _with_hint(message: str, hint: str) -> str:
    return f"{message}; {hint}" if hint else message


def _table_as(table: FloatArray, kind: Kind, name: str, first: str, hint: str) -> FloatArray:
    """A CSV table read as matrices (flattened rows), 7-vectors or times."""
    ncol = table.shape[1]
    if kind == "matrices":
        k = round(ncol**0.5)
        if k < 2 or k * k != ncol:
            message = (
                f"{name}: {first}: {ncol} values per row; a matrix row holds (n+1)^2 = 4, 9, "
                "16, ... values (flattened row-major)"
            )
            raise CLIError(_with_hint(message, hint if ncol == 7 else ""))
        return table.reshape(-1, k, k)
    if kind == "vectors":
        if ncol != 7:
            raise CLIError(
                f"{name}: {first}: {ncol} values per row; a sim(3) vector row holds 7 "
                "(u0, u1, u2, w0, w1, w2, lam)"
            )
        return table
    return table.reshape(-1)


def read_array(path: str, fmt: str | None, kind: Kind, hint: str = "") -> Loaded:
    """Read matrices, 7-vectors or times from ``path`` (``-``: stdin), validated.

    ``hint`` is added to the error when matrices were expected and 7-vectors found (what
    the command offers for them, e.g. ``--vectors``).

    Raises :class:`CLIError` naming the file, the row/element and the problem for an
    unknown format, malformed content, a wrong shape or a non-finite value.
    """
    name = display(path)
    form = format_of(path, fmt, "input")
    raw = _read_bytes(path)
    if form == "csv":
        table, lines = _parse_csv(raw, name)
        ncol = table.shape[1]
        arr = _table_as(table, kind, name, row_label(0, lines[0]), hint)

        def csv_locate(index: tuple[int, ...]) -> str:
            row = index[0] // ncol if kind == "times" else index[0]
            return row_label(row, lines[row])

        loaded = Loaded(arr, name, csv_locate)
    else:
        data, locate = (_parse_npy if form == "npy" else _parse_json)(raw, name)
        loaded = Loaded(_as_float64(data, name, locate), name, locate)
    _check_shape(loaded, kind, hint)
    _check_finite(loaded, kind)
    return loaded


def _as_float64(data: Any, name: str, locate: Locate) -> FloatArray:
    """``data`` as float64; a finite value beyond its range (long double) is an error."""
    with np.errstate(over="ignore"):
        arr: FloatArray = np.asarray(data, dtype=np.float64)
    source = np.asarray(data)
    if source.dtype.kind == "f" and source.dtype.itemsize > 8:
        lost = np.isfinite(source) & ~np.isfinite(arr)
        if lost.any():
            index = tuple(int(i) for i in np.argwhere(lost)[0])
            place = locate(index)
            where = f"{name}: {place}" if place else name
            raise CLIError(f"{where}: {source[index]!s} overflows float64")
    return arr


def _check_shape(loaded: Loaded, kind: Kind, hint: str) -> None:
    shape = loaded.array.shape
    if kind == "matrices":
        ok = len(shape) >= 2 and shape[-1] == shape[-2] and shape[-1] >= 2
    elif kind == "vectors":
        ok = len(shape) >= 1 and shape[-1] == 7
    else:
        ok = True
    if not ok:
        message = f"{loaded.name}: expected {_describe(kind)}, got shape {shape}"
        vectors = kind == "matrices" and len(shape) >= 1 and shape[-1] == 7
        raise CLIError(_with_hint(message, hint if vectors else ""))


def trailing(kind: Kind) -> int:
    """How many trailing axes one element of ``kind`` spans."""
    return {"matrices": 2, "vectors": 1, "times": 0}[kind]


def _check_finite(loaded: Loaded, kind: Kind) -> None:
    arr = loaded.array
    bad = np.asarray(~np.isfinite(arr))
    axes = trailing(kind)
    if axes:  # one flag per element (the cell size is explicit: the batch may be empty)
        cell = math.prod(arr.shape[arr.ndim - axes :])
        bad = np.asarray(bad.reshape(*arr.shape[: arr.ndim - axes], cell).any(axis=-1))
    if bad.any():
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        raise CLIError(f"{loaded.where(index)}: holds NaN or infinity")


# --------------------------------------------------------------------------------------
# Encoding, in chunks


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


# --------------------------------------------------------------------------------------
# Destinations


@dataclass(frozen=True)
class Destination:
    """Where an output goes, decided before anything is written.

    ``kind`` is ``"stdout"``; ``"descriptor"`` (this process's open descriptor ``fd``,
    named through ``/dev/fd/N`` and the like); ``"in place"`` (a device, FIFO or socket at
    ``target``, opened and written, appending if ``append``); or ``"file"`` (a regular
    file or new path at ``target``, replaced atomically).
    """

    kind: Literal["stdout", "descriptor", "in place", "file"]
    name: str
    target: str = ""
    fd: int = -1
    append: bool = False


# /proc/<pid>/fd/N, /proc/<pid>/task/<tid>/fd/N, /dev/fd/N (where it is a directory).
_FD_PATH = re.compile(r"^/(?:proc/(\d+)(?:/task/\d+)?|dev)/fd/(\d+)$")
_MAX_LINKS = 40  # as the kernel's limit on symbolic links followed (ELOOP)


def _follow(path: str) -> tuple[str, int | None, bool]:
    """``path`` with every symbolic link followed, component by component.

    Returns ``(resolved, fd, own)``: a descriptor link (``/proc/<pid>/fd/N``, reached for
    instance from ``/dev/stdout``) stops the walk with ``fd = N`` and ``own`` telling
    whether the pid is this process; its target is not a path to rename onto.
    """
    if os.name != "posix":  # no /proc, no /dev/fd: links are followed as the OS does
        return os.path.realpath(path), None, False
    pending = list(reversed(path.split("/")))
    try:
        resolved = "/" if path.startswith("/") else os.getcwd()
    except FileNotFoundError:
        raise OSError(
            errno.ENOENT, "the current directory no longer exists (give an absolute path)"
        ) from None
    links = 0
    while pending:
        part = pending.pop()
        if part in ("", "."):
            continue
        if part == "..":
            resolved = os.path.dirname(resolved)
            continue
        candidate = os.path.join(resolved, part)
        match = _FD_PATH.match(candidate) if not pending else None
        if match:
            own = match.group(1) is None or int(match.group(1)) == os.getpid()
            return candidate, int(match.group(2)), own
        if os.path.islink(candidate):
            links += 1
            if links > _MAX_LINKS:
                raise OSError(errno.ELOOP, os.strerror(errno.ELOOP), path)
            link = os.readlink(candidate)
            if link.startswith("/"):
                resolved = "/"
            pending.extend(reversed(link.split("/")))
            continue
        resolved = candidate
    return resolved, None, False


def destination(path: str | None) -> Destination:
    """Classify the output ``path`` (``None`` or ``-``: stdout); see the module docstring."""
    if path is None or path == STDIO:
        return Destination("stdout", "<stdout>")
    if not path:
        raise CLIError("the output path is empty (-o '')")
    if path.endswith("/"):  # names a directory: never a file created or replaced under it
        raise CLIError(f"{path}: cannot write: a path ending in '/' names a directory", 1)
    try:
        resolved, fd, own = _follow(path)
    except OSError as exc:
        raise CLIError(f"{path}: cannot write: {exc.strerror or exc}", 1) from None
    if fd is not None and own:
        if fd == 1:
            return Destination("stdout", "<stdout>")
        return Destination("descriptor", path, fd=fd)
    if fd is not None:  # another process's descriptor: never truncate what it holds
        return Destination("in place", path, target=path, append=True)
    try:
        mode = os.stat(resolved).st_mode
    except FileNotFoundError:
        return Destination("file", path, target=resolved)
    except OSError as exc:
        raise CLIError(f"{path}: cannot write: {exc.strerror or exc}", 1) from None
    if stat.S_ISDIR(mode):
        raise CLIError(f"{path}: cannot write: it is a directory", 1)
    if stat.S_ISREG(mode):
        return Destination("file", path, target=resolved)
    return Destination("in place", path, target=resolved)


# --------------------------------------------------------------------------------------
# Writing


#: Signals that stop a command cleanly (SIGINT already raises ``KeyboardInterrupt``):
#: SIGHUP comes with a closed terminal or a dropped ssh session.
STOP_SIGNALS = tuple(
    getattr(signal, name) for name in ("SIGTERM", "SIGHUP") if hasattr(signal, name)
)


class Terminated(BaseException):
    """Raised in the main thread by SIGTERM or SIGHUP (while :func:`signals_raise` is active).

    A ``BaseException``, as ``KeyboardInterrupt``: cleanup (``finally``, the temporary
    file's removal) runs, and no ``except Exception`` swallows it.
    """

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum


def ignore_signal(signum: int, frame: FrameType | None) -> None:
    """The handler of stop signals once one has arrived: nothing more happens.

    A Python handler, not ``SIG_IGN``: signals already caught by the C handler but not yet
    run would each print "Signal N ignored due to race condition" if it were SIG_IGN.
    """


def _ignore_further_signals() -> None:
    """After the first stop signal, ignore the rest (see :func:`signals_raise`).

    A second Ctrl-C or SIGTERM (impatient users, ``kill`` twice, a supervisor's retry)
    would otherwise interrupt the cleanup itself: the temporary file was left behind and
    the exception escaped as a traceback.
    """
    for signum in (signal.SIGINT, *STOP_SIGNALS):
        signal.signal(signum, ignore_signal)


def _raise_terminated(signum: int, frame: FrameType | None) -> None:
    _ignore_further_signals()
    raise Terminated(signum)


def _raise_interrupt(signum: int, frame: FrameType | None) -> None:
    _ignore_further_signals()
    raise KeyboardInterrupt


@contextlib.contextmanager
def signals_raise() -> Iterator[None]:
    """SIGTERM and SIGHUP raise :class:`Terminated`, SIGINT ``KeyboardInterrupt``, once.

    Only in the main thread, and only for a signal at its default action (a caller who
    ignores one, as ``nohup`` does SIGHUP, keeps ignoring it).  The first of them makes
    the others ignored, so that the cleanup it starts runs to its end, and they stay
    ignored after the block (the command is exiting); otherwise the previous handlers are
    restored on exit.
    """
    if threading.current_thread() is not threading.main_thread():
        yield
        return
    previous = {s: signal.getsignal(s) for s in (signal.SIGINT, *STOP_SIGNALS)}
    ours = {s: _raise_terminated for s in STOP_SIGNALS if previous[s] is signal.SIG_DFL}
    if previous[signal.SIGINT] is signal.default_int_handler:
        ours[signal.SIGINT] = _raise_interrupt
    for signum, handler in ours.items():
        signal.signal(signum, handler)
    try:
        yield
    finally:
        if any(signal.getsignal(s) is ignore_signal for s in ours):
            # Stopped: the process is on its way out. SIG_IGN now (the pending handlers have
            # run), since at exit Python resets its own handlers to the default action.
            for signum in ours:
                signal.signal(signum, signal.SIG_IGN)
        else:
            for signum, before in previous.items():
                if before is not None:  # None: a handler not set from Python, left alone
                    signal.signal(signum, before)


@contextlib.contextmanager
def _signals_deferred() -> Iterator[None]:
    """Hold SIGINT, SIGTERM, SIGHUP until the block ends (so a temporary file is not lost)."""
    if not hasattr(signal, "pthread_sigmask"):
        yield
        return
    held = {signal.SIGINT, *STOP_SIGNALS}
    old = signal.pthread_sigmask(signal.SIG_BLOCK, held)
    try:
        yield
    finally:
        signal.pthread_sigmask(signal.SIG_SETMASK, old)


def _mode_for(path: Path) -> int:
    try:
        return path.stat().st_mode & 0o7777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def _keep_owner(tmp: str, path: Path) -> None:
    """Give ``tmp`` the owner and group of the file it replaces, where permitted.

    Run as root (``sudo simlie ... -o ~user/out.json``), the replacement would otherwise
    belong to root, and a mode such as 0640 would lock the user out of their own file.
    Others may only give a file away to a group they belong to; there it stays theirs.
    """
    try:
        old = path.stat()
        new = os.stat(tmp)
    except OSError:  # a new path: nothing to keep
        return
    if (old.st_uid, old.st_gid) != (new.st_uid, new.st_gid):
        with contextlib.suppress(PermissionError):
            os.chown(tmp, old.st_uid, old.st_gid)


TEMP_SUFFIX = ".tmp"
#: Length of the random part of a ``tempfile.mkstemp`` name.
TEMP_RANDOM = 8


def _temp_prefix(path: Path) -> str:
    """``.NAME.``, with NAME cut so that the temporary file's name is a legal name too.

    A name of up to NAME_MAX (255) bytes is a valid output; its temporary sibling adds
    about 14 bytes, which must not make the write fail with "File name too long".
    """
    try:
        name_max = os.pathconf(path.parent, "PC_NAME_MAX")
    except (OSError, ValueError, AttributeError):  # no pathconf, or a missing directory
        name_max = 255
    room = name_max - TEMP_RANDOM - len(TEMP_SUFFIX)
    name = path.name
    while name and len(os.fsencode(f".{name}.")) > room:
        name = name[:-1]
    return f".{name}."


def _create_temp(path: Path) -> tuple[int, str]:
    """A new temporary file beside ``path``; the error names its directory."""
    try:
        return tempfile.mkstemp(dir=path.parent, prefix=_temp_prefix(path), suffix=TEMP_SUFFIX)
    except OSError as exc:
        if exc.errno in (errno.ENOENT, errno.ENOTDIR):
            raise
        raise OSError(
            exc.errno,
            f"cannot create a temporary file in {path.parent} ({exc.strerror}): a file is "
            "replaced through a temporary file beside it, so its directory must be "
            "writable (or write to stdout and redirect it)",
        ) from None


def write_atomic(path: Path, chunks: Iterable[bytes]) -> None:
    """Write ``chunks`` to a temporary file beside ``path``, then rename it onto ``path``.

    On any failure, ``KeyboardInterrupt`` and :class:`Terminated` included, the temporary
    file is removed and ``path`` is left as it was.  For regular files and new paths only:
    a rename would replace a device or a FIFO by a regular file.
    """
    tmp: str | None = None
    try:
        with _signals_deferred():  # a signal between mkstemp and the assignment: no leak
            fd, tmp = _create_temp(path)
        with os.fdopen(fd, "wb") as handle:
            for chunk in chunks:
                handle.write(chunk)
            handle.flush()
            os.fsync(handle.fileno())
        _keep_owner(tmp, path)  # before chmod: chown clears the set-id bits
        os.chmod(tmp, _mode_for(path))
        os.replace(tmp, path)
    except BaseException:
        if tmp is not None:
            with contextlib.suppress(OSError):
                os.unlink(tmp)
        raise


@dataclass
class Sent:
    """How many bytes reached a stream or device (they stay there if the command fails)."""

    count: int = 0


def _write_fd(fd: int, chunks: Iterable[bytes], sent: Sent) -> None:
    """Write every chunk to ``fd`` (unbuffered: nothing is left to flush at exit).

    A descriptor left non-blocking by the parent (a pipe, say) is waited on, not failed.
    """
    for chunk in chunks:
        view = memoryview(chunk)
        while view:
            try:
                written = os.write(fd, view)
            except BlockingIOError:
                select.select([], [fd], [])
                continue
            sent.count += written
            view = view[written:]


def _stdout_fd() -> int | None:
    """The descriptor behind ``sys.stdout``, or None where it has none (a test's capture)."""
    try:
        return sys.stdout.fileno()
    except (AttributeError, OSError, ValueError):
        return None


def _write_stdout(chunks: Iterable[bytes], fmt: str, sent: Sent) -> None:
    if sys.stdout is None:  # started with stdout closed (`>&-`)
        raise CLIError("stdout is closed: pass -o FILE", 1)
    if fmt == "npy" and sys.stdout.isatty():
        raise CLIError("refusing to write binary .npy to a terminal: use -o FILE.npy")
    sys.stdout.flush()
    fd = _stdout_fd()
    if fd is not None:
        _write_fd(fd, chunks, sent)
        return
    stream = getattr(sys.stdout, "buffer", None)
    if stream is None and fmt == "npy":
        raise CLIError("stdout does not accept binary data: use -o FILE.npy", 1)
    for chunk in chunks:
        if stream is None:
            sys.stdout.write(chunk.decode())
        else:
            stream.write(chunk)
        sent.count += len(chunk)  # buffered, so perhaps not yet: counted as reached
    (stream or sys.stdout).flush()


def _write_in_place(dest: Destination, chunks: Iterable[bytes], fmt: str, sent: Sent) -> None:
    flags = os.O_WRONLY | getattr(os, "O_NOCTTY", 0) | (os.O_APPEND if dest.append else 0)
    fd = os.open(dest.target, flags)
    try:
        if fmt == "npy" and os.isatty(fd):
            raise CLIError(f"{dest.name}: refusing to write binary .npy to a terminal")
        _write_fd(fd, chunks, sent)
    finally:
        os.close(fd)


def emit(chunks: Iterable[bytes], path: str | None, fmt: str) -> None:
    """Write ``chunks`` to ``path`` (``None`` / ``-``: stdout), as :func:`destination` says.

    Raises :class:`CLIError` (status 1) naming the output if it cannot be written;
    ``BrokenPipeError`` on stdout passes through (the reader went away).
    """
    dest = destination(path)
    sent = Sent()
    try:
        _write(dest, chunks, fmt, sent)
    except (KeyboardInterrupt, Terminated) as exc:
        if sent.count:  # a stream or device holds the output's beginning
            setattr(exc, "partial_output", dest.name)  # noqa: B010 (an attribute of its own)
        raise
    except CLIError as exc:
        if sent.count:
            raise CLIError(
                f"{exc}; part of the output was already written to {dest.name}", exc.code
            ) from None
        raise


def _write(dest: Destination, chunks: Iterable[bytes], fmt: str, sent: Sent) -> None:
    """Write to ``dest``; ``sent`` counts the bytes that reached a stream or device."""
    try:
        if dest.kind == "stdout":
            _write_stdout(chunks, fmt, sent)
        elif dest.kind == "descriptor":
            _write_fd(dest.fd, chunks, sent)
        elif dest.kind == "in place":
            _write_in_place(dest, chunks, fmt, sent)
        else:
            write_atomic(Path(dest.target), chunks)
    except BrokenPipeError:
        if dest.kind == "stdout":
            raise
        raise CLIError(f"{dest.name}: cannot write: the reader closed it", 1) from None
    except OSError as exc:
        raise CLIError(f"{dest.name}: cannot write: {exc.strerror or exc}", 1) from None
