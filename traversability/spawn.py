"""Spawn poses: where and facing where each run starts.

``random``: uniform position inside a margin, yaw drawn independently (the method it extends
drew yaw from the same random number as y, a known defect). ``flat``: window centres whose
footprint-sized neighbourhood is flat, spread over the map by K-Means, one spawn per cluster.
``edges``: a short walk before an obstacle or an edge (where the height changes by more than a
few centimetres within a foot's length), facing it from a random side, so that the run spends
its time where the labels teach rather than on the easy ground between obstacles (past the
thesis: issue 22's informative data).
"""

from __future__ import annotations

import logging

import numpy as np
import pandas as pd

from . import frames
from .errors import InputError

SPAWN_COLUMNS = ["x", "y", "yaw"]
STRATEGIES = ("random", "flat", "edges")
# no spawn within this many metres of a hole of a DEM (terrain.fill_holes): the robot's
# footprint reaches 0.71 m behind its pose sensor, whatever its yaw
HOLE_CLEARANCE = 0.75  # m
# random spawns on a map with holes are drawn in rounds until enough land clear of them
MAX_DRAW_ROUNDS = 100

log = logging.getLogger(__name__)


def clear_of_holes(holes: np.ndarray, resolution: float, clearance: float = HOLE_CLEARANCE) -> np.ndarray:
    """True at the pixels farther than ``clearance`` metres from every hole pixel."""
    import cv2

    distance = cv2.distanceTransform((~np.asarray(holes, dtype=bool)).astype(np.uint8), cv2.DIST_L2, 5)
    return distance * resolution > clearance


def random_spawns(shape, resolution: float, runs: int, margin: float, seed: int, holes=None) -> pd.DataFrame:
    """``runs`` poses uniform in the map shrunk by ``margin`` metres on every side; with
    ``holes`` (a bool mask), only poses :func:`clear_of_holes`, drawn in rounds of ``runs`` from
    the same generator until enough are (without holes: the first round, as ever)."""
    rng = np.random.default_rng(seed)
    rows, cols = shape
    m = margin / resolution
    if 2 * m >= min(rows, cols) - 1:
        raise InputError(f"spawn margin {margin} m leaves no room on a {rows}x{cols} px map")
    clear = None if holes is None or not np.any(holes) else clear_of_holes(holes, resolution)
    kept, drawn = [], 0
    for _ in range(MAX_DRAW_ROUNDS):
        row = rng.uniform(m, rows - 1 - m, runs)
        col = rng.uniform(m, cols - 1 - m, runs)
        yaw = rng.uniform(0.0, 2 * np.pi, runs)  # a separate draw: independent of position
        drawn += runs
        if clear is not None:
            ok = clear[np.rint(row).astype(int), np.rint(col).astype(int)]
            row, col, yaw = row[ok], col[ok], yaw[ok]
        kept.append(np.stack([row, col, yaw], axis=1))
        if sum(map(len, kept)) >= runs:
            break
    poses = np.concatenate(kept)
    if len(poses) < runs:
        raise InputError(f"only {len(poses)} of {drawn} random spawns lie {HOLE_CLEARANCE} m clear of a hole")
    if clear is not None:
        log.info(
            "random spawns: %d of %d drawn lay within %g m of a hole, left out",
            drawn - len(poses),
            drawn,
            HOLE_CLEARANCE,
        )
    row, col, yaw = poses[:runs].T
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
    holes=None,
) -> pd.DataFrame:
    """``runs`` poses on flat ground: K-Means (k = runs) over the flat candidates, the member
    of each cluster nearest its centre; yaw uniform and independent. With ``holes`` (a bool
    mask), only candidates :func:`clear_of_holes`."""
    candidates = flat_candidates(heights, resolution, window, tolerance, margin)
    if holes is not None and np.any(holes):
        clear = clear_of_holes(holes, resolution)[candidates[:, 0], candidates[:, 1]]
        log.info(
            "flat spawns: %d of %d flat positions within %g m of a hole, left out",
            (~clear).sum(),
            len(candidates),
            HOLE_CLEARANCE,
        )
        candidates = candidates[clear]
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


