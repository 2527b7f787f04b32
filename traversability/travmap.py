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

Inference is the cost (convolutions at over 100 GFLOP/s a core): the model runs as a copy
with its batch norms folded away, in channels-last memory, under inference mode; cropping runs
in worker threads next to it (cv2 and torch both release the GIL), each worker with a single
torch thread on the CPU, so that no core waits for another and batches of a few hundred
patches stay in cache.
"""

from __future__ import annotations

import contextlib
import copy
import itertools
import logging
import math
import time
import weakref
from collections import Counter
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import torch
import torch.fx
from torch import nn
from torch.nn.utils.fusion import fuse_conv_bn_eval

from .io import atomic_path
from .precision import PRECISIONS, resolve as resolve_precision
from .patches import Cropper, PatchGeometry

# tolerance in pixels on the fit test: a patch edge that touches the map edge up to float
# error (cos(pi / 2) is 6e-17, not 0) still fits
FIT_TOLERANCE = 1e-6

log = logging.getLogger(__name__)


def geometry_from_meta(meta: dict) -> PatchGeometry:
    """The patch geometry a checkpoint's model was trained on (``meta["patch"]``)."""
    patch = meta["patch"]
    return PatchGeometry(float(patch["behind"]), float(patch["ahead"]), float(patch["resolution"]))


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
    forward = np.array([-geometry.behind, -geometry.behind, geometry.size * res - geometry.behind,
                        geometry.size * res - geometry.behind]) / res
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
    return (-0.5 - d_row.min() - FIT_TOLERANCE, rows - 0.5 - d_row.max() + FIT_TOLERANCE,
            -0.5 - d_col.min() - FIT_TOLERANCE, cols - 0.5 - d_col.max() + FIT_TOLERANCE)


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
    return (max(math.ceil(row_min), 0), min(math.floor(row_max), shape[0] - 1),
            max(math.ceil(col_min), 0), min(math.floor(col_max), shape[1] - 1))


def fits_somewhere(geometry: PatchGeometry, shape, yaw: float) -> bool:
    """True when some pixel centre of the map of ``shape`` has its whole patch inside the map
    at heading ``yaw``."""
    r0, r1, c0, c1 = fitting_pixels(geometry, shape, yaw)
    return r0 <= r1 and c0 <= c1


@contextlib.contextmanager
def _torch_threads(count: int | None):
    """Use ``count`` intra-op threads for what runs inside, then restore the caller's count
    (threads started inside inherit the count when they first run a parallel op)."""
    if count is None:
        yield
        return
    before = torch.get_num_threads()
    torch.set_num_threads(count)
    try:
        yield
    finally:
        torch.set_num_threads(before)


class ScaleShift(nn.Module):
    """An eval-mode BatchNorm2d as one fused multiply-add per element: ``x * scale + shift``."""

    def __init__(self, bn: nn.BatchNorm2d):
        super().__init__()
        weight = bn.weight if bn.affine else torch.ones_like(bn.running_var)
        bias = bn.bias if bn.affine else torch.zeros_like(bn.running_mean)
        scale = (weight / torch.sqrt(bn.running_var + bn.eps)).detach()
        self.register_buffer("scale", scale[None, :, None, None].clone())
        self.register_buffer("shift", (bias.detach() - bn.running_mean * scale)[None, :, None, None].clone())

    def forward(self, x):
        return torch.addcmul(self.shift, x, self.scale)


def _replace_batch_norms(module: nn.Module) -> nn.Module:
    for name, child in module.named_children():
        if isinstance(child, nn.BatchNorm2d) and child.track_running_stats and child.running_var is not None:
            setattr(module, name, ScaleShift(child))
        else:
            _replace_batch_norms(child)
    return module


