"""Snakemake entry point of rule crop: one oriented patch per parsed pose."""

from traversability.io import read_json
from traversability.patches import PatchGeometry, crop_run
from traversability.workflow import run_script


def main(snakemake):
    geometry = PatchGeometry.from_dict(read_json(snakemake.input.calibration)["patch"])
    crop_run(snakemake.input.heightmap, snakemake.input.parsed, geometry, snakemake.output.patches)


run_script(main, snakemake)
