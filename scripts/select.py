"""Snakemake entry point of rule select: the classifier with the best validation score."""

from traversability.selection import select_best
from traversability.workflow import run_script


def main(snakemake):
    select_best(
        list(snakemake.input.metrics),
        list(snakemake.input.models),
        snakemake.output.model,
        snakemake.output.selection,
        snakemake.params.validation_maps,
    )


run_script(main, snakemake)
