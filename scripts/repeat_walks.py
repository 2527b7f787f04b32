"""Snakemake entry point of rules repeat_map and repeat_val: walks again from sampled poses of
one held-out map, or of the train maps' validation runs."""

from traversability.io import read_parquet, write_parquet
from traversability.repeat_walks import walk_split
from traversability.workflow import run_script


def main(snakemake):
    p = snakemake.params
    walked = walk_split(
        [read_parquet(f) for f in snakemake.input.labels],
        p.split,
        snakemake.input.parsed,
        snakemake.input.runs,
        snakemake.input.heightmaps,
        p.robot,
        p.physics,
        snakemake.input.urdf,
        poses=p.poses,
        seed=p.seed,
        keep_maps=p.get("maps"),
        jobs=snakemake.threads,
        **p.options,
    )
    write_parquet(walked, snakemake.output.repeats)


run_script(main, snakemake)
