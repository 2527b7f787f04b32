"""Figures of several robots side by side: the same map's traversability for each, one colour
scale (the thesis's "any robot" made visible)."""

from __future__ import annotations

from .. import frames
from .common import plt, shaded
from .travmap import free_panel


def robots_travmap_figure(heights, resolution, results: dict, title: str = ""):
    """One panel per robot (``results``: robot name -> travmap result of the same map): the
    orientation-free minimum over headings over the shaded terrain, all on the scale 0 to 1."""
    from ..travmap import free_view

    names = list(results)
    fig, axes = plt.subplots(1, len(names), figsize=(4.6 * len(names) + 1, 4.4), squeeze=False)
    extent = frames.map_extent(heights.shape, resolution)
    relief = shaded(heights, resolution)
    image = None
    for ax, name in zip(axes.flat, names):
        ax.imshow(relief, cmap="gray", extent=extent, origin="upper")
        image = free_panel(ax, free_view(results[name]), heights.shape, f"{name}: ")
    fig.colorbar(image, ax=axes, label="probability of traversing (one scale for all)", shrink=0.85)
    fig.suptitle(f"{title}: where each robot can go (green: traversable)")
    return fig