def edge_pixels(heights: np.ndarray, resolution: float, rise: float = 0.03, reach: float = 0.06) -> np.ndarray:
    """True where the heights within ``reach`` metres (a foot's length) span more than
    ``rise`` metres: the edges of steps, walls, holes and rocks, and slopes steeper than
    about atan(rise / reach)."""
    import cv2

    size = max(3, int(round(reach / resolution)) | 1)
    kernel = np.ones((size, size), np.uint8)
    heights = heights.astype(np.float32)
    return cv2.dilate(heights, kernel) - cv2.erode(heights, kernel) > rise


def edge_spawns(
    heights: np.ndarray,
    resolution: float,
    runs: int,
    margin: float,
    seed: int,
    holes=None,
    rise: float = 0.03,
    approach=(0.3, 1.2),
) -> pd.DataFrame:
    """``runs`` poses ``approach`` metres (uniform) before a pixel drawn uniformly among the
    :func:`edge_pixels`, facing it at a uniform yaw: every side of every obstacle alike.
    Poses outside the ``margin`` or near ``holes`` are drawn again, in rounds; a map without
    edges gets :func:`random_spawns` (logged)."""
    rng = np.random.default_rng(seed)
    rows, cols = heights.shape
    m = margin / resolution
    if 2 * m >= min(rows, cols) - 1:
        raise InputError(f"spawn margin {margin} m leaves no room on a {rows}x{cols} px map")
    edges = np.argwhere(edge_pixels(heights, resolution, rise))
    if len(edges) == 0:
        log.info("edge spawns: no edge of more than %g m on the map; random spawns instead", rise)
        return random_spawns(heights.shape, resolution, runs, margin, seed, holes)
    clear = None if holes is None or not np.any(holes) else clear_of_holes(holes, resolution)
    kept = []
    for _ in range(MAX_DRAW_ROUNDS):
        target = edges[rng.integers(len(edges), size=runs)].astype(float)
        yaw = rng.uniform(0.0, 2 * np.pi, runs)
        distance = rng.uniform(*approach, runs) / resolution
        # yaw 0 faces east (+column), and north is -row (traversability.frames)
        row, col = target[:, 0] + distance * np.sin(yaw), target[:, 1] - distance * np.cos(yaw)
        ok = (row >= m) & (row <= rows - 1 - m) & (col >= m) & (col <= cols - 1 - m)
        if clear is not None:
            ok[ok] = clear[np.rint(row[ok]).astype(int), np.rint(col[ok]).astype(int)]
        kept.append(np.stack([row[ok], col[ok], yaw[ok]], axis=1))
        if sum(map(len, kept)) >= runs:
            break
    poses = np.concatenate(kept)
    if len(poses) < runs:
        raise InputError(f"only {len(poses)} edge spawns fit inside the margin and clear of holes")
    row, col, yaw = poses[:runs].T
    x, y = frames.pixel_to_world(row, col, heights.shape, resolution)
    return pd.DataFrame({"x": x, "y": y, "yaw": yaw})


def make_spawns(
    strategy: str,
    heights: np.ndarray,
    resolution: float,
    runs: int,
    margin: float,
    seed: int,
    source: str = "heightmap",
    holes=None,
    **options,
) -> pd.DataFrame:
    """Spawn poses (x, y, yaw) by ``strategy``, none near ``holes`` (a bool mask, None: no
    holes); errors name ``source``."""
    try:
        if strategy == "random":
            return random_spawns(heights.shape, resolution, runs, margin, seed, holes)
        if strategy == "flat":
            return flat_spawns(heights, resolution, runs, margin, seed, holes=holes, **options)
        if strategy == "edges":
            return edge_spawns(heights, resolution, runs, margin, seed, holes=holes, **options)
    except InputError as error:
        raise InputError(f"{source}: {error}") from None
    raise InputError(f"unknown spawn strategy {strategy!r} (known: {', '.join(STRATEGIES)})")
