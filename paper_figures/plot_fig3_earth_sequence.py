"""Fig. 3 of the paper: the interpolated motion sequence of the earth model.

    python paper_figures/plot_fig3_earth_sequence.py [--out DIR]
                                                (writes DIR/fig3_earth_sequence.png)

The motion of Fig. 2 (same three deformations, ``plot_fig2_earth.KEYFRAMES``, paper's
method), shown as nine snapshots at ``t = 0, 1/4, ..., 2``.  Every panel is centred on the
model and drawn at the same scale and from the same direction, so the panels show the
shrinking and growing and the spin; the panels of the given deformations are framed in red.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import _common as c
import plot_fig2_earth as fig2

ROWS, COLS = 3, 3
HALF_WIDTH = 1.02  # of each panel's cube, world units (the model's radius at scale 1 is 1)


def make_figure() -> Any:
    """The figure (a pyplot figure, so that Sphinx's plot directive collects it)."""
    import matplotlib.pyplot as plt
    from matplotlib.patches import Rectangle

    curve = fig2.spline()
    t = np.linspace(curve.times[0], curve.times[-1], ROWS * COLS)
    body = c.earth()
    fig = plt.figure(figsize=(8.4, 8.3))  # square cells; no title above (a caption)
    cell_w, cell_h = 1.0 / COLS, 1.0 / ROWS
    for k, (ti, pose) in enumerate(zip(t, curve(t), strict=True)):
        row, col = divmod(k, COLS)
        x0, y0 = col * cell_w, 1.0 - (row + 1) * cell_h
        ax = c.new_3d(fig, elev=fig2.VIEW[0], azim=fig2.VIEW[1], position=(x0, y0, cell_w, cell_h))
        centre = pose[:3, 3]
        c.draw_meshes(ax, [body.moved(pose)])
        c.frame_axes(ax, centre - HALF_WIDTH, centre + HALF_WIDTH, margin=0.0, zoom=1.2)
        scale = float(np.cbrt(np.linalg.det(pose[:3, :3])))
        key = bool(np.isclose(ti, np.round(ti)))
        label = f"t = {ti:.2f}   scale {scale:.2f}"
        if key:
            label = f"$A_{round(ti)}$:  " + label
            box = Rectangle(
                (x0 + 0.004, y0 + 0.004),
                cell_w - 0.008,
                cell_h - 0.008,
                transform=fig.transFigure,
                fill=False,
                ec=c.KEY_COLOR,
                lw=1.5,
            )
            fig.add_artist(box)
        fig.text(x0 + cell_w / 2, y0 + 0.02, label, ha="center", fontsize=9.5)
    return fig


def figures() -> dict[str, Any]:
    return {"fig3_earth_sequence": make_figure()}


if __name__ == "__main__":
    import matplotlib

    matplotlib.use("Agg")
    c.main(figures, __doc__)
