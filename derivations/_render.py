"""Measured numbers as SymPy objects, for the LaTeX of the report's claims.

The claims modules (:mod:`derivations.paper_claims`, :mod:`derivations.branch_rule`)
measure in mpmath or float64 and show the figures beside the printed formula; these turn a
figure into a SymPy ``Float`` of a few digits, and render a norm bars-and-all.
"""

from __future__ import annotations

from typing import Any

import sympy as sp


class Norm(sp.Function):  # type: ignore[misc]  # SymPy is untyped (Any)
    """||x||, for rendering only."""

    nargs = 1

    def _latex(self, printer: Any) -> str:
        return rf"\left\| {printer._print(self.args[0])} \right\|"


def measured(x: Any, digits: int = 6) -> sp.Float:
    """A measured number (mpmath or float) as a SymPy Float with ``digits`` digits."""
    return sp.Float(float(x), digits)


def measured_row(xs: Any, digits: int = 5) -> sp.Matrix:
    """A measured vector or list as a SymPy row matrix."""
    return sp.Matrix([[measured(x, digits) for x in xs]])
