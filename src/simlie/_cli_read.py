"""Input files of the ``simlie`` command line: ``.npy``, JSON and CSV, validated.

JSON holds nested lists; CSV one flattened matrix or one 7-vector per row (``#`` lines
and blank lines skipped).  Every failure is a :class:`~simlie._cli_exits.CLIError` that
names the file, the row or element, and the problem.  Internal: ``__all__`` is the
interface of :mod:`simlie.cli` and of the tests.
"""

from __future__ import annotations

import csv
import io
import json
import math
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from simlie._cli_exits import CLIError
from simlie._validate import FloatArray

__all__ = [
    "EXTENSIONS",
    "MAX_DIMS",
    "STDIO",
    "Kind",
    "Loaded",
    "Locate",
    "display",
    "format_of",
    "read_array",
    "row_label",
    "trailing",
]


STDIO = "-"
EXTENSIONS = {".npy": "npy", ".json": "json", ".csv": "csv"}
#: The most dimensions a NumPy array can have (NPY_MAXDIMS), so the deepest JSON nesting.
MAX_DIMS = 64

Kind = Literal["matrices", "vectors", "times"]
Locate = Callable[[tuple[int, ...]], str]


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
