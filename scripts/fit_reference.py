"""Snakemake entry point of rule fit_reference: one map's recorded runs, read, converted and checked."""

from traversability.fit import reference_job
from traversability.workflow import run_script


def main(snakemake):
    i = snakemake.input
    p = snakemake.params
    reference_job(list(i.poses), p.topic, i.heightmap, snakemake.output.reference, p.crs, p.row_period)


run_script(main, snakemake)
