"""Classification metrics on probabilities (never on hard labels for the ROC AUC)."""

from __future__ import annotations

import numpy as np
from sklearn.metrics import roc_auc_score


def classification_metrics(labels, probability, threshold: float = 0.5) -> dict:
    """Accuracy at ``threshold``, ROC AUC (NaN when one class is missing), counts."""
    labels = np.asarray(labels).astype(int)
    probability = np.asarray(probability, dtype=float)
    both = len(np.unique(labels)) == 2
    return {
        "samples": int(len(labels)),
        "traversable_share": float(labels.mean()) if len(labels) else float("nan"),
        "accuracy": float(((probability > threshold) == labels).mean()) if len(labels) else float("nan"),
        # roc_auc_score(y_true, y_score): the thesis's code swapped the two
        "roc_auc": float(roc_auc_score(labels, probability)) if both else float("nan"),
    }


def evaluate_splits(model_path, split_paths: dict, threads: int = 1):
    """Metrics of a checkpoint on each split file; returns (metrics dict, predictions table)."""
    import pandas as pd
    import torch

    from .dataset import PatchStore
    from .io import read_parquet
    from .training import device, load_checkpoint, predict

    torch.set_num_threads(max(1, threads))
    model, meta = load_checkpoint(model_path, map_location=device())
    store = PatchStore()
    metrics, predictions = {"model": {k: meta[k] for k in ("architecture", "task", "parameters", "epoch",
                                                            "val_roc_auc") if k in meta}}, []
    for name, path in split_paths.items():
        table = read_parquet(path)
        if len(table) == 0:
            metrics[name] = {"samples": 0}
            continue
        probability = predict(model, table, store)
        metrics[name] = classification_metrics(table["label"].to_numpy(), probability)
        predictions.append(table.drop(columns=["patch_file"]).assign(split=name, probability=probability))
    table = pd.concat(predictions, ignore_index=True) if predictions else pd.DataFrame()
    return metrics, table
