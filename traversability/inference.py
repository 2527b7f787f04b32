"""Inference: the one place a trained model is loaded, prepared and run.

Every consumer calls this module: training's per-epoch validation and the evaluate rule
(:func:`predict_table`, :func:`evaluate_splits`), whole-map traversability
(:func:`predict_poses`, used by :mod:`traversability.travmap` and ``trav predict``), the
robustness study (:func:`predict_patches`) and the interpretation (:func:`embed_features`,
:func:`eval_mode`, :func:`model_device`).

Conventions:

* patches are (N, size, size) float32 heights in metres relative to the pose sensor (see
  :mod:`traversability.patches`); the model sees them as (N, 1, size, size);
* a model's *score* (:func:`output_scores`) is the probability of "traversable" (softmax[:, 1] of
  the two logits) for a classification model, the predicted advancement in metres (its one
  output) for a regression model: float32 (N,), whichever function computes it;
* ``device=None`` in a prediction function means the device the model's parameters sit on;
  :func:`resolve_device` turns a name (or None / "auto": CUDA when present, else the CPU)
  into a device;
* a checkpoint is a torch file ``{"state_dict": ..., "meta": ...}`` (:func:`write_checkpoint`,
  :func:`load_checkpoint`: the format's one owner), ``meta`` naming the architecture, task and
  patch geometry (``PatchGeometry.to_dict``); an ensemble's (:func:`write_ensemble`) names
  ``architecture: ensemble``, its ``members`` and whether it averages the mirror too, and
  loads as one module whose output follows the same score convention.

Inference runs a copy of the model (:func:`prepared_model`) with its batch norms folded away,
in channels-last memory, under inference mode; the caller's model is never changed. Over the
poses of a map, cropping runs in worker threads next to it (cv2 and torch both release the
GIL), each worker with a single torch thread on the CPU, so that no core waits for another
and batches of a few hundred patches stay in cache.
"""

from __future__ import annotations

import collections
import contextlib
import copy
import io
import itertools
import logging
import pickle
import time
import warnings
import weakref
from collections import Counter
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
import torch
import torch.fx
from torch import nn
from torch.nn.utils import parametrize
from torch.nn.utils.fusion import fuse_conv_bn_eval

from .dataset import PatchStore, batches
from .errors import InputError
from .io import atomic_path, read_parquet
from .metrics import classification_metrics, per_map_scores, regression_metrics, reliability
from .models import build_model
from .patches import Cropper
from .precision import PRECISIONS
from .precision import resolve as resolve_precision

log = logging.getLogger(__name__)


# -- devices ----------------------------------------------------------------------------


def resolve_device(name=None) -> torch.device:
    """The torch device ``name`` (a string or a device); None or ``"auto"``: CUDA when
    available, else the CPU. ValueError (the message starts with ``name``) for a string that
    is no torch device or a CUDA device on a machine without CUDA."""
    if name is None or name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    try:
        device = torch.device(name)
    except RuntimeError:
        raise ValueError(f"{name}: not a torch device (use cpu, cuda or cuda:N)") from None
    if device.type == "cuda" and not torch.cuda.is_available():
        raise ValueError(f"{name}: CUDA is not available on this machine")
    return device


def model_device(model: nn.Module) -> torch.device:
    """The device ``model``'s parameters (or buffers) sit on; the CPU for a model with neither."""
    tensor = next(itertools.chain(model.parameters(), model.buffers()), None)
    return tensor.device if tensor is not None else torch.device("cpu")


def target_device(model: nn.Module, device=None) -> torch.device:
    """Where a prediction function runs ``model``: ``device`` (see :func:`resolve_device`) when
    given, else where the model's parameters are."""
    return model_device(model) if device is None else resolve_device(device)


@contextlib.contextmanager
def eval_mode(model: nn.Module):
    """``model`` in eval mode (batch norms on running statistics, no dropout) while inside,
    its former mode restored after: interpreting never changes a model being trained."""
    was_training = model.training
    model.eval()
    try:
        yield model
    finally:
        model.train(was_training)


@contextlib.contextmanager
def torch_threads(count: int | None):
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


# -- checkpoints ------------------------------------------------------------------------


