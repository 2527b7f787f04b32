"""Figures of the training and evaluation stages: training curves, ROC curves, reliability
diagrams and the regression scatter."""

from __future__ import annotations

import numpy as np

from .common import plt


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
        ax.plot(
            np.asarray(r["predicted"])[used],
            np.asarray(r["observed"])[used],
            marker="o",
            label=f"{name} (ECE {r['ece']:.3f})",
        )
    ax.plot([0, 1], [0, 1], color="grey", ls=":", lw=1, label="perfectly calibrated")
    ax.set_xlabel("predicted probability of traversing")
    ax.set_ylabel("observed share traversable")
    ax.set_title("Reliability: close to the diagonal = trustworthy probabilities")
    ax.legend(loc="upper left", fontsize=8)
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


def regression_figure(predictions, threshold: float, model: str, names: dict | None = None):
    """Thesis Figure 5.1 for one regressor: its predicted against the real advancement on each
    held-out set. ``predictions``: the evaluate rule's table (split, advancement, and
    probability holding the predicted advancement in metres); the validation set is left out
    (it chose the model); ``names``: how to call each split. None when no held-out set has rows."""
    sets = {
        (names or {}).get(name, name): (group["advancement"], group["probability"])
        for name, group in predictions.groupby("split", sort=False)
        if name != "val" and len(group)
    }
    if not sets:
        return None
    return regression_scatter(sets, threshold, f"Regression by {model.split('/')[-1]}")
