"""Snakemake entry point of rule repeatability: walks again from sampled held-out poses."""
from pathlib import Path

import pandas as pd

from traversability.io import read_parquet, write_parquet
from traversability.repeat_walks import sample_poses, walk_again
from traversability.workflow import run_script


def main(snakemake):
    p = snakemake.params
    splits = {Path(f).stem: read_parquet(f) for f in snakemake.input.splits}
    counts = {"val": p.poses, "test": p.held_out_poses, "evaluation": p.held_out_poses}
    poses = sample_poses(splits, snakemake.input.parsed, counts, seed=p.seed, runs=snakemake.input.runs)
    walked = pd.concat([walk_again(poses, snakemake.input.maps, p.robot, p.physics, snakemake.input.urdf, dt=p.dt,
                                   drop_first=p.drop_first, repeats=p.repeats, jitter=p.jitter,
                                   yaw_jitter=p.yaw_jitter, jobs=snakemake.threads, start=start)
                        for start in p.starts], ignore_index=True)
    write_parquet(walked.assign(jitter=p.jitter, yaw_jitter=p.yaw_jitter), snakemake.output.repeats)


run_script(main, snakemake)
