"""Snakemake entry point of rule travmap: traversability probability over a whole map."""

from traversability.inference import load_checkpoint
from traversability.io import load_heightmap
from traversability.plots import save_travmap_figure
from traversability.travmap import orientation_free_map, save_travmap, traversability_map
from traversability.workflow import run_script


def main(snakemake):
    model, meta = load_checkpoint(snakemake.input.model)
    heights, resolution = load_heightmap(snakemake.input.heightmap)
    options = dict(
        precision=snakemake.params.precision, compile=snakemake.params.compile, source=snakemake.input.heightmap
    )
    result = traversability_map(
        model, meta, heights, resolution, snakemake.params.headings, snakemake.params.stride, **options
    )
    result.update(
        orientation_free_map(
            model, meta, heights, resolution, snakemake.params.free_headings, snakemake.params.free_stride, **options
        )
    )
    save_travmap(snakemake.output.travmap, result)
    save_travmap_figure(snakemake.output.figure, heights, resolution, result, title=snakemake.wildcards.map)


run_script(main, snakemake)
