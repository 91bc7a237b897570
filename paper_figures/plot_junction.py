"""The paper's method against the C^2 default at a junction: body velocities through knots.

    python paper_figures/plot_junction.py [--out DIR]     (writes DIR/junction.png)

A figure the paper lacks.  Four keyframes at ``t = 0, 1, 2, 3`` (chosen here: the paper
gives none), each turned further about a slowly tilting axis (0, 0.5 pi, 1.15 pi, 1.7 pi),
moved along x and rescaled (1, 1.3, 0.8, 1.1).  At ``A_2`` the principal log is the
0.85 pi turn the other way, so the paper's rule (eq. (42)) takes the 1.15 pi log and starts
a new subsequence there: a junction.  The columns are the methods, the rows the body
angular velocity ``omega``, its derivative, the body translational velocity, the scale rate
``d lambda / dt`` and its derivative, each piece drawn up to its one-sided limit at the
knots (grey lines; the junction dashed), with the jump in the 7-vector body velocity and
acceleration measured by :func:`simlie.interpolate.diagnostics` printed at each knot.
``velocity_figure`` and ``motion_figure`` draw any methods (the docs' interpolation page
shows all three).  The figures have no titles (the docs give them captions) and are sized
for the docs' column: at most :data:`MAX_WIDTH` inches wide with no text below
:data:`MIN_FONT` points, so that their text is at least 10 px as displayed in a 736 px
column at 110 dpi (``docs/conf.py``).
"""

from __future__ import annotations

import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import _common as c

from simlie import SimSpline
from simlie.interpolate import diagnostics


def _unit(v: Sequence[float]) -> np.ndarray:
    a = np.asarray(v, dtype=np.float64)
    return a / np.linalg.norm(a)


KEYFRAMES = np.stack(
    [
        c.similarity([0.0, 0.0, 0.0], 1.0, [0.0, 0.0, 0.0]),
        c.similarity(0.5 * np.pi * _unit([0.2, 0.1, 1.0]), 1.3, [3.0, 1.0, 0.5]),
        c.similarity(1.15 * np.pi * _unit([0.4, -0.3, 1.0]), 0.8, [6.0, 0.0, 1.0]),
        c.similarity(1.7 * np.pi * _unit([0.5, -0.5, 1.0]), 1.1, [9.0, -1.0, 0.0]),
    ]
)
LABELS = {
    "principal": '"principal": principal logs',
    "paper": '"paper": Section VI',
    "c2": '"c2" (default): C² in SIM(3)',
}
# (title, slice of the body 7-vector (u, omega, lam), acceleration?)
ROWS = [
    ("body angular velocity ω", slice(3, 6), False),
    ("its derivative dω/dt", slice(3, 6), True),
    ("body translational velocity", slice(0, 3), False),
    ("scale rate dλ/dt", slice(6, 7), False),
    ("its derivative d²λ/dt²", slice(6, 7), True),
]
COMPONENT_COLORS = ["#c0392b", "#27ae60", "#2e6fbd"]
#: Widest figure (inches) and smallest text (points): 8 pt at 110 dpi in 7.5 in shown at
#: 736 px is 8 * 110 / 72 * 736 / 825 = 10.9 px.
MAX_WIDTH = 7.5
MIN_FONT = 8.0


def splines(methods: Sequence[str]) -> dict[str, SimSpline]:
    """The keyframes interpolated by each method (natural end conditions)."""
    return {m: SimSpline(KEYFRAMES, method=m) for m in methods}  # type: ignore[arg-type]


