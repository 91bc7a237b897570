"""The ``simlie`` command line.

::

    simlie verify                                  run the derivations, print the report
    simlie exp  [INPUT] [-o OUTPUT] [--vectors]    sim(n) -> SIM(n)
    simlie log  [INPUT] [-o OUTPUT] [--vectors]    SIM(n) -> sim(n) (principal log)
    simlie interpolate KEYFRAMES --samples N       sample a SimSpline (or --times FILE)
    simlie generate [--check] [--target numpy --out DIR]
    simlie figures                                 run paper_figures/plot_*.py

Files are ``.npy``, JSON (nested lists) or CSV (one matrix per row, flattened row-major,
or one 7-vector ``(u, w, lam)`` per row); the format is taken from the extension, or from
``--format`` for stdin/stdout (``-`` or omitted; default JSON).  Outputs are written to a
temporary file in the target directory and renamed, so a failure never leaves a partial
file.

Exit status: 0 success; 1 a check failed (``verify``, ``generate --check``, a figure
script) or an output could not be written; 2 usage errors and bad input (one line on
stderr naming the file, the row or element, and the problem).
"""

from __future__ import annotations

import argparse
import contextlib
import csv
import importlib
import io
import json
import os
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Callable, Iterable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any, Literal

import numpy as np

from simlie._errors import SimlieError
from simlie._errors_interp import SplineConvergenceError
from simlie._validate import FloatArray
from simlie.sim3 import DEFAULT_TOL

__all__ = ["main"]

PROG = "simlie"
FORMATS = ("npy", "json", "csv")
EXTENSIONS = {".npy": "npy", ".json": "json", ".csv": "csv"}
STDIO = "-"
#: Samples evaluated per step of ``interpolate`` (one progress update each).
CHUNK = 4096

Kind = Literal["matrices", "vectors", "times"]
Locate = Callable[[tuple[int, ...]], str]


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


def _display(path: str) -> str:
    return "<stdin>" if path == STDIO else path


