"""Snakemake entry point of rule robustness: the walked crafted terrains scored by the selected model."""

from traversability.inference import load_checkpoint
from traversability.io import write_json
from traversability.plots import write_figures
from traversability.plots.robustness import robustness_figures
from traversability.robustness import read_walks, robustness_study
from traversability.workflow import run_script


def main(snakemake):
    model, meta = load_checkpoint(snakemake.input.model)
    results = robustness_study(model, meta, walks=read_walks(snakemake.input.walks))
    write_figures(robustness_figures(results), snakemake.output.figures)
    tables = {name: table.reset_index().to_dict("records") for name, table in results["tables"].items()}
    write_json(
        {
            "accuracy": results["accuracy"],
            "decided_accuracy": results["decided_accuracy"],
            "undecided": results["undecided"],
            "seconds": results.get("seconds"),
            "tables": tables,
        },
        snakemake.output.summary,
    )


run_script(main, snakemake)
