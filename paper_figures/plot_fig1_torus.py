"""Fig. 1 of the paper: a torus interpolated between deformations, seen from three angles.

    python paper_figures/plot_fig1_torus.py [--out DIR]     (writes DIR/fig1_torus.png)

The paper does not print its keyframes.  Its caption says three deformations and its text
two; three are used here, each a rotation, a translation and a uniform scaling:

- ``A_0``: the torus as modelled (axis z), at the origin, scale 1;
- ``A_1``: turned by 0.6 pi about (1, 0, 1)/sqrt(2), moved to (9, 3, 2), scale 1.4;
- ``A_2``: turned by 1.3 pi about the same axis, moved to (21, 0, -1), scale 0.8.

The principal log of ``A_2``'s rotation is the 0.7 pi turn the other way; the paper's
branch rule (Section VI, eq. (42)) picks the 1.3 pi log, nearer to ``A_1``'s, so the torus
keeps turning the same way.  Interpolated with ``SimSpline(method="paper")`` at
``t = 0, 1/4, ..., 2``; the keyframes are drawn in red, the frames between them in colours
graded by ``t`` (the colour bar at the top), the path of the centre as a grey line.  The
figure has no title: the docs give it a caption (``docs/figures.rst``).
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import _common as c

from simlie import SimSpline

AXIS = np.array([1.0, 0.0, 1.0]) / np.sqrt(2)
KEYFRAMES = np.stack(
    [
        c.similarity([0.0, 0.0, 0.0], 1.0, [0.0, 0.0, 0.0]),
        c.similarity(0.6 * np.pi * AXIS, 1.4, [9.0, 3.0, 2.0]),
        c.similarity(-0.7 * np.pi * AXIS, 0.8, [21.0, 0.0, -1.0]),
    ]
)
PER_SEGMENT = 4
VIEWS = [(10.0, -90.0, "front", 0.82), (30.0, -60.0, "oblique", 0.82), (90.0, -90.0, "top", 0.82)]


#: The part of the frame colour map used for t in [0, t_end]: its ends are too light or too
#: dark to read on a shaded surface.
CMAP_RANGE = (0.1, 0.85)


def time_colormap() -> Any:
    """The colours of the frames, t = 0 .. t_end mapped onto :data:`CMAP_RANGE`."""
    from matplotlib import colormaps
    from matplotlib.colors import ListedColormap

    return ListedColormap(colormaps[c.FRAME_CMAP](np.linspace(*CMAP_RANGE, 256)))


def frames() -> tuple[np.ndarray, list[c.Mesh]]:
    """The centre path (200, 3) and the coloured torus meshes along the interpolation."""
    spline = SimSpline(KEYFRAMES, method="paper")
    t = c.samples(spline.times, PER_SEGMENT)
    body = c.torus()
    cmap = time_colormap()
    meshes = []
    for ti, pose in zip(t, spline(t), strict=True):
        key = ti in spline.times
        color = c.KEY_COLOR if key else cmap(ti / t[-1])
        meshes.append(c.tint(body, color).moved(pose))
    path = spline(np.linspace(spline.times[0], spline.times[-1], 200))[:, :3, 3]
    return path, meshes


def make_figure() -> Any:
    """The figure (a pyplot figure, so that Sphinx's plot directive collects it)."""
    import matplotlib.pyplot as plt

    path, meshes = frames()
    lo, hi = c.bounds(meshes)
    width, heights = 10.0, [2.3, 3.1, 3.2]  # inches: the strip each view needs
    fig = plt.figure(figsize=(width, sum(heights) + 0.9))
    top = sum(heights)
    for (elev, azim, name, zoom), h in zip(VIEWS, heights, strict=True):
        # mplot3d draws in a square: a full-width square centred on the strip, transparent.
        centre = (top - h / 2) / fig.get_figheight()
        side = width / fig.get_figheight()
        ax = c.new_3d(fig, elev=elev, azim=azim, position=(0.0, centre - side / 2, 1.0, side))
        ax.patch.set_alpha(0.0)
        ax.plot(*path.T, color="0.45", lw=1.0, zorder=0.5)
        c.draw_meshes(ax, meshes)
        c.frame_axes(ax, lo, hi, zoom=zoom)
        fig.text(0.01, (top - 0.1) / fig.get_figheight(), f"{name} view", fontsize=10, va="top")
        top -= h
    _time_colorbar(fig, float(KEYFRAMES.shape[0] - 1))
    return fig


def _time_colorbar(fig: Any, t_end: float) -> None:
    """The legend of the frame colours: a horizontal colour bar for t across the top."""
    from matplotlib.cm import ScalarMappable
    from matplotlib.colors import Normalize

    height = 0.16 / fig.get_figheight()  # inches, as a fraction of the figure
    cax = fig.add_axes((0.3, 1.0 - 0.32 / fig.get_figheight() - height, 0.4, height))
    bar = fig.colorbar(
        ScalarMappable(Normalize(0.0, t_end), time_colormap()), cax=cax, orientation="horizontal"
    )
    ticks = np.arange(0.0, t_end + 0.5 / PER_SEGMENT, 1.0 / PER_SEGMENT)
    bar.set_ticks(ticks, labels=[f"{x:g}" for x in ticks])
    bar.ax.tick_params(labelsize=10)
    label = "time t of the interpolated frames (keyframes at t = 0, 1, 2 in red)"
    cax.set_title(label, fontsize=10)


def figures() -> dict[str, Any]:
    return {"fig1_torus": make_figure()}


if __name__ == "__main__":
    import matplotlib

    matplotlib.use("Agg")
    c.main(figures, __doc__)
