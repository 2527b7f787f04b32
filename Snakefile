# Learning ground traversability for a legged robot from simulations.
#   snakemake -j2 results/report.html                                   default run
#   snakemake -j2 results/report.html --configfile configs/thesis.yaml  another preset
from snakemake.utils import min_version

min_version("9.13")

# Snakemake re-plans with a new timer after every pass, and the timers multiply with the jobs
# done (13.8 CPU minutes of a 58.7-minute default run): keep one pending (see the module)
from traversability.snakemake_scheduler import install as one_replanning_timer

one_replanning_timer()


# <results> is Snakemake's default path variable ("results"); logs and benchmarks go inside it
pathvars:
    logs="<results>/logs",
    benchmarks="<results>/benchmarks",


# A preset given with --configfile stands on its own (a --configfile is deep-merged over
# configfile:, which would keep every map of config.yaml in every preset).
if not workflow.overwrite_configfiles:

    configfile: "config.yaml"


# the stages in the order of the DAG: a rule refers only to rules included above it
include: "rules/common.smk"
include: "rules/terrain.smk"
include: "rules/robot.smk"
include: "rules/fit.smk"
include: "rules/simulate.smk"
include: "rules/dataset.smk"
include: "rules/active.smk"
include: "rules/train.smk"
include: "rules/travmap.smk"
include: "rules/interpret.smk"
include: "rules/robustness.smk"
include: "rules/repeatability.smk"
include: "rules/errors.smk"
include: "rules/report.smk"


rule all:
    default_target: True
    input:
        rules.report.output.report,
