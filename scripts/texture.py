"""Snakemake entry point of rule texture: add a rock texture to a map ("none": the map itself)."""

from traversability.io import load_heightmap, save_heightmap
from traversability.terrain import rocks
from traversability.workflow import run_script


def main(snakemake):
    heights, resolution = load_heightmap(snakemake.input.heightmap)
    spec = snakemake.params.texture
    if spec["height"] > 0:
        options = {"feature_sizes": spec["feature_sizes"]} if "feature_sizes" in spec else {}
        heights = heights + rocks(heights.shape, resolution, spec["seed"], spec["height"], **options)
    save_heightmap(snakemake.output.heightmap, heights, resolution)


run_script(main, snakemake)
