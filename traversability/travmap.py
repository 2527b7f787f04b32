"""Traversability over a whole map: the model's probability at many poses of one heightmap.

Conventions (see :mod:`traversability.frames` and :mod:`traversability.patches`):

* heading ``k`` of ``headings`` has yaw ``k * 2 pi / headings`` radians, 0 = east,
  counter-clockwise (heading 1 of 4 faces north, i.e. towards row 0);
* a pose is the robot's pose sensor at the centre of map pixel (row, col);
* a pose *fits* when its whole patch square lies inside the map, so no height is made up by
  edge replication; poses that do not fit get NaN.

:func:`traversability_map` evaluates a strided grid of poses (``probability[k, i, j]`` for
pixel ``(rows[i], cols[j])``); :func:`fill_pixels` spreads it to every pixel of the map, and
:func:`orientation_free` takes the minimum over headings.

Inference is the cost (convolutions at over 100 GFLOP/s a core); it runs in
:func:`traversability.inference.predict_poses`. This module holds the map's geometry: which
poses fit, the grids, the filling, the orientation-free minimum and the saved file.
"""

from __future__ import annotations

import logging
import math
import time

import numpy as np

from .inference import predict_poses, target_device
from .io import atomic_path
from .patches import Cropper, PatchGeometry
from .precision import resolve as resolve_precision

# tolerance in pixels on the fit test: a patch edge that touches the map edge up to float
# error (cos(pi / 2) is 6e-17, not 0) still fits
FIT_TOLERANCE = 1e-6

log = logging.getLogger(__name__)


def heading_yaws(headings: int) -> np.ndarray:
    """Yaw (radians) of each heading: ``k * 2 pi / headings``, counter-clockwise from east."""
    if headings < 1:
        raise ValueError(f"headings must be at least 1, got {headings}")
    return np.arange(headings) * 2 * np.pi / headings


