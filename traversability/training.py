"""Training of the estimator: the best checkpoint by validation ROC AUC is kept.

Adam (the thesis's code) or SGD with momentum, a one-cycle learning-rate schedule, and
validation after every epoch on probabilities (softmax of the two logits, computed by
:func:`traversability.inference.predict_table`). Runs on CUDA when present, else on the CPU,
deterministically for a given seed on the CPU. Checkpoints are written in the format of
:mod:`traversability.inference`, which loads them.

A killed training resumes from its last finished epoch: after every epoch the whole state
(model, optimiser, schedule, history, best checkpoint, random generators) is written,
atomically, to a resume file beside the model (:func:`resume_path`), which a later call with
the same settings and data picks up and which is deleted once training is done. On the CPU
a resumed training ends with the same model file and history (but for timings) as one that
never stopped.
"""

from __future__ import annotations

import copy
import hashlib
import json
import logging
import math
import time
from pathlib import Path

import numpy as np
import pandas as pd
import torch
from torch import nn

from . import precision as precisions
from .augment import Augmenter, AugmentSpec
from .dataset import PatchStore, batches
from .errors import InputError
from .inference import as_batch, predict_table, resolve_device, save_checkpoint, torch_write, write_checkpoint
from .metrics import classification_metrics
from .models import build_model, count_parameters
from .patches import PatchGeometry

log = logging.getLogger(__name__)

DEFAULTS = dict(
    architecture="microresnet-7x7-se",
    task="classification",
    epochs=5,
    batch_size=128,
    optimizer="adam",
    learning_rate=1e-3,
    weight_decay=1e-4,
    momentum=0.9,
    label_smoothing=0.0,
    label_margin=0.0,
    pct_start=0.3,
    samples_per_epoch=None,
    seed=0,
    patience=None,
    augment=None,
    precision="auto",
    compile=False,
    memory_format="auto",
)


RESUME_FORMAT = 1
TIMING_COLUMNS = ("samples_per_second", "data_wait_share")  # history columns that vary run to run


MEMORY_FORMATS = ("auto", "channels_last", "contiguous")


def memory_format(setting: str, model: nn.Module, precision: str, device) -> torch.memory_format:
    """The memory layout that ``model`` trains in: ``setting`` (one of :data:`MEMORY_FORMATS`);
    ``auto`` is channels-last in bfloat16 and on a GPU (what oneDNN's AMX kernels and cuDNN
    want) and, in float32 on a CPU, the layout that the architecture trains fastest in (its
    class's ``channels_last_training``). Measured side by side with ``python
    benchmarks/training.py --memory-formats``: on a plain 2-core CPU, channels-last halves the
    dense MicroResNet's training speed (its backward pass; its forward pass gains from it, so
    inference stays channels-last) and gains MicroResNet 10-40 %."""
    if setting not in MEMORY_FORMATS:
        raise ValueError(f"unknown memory_format {setting!r} (known: {', '.join(MEMORY_FORMATS)})")
    if setting == "auto":
        cpu_float32 = torch.device(device).type == "cpu" and precision == "float32"
        last = not cpu_float32 or getattr(model, "channels_last_training", True)
    else:
        last = setting == "channels_last"
    return torch.channels_last if last else torch.contiguous_format


def resume_path(checkpoint_path) -> Path:
    """The resume file of the training that writes ``checkpoint_path``: ``<model>.resume.pt``
    beside it. Not a Snakemake output, so that Snakemake leaves it behind a killed job."""
    return Path(checkpoint_path).with_suffix(".resume.pt")


def training_fingerprint(train: pd.DataFrame, val: pd.DataFrame, settings: dict, patch: dict) -> str:
    """A hash of everything a training's result depends on but its own progress: the settings,
    the patch geometry, and the train and validation tables (size and content). A resume
    file is used only by a training with the same fingerprint."""
    digest = hashlib.blake2b(digest_size=16)
    digest.update(
        json.dumps(
            {"format": RESUME_FORMAT, "settings": settings, "patch": patch, "sizes": [len(train), len(val)]},
            sort_keys=True,
            default=str,
        ).encode()
    )
    for table in (train, val):
        digest.update(pd.util.hash_pandas_object(table, index=False).to_numpy().tobytes())
    return digest.hexdigest()


