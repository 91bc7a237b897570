"""The ``simlie`` command line: argument parsing and dispatch.

::

    simlie verify [--fresh]                        run the derivations, print the report
    simlie exp  [INPUT] [-o OUTPUT] [--vectors]    sim(n) -> SIM(n)
    simlie log  [INPUT] [-o OUTPUT] [--vectors]    SIM(n) -> sim(n) (principal log)
    simlie interpolate KEYFRAMES --samples N       sample a SimSpline (or --at FILE)
    simlie generate [--check] [--target {numpy,c}] [--out DIR]
    simlie figures [NAME ...] [--out DIR]          run paper_figures/plot_*.py

Files are ``.npy``, JSON (nested lists) or CSV (one matrix per row, flattened row-major,
or one 7-vector ``(u, w, lam)`` per row); the format is taken from the extension, or from
``--format`` for stdin/stdout (``-`` or omitted; default JSON).  An output that is a
regular file (or does not exist yet) is written to a temporary file beside it and renamed,
so a failure or a signal never leaves a partial file; anything else (a device, a FIFO,
``/dev/stdout``, a pipe) is written in place, appending where it was opened to append.
Large outputs are streamed (``simlie._cli_encode``, ``simlie._cli_output``).

Exit status: 0 success; 1 a check failed (``verify``, ``generate --check``, a figure
script), an output could not be written or memory ran out; 2 usage errors, bad input and
missing optional dependencies (one line on stderr naming the file, the row or element, and
the problem, or the ``pip install`` that fixes it); 128 + N on signal N (SIGINT, SIGTERM,
SIGHUP).  A floating-point overflow inside the library is an error (1), never a written
result.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import importlib.util
import os
import signal
import subprocess
import sys
import time
import warnings
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path
from types import ModuleType
from typing import Any, Literal

import numpy as np

from simlie._cli_encode import encode, encode_motion
from simlie._cli_exits import CLIError, Terminated
from simlie._cli_output import destination, emit
from simlie._cli_read import EXTENSIONS, STDIO, Kind, Loaded, format_of, read_array, trailing
from simlie._cli_signals import signals_raise
from simlie._validate import FloatArray
from simlie.errors import NumericalFailure, SimlieError, SplineConvergenceError
from simlie.sim3 import DEFAULT_TOL

__all__ = ["main"]

PROG = "simlie"
FORMATS = ("npy", "json", "csv")
#: Samples evaluated per step of ``interpolate`` (one progress update, one write each).
CHUNK = 4096
#: The most samples: past 2^53 the sample indices, floats in linspace, are no longer
#: distinct (and the sample count no longer fits the int64 products of the shapes).
MAX_SAMPLES = 2**53
#: The optional extra that installs each optional dependency.
EXTRAS = {
    "scipy": "simn",
    "matplotlib": "docs",
    "sympy": "derive",
    "mpmath": "derive",
    "ruff": "derive",
}


def note(line: str) -> None:
    """``line`` on stderr; nothing if stderr is closed (``print`` would use stdout then).

    A diagnostic that cannot be delivered (stderr a pipe whose reader left, a full disk)
    is dropped: it must not stop the command or take the place of its real status.
    """
    if sys.stderr is not None:
        with contextlib.suppress(OSError, ValueError):
            print(line, file=sys.stderr, flush=True)


def checked(func: Callable[[FloatArray], FloatArray]) -> Callable[[FloatArray], FloatArray]:
    """``func`` with NumPy's RuntimeWarnings turned into :class:`NumericalFailure`.

    Such a warning means an overflow or an invalid operation inside the library: the
    result may be silently wrong, so it is refused rather than written.
    """

    def call(x: FloatArray) -> FloatArray:
        with warnings.catch_warnings():
            warnings.simplefilter("error", RuntimeWarning)
            try:
                return func(x)
            except RuntimeWarning as exc:
                raise NumericalFailure(
                    f"numerical failure ({exc}); refusing to write a result that may be wrong"
                ) from None

    return call


# --------------------------------------------------------------------------------------
# Library calls on loaded input


def apply_located(
    func: Callable[[FloatArray], FloatArray], loaded: Loaded, kind: Kind
) -> FloatArray:
    """``func(loaded.array)``; a :class:`SimlieError` is reported at the first bad element.

    The element is found by bisection over the batch (each half evaluated vectorized), so a
    failure costs about twice the successful call.  A floating-point RuntimeWarning counts
    as a failure (:func:`checked`).
    """
    func = checked(func)
    arr = loaded.array
    try:
        return func(arr)
    except SimlieError as exc:
        first_error: SimlieError = exc
    axes = trailing(kind)
    batch = arr.shape[: arr.ndim - axes]
    if not batch:
        raise CLIError(f"{loaded.name}: {first_error}", _code(first_error)) from None
    flat = arr.reshape(-1, *arr.shape[arr.ndim - axes :])
    lo = first_failure(func, flat)
    try:
        func(flat[lo])
    except SimlieError as exc:
        index = tuple(int(i) for i in np.unravel_index(lo, batch))
        raise CLIError(f"{loaded.where(index)}: {exc}", _code(exc)) from None
    raise CLIError(f"{loaded.name}: {first_error}", _code(first_error)) from None


def _code(exc: SimlieError) -> int:
    return 1 if isinstance(exc, SplineConvergenceError | NumericalFailure) else 2


def first_failure(func: Callable[[FloatArray], FloatArray], part: FloatArray) -> int:
    """Index of the first element of ``part`` (along axis 0) on which ``func`` raises.

    By bisection, each half evaluated vectorized (about twice the cost of one call).
    """
    lo, hi = 0, part.shape[0]
    while hi - lo > 1:  # a failure lies in [lo, hi)
        mid = (lo + hi) // 2
        try:
            func(part[lo:mid])
            lo = mid
        except SimlieError:
            hi = mid
    return lo


def _output_format(args: argparse.Namespace, source: str) -> str:
    """-o's extension, else --output-format/--format, else the input's format.

    The last applies to stdout and to any -o that is not a regular file (``/dev/stdout``,
    a FIFO, a device), which has no extension to say otherwise.
    """
    default = format_of(source, args.format, "input")
    path = args.output or STDIO
    if Path(path).suffix.lower() not in EXTENSIONS and destination(path).kind != "file":
        path = STDIO
    return format_of(path, args.format, "output", args.output_format, default)


# --------------------------------------------------------------------------------------
# Progress


class Progress:
    """``\\r``-updated percentage on stderr (enabled by TTY or ``--progress``)."""

    def __init__(self, label: str, total: int, enabled: bool) -> None:
        self.label, self.total = label, total
        self.enabled = enabled and sys.stderr is not None  # --progress with stderr closed
        self.start = time.perf_counter()
        self.shown = False

    def update(self, done: int) -> None:
        if not self.enabled:
            return
        pct = 100 * done // max(self.total, 1)
        elapsed = time.perf_counter() - self.start
        line = f"\r{PROG} {self.label}: {pct:3d}% ({done}/{self.total}, {elapsed:.1f} s)"
        try:
            sys.stderr.write(line)
            sys.stderr.flush()
        except (OSError, ValueError):  # stderr went away: stop reporting, keep working
            self.enabled = False
            return
        self.shown = True

    def close(self) -> None:
        if self.shown:
            with contextlib.suppress(OSError, ValueError):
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


def _read_hint(command: str) -> str:
    """What to say when ``command`` expected matrices and found 7-vectors."""
    if command == "log":
        return (
            "a 7-vector is already a sim(3) element (a log); 'simlie exp --vectors' maps "
            "7-vectors to SIM(3) matrices"
        )
    return "for sim(3) 7-vectors (u0, u1, u2, w0, w1, w2, lam) pass --vectors"


def _run_map(args: argparse.Namespace, which: Literal["exp", "log"]) -> int:
    import simlie

    out_fmt = _output_format(args, args.input)
    tol = _tol(args.tol)
    hint = _read_hint(which)
    if which == "exp":
        kind: Kind = "vectors" if args.vectors else "matrices"
        loaded = read_array(args.input, args.format, kind, hint)
        if args.vectors:
            result = apply_located(lambda v: simlie.exp(simlie.hat(v), tol=tol), loaded, kind)
        else:
            result = apply_located(lambda x: simlie.exp(x, tol=tol), loaded, kind)
    else:
        kind = "matrices"
        loaded = read_array(args.input, args.format, kind, hint)
        if args.vectors and loaded.array.shape[-1] != 4:
            k = loaded.array.shape[-1]
            raise CLIError(f"{loaded.name}: --vectors needs 4x4 matrices (SIM(3)), got {k}x{k}")
        if args.vectors:
            result = apply_located(
                lambda a: simlie.vee(simlie.log(a, tol=tol), tol=tol), loaded, kind
            )
        else:
            result = apply_located(lambda a: simlie.log(a, tol=tol), loaded, kind)
    cell_ndim = 1 if (which == "log" and args.vectors) else 2
    emit(encode(result, out_fmt, cell_ndim), args.output, out_fmt)
    return 0


def _cmd_exp(args: argparse.Namespace) -> int:
    return _run_map(args, "exp")


def _cmd_log(args: argparse.Namespace) -> int:
    return _run_map(args, "log")


def linspace_part(lo: float, hi: float, num: int, start: int, stop: int) -> FloatArray:
    """``np.linspace(lo, hi, num)[start:stop]``, bit for bit, without the other samples.

    The same operations as NumPy's ``linspace`` (index times step plus ``lo``; the last
    sample set to ``hi``), so that streaming changes no output.
    """
    y = np.arange(start, stop, dtype=np.float64)
    delta = hi - lo
    div = num - 1
    if div > 0:
        step = delta / div
        if step == 0:  # subnormal step: NumPy divides first (gh-5437)
            y /= div
            y *= delta
        else:
            y *= step
    else:
        y = y * delta
    y += lo
    if num > 1 and stop == num and stop > start:
        y[-1] = hi
    return y


@dataclass(frozen=True)
class Samples:
    """The sample times of ``interpolate``, produced a slice at a time."""

    shape: tuple[int, ...]
    part: Callable[[int, int], FloatArray]  # the flat times [start, stop)
    where: Callable[[int], str]  # flat index -> "t.json: element [3]" / "sample 4"
    extremes: tuple[int, ...]  # flat indices of the earliest and the latest time

    @property
    def count(self) -> int:
        return int(np.prod(self.shape, dtype=np.int64))

    def chunks(self) -> Iterator[FloatArray]:
        for start in range(0, self.count, CHUNK):
            yield self.part(start, min(start + CHUNK, self.count))


def _fit_spline(args: argparse.Namespace, tol: float) -> tuple[Loaded, Any]:
    """The keyframes (read and checked) and the SimSpline through them."""
    import simlie

    kind: Kind = "vectors" if args.vectors else "matrices"
    loaded = read_array(args.keyframes, args.format, kind, _read_hint("interpolate"))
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
        not_increasing = knots[1:] <= knots[:-1]  # not np.diff: 1e308 - (-1e308) overflows
        if not_increasing.any():
            i = int(np.argmax(not_increasing)) + 1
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
        if issubclass(w.category, RuntimeWarning):  # an overflow in the fit: a wrong spline
            raise CLIError(
                f"{loaded.name}: numerical failure while fitting the spline ({w.message}); "
                "refusing to write a result that may be wrong",
                1,
            )
    for w in caught:
        note(f"{PROG} interpolate: warning: {w.message}")
    return loaded, spline


def _sample_times(args: argparse.Namespace, lo: float, hi: float) -> Samples:
    """--samples N (computed a chunk at a time) or the times read from --at FILE."""
    if args.times is None:
        num = int(args.samples)
        if not np.isfinite(hi - lo):
            raise CLIError(
                f"--samples: the knot range [{lo:g}, {hi:g}] is wider than the largest "
                "float, so equally spaced times cannot be computed; pass them with --at"
            )

        def sample(i: int) -> str:
            return f"sample {i} of {num}"

        ends: tuple[int, ...] = (0, num - 1)
        return Samples((num,), lambda a, b: linspace_part(lo, hi, num, a, b), sample, ends)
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
    flat = t.reshape(-1)

    def element(i: int) -> str:
        return times_file.where(tuple(int(j) for j in np.unravel_index(i, t.shape)))

    ends = (int(np.argmin(flat)), int(np.argmax(flat))) if flat.size else ()
    return Samples(t.shape, lambda a, b: flat[a:b], element, ends)


def evaluate_located(
    func: Callable[[FloatArray], FloatArray], part: FloatArray, start: int, samples: Samples
) -> FloatArray:
    """``func(part)``, the times ``part`` being samples ``start, ...``; errors name the time."""
    func = checked(func)
    try:
        return func(part)
    except SimlieError as exc:
        first: SimlieError = exc
    i = first_failure(func, part)
    try:
        func(part[i : i + 1])
    except SimlieError as exc:
        first = exc
    where = samples.where(start + i)
    raise CLIError(f"{where}: at time {float(part[i]):g}: {first}", _code(first)) from None


def _check_extremes(spline: Any, samples: Samples, velocities: bool) -> None:
    """Evaluate at the earliest and latest sample times before anything is written.

    Extrapolation far outside the knots is what overflows; found here, the error leaves
    no partial output on a stream.
    """
    for index in samples.extremes:
        t = samples.part(index, index + 1)
        evaluate_located(spline, t, index, samples)
        if velocities:
            evaluate_located(spline.velocity, t, index, samples)


def _cmd_interpolate(args: argparse.Namespace) -> int:
    out_fmt = _output_format(args, args.keyframes)
    tol = _tol(args.tol)
    if args.samples is not None and not 1 <= args.samples <= MAX_SAMPLES:
        raise CLIError(f"--samples must be between 1 and 2^53 = {MAX_SAMPLES}, got {args.samples}")
    from_stdin = [
        name
        for name, path in (
            ("KEYFRAMES", args.keyframes),
            ("--at", args.times),
            ("--keyframe-times", args.knots),
        )
        if path == STDIO
    ]
    if len(from_stdin) > 1:  # the second would read an empty stdin: "invalid JSON"
        raise CLIError(f"{' and '.join(from_stdin)} are both '-': stdin can be read only once")
    loaded, spline = _fit_spline(args, tol)
    samples = _sample_times(args, float(spline.times[0]), float(spline.times[-1]))
    passes = 2 if args.velocities else 1  # evaluations per sample: frame, velocity
    total = samples.count * passes
    if args.progress is None:  # automatic: a terminal, and more than one step
        enabled = sys.stderr is not None and sys.stderr.isatty() and samples.count > CHUNK
    else:
        enabled = args.progress
    progress = Progress("interpolate", total, enabled)
    done = 0

    def evaluated(func: Callable[[FloatArray], FloatArray]) -> Callable[[], Iterator[FloatArray]]:
        def chunks() -> Iterator[FloatArray]:
            nonlocal done
            start = 0
            for part in samples.chunks():
                values = evaluate_located(func, part, start, samples)
                start += part.shape[0]
                done += part.shape[0]
                progress.update(done)
                yield values

        return chunks

    _check_extremes(spline, samples, args.velocities)
    velocities = evaluated(spline.velocity) if args.velocities else None
    motion = encode_motion(samples.shape, samples.chunks, evaluated(spline), velocities, out_fmt)
    try:
        emit(motion, args.output, out_fmt)
    except SimlieError as exc:
        raise CLIError(f"{loaded.name}: {exc}", _code(exc)) from None
    finally:
        progress.close()
    return 0


# -- the derivations and the figure scripts (shipped in the wheel) ---------------------

#: The derivations' code generator: the one module the ``generate`` command calls
#: (``target_files``, ``diff_against``, ``main``, ``OUT_DIR``, ``C_DIR``).
GENERATOR = "derivations.generate"
#: The derivation report, run by ``verify`` (``main(argv)``).
REPORT = "derivations.__main__"
#: What the derivations import beyond simlie's own dependencies (the ``derive`` extra).
DERIVE_MODULES = ("sympy", "mpmath")
#: The shipped kernels of each target: subfolder of the installed ``simlie/_generated``.
SHIPPED = {"numpy": "", "c": "c"}


def import_derivations(module: str) -> ModuleType:
    """Import ``derivations.<...>``, installed with simlie (its ``derive`` extra)."""
    try:
        return importlib.import_module(module)
    except ModuleNotFoundError as exc:
        missing = exc.name or ""
        if missing.partition(".")[0] == "derivations":
            raise CLIError(
                f"the module {missing!r} is missing: simlie's installation is incomplete "
                "(the derivations ship in its wheel); reinstall: pip install 'simlie[derive]'"
            ) from None
        raise CLIError(
            f"the derivations need the module {missing!r}, which is not installed: "
            "pip install 'simlie[derive]'"
        ) from None


def _generator() -> ModuleType:
    """The code generator (:data:`GENERATOR`); the generate command's only way to it."""
    return import_derivations(GENERATOR)


