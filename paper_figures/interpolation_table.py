"""Placeholder: replaced at import by the diagnostics table of the docs' interpolation page."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import plot_junction

from simlie.interpolate import diagnostics

__all__: list[str] = []  # autodoc shows the docstring only


def _row(method: str) -> list[str]:
    spline = plot_junction.splines([method])[method]
    d = diagnostics(spline)

    def knots(values: np.ndarray) -> str:
        return ", ".join(f"{v:.2g}" for v in values)

    return [
        f'``"{method}"``',
        knots(d.velocity_jump),
        knots(d.acceleration_jump),
        f"{d.velocity_scale:.3g}",
        knots(d.rotation_length),
        knots(d.rotation_stray),
        f"{d.keyframe_error.max():.1e}",
    ]


def table(methods: tuple[str, ...] = ("principal", "paper", "c2")) -> str:
    """An RST list-table of :func:`simlie.interpolate.diagnostics` for each method."""
    header = [
        "method",
        "velocity jump at t = 1, 2",
        "acceleration jump at t = 1, 2",
        "largest knot velocity",
        "rotation length per segment",
        "rotation stray per segment",
        "keyframe error",
    ]
    # A first line of text: autodoc dedents the lines after the first by their common indent.
    lines = ["Measured by :func:`simlie.interpolate.diagnostics`:", "", ".. list-table::"]
    lines += ["   :header-rows: 1", ""]
    for row in [header, *(_row(m) for m in methods)]:
        lines.append(f"   * - {row[0]}")
        lines.extend(f"     - {cell}" for cell in row[1:])
    return "\n".join(lines) + "\n"


__doc__ = table()