def torch_write(path, data) -> None:
    """torch.save ``data`` to ``path`` atomically, the same data giving the same bytes."""
    # through a buffer: saved to a path, torch names the archive's records after the file,
    # and the temporary file's name is random
    buffer = io.BytesIO()
    torch.save(data, buffer)
    with atomic_path(path) as tmp:
        Path(tmp).write_bytes(buffer.getbuffer())


def write_checkpoint(path, state_dict: dict, meta: dict) -> None:
    """Write the checkpoint of a model's ``state_dict`` and its ``meta`` (architecture, task,
    patch geometry, ...) to ``path``, byte for byte the same for the same weights."""
    torch_write(path, {"state_dict": state_dict, "meta": meta})


def save_checkpoint(path, model: nn.Module, meta: dict) -> None:
    """:func:`write_checkpoint` of ``model``'s current weights."""
    write_checkpoint(path, model.state_dict(), meta)


def load_checkpoint(path, device="cpu"):
    """(model in eval mode on ``device`` (see :func:`resolve_device`), meta) from a checkpoint
    written by :func:`save_checkpoint`. Loaded with ``weights_only=True``: no code in the file
    is ever executed. InputError naming ``path`` for a missing or foreign file."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: model file not found")
    device = resolve_device(device)
    try:
        with warnings.catch_warnings():
            # torch warns about the pickle protocol of files it then rejects: noise next to our error
            warnings.simplefilter("ignore", UserWarning)
            checkpoint = torch.load(path, map_location=device, weights_only=True)
        meta = checkpoint["meta"]
        model = _build(meta)
        model.load_state_dict(checkpoint["state_dict"])
    except (pickle.UnpicklingError, OSError, AttributeError, ImportError):
        # torch.load's errors for files that are not torch checkpoints at all
        raise InputError(f"{path}: not a readable model file (not a checkpoint written by this tool)") from None
    except (RuntimeError, KeyError, TypeError, ValueError, EOFError) as error:
        raise InputError(f"{path}: not a checkpoint of this tool or of another architecture ({error})") from None
    return model.to(device).eval(), meta


def _build(meta: dict) -> nn.Module:
    """The untrained module a checkpoint's ``meta`` describes: one architecture, or an
    :class:`~traversability.models.networks.Ensemble` of the ``members`` it lists."""
    size = int(meta["patch"]["size"])
    if "members" not in meta:
        return build_model(meta["architecture"], meta["task"], size)
    from .models import TASK_OUTPUTS
    from .models.networks import Ensemble

    members = [build_model(m["architecture"], meta["task"], size) for m in meta["members"]]
    return Ensemble(members, TASK_OUTPUTS[meta["task"]], mirror=bool(meta.get("mirror", False)))


def write_ensemble(member_paths, path, mirror: bool = False) -> dict:
    """Write the checkpoint of the :class:`~traversability.models.networks.Ensemble` of the
    checkpoints at ``member_paths`` (one task and patch geometry: InputError naming the odd
    one out otherwise) to ``path``; ``mirror``: also average each patch with its left-right
    mirror. Returns its meta: the first member's task and patch, ``architecture: ensemble``,
    the ``members`` (architecture, seed, epoch, validation ROC AUC, file name) and the total
    ``parameters``."""
    if not member_paths:
        raise InputError("an ensemble needs at least one member model")
    loaded = [load_checkpoint(p) for p in member_paths]
    first = loaded[0][1]
    for p, (_, meta) in zip(member_paths, loaded):
        if meta["task"] != first["task"] or meta["patch"] != first["patch"]:
            raise InputError(
                f"{p}: task or patch geometry differs from {member_paths[0]}'s; an ensemble averages models of one kind"
            )
    from .models import TASK_OUTPUTS
    from .models.networks import Ensemble

    model = Ensemble([m for m, _ in loaded], TASK_OUTPUTS[first["task"]], mirror=mirror)
    keep = ("architecture", "epoch", "val_roc_auc")
    meta = {
        "architecture": "ensemble",
        "task": first["task"],
        "patch": first["patch"],
        "mirror": bool(mirror),
        "members": [
            {
                "model": f"{Path(p).parent.name}/{Path(p).stem}",
                **{k: m[k] for k in keep if k in m},
                "seed": m.get("settings", {}).get("seed"),
            }
            for p, (_, m) in zip(member_paths, loaded)
        ],
        "parameters": sum(int(m.get("parameters", 0)) for _, m in loaded),
    }
    save_checkpoint(path, model, meta)
    log.info(
        "ensemble of %d %s models%s: %s",
        len(loaded),
        first["task"],
        " and their mirror" if mirror else "",
        ", ".join(m["model"] for m in meta["members"]),
    )
    return meta


def interpretable(model: nn.Module) -> nn.Module:
    """The network whose features an interpretation reads: ``model`` itself, or an
    ensemble's first member (an average of models has no one feature space)."""
    members = getattr(model, "members", None)
    return members[0] if members is not None else model


