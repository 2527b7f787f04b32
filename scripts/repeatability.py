"""Snakemake entry point of rule repeatability: the walks of rules repeat_val and repeat_map in one table."""

from traversability.io import read_parquet, write_parquet
from traversability.repeatability import gather
from traversability.workflow import run_script


def main(snakemake):
    write_parquet(
        gather([read_parquet(f) for f in [snakemake.input.val, *snakemake.input.maps]]), snakemake.output.repeats
    )


run_script(main, snakemake)
