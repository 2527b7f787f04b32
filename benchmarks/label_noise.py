"""How repeatable is a label? The ceiling that the simulator's own spread puts on ROC AUC, per map.

For a sample of the poses of each map (and texture) of a split (validation by default), the
robot is walked again from that very pose ``--repeats`` times, with up to ``--jitter`` metres
and ``--yaw-jitter`` radians of noise, and each walk's advancement over ``dt`` is labelled by
the dataset's threshold. ``--start under_way`` (the default) replays the pose's own run up to
the pose and walks on from that state after a nudge of that size
(:meth:`traversability.simulation.World.branch`); ``--start fresh`` spawns the robot behind
the pose so that its flat-ground walk reaches it after ``drop_first`` seconds
(:func:`traversability.simulation.simulate_ground_truth`).

Printed per map: the share of pairs of repeats that agree; the **ceiling ROC AUC**, that of
predicting one repeat's label by the mean label of the others (a predictor that knows the
terrain exactly); the **label ROC AUC**, that of predicting the dataset's own labels by the
walks' mean label (under way: a predictor that knows the robot's exact state); and, given
``--predictions`` (the ``val.predictions.parquet`` that ``benchmarks/quality.py`` writes),
the model's ROC AUC on the same poses against the dataset's labels. The work is done by
:mod:`traversability.repeat_walks` (the walks) and :mod:`traversability.repeatability` (the
scores), which the pipeline's ``repeatability`` rule and the report run on a smaller sample.

Run (after the data stages of a preset; one walk takes about 0.4 s on a core):

    python benchmarks/label_noise.py [--root .] [--config config.yaml] [--poses 60]
                                     [--repeats 4] [--jitter 0.01] [--yaw-jitter 0.02]
                                     [--maps bumps1,bars1] [--split val] [--start under_way]
                                     [--predictions /tmp/quality/val.predictions.parquet]
                                     [--jobs 2] [--out /tmp/label_noise.parquet]
"""

from __future__ import annotations

import argparse
import json
import logging
import os
import time
from pathlib import Path

import pandas as pd
import yaml

from traversability.repeat_walks import sample_poses, walk_again
from traversability.repeatability import summarize
from traversability.robots import label_threshold, robot_view, robots_config, threshold_view


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--root", type=Path, default=Path("."), help="folder holding results/ (default .)")
    parser.add_argument("--config", type=Path, default=Path("config.yaml"), help="the preset that made the data")
    parser.add_argument("--poses", type=int, default=60, help="poses per map and texture (default 60)")
    parser.add_argument("--repeats", type=int, default=4, help="walks from each pose (default 4)")
    parser.add_argument(
        "--jitter",
        type=float,
        default=0.01,
        help="noise (of the nudge, or the spawn) in x and y: up to this many metres (default 0.01, half a pixel)",
    )
    parser.add_argument("--yaw-jitter", type=float, default=0.02, help="noise in yaw (rad, default 0.02)")
    parser.add_argument("--maps", default=None, help="comma-separated maps (default: every map of the split)")
    parser.add_argument(
        "--split", default="val", choices=["val", "test", "evaluation"], help="the poses' split (default val)"
    )
    parser.add_argument(
        "--predictions",
        type=Path,
        default=None,
        help="the split's {split}.predictions.parquet of quality.py: its poses, with the model's scores",
    )
    parser.add_argument(
        "--start",
        default="under_way",
        choices=["under_way", "fresh"],
        help="replay each pose's run and branch there, or spawn anew behind it (default under_way)",
    )
    parser.add_argument("--jobs", type=int, default=os.cpu_count(), help="processes (default: the CPUs)")
    parser.add_argument("--robot", default=None, help="the robot of robots: to walk (default: the config's first)")
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--out", type=Path, default=Path("/tmp/label_noise.parquet"))
    args = parser.parse_args()
    logging.basicConfig(level=logging.INFO, format="%(asctime)s %(message)s")
    config = yaml.safe_load(args.config.read_text())
    described = robots_config(config)
    robot = args.robot or next(iter(described))
    results = args.root / "results" / robot
    dataset = config["dataset"]
    threshold = label_threshold(
        threshold_view(robot, described[robot], float(dataset["threshold"])),
        json.loads((results / "calibration.json").read_text()),
    )
    table = pd.read_parquet(args.predictions if args.predictions else results / "dataset" / f"{args.split}.parquet")
    if "split" in table:  # the evaluate rule's predictions hold every split
        table = table[table["split"] == args.split].drop(columns="split")
    if args.maps:
        table = table[table["map"].isin(args.maps.split(","))]
    poses = sample_poses(
        {args.split: table},
        sorted((results / "parsed").glob("*.parquet")),
        args.poses,
        seed=args.seed,
        runs=sorted((results / "runs").glob("*.runs.parquet")),
    )
    if poses.empty:
        raise SystemExit(f"no {args.split} poses" + (f" on the maps {args.maps}" if args.maps else ""))
    start = time.perf_counter()
    walked = walk_again(
        poses,
        sorted((args.root / "results" / "maps").glob("*.npz")),
        robot_view(robot, described[robot]),
        config["simulation"],
        results / "robot.urdf",
        dt=float(dataset["dt"]),
        drop_first=float(dataset.get("drop_first", 1.0)),
        repeats=args.repeats,
        jitter=args.jitter,
        yaw_jitter=args.yaw_jitter,
        jobs=args.jobs,
        start=args.start,
    )
    print(f"{len(walked) * args.repeats} walks in {time.perf_counter() - start:.0f} s\n")
    walked.to_parquet(args.out)
    summary = summarize(walked, threshold)
    pd.set_option("display.width", 200)
    print(
        pd.DataFrame(summary["maps"])
        .drop(columns=["start", "split"])
        .to_string(index=False, float_format=lambda v: f"{v:.3f}")
    )
    line = summary["splits"][0]
    print(
        f"\nall maps: agreement {line['agreement']:.3f}, ceiling ROC AUC {line['ceiling_auc']:.3f}, "
        f"dataset labels by the walks' mean label: ROC AUC {line['label_auc']:.3f}"
    )
    if "model_auc" in line:
        print(f"model ROC AUC on these poses (dataset labels): {line['model_auc']:.3f}")
    print(f"per-pose repeats in {args.out}")


if __name__ == "__main__":
    main()
