"""Snakemake entry point of rule fit_evaluate: every recorded run of a map driven again in full,
by the robot before the fit or after it."""

from traversability.fit import evaluate_job, fitted_robot
from traversability.reference_runs import LabelRule
from traversability.simulation import physics_spec
from traversability.workflow import run_script


def main(snakemake):
    i, p, o = snakemake.input, snakemake.params, snakemake.output
    robot = {k: v for k, v in p.robot.items() if k != "name"}
    if snakemake.wildcards.when == "after":
        robot = fitted_robot(i.fitted)
    evaluate_job(
        robot,
        p.robot["name"],
        i.heightmap,
        i.reference,
        physics_spec(p.physics),
        LabelRule(**p.label),
        p.runs,
        p.seed,
        o.simulated,
        o.summary,
    )


run_script(main, snakemake)
