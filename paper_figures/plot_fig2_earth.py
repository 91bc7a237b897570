"""Fig. 2 of the paper: an ellipsoidal earth model interpolated between three deformations.

    python paper_figures/plot_fig2_earth.py [--out DIR]     (writes DIR/fig2_earth.png)

The paper does not print its deformations; these follow its description (Section VII: the
size first decreases, then increases back to the original), with a spin about a tilted
axis that carries the paper's branch rule past the principal log:

- ``A_0``: the model as built (polar axis z), at the origin, scale 1;
- ``A_1``: turned by 0.55 pi about (0.3, -0.2, 1)/|.|, moved to (5, 0, 1), scale 0.45;
- ``A_2``: turned by 1.15 pi about the same axis, moved to (10, 0, 0), scale 1.

Interpolated with ``SimSpline(method="paper")`` at ``t = 0, 1/2, ..., 2``; the given
deformations are the leftmost, middle and rightmost models, marked ``A_0``, ``A_1``,
``A_2``; the frames between them are drawn lighter.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import _common as c

from simlie import SimSpline

AXIS = np.array([0.3, -0.2, 1.0]) / np.linalg.norm([0.3, -0.2, 1.0])
KEYFRAMES = np.stack(
    [
        c.similarity([0.0, 0.0, 0.0], 1.0, [0.0, 0.0, 0.0]),
        c.similarity(0.55 * np.pi * AXIS, 0.45, [5.0, 0.0, 1.0]),
        c.similarity(-0.85 * np.pi * AXIS, 1.0, [10.0, 0.0, 0.0]),
    ]
)
PER_SEGMENT = 2
VIEW = (14.0, -78.0)


def spline() -> SimSpline:
    """The paper's interpolation of the three deformations, knots at t = 0, 1, 2."""
    return SimSpline(KEYFRAMES, method="paper")


def make_figure() -> Any:
    """The figure (a pyplot figure, so that Sphinx's plot directive collects it)."""
    import matplotlib.pyplot as plt

    curve = spline()
    t = c.samples(curve.times, PER_SEGMENT)
    body = c.earth()
    meshes, keys = [], []
    for ti, pose in zip(t, curve(t), strict=True):
        key = ti in curve.times
        mesh = body if key else c.Mesh(body.vertices, c.lighten(body.colors, 0.3))
        meshes.append(mesh.moved(pose))
        if key:
            keys.append((int(ti), pose))
    lo, hi = c.bounds(meshes)
    width, height = 11.0, 3.4
    fig = plt.figure(figsize=(width, height))
    side = width / height
    ax = c.new_3d(fig, elev=VIEW[0], azim=VIEW[1], position=(0.0, 0.44 - side / 2, 1.0, side))
    ax.patch.set_alpha(0.0)
    path = curve(np.linspace(0.0, 2.0, 200))[:, :3, 3]
    ax.plot(*path.T, color="0.5", lw=1.0, zorder=0.5)
    c.draw_meshes(ax, meshes)
    for i, pose in keys:
        scale = np.cbrt(np.linalg.det(pose[:3, :3]))
        below = pose[:3, 3] - [0.0, 0.0, 0.78 * scale + 0.45]
        ax.text(*below, f"$A_{i}$ (t = {i})", ha="center", va="top", fontsize=11)
    c.frame_axes(ax, lo - [0.0, 0.0, 0.8], hi, zoom=0.95)
    return fig


def figures() -> dict[str, Any]:
    return {"fig2_earth": make_figure()}


if __name__ == "__main__":
    import matplotlib

    matplotlib.use("Agg")
    c.main(figures, __doc__)
