"""Snakemake entry point of rule round_spawns: an active round's spawns on one train map, where
the model of the rounds before it is least certain."""

from traversability.active import uncertain_spawns
from traversability.inference import load_checkpoint
from traversability.io import load_heightmap, load_holes, write_parquet
from traversability.workflow import run_script


def main(snakemake):
    model, meta = load_checkpoint(snakemake.input.model)
    heights, resolution = load_heightmap(snakemake.input.heightmap)
    s = snakemake.params.spawn
    spawns = uncertain_spawns(
        model,
        meta,
        heights,
        resolution,
        s["runs"],
        s["margin"],
        s["seed"],
        holes=load_holes(snakemake.input.heightmap),
        headings=s["headings"],
        reach=s["reach"],
        spacing=s["spacing"],
        focus=s["focus"],
        source=snakemake.input.heightmap,
    )
    write_parquet(spawns, snakemake.output.spawns)


run_script(main, snakemake)
