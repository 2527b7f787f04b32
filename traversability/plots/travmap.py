"""Figures of the travmap stage: the traversability per heading over the terrain (2-D and
3-D), the least-risk path of :mod:`traversability.planning` and the per-heading figures of
``trav predict``."""

from __future__ import annotations

import math

import numpy as np
from matplotlib import patheffects
from matplotlib.ticker import MaxNLocator

from .. import frames
from .common import TRAVERSABILITY_CMAP, colour_surface, crs_axes, plt, save_figure, shaded


def save_travmap_figure(path, heights, resolution, result: dict, title: str = "") -> None:
    save_figure(travmap_figure(heights, resolution, result, title), path)


def free_panel(ax, free: dict, shape, title: str = ""):
    """Draw the orientation-free minimum over headings (``free``: ``travmap.free_view`` of a
    result on a map of ``shape`` px) on ``ax``, over what is already there, on the scale 0 to
    1; returns the image (for a colour bar)."""
    from ..planning import grid_extent

    image = ax.imshow(
        free["probability"][0],
        cmap=TRAVERSABILITY_CMAP,
        vmin=0,
        vmax=1,
        alpha=0.65,
        extent=grid_extent(free, shape),
        origin="upper",
        interpolation="nearest",
    )
    ax.set_title(f"{title}minimum over {free['headings']} headings")
    ax.set_xlabel("x, east (m)")
    ax.set_ylabel("y, north (m)")
    return image


