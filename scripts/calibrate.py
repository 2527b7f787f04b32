"""Snakemake entry point of rule calibrate: flat-ground advancement -> patch geometry."""

from traversability.calibration import calibrate
from traversability.io import write_json
from traversability.robot import gait_spec, robot_spec
from traversability.simulation import physics_spec
from traversability.workflow import run_script


def main(snakemake):
    p = snakemake.params
    result = calibrate(
        robot_spec(p.body),
        gait_spec(p.gait),
        physics_spec(p.physics),
        p.calibration["runs"],
        p.calibration["max_time"],
        p.dt,
        p.resolution,
        p.calibration["size"],
        p.drop_first,
        urdf_path=snakemake.input.urdf,
    )
    write_json(result, snakemake.output.calibration)


run_script(main, snakemake)