def _in_checkout() -> bool:
    """Whether the derivations run from a source checkout (``src/simlie`` beside them)."""
    return bool(import_derivations("derivations").CHECKOUT)


def _cmd_verify(args: argparse.Namespace) -> int:
    report = import_derivations(REPORT)
    status: int = report.main(["--fresh"] if args.fresh else [])
    return status


def _derive_missing(target: str) -> str | None:
    """The first module of the derive extra that ``target``'s generation lacks, if any."""
    needed = (*DERIVE_MODULES, "ruff") if target == "numpy" else DERIVE_MODULES
    return next((m for m in needed if not _installed(m)), None)


def _write_files(out: Path, files: dict[str, str], target: str) -> None:
    """Write ``files`` (name -> text) into ``out``, each atomically; one line per file."""
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise CLIError(f"{out}: cannot create directory: {exc.strerror or exc}", 1) from None
    for name, text in files.items():
        emit([text.encode()], str(out / name), "py" if target == "numpy" else "c")
        print(f"wrote {out / name}")


def shipped_files(target: str) -> dict[str, str]:
    """The generated files of ``target`` installed with simlie: name -> text.

    ``"numpy"``: the modules of ``simlie/_generated``; ``"c"``: ``simlie_sim3.h`` and
    ``simlie_sim3.c`` from its ``c/`` folder.
    """
    import simlie._generated

    folder = Path(simlie._generated.__file__).parent / SHIPPED[target]
    suffixes = (".py",) if target == "numpy" else (".h", ".c")
    return {
        p.name: p.read_text(encoding="utf-8")
        for p in sorted(folder.iterdir())
        if p.is_file() and p.suffix in suffixes
    }


