"""Baselines a user would try instead of the CNN, on the same splits: the majority class, and
the feature-based classifier of Chavez-Garcia et al. (2018): HOG features (6 orientations,
8 x 8 px cells, 3 x 3 cell blocks) and a random forest of 10 trees."""

from __future__ import annotations

import logging
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pandas as pd
from sklearn.ensemble import RandomForestClassifier

from .dataset import PatchStore, batches
from .metrics import classification_metrics, per_map_scores

log = logging.getLogger(__name__)

BASELINES = ("majority", "hog_rf")


# The descriptor of Chavez-Garcia et al.: 6 unsigned orientations, 8 x 8 px cells, 3 x 3 cell
# blocks normalised by L2-Hys (skimage.feature.hog's algorithm and defaults).
ORIENTATIONS, CELL, BLOCK, HYS_CLIP, EPS = 6, 8, 3, 0.2, 1e-5
CHUNK = 128  # patches at a time


def hog_features(patches: np.ndarray) -> np.ndarray:
    """HOG descriptor of each patch (N, size, size) -> (N, features), equal to
    ``skimage.feature.hog(p, orientations=6, pixels_per_cell=(8, 8), cells_per_block=(3, 3))``
    of each patch to float32 rounding (tests/test_baselines.py checks it). Written here over
    the whole batch because skimage's works one patch at a time in Python: 1.3 ms a 74 px
    patch against 0.33 here, and the features were nearly all of the hog_rf baseline's 100 s
    in the default run."""
    if len(patches) > CHUNK:  # a chunk's float64 intermediates stay in the CPU's caches
        return np.concatenate([hog_features(patches[i : i + CHUNK]) for i in range(0, len(patches), CHUNK)])
    x = np.asarray(patches)
    x = x.astype(np.float32 if x.dtype in (np.float16, np.float32) else np.float64, copy=False)
    n, rows, cols = x.shape
    cells_r, cells_c = rows // CELL, cols // CELL
    if cells_r < BLOCK or cells_c < BLOCK:
        raise ValueError(f"patches of {rows} x {cols} px are smaller than one HOG block ({BLOCK * CELL} px)")
    # centred differences, zero on the border rows / columns (skimage's _hog_channel_gradient)
    g_row = np.zeros_like(x)
    g_col = np.zeros_like(x)
    g_row[:, 1:-1, :] = x[:, 2:, :] - x[:, :-2, :]
    g_col[:, :, 1:-1] = x[:, :, 2:] - x[:, :, :-2]
    g_row = g_row[:, : cells_r * CELL, : cells_c * CELL].astype(np.float64)
    g_col = g_col[:, : cells_r * CELL, : cells_c * CELL].astype(np.float64)
    magnitude = np.hypot(g_col, g_row)
    # degrees modulo 180 as numpy's remainder gives them (-0 -> 0, 180 -> 0, -tiny -> 180),
    # without its cost: a third of the whole
    degrees = np.rad2deg(np.arctan2(g_row, g_col))
    orientation = np.where(degrees < 0, degrees + 180, np.where(degrees >= 180, degrees - 180, degrees))
    # bin i holds [i, i + 1) x 180 / ORIENTATIONS degrees by exact comparisons; 180 (from a
    # remainder rounded up) falls in none, as in skimage
    edges = np.arange(1, ORIENTATIONS + 1) * (180.0 / ORIENTATIONS)
    bins = np.searchsorted(edges, orientation, side="right")
    inside = bins < ORIENTATIONS
    cell = (np.arange(cells_r * CELL) // CELL)[:, None] * cells_c + (np.arange(cells_c * CELL) // CELL)[None, :]
    index = (np.arange(n)[:, None, None] * (cells_r * cells_c) + cell) * ORIENTATIONS + bins
    histogram = np.bincount(index[inside], weights=magnitude[inside], minlength=n * cells_r * cells_c * ORIENTATIONS)
    histogram = histogram.reshape(n, cells_r, cells_c, ORIENTATIONS) / (CELL * CELL)
    blocks = np.lib.stride_tricks.sliding_window_view(histogram, (BLOCK, BLOCK), axis=(1, 2))
    blocks = blocks.transpose(0, 1, 2, 4, 5, 3)  # (n, block rows, block columns, BLOCK, BLOCK, orientations)
    out = blocks / np.sqrt(np.sum(blocks**2, axis=(3, 4, 5), keepdims=True) + EPS**2)
    out = np.minimum(out, HYS_CLIP)
    out = out / np.sqrt(np.sum(out**2, axis=(3, 4, 5), keepdims=True) + EPS**2)
    return out.reshape(n, -1).astype(np.float32)


def _slices(patches: np.ndarray, count: int) -> list[np.ndarray]:
    return [part for part in np.array_split(patches, count) if len(part)]


def _features(table: pd.DataFrame, store: PatchStore, threads: int = 1) -> np.ndarray:
    """HOG features of every patch of ``table``, in order, ``threads`` threads over slices of
    each batch (numpy releases the GIL in its loops)."""
    with ThreadPoolExecutor(max(1, threads)) as pool:
        parts = [
            np.concatenate(list(pool.map(hog_features, _slices(patches, max(1, threads)))))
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
        if not len(table):
            metrics[split] = {"samples": 0}
            continue
        score = predict(table)
        metrics[split] = {
            **classification_metrics(table["label"].to_numpy(), score),
            "maps": per_map_scores(table, score),
        }
        log.info("%s on %s: ROC AUC %.4f on %d patches", name, split, metrics[split]["roc_auc"], len(table))
    return metrics