def velocity_figure(methods: Sequence[str] = ("paper", "c2")) -> Any:
    """Body velocities and accelerations of ``methods`` side by side, knots marked."""
    import matplotlib.pyplot as plt

    curves = splines(methods)
    fig, axes = plt.subplots(
        len(ROWS),
        len(methods),
        figsize=(min(MAX_WIDTH, 0.9 + 2.2 * len(methods)), 10.0),
        sharex=True,
        sharey="row",
        squeeze=False,
    )
    for col, (method, spline) in enumerate(curves.items()):
        diag = diagnostics(spline)
        pieces = c.one_sided(spline.times, 120)
        for row, (title, part, accel) in enumerate(ROWS):
            ax = axes[row, col]
            for ts in pieces:
                values = (spline.acceleration(ts) if accel else spline.velocity(ts))[:, part]
                for k in range(values.shape[1]):
                    color = COMPONENT_COLORS[k] if values.shape[1] > 1 else "0.15"
                    ax.plot(ts, values[:, k], color=color, lw=1.3)
            for i, knot in enumerate(spline.times[1:-1], start=1):
                junction = i in spline.junctions
                ax.axvline(knot, color="0.45", lw=0.9, ls="--" if junction else ":")
            if row == 0:
                ax.set_title(LABELS[method], fontsize=9)
                _annotate_jumps(ax, spline, diag)
            if col == 0:
                ax.set_ylabel(title, fontsize=MIN_FONT)
            ax.tick_params(labelsize=MIN_FONT)
            ax.grid(alpha=0.25)
    for ax in axes[-1]:
        ax.set_xlabel("t", fontsize=MIN_FONT)
        ax.set_xticks(curves[methods[0]].times)
    handles = [plt.Line2D([], [], color=col, lw=1.3) for col in COMPONENT_COLORS]
    fig.legend(
        handles,
        ["x", "y", "z"],
        loc="upper center",
        ncol=3,
        fontsize=MIN_FONT,
        title="component (body frame)",
        title_fontsize=MIN_FONT,
    )
    fig.subplots_adjust(left=0.14, right=0.98, bottom=0.05, top=0.91, hspace=0.12, wspace=0.1)
    return fig


def _annotate_jumps(ax: Any, spline: SimSpline, diag: Any) -> None:
    """The measured jumps of the body velocity and acceleration at each interior knot."""
    for i, knot in enumerate(spline.times[1:-1], start=1):
        dv, da = diag.velocity_jump[i - 1], diag.acceleration_jump[i - 1]
        jump = f"Δv {_short(dv)}\nΔa {_short(da)}"
        if i in spline.junctions:
            jump = "junction\n" + jump
        ax.annotate(
            jump,
            (knot, 1.0),
            xycoords=("data", "axes fraction"),
            xytext=(2, -2),
            textcoords="offset points",
            va="top",
            fontsize=MIN_FONT,
        )


def _short(x: float) -> str:
    """A jump in few characters: rounding-level ones by their order of magnitude."""
    return f"{x:.2g}" if x >= 1e-3 else f"{x:.0e}"


def motion_figure(
    methods: Sequence[str] = ("principal", "paper", "c2"), per_segment: int = 2
) -> Any:
    """The motion of each method: body axes (shaded arrows) at ``t = 0, 1/2, ..., 3``."""
    import matplotlib.pyplot as plt

    curves = splines(methods)
    n = len(methods)
    fig = plt.figure(figsize=(MAX_WIDTH, 2.9))
    frame = c.triad(0.8)
    all_meshes = {}
    for method, spline in curves.items():
        t = c.samples(spline.times, per_segment)
        meshes = [m.moved(p) for p in spline(t) for m in frame]
        all_meshes[method] = (meshes, spline(np.linspace(0.0, 3.0, 300))[:, :3, 3])
    lo = np.min([c.bounds(m)[0] for m, _ in all_meshes.values()], axis=0)
    hi = np.max([c.bounds(m)[1] for m, _ in all_meshes.values()], axis=0)
    for k, (method, (meshes, path)) in enumerate(all_meshes.items()):
        ax = c.new_3d(fig, elev=28.0, azim=-62.0, position=(k / n, 0.0, 1 / n, 0.9))
        ax.plot(*path.T, color="0.4", lw=1.0, zorder=0.5)
        c.draw_meshes(ax, meshes)
        for i, key in enumerate(KEYFRAMES):
            where = key[:3, 3] + [0.0, 0.0, -0.9]
            ax.text(*where, f"$A_{i}$", fontsize=9, ha="center", va="top")
        c.frame_axes(ax, lo, hi, zoom=1.4)
        ax.set_title(LABELS[method], fontsize=9, y=0.98)
    return fig


def make_figure() -> Any:
    """The figure of ``paper_figures``: the paper's method against the C² default."""
    return velocity_figure(("paper", "c2"))


def figures() -> dict[str, Any]:
    return {"junction": make_figure()}


if __name__ == "__main__":
    import matplotlib

    matplotlib.use("Agg")
    c.main(figures, __doc__)
