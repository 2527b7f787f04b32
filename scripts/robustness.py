"""Snakemake entry point of rule robustness: crafted patches against the simulator."""

from traversability.inference import load_checkpoint
from traversability.io import write_json
from traversability.plots import write_figures
from traversability.plots.robustness import robustness_figures
from traversability.robots import robot_from_view
from traversability.robustness import robustness_study
from traversability.simulation import physics_spec
from traversability.workflow import run_script


def main(snakemake):
    p = snakemake.params
    model, meta = load_checkpoint(snakemake.input.model)
    robot = robot_from_view(p.robot)
    results = robustness_study(
        model,
        meta,
        robot.body,
        robot.controller,
        physics_spec(p.physics),
        dt=p.dt,
        config=p.study,
        urdf_path=snakemake.input.urdf,
    )
    write_figures(robustness_figures(results), snakemake.output.figures)
    tables = {name: table.reset_index().to_dict("records") for name, table in results["tables"].items()}
    write_json(
        {"accuracy": results["accuracy"], "seconds": results.get("seconds"), "tables": tables}, snakemake.output.summary
    )


run_script(main, snakemake)
