"""Principal logs against the paper's branch choice, on the example of eqs. (34)-(38).

    python paper_figures/plot_branch_choice.py [--out DIR]   (writes DIR/branch_choice.png)

A figure the paper describes but does not draw.  Keyframes: the rotations by 2 pi/3 and
4 pi/3 about z (eq. (34)), at ``t = 0`` and ``t = 1``.  With two keyframes the natural
cubic spline in sim(3) is the affine interpolant, so ``method="principal"`` draws eq. (36),
``exp((1 - 2t) B_1)``, which passes through the identity at ``t = 1/2``, and
``method="paper"`` draws eq. (38), through the half-turn about z.  Left and middle: an
arrow (the body x-axis) at ``t = 0, 1/8, ..., 1`` seen from above; right: the rotation
angle about z against ``t``.
"""

from __future__ import annotations

import sys
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import _common as c

from simlie import SimSpline

KEYFRAMES = np.stack([c.rotation_z(2 * np.pi / 3), c.rotation_z(4 * np.pi / 3)])
METHODS = [("principal", "principal logs, eq. (36)"), ("paper", "paper's rule, eq. (38)")]
STEPS = 8
#: Sized for the docs' column (see plot_junction.MAX_WIDTH): 9 pt shown at 736 px of
#: 9 in at 110 dpi is 10.2 px.
WIDTH = 9.0
MIN_FONT = 9.0


def z_angle(poses: np.ndarray) -> np.ndarray:
    """Unwrapped rotation angle about z of rotations about z (n, 4, 4), from 2 pi/3."""
    raw = np.unwrap(np.arctan2(poses[:, 1, 0], poses[:, 0, 0]))
    return raw - raw[0] + 2 * np.pi / 3


def _fan(ax: Any, spline: SimSpline, title: str) -> None:
    from matplotlib import colormaps

    cmap = colormaps[c.FRAME_CMAP]
    t = np.linspace(0.0, 1.0, STEPS + 1)
    offset = c.similarity([0.0, 0.0, 0.0], 1.0, [0.22, 0.0, 0.0])
    meshes = []
    for ti, pose in zip(t, spline(t), strict=True):
        color = c.KEY_COLOR if ti in (0.0, 1.0) else cmap(0.1 + 0.75 * ti)
        meshes.append(c.arrow(1.0, radius=0.045, head=0.22, color=color).moved(pose @ offset))
    ring = np.linspace(0.0, 2 * np.pi, 181)
    ax.plot(1.3 * np.cos(ring), 1.3 * np.sin(ring), 0.0 * ring, color="0.75", lw=0.8, zorder=0.4)
    for x, name in ((1.0, "identity"), (-1.0, "half-turn")):
        ax.plot([1.2 * x, 1.4 * x], [0, 0], [0, 0], color="0.2", lw=1.5)
        ax.text(1.32 * x, 0.24, 0.0, name, ha="center", va="bottom", fontsize=MIN_FONT)
    c.draw_meshes(ax, meshes)
    lo, hi = np.array([-1.9, -1.45, -0.2]), np.array([1.9, 1.45, 0.2])
    c.frame_axes(ax, lo, hi, margin=0.0, zoom=1.25)
    ax.set_title(title, fontsize=MIN_FONT, y=0.97)


def make_figure() -> Any:
    """The figure (a pyplot figure, so that Sphinx's plot directive collects it)."""
    import matplotlib.pyplot as plt

    fig = plt.figure(figsize=(WIDTH, 3.5))
    ts = np.linspace(0.0, 1.0, 201)
    curves = {}
    for k, (method, title) in enumerate(METHODS):
        spline = SimSpline(KEYFRAMES, method=method)
        ax = c.new_3d(fig, elev=90.0, azim=-90.0, position=(0.33 * k, 0.0, 0.33, 0.9))
        _fan(ax, spline, f'"{method}": {title}')
        curves[method] = z_angle(spline(ts))
    ax2 = fig.add_axes((0.725, 0.14, 0.26, 0.7))
    ax2.plot(ts, curves["principal"] / np.pi, label='"principal"')
    ax2.plot(ts, curves["paper"] / np.pi, label='"paper"')
    ax2.plot([0, 1], [2 / 3, 4 / 3 - 2], "o", color=c.KEY_COLOR, label="logs (34)")
    ax2.plot([1], [4 / 3], "s", color=c.KEY_COLOR, mfc="none", label="log (37)")
    ax2.axhline(0, color="0.6", lw=0.8)
    ax2.axhline(1, color="0.6", lw=0.8, ls="--")
    ax2.set_xlabel("t")
    ax2.set_ylabel(r"rotation angle about z  [$\pi$]")
    ax2.set_yticks([-2 / 3, 0, 2 / 3, 1, 4 / 3], ["-2/3", "0", "2/3", "1", "4/3"])
    ax2.legend(fontsize=MIN_FONT, loc="lower left")
    ax2.set_title("angle of R(t)", fontsize=MIN_FONT)
    return fig


def figures() -> dict[str, Any]:
    return {"branch_choice": make_figure()}


if __name__ == "__main__":
    import matplotlib

    matplotlib.use("Agg")
    c.main(figures, __doc__)
