"""Snakemake entry point of rule baseline: majority class or HOG + random forest."""

from traversability.baselines import run_baseline
from traversability.dataset import PatchStore
from traversability.io import read_parquet, write_json
from traversability.workflow import run_script


def main(snakemake):
    splits = {name: read_parquet(snakemake.input[name]) for name in ("val", "test", "evaluation")}
    store = PatchStore(snakemake.input.patches)
    metrics = run_baseline(
        snakemake.wildcards.baseline,
        read_parquet(snakemake.input.train),
        splits,
        store,
        snakemake.params.samples,
        snakemake.params.seed,
        snakemake.threads,
    )
    write_json(metrics, snakemake.output.metrics)


run_script(main, snakemake)
