"""Figures of the study. Axes carry units; titles say what the reader should see."""

from __future__ import annotations

import io

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import LightSource  # noqa: E402

from . import frames  # noqa: E402
from .io import atomic_path  # noqa: E402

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
    probability = result["probability"]
    headings = probability.shape[0]
    ncols = min(headings, 4)
    nrows = int(np.ceil(headings / ncols))
    fig, axes = plt.subplots(nrows, ncols, figsize=(3.8 * ncols + 1, 3.6 * nrows), squeeze=False)
    extent = frames.map_extent(heights.shape, resolution)
    relief = shaded(heights, resolution)
    stride = int(result["rows"][1] - result["rows"][0]) if len(result["rows"]) > 1 else 1
    # the grid's cells, in world coordinates
    x0, _ = frames.pixel_to_world(0, result["cols"][0] - stride / 2, heights.shape, resolution)
    x1, _ = frames.pixel_to_world(0, result["cols"][-1] + stride / 2, heights.shape, resolution)
    _, y0 = frames.pixel_to_world(result["rows"][0] - stride / 2, 0, heights.shape, resolution)
    _, y1 = frames.pixel_to_world(result["rows"][-1] + stride / 2, 0, heights.shape, resolution)
    image = None
    for k, ax in enumerate(axes.flat):
        if k >= headings:
            ax.axis("off")
            continue
        ax.imshow(relief, cmap="gray", extent=extent, origin="upper")
        image = ax.imshow(probability[k], cmap=TRAVERSABILITY_CMAP, vmin=0, vmax=1, alpha=0.65,
                          extent=(x0 - resolution / 2, x1 + resolution / 2, y1 - resolution / 2, y0 + resolution / 2),
                          origin="upper", interpolation="nearest")
        yaw = float(result["yaws"][k])
        half = extent[1]
        ax.annotate("", xy=(0.8 * half * np.cos(yaw) * 0.2 + 0, 0.8 * half * np.sin(yaw) * 0.2),
                    xytext=(0, 0), arrowprops=dict(arrowstyle="->", color="white", lw=2.5))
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
