"""Figures of the terrain stage: a map's preview, the gallery of maps in 2-D and in 3-D."""

from __future__ import annotations

import numpy as np
from matplotlib.ticker import MaxNLocator

from .. import frames
from .common import draw_heightmap, plt, save_figure


def save_heightmap_preview(path, heights: np.ndarray, resolution: float, title: str = "") -> None:
    fig, ax = plt.subplots(figsize=(5, 4.2))
    draw_heightmap(ax, heights, resolution, title)
    save_figure(fig, path)


def map_gallery(maps: dict[str, tuple[np.ndarray, float]], ncols: int = 4):
    """All maps side by side with their height ranges."""
    names = list(maps)
    nrows = int(np.ceil(len(names) / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(3.6 * ncols, 3.3 * nrows), squeeze=False)
    for ax, name in zip(axes.flat, names):
        heights, resolution = maps[name]
        draw_heightmap(ax, heights, resolution, f"{name}: {heights.min() * 100:.0f} to {heights.max() * 100:.0f} cm")
    for ax in axes.flat[len(names) :]:
        ax.axis("off")
    fig.suptitle("The terrains the robot walked on (colour: height)")
    fig.tight_layout()
    return fig


def map_render_3d(heights, resolution, title: str, ax=None, step: int = 8):
    """A 3-D render of a map (downsampled for speed)."""
    if ax is None:
        fig = plt.figure(figsize=(5, 4))
        ax = fig.add_subplot(projection="3d")
    h = heights[::step, ::step]
    x0, x1, y0, y1 = frames.map_extent(heights.shape, resolution)
    xs = np.linspace(x0, x1, h.shape[1])
    ys = np.linspace(y1, y0, h.shape[0])
    gx, gy = np.meshgrid(xs, ys)
    ax.plot_surface(gx, gy, h, cmap="terrain", linewidth=0, rstride=1, cstride=1)
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_zlabel("z (m)")
    ax.set_title(title)
    ax.zaxis.set_major_locator(MaxNLocator(3))
    span = max(x1 - x0, y1 - y0)
    ax.set_box_aspect((1, 1, max(float(h.max() - h.min()) / span * 2, 0.05)))
    return ax


def map_gallery_3d(maps: dict[str, tuple[np.ndarray, float]], ncols: int = 4):
    names = list(maps)
    nrows = int(np.ceil(len(names) / ncols))
    fig = plt.figure(figsize=(3.6 * ncols, 3.2 * nrows))
    for k, name in enumerate(names):
        heights, resolution = maps[name]
        map_render_3d(
            heights,
            resolution,
            name,
            fig.add_subplot(nrows, ncols, k + 1, projection="3d"),
            step=max(1, heights.shape[0] // 60),
        )
    fig.suptitle("The terrains in 3-D (heights exaggerated ×2 where flat)")
    fig.tight_layout()
    return fig


def gallery_figures(maps: dict[str, tuple[np.ndarray, float]]) -> dict:
    """The report's figures of the terrains (rule gallery): {title: Figure} of every map side
    by side in 2-D and in 3-D, for :func:`~traversability.plots.write_figures`."""
    return {"map gallery": map_gallery(maps), "map gallery in 3-D": map_gallery_3d(maps)}
