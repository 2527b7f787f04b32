"""Training throughput, side by side: the project's training loop (traversability.training,
channels-last, the default config's batch augmentation, patches read from disk a batch at a time) against a plain eager PyTorch loop
of the same model and batch size on in-memory tensors, in one run.

Run: python benchmarks/training.py [--architecture NAME] [--samples N] [--threads T] [--skip-compile]
                                   [--memory-formats]
Prints samples per second of the plain loop and of the project loop in float32, in bfloat16
autocast (where the CPU has it natively, as ``precision: auto`` picks) and compiled, the
ratios, the share of time spent waiting on data and the first epoch's warm-up. With
``--memory-formats``, the project loop in float32 also runs with its tensors channels-last and
contiguous (``training.memory_format``; ``auto`` picks per architecture).
"""

from __future__ import annotations

import argparse
import tempfile
import time
from pathlib import Path

import numpy as np
import pandas as pd
import torch

from traversability import config, precision
from traversability.dataset import PatchStore
from traversability.models import build_model
from traversability.training import train_model

ROOT = Path(__file__).resolve().parents[1]
# the default run's augmentation (the thesis's dropout and noise, the mirror, the map errors):
# the loop is timed as the default trains, augmentation included
DEFAULT_AUGMENT = config.load_yaml(ROOT / "config.yaml")["training"]["augment"]


def plain_loop(patches: np.ndarray, labels: np.ndarray, batch_size: int, architecture: str) -> float:
    """Samples per second of one epoch of the textbook eager loop (after two warm-up steps)."""
    model = build_model(architecture, input_size=patches.shape[-1])
    optimizer = torch.optim.Adam(model.parameters(), lr=1e-3)
    criterion = torch.nn.CrossEntropyLoss()
    x_all, y_all = torch.from_numpy(patches.astype(np.float32)).unsqueeze(1), torch.from_numpy(labels)
    model.train()
    for first in (0, batch_size):  # warm-up: oneDNN picks its kernels on the first calls
        optimizer.zero_grad()
        criterion(model(x_all[first : first + batch_size]), y_all[first : first + batch_size]).backward()
    start = time.perf_counter()
    for first in range(0, len(labels), batch_size):
        x, y = x_all[first : first + batch_size], y_all[first : first + batch_size]
        optimizer.zero_grad()
        criterion(model(x), y).backward()
        optimizer.step()
    return len(labels) / (time.perf_counter() - start)


def project_loop(folder: Path, table: pd.DataFrame, args, **settings) -> pd.DataFrame:
    """History of two epochs of the project's training loop (the second is the steady state:
    the first holds oneDNN's kernel choice and, compiled, the compilation)."""
    return train_model(
        table,
        table.iloc[:256],
        PatchStore(root=folder),
        {
            "architecture": args.architecture,
            "epochs": 2,
            "batch_size": args.batch_size,
            "augment": DEFAULT_AUGMENT,
            **settings,
        },
        {"behind": 0.71, "ahead": 0.84, "resolution": 0.02, "size": 78, "threshold": 0.2},
        folder / "m.pt",
        threads=args.threads,
        resume=False,
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__)
    parser.add_argument("--samples", type=int, default=6400)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--architecture", default="microresnet-7x7-se")
    parser.add_argument("--batch-size", type=int, default=128)
    parser.add_argument("--skip-compile", action="store_true", help="leave out the torch.compile run")
    parser.add_argument(
        "--memory-formats", action="store_true", help="the float32 project loop channels-last and contiguous too"
    )
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    rng = np.random.default_rng(0)
    size = 78
    patches = rng.normal(0, 0.05, (args.samples, size, size)).astype(np.float16)
    labels = rng.integers(0, 2, args.samples)
    runs = {"project loop, float32": dict(precision="float32")}
    if args.memory_formats:
        for layout in ("channels_last", "contiguous"):
            runs[f"project loop, float32, {layout}"] = dict(precision="float32", memory_format=layout)
    if precision.native_bfloat16("cpu"):
        runs["project loop, bfloat16 autocast (auto here)"] = dict(precision="auto")
    if not args.skip_compile:
        runs["project loop, auto precision + torch.compile"] = dict(precision="auto", compile=True)
    print(
        f"{args.architecture}, batch {args.batch_size}, {args.threads} threads, {args.samples} samples per epoch; "
        f"steady state = second epoch"
    )
    # the plain loop first and last, so that a change of machine load shows as a spread
    plain = [plain_loop(patches, labels, args.batch_size, args.architecture)]
    results = {}
    with tempfile.TemporaryDirectory() as folder:
        folder = Path(folder)
        np.save(folder / "p.npy", patches)
        table = pd.DataFrame(
            {
                "patch_file": "p.npy",
                "patch_index": np.arange(args.samples),
                "label": labels,
                "advancement": labels * 0.5,
            }
        )
        for name, settings in runs.items():
            results[name] = project_loop(folder, table, args, **settings)
    plain.append(plain_loop(patches, labels, args.batch_size, args.architecture))
    reference = float(np.mean(plain))
    print(
        f"plain eager loop (float32, in memory): {reference:8.0f} samples/s "
        f"(runs before and after: {plain[0]:.0f}, {plain[1]:.0f})"
    )
    for name, history in results.items():
        first, steady = history.iloc[0], history.iloc[-1]
        warm_up = args.samples / first["samples_per_second"] - args.samples / steady["samples_per_second"]
        print(
            f"{name:46s} {steady['samples_per_second']:8.0f} samples/s = {steady['samples_per_second'] / reference:.2f}x, "
            f"waiting on data {100 * steady['data_wait_share']:.1f} %, first-epoch warm-up {max(warm_up, 0):.0f} s"
        )


if __name__ == "__main__":
    main()
