"""Snakemake entry point of rule fit_candidate: one candidate driving the recorded runs again, scored."""

from traversability.fit import candidate_job
from traversability.reference_runs import LabelRule
from traversability.simulation import physics_spec
from traversability.workflow import run_script


def main(snakemake):
    i, p = snakemake.input, snakemake.params
    robot = {k: v for k, v in p.robot.items() if k != "name"}
    candidate_job(
        i.candidates,
        snakemake.wildcards.candidate,
        robot,
        p.robot["name"],
        dict(zip(p.maps, i.heightmaps)),
        dict(zip(p.maps, i.references)),
        physics_spec(p.physics),
        LabelRule(**p.label),
        p.runs,
        p.max_time,
        p.seed,
        snakemake.output.score,
        p.weights,
    )


run_script(main, snakemake)