def _write_shipped(out: Path, target: str, missing: str) -> int:
    """Without the derive extra: copy the kernels simlie shipped with, and say so."""
    import simlie

    what = "C kernel" if target == "c" else "NumPy kernels"
    _write_files(out, shipped_files(target), target)
    note(
        f"{PROG} generate: {missing} is not installed, so the derivations cannot run: "
        f"wrote the {what} shipped with simlie {simlie.__version__} (not regenerated); "
        f"to regenerate: {_fix(missing)}"
    )
    return 0


def _cmd_generate(args: argparse.Namespace) -> int:
    if args.out is not None and not args.check:
        missing = _derive_missing(args.target)
        if missing is not None:
            return _write_shipped(Path(args.out), args.target, missing)
    gen = _generator()
    if args.out is None and not args.check and not _in_checkout():
        raise CLIError(
            f"this simlie is installed ({gen.OUT_DIR.parent}), not a source checkout: its "
            "generated code is not rewritten; pass --out DIR to write it elsewhere, or "
            "--check to compare it with the derivations"
        )
    if args.out is None and args.target == "numpy":
        return int(gen.main(["--check"] if args.check else []))
    # --target c without --out: the package's copy, src/simlie/_generated/c/.
    out = Path(args.out) if args.out is not None else gen.OUT_DIR / gen.C_DIR
    if args.check:
        diff = gen.diff_against(out, target=args.target)
        if diff:
            sys.stdout.write(diff)
            note(f"{PROG} generate: {out} differs from a fresh generation")
            return 1
        print(f"{out}: up to date")
        return 0
    _write_files(out, gen.target_files(args.target), args.target)
    return 0


