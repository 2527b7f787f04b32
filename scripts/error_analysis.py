"""Snakemake entry point of rule error_analysis: where the selected model is wrong on the analysed maps."""

from traversability.dataset import PatchStore
from traversability.error_analysis import analyse_files
from traversability.io import read_json, write_json, write_parquet
from traversability.patches import PatchGeometry
from traversability.plots import error_figures, write_figures
from traversability.robots import label_threshold
from traversability.workflow import run_script


def main(snakemake):
    i, p, o = snakemake.input, snakemake.params, snakemake.output
    calibration = read_json(i.calibration)
    geometry = PatchGeometry.from_dict(calibration["patch"])
    result = analyse_files(
        i.selection,
        i.predictions,
        {"val": i.val, "test": i.test, "evaluation": i.evaluation},
        PatchStore(i.patches),
        geometry.behind,
        geometry.resolution,
        p.maps,
        i.repeats,
        label_threshold(p.threshold, calibration),
        train_file=i.train,
    )
    write_json(result["summary"], o.summary)
    write_parquet(result["bins"], o.bins)
    write_parquet(result["patches"], o.patches)
    write_figures(error_figures(result), o.figures)


run_script(main, snakemake)
