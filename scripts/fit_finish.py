"""Snakemake entry point of rule fit_finish: the best candidate, its uncertainty, the fitted robot."""

from traversability.fit import finish_job
from traversability.workflow import run_script


def main(snakemake):
    i, p, o = snakemake.input, snakemake.params, snakemake.output
    scores = list(i.rounds)
    rounds = [scores[r : r + p.population] for r in range(0, len(scores), p.population)]
    robot = {k: v for k, v in p.robot.items() if k != "name"}
    finish_job(i.state, rounds, p.parameters, robot, p.name, o.result, o.robot)


run_script(main, snakemake)
