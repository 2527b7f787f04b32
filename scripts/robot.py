"""Snakemake entry point of rule robot: write the URDF generated from the robot spec."""

from traversability.io import atomic_path
from traversability.robot import build_urdf, robot_spec
from traversability.workflow import run_script


def main(snakemake):
    with atomic_path(snakemake.output.urdf) as tmp, open(tmp, "w") as stream:
        stream.write(build_urdf(robot_spec(snakemake.params.body)))


run_script(main, snakemake)
