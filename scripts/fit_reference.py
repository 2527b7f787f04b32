"""Snakemake entry point of rule fit_reference: one map's recorded runs, read, converted and checked."""

from traversability.fit import reference_job
from traversability.workflow import run_script


def main(snakemake):
    i = snakemake.input
    reference_job(list(i.poses), snakemake.params.topic, i.heightmap, snakemake.output.reference, snakemake.params.crs)


run_script(main, snakemake)
