"""The dense engine: a heading's whole map in one pass of a network made for it.

For a :func:`dense_capable` model (a network with a ``dense`` evaluation, such as
:class:`~traversability.models.networks.DenseMicroResNet`, or an ensemble of them), the patch
of the pose at map pixel (r, c) facing yaw is a window of the map *rotated to the heading*:

* the map is turned so that the heading points to +column, exactly by quarter turns
  (``np.rot90``) for the four right-angle headings, by one bilinear ``cv2.warpAffine`` for the
  others;
* the patch's pose sensor sits at a fractional place (row ``size / 2 - 0.5``, column ``behind /
  resolution - 0.5``: for Krock 38.5 and 35), so the per-patch crops read the map between two
  pixel rows; the turned map is shifted by that fraction with the same ``cv2.warpAffine``
  interpolation (for Krock the mean of each pair of rows), after which every patch is a
  plain window of it;
* the network slid over it gives every window whose top-left pixel lies on its grid (5 px);
  poses of other residues get their own pass on a shifted map (shift-and-stitch), so a stride
  of 5 px costs one pass per heading, a stride of 1 px 25.

For the right-angle headings the answers are the per-patch engine's (``predict_poses`` on
``Cropper`` patches) up to float rounding: the same interpolated heights, windows instead of
crops, and no per-pose ground subtracted (the network ignores a constant offset). For the
other headings the turned map's grid does not pass through the map's pixels, so a pose's
answer is interpolated bilinearly between the four grid poses around it (on a grid of
``oblique_step`` px), which moves it by the probability's change over a few centimetres
(``tests/test_dense.py`` states the tolerance).

Holes (NaN heights): as in :func:`traversability.travmap.tiled_traversability`, a pose whose
patch reads a hole pixel with a non-zero interpolation weight gets NaN (``touched``); holes get
a finite stand-in first so that they spread no NaN through the convolutions. Memory stays
bounded: the network runs over blocks of at most ``block`` x ``block`` outputs, each read from
a window that overlaps its neighbours by one patch less one step.
"""

from __future__ import annotations

import math
import weakref

import cv2
import numpy as np
import torch

from .inference import _weights_version, prepared_model, target_device, torch_threads
from .models.networks import DenseLogits, dense_capable, dense_grid
from .patches import Cropper, PatchGeometry, hole_touched
from .precision import PRECISIONS
from .precision import resolve as resolve_precision

__all__ = ["dense_capable", "dense_grid", "dense_poses", "DEFAULT_BLOCK"]

DEFAULT_BLOCK = 96  # outputs a side per pass of the network: a 553 px window at 5 px, ~60 MB of activations
BLOCK_QUANTUM = 8  # a block's outputs a side are padded to a multiple of this (few shapes, few kernels)
RIGHT_ANGLE_TOLERANCE = 1e-9  # radians: a yaw this close to a multiple of pi / 2 is turned by np.rot90


def quarter_turns(yaw: float) -> int | None:
    """k in 0..3 when ``yaw`` is k quarter turns (counter-clockwise) up to float error, else None."""
    turns = yaw / (math.pi / 2)
    nearest = round(turns)
    return nearest % 4 if abs(turns - nearest) * math.pi / 2 < RIGHT_ANGLE_TOLERANCE else None


def _rot90_pixels(rows, cols, shape, k: int):
    """Where pixels (rows, cols) of an array of ``shape`` lie in ``np.rot90(array, -k)``
    (k clockwise quarter turns: heading k * 90 degrees then points to +column)."""
    rows, cols = np.asarray(rows), np.asarray(cols)
    h, w = shape
    for _ in range(k % 4):
        # np.rot90(a, -1)[i, j] = a[h - 1 - j, i]
        rows, cols, h, w = cols, h - 1 - rows, w, h
    return rows, cols


def _offsets(geometry: PatchGeometry) -> tuple[float, float, float, float]:
    """(row, col) of the pose sensor in its patch, and the fractions (phi_row, phi_col) in [0, 1)
    by which the turned map is shifted so that a patch's top-left corner falls on a pixel."""
    sensor_row, sensor_col = geometry.sensor_row, geometry.sensor_col
    return sensor_row, sensor_col, (-sensor_row) % 1.0, (-sensor_col) % 1.0


