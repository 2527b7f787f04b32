"""Snakemake entry point of rule terrain: generate one map of the catalogue."""

from traversability.io import save_heightmap
from traversability.plots import save_heightmap_preview
from traversability.terrain import make_map
from traversability.workflow import run_script


def main(snakemake):
    spec = snakemake.params.spec
    heights, resolution, holes, georeference = make_map(spec, spec["seed"], source=f"map {snakemake.wildcards.map}")
    save_heightmap(snakemake.output.heightmap, heights, resolution, holes, georeference)
    save_heightmap_preview(
        snakemake.output.preview, heights, resolution, title=f"{snakemake.wildcards.map} ({spec['kind']})"
    )


run_script(main, snakemake)
