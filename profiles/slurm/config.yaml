# SLURM profile: snakemake --profile profiles/slurm results/report.html
# Needs snakemake-executor-plugin-slurm (in requirements.txt). Resources come from each
# rule's resources: (mem_mb, runtime in minutes, threads); override per rule below.
executor: slurm
jobs: 100
latency-wait: 60
rerun-incomplete: true
keep-going: true
retries: 1
# without accounting (slurmdbd), sacct fails and the plugin waits forever: ask squeue instead
slurm-status-command: squeue
default-resources:
  slurm_partition: ""
  mem_mb: 2000
  runtime: 60
# group the many short per-tuple jobs so a cluster is not flooded with one-minute submissions
# (a tuple's spawns -> simulate -> parse -> crop -> label chain, ten tuples per submission)
groups:
  spawns: tuple
  simulate: tuple
  parse: tuple
  crop: tuple
  label: tuple
group-components:
  tuple: 10
# A GPU for training, where the cluster has one:
# set-resources:
#   train:
#     slurm_extra: "'--gres=gpu:1'"