def _installed(module: str) -> bool:
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):
        return False


def _fix(module: str) -> str:
    """The command that installs ``module``: its simlie extra if it has one."""
    extra = EXTRAS.get(module)
    return f"pip install 'simlie[{extra}]'" if extra else f"pip install {module}"


def _missing(module: str, needs: str) -> CLIError:
    """The one-line error for an optional dependency that is not installed.

    ``needs`` says what needs it and ends with the module's name ("... needs scipy").
    """
    return CLIError(f"{needs}, which is not installed: {_fix(module)}")


def _require(module: str, user: str) -> None:
    if not _installed(module):
        raise _missing(module, f"{user} need {module}")


def _missing_module(exc: ImportError) -> str | None:
    """The optional dependency (a key of EXTRAS) whose absence caused ``exc``, if any."""
    seen: BaseException | None = exc
    while seen is not None:
        name = getattr(seen, "name", None) or ""
        if name.partition(".")[0] in EXTRAS:
            return name.partition(".")[0]
        seen = seen.__cause__ or seen.__context__
    return None


def figures_dir() -> Path:
    """The installed figure scripts: ``paper_figures/`` of the repository, shipped in the
    wheel as ``simlie._figures``."""
    spec = importlib.util.find_spec("simlie._figures")
    if spec is None or spec.origin is None:
        raise CLIError("the figure scripts (simlie._figures) are not installed: reinstall simlie")
    return Path(spec.origin).parent


