"""How a command of the ``simlie`` command line ends: every outcome an exit status.

:func:`run` calls the parsed subcommand and turns each way it can stop (a
:class:`~simlie._cli_exits.CLIError`, a stop signal, a closed pipe, memory, a missing
optional module, an OS error) into one line on stderr and the status the module docstring
of :mod:`simlie.cli` lists; :func:`after_help` does the same once ``--help``, ``--version``
or a usage message are written.  What ``print`` left buffered on stdout is flushed here,
so that a failed write is the command's failure rather than a traceback at exit.
Internal: ``__all__`` is the interface of :mod:`simlie.cli` and of the tests.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import signal
import sys

from simlie._cli_exits import CLIError, Terminated
from simlie._cli_extras import missing, missing_module
from simlie._cli_stderr import PROG, note

__all__ = [
    "after_help",
    "run",
]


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


def run(args: argparse.Namespace) -> int:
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
        module = missing_module(exc)
        if module is None:
            raise
        said = str(exc)  # the library's own words, if they name the module
        needs = said if module in said and "No module named" not in said else None
        return fail(f"error: {missing(module, needs or f'{command} needs {module}')}", 2)
    except OSError as exc:
        where = f"{exc.filename}: " if exc.filename else ""
        return fail(f"error: {where}{exc.strerror or exc}", 1)


def after_help(status: int, error: OSError | None = None) -> int:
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
