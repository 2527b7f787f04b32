"""Snakemake entry point of rule repeatability: labels against fresh walks from the same poses."""
from pathlib import Path

from traversability.dataset import PatchStore
from traversability.io import read_parquet, write_json, write_parquet
from traversability.repeatability import sample_poses, summarize, walk_again
from traversability.training import load_checkpoint, predict
from traversability.workflow import run_script


def main(snakemake):
    import torch

    torch.set_num_threads(1)
    p = snakemake.params
    splits = {Path(f).stem: read_parquet(f) for f in snakemake.input.splits}
    counts = {"val": p.poses, "test": p.held_out_poses, "evaluation": p.held_out_poses}
    poses = sample_poses(splits, Path(snakemake.input.parsed[0]).parent, counts, seed=p.seed)
    model, _ = load_checkpoint(snakemake.input.model)
    poses["probability"] = predict(model, poses, PatchStore())
    walked = walk_again(poses, Path(snakemake.input.maps[0]).parent, p.robot, p.physics, snakemake.input.urdf,
                        dt=p.dt, drop_first=p.drop_first, repeats=p.repeats, jitter=p.jitter,
                        yaw_jitter=p.yaw_jitter, jobs=snakemake.threads)
    write_parquet(walked, snakemake.output.repeats)
    summary = summarize(walked, p.threshold)
    write_json({**summary, "repeats": p.repeats, "jitter": p.jitter, "yaw_jitter": p.yaw_jitter},
               snakemake.output.summary)


run_script(main, snakemake)
