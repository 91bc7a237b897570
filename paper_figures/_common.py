"""Shared pieces of the figure scripts: keyframes, meshes, shading, 3-D axes, saving.

Surfaces are quad meshes drawn as one :class:`~mpl_toolkits.mplot3d.art3d.Poly3DCollection`
per axes, so that the faces of all objects in a picture are depth-sorted together (separate
``plot_surface`` calls are sorted object by object and overlap wrongly).  Each face is
shaded by hand (ambient + Lambert + Blinn-Phong highlight) with a light placed above and
to the left of the viewer of that axes, which is why a mesh is shaded per view.
"""

from __future__ import annotations

import argparse
import itertools
import sys
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

ROOT = Path(__file__).resolve().parents[1]
if str(ROOT / "src") not in sys.path:  # a source checkout without `pip install -e .`
    sys.path.append(str(ROOT / "src"))

import simlie  # noqa: E402

DEFAULT_OUT = Path(__file__).resolve().parent / "output"
DPI = 110
#: PNG metadata without the matplotlib version, so that the bytes depend on the picture only.
PNG_METADATA: dict[str, Any] = {"Software": None}
KEY_COLOR = "#c0392b"
FRAME_CMAP = "viridis"

Array = np.ndarray


# --- keyframes -------------------------------------------------------------------------


def similarity(rotvec: Sequence[float], scale: float, translation: Sequence[float]) -> Array:
    """The 4x4 matrix ``[[scale R, translation], [0, 1]]``, ``R = exp(hat3(rotvec))``."""
    xi = np.array([0.0, 0.0, 0.0, *rotvec, np.log(scale)])
    out: Array = simlie.exp(simlie.hat(xi))
    out[:3, 3] = translation
    return out


def rotation_z(angle: float) -> Array:
    """The similarity of a rotation by ``angle`` about the z-axis (no scale, no shift)."""
    return similarity([0.0, 0.0, angle], 1.0, [0.0, 0.0, 0.0])


def samples(times: Array, per_segment: int) -> Array:
    """``per_segment`` equal steps in each knot interval, keyframe times included."""
    parts = [np.linspace(a, b, per_segment + 1)[:-1] for a, b in itertools.pairwise(times)]
    return np.concatenate([*parts, times[-1:]])


def one_sided(times: Array, count: int) -> list[Array]:
    """Per knot interval, ``count`` times from its start to just before its end.

    The spline evaluates the right piece at a knot; ``nextafter`` gives the left limit.
    """
    return [np.linspace(a, np.nextafter(b, -np.inf), count) for a, b in itertools.pairwise(times)]


# --- meshes ----------------------------------------------------------------------------


@dataclass
class Mesh:
    """A closed quad mesh: ``vertices`` (nv+1, nu+1, 3) with wrap-around rows/columns,
    ``colors`` (nv, nu, 3) the base RGB of each face."""

    vertices: Array
    colors: Array

    def moved(self, a: Array) -> Mesh:
        """The mesh mapped by the similarity ``a`` (4, 4)."""
        v = self.vertices @ a[:3, :3].T + a[:3, 3]
        return Mesh(v, self.colors)

    def faces(self) -> Array:
        """The quads, shape (nv*nu, 4, 3)."""
        v = self.vertices
        quad = np.stack([v[:-1, :-1], v[:-1, 1:], v[1:, 1:], v[1:, :-1]], axis=2)
        return quad.reshape(-1, 4, 3)


def _grid(nu: int, nv: int) -> tuple[Array, Array]:
    u = np.linspace(0.0, 2 * np.pi, nu + 1)
    v = np.linspace(0.0, 2 * np.pi, nv + 1)
    return np.meshgrid(u, v)  # shapes (nv+1, nu+1)


def _face_values(a: Array) -> Array:
    return (a[:-1, :-1] + a[1:, 1:]) / 2


def torus(major: float = 1.0, minor: float = 0.4, nu: int = 40, nv: int = 18) -> Mesh:
    """A white torus about the body z-axis, with eight light and dark bands round the ring.

    The bands make a rotation about the symmetry axis visible; :func:`tint` colours it.
    """
    u, v = _grid(nu, nv)
    ring = major + minor * np.cos(v)
    verts = np.stack([ring * np.cos(u), ring * np.sin(u), minor * np.sin(v)], axis=-1)
    band = np.floor(_face_values(u) / (2 * np.pi) * 8) % 2
    level = 1.0 - 0.22 * band
    return Mesh(verts, np.repeat(level[..., None], 3, axis=-1))