def _shifted(image: np.ndarray, phi_row: float, phi_col: float) -> np.ndarray:
    """``image`` resampled at (row + phi_row, col + phi_col) by the bilinear ``cv2.warpAffine``
    the crops use (weights in 1/32 px), dropping the last row / column it cannot fill."""
    if phi_row < 1e-9 and phi_col < 1e-9:
        return image
    h, w = image.shape
    rows, cols = h - (phi_row >= 1e-9), w - (phi_col >= 1e-9)
    matrix = np.array([[1.0, 0.0, phi_col], [0.0, 1.0, phi_row]])
    return cv2.warpAffine(
        image,
        matrix,
        (cols, rows),
        flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP,
        borderMode=cv2.BORDER_REPLICATE,
    )


def _box_any(mask: np.ndarray, size: int) -> np.ndarray:
    """True at (m, n) where ``mask[m : m + size, n : n + size]`` holds a True (an integral
    image): (H - size + 1, W - size + 1)."""
    table = np.zeros((mask.shape[0] + 1, mask.shape[1] + 1), dtype=np.int64)
    np.cumsum(np.cumsum(mask, axis=0, dtype=np.int64), axis=1, out=table[1:, 1:])
    total = table[size:, size:] - table[:-size, size:] - table[size:, :-size] + table[:-size, :-size]
    return total > 0


