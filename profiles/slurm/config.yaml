# SLURM profile: snakemake --profile profiles/slurm results/report.html
# Needs snakemake-executor-plugin-slurm 2.x (in requirements.txt). Every rule declares its
# resources (mem_mb, runtime in minutes, threads); override them per rule with set-resources.
# Tested on a one-node Slurm 22.05 without accounting: tests/test_slurm.py, ci/slurm/setup.sh.
executor: slurm
jobs: 100
# the most CPUs one submission asks for: the rules ask for at most 2 threads, and a group
# job (below) runs this many of its jobs at a time. Raise it on bigger nodes (--cores 8).
cores: 2
latency-wait: 60
rerun-incomplete: true
keep-going: true
retries: 1
# Without accounting (slurmdbd), sacct fails and the plugin then waits forever in silence:
# ask squeue. squeue only sees a finished job for MinJobAge seconds (slurm.conf, default 300);
# below 3 x slurm-init-seconds-before-status-checks the plugin goes back to sacct.
slurm-status-command: squeue
slurm-init-seconds-before-status-checks: 20
default-resources:
  mem_mb: 2000
  runtime: 60
  # the cluster's default partition unless set, e.g.:
  # slurm_partition: "'cpu'"
  # slurm_account: "'my_account'"
# Group the many short per-tuple jobs so a cluster is not flooded with one-minute submissions:
# a tuple's spawns -> simulate -> parse -> crop -> label chain, ten tuples per submission.
groups:
  spawns: tuple
  simulate: tuple
  parse: tuple
  crop: tuple
  label: tuple
group-components:
  tuple: 10
# Training uses a GPU when its job gets one (torch.cuda.is_available()), else the CPU; the
# tested profile asks for none, so it runs on nodes without GPUs. Where the cluster has GPUs,
# uncomment (or pass --set-resources train:gpu=1, plus train:slurm_partition="'gpu'" where
# GPUs live in their own partition). The plugin turns gpu: 1 into sbatch --gpus=1 (gres: "gpu:1"
# gives --gres=gpu:1); it refuses --gres/--gpus inside slurm_extra.
# set-resources:
#   train:
#     gpu: 1
#     slurm_partition: "'gpu'"
