"""Snakemake entry point of rule label: traversable when advancement > threshold."""

from traversability.dataset import label_table
from traversability.io import read_json, read_parquet, write_parquet
from traversability.robots import label_threshold
from traversability.workflow import run_script


def main(snakemake):
    w = snakemake.wildcards
    table = label_table(
        read_parquet(snakemake.input.parsed),
        label_threshold(snakemake.params.threshold, read_json(snakemake.input.calibration)),
        w.map,
        w.texture,
        w.spawn,
        snakemake.input.patches,
    )
    write_parquet(table, snakemake.output.labels)


run_script(main, snakemake)
