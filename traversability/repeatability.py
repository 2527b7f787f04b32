"""How repeatable is a label? The ceiling that the simulator's own spread puts on ROC AUC.

A pose's label comes from one walk; :mod:`traversability.repeat_walks` walks the robot again
from sampled poses of the dataset's splits, several times each (``under_way``: its run replayed
to the pose and nudged; ``fresh``: spawned anew behind it). This module scores those walks and
pulls no simulator in (the report reads it). Each walk is labelled by the dataset's threshold,
and per split and map this scores

* **agreement**: the share of pairs of walks from the same pose with the same label;
* **ceiling ROC AUC**: that of predicting one walk's label by the mean label of the other
  walks from the same pose (:func:`traversability.metrics.repeat_ceiling_auc`);
* **label ROC AUC**: that of predicting the dataset's own label by the walks' mean label;
  under way, a predictor that knows the exact state and the terrain and reads the outcome
  from a few walks (its score takes only repeats + 1 values, so it is an estimate, not a
  bound): a model that sees only the patch knows less;
* the model's ROC AUC on the same poses, against the dataset's labels.
"""

from __future__ import annotations

import warnings

import numpy as np
import pandas as pd

from .dataset import label
from .metrics import finite_roc_auc, repeat_agreement, repeat_ceiling_auc, repeat_ceiling_interval

KEYS = ["split", "map", "texture", "spawn", "run", "t"]  # a pose of the dataset


def repeat_labels(repeats, threshold: float) -> tuple[np.ndarray, np.ndarray]:
    """(poses, repeats) advancements (NaN: the walk failed) and their 0/1 labels, NaN kept."""
    advancements = np.array([list(r) for r in repeats], dtype=float)
    done = np.isfinite(advancements)
    return advancements, np.where(done, label(np.where(done, advancements, 0.0), threshold), np.nan)


def with_predictions(walked: pd.DataFrame, predictions: pd.DataFrame) -> pd.DataFrame:
    """``walked`` with the ``probability`` of a model's ``predictions`` (the evaluate rule's
    table: split, map, texture, spawn, run, t, probability) for the same poses; NaN where
    the model has none."""
    scores = predictions[KEYS + ["probability"]].drop_duplicates(KEYS)
    return walked.drop(columns="probability", errors="ignore").merge(scores, on=KEYS, how="left")


def _scores(group: pd.DataFrame, threshold: float) -> dict:
    with warnings.catch_warnings():  # a pose whose walks all failed is NaN, and says so
        warnings.simplefilter("ignore", RuntimeWarning)
        return _group_scores(group, threshold)


def _group_scores(group: pd.DataFrame, threshold: float) -> dict:
    advancements, labels = repeat_labels(group["repeats"], threshold)
    paired = np.isfinite(advancements).sum(axis=1) >= 2
    row = {
        "poses": int(len(group)),
        "walks": int(np.isfinite(advancements).sum()),
        "traversable": float(np.nanmean(labels)) if np.isfinite(labels).any() else float("nan"),
        "agreement": repeat_agreement(labels),
        "ceiling_auc": repeat_ceiling_auc(labels),
        # its bootstrap 95 % interval over the poses: a ceiling from a few poses is coarse
        **dict(zip(("ceiling_auc_low", "ceiling_auc_high"), repeat_ceiling_interval(labels))),
        # the spread between walks, over the poses with at least two finished ones
        "spread_m": float(np.nanmean(np.nanstd(advancements[paired], axis=1))) if paired.any() else float("nan"),
    }
    errors = group["replay_error_m"].to_numpy(dtype=float) if "replay_error_m" in group else np.array([])
    if np.isfinite(errors).any():  # under way: how closely the replays retraced the recorded runs
        row["replay_error_max_m"] = float(np.nanmax(errors))
    if "label" in group:  # the dataset's own label, predicted by the walks' mean label
        row["label_auc"] = finite_roc_auc(group["label"], np.nanmean(labels, axis=1))
    if "probability" in group:
        row["model_auc"] = finite_roc_auc(group["label"], group["probability"])
    return row


def summarize(table: pd.DataFrame, threshold: float) -> dict:
    """Agreement, ceiling ROC AUC, label ROC AUC (the dataset's labels predicted by the
    walks' mean label), mean spread of the advancement (m) and, where ``table`` has a
    ``probability`` column, the model's ROC AUC on the same poses against the dataset's
    labels: ``{"splits": [...], "maps": [...]}``, one record per (start, split) and per
    (start, split, map, texture), with the walks per pose and, where :func:`walk_again`'s
    caller recorded them in ``jitter`` and ``yaw_jitter`` columns, the noise. NaN where a
    group has a single class or too few completed walks."""
    if "start" not in table:  # a table from before walks could start under way
        table = table.assign(start="fresh")
    splits = [
        {"start": a, "split": s, **_scores(g, threshold)} for (a, s), g in table.groupby(["start", "split"], sort=False)
    ]
    maps = [
        {"start": a, "split": s, "map": m, "texture": t, **_scores(g, threshold)}
        for (a, s, m, t), g in table.groupby(["start", "split", "map", "texture"], sort=False)
    ]
    out = {
        "threshold": float(threshold),
        "splits": splits,
        "maps": maps,
        "repeats": int(table["repeats"].map(len).max()) if len(table) else 0,
    }
    for key in ("jitter", "yaw_jitter"):
        if key in table and len(table):
            out[key] = float(table[key].iloc[0])
    return out


def with_model_scores(summary: dict, predictions: pd.DataFrame) -> dict:
    """``summary`` (of :func:`summarize`) with ``model_auc_all`` in each record: the model's ROC
    AUC against the dataset's labels on every patch of that split (and map and texture), not
    only on the few walked poses, from ``predictions`` (a split, map, texture, label and
    probability per patch). That is the number to hold against the record's ceiling and
    exact-state estimate: how far the model is from what the labels allow."""
    whole = {s: finite_roc_auc(g["label"], g["probability"]) for s, g in predictions.groupby("split", sort=False)}
    per_map = {
        key: finite_roc_auc(g["label"], g["probability"])
        for key, g in predictions.groupby(["split", "map", "texture"], sort=False)
    }
    return {
        **summary,
        "splits": [{**r, "model_auc_all": whole.get(r["split"], float("nan"))} for r in summary["splits"]],
        "maps": [
            {**r, "model_auc_all": per_map.get((r["split"], r["map"], r["texture"]), float("nan"))}
            for r in summary["maps"]
        ],
    }


def gather(tables: list[pd.DataFrame]) -> pd.DataFrame:
    """The tables of the repeatability jobs (rules repeat_val and repeat_map) as one, rule
    repeatability's output, in the given order; a job without a pose adds no row."""
    if not tables:
        raise ValueError("gather needs at least one table of walks")
    walked = [t for t in tables if len(t)]
    return pd.concat(walked, ignore_index=True) if walked else tables[0]
