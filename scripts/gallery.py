"""Snakemake entry point of rule gallery: every map in 2-D and in 3-D, as the report's figures."""

from pathlib import Path

from traversability.io import load_heightmap
from traversability.plots import gallery_figures, write_figures
from traversability.workflow import run_script


def main(snakemake):
    maps = {Path(f).stem: load_heightmap(f) for f in snakemake.input.maps}
    write_figures(gallery_figures(maps), snakemake.output.figures)


run_script(main, snakemake)
