"""Spawn poses: where and facing where each run starts.

``random``: uniform position inside a margin, yaw drawn independently (the method it extends
drew yaw from the same random number as y, a known defect). ``flat``: window centres whose
footprint-sized neighbourhood is flat, spread over the map by K-Means, one spawn per cluster.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from . import frames
from .errors import InputError

SPAWN_COLUMNS = ["x", "y", "yaw"]
STRATEGIES = ("random", "flat")


def random_spawns(shape, resolution: float, runs: int, margin: float, seed: int) -> pd.DataFrame:
    """``runs`` poses uniform in the map shrunk by ``margin`` metres on every side."""
    rng = np.random.default_rng(seed)
    rows, cols = shape
    m = margin / resolution
    if 2 * m >= min(rows, cols) - 1:
        raise InputError(f"spawn margin {margin} m leaves no room on a {rows}x{cols} px map")
    row = rng.uniform(m, rows - 1 - m, runs)
    col = rng.uniform(m, cols - 1 - m, runs)
    yaw = rng.uniform(0.0, 2 * np.pi, runs)  # a separate draw: independent of position
    x, y = frames.pixel_to_world(row, col, shape, resolution)
    return pd.DataFrame({"x": x, "y": y, "yaw": yaw})


def flat_candidates(
    heights: np.ndarray, resolution: float, window: float, tolerance: float, margin: float, step: int = 2
) -> np.ndarray:
    """(row, col) of window centres where abs(mean(window - centre height)) < tolerance.

    ``window`` is the side of the square footprint in metres, ``tolerance`` in metres.
    The mean over every window is a box filter (OpenCV), not a Python loop.
    """
    import cv2

    size = max(3, int(round(window / resolution)) | 1)
    mean = cv2.blur(heights.astype(np.float32), (size, size), borderType=cv2.BORDER_REFLECT)
    relative = np.abs(mean - heights)
    # also reject windows with any obstacle: the spread inside the window must be small
    local_max = cv2.dilate(heights, np.ones((size, size), np.uint8))
    local_min = cv2.erode(heights, np.ones((size, size), np.uint8))
    flat = (relative < tolerance) & (local_max - local_min < max(tolerance * 20, 0.02))
    m = max(int(np.ceil(margin / resolution)), size // 2)
    mask = np.zeros_like(flat)
    mask[m:-m:step, m:-m:step] = True
    return np.argwhere(flat & mask)


def flat_spawns(
    heights: np.ndarray,
    resolution: float,
    runs: int,
    margin: float,
    seed: int,
    window: float = 0.8,
    tolerance: float = 1e-3,
) -> pd.DataFrame:
    """``runs`` poses on flat ground: K-Means (k = runs) over the flat candidates, the member
    of each cluster nearest its centre; yaw uniform and independent."""
    candidates = flat_candidates(heights, resolution, window, tolerance, margin)
    if len(candidates) < runs:
        raise InputError(
            f"flat spawn: only {len(candidates)} flat positions for {runs} runs "
            f"(window {window} m, tolerance {tolerance} m); use the random strategy"
        )
    # imported here: scikit-learn's import (1.5 s) is most of a random-spawn job's start-up
    from sklearn.cluster import KMeans

    kmeans = KMeans(n_clusters=runs, n_init=3, random_state=seed % (2**31)).fit(candidates.astype(float))
    chosen = []
    for k, centre in enumerate(kmeans.cluster_centers_):
        members = candidates[kmeans.labels_ == k]
        chosen.append(members[np.argmin(((members - centre) ** 2).sum(axis=1))])
    chosen = np.asarray(chosen, dtype=float)
    yaw = np.random.default_rng(seed).uniform(0.0, 2 * np.pi, runs)
    x, y = frames.pixel_to_world(chosen[:, 0], chosen[:, 1], heights.shape, resolution)
    return pd.DataFrame({"x": x, "y": y, "yaw": yaw})


def make_spawns(
    strategy: str,
    heights: np.ndarray,
    resolution: float,
    runs: int,
    margin: float,
    seed: int,
    source: str = "heightmap",
    **options,
) -> pd.DataFrame:
    """Spawn poses (x, y, yaw) by ``strategy``; errors name ``source``."""
    try:
        if strategy == "random":
            return random_spawns(heights.shape, resolution, runs, margin, seed)
        if strategy == "flat":
            return flat_spawns(heights, resolution, runs, margin, seed, **options)
    except InputError as error:
        raise InputError(f"{source}: {error}") from None
    raise InputError(f"unknown spawn strategy {strategy!r} (known: {', '.join(STRATEGIES)})")
