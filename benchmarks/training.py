"""Training throughput, side by side: the project's training loop (traversability.training,
channels-last, batch augmentation, patches read from disk a batch at a time) against a plain eager PyTorch loop
of the same model and batch size on in-memory tensors, in one run.

Run: python benchmarks/training.py [--samples N] [--threads T]
Prints samples per second of each, the ratio, and the share of the project loop's time
spent waiting on data.
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import torch

from traversability.dataset import PatchStore
from traversability.models import build_model
from traversability.training import train_model


def plain_loop(patches: np.ndarray, labels: np.ndarray, batch_size: int, architecture: str) -> float:
    """Samples per second of one epoch of the textbook eager loop."""
    model = build_model(architecture, input_size=patches.shape[-1])
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-3)
    criterion = torch.nn.CrossEntropyLoss()
    x_all, y_all = torch.from_numpy(patches.astype(np.float32)).unsqueeze(1), torch.from_numpy(labels)
    model.train()
    start = time.perf_counter()
    for first in range(0, len(labels), batch_size):
        x, y = x_all[first:first + batch_size], y_all[first:first + batch_size]
        optimizer.zero_grad()
        criterion(model(x), y).backward()
        optimizer.step()
    return len(labels) / (time.perf_counter() - start)


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--samples", type=int, default=6400)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--architecture", default="microresnet-7x7-se")
    parser.add_argument("--batch-size", type=int, default=128)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    rng = np.random.default_rng(0)
    size = 78
    patches = rng.normal(0, 0.05, (args.samples, size, size)).astype(np.float16)
    labels = rng.integers(0, 2, args.samples)
    with tempfile.TemporaryDirectory() as folder:
        np.save(Path(folder) / "p.npy", patches)
        table = pd.DataFrame({"patch_file": "p.npy", "patch_index": np.arange(args.samples), "label": labels,
                              "advancement": labels * 0.5})
        val = table.iloc[:256]
        history = train_model(table, val, PatchStore(folder),
                              {"architecture": args.architecture, "epochs": 1, "batch_size": args.batch_size,
                               "augment": {"p_dropout": 0.8, "p_noise": 0.7}},
                              {"behind": 0.71, "ahead": 0.84, "resolution": 0.02, "size": size, "threshold": 0.2},
                              Path(folder) / "m.pt", threads=args.threads)
    ours = float(history["samples_per_second"].iloc[0])
    wait = float(history["data_wait_share"].iloc[0])
    plain = plain_loop(patches, labels, args.batch_size, args.architecture)
    print(f"{args.architecture}, batch {args.batch_size}, {args.threads} threads, {args.samples} samples")
    print(f"project loop (augmented, read from disk): {ours:8.0f} samples/s, waiting on data {100 * wait:.1f} %")
    print(f"plain eager loop (in memory):            {plain:8.0f} samples/s")
    print(f"ratio: {ours / plain:.2f}x")


if __name__ == "__main__":
    main()
