"""Snakemake entry point of rule merge: train / val (whole runs) / test / evaluation splits."""

from traversability.dataset import split_runs, summarize_splits
from traversability.io import read_parquet, write_json, write_parquet
from traversability.workflow import run_script


def main(snakemake):
    p = snakemake.params
    splits = split_runs([read_parquet(f) for f in snakemake.input.labels], p.roles, p.val_fraction, p.seed)
    for name, table in splits.items():
        write_parquet(table, snakemake.output[name])
    write_json(summarize_splits(splits), snakemake.output.summary)


run_script(main, snakemake)