def _earth_land(lon: Array, lat: Array) -> Array:
    """A smooth deterministic field whose positive part is drawn as land (stylised
    continents: no map data is shipped)."""
    return (
        0.9 * np.cos(lat) * np.cos(lon - 0.4)
        + 0.6 * np.sin(2 * lat + 0.5) * np.cos(2 * lon + 1.0)
        + 0.45 * np.cos(3 * lon - 0.8) * np.cos(lat) ** 2
        + 0.3 * np.sin(5 * lon + 3 * lat)
        - 0.35
    )


def earth(a: float = 1.0, c: float = 0.78, nu: int = 64, nv: int = 32) -> Mesh:
    """An ellipsoidal earth model: equatorial radius ``a``, polar radius ``c`` (body z).

    The flattening is exaggerated so that the ellipsoid's orientation reads in a picture;
    oceans, stylised continents and polar caps make its rotation visible.
    """
    lon = np.linspace(-np.pi, np.pi, nu + 1)
    lat = np.linspace(-np.pi / 2, np.pi / 2, nv + 1)
    lon_g, lat_g = np.meshgrid(lon, lat)
    verts = np.stack(
        [a * np.cos(lat_g) * np.cos(lon_g), a * np.cos(lat_g) * np.sin(lon_g), c * np.sin(lat_g)],
        axis=-1,
    )
    flon, flat = _face_values(lon_g), _face_values(lat_g)
    land = _earth_land(flon, flat)
    ocean = np.array([0.15, 0.36, 0.66])
    green = np.array([0.30, 0.56, 0.24])
    desert = np.array([0.74, 0.64, 0.40])
    dry = np.clip((np.abs(flat) < 0.55) * (land - 0.25) * 3, 0, 1)[..., None]
    colors = np.where((land > 0)[..., None], green * (1 - dry) + desert * dry, ocean)
    colors = np.where((np.abs(flat) > 1.2)[..., None], np.array([0.95, 0.96, 0.98]), colors)
    return Mesh(verts, colors)


def arrow(
    length: float = 1.0, radius: float = 0.06, head: float = 0.28, color: str = "#c0392b"
) -> Mesh:
    """A shaded arrow along body x from the origin: a cylinder and a cone, closed."""
    from matplotlib.colors import to_rgb

    nu = 16
    u = np.linspace(0.0, 2 * np.pi, nu + 1)
    shaft = length - head
    # Profile (x, r) from the tail centre round to the tip.
    prof_x = np.array([0.0, 0.0, shaft, shaft, length])
    prof_r = np.array([0.0, radius, radius, 2.4 * radius, 0.0])
    x = np.repeat(prof_x[:, None], nu + 1, axis=1)
    r = prof_r[:, None]
    verts = np.stack([x, r * np.cos(u), r * np.sin(u)], axis=-1)
    colors = np.broadcast_to(np.array(to_rgb(color)), (len(prof_x) - 1, nu, 3)).copy()
    return Mesh(verts, colors)


def triad(length: float = 1.0) -> list[Mesh]:
    """Body axes as three shaded arrows (x red, y green, z blue)."""
    turn_y = rotation_z(np.pi / 2)
    turn_z = similarity([0.0, -np.pi / 2, 0.0], 1.0, [0.0, 0.0, 0.0])
    return [
        arrow(length, color="#c0392b"),
        arrow(length, color="#27ae60").moved(turn_y),
        arrow(length, color="#2e6fbd").moved(turn_z),
    ]


# --- shading and drawing ---------------------------------------------------------------


def view_vectors(elev: float, azim: float) -> tuple[Array, Array]:
    """Unit vectors towards the viewer and towards the light (above left of the viewer)."""
    e, a = np.radians(elev), np.radians(azim)
    eye = np.array([np.cos(e) * np.cos(a), np.cos(e) * np.sin(a), np.sin(e)])
    up = np.array([-np.sin(e) * np.cos(a), -np.sin(e) * np.sin(a), np.cos(e)])
    left = np.cross(up, eye)
    light = eye + 0.7 * up - 0.6 * left
    return eye, light / np.linalg.norm(light)


