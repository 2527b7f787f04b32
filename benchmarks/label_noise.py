"""How repeatable is a label? The ceiling that the simulator's own spread puts on ROC AUC, per map.

For a sample of the poses of each map (and texture) of a split (validation by default), the
robot is walked again from that very pose ``--repeats`` times:
:func:`traversability.robustness.simulate_ground_truth` spawns it behind the pose so that its
flat-ground walk reaches the pose after ``drop_first`` seconds, with up to ``--jitter`` metres
and ``--yaw-jitter`` radians of spawn noise, and measures the advancement over ``dt`` as the
dataset does. Each repeat is labelled by the dataset's threshold.

Printed per map: the share of pairs of repeats that agree; the **ceiling ROC AUC**, that of
predicting one repeat's label by the mean label of the others (a predictor that knows the
terrain exactly, scored against walks that start afresh from the pose; the dataset's walks,
already under way, can be less noisy, so a model may beat it there); and, given
``--predictions`` (the ``val.predictions.parquet`` that ``benchmarks/quality.py`` writes),
the model's ROC AUC on the same poses against the dataset's labels and against the repeats.

Run (after the data stages of a preset; one simulation ~0.2 s):

    python benchmarks/label_noise.py [--root .] [--config config.yaml] [--poses 60]
                                     [--repeats 4] [--jitter 0.01] [--yaw-jitter 0.02]
                                     [--maps bumps1,bars1] [--split val]
                                     [--predictions /tmp/quality/val.predictions.parquet]
                                     [--jobs 2] [--out /tmp/label_noise.parquet]
"""

from __future__ import annotations

import argparse
import os
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
import pandas as pd
import yaml
from sklearn.metrics import roc_auc_score

from traversability.dataset import label
from traversability.io import load_heightmap
from traversability.metrics import repeat_agreement, repeat_ceiling_auc
from traversability.robot import gait_spec, robot_spec
from traversability.robustness import flat_start_offset, simulate_ground_truth
from traversability.simulation import physics_spec


def repeat_labels(repeats, threshold: float):
    """(poses, repeats) advancements (NaN: the walk failed) as 0/1 labels, NaN kept."""
    advancements = np.array(list(repeats), dtype=float)
    done = np.isfinite(advancements)
    return advancements, np.where(done, label(np.where(done, advancements, 0.0), threshold), np.nan)


