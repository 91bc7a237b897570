"""The files ``simlie generate --out DIR`` writes: fresh from the derivations, or shipped.

With the ``derive`` extra the generator's files are written; without it, the kernels
installed with simlie are copied instead and the command says so (:func:`write_shipped`).
Each file is written atomically (:func:`simlie._cli_output.emit`).  Internal: ``__all__``
is the interface of :mod:`simlie.cli` and of the tests.
"""

from __future__ import annotations

from pathlib import Path

from simlie._cli_exits import CLIError
from simlie._cli_extras import fix, installed
from simlie._cli_output import emit
from simlie._cli_stderr import PROG, note

__all__ = [
    "DERIVE_MODULES",
    "SHIPPED",
    "derive_missing",
    "shipped_files",
    "write_files",
    "write_shipped",
]

#: What the derivations import beyond simlie's own dependencies (the ``derive`` extra).
DERIVE_MODULES = ("sympy", "mpmath")
#: The shipped kernels of each target: subfolder of the installed ``simlie/_generated``.
SHIPPED = {"numpy": "", "c": "c"}


def derive_missing(target: str) -> str | None:
    """The first module of the derive extra that ``target``'s generation lacks, if any."""
    needed = (*DERIVE_MODULES, "ruff") if target == "numpy" else DERIVE_MODULES
    return next((m for m in needed if not installed(m)), None)


def write_files(out: Path, files: dict[str, str], target: str) -> None:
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


def write_shipped(out: Path, target: str, missing: str) -> int:
    """Without the derive extra: copy the kernels simlie shipped with, and say so."""
    import simlie

    what = "C kernel" if target == "c" else "NumPy kernels"
    write_files(out, shipped_files(target), target)
    note(
        f"{PROG} generate: {missing} is not installed, so the derivations cannot run: "
        f"wrote the {what} shipped with simlie {simlie.__version__} (not regenerated); "
        f"to regenerate: {fix(missing)}"
    )
    return 0