def shade(faces: Array, colors: Array, elev: float, azim: float) -> Array:
    """RGB (n, 3) of faces (n, 4, 3) with base colours (n, 3) for the view (elev, azim)."""
    n = np.cross(faces[:, 2] - faces[:, 0], faces[:, 3] - faces[:, 1])
    norm = np.linalg.norm(n, axis=-1, keepdims=True)
    n = np.divide(n, norm, out=np.zeros_like(n), where=norm > 0)
    eye, light = view_vectors(elev, azim)
    diffuse = np.clip(n @ light, 0.0, None)
    half = (light + eye) / np.linalg.norm(light + eye)
    spec = np.clip(n @ half, 0.0, None) ** 24
    rgb = colors * (0.32 + 0.68 * diffuse)[:, None] + 0.28 * spec[:, None]
    return np.clip(rgb, 0.0, 1.0)


def draw_meshes(ax: Any, meshes: Sequence[Mesh], alpha: float = 1.0) -> None:
    """Draw the meshes in ``ax`` (a 3-D axes) as one depth-sorted, shaded collection."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    faces = np.concatenate([m.faces() for m in meshes])
    base = np.concatenate([m.colors.reshape(-1, 3) for m in meshes])
    rgb = shade(faces, base, ax.elev, ax.azim)
    rgba = np.concatenate([rgb, np.full((len(rgb), 1), alpha)], axis=1)
    coll = Poly3DCollection(faces, facecolors=rgba, edgecolors=rgba, linewidths=0.25)
    ax.add_collection3d(coll)


def bounds(meshes: Sequence[Mesh]) -> tuple[Array, Array]:
    """Lower and upper corners of the vertices of ``meshes``."""
    pts = np.concatenate([m.vertices.reshape(-1, 3) for m in meshes])
    return pts.min(axis=0), pts.max(axis=0)


def frame_axes(
    ax: Any, lo: Array, hi: Array, margin: float = 0.04, zoom: float = 1.0, axis: bool = False
) -> None:
    """Equal aspect on the box [lo, hi] (grown by ``margin`` of its size), axes hidden."""
    pad = margin * float(np.max(hi - lo))
    lo, hi = lo - pad, hi + pad
    ax.set_xlim(lo[0], hi[0])
    ax.set_ylim(lo[1], hi[1])
    ax.set_zlim(lo[2], hi[2])
    ax.set_box_aspect(tuple(hi - lo), zoom=zoom)
    if not axis:
        ax.set_axis_off()


def new_3d(
    fig: Figure, *args: Any, elev: float, azim: float, position: Any = None, **kw: Any
) -> Any:
    """A 3-D subplot with the given view, artists drawn in the order they are added."""
    if position is None:
        ax = fig.add_subplot(*args, projection="3d", **kw)
    else:
        ax = fig.add_axes(position, projection="3d", **kw)
    ax.view_init(elev=elev, azim=azim)
    ax.computed_zorder = False
    return ax


def lighten(rgb: Array, amount: float) -> Array:
    """Mix ``rgb`` with white (``amount`` in [0, 1])."""
    return rgb + (1.0 - rgb) * amount


def tint(mesh: Mesh, rgb: Any) -> Mesh:
    """The mesh with its face colours multiplied by ``rgb`` (a colour name or triple)."""
    from matplotlib.colors import to_rgb

    return Mesh(mesh.vertices, mesh.colors * np.array(to_rgb(rgb)))


# --- running as a script ---------------------------------------------------------------


def save(fig: Figure, path: Path) -> Path:
    """Write ``fig`` as a reproducible PNG (no version stamp in the metadata)."""
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=DPI, metadata=PNG_METADATA)
    return path


def main(figures: Callable[[], dict[str, Figure]], doc: str | None) -> None:
    """Command line of a figure script: ``python plot_x.py [--out DIR]``."""
    parser = argparse.ArgumentParser(description=(doc or "").strip().splitlines()[0])
    parser.add_argument(
        "--out", type=Path, default=DEFAULT_OUT, help=f"output directory (default {DEFAULT_OUT})"
    )
    args = parser.parse_args()
    for name, fig in figures().items():
        print(save(fig, args.out / f"{name}.png"))
