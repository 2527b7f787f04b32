"""Training options: precision (float32, bfloat16 autocast, auto) and torch.compile."""

import logging

import numpy as np
import pandas as pd
import pytest
import torch

from traversability import precision
from traversability.dataset import PatchStore
from traversability.inference import load_checkpoint
from traversability.models import build_model
from traversability.training import memory_format, train_model

SIZE = 24
PATCH = {"size": SIZE, "resolution": 0.02, "ahead": 0.5, "threshold": 0.2, "behind": 0.2}
SETTINGS = dict(architecture="microresnet-7x7-se", epochs=2, batch_size=32, seed=1)


@pytest.fixture(scope="module")
def data(tmp_path_factory):
    """(train, val, store): patches whose label is whether a bump in the middle is high."""
    root = tmp_path_factory.mktemp("patches")
    rng = np.random.default_rng(0)
    patches = rng.normal(0.0, 0.02, (256, SIZE, SIZE)).astype(np.float32)
    high = rng.random(256) < 0.5
    patches[high, 8:16, 12:20] += 0.2
    np.save(root / "p.npy", patches)
    table = pd.DataFrame(
        {
            "patch_file": "p.npy",
            "patch_index": np.arange(256),
            "label": high.astype(np.int64),
            "advancement": np.where(high, 0.0, 0.5).astype(np.float32),
        }
    )
    return table.iloc[:192].reset_index(drop=True), table.iloc[192:].reset_index(drop=True), PatchStore(root=root)


def test_auto_precision_is_bfloat16_exactly_where_the_hardware_has_it():
    expected = "bfloat16" if precision.native_bfloat16("cpu") else "float32"
    assert precision.resolve("auto", "cpu") == expected
    assert precision.resolve("float32", "cpu") == "float32"
    with pytest.raises(ValueError, match="unknown precision 'half'"):
        precision.resolve("half", "cpu")
    # the Snakefile's answer for rule train's threads (no torch) is the same
    assert precision.cpu_trains_in("auto") == expected
    assert precision.cpu_trains_in("bfloat16") == "bfloat16"
    with pytest.raises(ValueError, match="unknown precision 'half'"):
        precision.cpu_trains_in("half")


def test_auto_memory_format_is_the_architectures_in_float32_on_a_cpu_and_channels_last_elsewhere():
    dense, micro = build_model("dense-microresnet-w8"), build_model("microresnet-7x7-se")
    assert memory_format("auto", dense, "float32", "cpu") == torch.contiguous_format
    assert memory_format("auto", micro, "float32", "cpu") == torch.channels_last
    assert memory_format("auto", dense, "bfloat16", "cpu") == torch.channels_last
    assert memory_format("auto", dense, "float32", "cuda") == torch.channels_last
    assert memory_format("channels_last", dense, "float32", "cpu") == torch.channels_last
    assert memory_format("contiguous", micro, "float32", "cpu") == torch.contiguous_format
    with pytest.raises(ValueError, match="unknown memory_format 'nhwc'"):
        memory_format("nhwc", micro, "float32", "cpu")


@pytest.mark.parametrize("layout", ["channels_last", "contiguous"])
def test_either_memory_format_learns_the_same_task(data, tmp_path, layout):
    train, val, store = data
    settings = {**SETTINGS, "architecture": "original", "epochs": 3, "learning_rate": 3e-3}
    history = train_model(train, val, store, {**settings, "memory_format": layout}, PATCH, tmp_path / "m.pt")
    assert history["val_roc_auc"].max() > 0.9


@pytest.mark.parametrize("name", ["float32", "bfloat16"])
def test_each_precision_learns_and_is_deterministic(data, tmp_path, name):
    train, val, store = data
    settings = {**SETTINGS, "precision": name, "epochs": 3, "learning_rate": 3e-3}
    first = train_model(train, val, store, settings, PATCH, tmp_path / "a.pt")
    second = train_model(train, val, store, settings, PATCH, tmp_path / "b.pt")
    assert (tmp_path / "a.pt").read_bytes() == (tmp_path / "b.pt").read_bytes()
    assert first["train_loss"].tolist() == second["train_loss"].tolist()
    assert first["val_roc_auc"].max() > 0.9  # the bump is easy to see in either precision
    _, meta = load_checkpoint(tmp_path / "a.pt")
    assert meta["precision"] == name


def test_a_compiled_training_writes_a_plain_checkpoint(data, tmp_path):
    train, val, store = data
    # the original CNN: inductor's compile time grows with the graph (43 s against 68 s on a
    # plain 2-core CPU for the MicroResNet), and the checkpoint's keys are what is tested
    settings = {**SETTINGS, "architecture": "original", "compile": True}
    history = train_model(train, val, store, settings, PATCH, tmp_path / "c.pt")
    assert len(history) == 2
    model, meta = load_checkpoint(tmp_path / "c.pt")  # no "_orig_mod." keys: the eager model's state
    assert meta["settings"]["compile"] is True
    assert not any(key.startswith("_orig_mod") for key in model.state_dict())


