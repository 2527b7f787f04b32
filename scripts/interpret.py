"""Snakemake entry point of rule interpret: feature-space PCA, K-Means exemplars, Grad-CAM."""

from traversability.dataset import PatchStore
from traversability.inference import load_checkpoint
from traversability.interpret import interpretation_figures
from traversability.io import read_parquet
from traversability.plots import write_figures
from traversability.workflow import run_script


def main(snakemake):
    model, meta = load_checkpoint(snakemake.input.model, device="auto")
    p = snakemake.params
    store = PatchStore(snakemake.input.patches)
    figures = interpretation_figures(
        model,
        meta,
        read_parquet(snakemake.input.train),
        read_parquet(snakemake.input.test),
        None,
        store,
        sample=p.sample,
        seed=p.seed,
        k=p.clusters,
    )
    write_figures(figures, snakemake.output.figures)


run_script(main, snakemake)
