"""Quality of one training on an existing dataset, per split and per map.

Run (after the data stages of a preset, e.g. ``snakemake -j2 results/krock/dataset/train.parquet
--configfile configs/thesis.yaml``):

    python benchmarks/quality.py [--root .] [--architecture microresnet-7x7-se] [--epochs 5]
                                 [--samples-per-epoch 150000] [--learning-rate 1e-3]
                                 [--weight-decay 1e-4] [--label-smoothing 0]
                                 [--no-augment] [--mirror 0.5] [--map-errors] [--seed 0]
                                 [--train-table TABLE.parquet] [--patch-shift M] [--out /tmp/quality]

``--mirror P`` mirrors a share P of the training patches left-right about the heading axis
(augment.AugmentSpec.p_mirror); every split is also scored with the test-time mirror average
(the mean probability of a patch and of its mirror), printed as "mirror-averaged".
``--map-errors`` adds the default config's elevation-map errors (per-cell noise on 30 % of the
patches, registration steps and inpainted gaps on 20 % each: augment.AugmentSpec's p_map_*).
``--patch-shift M`` crops every patch of the run again, the patch moved M metres forward with
its size kept (``calibration.patch_shift``: M less of the footprint behind the pose sensor, M
more ground ahead), into ``--out``/shifted/ from the run's parsed poses and maps, and trains and
scores on those: the same poses, labels and splits, another view of the ground.

Trains with the project's ``train_model`` (the best epoch by validation ROC AUC is kept),
then prints ROC AUC and accuracy on validation, test and evaluation, and ROC AUC per map and
texture: where the model errs. Writes the model and the per-patch predictions to ``--out``.
"""

from __future__ import annotations

import argparse
import json
import logging
import time
from pathlib import Path

import numpy as np
import pandas as pd
import torch

from traversability.dataset import PatchStore
from traversability.inference import load_checkpoint, predict_table
from traversability.metrics import classification_metrics
from traversability.patches import crop_run, patch_geometry
from traversability.training import train_model


class MirroredStore:
    """A PatchStore's patches mirrored left-right about the heading axis (rows reversed)."""

    def __init__(self, store: PatchStore):
        self.store = store

    def gather(self, files, indices):
        return np.ascontiguousarray(self.store.gather(files, indices)[:, ::-1, :])