def travmap_figure(heights, resolution, result: dict, title: str = "", crs: tuple | None = None):
    """Probability of traversing per heading, over the shaded terrain; arrows give the heading.
    ``crs``: (offset, name) to label the axes in a DEM's CRS (see :func:`crs_axes`)."""
    from ..travmap import free_view

    probability = result["probability"]
    headings = probability.shape[0]
    panels = headings + 1  # and the orientation-free minimum
    ncols = min(panels, 5)
    nrows = int(np.ceil(panels / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(3.8 * ncols + 1, 3.6 * nrows), squeeze=False)
    extent = frames.map_extent(heights.shape, resolution)
    relief = shaded(heights, resolution)
    from ..planning import grid_extent

    cells = grid_extent(result, heights.shape)  # each grid cell centred on its pose
    image = None
    free = free_view(result)
    for k, ax in enumerate(axes.flat):
        if k > headings:
            ax.axis("off")
            continue
        ax.imshow(relief, cmap="gray", extent=extent, origin="upper")
        if k == headings:
            image = free_panel(ax, free, heights.shape)
            continue
        image = ax.imshow(
            probability[k],
            cmap=TRAVERSABILITY_CMAP,
            vmin=0,
            vmax=1,
            alpha=0.65,
            extent=cells,
            origin="upper",
            interpolation="nearest",
        )
        yaw = float(result["yaws"][k])
        length = 0.25 * extent[1]  # a quarter of the half-width of the map
        ax.annotate(
            "",
            xy=(length * np.cos(yaw), length * np.sin(yaw)),
            xytext=(0, 0),
            arrowprops=dict(arrowstyle="-|>", color="black", lw=2.5, mutation_scale=20),
        )
        ax.set_title(f"heading {np.degrees(yaw):.0f}° (arrow)")
        ax.set_xlabel("x, east (m)")
        ax.set_ylabel("y, north (m)")
    if crs is not None:
        for ax in axes.flat[: headings + 1]:
            crs_axes(ax, *crs)
    fig.colorbar(image, ax=axes, label="probability of traversing", shrink=0.8)
    fig.suptitle(f"{title}: where the robot can go, per heading (green: traversable)")
    return fig


def _probability_surface(ax, heights, resolution, rows, cols, probability, step: int, aspect: float) -> None:
    """``probability`` (on the grid ``rows`` x ``cols``) as the colour of the terrain's 3-D
    surface on ``ax``: red not traversable, green traversable, grey where no patch fits; the
    box's height is ``aspect`` times its width."""
    from matplotlib import colormaps

    rows, cols, probability = rows[::step], cols[::step], probability[::step, ::step]
    z = heights[np.ix_(rows, cols)]
    x, _ = frames.pixel_to_world(0, cols, heights.shape, resolution)
    _, y = frames.pixel_to_world(rows, 0, heights.shape, resolution)
    gx, gy = np.meshgrid(x, y)
    colours = colormaps[TRAVERSABILITY_CMAP](np.nan_to_num(probability, nan=0.5))
    colours[np.isnan(probability)] = (0.75, 0.75, 0.75, 1.0)
    colour_surface(ax, gx, gy, z, colours)
    ax.set_xlabel("x, east (m)")
    ax.set_ylabel("y, north (m)")
    ax.set_zlabel("height (m)")
    ax.set_box_aspect((1, 1, aspect))
    ax.zaxis.set_major_locator(MaxNLocator(2))  # a flat box has room for few height ticks
    ax.tick_params(axis="z", labelsize=7)


def travmap_render_3d(
    heights, resolution, result: dict, title: str = "", step: int | None = None, max_headings: int = 8
):
    """The terrain as 3-D surfaces coloured by the probability (red not traversable, green
    traversable, grey where no patch fits): one per heading of ``result`` (up to
    ``max_headings``; more are left to the 2-D figure) and one for the minimum over headings."""
    from ..travmap import free_view

    probability = np.asarray(result["probability"])
    rows, cols = np.asarray(result["rows"]), np.asarray(result["cols"])
    yaws = np.asarray(result["yaws"], dtype=float)
    free = free_view(result)
    panels = (
        []
        if len(yaws) > max_headings
        else [
            (probability[k], rows, cols, f"facing {np.degrees(yaw):.0f}°{compass(yaw)}") for k, yaw in enumerate(yaws)
        ]
    )
    if not (len(panels) == 1 and free["headings"] == 1):  # the worst of one heading is that heading
        panels.append(
            (
                free["probability"][0],
                np.asarray(free["rows"]),
                np.asarray(free["cols"]),
                f"worst of {free['headings']} headings",
            )
        )
    # one height scale for every panel, from the whole map: its relief doubled, at least 5 %
    # of the width so that a flat map still shows as a surface
    span = max(heights.shape) * resolution
    relief = float(np.nanmax(heights) - np.nanmin(heights)) / span
    aspect = max(relief * 2, 0.05)
    scale = f"heights drawn ×{aspect / relief:.0f}" if relief > 0 else "a flat map"
    ncols = min(3, len(panels))
    nrows = int(np.ceil(len(panels) / ncols))
    fig = plt.figure(figsize=(5.2 * ncols, 4.4 * nrows))
    for k, (values, grid_rows, grid_cols, name) in enumerate(panels):
        ax = fig.add_subplot(nrows, ncols, k + 1, projection="3d")
        _probability_surface(
            ax, heights, resolution, grid_rows, grid_cols, values, step or max(1, len(grid_rows) // 60), aspect
        )
        ax.set_title(name)
    fig.suptitle(
        f"{title}: traversability in 3-D per heading and in the worst heading\n"
        f"red: the robot is stopped, green: it advances; {scale}"
    )
    fig.tight_layout()
    return fig


def compass(yaw: float) -> str:
    """`` (north-east)`` for a heading (radians counter-clockwise from east) on one of the eight
    compass points, else an empty string."""
    names = ["east", "north-east", "north", "north-west", "west", "south-west", "south", "south-east"]
    eighths = math.degrees(yaw) / 45
    return f" ({names[int(round(eighths)) % 8]})" if abs(eighths - round(eighths)) < 1e-6 else ""


def path_figure(
    heights: np.ndarray, resolution: float, result: dict, plan: dict, title: str = "", crs: tuple | None = None
):
    """The plan of :func:`traversability.planning.plan_path` drawn on its map: the orientation-free traversability
    (minimum over headings) over the shaded terrain, the path with start and goal markers
    (and the requested points where snapping moved them), axes in world metres.

    ``heights``: (rows, cols) m, row 0 north, the map ``result`` was computed on, at
    ``resolution`` m/px (or a preview of it, every n-th pixel at n times the resolution, when
    ``result`` holds its map's ``shape``). ``title``: the map's name, prefixed to a title that states the path's
    length and its lowest step probability (or that no path exists). ``crs``: (offset, name)
    to label the axes in a DEM's CRS (:func:`~traversability.plots.common.crs_axes`). Returns
    the Figure.
    """
    from ..planning import format_point, grid_extent
    from ..travmap import orientation_free

    heights = np.asarray(heights, dtype=float)
    fig, ax = plt.subplots(figsize=(6.8, 5.6))
    extent = frames.map_extent(heights.shape, resolution)
    ax.imshow(shaded(heights, resolution), cmap="gray", extent=extent, origin="upper")
    free = orientation_free(np.asarray(result["probability"], dtype=float))
    image = ax.imshow(
        free,
        cmap=TRAVERSABILITY_CMAP,
        vmin=0,
        vmax=1,
        alpha=0.65,
        origin="upper",
        # the grid's own map shape: ``heights`` may be a preview of a large map (trav plan)
        extent=grid_extent(result, tuple(int(n) for n in result.get("shape", heights.shape))),
        interpolation="nearest",
    )
    headings = np.asarray(result["probability"]).shape[0]
    fig.colorbar(image, ax=ax, label=f"probability of traversing, worst of {headings} headings", shrink=0.8)
    outline = [patheffects.withStroke(linewidth=4.5, foreground="white")]
    if plan["reachable"]:
        ax.plot(
            plan["xy"][:, 0],
            plan["xy"][:, 1],
            color="tab:blue",
            lw=2.2,
            path_effects=outline,
            label="least-risk path (heading-aware cost)",
        )
    cell = max(abs(extent[1] - extent[0]) / max(len(result["cols"]), 1), 1e-12)
    for name, marker, key in (("start", "o", "start"), ("goal", "*", "goal")):
        snapped, requested = plan.get(key), plan[f"requested_{key}"]
        if snapped is not None:
            ax.plot(
                *snapped,
                marker=marker,
                color="white",
                mec="black",
                ms=11 if marker == "*" else 8,
                ls="none",
                label=name,
            )
        # show where the point was asked for when snapping moved it by more than half a cell
        if snapped is None or np.hypot(*(np.asarray(snapped) - requested)) > cell / 2:
            ax.plot(*requested, marker="x", color="black", ms=7, ls="none", label=f"{name} as requested")
            if snapped is not None:
                ax.plot([requested[0], snapped[0]], [requested[1], snapped[1]], color="black", lw=0.8, ls=":")
    # the map, widened to show a requested point that lies off it
    asked = np.array([plan["requested_start"], plan["requested_goal"]], dtype=float)
    margin = 2 * cell
    ax.set_xlim(min(extent[0], asked[:, 0].min() - margin), max(extent[1], asked[:, 0].max() + margin))
    ax.set_ylim(min(extent[2], asked[:, 1].min() - margin), max(extent[3], asked[:, 1].max() + margin))
    ax.set_xlabel("x, east (m)")
    ax.set_ylabel("y, north (m)")
    ax.legend(loc="best", fontsize=8, framealpha=0.85)
    a, b = plan.get("start"), plan.get("goal")
    a = a if a is not None else plan["requested_start"]
    b = b if b is not None else plan["requested_goal"]
    if plan["reachable"]:
        lowest = plan["lowest_probability"]
        lowest_text = f"lowest step probability {lowest:.2f}" if np.isfinite(lowest) else "no step needed"
        sentence = f"Least-risk path from {format_point(a)} to {format_point(b)}\n{plan['length']:.1f} m, {lowest_text}"
    else:
        sentence = (
            f"No path from {format_point(a)} to {format_point(b)}\nwith every step's probability of traversing "
            f"≥ {plan['min_probability']:g}"
        )
    ax.set_title(f"{title}: {sentence}" if title else sentence, fontsize=10)
    if crs is not None:
        crs_axes(ax, *crs)
    return fig


def heading_figure(
    heights: np.ndarray,
    resolution: float,
    probability: np.ndarray,
    title: str,
    yaw: float | None = None,
    crs: tuple | None = None,
    relief: np.ndarray | None = None,
):
    """Probability (rows, cols; NaN uncoloured) over the hill-shaded terrain, axes in metres
    east and north of the map centre, or in a DEM's CRS with ``crs`` = (offset, name) (see
    :func:`~traversability.plots.common.crs_axes`); an arrow shows the heading ``yaw``
    (radians) if given. ``relief``: ``shaded(heights, resolution)`` when the caller has it
    (one per map, not one per figure)."""
    fig, ax = plt.subplots(figsize=(6.4, 5.4))
    extent = frames.map_extent(heights.shape, resolution)
    relief = shaded(heights, resolution) if relief is None else relief
    ax.imshow(relief, cmap="gray", extent=extent, origin="upper")
    image = ax.imshow(
        probability,
        cmap=TRAVERSABILITY_CMAP,
        vmin=0,
        vmax=1,
        alpha=0.7,
        extent=extent,
        origin="upper",
        interpolation="nearest",
    )
    if yaw is not None:
        west, east, south, north = extent
        length = 0.1 * min(east - west, north - south)
        start = (west + 0.08 * (east - west), north - 0.08 * (north - south) - length)
        tip = (start[0] + length * np.cos(yaw), start[1] + length * np.sin(yaw))
        ax.annotate("", xy=tip, xytext=start, arrowprops=dict(arrowstyle="-|>", color="black", lw=2))
    ax.set_xlabel("x, east (m)")
    ax.set_ylabel("y, north (m)")
    ax.set_title(title, fontsize=10)
    fig.colorbar(image, ax=ax, shrink=0.85, label="probability of traversing (red: no, green: yes)")
    fig.text(
        0.01, 0.01, "uncoloured: no patch fits inside the map there, or it touches a hole", fontsize=8, color="dimgrey"
    )
    if crs is not None:
        crs_axes(ax, *crs)
    return fig
