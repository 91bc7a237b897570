"""Derivation results kept on disk, so that one run serves the report, the docs and the tests.

Every derivation module's ``checks()`` and the generator's rendering are pure functions of
the sources (``derivations/``, including ``c_runtime/``, and ``src/simlie/``, which some
checks evaluate), of the pinned tools (Python, SymPy, mpmath, NumPy, ruff) and of the
``SIMLIE_*`` environment (``SIMLIE_BACKEND``).  A result is
stored under ``.cache/derivations/<key>/<name>.pkl`` (installed: in the user's cache
folder, :func:`default_base`), where ``key`` hashes all of these:
any change to a source file or a version gives a new key, so a stale result is never read.

* A file that cannot be read back (truncated, corrupted, from another layout) counts as
  missing: it is recomputed and rewritten.
* Writers write a temporary file in the same folder and rename it over the entry (atomic on
  POSIX), and a per-entry lock (``fcntl.flock``) makes a second process that wants the same
  entry (another pytest-xdist worker, the docs build) wait for the first and read its
  result instead of computing it again.
* ``SIMLIE_DERIVATION_CACHE=off`` disables reading and writing (every call computes);
  ``SIMLIE_DERIVATION_CACHE=<folder>`` moves the cache.

The checks that exist to *run* the derivations (``tests/test_derivations.py``) call
:func:`module_checks` with ``fresh=True``: they compute for real and refresh the entry.  The
mutation tests (``tests/test_mutations.py``) call the check functions directly and never
touch this cache.
"""

from __future__ import annotations

import contextlib
import fcntl
import hashlib
import importlib
import importlib.metadata
import os
import pickle
import sys
import tempfile
from collections.abc import Callable, Iterator
from pathlib import Path
from typing import Any, TypeVar

from derivations import CHECKOUT, ROOT, SIMLIE_DIR
from derivations._report import Check

#: The sources a derivation result may depend on (hashed file by file).
SOURCES = (ROOT / "derivations", SIMLIE_DIR)
#: The distributions whose versions enter the key.
TOOLS = ("sympy", "mpmath", "numpy", "ruff")
ENV = "SIMLIE_DERIVATION_CACHE"
#: SIMLIE_* variables that no derivation reads (the others, e.g. SIMLIE_BACKEND, are keyed).
UNKEYED = (ENV, "SIMLIE_PROFILE")

T = TypeVar("T")


def _source_files() -> list[Path]:
    """Every file under :data:`SOURCES`, byte-code caches and compiled objects excepted."""
    files = []
    for top in SOURCES:
        for path in top.rglob("*"):
            if (
                path.is_file()
                and "__pycache__" not in path.parts
                and path.suffix
                not in (
                    ".pyc",
                    ".so",
                    ".o",
                )
            ):
                files.append(path)
    return sorted(files)


def tool_version(dist: str) -> str:
    """The installed version of the distribution ``dist`` ("absent" if not installed)."""
    try:
        return importlib.metadata.version(dist)
    except importlib.metadata.PackageNotFoundError:
        return "absent"


def source_key() -> str:
    """The hash of every source file (path and bytes), of the tools' versions and of the
    ``SIMLIE_*`` environment variables (but :data:`UNKEYED`)."""
    digest = hashlib.sha256()
    digest.update(f"python {sys.version}\n".encode())
    for dist in TOOLS:
        digest.update(f"{dist} {tool_version(dist)}\n".encode())
    for name in sorted(os.environ):  # e.g. SIMLIE_BACKEND, which checks of simlie see
        if name.startswith("SIMLIE_") and name not in UNKEYED:
            digest.update(f"{name}={os.environ[name]}\n".encode())
    for path in _source_files():
        data = path.read_bytes()
        digest.update(f"{path.relative_to(ROOT).as_posix()} {len(data)}\n".encode())
        digest.update(data)
    return digest.hexdigest()[:24]


def enabled() -> bool:
    """False when ``SIMLIE_DERIVATION_CACHE=off`` (then every result is computed)."""
    return os.environ.get(ENV, "").lower() not in ("off", "0", "no", "false")


