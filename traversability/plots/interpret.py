"""Figures of the interpretation (chapter 6 of the thesis; the computations are in
:mod:`traversability.interpret`): the feature space by class (Figures 6.2-6.5), the K-Means
exemplars at their PCA coordinates (6.6-6.7) and Grad-CAM on 3-D renders of patches
(6.9-6.12).

Patches are (N, size, size) float32 heights in metres relative to the pose sensor, the
robot's heading towards +column, row 0 its left (see :mod:`traversability.patches`); PCA
coordinates are unitless, like the features.
"""

from __future__ import annotations

import numpy as np
from matplotlib.ticker import MaxNLocator

from .common import TRAVERSABILITY_CMAP, plt

CLASS_NAMES = ("not traversable", "traversable")
CAM_CMAP = "inferno"  # Grad-CAM weight on the 3-D renders: dark none, bright most
HEIGHT_CMAP = "terrain"  # patch heights, as on the map figures


def class_colours():
    """(not traversable, traversable) colours from the traversability colour map."""
    cmap = plt.get_cmap(TRAVERSABILITY_CMAP)
    return cmap(0.08), cmap(0.92)


# -- feature space


def _pc_labels(ax, explained):
    ax.set_xlabel(f"principal component 1 ({100 * explained[0]:.0f} % of variance)")
    ax.set_ylabel(f"principal component 2 ({100 * explained[1]:.0f} % of variance)")


def feature_scatter(xy: np.ndarray, labels: np.ndarray, explained_variance_ratio, split: str = "train"):
    """Figures 6.2-6.3: the patches (N, 2 PCA coordinates) coloured by their true class."""
    labels = np.asarray(labels).astype(int)
    fig, ax = plt.subplots(figsize=(6, 5))
    for value, colour in enumerate(class_colours()):
        where = labels == value
        ax.scatter(
            xy[where, 0],
            xy[where, 1],
            s=6,
            alpha=0.45,
            color=colour,
            linewidths=0,
            label=f"{CLASS_NAMES[value]} ({where.sum()})",
        )
    _pc_labels(ax, explained_variance_ratio)
    ax.set_title(
        f"{split.capitalize()} patches in the model's feature space:\n"
        "the less the colours overlap, the better the features separate the classes"
    )
    ax.legend(loc="best", markerscale=3)
    fig.tight_layout()
    return fig


def _robust_range(values: np.ndarray, margin: float = 0.05):
    """The 0.5-99.5 percentile range widened by ``margin``: a few outliers must not squash
    the density into one bin."""
    if len(values) == 0:
        return -1.0, 1.0
    lo, hi = np.percentile(values, [0.5, 99.5])
    if hi <= lo:
        lo, hi = lo - 1, hi + 1
    pad = margin * (hi - lo)
    return lo - pad, hi + pad


def feature_density(xy: np.ndarray, labels: np.ndarray, explained_variance_ratio, split: str = "train", bins: int = 40):
    """Figures 6.4-6.5: per class, the share of its patches in each cell of the PCA plane
    (histogram2d on bins shared by both classes, so that the panels compare)."""
    labels = np.asarray(labels).astype(int)
    x_range, y_range = _robust_range(xy[:, 0]), _robust_range(xy[:, 1])
    x_edges, y_edges = np.linspace(*x_range, bins + 1), np.linspace(*y_range, bins + 1)
    fig, axes = plt.subplots(1, 2, figsize=(11, 4.6), sharex=True, sharey=True)
    for value, ax in enumerate(axes):
        where = labels == value
        counts, _, _ = np.histogram2d(xy[where, 0], xy[where, 1], bins=(x_edges, y_edges))
        share = 100 * counts / max(where.sum(), 1)
        image = ax.pcolormesh(x_edges, y_edges, np.ma.masked_equal(share.T, 0), cmap="viridis", shading="flat")
        fig.colorbar(image, ax=ax, label="share of the class's patches (%)")
        _pc_labels(ax, explained_variance_ratio)
        ax.set_title(f"{CLASS_NAMES[value]} ({where.sum()} patches)")
        ax.set_facecolor("0.93")
    fig.suptitle(
        f"Density of the {split} patches per class in feature space: distinct peaks mean the classes are told apart"
    )
    fig.tight_layout()
    return fig


