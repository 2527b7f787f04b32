"""Snakemake entry point of rule evaluate: accuracy and ROC AUC on every held-out split."""

from traversability.dataset import PatchStore
from traversability.inference import evaluate_splits
from traversability.io import write_json, write_parquet
from traversability.workflow import run_script


def main(snakemake):
    splits = {name: snakemake.input[name] for name in ("val", "test", "evaluation")}
    metrics, predictions = evaluate_splits(
        snakemake.input.model, splits, snakemake.threads, store=PatchStore(snakemake.input.patches)
    )
    write_json(metrics, snakemake.output.metrics)
    write_parquet(predictions, snakemake.output.predictions)


run_script(main, snakemake)