def evaluation_grid(shape, stride: int) -> tuple[np.ndarray, np.ndarray]:
    """Pixel rows and columns evaluated at ``stride``: every ``stride``-th pixel, starting at
    ``stride // 2`` so that the grid sits centred in its cells."""
    if stride < 1:
        raise ValueError(f"stride must be at least 1 px, got {stride}")
    return np.arange(stride // 2, shape[0], stride), np.arange(stride // 2, shape[1], stride)


def patch_corners(geometry: PatchGeometry, yaw: float) -> tuple[np.ndarray, np.ndarray]:
    """(row, col) offsets in pixels of the four corners of the patch square from the pose,
    at heading ``yaw``. The patch reaches ``behind`` metres back and ``size * resolution -
    behind`` forward (its true extent, which rounding of ``size`` makes differ from ``ahead``
    by up to half a pixel), and ``size / 2`` px to either side."""
    res = geometry.resolution
    forward = (
        np.array(
            [
                -geometry.behind,
                -geometry.behind,
                geometry.size * res - geometry.behind,
                geometry.size * res - geometry.behind,
            ]
        )
        / res
    )
    left = np.array([-1.0, 1.0, -1.0, 1.0]) * geometry.size / 2
    c, s = math.cos(yaw), math.sin(yaw)
    # world x east = col, y north = -row
    return -(forward * s + left * c), forward * c - left * s


def fit_limits(geometry: PatchGeometry, shape, yaw: float) -> tuple[float, float, float, float]:
    """(row_min, row_max, col_min, col_max): the poses (fractional pixels) whose patch lies
    inside the map at heading ``yaw`` form exactly this box, since each corner's constraint
    is separable in row and column."""
    d_row, d_col = patch_corners(geometry, yaw)
    rows, cols = shape
    return (
        -0.5 - d_row.min() - FIT_TOLERANCE,
        rows - 0.5 - d_row.max() + FIT_TOLERANCE,
        -0.5 - d_col.min() - FIT_TOLERANCE,
        cols - 0.5 - d_col.max() + FIT_TOLERANCE,
    )


def patch_fits(geometry: PatchGeometry, shape, rows, cols, yaw: float) -> np.ndarray:
    """True where the whole patch of the pose at (rows, cols) px, heading ``yaw``, lies inside
    the map of ``shape``."""
    row_min, row_max, col_min, col_max = fit_limits(geometry, shape, yaw)
    rows, cols = np.asarray(rows), np.asarray(cols)
    return (rows >= row_min) & (rows <= row_max) & (cols >= col_min) & (cols <= col_max)


def fitting_pixels(geometry: PatchGeometry, shape, yaw: float) -> tuple[int, int, int, int]:
    """(r0, r1, c0, c1): the pixels of the map of ``shape`` whose patch fits at heading
    ``yaw`` are rows r0..r1 and columns c0..c1, both ends included (empty when r0 > r1 or
    c0 > c1): the integer part of the box of :func:`fit_limits`."""
    row_min, row_max, col_min, col_max = fit_limits(geometry, shape, yaw)
    return (
        max(math.ceil(row_min), 0),
        min(math.floor(row_max), shape[0] - 1),
        max(math.ceil(col_min), 0),
        min(math.floor(col_max), shape[1] - 1),
    )


def fits_somewhere(geometry: PatchGeometry, shape, yaw: float) -> bool:
    """True when some pixel centre of the map of ``shape`` has its whole patch inside the map
    at heading ``yaw``."""
    r0, r1, c0, c1 = fitting_pixels(geometry, shape, yaw)
    return r0 <= r1 and c0 <= c1


def traversability_map(
    model,
    meta: dict,
    heights: np.ndarray,
    resolution: float,
    headings: int = 4,
    stride: int = 5,
    batch_size: int = 256,
    device=None,
    workers: int | None = None,
    precision: str = "float32",
    compile: bool = False,
    source: str = "heightmap",
) -> dict:
    """Probabilities on the strided grid of poses of one map, for every heading.

    ``heights``: (rows, cols) metres, row 0 north, at ``resolution`` m/px (must equal the
    model's, ``meta["patch"]["resolution"]``). Returns a dict with

    * ``probability``: float32 (headings, len(rows), len(cols)); ``[k, i, j]`` is the
      probability of traversing from the pose at pixel (rows[i], cols[j]) facing heading k,
      NaN where the patch does not fit in the map;
    * ``rows``, ``cols``: the grid's pixel rows and columns (see :func:`evaluation_grid`);
    * ``yaws``: radians of each heading; ``resolution``: m/px; ``stride``: px.

    Raises InputError naming ``source`` for a resolution that differs from the model's or a
    map smaller than one patch. See :func:`traversability.inference.predict_poses` for the
    other arguments (``device``: default where the model's parameters are).
    """
    if meta.get("task", "classification") != "classification":
        raise ValueError(f"traversability_map needs a classification model, not a {meta['task']} one")
    geometry = PatchGeometry.from_dict(meta["patch"])
    cropper = Cropper(heights, resolution, geometry, source=source)
    grid_rows, grid_cols = evaluation_grid(np.shape(heights), stride)
    yaws = heading_yaws(headings)
    rr, cc = np.meshgrid(grid_rows, grid_cols, indexing="ij")
    # every fitting pose of every heading in one list, so that batches stay full
    where = [np.argwhere(patch_fits(geometry, np.shape(heights), rr, cc, yaw)) for yaw in yaws]
    heading = np.concatenate([np.full(len(w), k) for k, w in enumerate(where)]).astype(int)
    cells = np.concatenate(where).reshape(-1, 2)
    where = target_device(model, device)
    log.info(
        "%s: %d patches (%d headings, stride %d px) on %s in %s%s",
        source,
        len(cells),
        headings,
        stride,
        where,
        resolve_precision(precision, where),
        ", compiled" if compile else "",
    )
    start = time.perf_counter()
    values = predict_poses(
        model,
        cropper,
        grid_rows[cells[:, 0]],
        grid_cols[cells[:, 1]],
        yaws[heading],
        batch_size=batch_size,
        device=device,
        workers=workers,
        precision=precision,
        compile=compile,
    )
    seconds = time.perf_counter() - start
    log.info("%s: done in %.1f s (%.0f patches/s)", source, seconds, len(cells) / max(seconds, 1e-9))
    probability = np.full((headings, len(grid_rows), len(grid_cols)), np.nan, dtype=np.float32)
    probability[heading, cells[:, 0], cells[:, 1]] = values
    return {
        "probability": probability,
        "rows": grid_rows,
        "cols": grid_cols,
        "yaws": yaws,
        "resolution": np.float64(resolution),
        "stride": np.int64(stride),
        "shape": np.asarray(heights.shape, dtype=np.int64),
    }


def _nearest(grid: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Index into the sorted, non-empty ``grid`` of the element nearest each of ``values``
    (ties go to the lower one)."""
    if len(grid) == 1:
        return np.zeros(len(values), dtype=int)
    upper = np.clip(np.searchsorted(grid, values), 1, len(grid) - 1)
    take_lower = values - grid[upper - 1] <= grid[upper] - values
    return np.where(take_lower, upper - 1, upper)


def fill_pixels(result: dict, geometry: PatchGeometry, shape) -> np.ndarray:
    """The strided ``result`` of :func:`traversability_map` spread to every pixel of the map
    of ``shape``: float32 (headings, rows, cols), ``[k, r, c]`` for the pose at pixel (r, c)
    facing heading k. A pixel whose patch fits takes the value of the nearest evaluated pose
    that fits (the poses that fit form a box, so the nearest is found per axis); the others
    are NaN, as is a heading whose fitting box holds no grid pose."""
    probability = np.asarray(result["probability"])
    grid_rows, grid_cols = np.asarray(result["rows"]), np.asarray(result["cols"])
    out = np.full((probability.shape[0], *shape), np.nan, dtype=np.float32)
    for k, yaw in enumerate(np.asarray(result["yaws"], dtype=float)):
        row_min, row_max, col_min, col_max = fit_limits(geometry, shape, yaw)
        r0, r1, c0, c1 = fitting_pixels(geometry, shape, yaw)
        inside_rows = np.flatnonzero((grid_rows >= row_min) & (grid_rows <= row_max))
        inside_cols = np.flatnonzero((grid_cols >= col_min) & (grid_cols <= col_max))
        if r0 > r1 or c0 > c1 or len(inside_rows) == 0 or len(inside_cols) == 0:
            continue
        i = inside_rows[_nearest(grid_rows[inside_rows], np.arange(r0, r1 + 1))]
        j = inside_cols[_nearest(grid_cols[inside_cols], np.arange(c0, c1 + 1))]
        out[k, r0 : r1 + 1, c0 : c1 + 1] = probability[k][np.ix_(i, j)]
    return out


def orientation_free(probability: np.ndarray) -> np.ndarray:
    """Minimum over headings (axis 0) of (headings, rows, cols): the probability of traversing
    whatever the heading. NaN where any heading is NaN: the worst case is unknown there."""
    return np.min(probability, axis=0)


def orientation_free_map(
    model, meta: dict, heights: np.ndarray, resolution: float, headings: int = 32, stride: int = 10, **options
) -> dict:
    """The orientation-free map of Chavez-Garcia et al.: the minimum probability over
    ``headings`` evenly spread headings (32 in their work), on the grid of ``stride`` px.

    Returns ``free_probability`` float32 (len(rows), len(cols)), NaN where the patch of some
    heading does not fit, with its grid ``free_rows``, ``free_cols``, ``free_stride`` and
    ``free_headings``: the keys under which :func:`save_travmap` stores it beside a
    :func:`traversability_map` result. ``options`` go to :func:`traversability_map`."""
    result = traversability_map(model, meta, heights, resolution, headings=headings, stride=stride, **options)
    return {
        "free_probability": orientation_free(result["probability"]),
        "free_rows": result["rows"],
        "free_cols": result["cols"],
        "free_stride": np.int64(stride),
        "free_headings": np.int64(headings),
    }


def free_view(result: dict) -> dict:
    """The orientation-free map of a saved travmap as a one-heading result
    (``probability`` (1, rows, cols), ``rows``, ``cols``, ``stride``, ``resolution``, ``yaws`` [0]) and
    ``headings``, the number of headings it is the minimum of: the stored 32-heading map
    (:func:`orientation_free_map`) when there is one, else the minimum over the result's own
    headings."""
    if "free_probability" in result:
        minimum, rows, cols = result["free_probability"], result["free_rows"], result["free_cols"]
        stride, headings = result["free_stride"], int(result["free_headings"])
    else:
        probability = np.asarray(result["probability"])
        minimum, rows, cols = orientation_free(probability), result["rows"], result["cols"]
        stride, headings = result.get("stride", 1), probability.shape[0]
    return {
        "probability": np.asarray(minimum)[None],
        "rows": rows,
        "cols": cols,
        "stride": stride,
        "resolution": result["resolution"],
        "yaws": np.zeros(1),
        "headings": headings,
    }


def save_travmap(path, result: dict) -> None:
    with atomic_path(path) as tmp:
        np.savez_compressed(tmp, **result)
