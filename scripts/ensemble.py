"""Snakemake entry point of rule ensemble: the final models' seeds averaged into one model."""

from traversability.inference import write_ensemble
from traversability.workflow import run_script


def main(snakemake):
    write_ensemble(list(snakemake.input.members), snakemake.output.model, mirror=snakemake.params.mirror)


run_script(main, snakemake)
