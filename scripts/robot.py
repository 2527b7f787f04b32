"""Snakemake entry point of rule robot: the robot's URDF, generated or the user's (meshes made absolute)."""

from traversability.io import atomic_path
from traversability.robots import robot_from_view, robot_urdf
from traversability.workflow import run_script


def main(snakemake):
    with atomic_path(snakemake.output.urdf) as tmp, open(tmp, "w") as stream:
        stream.write(robot_urdf(robot_from_view(snakemake.params.robot).body))


run_script(main, snakemake)