def _fold_conv_batch_norms(net: nn.Module) -> nn.Module:
    """``net`` (eval mode) traced by torch.fx, with each batch norm whose input is a
    convolution used nowhere else folded into that convolution's weights."""
    traced = torch.fx.symbolic_trace(net)
    modules = dict(traced.named_modules())
    calls = Counter(node.target for node in traced.graph.nodes if node.op == "call_module")
    for node in list(traced.graph.nodes):
        source = node.args[0] if node.op == "call_module" and node.args else None
        if not (isinstance(modules.get(node.target), nn.BatchNorm2d) and isinstance(source, torch.fx.Node)
                and source.op == "call_module" and isinstance(modules.get(source.target), nn.Conv2d)):
            continue
        # a convolution shared by several calls, or whose raw output is also used, must stay
        if calls[source.target] > 1 or calls[node.target] > 1 or len(source.users) > 1:
            continue
        parent, _, name = source.target.rpartition(".")
        setattr(traced.get_submodule(parent), name, fuse_conv_bn_eval(modules[source.target], modules[node.target]))
        node.replace_all_uses_with(source)
        traced.graph.erase_node(node)
    traced.graph.lint()
    traced.delete_all_unused_submodules()
    traced.recompile()
    return traced


def inference_copy(model: nn.Module) -> nn.Module:
    """An eval-mode copy of ``model`` that computes the same function faster: each batch norm
    that directly follows a convolution is folded into its weights (torch.fx), the others
    become one multiply-add (together ~25 % of a MicroResNet's CPU time, outputs within
    1e-7). A model that torch.fx cannot trace keeps its convolutions and batch norms apart."""
    net = copy.deepcopy(model).eval()
    try:
        net = _fold_conv_batch_norms(net)
    except Exception:  # tracing fails in many ways (data-dependent control flow, ...); folding is optional
        net = copy.deepcopy(model).eval()
    return _replace_batch_norms(net)


def prepared_model(model: nn.Module, device, precision: str = "float32") -> nn.Module:
    """An :func:`inference_copy` of ``model`` on ``device`` with ``precision`` weights
    (``auto``: see :mod:`traversability.precision`) and channels-last memory (faster
    convolutions on CPU and GPU). The caller's model is untouched."""
    precision = resolve_precision(precision, device)
    net = inference_copy(model)
    return net.to(device=device, dtype=PRECISIONS[precision]).to(memory_format=torch.channels_last)


# compiled inference networks by model, for the settings and weights they were compiled for
_COMPILED: "weakref.WeakKeyDictionary[nn.Module, dict]" = weakref.WeakKeyDictionary()


def _weights_version(model: nn.Module) -> tuple:
    """Changes whenever a parameter or buffer of ``model`` is written in place (an optimiser
    step, load_state_dict): a compiled copy of older weights is stale."""
    return tuple(t._version for t in itertools.chain(model.parameters(), model.buffers()))


def compiled_model(model: nn.Module, device, precision: str, batch_size: int, size: int,
                   threads: int | None = None):
    """A :func:`prepared_model` of ``model`` compiled by torch.compile for batches of exactly
    ``batch_size`` patches of ``size`` px, or the prepared model itself, with a warning, where
    compilation fails (no C++ compiler, an unsupported platform).

    Inductor fuses the batch norms, activations, additions and squeeze-excitations that take
    two thirds of a bfloat16 MicroResNet's CPU time in eager mode into a few loops: 2 to 3
    times the eager throughput on one core (freezing the weights gained nothing more).
    Compiling takes 3 to 20 s (less when inductor's cache in the temporary folder holds the
    graph), so the result is kept for as long as ``model`` lives and its weights do not
    change; shapes are static (the caller pads the last batch), so it never recompiles.
    ``threads``: the torch threads it will run with (default: the current count; the
    generated loops fix their thread count when they are compiled)."""
    precision = resolve_precision(precision, device)
    threads = threads or torch.get_num_threads()
    version = _weights_version(model)
    key = (str(device), precision, batch_size, size, threads)
    cache = _COMPILED.setdefault(model, {})
    for stale in [k for k, (v, _) in cache.items() if v != version]:
        del cache[stale]  # compiled from older weights
    if key not in cache:
        net = prepared_model(model, device, precision)
        compiled = torch.compile(net, dynamic=False)
        example = torch.zeros(batch_size, 1, size, size, dtype=PRECISIONS[precision], device=device)
        start = time.perf_counter()
        try:
            with _torch_threads(threads), torch.inference_mode():
                compiled(example.contiguous(memory_format=torch.channels_last))
        except Exception as error:  # inductor raises many types (compiler missing, lowering)
            log.warning("torch.compile failed (%s: %s); inferring eagerly", type(error).__name__,
                        " ".join(str(error).split())[:300])
            compiled = net
        else:
            log.info("compiled the model for batches of %d in %.1f s", batch_size, time.perf_counter() - start)
        cache[key] = (version, compiled)
    return cache[key][1]


