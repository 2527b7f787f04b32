"""Figures of the error analysis (:mod:`traversability.error_analysis`): the model's error
rate and ROC AUC per bin of each terrain descriptor, the misclassified patches in the slope x
heading-against-gradient plane, and the model's probability against the repeatability walks'
mean label."""

from __future__ import annotations

import numpy as np
import pandas as pd

from ..error_analysis import DESCRIPTORS, OUTCOMES
from .common import plt

_COLOURS = {"correct": "#bbbbbb", "false positive": "#d62728", "false negative": "#1f77b4"}


def _axis_label(descriptor: str) -> str:
    name, unit = DESCRIPTORS[descriptor]
    return f"{name} ({'cm' if unit == 'm' else unit})"


def error_bins_figure(bins: pd.DataFrame, map_name: str):
    """Four panels, one per descriptor: per bin of :func:`error_analysis.error_table` the
    false positive and false negative shares stacked (their sum the error rate), the ROC AUC
    within the bin on a second axis, and the bin's patches written over its bar."""
    fig, axes = plt.subplots(2, 2, figsize=(12, 7.6))
    for ax, descriptor in zip(axes.ravel(), DESCRIPTORS):
        rows = bins[bins["descriptor"] == descriptor]
        x = np.arange(len(rows))
        fp, fn = 100 * rows["false_positive"].to_numpy(), 100 * rows["false_negative"].to_numpy()
        ax.bar(x, fp, color=_COLOURS["false positive"], label="false positives")
        ax.bar(x, fn, bottom=fp, color=_COLOURS["false negative"], label="false negatives")
        # the unit is the axis's; the patches of each bin under its range
        names = [f"{b.rsplit(' ', 1)[0]}\n{count:,}" for b, count in zip(rows["bin"], rows["patches"])]
        ax.set_xticks(x, names, fontsize=7, rotation=45 if len(rows) > 7 else 0)
        ax.set_xlabel(f"{_axis_label(descriptor)}; patches per bin")
        ax.set_ylabel("patches misclassified (%)")
        ax.set_ylim(0, max(5.0, float((fp + fn).max()) * 1.25 if len(rows) else 5.0))
        auc = ax.twinx()
        auc.plot(x, rows["roc_auc"], color="black", marker="o", lw=1, label="ROC AUC in the bin")
        auc.set_ylim(0.4, 1.02)
        auc.set_ylabel("ROC AUC within the bin")
        if descriptor == "slope_deg":
            handles = ax.get_legend_handles_labels()[0] + auc.get_legend_handles_labels()[0]
    fig.suptitle(
        f"{map_name}: where the model errs — the share misclassified (bars) and ROC AUC per bin of each descriptor"
    )
    fig.tight_layout(rect=(0, 0.04, 1, 1))
    fig.legend(handles, [h.get_label() for h in handles], loc="lower center", ncol=3, fontsize=8)
    return fig


def error_scatter_figure(patches: pd.DataFrame, map_name: str, sample: int = 20000, seed: int = 0):
    """The patches of one map in the slope x heading-against-gradient plane: correct ones
    grey (at most ``sample`` of them drawn), false positives red, false negatives blue.
    Patches flatter than :data:`error_analysis.FLAT_SLOPE_DEG` have no heading and are left out."""
    fig, ax = plt.subplots(figsize=(7, 4.8))
    drawn = patches.dropna(subset=["slope_deg", "heading_deg"])
    for outcome in OUTCOMES:
        group = drawn[drawn["outcome"] == outcome]
        if outcome == "correct" and len(group) > sample:
            group = group.sample(sample, random_state=seed)
        ax.scatter(
            group["heading_deg"],
            group["slope_deg"],
            s=4 if outcome == "correct" else 9,
            alpha=0.35 if outcome == "correct" else 0.8,
            color=_COLOURS[outcome],
            label=f"{outcome} ({int((patches['outcome'] == outcome).sum()):,})",
            rasterized=True,
        )
    ax.set_xlim(0, 180)
    ax.set_xticks([0, 45, 90, 135, 180], ["0\nuphill", "45", "90\nacross", "135", "180\ndownhill"])
    ax.set_xlabel("heading against the uphill direction (°)")
    ax.set_ylabel("slope of the patch's plane (°)")
    ax.set_title(f"{map_name}: the misclassified patches in slope × heading (red: said traversable, blue: not)")
    ax.legend(fontsize=8, loc="upper right", markerscale=2)
    fig.tight_layout()
    return fig


def walks_figure(poses: pd.DataFrame, map_name: str, bins: int = 5):
    """The model's probability against the mean label of the repeatability walks from the
    same poses, per start (under way, fresh): each pose a point (jittered across), the mean
    walks' label per probability bin a line; on the diagonal the model says what the walks do."""
    starts = list(dict.fromkeys(poses["start"]))
    fig, axes = plt.subplots(1, max(len(starts), 1), figsize=(5 * max(len(starts), 1), 4.4), squeeze=False)
    rng = np.random.default_rng(0)
    for ax, start in zip(axes[0], starts):
        group = poses[(poses["start"] == start) & (poses["walks"] > 0)]
        jitter = rng.uniform(-0.02, 0.02, len(group))
        colours = np.where(group["label"].to_numpy() == 1, "#2ca02c", "#d62728")
        ax.scatter(group["probability"], group["walks_mean"] + jitter, s=14, alpha=0.6, c=colours)
        edges = np.linspace(0, 1, bins + 1)
        which = np.clip(np.digitize(group["probability"], edges) - 1, 0, bins - 1)
        means = [group["walks_mean"][which == k].mean() if (which == k).any() else np.nan for k in range(bins)]
        ax.plot((edges[:-1] + edges[1:]) / 2, means, color="black", marker="s", label="walks' mean label per bin")
        ax.plot([0, 1], [0, 1], color="grey", ls=":", lw=1, label="model = walks")
        ax.set_xlim(-0.02, 1.02)
        ax.set_ylim(-0.06, 1.06)
        ax.set_xlabel("model's probability of traversing")
        ax.set_ylabel("share of the walks that traversed")
        ax.set_title(f"{start.replace('_', ' ')} walks ({len(group)} poses; dot colour: dataset label)", fontsize=9)
        ax.legend(fontsize=7, loc="center right")
    fig.suptitle(
        f"{map_name}: the model against walks repeated from the same poses\n(far from the diagonal: the model errs)"
    )
    fig.tight_layout()
    return fig


def error_figures(result: dict) -> dict:
    """{title: figure} of an error analysis (:func:`error_analysis.analyse_files`'s result):
    per map the bins, the slope x heading plane and, where walks exist, the walks against the
    model. Every title starts with ``"{map}: "``, by which the report picks them."""
    figures = {}
    for entry in result["summary"]["maps"]:
        name, split = entry["map"], entry["split"]
        bins = result["bins"][(result["bins"]["map"] == name) & (result["bins"]["split"] == split)]
        patches = result["patches"][(result["patches"]["map"] == name) & (result["patches"]["split"] == split)]
        figures[f"{name}: error rate and ROC AUC per bin of each descriptor"] = error_bins_figure(bins, name)
        figures[f"{name}: misclassified patches in slope × heading"] = error_scatter_figure(patches, name)
        poses = result["poses"]
        poses = poses[(poses["map"] == name) & (poses["split"] == split)]
        if len(poses):
            figures[f"{name}: model probability against the walks' mean label"] = walks_figure(poses, name)
    return figures
