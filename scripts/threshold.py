"""Snakemake entry point of rule threshold: the robot against a bump and up a slope (§4.5)."""

from traversability.io import load_heightmap, read_json, write_json
from traversability.plots import write_figures
from traversability.plots.threshold import threshold_figures
from traversability.robots import label_threshold, robot_from_view
from traversability.simulation import physics_spec
from traversability.threshold import calibrate_threshold
from traversability.workflow import run_script


def main(snakemake):
    p = snakemake.params
    robot = robot_from_view(p.robot)
    threshold = label_threshold(p.threshold, read_json(snakemake.input.calibration))
    result = calibrate_threshold(
        load_heightmap(snakemake.input.obstacle),
        load_heightmap(snakemake.input.slope),
        robot.body,
        robot.controller,
        physics_spec(p.physics),
        p.dt,
        p.settings["obstacle_time"],
        p.settings["slope_time"],
        p.settings["max_slope_degrees"],
        urdf_path=snakemake.input.urdf,
    )
    result["label_threshold"] = threshold
    write_json(result, snakemake.output.result)
    write_figures(
        threshold_figures(result, threshold, p.settings["obstacle"], p.settings["slope"]), snakemake.output.figures
    )


run_script(main, snakemake)
