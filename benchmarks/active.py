"""Active rounds against the config's own spawns, at the same simulated time.

After a run with active rounds (``active: {rounds: 1}`` in the config, then e.g. ``snakemake -j2
results/krock/dataset/train.parquet``), this writes two training tables of that run's dataset
(traversability.active.equal_time_arms):

* ``random.parquet``: the config's spawns only (what the run would have trained on without rounds);
* ``rounds.parquet``: the round rows too, less the config runs of each map and texture that took
  as long as its round runs, so that it holds no more simulated time than ``random``.

Validation, test and evaluation are the run's own for both (round rows never go to validation).
Then each arm trains, side by side, with the same settings and seeds:

    python benchmarks/active.py [--root .] [--robot krock] [--out /tmp/active]
    python benchmarks/quality.py --root . --train-table /tmp/active/random.parquet --seed S ...
    python benchmarks/quality.py --root . --train-table /tmp/active/rounds.parquet --seed S ...

It prints each arm's runs, patches, share traversable and simulated seconds, per spawn.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from traversability.active import equal_time_arms
from traversability.config import tuple_of_file


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--root", type=Path, default=Path("."), help="folder holding results/ (default .)")
    parser.add_argument("--robot", default="krock", help="the robot whose results/{robot}/ to read (default krock)")
    parser.add_argument("--out", type=Path, default=Path("/tmp/active"))
    args = parser.parse_args()
    results = args.root / "results" / args.robot
    train = pd.read_parquet(results / "dataset" / "train.parquet")
    runs = pd.concat(
        [
            pd.read_parquet(path).assign(**dict(zip(("map", "texture", "spawn"), tuple_of_file(path))))
            for path in sorted((results / "runs").glob("*.runs.parquet"))
        ],
        ignore_index=True,
    )
    arms = equal_time_arms(train, runs)
    args.out.mkdir(parents=True, exist_ok=True)
    key = ["map", "texture", "spawn", "run"]
    for name, table in arms.items():
        path = args.out / f"{name}.parquet"
        table.to_parquet(path)
        used = table[key].drop_duplicates().merge(runs, on=key)
        print(
            f"{name}: {used.shape[0]:,} runs, {len(table):,} patches, {table['label'].mean():.1%} traversable, "
            f"{table.attrs['seconds'][name]:,.0f} simulated s -> {path}"
        )
        kinds = table.assign(kind=table["spawn"].where(~table["spawn"].str.startswith("round"), "rounds"))
        for kind, group in kinds.groupby("kind"):
            print(
                f"    {kind:8s} {group[key].drop_duplicates().shape[0]:5,d} runs, {len(group):8,d} patches, "
                f"{group['label'].mean():.1%} traversable"
            )


if __name__ == "__main__":
    main()
