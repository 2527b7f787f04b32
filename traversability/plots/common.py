"""What every figure shares: the Agg backend (selected before pyplot is imported, so that
figures draw without a display), the traversability colour map, hill shading, a heightmap
axis, and writing figures as PNG bytes, PNG files or one JSON file of titled PNGs (the
report embeds the latter)."""

from __future__ import annotations

import base64
import io
import json

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import LightSource  # noqa: E402

from .. import frames  # noqa: E402
from ..io import atomic_path  # noqa: E402

TRAVERSABILITY_CMAP = "RdYlGn"  # red: not traversable, green: traversable


def figure_bytes(fig, dpi: int = 110) -> bytes:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi, bbox_inches="tight")
    plt.close(fig)
    return buffer.getvalue()


def save_figure(fig, path, dpi: int = 110) -> None:
    data = figure_bytes(fig, dpi)
    with atomic_path(path) as tmp, open(tmp, "wb") as stream:
        stream.write(data)


def write_figures(figures: dict, path) -> None:
    """Figures {title: Figure} as a JSON list of {title, png (base64)}: one file that the
    report embeds, written atomically; each figure is closed."""
    items = [{"title": title, "png": base64.b64encode(figure_bytes(fig)).decode()} for title, fig in figures.items()]
    with atomic_path(path) as tmp, open(tmp, "w") as stream:
        json.dump(items, stream)


def shaded(heights: np.ndarray, resolution: float) -> np.ndarray:
    """Hill-shaded grey relief in [0, 1], for drawing data over terrain."""
    return LightSource(azdeg=315, altdeg=45).hillshade(heights, dx=resolution, dy=resolution, vert_exag=3)


def colour_surface(ax, x: np.ndarray, y: np.ndarray, z: np.ndarray, colours: np.ndarray) -> None:
    """``z`` over the grid (``x``, ``y``) (each (rows, cols)) on a 3-D axis, one quadrilateral
    per grid cell, each of the RGBA colour in ``colours`` (rows, cols, 4) at its first corner:
    what ``plot_surface(x, y, z, facecolors=colours, rstride=1, cstride=1, linewidth=0,
    shade=False)`` draws, and the axes scaled as it scales them. Written here because
    plot_surface converts the colour of each cell on its own (``to_rgba`` over a list of one
    array per cell): for the 7,400 cells of a 10 m map's traversability panel that took a
    second a panel, a third of the report's time. One (cells, 4) array is converted at once.
    Unlike plot_surface, which draws a cell with a non-finite corner as the polygon of its
    other corners, such a cell is left out (the maps drawn here have finite heights)."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    had_data = ax.has_data()
    corners = np.stack([x, y, z], axis=-1)
    quads = np.stack([corners[:-1, :-1], corners[:-1, 1:], corners[1:, 1:], corners[1:, :-1]], axis=2).reshape(-1, 4, 3)
    faces = np.asarray(colours, dtype=float)[:-1, :-1].reshape(-1, 4)
    drawn = np.isfinite(quads).all(axis=(1, 2))
    cells = Poly3DCollection(quads[drawn], facecolors=faces[drawn], edgecolors=faces[drawn], linewidths=0)
    ax.add_collection(cells, autolim="_datalim_only")
    ax.auto_scale_xyz(x, y, z, had_data)


def draw_heightmap(ax, heights: np.ndarray, resolution: float, title: str = "", colorbar: bool = True):
    extent = frames.map_extent(heights.shape, resolution)
    image = ax.imshow(heights * 100, cmap="terrain", extent=extent, origin="upper")
    ax.set_xlabel("x, east (m)")
    ax.set_ylabel("y, north (m)")
    if title:
        ax.set_title(title)
    if colorbar:
        plt.colorbar(image, ax=ax, label="height (cm)", shrink=0.8)
    return image


def crs_axes(ax, offset, crs_name: str) -> None:
    """Label the axes of ``ax``, drawn in world metres (:mod:`traversability.frames`), in the
    DEM's CRS: a world point (x, y) is at (x + offset[0], y + offset[1]) there (a north-up
    metric georeference only shifts the world frame). Ticks fall on round CRS values."""
    from matplotlib.ticker import FixedLocator, FuncFormatter, MaxNLocator

    for axis, limits, shift, name in (
        (ax.xaxis, ax.get_xlim(), offset[0], "easting"),
        (ax.yaxis, ax.get_ylim(), offset[1], "northing"),
    ):
        lo, hi = sorted(limits)
        ticks = MaxNLocator(5).tick_values(lo + shift, hi + shift)
        ticks = ticks[(ticks >= lo + shift) & (ticks <= hi + shift)]
        spacing = float(np.diff(ticks).min()) if len(ticks) > 1 else 1.0
        digits = max(0, -int(np.floor(np.log10(spacing)))) if spacing > 0 else 0
        axis.set_major_locator(FixedLocator(ticks - shift))
        axis.set_major_formatter(FuncFormatter(lambda v, _, s=shift, d=digits: f"{v + s:.{d}f}"))
        axis.set_label_text(f"{name} (m, {crs_name})")
    ax.set_xlim(*ax.get_xlim())
    ax.set_ylim(*ax.get_ylim())