def _cmd_figures(args: argparse.Namespace) -> int:
    directory = Path(args.dir) if args.dir is not None else figures_dir()
    if not directory.is_dir():
        raise CLIError(f"{directory}: no such directory")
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
    _require("matplotlib", "the figure scripts")
    out = Path(args.out).resolve()
    if out.exists() and not out.is_dir():  # every script would fail on it, after plotting
        raise CLIError(f"{args.out}: exists and is not a directory (--out names a directory)")
    env = {**os.environ, "MPLBACKEND": "Agg"}
    failed = []
    for script in scripts:
        t0 = time.perf_counter()
        proc = subprocess.run(
            [sys.executable, str(script), "--out", str(out)], env=env, check=False
        )
        status = "ok" if proc.returncode == 0 else f"FAILED (exit {proc.returncode})"
        print(f"{status:8s} {script.name} ({time.perf_counter() - t0:.1f} s)")
        if proc.returncode != 0:
            failed.append(script.name)
    if failed:
        note(f"{PROG} figures: {len(failed)} script(s) failed: {', '.join(failed)}")
        return 1
    return 0


# --------------------------------------------------------------------------------------
# Parser and entry point


def _directory(value: str) -> str:
    """A directory option's value; '' is refused (as Path('') it would mean the current
    directory, which the user did not name)."""
    if not value:
        raise argparse.ArgumentTypeError("the directory is empty ('')")
    return value


