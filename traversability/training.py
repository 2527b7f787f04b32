"""Training of the estimator: the best checkpoint by validation ROC AUC is kept.

Adam (the thesis's code) or SGD with momentum, a one-cycle learning-rate schedule, and
validation after every epoch on probabilities (softmax of the two logits). Runs on CUDA
when present, else on the CPU, deterministically for a given seed on the CPU.
"""

from __future__ import annotations

import logging
import math
import pickle
import time
from pathlib import Path

import numpy as np
import pandas as pd
import torch
from torch import nn

from .augment import Augmenter, AugmentSpec
from .dataset import PatchStore, batches
from .errors import InputError
from .io import atomic_path
from .metrics import classification_metrics
from .models import build_model, count_parameters

log = logging.getLogger(__name__)

DEFAULTS = dict(architecture="microresnet-7x7-se", task="classification", epochs=5, batch_size=128,
                optimizer="adam", learning_rate=1e-3, weight_decay=1e-4, momentum=0.9,
                pct_start=0.3, samples_per_epoch=None, seed=0, patience=None, augment=None)


def device() -> torch.device:
    return torch.device("cuda" if torch.cuda.is_available() else "cpu")


def to_tensor(patches: np.ndarray, dev) -> torch.Tensor:
    return torch.from_numpy(patches).unsqueeze(1).to(dev, non_blocking=True)


@torch.no_grad()
def predict(model: nn.Module, table: pd.DataFrame, store: PatchStore, batch_size: int = 512, dev=None) -> np.ndarray:
    """Probability of traversable for every row of ``table`` (classification models), or the
    predicted advancement (regression models)."""
    dev = dev or next(model.parameters()).device
    model.eval()
    out = np.empty(len(table), dtype=np.float32)
    for patches, _, _, rows in batches(table, store, batch_size, shuffle=False):
        logits = model(to_tensor(patches, dev))
        out[rows] = (torch.softmax(logits, 1)[:, 1] if logits.shape[1] == 2 else logits[:, 0]).float().cpu().numpy()
    return out


def save_checkpoint(path, model: nn.Module, meta: dict) -> None:
    with atomic_path(path) as tmp:
        torch.save({"state_dict": model.state_dict(), "meta": meta}, tmp)


def load_checkpoint(path, map_location="cpu"):
    """(model, meta) from a checkpoint written by :func:`save_checkpoint`. Loaded with
    ``weights_only=True``: no code in the file is ever executed."""
    path = Path(path)
    if not path.is_file():
        raise InputError(f"{path}: model file not found")
    try:
        checkpoint = torch.load(path, map_location=map_location, weights_only=True)
        meta = checkpoint["meta"]
        model = build_model(meta["architecture"], meta["task"], int(meta["patch"]["size"]))
        model.load_state_dict(checkpoint["state_dict"])
    except (pickle.UnpicklingError, OSError, AttributeError, ImportError):
        # torch.load's errors for files that are not torch checkpoints at all
        raise InputError(f"{path}: not a readable model file (not a checkpoint written by this tool)") from None
    except (RuntimeError, KeyError, TypeError, ValueError, EOFError) as error:
        raise InputError(f"{path}: not a checkpoint of this tool or of another architecture ({error})") from None
    model.eval()
    return model, meta


