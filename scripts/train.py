"""Snakemake entry point of rule train: fit the estimator, keep the best validation ROC AUC."""
from traversability.dataset import PatchStore
from traversability.io import read_json, read_parquet
from traversability.training import train_model
from traversability.workflow import run_script


def main(snakemake):
    patch = read_json(snakemake.input.calibration)["patch"]
    patch = {**patch, "threshold": snakemake.params.threshold}
    history = train_model(read_parquet(snakemake.input.train), read_parquet(snakemake.input.val), PatchStore(),
                          snakemake.params.training, patch, snakemake.output.model, snakemake.threads)
    history.to_csv(snakemake.output.history, index=False)


run_script(main, snakemake)