def _format_of(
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
        stream = sys.stdin.buffer if hasattr(sys.stdin, "buffer") else None
        if stream is None:
            return sys.stdin.read().encode()
        return stream.read()
    try:
        return Path(path).read_bytes()
    except OSError as exc:
        raise CLIError(f"{path}: cannot read: {exc.strerror or exc}") from None


def _decode(raw: bytes, name: str) -> str:
    try:
        return raw.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise CLIError(f"{name}: not UTF-8 text (byte {exc.start}); is it a .npy file?") from None


def _parse_npy(raw: bytes, name: str) -> tuple[Any, Locate]:
    if not raw.startswith(b"\x93NUMPY"):
        raise CLIError(f"{name}: not a .npy file (no NUMPY header)")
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
        shown = json.dumps(node)
        shown = shown if len(shown) <= 30 else shown[:27] + "..."
        where = f"{_json_path(path)}: " if path else ""
        raise CLIError(f"{name}: {where}not a number: {shown}")
    if isinstance(node, int):
        try:
            float(node)
        except OverflowError:
            raise CLIError(f"{name}: {_json_path(path)}: integer overflows float64") from None
    return ()


def _parse_json(raw: bytes, name: str) -> tuple[Any, Locate]:
    text = _decode(raw, name)
    try:
        data = json.loads(text)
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
            raise CLIError(f"{name}: {_row_label(len(rows), lineno)}: bad CSV ({exc})") from None
        row: list[float] = []
        label = _row_label(len(rows), lineno)
        for col, cell in enumerate(cells, start=1):
            try:
                row.append(float(cell))
            except ValueError:
                shown = cell.strip()
                shown = shown if len(shown) <= 30 else shown[:27] + "..."
                raise CLIError(f"{name}: {label}: column {col}: not a number: {shown!r}") from None
        if rows and len(row) != len(rows[0]):
            raise CLIError(
                f"{name}: {label}: {len(row)} values, but {_row_label(0, lines[0])} has "
                f"{len(rows[0])}"
            )
        rows.append(row)
        lines.append(lineno)
    if not rows:
        raise CLIError(f"{name}: no data rows")
    return np.array(rows, dtype=np.float64), lines


def _row_label(row: int, line: int) -> str:
    """'row 3' (1-based), with the file line when comments make them differ."""
    return f"row {row + 1}" if row + 1 == line else f"row {row + 1} (line {line})"


def _describe_matrices(kind: Kind) -> str:
    return {
        "matrices": "matrices of shape (..., n+1, n+1), n >= 1",
        "vectors": "sim(3) 7-vectors (u0, u1, u2, w0, w1, w2, lam) of shape (..., 7)",
        "times": "numbers",
    }[kind]


def read_array(path: str, fmt: str | None, kind: Kind) -> Loaded:
    """Read matrices, 7-vectors or times from ``path`` (``-``: stdin), validated.

    Raises :class:`CLIError` naming the file, the row/element and the problem for an
    unknown format, malformed content, a wrong shape or a non-finite value.
    """
    name = _display(path)
    form = _format_of(path, fmt, "input")
    raw = _read_bytes(path)
    if form == "csv":
        table, lines = _parse_csv(raw, name)
        ncol = table.shape[1]
        if kind == "matrices":
            k = round(ncol**0.5)
            if k < 2 or k * k != ncol:
                raise CLIError(
                    f"{name}: {_row_label(0, lines[0])}: {ncol} values per row; a matrix "
                    "row holds (n+1)^2 = 4, 9, 16, ... values (flattened row-major)"
                )
            arr = table.reshape(-1, k, k)
        elif kind == "vectors":
            if ncol != 7:
                raise CLIError(
                    f"{name}: {_row_label(0, lines[0])}: {ncol} values per row; a sim(3) "
                    "vector row holds 7 (u0, u1, u2, w0, w1, w2, lam)"
                )
            arr = table
        else:
            arr = table.reshape(-1)

        def csv_locate(index: tuple[int, ...]) -> str:
            row = index[0] // ncol if kind == "times" else index[0]
            return _row_label(row, lines[row])

        loaded = Loaded(arr, name, csv_locate)
    else:
        data, locate = (_parse_npy if form == "npy" else _parse_json)(raw, name)
        loaded = Loaded(np.asarray(data, dtype=np.float64), name, locate)
    _check_shape(loaded, kind)
    _check_finite(loaded, kind)
    return loaded


def _check_shape(loaded: Loaded, kind: Kind) -> None:
    shape = loaded.array.shape
    if kind == "matrices":
        ok = len(shape) >= 2 and shape[-1] == shape[-2] and shape[-1] >= 2
    elif kind == "vectors":
        ok = len(shape) >= 1 and shape[-1] == 7
    else:
        ok = True
    if not ok:
        raise CLIError(f"{loaded.name}: expected {_describe_matrices(kind)}, got shape {shape}")


def _trailing(kind: Kind) -> int:
    return {"matrices": 2, "vectors": 1, "times": 0}[kind]


def _check_finite(loaded: Loaded, kind: Kind) -> None:
    arr = loaded.array
    bad = np.asarray(~np.isfinite(arr))
    trailing = _trailing(kind)
    if trailing:
        bad = np.asarray(bad.reshape(*arr.shape[: arr.ndim - trailing], -1).any(axis=-1))
    if bad.any():
        index = tuple(int(i) for i in np.argwhere(bad)[0])
        raise CLIError(f"{loaded.where(index)}: holds NaN or infinity")


def apply_located(
    func: Callable[[FloatArray], FloatArray], loaded: Loaded, kind: Kind
) -> FloatArray:
    """``func(loaded.array)``; a :class:`SimlieError` is reported at the first bad element.

    The element is found by bisection over the batch (each half evaluated vectorized), so a
    failure costs about twice the successful call.
    """
    arr = loaded.array
    try:
        return func(arr)
    except SimlieError as exc:
        first_error: SimlieError = exc
    trailing = _trailing(kind)
    batch = arr.shape[: arr.ndim - trailing]
    if not batch:
        raise CLIError(f"{loaded.name}: {first_error}", _code(first_error)) from None
    flat = arr.reshape(-1, *arr.shape[arr.ndim - trailing :])
    lo, hi = 0, flat.shape[0]
    while hi - lo > 1:  # a failure lies in [lo, hi)
        mid = (lo + hi) // 2
        try:
            func(flat[lo:mid])
            lo = mid
        except SimlieError:
            hi = mid
    try:
        func(flat[lo])
    except SimlieError as exc:
        index = tuple(int(i) for i in np.unravel_index(lo, batch))
        raise CLIError(f"{loaded.where(index)}: {exc}", _code(exc)) from None
    raise CLIError(f"{loaded.name}: {first_error}", _code(first_error)) from None


def _code(exc: SimlieError) -> int:
    return 1 if isinstance(exc, SplineConvergenceError) else 2


# --------------------------------------------------------------------------------------
# Writing


def _floats(values: Any) -> str:
    return ",".join(repr(float(v)) for v in values)


def encode(arr: FloatArray, fmt: str, per_row: int) -> Iterator[bytes]:
    """The bytes of ``arr`` in ``fmt``, in chunks (CSV: ``per_row`` values per row)."""
    if fmt == "npy":
        buf = io.BytesIO()
        np.save(buf, arr, allow_pickle=False)
        yield buf.getvalue()
    elif fmt == "json":
        if arr.ndim == 0 or arr.shape[0] == 0:
            yield (json.dumps(arr.tolist()) + "\n").encode()
            return
        for i, item in enumerate(arr):
            head = "[" if i == 0 else ",\n "
            yield (head + json.dumps(np.asarray(item).tolist())).encode()
        yield b"]\n"
    else:
        for row in arr.reshape(-1, per_row):
            yield (_floats(row) + "\n").encode()


def _mode_for(path: Path) -> int:
    try:
        return path.stat().st_mode & 0o7777
    except OSError:
        umask = os.umask(0)
        os.umask(umask)
        return 0o666 & ~umask


def write_atomic(path: Path, chunks: Iterable[bytes]) -> None:
    """Write ``chunks`` to a temporary file beside ``path``, then rename it onto ``path``.

    On any failure the temporary file is removed and ``path`` is left as it was.
    """
    directory = path.parent
    fd, tmp = tempfile.mkstemp(dir=directory, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as handle:
            for chunk in chunks:
                handle.write(chunk)
            handle.flush()
            os.fsync(handle.fileno())
        os.chmod(tmp, _mode_for(path))
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


def _output_format(args: argparse.Namespace, source: str) -> str:
    """-o's extension, else --output-format/--format, else the input's format (stdout)."""
    default = _format_of(source, args.format, "input")
    return _format_of(args.output or STDIO, args.format, "output", args.output_format, default)


def emit(chunks: Iterable[bytes], path: str | None, fmt: str) -> None:
    """Write to ``path`` atomically, or to stdout for ``None`` / ``-``."""
    if path is None or path == STDIO:
        stream = getattr(sys.stdout, "buffer", None)
        if fmt == "npy":
            if stream is None:
                raise CLIError("stdout does not accept binary data: use -o FILE.npy", 1)
            if sys.stdout.isatty():
                raise CLIError("refusing to write binary .npy to a terminal: use -o FILE.npy")
        data = b"".join(chunks)
        sys.stdout.flush()
        if stream is None:
            sys.stdout.write(data.decode())
        else:
            stream.write(data)
            stream.flush()
        return
    target = Path(path)
    if target.is_symlink():  # replace the file it points to, not the link
        target = target.resolve()
    try:
        write_atomic(target, chunks)
    except OSError as exc:
        raise CLIError(f"{path}: cannot write: {exc.strerror or exc}", 1) from None


# --------------------------------------------------------------------------------------
# Progress


class Progress:
    """``\\r``-updated percentage on stderr (enabled by TTY or ``--progress``)."""

    def __init__(self, label: str, total: int, enabled: bool) -> None:
        self.label, self.total, self.enabled = label, total, enabled
        self.start = time.perf_counter()
        self.shown = False

    def update(self, done: int) -> None:
        if not self.enabled:
            return
        pct = 100 * done // max(self.total, 1)
        elapsed = time.perf_counter() - self.start
        sys.stderr.write(f"\r{PROG} {self.label}: {pct:3d}% ({done}/{self.total}, {elapsed:.1f} s)")
        sys.stderr.flush()
        self.shown = True

    def close(self) -> None:
        if self.shown:
            sys.stderr.write("\n")
            sys.stderr.flush()


# --------------------------------------------------------------------------------------
# Subcommands


def _add_io_arguments(p: argparse.ArgumentParser, input_help: str) -> None:
    p.add_argument("input", nargs="?", default=STDIO, metavar="INPUT", help=input_help)
    p.add_argument(
        "-o", "--output", metavar="OUTPUT", help="output file (default: stdout); '-' for stdout"
    )
    p.add_argument(
        "--format",
        choices=FORMATS,
        help="format for stdin/stdout and files without a known extension (default: json)",
    )
    p.add_argument("--output-format", choices=FORMATS, help="format of the output, if different")
    p.add_argument(
        "--tol", type=float, default=None, help="membership tolerance (default: simlie's)"
    )


def _tol(tol: float | None) -> float:
    if tol is None:
        return DEFAULT_TOL
    if not np.isfinite(tol) or tol < 0:
        raise CLIError(f"--tol must be a finite number >= 0, got {tol}")
    return tol


def _run_map(args: argparse.Namespace, which: Literal["exp", "log"]) -> int:
    import simlie

    out_fmt = _output_format(args, args.input)
    tol = _tol(args.tol)
    if which == "exp":
        kind: Kind = "vectors" if args.vectors else "matrices"
        loaded = read_array(args.input, args.format, kind)
        if args.vectors:
            result = apply_located(lambda v: simlie.exp(simlie.hat(v), tol=tol), loaded, kind)
        else:
            result = apply_located(lambda x: simlie.exp(x, tol=tol), loaded, kind)
    else:
        kind = "matrices"
        loaded = read_array(args.input, args.format, kind)
        if args.vectors and loaded.array.shape[-1] != 4:
            k = loaded.array.shape[-1]
            raise CLIError(f"{loaded.name}: --vectors needs 4x4 matrices (SIM(3)), got {k}x{k}")
        if args.vectors:
            result = apply_located(
                lambda a: simlie.vee(simlie.log(a, tol=tol), tol=tol), loaded, kind
            )
        else:
            result = apply_located(lambda a: simlie.log(a, tol=tol), loaded, kind)
    per_row = result.shape[-1] if (which == "log" and args.vectors) else result.shape[-1] ** 2
    emit(encode(result, out_fmt, per_row), args.output, out_fmt)
    return 0


def _cmd_exp(args: argparse.Namespace) -> int:
    return _run_map(args, "exp")


def _cmd_log(args: argparse.Namespace) -> int:
    return _run_map(args, "log")


def _encode_motion(
    times: FloatArray, frames: FloatArray, velocities: FloatArray | None, fmt: str
) -> Iterator[bytes]:
    """Sampled motion: frames alone as matrices, or (t, frame, velocity) records."""
    if velocities is None:
        yield from encode(frames, fmt, 16)
        return
    t = times.reshape(-1)
    f = frames.reshape(-1, 4, 4)
    v = velocities.reshape(-1, 7)
    if fmt == "npy":
        rec = np.zeros(
            t.shape[0], dtype=[("t", "f8"), ("frame", "f8", (4, 4)), ("velocity", "f8", (7,))]
        )
        rec["t"], rec["frame"], rec["velocity"] = t, f, v
        buf = io.BytesIO()
        np.save(buf, rec, allow_pickle=False)
        yield buf.getvalue()
    elif fmt == "json":
        yield b'{"times": ' + json.dumps(t.tolist()).encode()
        yield b',\n "frames": ' + json.dumps(f.tolist()).encode()
        yield b',\n "velocities": ' + json.dumps(v.tolist()).encode() + b"}\n"
    else:
        cols = ["t"] + [f"a{i}{j}" for i in range(4) for j in range(4)]
        cols += ["v_u0", "v_u1", "v_u2", "v_w0", "v_w1", "v_w2", "v_lam"]
        yield ("# " + ",".join(cols) + "\n").encode()
        for k in range(t.shape[0]):
            yield (_floats([t[k], *f[k].reshape(-1), *v[k]]) + "\n").encode()


def _cmd_interpolate(args: argparse.Namespace) -> int:
    import simlie

    out_fmt = _output_format(args, args.keyframes)
    tol = _tol(args.tol)
    if args.samples is not None and args.samples < 1:
        raise CLIError(f"--samples must be >= 1, got {args.samples}")
    kind: Kind = "vectors" if args.vectors else "matrices"
    loaded = read_array(args.keyframes, args.format, kind)
    if args.vectors:
        loaded.array = apply_located(lambda v: simlie.exp(simlie.hat(v)), loaded, kind)
    keys = loaded.array
    if keys.shape[-2:] != (4, 4) or keys.ndim != 3 or keys.shape[0] < 2:
        raise CLIError(
            f"{loaded.name}: keyframes must be at least two 4x4 SIM(3) matrices, shape "
            f"(m+1, 4, 4); got {keys.shape}"
        )
    apply_located(lambda a: simlie.log(a, tol=tol), loaded, "matrices")  # locate non-members
    knots = None
    if args.knots is not None:
        knot_file = read_array(args.knots, None, "times")
        knots = knot_file.array.reshape(-1)
        if knots.shape[0] != keys.shape[0]:
            raise CLIError(
                f"{knot_file.name}: {knots.shape[0]} knot times for {keys.shape[0]} keyframes"
            )
        steps = np.diff(knots)
        if (steps <= 0).any():
            i = int(np.argmax(steps <= 0)) + 1
            raise CLIError(f"{knot_file.where((i,))}: knot times must be strictly increasing")
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            spline = simlie.SimSpline(
                keys, knots, method=args.method, extrapolate=args.extrapolate, tol=tol
            )
        except SimlieError as exc:
            raise CLIError(f"{loaded.name}: {exc}", _code(exc)) from None
    for w in caught:
        print(f"{PROG} interpolate: warning: {w.message}", file=sys.stderr)
    lo, hi = float(spline.times[0]), float(spline.times[-1])
    if args.times is not None:
        times_file = read_array(args.times, None, "times")
        t = times_file.array
        if not args.extrapolate:
            bad = (t < lo) | (t > hi)
            if bad.any():
                index = tuple(int(i) for i in np.argwhere(bad)[0])
                raise CLIError(
                    f"{times_file.where(index)}: time {float(t[index]):g} is outside the knot "
                    f"range [{lo:g}, {hi:g}] (pass --extrapolate)"
                )
    else:
        t = np.linspace(lo, hi, args.samples)
    flat = t.reshape(-1)
    frames = np.empty((flat.shape[0], 4, 4))
    vel = np.empty((flat.shape[0], 7)) if args.velocities else None
    if args.progress is None:  # automatic: a terminal, and more than one step
        enabled = sys.stderr.isatty() and flat.shape[0] > CHUNK
    else:
        enabled = args.progress
    progress = Progress("interpolate", flat.shape[0], enabled)
    try:
        for start in range(0, flat.shape[0], CHUNK):
            part = flat[start : start + CHUNK]
            frames[start : start + CHUNK] = spline(part)
            if vel is not None:
                vel[start : start + CHUNK] = spline.velocity(part)
            progress.update(start + part.shape[0])
    except SimlieError as exc:
        raise CLIError(f"{loaded.name}: {exc}", _code(exc)) from None
    finally:
        progress.close()
    frames = frames.reshape(*t.shape, 4, 4)
    if vel is not None:
        vel = vel.reshape(*t.shape, 7)
    emit(_encode_motion(t, frames, vel, out_fmt), args.output, out_fmt)
    return 0


# -- the repository-level tools (derivations, figures) ---------------------------------


def _candidate_roots() -> list[Path]:
    here = Path(__file__).resolve().parents[2]  # src/simlie/cli.py -> checkout root
    cwd = Path.cwd().resolve()
    return [cwd, *cwd.parents, here]


def find_root(marker: str) -> Path | None:
    """The first of cwd, its parents and simlie's checkout holding ``marker``."""
    for root in _candidate_roots():
        if (root / marker).exists():
            return root
    return None


def import_derivations(module: str) -> ModuleType:
    """Import ``derivations.<...>`` (repository root, not part of the installed package)."""
    for attempt in range(2):
        try:
            return importlib.import_module(module)
        except ModuleNotFoundError as exc:
            missing = exc.name or ""
            if missing.split(".")[0] != "derivations":
                raise CLIError(
                    f"the derivations need the module {missing!r}, which is not installed: "
                    "pip install 'simlie[derive]'"
                ) from None
            root = find_root("derivations/__init__.py") if attempt == 0 else None
            if root is None or str(root) in sys.path:
                break
            sys.path.insert(0, str(root))
            importlib.invalidate_caches()
    raise CLIError(
        "the derivations package is not importable: it lives at the root of a simlie "
        "source checkout (derivations/), not in the installed package; run this command "
        "from the checkout"
    )


def _cmd_verify(args: argparse.Namespace) -> int:
    report = import_derivations("derivations.__main__")
    status: int = report.main()
    return status


def _cmd_generate(args: argparse.Namespace) -> int:
    gen = import_derivations("derivations.generate")
    if args.out is None and args.target == "numpy":
        return int(gen.main(["--check"] if args.check else []))
    # --target c without --out: the committed copy, src/simlie/_generated/c/.
    out = Path(args.out) if args.out is not None else gen.OUT_DIR / gen.C_DIR
    if args.check:
        diff = gen.diff_against(out, target=args.target)
        if diff:
            sys.stdout.write(diff)
            print(f"{PROG} generate: {out} differs from a fresh generation", file=sys.stderr)
            return 1
        print(f"{out}: up to date")
        return 0
    files = gen.target_files(args.target)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CLIError(f"{out}: cannot create directory: {exc.strerror or exc}", 1) from None
    for name, text in files.items():
        emit([text.encode()], str(out / name), "py" if args.target == "numpy" else "c")
        print(f"wrote {out / name}")
    return 0


def _cmd_figures(args: argparse.Namespace) -> int:
    if args.dir is not None:
        directory = Path(args.dir)
    else:
        root = find_root("paper_figures")
        directory = (root or Path.cwd()) / "paper_figures"
    if not directory.is_dir():
        raise CLIError(
            f"{directory}: no such directory (the paper_figures/ scripts live in a simlie "
            "source checkout; run from there or pass --dir)"
        )
    scripts = sorted(directory.glob("plot_*.py"))
    if args.names:
        wanted = set(args.names)
        scripts = [s for s in scripts if s.stem in wanted or s.name in wanted]
        found = {s.stem for s in scripts} | {s.name for s in scripts}
        missing = sorted(wanted - found)
        if missing:
            raise CLIError(f"{directory}: no figure script {', '.join(missing)}")
    if not scripts:
        raise CLIError(f"{directory}: no plot_*.py scripts to run")
    env = {**os.environ, "MPLBACKEND": "Agg"}
    failed = []
    for script in scripts:
        t0 = time.perf_counter()
        proc = subprocess.run(
            [sys.executable, str(script)], cwd=directory.parent, env=env, check=False
        )
        status = "ok" if proc.returncode == 0 else f"FAILED (exit {proc.returncode})"
        print(f"{status:8s} {script.name} ({time.perf_counter() - t0:.1f} s)")
        if proc.returncode != 0:
            failed.append(script.name)
    if failed:
        print(
            f"{PROG} figures: {len(failed)} script(s) failed: {', '.join(failed)}", file=sys.stderr
        )
        return 1
    return 0


# --------------------------------------------------------------------------------------
# Parser and entry point


def build_parser() -> argparse.ArgumentParser:
    import simlie

    parser = argparse.ArgumentParser(
        prog=PROG,
        description="Symbolically verified exp/log for SIM(n) and SIM(3) interpolation.",
        epilog="Run 'simlie COMMAND --help' for each command. Exit status: 0 ok, 1 a check "
        "failed or an output could not be written, 2 usage error or bad input.",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {simlie.__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser(
        "verify",
        help="run every derivation and its checks, print the report",
        description="Run the derivations (python -m derivations): every formula derived and "
        "checked against the paper, the generated code confirmed up to date. Needs a source "
        "checkout and the 'derive' extra. Exit 1 if a check fails or the code is stale.",
    )
    p.set_defaults(func=_cmd_verify)

    for which, func, summary, vec_help, inp in (
        (
            "exp",
            _cmd_exp,
            "exponential map sim(n) -> SIM(n)",
            "read sim(3) 7-vectors (u0, u1, u2, w0, w1, w2, lam) instead of matrices",
            "sim(n) matrices (..., n+1, n+1), or 7-vectors with --vectors",
        ),
        (
            "log",
            _cmd_log,
            "principal logarithm SIM(n) -> sim(n)",
            "write sim(3) 7-vectors (u0, u1, u2, w0, w1, w2, lam) instead of matrices",
            "SIM(n) matrices (..., n+1, n+1)",
        ),
    ):
        p = sub.add_parser(
            which,
            help=summary,
            description=f"{summary[0].upper()}{summary[1:]}, elementwise. Input: .npy, JSON "
            "(nested lists) or CSV (one matrix per row, flattened row-major, or one 7-vector "
            "per row); the format comes from the file extension, or --format for stdin/stdout "
            "(default json). Output in the same formats (extension or --format/"
            "--output-format). Output files are written atomically.",
        )
        _add_io_arguments(p, f"{inp}; '-' or omitted: stdin")
        p.add_argument("--vectors", action="store_true", help=vec_help)
        p.set_defaults(func=func)

    p = sub.add_parser(
        "interpolate",
        help="sample a SimSpline through keyframes",
        description="Fit simlie.SimSpline through KEYFRAMES (m+1 SIM(3) matrices, or 7-vectors "
        "with --vectors) and write the motion at --samples N equally spaced times over the "
        "knot range, or at the times in --times FILE: matrices (N, 4, 4). With --velocities: "
        "JSON {times, frames, velocities}; CSV rows t, 16 matrix entries, 7 body-velocity "
        "entries; .npy a record array (t, frame, velocity).",
    )
    p.add_argument("keyframes", metavar="KEYFRAMES", help="keyframe file ('-': stdin)")
    p.add_argument(
        "--method",
        choices=("c2", "paper", "principal"),
        default="c2",
        help="c2 (default; C2 in the group), paper (Section VI as published), principal",
    )
    when = p.add_mutually_exclusive_group(required=True)
    when.add_argument("--samples", type=int, metavar="N", help="N equally spaced sample times")
    when.add_argument("--times", metavar="FILE", help="file of sample times (any shape)")
    p.add_argument("--knots", metavar="FILE", help="knot times, one per keyframe (default 0..m)")
    p.add_argument("--extrapolate", action="store_true", help="allow times outside the knots")
    p.add_argument("--velocities", action="store_true", help="also write body velocities")
    p.add_argument(
        "--vectors",
        action="store_true",
        help="keyframes are sim(3) 7-vectors xi (keyframe exp(hat(xi)))",
    )
    p.add_argument("-o", "--output", metavar="OUTPUT", help="output file (default: stdout)")
    p.add_argument("--format", choices=FORMATS, help="format for stdin/stdout (default: json)")
    p.add_argument("--output-format", choices=FORMATS, help="format of the output, if different")
    p.add_argument("--tol", type=float, default=None, help="membership tolerance of keyframes")
    p.add_argument(
        "--progress",
        action=argparse.BooleanOptionalAction,
        default=None,
        help="progress on stderr (default: when stderr is a terminal and the run is long)",
    )
    p.set_defaults(func=_cmd_interpolate)

    p = sub.add_parser(
        "generate",
        help="generate the kernels from the derivations",
        description="Regenerate src/simlie/_generated from the derivations (make generate), "
        "or with --check exit 1 with a diff if it is stale. --target numpy --out DIR writes "
        "the generated NumPy modules to DIR instead; --target c [--out DIR] writes the "
        "standalone C99 kernel (simlie_sim3.h, simlie_sim3.c) to DIR (default: "
        "src/simlie/_generated/c). Needs a source checkout.",
    )
    p.add_argument("--check", action="store_true", help="exit 1 with a diff if stale")
    p.add_argument(
        "--target",
        choices=("numpy", "c"),
        default="numpy",
        help="numpy (default) or c (the standalone C99 header and source)",
    )
    p.add_argument("--out", metavar="DIR", help="write (or --check) DIR instead of the package")
    p.set_defaults(func=_cmd_generate)

    p = sub.add_parser(
        "figures",
        help="run the paper_figures/plot_*.py scripts",
        description="Run every paper_figures/plot_*.py script (or those named), each in its "
        "own Python process with the Agg backend. Exit 1 if any fails.",
    )
    p.add_argument("names", nargs="*", metavar="NAME", help="only these scripts (plot_x)")
    p.add_argument("--dir", metavar="DIR", help="the figures directory (default: found)")
    p.set_defaults(func=_cmd_figures)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (never raises SystemExit)."""
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, usage errors (2)
        return exc.code if isinstance(exc.code, int) else 2
    try:
        status: int = args.func(args)
        return status
    except CLIError as exc:
        print(f"{PROG} {args.command}: error: {exc}", file=sys.stderr)
        return exc.code
    except KeyboardInterrupt:
        print(f"{PROG} {args.command}: interrupted", file=sys.stderr)
        return 130
    except BrokenPipeError:
        # The reader went away (e.g. `| head`): quiet, as other tools are.
        with contextlib.suppress(OSError):
            devnull = os.open(os.devnull, os.O_WRONLY)
            os.dup2(devnull, sys.stdout.fileno())
        return 1


if __name__ == "__main__":
    raise SystemExit(main())