def spread_boxes(centres: np.ndarray, size: float, bounds, iterations: int = 500) -> np.ndarray:
    """Centres (N, 2) of squares of side ``size`` moved apart until no two lie closer than
    1.02 ``size`` along both axes, each kept inside ``bounds`` (x0, x1, y0, y1; centred there
    along an axis shorter than ``size``); a square inside the bounds and that far from every
    other stays put.

    Written here because no dependency of the project lays out labels: each round pushes
    every pair too close apart, half each, along the axis where they overlap least (the
    shortest way out), then clamps to the bounds. Stops when no pair is too close or after
    ``iterations`` rounds (a crowd denser than the bounds can hold keeps some overlap).
    """
    centres = np.array(centres, dtype=float).reshape(-1, 2)
    x0, x1, y0, y1 = bounds
    low = np.array([x0, y0]) + size / 2
    high = np.array([x1, y1]) - size / 2
    middle = (np.array([x0, y0]) + np.array([x1, y1])) / 2
    low, high = np.where(low <= high, low, middle), np.where(low <= high, high, middle)
    centres = np.clip(centres, low, high)
    gap = size * 1.02  # a hair apart, so that rounding does not leave them touching
    index = np.arange(len(centres))
    # coincident centres: split them along a fixed diagonal by index
    ties = np.sign(index[None, :] - index[:, None])[:, :, None]
    axes = np.arange(2)
    for _ in range(iterations):
        delta = centres[None, :, :] - centres[:, None, :]  # [i, j] = j - i
        overlap = gap - np.abs(delta)
        hits = (overlap > 0).all(axis=2)
        np.fill_diagonal(hits, False)
        if not hits.any():
            break
        # each pair too close moves along its shallower overlap only, half of it each
        along = hits[:, :, None] & (np.argmin(overlap, axis=2)[:, :, None] == axes)
        sign = np.where(delta != 0, np.sign(delta), ties)
        push = np.where(along, overlap / 2 * sign, 0.0)
        centres = np.clip(centres - push.sum(axis=1), low, high)  # i moves away from each j
    return centres


def exemplar_figure(
    xy: np.ndarray,
    labels: np.ndarray,
    exemplars: np.ndarray,
    exemplar_patches: np.ndarray,
    explained_variance_ratio,
    split: str = "train",
    thumbnail_points: float = 34.0,
):
    """Figures 6.6-6.7: the patch nearest each K-Means centre, drawn as a thumbnail at its PCA
    coordinates over all patches (grey). ``exemplars`` indexes ``xy``/``labels``;
    ``exemplar_patches`` (len(exemplars), H, W) holds their heights in metres. Thumbnails
    are coloured by height on one scale, heading to the right, framed in their class colour;
    where they would hide each other they are moved apart (:func:`spread_boxes`), a line
    leading from each to the black dot at its true coordinates."""
    from matplotlib.colors import Normalize
    from matplotlib.offsetbox import AnnotationBbox, OffsetImage

    labels = np.asarray(labels).astype(int)
    exemplars = np.asarray(exemplars, dtype=np.int64)
    heights_cm = 100 * np.asarray(exemplar_patches, dtype=np.float32)
    fig, ax = plt.subplots(figsize=(10, 8))
    ax.scatter(xy[:, 0], xy[:, 1], s=4, color="0.75", alpha=0.5, linewidths=0, label="all patches")
    ax.set_xlim(*_robust_range(xy[:, 0], 0.12))
    ax.set_ylim(*_robust_range(xy[:, 1], 0.12))
    if len(exemplars):
        lo, hi = np.percentile(heights_cm, [1, 99])
        norm = Normalize(vmin=lo, vmax=hi if hi > lo else lo + 1)
        cmap = plt.get_cmap(HEIGHT_CMAP)
        fig.colorbar(
            plt.cm.ScalarMappable(norm=norm, cmap=cmap),
            ax=ax,
            shrink=0.7,
            label="thumbnail height relative to the robot (cm)",
        )
        # OffsetImage's zoom is in points per image pixel
        zoom = thumbnail_points / max(heights_cm.shape[1:])
        colours = class_colours()
        # lay the thumbnails out in display pixels, now that the colour bar has fixed the axes
        anchors = xy[exemplars]
        to_pixels = ax.transData
        extent = ax.get_window_extent()
        side = (thumbnail_points + 6) * fig.dpi / 72  # image, pad and frame
        placed = spread_boxes(to_pixels.transform(anchors), side, (extent.x0, extent.x1, extent.y0, extent.y1))
        placed = to_pixels.inverted().transform(placed)
        ax.plot(anchors[:, 0], anchors[:, 1], "o", color="black", ms=2.5, zorder=3)
        for index, heights, (bx, by) in zip(exemplars, heights_cm, placed):
            image = OffsetImage(cmap(norm(heights)), zoom=zoom, interpolation="nearest")
            # annotation_clip off: a thumbnail whose true point lies past the plotted range is drawn too
            box = AnnotationBbox(
                image,
                (xy[index, 0], xy[index, 1]),
                xybox=(bx, by),
                frameon=True,
                pad=0.15,
                annotation_clip=False,
                bboxprops=dict(edgecolor=colours[labels[index]], linewidth=2.2),
                arrowprops=dict(arrowstyle="-", color="0.25", lw=0.7, shrinkA=0, shrinkB=0),
            )
            ax.add_artist(box)
        for value, colour in enumerate(colours):
            ax.plot([], [], "s", mfc="none", mec=colour, mew=2, ms=10, label=f"frame: labelled {CLASS_NAMES[value]}")
        ax.plot([], [], "o", color="black", ms=2.5, label="the thumbnail's true coordinates")
    _pc_labels(ax, explained_variance_ratio)
    ax.set_title(
        f"{split.capitalize()} patches nearest the {len(exemplars)} K-Means centres "
        "(heading → right):\nneighbouring thumbnails show the terrain the model groups together"
    )
    # below the axes: inside, it would hide thumbnails
    ax.legend(loc="upper center", bbox_to_anchor=(0.5, -0.08), ncol=4, fontsize=8, frameon=False)
    return fig


