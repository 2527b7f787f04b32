"""Snakemake entry point of rule fit_propose: round r's CMA-ES candidates from round r-1's files."""

from traversability.fit import propose_job
from traversability.workflow import run_script


def main(snakemake):
    i, p, o = snakemake.input, snakemake.params, snakemake.output
    state = i.get("state")
    candidates = list(i.get("candidates", []))
    robot = {k: v for k, v in p.robot.items() if k != "name"}
    propose_job(state, candidates, p.parameters, p.settings, robot, o.state, o.candidates)


run_script(main, snakemake)
