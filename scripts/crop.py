"""Snakemake entry point of rule crop: one oriented patch per parsed pose."""

from traversability.io import load_heightmap, read_json, read_parquet, write_npy
from traversability.patches import Cropper, PatchGeometry
from traversability.workflow import run_script


def main(snakemake):
    heights, resolution = load_heightmap(snakemake.input.heightmap)
    patch = read_json(snakemake.input.calibration)["patch"]
    geometry = PatchGeometry.from_dict(patch)
    parsed = read_parquet(snakemake.input.parsed)
    cropper = Cropper(heights, resolution, geometry, source=snakemake.input.heightmap)
    write_npy(cropper.crop_many(parsed["row"], parsed["col"], parsed["yaw"]), snakemake.output.patches)


run_script(main, snakemake)