def cache_dir() -> Path:
    """The folder of the current key's entries (created on first use)."""
    setting = os.environ.get(ENV, "")
    base = Path(setting) if setting and enabled() else default_base()
    return base / source_key()


def default_base() -> Path:
    """``.cache/derivations`` in a checkout; installed, the user's cache folder
    (``$XDG_CACHE_HOME/simlie/derivations``, default ``~/.cache``), not site-packages."""
    if CHECKOUT:
        return ROOT / ".cache" / "derivations"
    user = os.environ.get("XDG_CACHE_HOME") or str(Path.home() / ".cache")
    return Path(user) / "simlie" / "derivations"


def _read(path: Path) -> tuple[bool, Any]:
    """(True, value) if ``path`` holds a readable entry, else (False, None)."""
    try:
        with path.open("rb") as f:
            return True, pickle.load(f)
    except Exception:  # missing, truncated or corrupted: recomputed by the caller
        return False, None


def _write(path: Path, value: Any) -> None:
    """Write ``value`` to ``path`` atomically (temporary file in the folder, then rename)."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        with os.fdopen(fd, "wb") as f:
            pickle.dump(value, f, protocol=pickle.HIGHEST_PROTOCOL)
        os.replace(tmp, path)
    except BaseException:
        with contextlib.suppress(OSError):
            os.unlink(tmp)
        raise


@contextlib.contextmanager
def _locked(path: Path) -> Iterator[None]:
    """Hold an exclusive lock on ``path``'s lock file (one computation per entry at a time)."""
    with open(path.with_suffix(".lock"), "a") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        try:
            yield
        finally:
            fcntl.flock(lock, fcntl.LOCK_UN)


def cached(name: str, compute: Callable[[], T], *, fresh: bool = False) -> T:
    """``compute()``'s result, read from the cache entry ``name`` if present.

    Parameters
    ----------
    name : str
        The entry's name (a file name without suffix), e.g. ``"checks-jacobians"``.
    compute : callable
        Computes the value (it must be picklable).
    fresh : bool
        Compute even if the entry exists, and overwrite it.
    """
    if not enabled():
        return compute()
    folder = cache_dir()
    folder.mkdir(parents=True, exist_ok=True)
    path = folder / f"{name}.pkl"
    with _locked(path):
        if not fresh:
            found, value = _read(path)
            if found:
                return value  # type: ignore[no-any-return]
        value = compute()
        _write(path, value)
        return value


def is_cached(name: str) -> bool:
    """Whether the entry ``name`` exists and reads back for the current sources."""
    return enabled() and _read(cache_dir() / f"{name}.pkl")[0]


def module_checks(name: str, *, fresh: bool = False) -> list[Check]:
    """``derivations.<name>.checks()``, through the cache (``fresh``: computed anew)."""

    def run() -> list[Check]:
        checks: list[Check] = importlib.import_module(f"derivations.{name}").checks()
        return checks

    return cached(f"checks-{name}", run, fresh=fresh)


def switch_table(*, fresh: bool = False) -> tuple[dict[str, Any], ...]:
    """``derivations.paper_series.switch_table()`` (the docs' table), through the cache."""
    from derivations import paper_series

    return cached("switch-table", paper_series.switch_table, fresh=fresh)


def kernel_branches(*, fresh: bool = False) -> tuple[Any, Any]:
    """``derivations.kernel_series``'s ``(phi_branch(), psi_branch())``, through the cache."""
    from derivations import kernel_series

    def compute() -> tuple[Any, Any]:
        return kernel_series.phi_branch(), kernel_series.psi_branch()

    return cached("kernel-branches", compute, fresh=fresh)


def docs_results(*, fresh: bool = False) -> dict[str, list[Check]]:
    """Everything the docs build reads from the derivations: each module's checks (in
    ``errata.MODULES`` order), the switch table and the kernel branches (stored too)."""
    from derivations._modules import MODULES

    checks = {name: module_checks(name, fresh=fresh) for name in MODULES}
    switch_table(fresh=fresh)
    kernel_branches(fresh=fresh)
    return checks
