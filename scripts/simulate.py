"""Snakemake entry point of rule simulate: every run of one (map, texture, spawn) row."""

from traversability.io import load_heightmap, load_holes, read_parquet, write_parquet
from traversability.robots import robot_from_view
from traversability.simulation import physics_spec, simulate_runs
from traversability.workflow import run_script


def main(snakemake):
    p = snakemake.params
    heights, resolution = load_heightmap(snakemake.input.heightmap)
    spawns = read_parquet(snakemake.input.spawns)
    robot = robot_from_view(p.robot)
    # the rule owns the seed of the retries (derived from the config seed and the wildcards)
    poses, runs = simulate_runs(
        heights,
        resolution,
        robot.body,
        robot.controller,
        spawns,
        p.max_time,
        physics_spec(p.physics),
        urdf_path=snakemake.input.urdf,
        seed=int(p.seed),
        holes=load_holes(snakemake.input.heightmap),
    )
    write_parquet(poses, snakemake.output.trajectories)
    write_parquet(runs, snakemake.output.runs)


run_script(main, snakemake)
