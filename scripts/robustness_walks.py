"""Snakemake entry point of rule robustness_walks: the crafted terrains walked in the simulator."""

from traversability.io import read_json
from traversability.patches import PatchGeometry
from traversability.robots import robot_from_view
from traversability.robustness import robustness_walks, write_walks
from traversability.simulation import physics_spec
from traversability.workflow import run_script


def main(snakemake):
    p = snakemake.params
    robot = robot_from_view(p.robot)
    walks = robustness_walks(
        PatchGeometry.from_dict(read_json(snakemake.input.calibration)["patch"]),
        robot.body,
        robot.controller,
        physics_spec(p.physics),
        dt=p.dt,
        config=p.study,
        urdf_path=snakemake.input.urdf,
    )
    write_walks(walks, snakemake.output.walks)


run_script(main, snakemake)
