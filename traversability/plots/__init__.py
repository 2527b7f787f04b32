"""Figures of the study. Axes carry units; titles say what the reader should see."""

from __future__ import annotations

import io
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import LightSource  # noqa: E402
from matplotlib.ticker import MaxNLocator  # noqa: E402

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


def shaded(heights: np.ndarray, resolution: float) -> np.ndarray:
    """Hill-shaded grey relief in [0, 1], for drawing data over terrain."""
    return LightSource(azdeg=315, altdeg=45).hillshade(heights, dx=resolution, dy=resolution, vert_exag=3)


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
    for ax in axes.flat[len(names):]:
        ax.axis("off")
    fig.suptitle("The terrains the robot walked on (colour: height)")
    fig.tight_layout()
    return fig


def training_curves(history):
    fig, (left, right) = plt.subplots(1, 2, figsize=(10, 3.6))
    left.plot(history["epoch"], history["train_loss"], marker="o")
    left.set_xlabel("epoch")
    left.set_ylabel("training loss (cross-entropy)")
    left.set_title("Training loss falls as the model learns")
    right.plot(history["epoch"], history["val_roc_auc"], marker="o", label="ROC AUC")
    right.plot(history["epoch"], history["val_accuracy"], marker="s", label="accuracy")
    if history["val_roc_auc"].notna().any():
        best = history["val_roc_auc"].idxmax()
        right.axvline(history["epoch"][best], color="grey", ls="--", lw=1, label="kept checkpoint")
    right.set_xlabel("epoch")
    right.set_ylabel("validation score")
    right.set_title("Validation scores; the best ROC AUC is kept")
    right.legend()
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


def save_travmap_figure(path, heights, resolution, result: dict, title: str = "") -> None:
    save_figure(travmap_figure(heights, resolution, result, title), path)