class _OldName(argparse.Action):
    """A deprecated name of an option: stores as the new name does and says so on stderr."""

    def __init__(self, option_strings: list[str], dest: str, new: str, **kwargs: Any) -> None:
        super().__init__(option_strings, dest, metavar="FILE", **kwargs)
        self.new = new

    def __call__(
        self, parser: argparse.ArgumentParser, namespace: Any, values: Any, option: Any = None
    ) -> None:
        note(f"{PROG}: warning: {option} is deprecated, use {self.new} (same meaning)")
        setattr(namespace, self.dest, values)


class _Parser(argparse.ArgumentParser):
    """argparse, except that a failed write of --help or usage is not silently dropped."""

    def _print_message(self, message: str, file: Any = None) -> None:
        stream = file or sys.stderr
        if message and stream is not None:
            stream.write(message)


def build_parser() -> argparse.ArgumentParser:
    import simlie

    parser = _Parser(
        prog=PROG,
        description="Symbolically verified exp/log for SIM(n) and SIM(3) interpolation.",
        epilog="Run 'simlie COMMAND --help' for each command. Exit status: 0 ok; 1 a check "
        "failed, an output could not be written or memory ran out; 2 usage error, bad input "
        "or a missing optional dependency; 128 + N on signal N (SIGINT, SIGTERM, SIGHUP).",
    )
    parser.add_argument("--version", action="version", version=f"%(prog)s {simlie.__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", required=True)

    p = sub.add_parser(
        "verify",
        help="run every derivation and its checks, print the report",
        description="Run the derivations (python -m derivations): every formula derived and "
        "checked against the paper, simlie's generated code confirmed up to date. Needs the "
        "'derive' extra (pip install 'simlie[derive]'). Results are cached for the sources "
        "and versions they were computed from. Exit 1 if a check fails or the code is stale.",
    )
    p.add_argument("--fresh", action="store_true", help="compute every result anew")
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
            "--output-format). A regular output file is replaced atomically; a device, a "
            "FIFO or stdout is written in place (appending where opened to append).",
        )
        _add_io_arguments(p, f"{inp}; '-' or omitted: stdin")
        p.add_argument("--vectors", action="store_true", help=vec_help)
        p.set_defaults(func=func)

    p = sub.add_parser(
        "interpolate",
        help="sample a SimSpline through keyframes",
        description="Fit simlie.SimSpline through KEYFRAMES (m+1 SIM(3) matrices, or 7-vectors "
        "with --vectors) and write the motion at --samples N equally spaced times over the "
        "knot range, or at the times in --at FILE (keyframe times: --keyframe-times FILE): "
        "matrices (N, 4, 4). With --velocities: "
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
    when.add_argument("--at", dest="times", metavar="FILE", help="file of sample times (any shape)")
    keyframe_times = p.add_mutually_exclusive_group()  # the new name and the old one
    keyframe_times.add_argument(
        "--keyframe-times",
        dest="knots",
        metavar="FILE",
        help="the keyframes' times, one per keyframe (default 0..m; SimSpline's times)",
    )
    # The names before SciPy's convention (RotationSpline(times, rotations)) was followed.
    when.add_argument("--times", dest="times", action=_OldName, new="--at", help=argparse.SUPPRESS)
    keyframe_times.add_argument(
        "--knots", dest="knots", action=_OldName, new="--keyframe-times", help=argparse.SUPPRESS
    )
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
        description="Generate the kernels from the derivations (the 'derive' extra). "
        "--target numpy --out DIR writes the NumPy modules to DIR, --target c --out DIR the "
        "standalone C99 kernel (simlie_sim3.h, simlie_sim3.c); without the derive extra "
        "these write the kernels shipped with simlie instead, and say so. --check exits 1 "
        "with a diff if DIR (default: simlie's own generated code) differs from a fresh "
        "generation. Without --out and --check, in a source checkout: rewrite "
        "src/simlie/_generated (make generate), or its c/ folder with --target c.",
    )
    p.add_argument("--check", action="store_true", help="exit 1 with a diff if stale")
    p.add_argument(
        "--target",
        choices=("numpy", "c"),
        default="numpy",
        help="numpy (default) or c (the standalone C99 header and source)",
    )
    p.add_argument(
        "--out",
        metavar="DIR",
        type=_directory,
        help="write (or --check) DIR instead of the package",
    )
    p.set_defaults(func=_cmd_generate)

    p = sub.add_parser(
        "figures",
        help="run the paper_figures/plot_*.py scripts",
        description="Run every figure script (paper_figures/plot_*.py, installed with "
        "simlie) or those named, each in its own Python process with the Agg backend, "
        "writing PNG files to --out. Needs matplotlib (pip install 'simlie[docs]'). Exit 1 "
        "if any fails.",
    )
    p.add_argument("names", nargs="*", metavar="NAME", help="only these scripts (plot_x)")
    p.add_argument(
        "--out",
        metavar="DIR",
        type=_directory,
        default="figures",
        help="output directory (default: ./figures)",
    )
    p.add_argument(
        "--dir",
        metavar="DIR",
        type=_directory,
        help="run the scripts of DIR (default: those installed)",
    )
    p.set_defaults(func=_cmd_figures)
    return parser