def predict_poses(model: nn.Module, cropper: Cropper, rows, cols, yaws, batch_size: int = 256,
                  device=None, workers: int | None = None, precision: str = "float32",
                  compile: bool = False) -> np.ndarray:
    """Probability of traversable (softmax[:, 1] of a classification model), float32 (N,),
    for the N poses (rows, cols in map pixels, yaws in radians), cropped by ``cropper``.

    ``device``: where the model runs (default: where its parameters are). ``workers``: threads
    that each crop a batch and run it (default: on the CPU, torch's thread count, each worker
    then using one torch thread, or one worker using them all when compiled; 2 on a GPU, so
    cropping overlaps the GPU's work).
    ``precision="bfloat16"`` is about 1.4 times as fast on CPUs with AMX or AVX512-BF16 and
    moves probabilities by up to about 1e-2; ``"auto"`` picks it where the hardware has it.
    ``compile``: run the :func:`compiled_model` (worth its 5 to 40 s of compilation from a
    few hundred thousand patches on, or when the same model maps several times in a process).
    The result does not depend on ``workers``, ``batch_size`` or ``compile`` beyond float
    rounding.
    """
    rows, cols, yaws = (np.asarray(v, dtype=float) for v in (rows, cols, yaws))
    out = np.full(len(rows), np.nan, dtype=np.float32)
    if len(rows) == 0:
        return out
    if batch_size < 1:
        raise ValueError(f"batch_size must be at least 1, got {batch_size}")
    dev = torch.device(device) if device is not None else next(model.parameters()).device
    on_cpu = dev.type == "cpu"
    chosen = workers
    # eager on the CPU: small kernels scale poorly over threads, so each worker crops and runs
    # its own batches on one thread; compiled, the fused loops use every thread well and one
    # worker is 5 to 40 % faster (benchmarks/travmap.py, 2 cores); on a GPU two workers
    # overlap cropping with the GPU's work
    workers = max(1, chosen or ((1 if compile else torch.get_num_threads()) if on_cpu else 2))
    precision = resolve_precision(precision, dev)
    threads = 1 if on_cpu and workers > 1 else None
    size = cropper.geometry.size
    if compile:
        net = compiled_model(model, dev, precision, batch_size, size, threads)
        if not chosen and on_cpu and not isinstance(net, torch._dynamo.eval_frame.OptimizedModule):
            workers = max(1, torch.get_num_threads())  # compilation fell back to eager
            threads = 1 if workers > 1 else None
    else:
        net = prepared_model(model, dev, precision)
    dtype = PRECISIONS[precision]

    def crop(start: int) -> np.ndarray:
        stop = min(start + batch_size, len(rows))
        patches = cropper.crop_many(rows[start:stop], cols[start:stop], yaws[start:stop], dtype=np.float32)
        if compile and len(patches) < batch_size:  # the compiled model takes full batches only
            patches = np.concatenate([patches, np.zeros((batch_size - len(patches), size, size), np.float32)])
        return patches

    def run(start: int) -> None:
        patches = crop(start)
        count = min(batch_size, len(rows) - start)
        # inference mode is per thread: set it here, not around the pool
        with torch.inference_mode():
            x = torch.from_numpy(patches).unsqueeze(1).to(dev, dtype, non_blocking=True)
            logits = net(x.contiguous(memory_format=torch.channels_last)).float()
            out[start:start + count] = torch.softmax(logits[:count], 1)[:, 1].cpu().numpy()

    starts = range(0, len(rows), batch_size)
    with _torch_threads(threads):
        if workers == 1:
            for start in starts:
                run(start)
        else:
            with ThreadPoolExecutor(workers, thread_name_prefix="travmap") as pool:
                for _ in pool.map(run, starts):
                    pass  # consuming re-raises a worker's exception
    return out


