"""Where the ``simlie`` command line writes, and how it writes without destroying a file.

Where the bytes go is decided once (:func:`destination`):

- a regular file, or a path that does not exist yet: a temporary file beside it, renamed
  onto it when complete (:func:`write_atomic`: a failure or a signal leaves the old file
  as it was);
- stdout, ``/dev/stdout``, ``/dev/fd/N``, ``/proc/self/fd/N``: the process's own
  descriptor, written in place (a shell's ``>>`` keeps appending);
- anything else (a character or block device, a FIFO, a socket, another process's
  descriptor), after following symbolic links: opened and written in place, never replaced.

Every failure is a :class:`~simlie._cli_exits.CLIError`: one line for stderr and an exit
status.  Internal: ``__all__`` is the interface of :mod:`simlie.cli` and of the tests.
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import select
import stat
import sys
import tempfile
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Literal

from simlie._cli_exits import CLIError, Terminated
from simlie._cli_read import STDIO
from simlie._cli_signals import signals_deferred

__all__ = [
    "TEMP_RANDOM",
    "TEMP_SUFFIX",
    "Destination",
    "destination",
    "emit",
    "write_atomic",
]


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
        with signals_deferred():  # a signal between mkstemp and the assignment: no leak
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
