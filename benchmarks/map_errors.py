"""The estimator on the maps users have: ROC AUC on a held-out map under an elevation map's errors.

A user's DEM is noisy, coarse, blurred, stitched and gappy (traversability.map_errors models
each). For a sample of the poses of a held-out map of a finished run (the real-DEM test map
``quarry`` by default), the map is corrupted as a whole, every pose's patch is cut from the
corrupted map exactly as ``trav predict`` cuts it (made relative to the corrupted height under
the pose sensor), and each model's ROC AUC against the simulator's labels (walked on the
clean map) is printed, models side by side: the default model against one trained with the
map-error augmentation, say.

Run (after a pipeline run, e.g. ``snakemake -j2 results/report.html``):

    python benchmarks/map_errors.py [--root .] [--robot krock] [--map quarry] [--patches 3000]
                                    [--models results/krock/models/best.pt other.pt ...]
                                    [--seeds 3] [--out /tmp/map_errors.parquet]

Each error is drawn ``--seeds`` times (different noise, lines, gaps) and the ROC AUC averaged.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np
import pandas as pd
import torch
from sklearn.metrics import roc_auc_score

from traversability import io, map_errors
from traversability.inference import load_checkpoint, predict_poses
from traversability.patches import Cropper, PatchGeometry

# (name, error, amount): the rows of the table, clean first
CONDITIONS = [
    ("clean", "noise", 0.0),
    ("noise 1 cm", "noise", 0.01),
    ("noise 2 cm", "noise", 0.02),
    ("noise 5 cm", "noise", 0.05),
    ("noise 5 cm, 10 cm cells", "noise", 0.05),
    ("blur 4 cm", "blur", 0.04),
    ("10 cm cells", "coarse", 0.10),
    ("steps 2 cm", "steps", 0.02),
    ("steps 5 cm", "steps", 0.05),
    ("gaps 5 %, inpainted", "gaps", 0.05),
    ("gaps 20 %, inpainted", "gaps", 0.20),
]
OPTIONS = {"noise 5 cm, 10 cm cells": {"cell": 0.10}}


def sample_poses(root: Path, robot: str, map_name: str, count: int, seed: int) -> pd.DataFrame:
    """Up to ``count`` labelled poses (texture, row, col, yaw, label) of ``map_name``'s runs."""
    frames = []
    for labels_file in sorted((root / "results" / robot / "labels").glob(f"{map_name}-*.parquet")):
        labels = pd.read_parquet(labels_file, columns=["texture", "run", "t", "label"])
        parsed = pd.read_parquet(
            root / "results" / robot / "parsed" / labels_file.name, columns=["run", "t", "row", "col", "yaw"]
        )
        frames.append(labels.merge(parsed, on=["run", "t"], how="inner"))
    if not frames:
        raise SystemExit(
            f"no labels of map {map_name!r} under {root / 'results' / robot / 'labels'}: run the pipeline first"
        )
    poses = pd.concat(frames, ignore_index=True)
    return poses.sample(min(count, len(poses)), random_state=seed).reset_index(drop=True)


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--root", type=Path, default=Path("."), help="folder holding results/ (default .)")
    parser.add_argument("--robot", default="krock")
    parser.add_argument("--map", default="quarry", help="a held-out map of the run (default quarry)")
    parser.add_argument("--models", nargs="+", type=Path, default=None, help="default: results/ROBOT/models/best.pt")
    parser.add_argument("--patches", type=int, default=3000)
    parser.add_argument("--seeds", type=int, default=3, help="draws of each error (default 3)")
    parser.add_argument("--threads", type=int, default=None)
    parser.add_argument("--out", type=Path, default=Path("/tmp/map_errors.parquet"))
    args = parser.parse_args()
    if args.threads:
        torch.set_num_threads(args.threads)
    models = args.models or [args.root / "results" / args.robot / "models" / "best.pt"]
    loaded = {str(path): load_checkpoint(path) for path in models}
    poses = sample_poses(args.root, args.robot, args.map, args.patches, seed=0)
    print(f"{len(poses)} poses of {args.map} ({poses['label'].mean():.0%} traversable); models: {', '.join(loaded)}")
    rows = []
    for texture, group in poses.groupby("texture"):
        heights, resolution = io.load_heightmap(args.root / "results" / "maps" / f"{args.map}-{texture}.npz")
        for name, error, amount in CONDITIONS:
            for draw in range(args.seeds if amount else 1):
                corrupted = map_errors.apply(heights, resolution, error, amount, seed=draw, **OPTIONS.get(name, {}))
                for path, (model, meta) in loaded.items():
                    geometry = PatchGeometry.from_dict(meta["patch"])
                    cropper = Cropper(corrupted, resolution, geometry, source=args.map)
                    start = time.perf_counter()
                    scores = predict_poses(model, cropper, group["row"], group["col"], group["yaw"])
                    rows.append(
                        dict(
                            condition=name,
                            draw=draw,
                            texture=texture,
                            model=path,
                            patches=len(group),
                            roc_auc=float(roc_auc_score(group["label"], scores)),
                            seconds=time.perf_counter() - start,
                        )
                    )
    table = pd.DataFrame(rows)
    io.write_parquet(table, args.out)
    order = [name for name, _, _ in CONDITIONS]
    summary = table.groupby(["condition", "model"], sort=False)["roc_auc"].agg(["mean", "std"]).reset_index()
    wide = summary.pivot(index="condition", columns="model", values="mean").reindex(order)
    spread = summary.pivot(index="condition", columns="model", values="std").reindex(order)
    print(f"\nROC AUC on {args.map} (mean of {args.seeds} draws; spread in brackets)")
    for condition in order:
        cells = [f"{wide.loc[condition, m]:.3f} ({np.nan_to_num(spread.loc[condition, m]):.3f})" for m in wide.columns]
        print(f"  {condition:<26} " + "  ".join(f"{c:>16}" for c in cells))
    print(f"\ncolumns: {', '.join(wide.columns)}\ntable: {args.out}")


if __name__ == "__main__":
    main()