class _Runner:
    """The prepared dense network of a model and how to run it over a window of heights."""

    def __init__(self, model, size: int, device=None, precision: str = "float32", block: int = DEFAULT_BLOCK):
        if not dense_capable(model):
            raise ValueError(f"{type(model).__name__} has no dense evaluation (see traversability.dense)")
        self.device = target_device(model, device)
        precision = resolve_precision(precision, self.device)
        self.dtype = PRECISIONS[precision]
        self.net = _prepared(model, int(size), self.device, precision)
        self.size = int(size)
        self.stride, self.window = dense_grid(model)
        self.block = max(1, int(block))

    def scores(self, image: np.ndarray, needed=None) -> np.ndarray:
        """The probability of traversable, float32 (A, B), of every patch of ``image`` (H, W)
        whose top-left pixel is (stride a, stride b), A = (H - size) // stride + 1 (B alike),
        block by block; with ``needed`` (a, b) index arrays, only the blocks holding one of
        them are run (NaN elsewhere)."""
        size, stride, step = self.size, self.stride, self.block
        count = [(n - size) // stride + 1 for n in image.shape]
        out = np.full(count, np.nan, dtype=np.float32)
        if needed is None:
            blocks = [(a0, b0) for a0 in range(0, count[0], step) for b0 in range(0, count[1], step)]
        else:
            # the blocks that hold a needed output, marked on the grid of blocks (np.unique over
            # index pairs sorts them as bytes, which is slower)
            held = np.zeros([-(-n // step) for n in count], dtype=bool)
            held[needed[0] // step, needed[1] // step] = True
            blocks = [(int(i) * step, int(j) * step) for i, j in np.argwhere(held)]
        with torch.inference_mode():
            for a0, b0 in blocks:
                a1, b1 = min(a0 + step, count[0]), min(b0 + step, count[1])
                part = image[stride * a0 : stride * (a1 - 1) + size, stride * b0 : stride * (b1 - 1) + size]
                # padded (edge heights) to a multiple of BLOCK_QUANTUM outputs a side: oneDNN builds
                # its kernels anew for every input shape (0.2 to 0.7 s each here)
                shape = [max(min(step, -(-n // BLOCK_QUANTUM) * BLOCK_QUANTUM), n) for n in (a1 - a0, b1 - b0)]
                pad = [stride * (m - n) for m, n in zip(shape, (a1 - a0, b1 - b0))]
                if any(pad):
                    part = np.pad(part, ((0, pad[0]), (0, pad[1])), mode="edge")
                x = torch.from_numpy(np.ascontiguousarray(part))[None, None].to(self.device, self.dtype)
                logits = self.net(x.contiguous(memory_format=torch.channels_last)).float()
                probability = torch.softmax(logits, 1)[0, 1] if logits.shape[1] == 2 else logits[0, 0]
                out[a0:a1, b0:b1] = probability[: a1 - a0, : b1 - b0].cpu().numpy()
        return out

    def at_windows(self, image: np.ndarray, holes: np.ndarray | None, tops, lefts) -> np.ndarray:
        """Scores of the patches of ``image`` whose top-left pixels are (tops, lefts) (integer
        arrays, the patches inside ``image``), NaN where the patch holds a True of ``holes``:
        one pass of the network per residue of (tops, lefts) modulo the stride, over the blocks
        that hold one of them."""
        stride, size = self.stride, self.size
        out = np.full(len(tops), np.nan, dtype=np.float32)
        if len(tops) == 0:
            return out
        keys = (tops % stride) * stride + lefts % stride
        for key in np.unique(keys):
            pick = np.flatnonzero(keys == key)
            t, l_ = tops[pick], lefts[pick]
            t0, l0 = int(t.min()), int(l_.min())
            t1, l1 = int(t.max()), int(l_.max())
            a, b = (t - t0) // stride, (l_ - l0) // stride
            grid = self.scores(image[t0 : t1 + size, l0 : l1 + size], (a, b))
            values = grid[a, b]
            if holes is not None:
                touched = _box_any(holes[t0 : t1 + size, l0 : l1 + size], size)[t - t0, l_ - l0]
                values = np.where(touched, np.float32(np.nan), values)
            out[pick] = values
        return out


# prepared dense networks by model, for the settings and weights they were prepared for: a
# robot's loop calls the engine at 10 Hz, and preparing (a copy, tracing, folding) costs ~0.2 s
_PREPARED: weakref.WeakKeyDictionary = weakref.WeakKeyDictionary()


def _prepared(model, size: int, device, precision: str):
    version = _weights_version(model)
    key = (size, str(device), precision)
    cache = _PREPARED.setdefault(model, {})
    if key not in cache or cache[key][0] != version:
        cache[key] = (version, prepared_model(DenseLogits(model, size), device, precision))
    return cache[key][1]


def _prepare(heights: np.ndarray) -> tuple[np.ndarray, np.ndarray | None]:
    """Heights as float32 with a finite stand-in on the holes, offset to their median (the
    network ignores a constant: this keeps a DEM's hundreds of metres out of float32's
    rounding), and the hole mask (None without holes)."""
    heights = np.asarray(heights, dtype=np.float32)
    finite = np.isfinite(heights)
    if finite.all():
        return heights - np.float32(np.median(heights)), None
    reference = np.float32(np.median(heights[finite])) if finite.any() else np.float32(0)
    return np.where(finite, heights - reference, np.float32(0)), ~finite


def _right_angle(runner, geometry, heights, holes, rows, cols, k: int) -> np.ndarray:
    sensor_row, sensor_col, phi_row, phi_col = _offsets(geometry)
    turned = np.ascontiguousarray(np.rot90(heights, -k))
    image = _shifted(turned, phi_row, phi_col)
    mask = None
    if holes is not None:
        mask = _shifted(np.ascontiguousarray(np.rot90(holes, -k)).astype(np.float32), phi_row, phi_col) > 0
    r, c = _rot90_pixels(rows, cols, heights.shape, k)
    tops = np.rint(r - sensor_row - phi_row).astype(np.int64)
    lefts = np.rint(c - sensor_col - phi_col).astype(np.int64)
    return runner.at_windows(image, mask, tops, lefts)


def _oblique(runner, geometry, heights, holes, rows, cols, yaw: float, step: int) -> np.ndarray:
    """Poses at any yaw: the map turned by one warp onto a grid (a, b) whose rows run along
    the robot's left-right axis and columns along its heading, the network's outputs on a
    lattice of ``step`` px of it, and each pose's answer interpolated bilinearly from the four
    lattice poses around it (NaN when any of them is NaN)."""
    stride, size = runner.stride, runner.size
    sensor_row, sensor_col, _, _ = _offsets(geometry)
    c, s = math.cos(yaw), math.sin(yaw)
    # a map point at (row, col) = origin + a * lateral + b * forward, lateral = (c, s), forward = (-s, c)
    h, w = heights.shape
    corner_rows, corner_cols = np.array([-0.5, -0.5, h - 0.5, h - 0.5]), np.array([-0.5, w - 0.5, -0.5, w - 0.5])
    along_a = corner_rows * c + corner_cols * s
    along_b = -corner_rows * s + corner_cols * c
    margin = size + stride
    a_min, b_min = along_a.min() - margin, along_b.min() - margin
    rows_out = int(math.ceil(along_a.max() + margin - a_min)) + 1
    cols_out = int(math.ceil(along_b.max() + margin - b_min)) + 1
    origin_row = a_min * c - b_min * s
    origin_col = a_min * s + b_min * c
    # dst (x = b, y = a) -> src (x = col, y = row)
    matrix = np.array([[c, s, origin_col], [-s, c, origin_row]])

    def turn(image, border):
        return cv2.warpAffine(
            image, matrix, (cols_out, rows_out), flags=cv2.INTER_LINEAR | cv2.WARP_INVERSE_MAP, **border
        )

    image = turn(heights, {"borderMode": cv2.BORDER_REPLICATE})
    mask = None
    if holes is not None:
        mask = turn(holes.astype(np.float32), {"borderMode": cv2.BORDER_REPLICATE}) > 0
    rows, cols = np.asarray(rows, dtype=float), np.asarray(cols, dtype=float)
    # each pose's top-left corner in the turned image, in lattice units of step px
    a = (rows * c + cols * s - a_min - sensor_row) / step
    b = (-rows * s + cols * c - b_min - sensor_col) / step
    a0, b0 = np.floor(a).astype(np.int64), np.floor(b).astype(np.int64)
    fa, fb = (a - a0).astype(np.float32), (b - b0).astype(np.float32)
    corners = [(0, 0), (0, 1), (1, 0), (1, 1)]
    tops = np.concatenate([(a0 + da) * step for da, _ in corners])
    lefts = np.concatenate([(b0 + db) * step for _, db in corners])
    # one evaluation per distinct corner: unique over one integer key (lefts < cols_out), not
    # over index pairs (np.unique with an axis sorts rows as bytes, several times slower)
    unique, inverse = np.unique(tops * cols_out + lefts, return_inverse=True)
    values = runner.at_windows(image, mask, unique // cols_out, unique % cols_out)[inverse].reshape(4, -1)
    weights = np.stack([(1 - fa) * (1 - fb), (1 - fa) * fb, fa * (1 - fb), fa * fb])
    finite = np.isfinite(values)
    out = np.where(finite.all(axis=0), (np.where(finite, values, 0) * weights).sum(axis=0), np.nan)
    near = np.flatnonzero(~finite.all(axis=0))
    if holes is not None and len(near):
        # near a hole: NaN exactly for the poses whose own patch reads one (the per-patch
        # engine's test); the others take the lattice poses around them that read none,
        # their weights renormalised (NaN when those weigh nothing)
        cropper = Cropper(holes.astype(np.float32), geometry.resolution, geometry)
        near = near[~hole_touched(cropper, rows[near], cols[near], np.full(len(near), yaw))]
        kept = np.where(finite[:, near], weights[:, near], 0)
        total = kept.sum(axis=0)
        blend = (np.where(finite[:, near], values[:, near], 0) * kept).sum(axis=0)
        out[near] = np.where(total > 0, blend / np.where(total > 0, total, 1), np.nan)
    return out.astype(np.float32)


def dense_poses(
    model,
    geometry: PatchGeometry,
    heights: np.ndarray,
    rows,
    cols,
    yaws,
    device=None,
    precision: str = "float32",
    threads: int | None = None,
    block: int = DEFAULT_BLOCK,
    oblique_step: int | None = None,
) -> np.ndarray:
    """The probability of traversable, float32 (N,), of the N poses at map pixels (rows, cols)
    (integers) facing ``yaws`` (radians, per pose), each pose's whole patch inside ``heights``
    (H, W) metres at ``geometry.resolution`` (row 0 north), NaN on holes: what
    :func:`traversability.inference.predict_poses` gives on the map's patches, computed by
    sliding the network over the map turned once per yaw (see the module).

    NaN exactly for the poses whose patch reads a hole, those that
    :func:`traversability.patches.hole_touched` finds (other yaws: also where all the lattice
    poses it is interpolated from read one; it is interpolated from those that read none).
    ``oblique_step``: the lattice of the other
    yaws, px, a divisor of the network's stride (default: the stride, 5 px; 1 px costs 25
    passes). ``threads``: torch threads (default: the current count). ``block``: outputs a side
    per pass (memory)."""
    rows, cols = np.asarray(rows).reshape(-1), np.asarray(cols).reshape(-1)
    yaws = np.broadcast_to(np.asarray(yaws, dtype=float), rows.shape)
    if not (np.all(rows == np.round(rows)) and np.all(cols == np.round(cols))):
        raise ValueError("dense_poses takes poses at pixel centres (integer rows and columns)")
    rows, cols = rows.astype(np.int64), cols.astype(np.int64)
    runner = _Runner(model, geometry.size, device, precision, block)
    step = runner.stride if oblique_step is None else int(oblique_step)
    if step < 1 or runner.stride % step:
        raise ValueError(f"oblique_step must divide the network's stride ({runner.stride} px), got {step}")
    heights, holes = _prepare(heights)
    out = np.full(len(rows), np.nan, dtype=np.float32)
    with torch_threads(threads):
        for yaw in np.unique(yaws):
            pick = np.flatnonzero(yaws == yaw)
            k = quarter_turns(float(yaw))
            if k is not None:
                out[pick] = _right_angle(runner, geometry, heights, holes, rows[pick], cols[pick], k)
            else:
                out[pick] = _oblique(runner, geometry, heights, holes, rows[pick], cols[pick], float(yaw), step)
    return out
