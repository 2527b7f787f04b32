"""Snakemake entry point of rule fit_summary: shares, failures and agreement before and after the fit."""

from traversability.fit import summary_job
from traversability.reference_runs import LabelRule
from traversability.workflow import run_script


def main(snakemake):
    i, p = snakemake.input, snakemake.params
    summary_job(
        i.result,
        dict(zip(p.maps, i.references)),
        dict(zip(p.maps, i.before)),
        dict(zip(p.maps, i.after)),
        p.fit_maps,
        LabelRule(**p.label),
        snakemake.output.summary,
    )


run_script(main, snakemake)
