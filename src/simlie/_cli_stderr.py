"""What the ``simlie`` command line says on stderr besides its errors' last line.

:func:`note` writes one diagnostic line (a warning, a summary); :class:`Progress` a
``\\r``-updated percentage.  Neither may stop a command: a stderr that is closed or whose
reader left loses the line, not the result.  Internal: ``__all__`` is the interface of
:mod:`simlie.cli` and of the tests.
"""

from __future__ import annotations

import contextlib
import sys
import time

__all__ = [
    "PROG",
    "Progress",
    "note",
]

#: The command's name, the first word of every line it writes on stderr.
PROG = "simlie"


def note(line: str) -> None:
    """``line`` on stderr; nothing if stderr is closed (``print`` would use stdout then).

    A diagnostic that cannot be delivered (stderr a pipe whose reader left, a full disk)
    is dropped: it must not stop the command or take the place of its real status.
    """
    if sys.stderr is not None:
        with contextlib.suppress(OSError, ValueError):
            print(line, file=sys.stderr, flush=True)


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