# -- preparing a model for inference ----------------------------------------------------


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
        if not (
            isinstance(modules.get(node.target), nn.BatchNorm2d)
            and isinstance(source, torch.fx.Node)
            and source.op == "call_module"
            and isinstance(modules.get(source.target), nn.Conv2d)
        ):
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
    net = baked(copy.deepcopy(model).eval())
    try:
        net = _fold_conv_batch_norms(net)
    except Exception:  # tracing fails in many ways (data-dependent control flow, ...); folding is optional
        net = baked(copy.deepcopy(model).eval())
    return _replace_batch_norms(net)


def baked(model: nn.Module) -> nn.Module:
    """``model`` with every parametrization (``torch.nn.utils.parametrize``, e.g. the dense
    networks' zero-sum first layer) replaced by the plain weight it computes, in place: the
    same function, which tracing, folding and export can then read. (Not
    ``remove_parametrizations``: it deletes the property from the parametrized class, which a
    deep copy shares with the model it was copied from.)"""
    for module in list(model.modules()):
        names = list(getattr(module, "parametrizations", None) or {})
        if not names or not parametrize.is_parametrized(module):
            continue
        with torch.no_grad():
            values = {name: getattr(module, name).detach().clone() for name in names}
        module.__class__ = module.__class__.__bases__[0]  # parametrize subclasses the module's class
        del module._modules["parametrizations"]
        for name, value in values.items():
            module.register_parameter(name, nn.Parameter(value))
    return model


def prepared_model(model: nn.Module, device, precision: str = "float32") -> nn.Module:
    """An :func:`inference_copy` of ``model`` on ``device`` with ``precision`` weights
    (``auto``: see :mod:`traversability.precision`) and channels-last memory (faster
    convolutions on CPU and GPU). The caller's model is untouched."""
    precision = resolve_precision(precision, device)
    net = inference_copy(model)
    return net.to(device=device, dtype=PRECISIONS[precision]).to(memory_format=torch.channels_last)


# compiled inference networks by model, for the settings and weights they were compiled for
_COMPILED: weakref.WeakKeyDictionary[nn.Module, dict] = weakref.WeakKeyDictionary()


def _weights_version(model: nn.Module) -> tuple:
    """Changes whenever a parameter or buffer of ``model`` is written in place (an optimiser
    step, load_state_dict): a compiled copy of older weights is stale."""
    return tuple(t._version for t in itertools.chain(model.parameters(), model.buffers()))


def compiled_model(model: nn.Module, device, precision: str, batch_size: int, size: int, threads: int | None = None):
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
            with torch_threads(threads), torch.inference_mode():
                compiled(example.contiguous(memory_format=torch.channels_last))
        except Exception as error:  # inductor raises many types (compiler missing, lowering)
            log.warning(
                "torch.compile failed (%s: %s); inferring eagerly",
                type(error).__name__,
                " ".join(str(error).split())[:300],
            )
            compiled = net
        else:
            log.info("compiled the model for batches of %d in %.1f s", batch_size, time.perf_counter() - start)
        cache[key] = (version, compiled)
    return cache[key][1]


# -- running it -------------------------------------------------------------------------


def as_batch(patches: np.ndarray, device, dtype=torch.float32) -> torch.Tensor:
    """Patches (N, size, size) float32 as the model's input: (N, 1, size, size) of ``dtype`` on
    ``device``, in channels-last memory."""
    x = torch.from_numpy(patches).unsqueeze(1).to(device, dtype, non_blocking=True)
    return x.contiguous(memory_format=torch.channels_last)