def train_model(train: pd.DataFrame, val: pd.DataFrame, store: PatchStore, settings: dict, patch: dict,
                checkpoint_path, threads: int = 1):
    """Train and write the best checkpoint. Returns the per-epoch history DataFrame.

    ``patch`` is the patch geometry (to_dict of PatchGeometry) stored with the model.
    """
    settings = {**DEFAULTS, **settings}
    if len(train) == 0 or len(val) == 0:
        raise InputError(f"empty training ({len(train)}) or validation ({len(val)}) set: simulate more runs")
    torch.manual_seed(settings["seed"])
    torch.set_num_threads(max(1, threads))
    dev = device()
    if dev.type == "cpu":
        torch.use_deterministic_algorithms(True)
    model = build_model(settings["architecture"], settings["task"], int(patch["size"])).to(dev)
    model = model.to(memory_format=torch.channels_last)
    params = [p for p in model.parameters()]
    if settings["optimizer"] == "sgd":
        optimizer = torch.optim.SGD(params, lr=settings["learning_rate"], momentum=settings["momentum"],
                                    weight_decay=settings["weight_decay"], nesterov=True)
    else:
        optimizer = torch.optim.AdamW(params, lr=settings["learning_rate"], weight_decay=settings["weight_decay"])
    per_epoch = min(len(train), settings["samples_per_epoch"] or len(train))
    steps = math.ceil(per_epoch / settings["batch_size"])
    scheduler = torch.optim.lr_scheduler.OneCycleLR(optimizer, max_lr=settings["learning_rate"],
                                                    total_steps=steps * settings["epochs"],
                                                    pct_start=settings["pct_start"])
    # class weights balance the loss when one class dominates the data
    positives = float(train["label"].mean())
    weights = torch.tensor([0.5 / max(1 - positives, 1e-3), 0.5 / max(positives, 1e-3)], device=dev)
    regression = settings["task"] == "regression"
    # regression targets are clipped: beyond the flat-ground advancement, or far behind the
    # robot, the exact value says nothing about traversability but dominates a squared loss
    clip = (-0.5, 1.5 * float(patch.get("ahead", 1.0)))
    criterion = nn.MSELoss() if regression else nn.CrossEntropyLoss(weight=weights)
    meta = dict(architecture=settings["architecture"], task=settings["task"], patch=dict(patch),
                parameters=count_parameters(model), settings={k: v for k, v in settings.items()},
                train_samples=int(len(train)), val_samples=int(len(val)))
    augment = AugmentSpec.from_config(settings["augment"])
    augmenter = Augmenter(augment, int(patch["size"]), float(patch["resolution"]), settings["seed"], dev) if augment else None
    history, best_auc, stale = [], -1.0, 0  # best_auc starts below the NaN stand-in
    log.info("training %s (%d parameters) on %s: %d train / %d val patches, %d steps per epoch",
             settings["architecture"], meta["parameters"], dev, len(train), len(val), steps)
    for epoch in range(settings["epochs"]):
        model.train()
        start, seen, total_loss, waited = time.perf_counter(), 0, 0.0, 0.0
        t_wait = time.perf_counter()
        for patches, labels, advance, _ in batches(train, store, settings["batch_size"], True,
                                              seed=settings["seed"] * 1000 + epoch, limit=per_epoch):
            waited += time.perf_counter() - t_wait
            x = to_tensor(patches, dev).contiguous(memory_format=torch.channels_last)
            y = torch.from_numpy(labels).to(dev)
            if augmenter is not None:
                x = augmenter(x, y).contiguous(memory_format=torch.channels_last)
            optimizer.zero_grad(set_to_none=True)
            if regression:
                target = torch.from_numpy(np.clip(advance, *clip)).to(dev)
                loss = criterion(model(x)[:, 0], target)
            else:
                loss = criterion(model(x), y)
            loss.backward()
            optimizer.step()
            scheduler.step()
            total_loss += float(loss) * len(labels)
            seen += len(labels)
            t_wait = time.perf_counter()
        train_time = time.perf_counter() - start
        # for regression the predicted advancement is the score: its ROC AUC against the
        # labels selects checkpoints the same way as for classification
        score = predict(model, val, store, dev=dev)
        threshold = float(patch.get("threshold", 0.2)) if regression else 0.5
        scores = classification_metrics(val["label"].to_numpy(), score, threshold)
        row = dict(epoch=epoch + 1, train_loss=total_loss / max(seen, 1), val_accuracy=scores["accuracy"],
                   val_roc_auc=scores["roc_auc"], samples_per_second=seen / train_time,
                   data_wait_share=waited / train_time, learning_rate=scheduler.get_last_lr()[0])
        history.append(row)
        # a NaN AUC (one class only in validation) never beats a real one, but the first
        # epoch is always kept so that a model file exists
        auc = scores["roc_auc"] if scores["roc_auc"] == scores["roc_auc"] else -0.5
        improved = auc > best_auc
        log.info("epoch %d/%d: loss %.4f, val accuracy %.3f, val ROC AUC %.4f, %.0f samples/s%s",
                 epoch + 1, settings["epochs"], row["train_loss"], scores["accuracy"], scores["roc_auc"],
                 row["samples_per_second"], " (best)" if improved else "")
        if improved:
            best_auc, stale = auc, 0
            save_checkpoint(checkpoint_path, model, {**meta, "epoch": epoch + 1, "val_roc_auc": scores["roc_auc"]})
        else:
            stale += 1
            if settings["patience"] and stale >= settings["patience"]:
                log.info("early stop: no improvement for %d epochs", stale)
                break
    return pd.DataFrame(history)