def _read_resume(path: Path, fingerprint: str, dev) -> dict | None:
    """The resume state at ``path`` if it belongs to this training, else None (logged)."""
    if not path.is_file():
        return None
    try:
        state = torch.load(path, map_location=dev, weights_only=True)
    except Exception as error:  # torch.load raises many types for a foreign or damaged file
        log.warning("%s: not a readable resume file (%s: %s); training from scratch", path, type(error).__name__, error)
        return None
    if not isinstance(state, dict) or state.get("fingerprint") != fingerprint:
        log.info("%s: left by a training with other settings or data; training from scratch", path)
        return None
    return state


def compiled_forward(model: nn.Module):
    """``model``'s forward compiled by torch.compile (inductor: the batch norms, activations
    and additions that take half a MicroResNet's training time on a CPU are fused into few
    kernels), falling back to ``model`` itself, with a warning, where compilation fails (no
    C++ compiler, an unsupported platform). Compilation happens on the first call and takes
    tens of seconds; parameters and buffers stay those of ``model``."""
    compiled = torch.compile(model)
    state = {"forward": None}

    def forward(x):
        if state["forward"] is None:
            try:
                out = compiled(x)
                state["forward"] = compiled
                return out
            except Exception as error:  # inductor raises many types (compiler missing, lowering)
                log.warning(
                    "torch.compile failed (%s: %s); training eagerly",
                    type(error).__name__,
                    " ".join(str(error).split())[:300],
                )
                state["forward"] = model
        return state["forward"](x)

    return forward


