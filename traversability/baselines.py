"""Baselines a user would try instead of the CNN, on the same splits: the majority class, and
the feature-based classifier of Chavez-Garcia et al. (2018): HOG features (6 orientations,
8 x 8 px cells, 3 x 3 cell blocks) and a random forest of 10 trees."""

from __future__ import annotations

import logging
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pandas as pd
from skimage.feature import hog
from sklearn.ensemble import RandomForestClassifier

from .dataset import PatchStore, batches
from .metrics import classification_metrics

log = logging.getLogger(__name__)

BASELINES = ("majority", "hog_rf")


def hog_features(patches: np.ndarray) -> np.ndarray:
    """HOG descriptor of each patch (N, size, size) -> (N, features)."""
    return np.stack(
        [hog(p, orientations=6, pixels_per_cell=(8, 8), cells_per_block=(3, 3), feature_vector=True) for p in patches]
    ).astype(np.float32)


def _slices(patches: np.ndarray, count: int) -> list[np.ndarray]:
    return [part for part in np.array_split(patches, count) if len(part)]


def _features(table: pd.DataFrame, store: PatchStore, threads: int = 1) -> np.ndarray:
    """HOG features of every patch of ``table``, in order. skimage's HOG works one patch at a
    time in Python and Cython that releases the GIL for part of the work: ``threads`` threads
    over slices of each batch give the same features about 1.5 times as fast on two cores."""
    with ThreadPoolExecutor(max(1, threads)) as pool:
        parts = [
            np.concatenate(list(pool.map(hog_features, _slices(patches, 4 * max(1, threads)))))
            for patches, *_ in batches(table, store, 2048, shuffle=False)
        ]
    return np.concatenate(parts) if parts else np.empty((0, 0), np.float32)


def sample(table: pd.DataFrame, n: int | None, seed: int) -> pd.DataFrame:
    if n is None or len(table) <= n:
        return table
    return table.sample(n=n, random_state=seed).reset_index(drop=True)


def run_baseline(
    name: str,
    train: pd.DataFrame,
    splits: dict[str, pd.DataFrame],
    store: PatchStore,
    train_samples: int | None = 20000,
    seed: int = 0,
    threads: int = 1,
) -> dict:
    """Fit baseline ``name`` on (a sample of) ``train``; metrics on every split."""
    if name == "majority":
        share = float(train["label"].mean())
        predict = lambda table: np.full(len(table), share)  # noqa: E731 - a constant score
        fitted = {"traversable_share": share}
    elif name == "hog_rf":
        fit_on = sample(train, train_samples, seed)
        log.info("HOG features of %d training patches", len(fit_on))
        forest = RandomForestClassifier(n_estimators=10, random_state=seed, n_jobs=threads)
        forest.fit(_features(fit_on, store, threads), fit_on["label"].to_numpy())
        predict = lambda table: forest.predict_proba(_features(table, store, threads))[:, 1]  # noqa: E731
        fitted = {"train_samples": int(len(fit_on)), "trees": 10}
    else:
        raise ValueError(f"unknown baseline {name!r} (known: {', '.join(BASELINES)})")
    metrics = {"model": {"architecture": name, **fitted}}
    for split, table in splits.items():
        metrics[split] = (
            classification_metrics(table["label"].to_numpy(), predict(table)) if len(table) else {"samples": 0}
        )
        log.info("%s on %s: %s", name, split, metrics[split])
    return metrics
