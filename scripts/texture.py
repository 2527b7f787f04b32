"""Snakemake entry point of rule texture: add a rock texture to a map ("none": the map itself)."""

from traversability.io import load_heightmap, load_holes, save_heightmap
from traversability.raster import load_georeference
from traversability.terrain import fill_holes, rocks
from traversability.workflow import run_script


def main(snakemake):
    heights, resolution = load_heightmap(snakemake.input.heightmap)
    holes = load_holes(snakemake.input.heightmap)
    spec = snakemake.params.texture
    if spec["height"] > 0:
        options = {"feature_sizes": spec["feature_sizes"]} if "feature_sizes" in spec else {}
        heights = heights + rocks(heights.shape, resolution, spec["seed"], spec["height"], **options)
    # the holes stay pits of the same depth below the textured ground
    heights = fill_holes(heights, holes)
    save_heightmap(snakemake.output.heightmap, heights, resolution, holes, load_georeference(snakemake.input.heightmap))


run_script(main, snakemake)