# -- Grad-CAM


def grad_cam_figure(
    patches: np.ndarray,
    cams: np.ndarray,
    resolution: float,
    behind: float,
    labels=None,
    probabilities=None,
    title: str = "Grad-CAM",
    ncols: int = 5,
    max_quads: int = 24,
):
    """Figures 6.9-6.12: one 3-D render per patch, heights (cm) coloured by its Grad-CAM map.

    ``patches`` and ``cams`` (N, H, W): heights in metres and maps in [0, 1]; ``resolution``
    (m/px) and ``behind`` (m behind the pose sensor) place the axes: forward and left of the
    pose sensor, in cm. The black arrow is the robot's heading from the pose sensor. The
    surface is drawn with at most ``max_quads`` quads a side, so twenty renders stay cheap.
    """
    patches = np.asarray(patches, dtype=np.float32)
    n = len(patches)
    ncols = max(1, min(ncols, n))
    nrows = max(1, int(np.ceil(n / ncols)))
    size_r, size_c = patches.shape[1:] if n else (1, 1)
    forward = ((np.arange(size_c) + 0.5) * resolution - behind) * 100
    left = ((size_r / 2 - np.arange(size_r) - 0.5) * resolution) * 100
    X, Y = np.meshgrid(forward, left)
    stride = max(1, int(np.ceil(max(size_r, size_c) / max_quads)))
    cmap = plt.get_cmap(CAM_CMAP)
    width, height = 3.3 * ncols + 1.0, 3.1 * nrows + 0.7
    fig = plt.figure(figsize=(width, height))
    # fixed margins, the colour bar in its own axes: no layout pass over twenty 3-D axes
    fig.subplots_adjust(left=0.01, right=1 - 1.1 / width, bottom=0.02, top=1 - 0.65 / height, wspace=0.12, hspace=0.22)
    for i in range(n):
        ax = fig.add_subplot(nrows, ncols, i + 1, projection="3d")
        Z = 100 * patches[i]
        ax.plot_surface(
            X,
            Y,
            Z,
            facecolors=cmap(np.clip(cams[i], 0, 1)),
            rstride=stride,
            cstride=stride,
            linewidth=0,
            antialiased=False,
            shade=False,
        )
        top = float(Z.max()) + 2
        ax.quiver(0, 0, top, forward[-1], 0, 0, color="black", linewidth=1.5, arrow_length_ratio=0.2)
        ax.scatter([0], [0], [top], color="black", s=8)
        ax.set_xlabel("forward (cm)", fontsize=7, labelpad=-4)
        ax.set_ylabel("left (cm)", fontsize=7, labelpad=-4)
        ax.set_zlabel("height (cm)", fontsize=7, labelpad=-4)
        # few ticks: tick layout is most of a 3-D axes' drawing time
        for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
            axis.set_major_locator(MaxNLocator(3))
        ax.tick_params(labelsize=6, pad=-2)
        ax.view_init(elev=35, azim=-120)  # from behind-left, the heading pointing into the view
        parts = []
        if probabilities is not None:
            parts.append(f"p(trav.) {float(probabilities[i]):.2f}")
        if labels is not None:
            parts.append(CLASS_NAMES[int(labels[i])])
        ax.set_title(", ".join(parts), fontsize=8)
    if n == 0:
        ax = fig.add_subplot(1, 1, 1)
        ax.text(0.5, 0.5, "no patches in this group", ha="center", va="center", transform=ax.transAxes)
        ax.set_xlabel("forward (cm)")
        ax.set_ylabel("left (cm)")
    cax = fig.add_axes((1 - 0.85 / width, 0.25, 0.18 / width, 0.5))
    fig.colorbar(
        plt.cm.ScalarMappable(cmap=cmap, norm=plt.Normalize(0, 1)), cax=cax, label="Grad-CAM weight (0: none, 1: most)"
    )
    fig.suptitle(title, y=1 - 0.15 / height)
    return fig
