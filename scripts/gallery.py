"""Snakemake entry point of rule gallery: every map in 2-D and in 3-D, as the report's figures."""

from traversability.io import load_heightmaps
from traversability.plots import gallery_figures, write_figures
from traversability.workflow import run_script


def main(snakemake):
    write_figures(gallery_figures(load_heightmaps(snakemake.input.maps)), snakemake.output.figures)


run_script(main, snakemake)