def _abandon_stdout() -> None:
    """Point fd 1 at the null device, so that the interpreter's last flush cannot fail."""
    with contextlib.suppress(OSError, AttributeError, ValueError):
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        os.close(devnull)


def _flush_stdout() -> None:
    """Flush what ``print`` left buffered; a failure is the command's failure."""
    if sys.stdout is None:
        return
    try:
        sys.stdout.flush()
    except BrokenPipeError:
        raise
    except OSError as exc:
        _abandon_stdout()
        raise CLIError(f"<stdout>: cannot write: {exc.strerror or exc}", 1) from None


def _stopped(exc: BaseException, name: str) -> str:
    """The line for a signal: what became of the output."""
    where = getattr(exc, "partial_output", None)
    if where is not None:
        return f"{name}: part of the output was written to {where}"
    return f"{name}: no output written (output files are left as they were)"


def _run(args: argparse.Namespace) -> int:
    """Run the subcommand; every failure becomes one line on stderr and an exit status."""
    command = f"{PROG} {args.command}"

    def fail(message: str, code: int) -> int:
        note(f"{command}: {message}")
        return code

    try:
        status: int = args.func(args)
        _flush_stdout()
        return status
    except CLIError as exc:
        return fail(f"error: {exc}", exc.code)
    except KeyboardInterrupt as exc:
        return fail(_stopped(exc, "interrupted (SIGINT)"), 128 + 2)
    except Terminated as exc:
        name = signal.Signals(exc.signum).name
        return fail(_stopped(exc, f"terminated ({name})"), 128 + exc.signum)
    except BrokenPipeError:
        _abandon_stdout()  # the reader went away (e.g. `| head`): quiet, as other tools are
        return 1
    except MemoryError as exc:
        detail = f" ({exc})" if str(exc) else ""
        return fail(f"error: out of memory{detail}; process the input in smaller parts", 1)
    except ImportError as exc:
        module = _missing_module(exc)
        if module is None:
            raise
        said = str(exc)  # the library's own words, if they name the module
        needs = said if module in said and "No module named" not in said else None
        return fail(f"error: {_missing(module, needs or f'{command} needs {module}')}", 2)
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        return fail(f"error: {where}{exc.strerror or exc}", 1)


def _after_help(status: int, error: OSError | None = None) -> int:
    """``status`` once --help, --version or usage are written; 1 if they could not be."""
    try:
        if error is not None:
            raise error
        _flush_stdout()
    except BrokenPipeError:
        _abandon_stdout()
        return 1
    except OSError as exc:
        _abandon_stdout()
        note(f"{PROG}: error: <stdout>: cannot write: {exc.strerror or exc}")
        return 1
    except CLIError as exc:
        note(f"{PROG}: error: {exc}")
        return 1
    return status


def main(argv: Sequence[str] | None = None) -> int:
    """Run the command line; returns the exit status (never raises SystemExit).

    SIGTERM and SIGHUP, like SIGINT, stop the command cleanly while it runs (a temporary
    output file is removed) and give 128 + the signal number.
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, usage errors (2)
        return _after_help(exc.code if isinstance(exc.code, int) else 2)
    except OSError as exc:  # --help or a usage message could not be written
        return _after_help(1, exc)
    with signals_raise():
        return _run(args)


if __name__ == "__main__":
    raise SystemExit(main())
