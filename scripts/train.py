"""Snakemake entry point of rule train: fit the estimator, keep the best validation ROC AUC.

A killed job goes on from its last finished epoch when rerun (the resume file beside the
model, see traversability.training.resume_path)."""

from traversability.dataset import PatchStore
from traversability.io import atomic_path, read_json, read_parquet
from traversability.robots import label_threshold
from traversability.training import train_model
from traversability.workflow import run_script


def main(snakemake):
    calibration = read_json(snakemake.input.calibration)
    patch = {**calibration["patch"], "threshold": label_threshold(snakemake.params.threshold, calibration)}
    store = PatchStore(snakemake.input.patches)
    history = train_model(
        read_parquet(snakemake.input.train),
        read_parquet(snakemake.input.val),
        store,
        snakemake.params.training,
        patch,
        snakemake.output.model,
        snakemake.threads,
    )
    with atomic_path(snakemake.output.history) as tmp:
        history.to_csv(tmp, index=False)


run_script(main, snakemake)
