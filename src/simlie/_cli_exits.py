"""How a command of the ``simlie`` command line ends early.

:class:`CLIError` carries one line for stderr and the exit status; :class:`Terminated`
is raised by a stop signal (``simlie._cli_signals``).  Neither is a library error (those
are in :mod:`simlie.errors`): both are caught in :func:`simlie.cli.main` and turned into
an exit status.  Internal: ``__all__`` is the interface of the CLI modules and their tests.
"""

from __future__ import annotations

__all__ = [
    "CLIError",
    "Terminated",
]


class CLIError(Exception):
    """A one-line error for stderr, with the exit status to return."""

    def __init__(self, message: str, code: int = 2) -> None:
        super().__init__(" ".join(message.split()))
        self.code = code


class Terminated(BaseException):
    """Raised in the main thread by SIGTERM or SIGHUP (while
    :func:`simlie._cli_signals.signals_raise` is active).

    A ``BaseException``, as ``KeyboardInterrupt``: cleanup (``finally``, the temporary
    file's removal) runs, and no ``except Exception`` swallows it.
    """

    def __init__(self, signum: int) -> None:
        super().__init__(signum)
        self.signum = signum
