"""Snakemake entry point of rule parse: clean trajectories, add euler angles, pixels, advancement."""

from traversability.io import load_heightmap, read_json, read_parquet, write_parquet
from traversability.trajectory import parse_trajectories
from traversability.workflow import run_script


def main(snakemake):
    p = snakemake.params
    heights, resolution = load_heightmap(snakemake.input.heightmap)
    footprint = read_json(snakemake.input.calibration)["footprint"]
    parsed = parse_trajectories(
        read_parquet(snakemake.input.trajectories),
        read_parquet(snakemake.input.runs),
        heights.shape,
        resolution,
        p.dt,
        p.drop_first,
        p.border,
        footprint["behind"],
        footprint["ahead"],
        source=snakemake.input.trajectories,
    )
    write_parquet(parsed, snakemake.output.parsed)


run_script(main, snakemake)
