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

Inference is the cost (convolutions at over 100 GFLOP/s a core); it runs in one of two
engines, picked by ``engine``: :func:`traversability.dense.dense_poses` (a heading's whole map
in one pass) for a network made for it (:func:`traversability.dense.dense_capable`), else
:func:`traversability.inference.predict_poses` (a patch per pose). This module holds the map's
geometry: which poses fit, the grids, the filling, the orientation-free minimum and the saved
file.
"""

from __future__ import annotations

import logging
import math
import time

import numpy as np

from .dense import dense_capable, dense_poses
from .errors import InputError
from .inference import predict_poses, target_device
from .io import atomic_path
from .patches import Cropper, PatchGeometry, hole_touched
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


ENGINES = ("auto", "dense", "patches")


def pick_engine(model, engine: str = "auto") -> str:
    """``dense`` or ``patches``: the engine that runs ``model`` over a map. ``auto``: the dense
    engine where the model has a dense evaluation (a dense network, or an ensemble of them),
    else a patch per pose; ``dense`` for a model without one is a ValueError."""
    if engine not in ENGINES:
        raise ValueError(f"engine must be one of {', '.join(ENGINES)}, got {engine!r}")
    capable = dense_capable(model)
    if engine == "dense" and not capable:
        raise ValueError(f"{type(model).__name__} has no dense evaluation; use the per-patch engine")
    return "dense" if engine == "dense" or (engine == "auto" and capable) else "patches"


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
    engine: str = "auto",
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
    map smaller than one patch. ``engine``: see :func:`pick_engine` (the dense engine takes no
    ``batch_size``, ``workers`` or ``compile``; it gives NaN for a pose whose patch reads a NaN
    height, a hole). See :func:`traversability.inference.predict_poses` for the other
    arguments (``device``: default where the model's parameters are).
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
    engine = pick_engine(model, engine)
    log.info(
        "%s: %d patches (%d headings, stride %d px) on %s in %s%s, %s engine",
        source,
        len(cells),
        headings,
        stride,
        where,
        resolve_precision(precision, where),
        ", compiled" if compile and engine == "patches" else "",
        engine,
    )
    start = time.perf_counter()
    if engine == "dense":
        values = dense_poses(
            model,
            geometry,
            heights,
            grid_rows[cells[:, 0]],
            grid_cols[cells[:, 1]],
            yaws[heading],
            device=device,
            precision=precision,
        )
    else:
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


def fill_pixels(result: dict, geometry: PatchGeometry, shape, window=None) -> np.ndarray:
    """The strided ``result`` of :func:`traversability_map` spread to every pixel of the map
    of ``shape``: float32 (headings, rows, cols), ``[k, r, c]`` for the pose at pixel (r, c)
    facing heading k. A pixel whose patch fits takes the value of the nearest evaluated pose
    that fits (the poses that fit form a box, so the nearest is found per axis); the others
    are NaN, as is a heading whose fitting box holds no grid pose.

    ``window``: (r0, r1, c0, c1), only the pixels of rows r0..r1-1 and columns c0..c1-1,
    returned as (headings, r1 - r0, c1 - c0); ``result`` then needs only the grid poses within
    one stride of the window (the nearest fitting pose of a fitting pixel is never farther),
    which is how :func:`tiled_traversability` fills a tile exactly as the whole map."""
    probability = np.asarray(result["probability"])
    grid_rows, grid_cols = np.asarray(result["rows"]), np.asarray(result["cols"])
    w_r0, w_r1, w_c0, w_c1 = window if window is not None else (0, shape[0], 0, shape[1])
    out = np.full((probability.shape[0], w_r1 - w_r0, w_c1 - w_c0), np.nan, dtype=np.float32)
    for k, yaw in enumerate(np.asarray(result["yaws"], dtype=float)):
        row_min, row_max, col_min, col_max = fit_limits(geometry, shape, yaw)
        r0, r1, c0, c1 = fitting_pixels(geometry, shape, yaw)
        r0, r1, c0, c1 = max(r0, w_r0), min(r1, w_r1 - 1), max(c0, w_c0), min(c1, w_c1 - 1)
        inside_rows = np.flatnonzero((grid_rows >= row_min) & (grid_rows <= row_max))
        inside_cols = np.flatnonzero((grid_cols >= col_min) & (grid_cols <= col_max))
        if r0 > r1 or c0 > c1 or len(inside_rows) == 0 or len(inside_cols) == 0:
            continue
        i = inside_rows[_nearest(grid_rows[inside_rows], np.arange(r0, r1 + 1))]
        j = inside_cols[_nearest(grid_cols[inside_cols], np.arange(c0, c1 + 1))]
        out[k, r0 - w_r0 : r1 - w_r0 + 1, c0 - w_c0 : c1 - w_c0 + 1] = probability[k][np.ix_(i, j)]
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


# -- maps of any size: tile by tile ------------------------------------------------------

DEFAULT_TILE = 1024  # px; a tile's crop window, patches and outputs stay within ~100 MB
PROGRESS_SECONDS = 10.0  # at most one progress line this often (and one per tile at the end)


def tile_windows(shape, tile: int):
    """(r0, r1, c0, c1) of the tiles of ``tile`` x ``tile`` px covering a map of ``shape``, row
    by row from the north-west; the last row and column of tiles are smaller."""
    if tile < 1:
        raise ValueError(f"tile must be at least 1 px, got {tile}")
    for r0 in range(0, shape[0], tile):
        for c0 in range(0, shape[1], tile):
            yield r0, min(r0 + tile, shape[0]), c0, min(c0 + tile, shape[1])


def crop_reach(geometry: PatchGeometry) -> int:
    """Pixels around a pose that a crop of its patch may read (:class:`Cropper`'s window)."""
    reach = math.hypot(max(geometry.behind, geometry.ahead) / geometry.resolution, geometry.size / 2)
    return int(math.ceil(reach)) + 2


def tiled_traversability(
    model,
    meta: dict,
    source,
    headings: int = 4,
    stride: int = 5,
    free_headings: int | None = None,
    tile: int = DEFAULT_TILE,
    on_tile=None,
    batch_size: int = 256,
    device=None,
    workers: int | None = None,
    precision: str = "float32",
    compile: bool = False,
    engine: str = "auto",
    progress=None,
) -> dict:
    """Traversability of a map of any size, tile by tile, in memory that does not grow with it.

    ``source``: the map on the model's grid, with ``shape`` (rows, cols), ``resolution`` (m/px,
    the model's), ``name`` and ``read(r0, r1, c0, c1)`` -> float32 metres of those rows and
    columns, NaN on holes. For every tile of :func:`tile_windows`, ``on_tile(window,
    probability, minimum, heights)`` receives ``window`` (r0, r1, c0, c1), ``probability``
    float32 (headings, r1 - r0, c1 - c0) filled to every pixel as :func:`fill_pixels` fills the
    whole map, ``minimum`` (r1 - r0, c1 - c0) the orientation-free minimum (over
    ``free_headings`` headings when given, else over ``headings``; NaN where any is) and the
    tile's ``heights``. The answers equal the untiled map's exactly: each tile evaluates the
    grid poses within one stride of it, cropped from a window of heights that holds every pixel
    their patches read.

    Holes: a pose whose patch reads a hole pixel is not evaluated (NaN), so at stride 1 no pixel
    whose patch touches a hole has a value; at stride S a pixel takes its nearest evaluated
    pose's value as ever (NaN when that pose's patch touches a hole).

    Returns a summary: ``patches`` (evaluated grid poses, each counted once however many tiles
    evaluated it), ``hole_patches`` (grid poses left out for touching a hole), ``holes``
    (hole pixels), ``tiles``, ``seconds``, ``yaws``, ``free_yaws``. Progress lines with the
    share done and an ETA are logged at INFO; ``progress(pixels)``, when given, is called after
    each tile with the pixels it covered (a progress bar's update). Other arguments (``engine``
    among them): see :func:`traversability_map`.
    """
    if meta.get("task", "classification") != "classification":
        raise ValueError(f"tiled_traversability needs a classification model, not a {meta['task']} one")
    geometry = PatchGeometry.from_dict(meta["patch"])
    shape = tuple(int(n) for n in source.shape)
    if min(shape) < geometry.size:
        raise InputError(
            f"{source.name}: heightmap of {shape[0]}x{shape[1]} px is smaller than one patch ({geometry.size} px)"
        )
    yaws = heading_yaws(headings)
    free_yaws = heading_yaws(free_headings) if free_headings else yaws
    every_yaw = np.concatenate([yaws, free_yaws]) if free_headings else yaws
    grid_rows, grid_cols = evaluation_grid(shape, stride)
    reach = crop_reach(geometry)
    where = target_device(model, device)
    engine = pick_engine(model, engine)
    windows = list(tile_windows(shape, tile))
    log.info(
        "%s: %dx%d px in %d tiles of up to %d px, %d headings%s, stride %d px, on %s in %s%s, %s engine",
        source.name,
        *shape,
        len(windows),
        tile,
        headings,
        f" (+{free_headings} for the orientation-free minimum)" if free_headings else "",
        stride,
        where,
        resolve_precision(precision, where),
        ", compiled" if compile and engine == "patches" else "",
        engine,
    )
    summary = {"patches": 0, "hole_patches": 0, "holes": 0, "tiles": len(windows), "yaws": yaws, "free_yaws": free_yaws}
    start = last_line = time.perf_counter()
    done_pixels = 0
    for number, (r0, r1, c0, c1) in enumerate(windows, 1):
        # the grid poses within one stride of the tile: every pose fill_pixels may take
        rows = grid_rows[(grid_rows >= r0 - stride) & (grid_rows < r1 + stride)]
        cols = grid_cols[(grid_cols >= c0 - stride) & (grid_cols < c1 + stride)]
        w_r0, w_r1 = max(int(rows[0]) - reach, 0), min(int(rows[-1]) + reach + 1, shape[0])
        w_c0, w_c1 = max(int(cols[0]) - reach, 0), min(int(cols[-1]) + reach + 1, shape[1])
        heights = np.asarray(source.read(w_r0, w_r1, w_c0, w_c1), dtype=np.float32)
        holes = ~np.isfinite(heights)
        summary["holes"] += int(holes[r0 - w_r0 : r1 - w_r0, c0 - w_c0 : c1 - w_c0].sum())
        rr, cc = np.meshgrid(rows, cols, indexing="ij")
        poses = [np.argwhere(patch_fits(geometry, shape, rr, cc, yaw)) for yaw in every_yaw]
        heading = np.concatenate([np.full(len(p), k) for k, p in enumerate(poses)]).astype(int)
        cells = np.concatenate(poses).reshape(-1, 2)
        pose_rows, pose_cols = rows[cells[:, 0]].astype(float), cols[cells[:, 1]].astype(float)
        own = (pose_rows >= r0) & (pose_rows < r1) & (pose_cols >= c0) & (pose_cols < c1)
        keep = np.ones(len(cells), dtype=bool)
        values = np.full(len(cells), np.nan, dtype=np.float32)
        # a tile without a fitting pose (at the map's edge) may have a window smaller than a patch
        if len(cells) and engine == "dense":
            values = dense_poses(
                model,
                geometry,
                heights,
                pose_rows - w_r0,
                pose_cols - w_c0,
                every_yaw[heading],
                device=device,
                precision=precision,
            )
            keep = np.isfinite(values)  # NaN: the patch reads a hole
        elif len(cells):
            if holes.any():
                hole_cropper = Cropper(holes.astype(np.float32), geometry.resolution, geometry, source=source.name)
                keep = ~hole_touched(hole_cropper, pose_rows - w_r0, pose_cols - w_c0, every_yaw[heading])
            # holes get a finite stand-in: no evaluated patch reads one (hole_touched), and a pixel
            # the warp does not read weighs 0, which a NaN would still turn into NaN
            filled = np.where(holes, np.float32(0), heights)
            values[keep] = predict_poses(
                model,
                Cropper(filled, geometry.resolution, geometry, source=source.name),
                pose_rows[keep] - w_r0,
                pose_cols[keep] - w_c0,
                every_yaw[heading[keep]],
                batch_size=batch_size,
                device=device,
                workers=workers,
                precision=precision,
                compile=compile,
            )
        summary["patches"] += int((keep & own).sum())
        summary["hole_patches"] += int((~keep & own).sum())
        grid = np.full((len(every_yaw), len(rows), len(cols)), np.nan, dtype=np.float32)
        grid[heading, cells[:, 0], cells[:, 1]] = values
        window = (r0, r1, c0, c1)
        result = {"probability": grid[:headings], "rows": rows, "cols": cols, "yaws": yaws}
        probability = fill_pixels(result, geometry, shape, window)
        if free_headings:
            free = {"probability": grid[headings:], "rows": rows, "cols": cols, "yaws": free_yaws}
            minimum = orientation_free(fill_pixels(free, geometry, shape, window))
        else:
            minimum = orientation_free(probability)
        if on_tile is not None:
            on_tile(window, probability, minimum, heights[r0 - w_r0 : r1 - w_r0, c0 - w_c0 : c1 - w_c0])
        del grid, probability, minimum, heights, values
        release_freed_memory()
        done_pixels += (r1 - r0) * (c1 - c0)
        if progress is not None:
            progress((r1 - r0) * (c1 - c0))
        now = time.perf_counter()
        if now - last_line >= PROGRESS_SECONDS or number == len(windows):
            last_line, share = now, done_pixels / (shape[0] * shape[1])
            log.info(
                "%s: tile %d/%d (%.0f %%), %d patches, %.0f patches/s, %s left",
                source.name,
                number,
                len(windows),
                100 * share,
                summary["patches"],
                summary["patches"] / max(now - start, 1e-9),
                _duration((now - start) * (1 - share) / share),
            )
    summary["seconds"] = time.perf_counter() - start
    return summary


def release_freed_memory() -> None:
    """Hand the memory freed since the last call back to the system (glibc's ``malloc_trim``;
    nothing elsewhere). A tile's arrays and the workers' batches are freed at its end, but
    glibc keeps the freed pages of its heaps resident: over a few million patches the resident
    memory crept up by 0.2 GiB before levelling off, so a larger map peaked higher."""
    global _MALLOC_TRIM
    if _MALLOC_TRIM is None:
        import ctypes
        import ctypes.util

        try:
            _MALLOC_TRIM = ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6").malloc_trim
        except (OSError, AttributeError):  # not glibc: its allocator, its own policy
            _MALLOC_TRIM = False
    if _MALLOC_TRIM:
        _MALLOC_TRIM(0)


_MALLOC_TRIM = None  # glibc's malloc_trim once looked up; False where there is none


def _duration(seconds: float) -> str:
    return f"{seconds:.0f} s" if seconds < 120 else f"{seconds / 60:.1f} min"
