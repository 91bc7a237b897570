"""Stop signals of the ``simlie`` command line: raised once, then ignored; held briefly.

While :func:`signals_raise` is active, SIGTERM and SIGHUP raise
:class:`~simlie._cli_exits.Terminated` and SIGINT ``KeyboardInterrupt``, once: the
cleanup they start (a temporary file's removal) is not interrupted by a second signal.
:func:`signals_deferred` holds them over a few statements that must not be split (a
temporary file created and recorded).  Internal: ``__all__`` is the interface of the CLI
modules and of the tests.
"""

from __future__ import annotations

import contextlib
import signal
import threading
from collections.abc import Iterator
from types import FrameType

from simlie._cli_exits import Terminated

__all__ = [
    "STOP_SIGNALS",
    "ignore_signal",
    "signals_deferred",
    "signals_raise",
]


#: Signals that stop a command cleanly (SIGINT already raises ``KeyboardInterrupt``):
#: SIGHUP comes with a closed terminal or a dropped ssh session.
STOP_SIGNALS = tuple(
    getattr(signal, name) for name in ("SIGTERM", "SIGHUP") if hasattr(signal, name)
)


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
def signals_deferred() -> Iterator[None]:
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