def output_scores(output: torch.Tensor) -> torch.Tensor:
    """The score of each row of a model's output (N, outputs): the probability of traversable
    (softmax[:, 1]) of a two-logit classifier, the predicted advancement (metres) of a
    one-output regressor."""
    return torch.softmax(output, 1)[:, 1] if output.shape[1] == 2 else output[:, 0]


def _run(net: nn.Module, patches: np.ndarray, device, dtype) -> np.ndarray:
    """Scores, float32 (N,), of one batch of patches through the prepared ``net``."""
    return output_scores(net(as_batch(patches, device, dtype)).float()).cpu().numpy()


def _predict(model: nn.Module, chunks, count: int, device, precision: str) -> np.ndarray:
    """Scores of ``count`` patches arriving as ``chunks`` of (patches, positions).

    On the CPU the chunks run on as many worker threads as torch has, one torch thread
    each, as :func:`predict_poses` runs its batches: small kernels scale poorly over
    threads, and on a plain 2-core CPU the default run's 38,616 validation patches took
    7.4 s this way against 9.7 s on one loop of two threads, the same scores. The chunks
    are read in the calling thread, at most two per worker queued or running, so that
    reading overlaps the network and memory stays bounded."""
    dev = target_device(model, device)
    precision = resolve_precision(precision, dev)
    net = prepared_model(model, dev, precision)
    dtype = PRECISIONS[precision]
    out = np.empty(count, dtype=np.float32)
    workers = torch.get_num_threads() if dev.type == "cpu" else 1

    def run(patches, rows) -> None:
        with torch.inference_mode():  # inference mode is per thread: set it here
            out[rows] = _run(net, patches, dev, dtype)

    if workers <= 1:
        for patches, rows in chunks:
            run(patches, rows)
        return out
    running = collections.deque()
    with torch_threads(1), ThreadPoolExecutor(workers, thread_name_prefix="predict") as pool:
        for patches, rows in chunks:
            running.append(pool.submit(run, patches, rows))
            while len(running) > 2 * workers:
                running.popleft().result()  # re-raises a worker's exception
        for future in running:
            future.result()
    return out


def _slices(patches: np.ndarray, batch_size: int):
    for start in range(0, len(patches), batch_size):
        yield patches[start : start + batch_size], slice(start, start + batch_size)


def _table_chunks(table: pd.DataFrame, store: PatchStore, batch_size: int):
    for patches, _, _, rows in batches(table, store, batch_size, shuffle=False):
        yield patches, rows


def predict_patches(
    model: nn.Module, patches: np.ndarray, batch_size: int = 512, device=None, precision: str = "float32"
) -> np.ndarray:
    """The :func:`output_scores`, float32 (N,), of patches (N, size, size) in metres. ``precision``:
    the weights' (``auto``: see :mod:`traversability.precision`); ``model`` is left as it was."""
    patches = np.ascontiguousarray(patches, dtype=np.float32)
    return _predict(model, _slices(patches, batch_size), len(patches), device, precision)


def predict_table(
    model: nn.Module,
    table: pd.DataFrame,
    store: PatchStore,
    batch_size: int = 512,
    device=None,
    precision: str = "float32",
) -> np.ndarray:
    """The :func:`output_scores`, float32 (len(table),), of the patches that the rows of a split
    table name (``patch_file``, ``patch_index``), read through ``store`` batch by batch."""
    return _predict(model, _table_chunks(table, store, batch_size), len(table), device, precision)


BATCH_QUANTUM = 32  # eager batches of predict_poses hold a multiple of this many patches (padded)