def test_a_failed_compilation_falls_back_to_eager_training(data, tmp_path, monkeypatch, caplog):
    def broken(model):
        def call(x):
            raise RuntimeError("no C++ compiler found")

        return call

    monkeypatch.setattr(torch, "compile", broken)
    train, val, store = data
    with caplog.at_level(logging.WARNING, logger="traversability.training"):
        history = train_model(train, val, store, {**SETTINGS, "compile": True}, PATCH, tmp_path / "d.pt")
    assert "torch.compile failed (RuntimeError: no C++ compiler found); training eagerly" in caplog.text
    assert len(history) == 2 and (tmp_path / "d.pt").is_file()


def test_label_smoothing_bounds_the_loss_from_below(data, tmp_path):
    """With label_smoothing 0.4 the two-class target is 0.8 / 0.2, whose cross-entropy is at
    least its entropy, 0.500 nats: the training loss cannot fall below it on average over an
    epoch (a single batch weighted by class can), while the same
    easy data unsmoothed drive the loss far lower."""
    train, val, store = data
    settings = {**SETTINGS, "precision": "float32", "epochs": 4, "learning_rate": 3e-3}
    sharp = train_model(train, val, store, settings, PATCH, tmp_path / "sharp.pt")
    smooth = train_model(train, val, store, {**settings, "label_smoothing": 0.4}, PATCH, tmp_path / "smooth.pt")
    entropy = -(0.8 * np.log(0.8) + 0.2 * np.log(0.2))
    assert smooth["train_loss"].min() > entropy - 1e-3
    assert sharp["train_loss"].iloc[-1] < entropy - 0.2
    assert smooth["val_roc_auc"].max() > 0.9  # it still separates the classes
    _, meta = load_checkpoint(tmp_path / "smooth.pt")
    assert meta["settings"]["label_smoothing"] == 0.4


def test_a_label_margin_teaches_less_certainty_near_the_threshold(data, tmp_path):
    """With label_margin 0.02 m a patch 0.02 m past the threshold has the target
    sigmoid(1) = 0.731 (and one 0.02 m short of it 0.269), whose cross-entropy is at least
    0.582 nats: the epoch's mean loss stays above it, where the same data with hard labels
    drive the loss far lower, and the model still ranks the patches."""
    train, val, store = data
    # advancements that agree with the labels (past the threshold where traversable)
    train, val = (t.assign(advancement=np.where(t["label"] == 1, 0.22, 0.18).astype(np.float32)) for t in (train, val))
    settings = {**SETTINGS, "precision": "float32", "epochs": 4, "learning_rate": 3e-3}
    sharp = train_model(train, val, store, settings, PATCH, tmp_path / "sharp.pt")
    soft = train_model(train, val, store, {**settings, "label_margin": 0.02}, PATCH, tmp_path / "soft.pt")
    p = 1 / (1 + np.exp(-1.0))
    entropy = -(p * np.log(p) + (1 - p) * np.log(1 - p))
    assert soft["train_loss"].min() > entropy - 1e-3
    assert sharp["train_loss"].iloc[-1] < entropy - 0.2
    assert soft["val_roc_auc"].max() > 0.9
    model, meta = load_checkpoint(tmp_path / "soft.pt")
    assert meta["settings"]["label_margin"] == 0.02


def test_the_schedule_is_one_cycle_and_the_checkpoint_is_the_best_epoch(data, tmp_path):
    train, val, store = data
    settings = {**SETTINGS, "precision": "float32", "epochs": 4, "learning_rate": 3e-3, "pct_start": 0.3}
    history = train_model(train, val, store, settings, PATCH, tmp_path / "m.pt")
    rates = history["learning_rate"].to_numpy()
    # one cycle: warm up from max / 25 towards the maximum, then anneal to far below the start
    assert rates[0] > 3e-3 / 25 and rates.max() > 0.5 * 3e-3
    assert rates[-1] < 0.25 * 3e-3 / 25 and all(np.diff(rates[1:]) < 0)
    _, meta = load_checkpoint(tmp_path / "m.pt")
    best = int(history["val_roc_auc"].to_numpy().argmax())  # the first of equal bests
    assert meta["epoch"] == best + 1
    assert meta["val_roc_auc"] == pytest.approx(history["val_roc_auc"].max())


def test_early_stopping_ends_training_after_patience_epochs_without_gain(data, tmp_path, caplog):
    train, val, store = data
    one_class = val[val["label"] == 1].reset_index(drop=True)  # an AUC that can never improve
    settings = {**SETTINGS, "precision": "float32", "epochs": 6, "patience": 2}
    with caplog.at_level(logging.INFO, logger="traversability.training"):
        history = train_model(train, one_class, store, settings, PATCH, tmp_path / "m.pt")
    assert len(history) == 3  # epoch 1 kept, then two epochs without gain
    assert "early stop: no improvement for 2 epochs" in caplog.text
    assert load_checkpoint(tmp_path / "m.pt")[1]["epoch"] == 1
