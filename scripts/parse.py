"""Snakemake entry point of rule parse: clean trajectories, add euler angles, pixels, advancement."""

from traversability.io import load_heightmap, read_parquet, write_parquet
from traversability.robot import robot_spec
from traversability.trajectory import parse_trajectories
from traversability.workflow import run_script


def main(snakemake):
    p = snakemake.params
    heights, resolution = load_heightmap(snakemake.input.heightmap)
    robot = robot_spec(p.body)
    parsed = parse_trajectories(
        read_parquet(snakemake.input.trajectories),
        read_parquet(snakemake.input.runs),
        heights.shape,
        resolution,
        p.dt,
        p.drop_first,
        p.border,
        robot.footprint_behind,
        robot.sensor_to_head,
        source=snakemake.input.trajectories,
    )
    write_parquet(parsed, snakemake.output.parsed)


run_script(main, snakemake)