def _repeat_group(job: dict) -> list[dict]:
    heights, resolution = load_heightmap(job["heightmap"])
    robot, gait, physics = robot_spec(job["robot"]), gait_spec(job["gait"]), physics_spec(job["physics"])
    offset = flat_start_offset(robot, gait, physics, job["drop_first"], resolution, job["urdf"])
    out = []
    for pose in job["poses"]:
        truth = simulate_ground_truth(heights, resolution, (pose["x"], pose["y"], pose["yaw"]), robot, gait, physics,
                                      dt=job["dt"], runs=job["repeats"], seed=int(pose["seed"]),
                                      drop_first=job["drop_first"], offset=offset, position_jitter=job["jitter"],
                                      yaw_jitter=job["yaw_jitter"], urdf_path=job["urdf"])
        out.append({**pose, "repeats": truth["advancements"].tolist()})
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--root", type=Path, default=Path("."), help="folder holding results/ (default .)")
    parser.add_argument("--config", type=Path, default=Path("config.yaml"), help="the preset that made the data")
    parser.add_argument("--poses", type=int, default=60, help="validation poses per map and texture (default 60)")
    parser.add_argument("--repeats", type=int, default=4, help="walks from each pose (default 4)")
    parser.add_argument("--jitter", type=float, default=0.01, help="spawn noise in x and y: up to this many metres "
                        "(default 0.01, half a pixel)")
    parser.add_argument("--yaw-jitter", type=float, default=0.02, help="spawn noise in yaw (rad, default 0.02)")
    parser.add_argument("--maps", default=None, help="comma-separated maps (default: every validation map)")
    parser.add_argument("--split", default="val", choices=["val", "test", "evaluation"],
                        help="the poses' split (default val); ignored with --predictions")
    parser.add_argument("--predictions", type=Path, default=None,
                        help="a {split}.predictions.parquet of quality.py: its split's poses, with the model's scores")
    parser.add_argument("--jobs", type=int, default=os.cpu_count(), help="processes (default: the CPUs)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("/tmp/label_noise.parquet"))
    args = parser.parse_args()

    config = yaml.safe_load(args.config.read_text())
    results = args.root / "results"
    dataset = config["dataset"]
    threshold = float(dataset["threshold"])
    val = pd.read_parquet(args.predictions if args.predictions else results / "dataset" / f"{args.split}.parquet")
    if args.maps:
        val = val[val["map"].isin(args.maps.split(","))]
    rng = np.random.default_rng(args.seed)
    jobs = []
    for (map_name, texture, spawn), group in val.groupby(["map", "texture", "spawn"]):
        parsed = pd.read_parquet(results / "parsed" / f"{map_name}-{texture}-{spawn}.parquet",
                                 columns=["run", "t", "x", "y", "yaw"])
        rows = group.merge(parsed, on=["run", "t"], how="inner")
        rows = rows.iloc[rng.permutation(len(rows))[:args.poses]]
        keep = ["map", "texture", "spawn", "run", "t", "x", "y", "yaw", "advancement", "label"]
        keep += ["probability"] if "probability" in rows else []
        poses = rows[keep].assign(seed=rng.integers(0, 2**31, len(rows))).to_dict("records")
        # one job per map row; split in two so that both processes stay busy on few maps
        for half in (poses[::2], poses[1::2]):
            if half:
                jobs.append({"heightmap": str(results / "maps" / f"{map_name}-{texture}.npz"), "poses": half,
                             "robot": config["robot"],  # robot_spec takes the body's keys
                             "gait": config["robot"].get("gait", {}), "physics": config["simulation"],
                             "urdf": str(results / "robot" / f"{config['robot'].get('name', 'krock')}.urdf"),
                             "dt": float(dataset["dt"]), "drop_first": float(dataset.get("drop_first", 1.0)),
                             "repeats": args.repeats, "jitter": args.jitter,
                             "yaw_jitter": args.yaw_jitter})
    count = sum(len(j["poses"]) for j in jobs)
    print(f"{count} poses x {args.repeats} repeats on {len(jobs)} jobs, {args.jobs} processes")
    start = time.perf_counter()
    with ProcessPoolExecutor(args.jobs) as pool:
        records = [r for part in pool.map(_repeat_group, jobs) for r in part]
    print(f"{count * args.repeats} walks in {time.perf_counter() - start:.0f} s\n")
    table = pd.DataFrame(records)
    table.to_parquet(args.out)
    lines = []
    for (map_name, texture), group in table.groupby(["map", "texture"]):
        advancements, labels = repeat_labels(group["repeats"], threshold)
        mean_label = np.nanmean(labels, axis=1)
        line = {"map": map_name, "texture": texture, "poses": len(group),
                "traversable": float(np.nanmean(labels)), "agreement": repeat_agreement(labels),
                "ceiling_auc": repeat_ceiling_auc(labels),
                "spread_m": float(np.nanmean(np.nanstd(advancements, axis=1)))}
        if "probability" in group and group["label"].nunique() == 2:
            line["model_auc"] = float(roc_auc_score(group["label"], group["probability"]))
        fine = np.isfinite(mean_label)
        if "probability" in group and len(np.unique(np.round(mean_label[fine]))) == 2:
            line["model_auc_vs_repeats"] = float(roc_auc_score(np.round(mean_label[fine]),
                                                               group["probability"].to_numpy()[fine]))
        lines.append(line)
    summary = pd.DataFrame(lines)
    pd.set_option("display.width", 200)
    print(summary.to_string(index=False, float_format=lambda v: f"{v:.3f}"))
    _, labels = repeat_labels(table["repeats"], threshold)
    print(f"\nall maps: agreement {repeat_agreement(labels):.3f}, ceiling ROC AUC {repeat_ceiling_auc(labels):.3f}")
    if "probability" in table:
        print(f"model ROC AUC on these poses (dataset labels): {roc_auc_score(table['label'], table['probability']):.3f}")
    print(f"per-pose repeats in {args.out}")


if __name__ == "__main__":
    main()
