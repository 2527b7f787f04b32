"""The fit's scaling on a SLURM cluster: the same rounds of candidates through profiles/slurm
with one job at a time and with more, side by side.

    python benchmarks/fit_slurm.py [--jobs 1 2] [--rounds 2] [--population 4] [--runs-per-map 2]

Each setting runs, in a fresh copy of the workflow under ``--work``, configs/pioneer_fit.yaml's
fit (Chavez-Garcia et al.'s Pioneer on three of their maps) cut to ``--rounds`` rounds of
``--population`` candidates, each driving ``--runs-per-map`` recorded runs for ``--max-time``
seconds a fit map: the target ``results/fit/pioneer/round{rounds}/candidates.json`` needs every
candidate of the rounds before it, their proposals, the maps and the recorded runs. It prints
each setting's wall time (submission and SLURM's polling included: ``--status-seconds``) and its
speed-up over the first. Needs a cluster whose nodes read this machine's files (``bash
ci/slurm/setup.sh`` starts a one-node one on localhost); the node's CPUs bound the speed-up.
"""

from __future__ import annotations

import argparse
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import yaml

ROOT = Path(__file__).resolve().parents[1]
WORKFLOW = ["Snakefile", "rules", "scripts", "schemas", "configs", "config.yaml", "envs", "profiles"]


def fit_config(workdir: Path, rounds: int, population: int, runs_per_map: int, max_time: float) -> Path:
    """configs/pioneer_fit.yaml cut to the benchmark's rounds, its recorded runs' paths made absolute."""
    config = yaml.safe_load((ROOT / "configs" / "pioneer_fit.yaml").read_text())
    reference = config["reference_runs"]["pioneer"]
    for spec in reference["runs"].values():
        spec["poses"] = str((ROOT / spec["poses"]).resolve())
    for spec in config["maps"].values():
        if "path" in spec:
            spec["path"] = str((ROOT / spec["path"]).resolve())
    reference["fit"].update(rounds=rounds + 1, population=population, runs_per_map=runs_per_map, max_time=max_time)
    path = workdir / "fit_slurm.yaml"
    path.write_text(yaml.safe_dump(config))
    return path


def run(jobs: int, args) -> float:
    """Wall seconds of the cut fit through profiles/slurm with ``jobs`` jobs at a time."""
    workdir = Path(tempfile.mkdtemp(prefix=f"fit-slurm-j{jobs}-", dir=args.work))
    for name in WORKFLOW:
        source = ROOT / name
        (shutil.copytree if source.is_dir() else shutil.copy)(source, workdir / name)
    configfile = fit_config(workdir, args.rounds, args.population, args.runs_per_map, args.max_time)
    target = f"results/fit/pioneer/round{args.rounds}/candidates.json"
    command = [
        sys.executable,
        "-m",
        "snakemake",
        "--profile",
        "profiles/slurm",
        target,
        "--configfile",
        str(configfile),
        "--jobs",
        str(jobs),
        "--slurm-init-seconds-before-status-checks",
        str(args.status_seconds),
    ]
    start = time.perf_counter()
    try:
        result = subprocess.run(command, cwd=workdir, capture_output=True, text=True)
    finally:
        for log in (workdir / ".snakemake" / "log").glob("*.log"):
            for run_id in set(re.findall(r"SLURM run ID: (\S+)", log.read_text())):
                subprocess.run(["scancel", "--name", run_id], capture_output=True)
    seconds = time.perf_counter() - start
    if result.returncode != 0:
        sys.exit(
            f"jobs={jobs}: snakemake failed (exit {result.returncode}):\n{(result.stdout + result.stderr)[-4000:]}"
        )
    submitted = len(re.findall(r"submitted with SLURM jobid", result.stdout + result.stderr))
    print(f"jobs={jobs}: {seconds:.0f} s wall, {submitted} SLURM submissions ({workdir})", flush=True)
    return seconds


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--jobs", type=int, nargs="+", default=[1, 2], help="jobs at a time, one run each")
    parser.add_argument("--rounds", type=int, default=2, help="rounds whose candidates all run")
    parser.add_argument("--population", type=int, default=4, help="candidates a round")
    parser.add_argument("--runs-per-map", type=int, default=2, help="recorded runs a candidate drives per fit map")
    parser.add_argument("--max-time", type=float, default=5.0, help="seconds of each")
    parser.add_argument("--status-seconds", type=int, default=5, help="SLURM status polling (the plugin's init wait)")
    parser.add_argument("--work", type=Path, default=Path(tempfile.gettempdir()), help="where the copies go")
    args = parser.parse_args()
    if shutil.which("sbatch") is None:
        sys.exit("no SLURM here (sbatch not found): bash ci/slurm/setup.sh starts a one-node cluster")
    times = {jobs: run(jobs, args) for jobs in args.jobs}
    first = args.jobs[0]
    for jobs, seconds in times.items():
        print(f"jobs={jobs}: {seconds:.0f} s, speed-up over jobs={first}: {times[first] / seconds:.2f}")


if __name__ == "__main__":
    main()