def predict_poses(
    model: nn.Module,
    cropper: Cropper,
    rows,
    cols,
    yaws,
    batch_size: int = 256,
    device=None,
    workers: int | None = None,
    precision: str = "float32",
    compile: bool = False,
) -> np.ndarray:
    """The :func:`output_scores` (for a classification model: the probability of traversable),
    float32 (N,), of the N poses (rows, cols in map pixels, yaws in radians), cropped by
    ``cropper``.

    ``workers``: threads that each crop a batch and run it (default: on the CPU, torch's
    thread count, each worker then using one torch thread, or one worker using them all when
    compiled; 2 on a GPU, so cropping overlaps the GPU's work).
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
    dev = target_device(model, device)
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
        # the compiled model takes full batches only; eager, a ragged batch is padded to a
        # multiple of BATCH_QUANTUM: each new batch shape makes oneDNN build and cache its
        # kernels, which on a map of many tiles (a ragged batch each) grows the memory
        full = batch_size if compile else min(batch_size, -(-len(patches) // BATCH_QUANTUM) * BATCH_QUANTUM)
        if len(patches) < full:
            patches = np.concatenate([patches, np.zeros((full - len(patches), size, size), np.float32)])
        return patches

    def run(start: int) -> None:
        patches = crop(start)
        count = min(batch_size, len(rows) - start)
        # inference mode is per thread: set it here, not around the pool
        with torch.inference_mode():
            out[start : start + count] = _run(net, patches, dev, dtype)[:count]

    starts = range(0, len(rows), batch_size)
    with torch_threads(threads):
        if workers == 1:
            for start in starts:
                run(start)
        else:
            with ThreadPoolExecutor(workers, thread_name_prefix="travmap") as pool:
                for _ in pool.map(run, starts):
                    pass  # consuming re-raises a worker's exception
    return out


def _embed(model: nn.Module, chunks, count: int) -> np.ndarray:
    dev = model_device(model)
    parts = []
    with eval_mode(model), torch.inference_mode():
        for patches, _ in chunks:
            parts.append(model.embed(as_batch(patches, dev)).float().cpu().numpy())
    return np.concatenate(parts) if parts else np.empty((0, model.fc.in_features), dtype=np.float32)


def embed_features(model: nn.Module, patches: np.ndarray, batch_size: int = 256) -> np.ndarray:
    """The pooled features fed to the head (``model.embed``): (N, D) float32 for patches
    (N, H, W) in metres; D = 128 for MicroResNet and the original CNN. Runs ``model`` itself
    (the prepared copy has no ``embed``) where it sits, in eval mode (restored after)."""
    patches = np.ascontiguousarray(patches, dtype=np.float32)
    return _embed(model, _slices(patches, batch_size), len(patches))


def embed_table(model: nn.Module, table: pd.DataFrame, store: PatchStore, batch_size: int = 256) -> np.ndarray:
    """:func:`embed_features` of the patches the rows of a split table name, gathered batch by
    batch so that only features stay in memory."""
    return _embed(model, _table_chunks(table, store, batch_size), len(table))


# -- evaluation -------------------------------------------------------------------------


# what a metrics file says of its model (from the checkpoint's meta)
MODEL_KEYS = ("architecture", "task", "parameters", "epoch", "val_roc_auc", "members", "mirror")


def evaluate_splits(model_path, split_paths: dict, threads: int = 1, *, store: PatchStore | None = None):
    """Metrics of the checkpoint at ``model_path`` on each split table (``split_paths``: name
    -> parquet path), its patches read through ``store`` (default: a PatchStore of the working
    folder); returns (metrics dict, predictions table: the split rows without ``patch_file``,
    with ``split`` and ``probability``, the :func:`output_scores`)."""
    torch.set_num_threads(max(1, threads))
    model, meta = load_checkpoint(model_path, device="auto")
    store = PatchStore() if store is None else store
    metrics, predictions = (
        {"model": {k: meta[k] for k in MODEL_KEYS if k in meta}},
        [],
    )
    for name, path in split_paths.items():
        table = read_parquet(path)
        if len(table) == 0:
            metrics[name] = {"samples": 0}
            continue
        probability = predict_table(model, table, store)
        if meta["task"] == "regression":
            metrics[name] = regression_metrics(
                table["label"].to_numpy(),
                table["advancement"].to_numpy(),
                probability,
                float(meta["patch"].get("threshold", 0.2)),
            )
        else:
            metrics[name] = classification_metrics(table["label"].to_numpy(), probability)
            metrics[name]["reliability"] = reliability(table["label"].to_numpy(), probability)
        metrics[name]["maps"] = per_map_scores(table, probability)
        predictions.append(table.drop(columns=["patch_file"]).assign(split=name, probability=probability))
    table = pd.concat(predictions, ignore_index=True) if predictions else pd.DataFrame()
    return metrics, table
