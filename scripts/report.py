"""Snakemake entry point of rule report: the self-contained results/report.html."""

from traversability.report import build_report
from traversability.workflow import run_script


def main(snakemake):
    build_report(dict(snakemake.input.items()), dict(snakemake.params.items()), snakemake.output.report)


run_script(main, snakemake)
