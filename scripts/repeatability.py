"""Snakemake entry point of rule repeatability: walks again from sampled held-out poses."""

from pathlib import Path

from traversability.io import read_parquet, write_parquet
from traversability.repeat_walks import sample_poses, walk_from_each_start
from traversability.workflow import run_script


def main(snakemake):
    p = snakemake.params
    splits = {Path(f).stem: read_parquet(f) for f in snakemake.input.splits}
    counts = {"val": p.poses, "test": p.held_out_poses, "evaluation": p.held_out_poses}
    poses = sample_poses(
        splits, snakemake.input.parsed, counts, seed=p.seed, runs=snakemake.input.runs, map_poses=p.map_poses
    )
    walked = walk_from_each_start(
        poses,
        snakemake.input.maps,
        p.robot,
        p.physics,
        snakemake.input.urdf,
        p.dt,
        starts=p.starts,
        drop_first=p.drop_first,
        repeats=p.repeats,
        jitter=p.jitter,
        yaw_jitter=p.yaw_jitter,
        jobs=snakemake.threads,
    )
    write_parquet(walked, snakemake.output.repeats)


run_script(main, snakemake)