def train_model(
    train: pd.DataFrame,
    val: pd.DataFrame,
    store: PatchStore,
    settings: dict,
    patch: dict,
    checkpoint_path,
    threads: int = 1,
    resume: bool = True,
):
    """Train and write the best checkpoint. Returns the per-epoch history DataFrame.

    ``patch`` is the patch geometry (to_dict of PatchGeometry) stored with the model.

    With ``resume``, the state after every epoch is kept in :func:`resume_path` of
    ``checkpoint_path`` and a training that finds a resume file of the same
    :func:`training_fingerprint` goes on from it (rewriting the best checkpoint first, in
    case it was removed); the file is deleted when training ends. Without, any resume file
    is left alone and training starts from scratch.
    """
    settings = {**DEFAULTS, **settings}
    if len(train) == 0 or len(val) == 0:
        raise InputError(f"empty training ({len(train)}) or validation ({len(val)}) set: simulate more runs")
    torch.manual_seed(settings["seed"])
    torch.set_num_threads(max(1, threads))
    dev = resolve_device()
    if dev.type == "cpu":
        torch.use_deterministic_algorithms(True)
    # mixed precision (bfloat16 autocast) where the hardware has it: 1.5 to 2.7 times as fast on
    # a CPU with AMX, the same AUC (see traversability.precision)
    precision = precisions.resolve(settings["precision"], dev)
    model = build_model(settings["architecture"], settings["task"], int(patch["size"])).to(dev)
    layout = memory_format(settings["memory_format"], model, precision, dev)
    model = model.to(memory_format=layout)
    params = [p for p in model.parameters()]
    if settings["optimizer"] == "sgd":
        optimizer = torch.optim.SGD(
            params,
            lr=settings["learning_rate"],
            momentum=settings["momentum"],
            weight_decay=settings["weight_decay"],
            nesterov=True,
        )
    else:
        # decoupled weight decay: fastai, with which the thesis trained, applies weight decay
        # to Adam this way by default (true_wd)
        optimizer = torch.optim.AdamW(params, lr=settings["learning_rate"], weight_decay=settings["weight_decay"])
    per_epoch = min(len(train), settings["samples_per_epoch"] or len(train))
    steps = math.ceil(per_epoch / settings["batch_size"])
    scheduler = torch.optim.lr_scheduler.OneCycleLR(
        optimizer,
        max_lr=settings["learning_rate"],
        total_steps=steps * settings["epochs"],
        pct_start=settings["pct_start"],
    )
    # class weights balance the loss when one class dominates the data
    positives = float(train["label"].mean())
    weights = torch.tensor([0.5 / max(1 - positives, 1e-3), 0.5 / max(positives, 1e-3)], device=dev)
    regression = settings["task"] == "regression"
    # regression targets are clipped: beyond the flat-ground advancement, or far behind the
    # robot, the exact value says nothing about traversability but dominates a squared loss
    clip = (-0.5, 1.5 * float(patch.get("ahead", 1.0)))
    criterion = (
        nn.MSELoss() if regression else nn.CrossEntropyLoss(weight=weights, label_smoothing=settings["label_smoothing"])
    )
    # soft targets (label_margin > 0, metres): a patch's target is the probability that its
    # advancement lies past the threshold under a logistic spread of that scale, so that a
    # patch just past the threshold, whose label a walk from the same pose flips (the
    # repeatability walks), teaches less certainty than one far past it
    margin = float(settings["label_margin"])
    label_threshold = float(patch.get("threshold", 0.2))
    meta = dict(
        architecture=settings["architecture"],
        task=settings["task"],
        patch=dict(patch),
        parameters=count_parameters(model),
        settings={k: v for k, v in settings.items()},
        precision=precision,
        train_samples=int(len(train)),
        val_samples=int(len(val)),
    )
    augment = AugmentSpec.from_config(settings["augment"])
    # the map errors of augmentation are relative to the height under the pose sensor
    sensor = None
    if "behind" in patch:
        geometry = PatchGeometry.from_dict(patch)
        sensor = (geometry.sensor_row, geometry.sensor_col)
    augmenter = (
        Augmenter(
            augment,
            int(patch["size"]),
            float(patch["resolution"]),
            settings["seed"],
            dev,
            sensor=sensor,
        )
        if augment
        else None
    )
    forward = compiled_forward(model) if settings["compile"] else model
    history, best_auc, stale, stopped = [], -1.0, 0, False  # best_auc starts below the NaN stand-in
    best = {"state_dict": {}, "epoch": 0, "val_roc_auc": float("nan")}
    log.info(
        "training %s (%d parameters) on %s in %s: %d train / %d val patches, %d steps per epoch",
        settings["architecture"],
        meta["parameters"],
        dev,
        precision,
        len(train),
        len(val),
        steps,
    )
    resume_file = resume_path(checkpoint_path)
    fingerprint = training_fingerprint(train, val, settings, patch)
    state = _read_resume(resume_file, fingerprint, dev) if resume else None
    first_epoch = 0
    if state is not None:
        model.load_state_dict(state["model"])
        optimizer.load_state_dict(state["optimizer"])
        scheduler.load_state_dict(state["scheduler"])
        history, best_auc, stale, stopped = list(state["history"]), state["best_auc"], state["stale"], state["stopped"]
        best, first_epoch = state["best"], state["epoch"]
        torch.set_rng_state(state["torch_rng"].cpu())
        if dev.type == "cuda" and state["cuda_rng"]:
            torch.cuda.set_rng_state_all([s.cpu() for s in state["cuda_rng"]])
        if augmenter is not None:
            augmenter.generator.set_state(state["augment_rng"].cpu())
        # Snakemake removes the outputs of a job it reruns: put the best checkpoint back
        if best["state_dict"]:
            write_checkpoint(
                checkpoint_path,
                best["state_dict"],
                {**meta, "epoch": best["epoch"], "val_roc_auc": best["val_roc_auc"]},
            )
        log.info("resumed from epoch %d of %d (%s)", first_epoch, settings["epochs"], resume_file)
    for epoch in range(first_epoch, settings["epochs"]):
        if stopped:
            break
        model.train()
        start, seen, total_loss, waited = time.perf_counter(), 0, 0.0, 0.0
        t_wait = time.perf_counter()
        for patches, labels, advance, _ in batches(
            train, store, settings["batch_size"], True, seed=settings["seed"] * 1000 + epoch, limit=per_epoch
        ):
            waited += time.perf_counter() - t_wait
            x = as_batch(patches, dev)
            y = torch.from_numpy(labels).to(dev)
            if augmenter is not None:
                x = augmenter(x, y)
            x = x.contiguous(memory_format=layout)
            optimizer.zero_grad(set_to_none=True)
            with precisions.autocast(dev, precision):
                output = forward(x).float()
            if regression:
                target = torch.from_numpy(np.clip(advance, *clip)).to(dev)
                loss = criterion(output[:, 0], target)
            elif margin > 0:
                soft = torch.sigmoid(torch.from_numpy((advance - label_threshold) / margin)).to(dev)
                loss = criterion(output, torch.stack([1 - soft, soft], 1))
            else:
                loss = criterion(output, y)
            loss.backward()
            optimizer.step()
            scheduler.step()
            total_loss += float(loss.detach()) * len(labels)
            seen += len(labels)
            t_wait = time.perf_counter()
        train_time = time.perf_counter() - start
        # for regression the predicted advancement is the score: its ROC AUC against the
        # labels selects checkpoints the same way as for classification
        score = predict_table(model, val, store, device=dev)
        threshold = label_threshold if regression else 0.5
        scores = classification_metrics(val["label"].to_numpy(), score, threshold)
        row = dict(
            epoch=epoch + 1,
            train_loss=total_loss / max(seen, 1),
            val_accuracy=scores["accuracy"],
            val_roc_auc=scores["roc_auc"],
            samples_per_second=seen / train_time,
            data_wait_share=waited / train_time,
            learning_rate=scheduler.get_last_lr()[0],
        )
        history.append(row)
        # the epoch kept is the one of the best ROC AUC on the whole val split, not of the
        # selection's criterion: the choice between epochs of one training is a fine one, and a
        # few validation maps' runs are too small a sample for it (ranked by the two real crops,
        # the default's training kept its epoch 2 of 5 for a noise of 0.005, and lost 0.02 on
        # the real test map). A NaN AUC (one class only in validation) never beats a real one,
        # but the first epoch is always kept so that a model file exists
        auc = scores["roc_auc"] if scores["roc_auc"] == scores["roc_auc"] else -0.5
        improved = auc > best_auc
        log.info(
            "epoch %d/%d: loss %.4f, val accuracy %.3f, val ROC AUC %.4f, %.0f samples/s%s",
            epoch + 1,
            settings["epochs"],
            row["train_loss"],
            scores["accuracy"],
            scores["roc_auc"],
            row["samples_per_second"],
            " (best)" if improved else "",
        )
        if improved:
            best_auc, stale = auc, 0
            # a deep copy keeps the state_dict's type and metadata: the checkpoint rewritten
            # from it on a resume is then byte for byte the one written here
            best = {
                "state_dict": copy.deepcopy(model.state_dict()),
                "epoch": epoch + 1,
                "val_roc_auc": scores["roc_auc"],
            }
            save_checkpoint(checkpoint_path, model, {**meta, "epoch": epoch + 1, "val_roc_auc": scores["roc_auc"]})
        else:
            stale += 1
            if settings["patience"] and stale >= settings["patience"]:
                log.info("early stop: no improvement for %d epochs", stale)
                stopped = True
        if resume:
            # only tensors, numbers, strings, lists and dicts: readable with weights_only=True
            torch_write(
                resume_file,
                {
                    "fingerprint": fingerprint,
                    "epoch": epoch + 1,
                    "model": model.state_dict(),
                    "optimizer": optimizer.state_dict(),
                    "scheduler": scheduler.state_dict(),
                    "history": history,
                    "best_auc": best_auc,
                    "stale": stale,
                    "stopped": stopped,
                    "best": best,
                    "torch_rng": torch.get_rng_state(),
                    "cuda_rng": torch.cuda.get_rng_state_all() if dev.type == "cuda" else [],
                    "augment_rng": augmenter.generator.get_state() if augmenter is not None else None,
                    "batch_seed": settings["seed"] * 1000 + epoch + 1,
                },
            )
    if resume:
        resume_file.unlink(missing_ok=True)
    return pd.DataFrame(history)
