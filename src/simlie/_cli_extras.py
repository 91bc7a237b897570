"""The optional dependencies of the ``simlie`` command line, and the error that names the fix.

A command that needs a module simlie does not require (SciPy for ``simn``, matplotlib for
the figures, SymPy, mpmath and ruff for the derivations) says so in one line with the
``pip install`` of the extra that installs it.  Internal: ``__all__`` is the interface of
:mod:`simlie.cli` and of the tests.
"""

from __future__ import annotations

import importlib.util

from simlie._cli_exits import CLIError

__all__ = [
    "EXTRAS",
    "fix",
    "installed",
    "missing",
    "missing_module",
    "require",
]

#: The optional extra that installs each optional dependency.
EXTRAS = {
    "scipy": "simn",
    "matplotlib": "docs",
    "sympy": "derive",
    "mpmath": "derive",
    "ruff": "derive",
}


def installed(module: str) -> bool:
    """Whether ``module`` can be imported (found without importing it)."""
    try:
        return importlib.util.find_spec(module) is not None
    except (ImportError, ValueError):
        return False


def fix(module: str) -> str:
    """The command that installs ``module``: its simlie extra if it has one."""
    extra = EXTRAS.get(module)
    return f"pip install 'simlie[{extra}]'" if extra else f"pip install {module}"


def missing(module: str, needs: str) -> CLIError:
    """The one-line error for an optional dependency that is not installed.

    ``needs`` says what needs it and ends with the module's name ("... needs scipy").
    """
    return CLIError(f"{needs}, which is not installed: {fix(module)}")


def require(module: str, user: str) -> None:
    """Raise :func:`missing` unless ``module`` is installed (``user`` names who needs it)."""
    if not installed(module):
        raise missing(module, f"{user} need {module}")


def missing_module(exc: ImportError) -> str | None:
    """The optional dependency (a key of EXTRAS) whose absence caused ``exc``, if any."""
    seen: BaseException | None = exc
    while seen is not None:
        name = getattr(seen, "name", None) or ""
        if name.partition(".")[0] in EXTRAS:
            return name.partition(".")[0]
        seen = seen.__cause__ or seen.__context__
    return None
