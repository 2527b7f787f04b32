"""Snakemake entry point of rule spawns: the spawn poses of one (map, texture, spawn) row."""

from traversability.io import load_heightmap, load_holes, write_parquet
from traversability.spawn import make_spawns
from traversability.workflow import run_script


def main(snakemake):
    heights, resolution = load_heightmap(snakemake.input.heightmap)
    s = snakemake.params.spawn
    spawns = make_spawns(
        s["strategy"],
        heights,
        resolution,
        s["runs"],
        s["margin"],
        s["seed"],
        source=snakemake.input.heightmap,
        holes=load_holes(snakemake.input.heightmap),
    )
    write_parquet(spawns, snakemake.output.spawns)


run_script(main, snakemake)
