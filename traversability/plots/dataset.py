"""Figures of the dataset stages: spawns, a run with its patches, patches in 2-D and 3-D and
ordered by advancement, the advancement per map."""

from __future__ import annotations

import numpy as np

from .. import frames
from .common import draw_heightmap, plt, shaded


def spawns_figure(heights, resolution, spawns, title: str):
    """Chosen spawn poses over a map (the thesis's Figure 4.12), arrows give the yaw."""
    fig, ax = plt.subplots(figsize=(5.5, 4.8))
    draw_heightmap(ax, heights, resolution, title)
    ax.quiver(
        spawns["x"], spawns["y"], np.cos(spawns["yaw"]), np.sin(spawns["yaw"]), color="red", scale=25, width=0.006
    )
    ax.plot(spawns["x"], spawns["y"], "o", color="red", ms=4)
    return fig


def patch_outline(ax, geometry, x, y, yaw, color, lw=0.8):
    """Draw a patch's border on a map axis (world metres)."""
    from ..patches import patch_to_world

    m = patch_to_world(geometry, x, y, yaw)
    size = geometry.size
    corners = np.array(
        [[-0.5, -0.5, 1], [size - 0.5, -0.5, 1], [size - 0.5, size - 0.5, 1], [-0.5, size - 0.5, 1], [-0.5, -0.5, 1]]
    )
    xy = corners @ m.T
    ax.plot(xy[:, 0], xy[:, 1], color=color, lw=lw)


def trajectory_figure(heights, resolution, run_table, geometry, every: int = 25, title: str = ""):
    """One run on its map with the patches along it outlined, green traversable / red not
    (the thesis's Figure 3.3). ``run_table`` has x, y, yaw and label, ordered by time."""
    fig, ax = plt.subplots(figsize=(6.5, 5.5))
    extent = frames.map_extent(heights.shape, resolution)
    ax.imshow(shaded(heights, resolution), cmap="gray", extent=extent, origin="upper")
    ax.plot(run_table["x"], run_table["y"], color="tab:blue", lw=1.5, label="pose sensor path")
    for row in run_table.iloc[::every].itertuples():
        patch_outline(ax, geometry, row.x, row.y, row.yaw, "tab:green" if row.label else "tab:red")
    ax.plot(run_table["x"].iloc[0], run_table["y"].iloc[0], "wo", mec="k", ms=8, label="start")
    pad = 1.0
    ax.set_xlim(run_table["x"].min() - pad, run_table["x"].max() + pad)
    ax.set_ylim(run_table["y"].min() - pad, run_table["y"].max() + pad)
    ax.set_xlabel("x, east (m)")
    ax.set_ylabel("y, north (m)")
    ax.set_title(title or "A run with its patches: green traversable, red not")
    ax.legend(loc="upper right", fontsize=8)
    return fig


def patch_2d_3d(patch: np.ndarray, geometry, advancement: float):
    """One patch as an image and as a surface (the thesis's Figure 4.14)."""
    fig = plt.figure(figsize=(10, 4))
    ax = fig.add_subplot(1, 2, 1)
    size_cm = geometry.size * geometry.resolution * 100
    forward0 = -geometry.behind * 100
    extent = (forward0, forward0 + size_cm, -size_cm / 2, size_cm / 2)
    image = ax.imshow(patch * 100, cmap="terrain", extent=extent, origin="upper")
    ax.axvline(0, color="k", ls="--", lw=1)
    ax.set_xlabel("forward of the pose sensor (cm)")
    ax.set_ylabel("left (cm)")
    ax.set_title(f"Patch in 2-D: advancement {advancement * 100:.0f} cm")
    plt.colorbar(image, ax=ax, label="height relative to the robot (cm)")
    ax3 = fig.add_subplot(1, 2, 2, projection="3d")
    forward = forward0 + (np.arange(geometry.size) + 0.5) * geometry.resolution * 100
    left = size_cm / 2 - (np.arange(geometry.size) + 0.5) * geometry.resolution * 100
    fx, ly = np.meshgrid(forward, left)
    ax3.plot_surface(fx, ly, patch * 100, cmap="terrain", rstride=2, cstride=2, linewidth=0)
    ax3.set_xlabel("forward (cm)")
    ax3.set_ylabel("left (cm)")
    ax3.set_zlabel("height (cm)")
    ax3.set_title("The same patch in 3-D")
    return fig


def patches_by_advancement(patches: np.ndarray, advancement: np.ndarray, threshold: float, columns: int = 10):
    """Patches ordered by advancement, lowest first (the thesis's Figure 4.17): obstacles
    close ahead at the start, smooth ground at the end."""
    order = np.argsort(advancement)
    rows = int(np.ceil(len(order) / columns))
    fig, axes = plt.subplots(rows, columns, figsize=(1.5 * columns, 1.65 * rows), squeeze=False)
    span = max(float(np.abs(patches).max()), 0.05) * 100
    for ax, k in zip(axes.flat, order):
        ax.imshow(patches[k] * 100, cmap="terrain", vmin=-span, vmax=span)
        ax.set_title(
            f"{advancement[k] * 100:.0f} cm", fontsize=8, color="tab:green" if advancement[k] > threshold else "tab:red"
        )
        ax.set_xticks([])
        ax.set_yticks([])
    for ax in axes.flat[len(order) :]:
        ax.axis("off")
    fig.suptitle(f"Patches by advancement in Δt (robot on the left, heading right; ±{span:.0f} cm colour range)")
    fig.tight_layout()
    return fig


def advancement_per_map(table, threshold: float):
    """Mean advancement per map in ascending order (the thesis's Figure 4.15)."""
    means = table.groupby("map")["advancement"].mean().sort_values()
    fig, ax = plt.subplots(figsize=(max(5, 0.6 * len(means) + 2), 3.6))
    colors = ["tab:green" if v > threshold else "tab:red" for v in means]
    ax.bar(means.index, means.to_numpy() * 100, color=colors)
    ax.axhline(threshold * 100, color="black", ls="--", lw=1, label=f"threshold {threshold * 100:.0f} cm")
    ax.set_ylabel("mean advancement in Δt (cm)")
    ax.set_xlabel("map")
    ax.set_title("Harder maps give less advancement")
    ax.legend()
    plt.setp(ax.get_xticklabels(), rotation=30, ha="right")
    fig.tight_layout()
    return fig
