"""Snakemake entry point of rule calibrate: flat-ground advancement -> patch geometry."""

from traversability.calibration import calibrate
from traversability.io import write_json
from traversability.robots import robot_from_view
from traversability.simulation import physics_spec
from traversability.workflow import run_script


def main(snakemake):
    p = snakemake.params
    robot = robot_from_view(p.robot)
    result = calibrate(
        robot.body,
        robot.controller,
        physics_spec(p.physics),
        p.calibration["runs"],
        p.calibration["max_time"],
        p.dt,
        p.resolution,
        p.calibration["size"],
        p.drop_first,
        urdf_path=snakemake.input.urdf,
        patch_shift=p.calibration["patch_shift"],
    )
    write_json(result, snakemake.output.calibration)


run_script(main, snakemake)