def travmap_figure(heights, resolution, result: dict, title: str = ""):
    """Probability of traversing per heading, over the shaded terrain; arrows give the heading."""
    from ..travmap import free_view
    probability = result["probability"]
    headings = probability.shape[0]
    panels = headings + 1                       # and the orientation-free minimum
    ncols = min(panels, 5)
    nrows = int(np.ceil(panels / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(3.8 * ncols + 1, 3.6 * nrows), squeeze=False)
    extent = frames.map_extent(heights.shape, resolution)
    relief = shaded(heights, resolution)
    from ..planning import grid_extent

    cells = grid_extent(result, heights.shape)   # each grid cell centred on its pose
    image = None
    free = free_view(result)
    for k, ax in enumerate(axes.flat):
        if k > headings:
            ax.axis("off")
            continue
        ax.imshow(relief, cmap="gray", extent=extent, origin="upper")
        if k == headings:
            image = ax.imshow(free["probability"][0], cmap=TRAVERSABILITY_CMAP, vmin=0, vmax=1, alpha=0.65,
                              extent=grid_extent(free, heights.shape), origin="upper", interpolation="nearest")
            ax.set_title(f"minimum over {free['headings']} headings")
            ax.set_xlabel("x, east (m)")
            ax.set_ylabel("y, north (m)")
            continue
        image = ax.imshow(probability[k], cmap=TRAVERSABILITY_CMAP, vmin=0, vmax=1, alpha=0.65,
                          extent=cells,
                          origin="upper", interpolation="nearest")
        yaw = float(result["yaws"][k])
        length = 0.25 * extent[1]       # a quarter of the half-width of the map
        ax.annotate("", xy=(length * np.cos(yaw), length * np.sin(yaw)), xytext=(0, 0),
                    arrowprops=dict(arrowstyle="-|>", color="black", lw=2.5, mutation_scale=20))
        ax.set_title(f"heading {np.degrees(yaw):.0f}° (arrow)")
        ax.set_xlabel("x, east (m)")
        ax.set_ylabel("y, north (m)")
    fig.colorbar(image, ax=axes, label="probability of traversing", shrink=0.8)
    fig.suptitle(f"{title}: where the robot can go, per heading (green: traversable)")
    return fig


def roc_curves(curves: dict):
    """ROC curve per split: {name: (fpr, tpr, auc)}."""
    fig, ax = plt.subplots(figsize=(4.8, 4.4))
    for name, (fpr, tpr, auc) in curves.items():
        ax.plot(fpr, tpr, label=f"{name} (AUC {auc:.3f})")
    ax.plot([0, 1], [0, 1], color="grey", ls=":", lw=1, label="chance")
    ax.set_xlabel("false positive rate")
    ax.set_ylabel("true positive rate")
    ax.set_title("ROC: the higher the curve, the better")
    ax.legend(loc="lower right")
    return fig


def regression_scatter(sets: dict, threshold: float, title: str, points: int = 4000):
    """Predicted against real advancement per set (thesis Figure 5.1): {name: (real, predicted)}
    in metres. At most ``points`` per set are drawn, a fixed sample, so that a large set stays
    legible; the threshold splits each panel into agreeing and wrongly labelled quadrants."""
    fig, axes = plt.subplots(1, len(sets), figsize=(4.2 * len(sets), 4.2), squeeze=False)
    rng = np.random.default_rng(0)
    for ax, (name, (real, predicted)) in zip(axes[0], sets.items()):
        real, predicted = np.asarray(real, dtype=float), np.asarray(predicted, dtype=float)
        keep = rng.permutation(len(real))[:points]
        ax.scatter(real[keep], predicted[keep], s=3, alpha=0.3, color="tab:blue", linewidths=0)
        lo = min(float(np.nanmin(real)), float(np.nanmin(predicted)), 0.0) if len(real) else 0.0
        hi = max(float(np.nanmax(real)), float(np.nanmax(predicted)), threshold) if len(real) else 1.0
        ax.plot([lo, hi], [lo, hi], color="grey", ls=":", lw=1, label="exact")
        ax.axvline(threshold, color="tab:red", ls="--", lw=1, label=f"threshold {threshold * 100:.0f} cm")
        ax.axhline(threshold, color="tab:red", ls="--", lw=1)
        mse = float(np.mean((predicted - real) ** 2)) if len(real) else float("nan")
        ax.set_title(f"{name}: MSE {mse * 1e4:.0f} cm², {len(real)} patches")
        ax.set_xlabel("real advancement in Δt (m)")
        ax.set_ylabel("predicted advancement (m)")
        ax.legend(loc="upper left", fontsize=8)
    fig.suptitle(f"{title}: on the diagonal = exact; top-left and bottom-right of the red lines = wrong label")
    fig.tight_layout()
    return fig


def reliability_diagram(reliabilities: dict):
    """Observed traversable share against predicted probability per bin, per split:
    {name: reliability dict from metrics.reliability}. On the diagonal = calibrated."""
    fig, ax = plt.subplots(figsize=(4.8, 4.4))
    for name, r in reliabilities.items():
        count = np.asarray(r["count"])
        used = count > 0
        ax.plot(np.asarray(r["predicted"])[used], np.asarray(r["observed"])[used], marker="o",
                label=f"{name} (ECE {r['ece']:.3f})")
    ax.plot([0, 1], [0, 1], color="grey", ls=":", lw=1, label="perfectly calibrated")
    ax.set_xlabel("predicted probability of traversing")
    ax.set_ylabel("observed share traversable")
    ax.set_title("Reliability: close to the diagonal = trustworthy probabilities")
    ax.legend(loc="upper left", fontsize=8)
    return fig


def patch_outline(ax, geometry, x, y, yaw, color, lw=0.8):
    """Draw a patch's border on a map axis (world metres)."""
    from ..patches import patch_to_world

    m = patch_to_world(geometry, x, y, yaw)
    size = geometry.size
    corners = np.array([[-0.5, -0.5, 1], [size - 0.5, -0.5, 1], [size - 0.5, size - 0.5, 1], [-0.5, size - 0.5, 1],
                        [-0.5, -0.5, 1]])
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


def patches_by_advancement(patches: np.ndarray, advancement: np.ndarray, threshold: float, columns: int = 10):
    """Patches ordered by advancement, lowest first (the thesis's Figure 4.17): obstacles
    close ahead at the start, smooth ground at the end."""
    order = np.argsort(advancement)
    rows = int(np.ceil(len(order) / columns))
    fig, axes = plt.subplots(rows, columns, figsize=(1.5 * columns, 1.65 * rows), squeeze=False)
    span = max(float(np.abs(patches).max()), 0.05) * 100
    for ax, k in zip(axes.flat, order):
        ax.imshow(patches[k] * 100, cmap="terrain", vmin=-span, vmax=span)
        ax.set_title(f"{advancement[k] * 100:.0f} cm", fontsize=8,
                     color="tab:green" if advancement[k] > threshold else "tab:red")
        ax.set_xticks([])
        ax.set_yticks([])
    for ax in axes.flat[len(order):]:
        ax.axis("off")
    fig.suptitle(f"Patches by advancement in Δt (robot on the left, heading right; ±{span:.0f} cm colour range)")
    fig.tight_layout()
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


def spawns_figure(heights, resolution, spawns, title: str):
    """Chosen spawn poses over a map (the thesis's Figure 4.12), arrows give the yaw."""
    fig, ax = plt.subplots(figsize=(5.5, 4.8))
    draw_heightmap(ax, heights, resolution, title)
    ax.quiver(spawns["x"], spawns["y"], np.cos(spawns["yaw"]), np.sin(spawns["yaw"]), color="red", scale=25,
              width=0.006)
    ax.plot(spawns["x"], spawns["y"], "o", color="red", ms=4)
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
        map_render_3d(heights, resolution, name, fig.add_subplot(nrows, ncols, k + 1, projection="3d"),
                      step=max(1, heights.shape[0] // 60))
    fig.suptitle("The terrains in 3-D (heights exaggerated ×2 where flat)")
    fig.tight_layout()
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
    ax.plot_surface(gx, gy, z, facecolors=colours, linewidth=0, rstride=1, cstride=1, shade=False)
    ax.set_xlabel("x, east (m)")
    ax.set_ylabel("y, north (m)")
    ax.set_zlabel("height (m)")
    ax.set_box_aspect((1, 1, aspect))
    ax.zaxis.set_major_locator(MaxNLocator(2))   # a flat box has room for few height ticks
    ax.tick_params(axis="z", labelsize=7)


def travmap_render_3d(heights, resolution, result: dict, title: str = "", step: int | None = None,
                      max_headings: int = 8):
    """The terrain as 3-D surfaces coloured by the probability (red not traversable, green
    traversable, grey where no patch fits): one per heading of ``result`` (up to
    ``max_headings``; more are left to the 2-D figure) and one for the minimum over headings."""
    from ..travmap import free_view

    probability = np.asarray(result["probability"])
    rows, cols = np.asarray(result["rows"]), np.asarray(result["cols"])
    yaws = np.asarray(result["yaws"], dtype=float)
    free = free_view(result)
    panels = [] if len(yaws) > max_headings else [
        (probability[k], rows, cols, f"facing {np.degrees(yaw):.0f}°{compass(yaw)}") for k, yaw in enumerate(yaws)]
    if not (len(panels) == 1 and free["headings"] == 1):    # the worst of one heading is that heading
        panels.append((free["probability"][0], np.asarray(free["rows"]), np.asarray(free["cols"]),
                       f"worst of {free['headings']} headings"))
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
        _probability_surface(ax, heights, resolution, grid_rows, grid_cols, values,
                             step or max(1, len(grid_rows) // 60), aspect)
        ax.set_title(name)
    fig.suptitle(f"{title}: traversability in 3-D per heading and in the worst heading\n"
                 f"red: the robot is stopped, green: it advances; {scale}")
    fig.tight_layout()
    return fig


def compass(yaw: float) -> str:
    """`` (north-east)`` for a heading (radians counter-clockwise from east) on one of the eight
    compass points, else an empty string."""
    names = ["east", "north-east", "north", "north-west", "west", "south-west", "south", "south-east"]
    eighths = math.degrees(yaw) / 45
    return f" ({names[int(round(eighths)) % 8]})" if abs(eighths - round(eighths)) < 1e-6 else ""