def traversability_map(model, meta: dict, heights: np.ndarray, resolution: float, headings: int = 4,
                       stride: int = 5, batch_size: int = 256, device=None, workers: int | None = None,
                       precision: str = "float32", compile: bool = False, source: str = "heightmap") -> dict:
    """Probabilities on the strided grid of poses of one map, for every heading.

    ``heights``: (rows, cols) metres, row 0 north, at ``resolution`` m/px (must equal the
    model's, ``meta["patch"]["resolution"]``). Returns a dict with

    * ``probability``: float32 (headings, len(rows), len(cols)); ``[k, i, j]`` is the
      probability of traversing from the pose at pixel (rows[i], cols[j]) facing heading k,
      NaN where the patch does not fit in the map;
    * ``rows``, ``cols``: the grid's pixel rows and columns (see :func:`evaluation_grid`);
    * ``yaws``: radians of each heading; ``resolution``: m/px; ``stride``: px.

    Raises InputError naming ``source`` for a resolution that differs from the model's or a
    map smaller than one patch. See :func:`predict_poses` for the other arguments.
    """
    if meta.get("task", "classification") != "classification":
        raise ValueError(f"traversability_map needs a classification model, not a {meta['task']} one")
    geometry = geometry_from_meta(meta)
    cropper = Cropper(heights, resolution, geometry, source=source)
    grid_rows, grid_cols = evaluation_grid(np.shape(heights), stride)
    yaws = heading_yaws(headings)
    rr, cc = np.meshgrid(grid_rows, grid_cols, indexing="ij")
    # every fitting pose of every heading in one list, so that batches stay full
    where = [np.argwhere(patch_fits(geometry, np.shape(heights), rr, cc, yaw)) for yaw in yaws]
    heading = np.concatenate([np.full(len(w), k) for k, w in enumerate(where)]).astype(int)
    cells = np.concatenate(where).reshape(-1, 2)
    where = torch.device(device) if device is not None else next(model.parameters()).device
    log.info("%s: %d patches (%d headings, stride %d px) on %s in %s%s", source, len(cells), headings, stride,
             where, resolve_precision(precision, where), ", compiled" if compile else "")
    start = time.perf_counter()
    values = predict_poses(model, cropper, grid_rows[cells[:, 0]], grid_cols[cells[:, 1]], yaws[heading],
                           batch_size=batch_size, device=device, workers=workers, precision=precision,
                           compile=compile)
    seconds = time.perf_counter() - start
    log.info("%s: done in %.1f s (%.0f patches/s)", source, seconds, len(cells) / max(seconds, 1e-9))
    probability = np.full((headings, len(grid_rows), len(grid_cols)), np.nan, dtype=np.float32)
    probability[heading, cells[:, 0], cells[:, 1]] = values
    return {"probability": probability, "rows": grid_rows, "cols": grid_cols, "yaws": yaws,
            "resolution": np.float64(resolution), "stride": np.int64(stride),
            "shape": np.asarray(heights.shape, dtype=np.int64)}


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
        out[k, r0:r1 + 1, c0:c1 + 1] = probability[k][np.ix_(i, j)]
    return out


def orientation_free(probability: np.ndarray) -> np.ndarray:
    """Minimum over headings (axis 0) of (headings, rows, cols): the probability of traversing
    whatever the heading. NaN where any heading is NaN: the worst case is unknown there."""
    return np.min(probability, axis=0)


def orientation_free_map(model, meta: dict, heights: np.ndarray, resolution: float, headings: int = 32,
                         stride: int = 10, **options) -> dict:
    """The orientation-free map of Chavez-Garcia et al.: the minimum probability over
    ``headings`` evenly spread headings (32 in their work), on the grid of ``stride`` px.

    Returns ``free_probability`` float32 (len(rows), len(cols)), NaN where the patch of some
    heading does not fit, with its grid ``free_rows``, ``free_cols``, ``free_stride`` and
    ``free_headings``: the keys under which :func:`save_travmap` stores it beside a
    :func:`traversability_map` result. ``options`` go to :func:`traversability_map`."""
    result = traversability_map(model, meta, heights, resolution, headings=headings, stride=stride, **options)
    return {"free_probability": orientation_free(result["probability"]), "free_rows": result["rows"],
            "free_cols": result["cols"], "free_stride": np.int64(stride), "free_headings": np.int64(headings)}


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
    return {"probability": np.asarray(minimum)[None], "rows": rows, "cols": cols, "stride": stride,
            "resolution": result["resolution"], "yaws": np.zeros(1), "headings": headings}


def save_travmap(path, result: dict) -> None:
    with atomic_path(path) as tmp:
        np.savez_compressed(tmp, **result)