def crop_shifted(root: Path, tables, calibration: dict, shift: float, out: Path) -> dict:
    """Crop every patch file the tables point at again, the patch ``shift`` m forward, into
    ``out`` under the same relative names; the shifted geometry's ``patch`` record."""
    footprint = calibration["footprint"]
    geometry = patch_geometry(
        footprint["behind"],
        footprint["ahead"],
        calibration["advancement_mean"],
        calibration["patch"]["resolution"],
        shift,
    )
    files = sorted(set().union(*(set(table["patch_file"]) for table in tables)))
    for patch_file in files:
        path = Path(patch_file)  # <results>/{robot}/patches/{map}-{texture}-{spawn}.npy
        heightmap = root / path.parents[2] / "maps" / f"{path.stem.rsplit('-', 1)[0]}.npz"
        crop_run(heightmap, root / path.parents[1] / "parsed" / f"{path.stem}.parquet", geometry, out / path)
    logging.info("cropped %d patch files with the patch %g m forward: %s", len(files), shift, geometry.to_dict())
    return geometry.to_dict()


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--root", type=Path, default=Path("."), help="folder holding results/ (default .)")
    parser.add_argument("--architecture", default="microresnet-7x7-se")
    parser.add_argument("--epochs", type=int, default=5)
    parser.add_argument("--samples-per-epoch", type=int, default=150000)
    parser.add_argument("--learning-rate", type=float, default=1e-3)
    parser.add_argument("--weight-decay", type=float, default=1e-4)
    parser.add_argument("--label-smoothing", type=float, default=0.0)
    parser.add_argument(
        "--label-margin", type=float, default=0.0, help="soft targets: logistic spread about the threshold (m)"
    )
    parser.add_argument("--no-augment", action="store_true", help="train without augmentation")
    parser.add_argument("--mirror", type=float, default=0.0, help="share of training patches mirrored left-right")
    parser.add_argument("--map-errors", action="store_true", help="add the default config's elevation-map errors")
    parser.add_argument(
        "--threshold", type=float, default=0.2, help="the dataset's threshold (m), stored with the model"
    )
    parser.add_argument("--robot", default="krock", help="the robot whose results/{robot}/ to read (default krock)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--out", type=Path, default=Path("/tmp/quality"))
    parser.add_argument(
        "--patch-shift", type=float, default=0.0, help="crop the patches again, moved this far forward (m)"
    )
    parser.add_argument(
        "--train-table", type=Path, help="train on this table instead of the run's train split (benchmarks/active.py)"
    )
    args = parser.parse_args()
    errors = dict(p_map_noise=0.3, map_noise=[0.0, 0.05], p_map_step=0.2, p_map_gap=0.2) if args.map_errors else {}
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s")
    results = args.root / "results" / args.robot
    splits = {s: pd.read_parquet(results / "dataset" / f"{s}.parquet") for s in ("train", "val", "test", "evaluation")}
    if args.train_table is not None:
        splits["train"] = pd.read_parquet(args.train_table)
    calibration = json.loads((results / "calibration.json").read_text())
    patch = {**calibration["patch"], "threshold": args.threshold}
    args.out.mkdir(parents=True, exist_ok=True)
    root = args.root
    if args.patch_shift:
        root = args.out / "shifted"
        patch = {
            **crop_shifted(args.root, splits.values(), calibration, args.patch_shift, root),
            "threshold": args.threshold,
        }
    store = PatchStore(root=root)
    model_path = args.out / f"{args.architecture}.pt"
    torch.set_num_threads(args.threads)
    settings = {
        "architecture": args.architecture,
        "epochs": args.epochs,
        "batch_size": 128,
        "samples_per_epoch": args.samples_per_epoch,
        "learning_rate": args.learning_rate,
        "weight_decay": args.weight_decay,
        "label_smoothing": args.label_smoothing,
        "label_margin": args.label_margin,
        "seed": args.seed,
        "augment": None if args.no_augment else {"p_dropout": 0.8, "p_noise": 0.7, "p_mirror": args.mirror, **errors},
    }
    start = time.perf_counter()
    history = train_model(
        splits["train"], splits["val"], store, settings, patch, model_path, threads=args.threads, resume=False
    )
    print(history.to_string(index=False))
    model, _ = load_checkpoint(model_path)
    for name in ("val", "test", "evaluation"):
        table = splits[name].assign(
            probability=predict_table(model, splits[name], store),
            mirrored=predict_table(model, splits[name], MirroredStore(store)),
        )
        table.to_parquet(args.out / f"{name}.predictions.parquet")
        labels = table["label"].to_numpy()
        scores = classification_metrics(labels, table["probability"].to_numpy(), 0.5)
        averaged = classification_metrics(labels, (table["probability"] + table["mirrored"]).to_numpy() / 2, 0.5)
        print(
            f"{name}: ROC AUC {scores['roc_auc']:.3f}, accuracy {scores['accuracy']:.3f}, {len(table):,} patches; "
            f"mirror-averaged ROC AUC {averaged['roc_auc']:.3f}"
        )
        for (map_name, texture), group in table.groupby(["map", "texture"]):
            auc = (
                classification_metrics(group["label"].to_numpy(), group["probability"].to_numpy(), 0.5)["roc_auc"]
                if group["label"].nunique() > 1
                else float("nan")
            )
            print(
                f"    {map_name:14s} {texture:7s} {len(group):7,d} patches, {group['label'].mean():5.0%} traversable, "
                f"ROC AUC {auc:.3f}"
            )
    print(f"{time.perf_counter() - start:.0f} s")


if __name__ == "__main__":
    main()
