"""Fault tolerance: a training killed between epochs resumes to the same model, and a
workflow SIGKILLed during simulation or training, then restarted, ends with the same files
as one that never stopped.

The training tests run in-process on a small synthetic dataset; the workflow tests (slow)
run Snakemake on the tiny config in a copy of the workflow.
"""

import json
import logging
import os
import re
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
import torch
import yaml
from conftest import copy_without, snakemake

from traversability import training
from traversability.dataset import PatchStore
from traversability.training import TIMING_COLUMNS, resume_path, train_model

SIZE = 24
PATCH = {"size": SIZE, "resolution": 0.02, "ahead": 0.5, "threshold": 0.2}


class Killed(Exception):
    """Stands in for SIGKILL inside the test process."""


@pytest.fixture(scope="module")
def patches(tmp_path_factory):
    """(train, val, store): 160 + 48 random patches whose label is whether their centre is high."""
    root = tmp_path_factory.mktemp("patches")
    rng = np.random.default_rng(0)
    data = rng.normal(0.0, 0.05, (208, SIZE, SIZE)).astype(np.float32)
    np.save(root / "p.npy", data)
    centre = data[:, SIZE // 3 : 2 * SIZE // 3, SIZE // 3 : 2 * SIZE // 3].mean(axis=(1, 2))
    table = pd.DataFrame(
        {
            "patch_file": "p.npy",
            "patch_index": np.arange(len(data)),
            "label": (centre > 0).astype(np.int64),
            "advancement": centre.astype(np.float32),
        }
    )
    return table.iloc[:160].reset_index(drop=True), table.iloc[160:].reset_index(drop=True), PatchStore(root=root)


def crash_in_epoch(monkeypatch, epoch: int):
    """Make the training batches of ``epoch`` (1-based) raise Killed after one batch: the
    state of epoch - 1 is on disk, epoch's is half-way in memory."""
    original, calls = training.batches, {"n": 0}

    def batches(table, store, batch_size, shuffle, seed=0, limit=None):
        if shuffle:
            calls["n"] += 1
        for i, batch in enumerate(original(table, store, batch_size, shuffle, seed, limit)):
            if shuffle and calls["n"] == epoch and i == 1:
                raise Killed(f"killed in epoch {epoch}")
            yield batch

    monkeypatch.setattr(training, "batches", batches)


def without_timings(history: pd.DataFrame) -> pd.DataFrame:
    return history.drop(columns=list(TIMING_COLUMNS))


def assert_same_checkpoint(first: Path, second: Path):
    assert first.read_bytes() == second.read_bytes()
    a, b = (torch.load(p, weights_only=True) for p in (first, second))
    assert json.dumps(a["meta"], sort_keys=True) == json.dumps(b["meta"], sort_keys=True)  # NaN AUCs too
    assert a["state_dict"].keys() == b["state_dict"].keys()
    for key in a["state_dict"]:
        assert torch.equal(a["state_dict"][key], b["state_dict"][key]), key


SETTINGS = [
    # AdamW, augmentation (its own generator), the default architecture
    dict(
        architecture="microresnet-7x7-se",
        epochs=4,
        batch_size=32,
        samples_per_epoch=96,
        seed=3,
        augment={"noise_images": 8},
    ),
    # SGD, dropout (the global torch generator), early stop, regression
    dict(
        architecture="original",
        task="regression",
        optimizer="sgd",
        learning_rate=0.01,
        epochs=5,
        batch_size=32,
        seed=4,
        patience=2,
    ),
]


@pytest.mark.parametrize("settings", SETTINGS, ids=["microresnet-augment", "original-sgd-regression"])
@pytest.mark.parametrize("killed_in", [2, 3])
def test_a_resumed_training_ends_with_the_same_model_and_history(
    patches, tmp_path, monkeypatch, caplog, settings, killed_in
):
    train, val, store = patches
    straight = train_model(train, val, store, settings, PATCH, tmp_path / "straight.pt")
    assert not resume_path(tmp_path / "straight.pt").exists()  # removed once done

    model = tmp_path / "resumed.pt"
    with monkeypatch.context() as patch:
        crash_in_epoch(patch, killed_in)
        with pytest.raises(Killed):
            train_model(train, val, store, settings, PATCH, model)
    assert resume_path(model).is_file()
    model.unlink()  # as Snakemake removes a failed job's outputs
    with caplog.at_level(logging.INFO, logger="traversability.training"):
        resumed = train_model(train, val, store, settings, PATCH, model)
    assert f"resumed from epoch {killed_in - 1} of {settings['epochs']}" in caplog.text
    pd.testing.assert_frame_equal(without_timings(resumed), without_timings(straight))
    assert_same_checkpoint(tmp_path / "straight.pt", model)
    assert not resume_path(model).exists()


@pytest.mark.parametrize("settings", SETTINGS, ids=["microresnet-augment", "original-sgd-regression"])
def test_a_training_killed_after_its_last_epoch_does_not_train_again(patches, tmp_path, monkeypatch, caplog, settings):
    """Killed between the last resume file and its removal (after the last epoch, or after
    the early stop): the rerun trains no further epoch."""
    train, val, store = patches
    straight = train_model(train, val, store, settings, PATCH, tmp_path / "straight.pt")
    original = training.torch_write

    def write_then_die(path, data):
        original(path, data)
        if path == resume_path(model) and (data["stopped"] or data["epoch"] == settings["epochs"]):
            raise Killed("killed before the resume file was removed")

    model = tmp_path / "resumed.pt"
    with monkeypatch.context() as patch:
        patch.setattr(training, "torch_write", write_then_die)
        with pytest.raises(Killed):
            train_model(train, val, store, settings, PATCH, model)
    model.unlink()
    with caplog.at_level(logging.INFO, logger="traversability.training"):
        resumed = train_model(train, val, store, settings, PATCH, model)
    assert f"resumed from epoch {len(straight)} of {settings['epochs']}" in caplog.text
    assert not [m for m in caplog.messages if re.match(r"epoch \d+/", m)]  # no epoch trained
    pd.testing.assert_frame_equal(without_timings(resumed), without_timings(straight))
    assert_same_checkpoint(tmp_path / "straight.pt", model)


def test_the_resume_file_holds_plain_data_only(patches, tmp_path, monkeypatch):
    train, val, store = patches
    crash_in_epoch(monkeypatch, 2)
    with pytest.raises(Killed):
        train_model(train, val, store, SETTINGS[0], PATCH, tmp_path / "m.pt")
    state = torch.load(resume_path(tmp_path / "m.pt"), weights_only=True)  # no pickled objects
    assert state["epoch"] == 1 and len(state["history"]) == 1 and state["best"]["epoch"] == 1
    assert resume_path(tmp_path / "m.pt").name == "m.resume.pt"


@pytest.mark.parametrize("change", ["settings", "data"])
def test_a_resume_file_of_other_settings_or_data_is_ignored(patches, tmp_path, monkeypatch, caplog, change):
    train, val, store = patches
    if change == "settings":
        settings, data = {**SETTINGS[0], "epochs": 2, "learning_rate": 0.002}, train
    else:  # same sizes, one label flipped
        settings, data = SETTINGS[0], train.assign(label=train["label"].where(train.index != 0, 1 - train["label"]))
    straight = train_model(data, val, store, settings, PATCH, tmp_path / "straight.pt")
    with monkeypatch.context() as patch:
        crash_in_epoch(patch, 2)
        with pytest.raises(Killed):
            train_model(train, val, store, SETTINGS[0], PATCH, tmp_path / "m.pt")
    with caplog.at_level(logging.INFO, logger="traversability.training"):
        history = train_model(data, val, store, settings, PATCH, tmp_path / "m.pt")
    assert "other settings or data; training from scratch" in caplog.text and "resumed" not in caplog.text
    pd.testing.assert_frame_equal(without_timings(history), without_timings(straight))
    assert_same_checkpoint(tmp_path / "straight.pt", tmp_path / "m.pt")


def test_an_unreadable_resume_file_is_ignored(patches, tmp_path, caplog):
    train, val, store = patches
    resume_path(tmp_path / "m.pt").write_bytes(b"not a torch file")
    settings = {**SETTINGS[0], "epochs": 1}
    with caplog.at_level(logging.INFO, logger="traversability.training"):
        history = train_model(train, val, store, settings, PATCH, tmp_path / "m.pt")
    assert "not a readable resume file" in caplog.text and len(history) == 1
    assert not resume_path(tmp_path / "m.pt").exists()


# -- the workflow, SIGKILLed and restarted ------------------------------------------------

CONFIG = "configs/tiny.yaml"
DATASET = "results/krock/dataset/summary.json"
FINAL = "final/microresnet-7x7-se-classification-0"  # configs/tiny.yaml's final model
METRICS = f"results/krock/metrics/{FINAL}.json"
PREDICTIONS = f"results/krock/metrics/{FINAL}.predictions.parquet"
REPEATS = "results/krock/repeatability/repeats.parquet"


def group_alive(group: int) -> list[int]:
    """Processes of process group ``group`` that are not zombies."""
    alive = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                fields = (entry / "stat").read_text().rsplit(")", 1)[1].split()
            except OSError:  # ended meanwhile
                continue
            if int(fields[2]) == group and fields[0] != "Z":
                alive.append(int(entry.name))
    return alive


def run_and_kill(workdir: Path, args: list[str], ready, timeout: float = 300.0) -> None:
    """Start ``snakemake args`` in ``workdir`` in a process group of its own and SIGKILL the
    whole group (Snakemake and its jobs) as soon as ``ready()`` holds; return once none of
    its processes is left."""
    with open(workdir / "killed.log", "w") as out:
        process = subprocess.Popen(
            [sys.executable, "-m", "snakemake", *args],
            cwd=workdir,
            stdout=out,
            stderr=subprocess.STDOUT,
            start_new_session=True,
        )
    try:
        deadline = time.monotonic() + timeout
        while not ready():
            if process.poll() is not None:
                raise AssertionError(
                    f"snakemake ended before the kill (status {process.returncode}):\n"
                    + (workdir / "killed.log").read_text()[-3000:]
                )
            if time.monotonic() > deadline:
                raise AssertionError(f"not ready to be killed after {timeout:.0f} s")
            time.sleep(0.02)
    finally:
        try:
            os.killpg(process.pid, signal.SIGKILL)
        except ProcessLookupError:
            pass
        process.wait()
        deadline = time.monotonic() + 30
        while group_alive(process.pid) and time.monotonic() < deadline:
            time.sleep(0.05)
    assert not group_alive(process.pid)


def restart(workdir: Path, target: str) -> bool:
    """The README's command after a kill, to completion. The killed Snakemake's lock stays
    behind (--unlock), and a job whose output was on disk is incomplete (--rerun-incomplete,
    added only where Snakemake asks for it). Returns whether it asked."""
    snakemake(workdir, "--unlock", target, "--configfile", CONFIG)
    first = snakemake(workdir, "-j2", target, "--configfile", CONFIG, check=False)
    if first.returncode == 0:
        return False
    assert "--rerun-incomplete" in first.stdout + first.stderr, first.stdout[-3000:] + first.stderr[-3000:]
    snakemake(workdir, "-j2", target, "--configfile", CONFIG, "--rerun-incomplete")
    return True


def assert_same_files(first: Path, second: Path, folders) -> int:
    """Byte-identical files (their names and contents) in ``folders`` of two workdirs (the
    files directly in each folder, not its subfolders')."""
    compared = 0
    for folder in folders:
        names = sorted(p.name for p in (first / "results" / "krock" / folder).iterdir() if p.is_file())
        assert names == sorted(p.name for p in (second / "results" / "krock" / folder).iterdir() if p.is_file()), folder
        for name in names:
            a, b = first / "results" / "krock" / folder / name, second / "results" / "krock" / folder / name
            assert a.read_bytes() == b.read_bytes(), f"{folder}/{name}"
            compared += 1
    return compared


# the tuples whose simulations the kill interrupts: a training map's and a held-out map's, so
# that the merge and the repeatability walks of both kinds of map run again after the restart
AGAIN = ("bars1-none-random", "ridges-none-random")


@pytest.fixture(scope="module")
def killed_in_simulation(finished, tmp_path_factory):
    """(workdir, tuples): a copy of the finished tiny run without AGAIN's tuples' files, run to
    the dataset and SIGKILLed while they were half-way (one run done, the outputs not written),
    then restarted to the dataset. (A copy, not a run from scratch: the jobs the kill hits are
    what is tested, and the rest of the dataset is the finished run's.)"""
    workdir = copy_without(finished, tmp_path_factory.mktemp("killed") / "workflow", AGAIN)
    runs, logs = workdir / "results" / "krock" / "runs", workdir / "results" / "logs" / "simulate" / "krock"
    # and the merged dataset after them, and the simulations' logs, which the kill waits for
    for name in AGAIN:
        (logs / f"{name}.log").unlink()
    shutil.rmtree(workdir / "results" / "krock" / "dataset")

    def half_way():
        return [
            log.stem
            for log in logs.glob("*.log")
            if "run 1/" in log.read_text() and not (runs / f"{log.stem}.runs.parquet").exists()
        ]

    run_and_kill(workdir, ["-j2", DATASET, "--configfile", CONFIG], half_way)
    interrupted = half_way()
    assert interrupted and set(interrupted) <= set(AGAIN), interrupted
    for name in interrupted:  # atomic writes: nothing under an output's name yet
        assert not (runs / f"{name}.parquet").exists()
    restart(workdir, DATASET)
    return workdir, interrupted


@pytest.mark.slow
def test_a_workflow_killed_in_simulation_ends_with_the_same_dataset(finished, killed_in_simulation):
    """Killed and restarted, a run ends with the files of the tiny run that never stopped
    (conftest's ``finished``): byte-identical trajectories, patches, labels and splits, so the
    same config and seed give the same files whatever happened on the way."""
    workdir, interrupted = killed_in_simulation
    for name in interrupted:  # the killed jobs ran again, from the start
        assert "run 1/" in (workdir / "results" / "logs" / "simulate" / "krock" / f"{name}.log").read_text()
    compared = assert_same_files(finished, workdir, ("runs", "parsed", "patches", "labels", "dataset"))
    assert compared >= 4 * 5 + 5


@pytest.mark.slow
def test_the_repeatability_walks_of_a_second_run_are_the_same(finished, killed_in_simulation):
    workdir, _ = killed_in_simulation
    snakemake(workdir, "-j2", REPEATS, "--configfile", CONFIG)
    assert assert_same_files(finished, workdir, ("repeatability",)) >= 2
    assert assert_same_files(finished, workdir, ("repeatability/maps",)) >= 2


@pytest.mark.slow
def test_a_workflow_killed_in_training_resumes_to_the_same_model(finished, tmp_path):
    # a copy of the finished run without the final model and its metrics: the kill hits its
    # training, the selection before it is the finished run's
    workdir = tmp_path / "workflow"
    shutil.copytree(finished, workdir, symlinks=True)  # copy2: modification times kept
    model = workdir / "results" / "krock" / "models" / f"{FINAL}.pt"
    for gone in (model, model.with_suffix(".history.csv"), workdir / METRICS, workdir / PREDICTIONS):
        gone.unlink()
    run_and_kill(workdir, ["-j2", METRICS, "--configfile", CONFIG], resume_path(model).exists)
    assert model.exists() and not (workdir / "results" / "krock" / "models" / f"{FINAL}.history.csv").exists()
    assert restart(workdir, METRICS)  # the model file was on disk: Snakemake asks
    log = (workdir / "results" / "logs" / "train" / "krock" / f"{FINAL}.log").read_text()
    epochs = yaml.safe_load((workdir / CONFIG).read_text())["training"]["epochs"]
    resumed = re.search(r"resumed from epoch (\d+) of (\d+)", log)
    assert resumed and 1 <= int(resumed[1]) < epochs == int(resumed[2]), log
    assert not resume_path(model).exists()

    straight = finished  # the tiny run that never stopped, trained the same way
    assert "resumed" not in (straight / "results" / "logs" / "train" / "krock" / f"{FINAL}.log").read_text()
    assert (straight / METRICS).read_bytes() == (workdir / METRICS).read_bytes()
    assert (straight / PREDICTIONS).read_bytes() == (workdir / PREDICTIONS).read_bytes()
    assert_same_checkpoint(straight / "results" / "krock" / "models" / f"{FINAL}.pt", model)
    histories = [
        pd.read_csv(root / "results" / "krock" / "models" / f"{FINAL}.history.csv") for root in (straight, workdir)
    ]
    pd.testing.assert_frame_equal(*map(without_timings, histories))
    assert json.loads((workdir / METRICS).read_text())
