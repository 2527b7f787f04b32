"""Snakemake's overhead per job, from a finished run's own records.

Run: python benchmarks/overhead.py [RESULTS] [--wall SECONDS] [--cores N]

Each job's log (``results/logs/**.log``, written by ``traversability.workflow.run_script``)
holds its start-up time (interpreter, Snakemake's script preamble, imports: from process
start to the stage's first line) and its work time; each ``benchmark:`` file its wall time.
Prints, per rule and in all: jobs, start-up, work and the start-up's share of the jobs'
time. With ``--wall`` (the run's wall time, e.g. from ``time snakemake ...``) and
``--cores``, also the scheduling gap: core-seconds of the run not inside any job (DAG
building, job submission, output checks), and the total overhead share
(start-up + gap) / (wall x cores).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from traversability.workflow import job_log_record


def job_records(results: Path) -> pd.DataFrame:
    """One row per job log that records a start-up: rule, start_up, work (seconds)."""
    rows = []
    for log in sorted((results / "logs").rglob("*.log")):
        record = job_log_record(log.read_text(errors="replace"))
        if record["start_up"] is not None:
            rows.append(
                {
                    "rule": log.relative_to(results / "logs").parts[0],
                    "start_up": record["start_up"],
                    "work": float("nan") if record["work"] is None else record["work"],
                }
            )
    return pd.DataFrame(rows, columns=["rule", "start_up", "work"])


def benchmark_seconds(results: Path) -> float:
    total = 0.0
    for tsv in (results / "benchmarks").rglob("*.tsv"):
        total += float(pd.read_csv(tsv, sep="\t")["s"].iloc[-1])
    return total


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("results", nargs="?", type=Path, default=Path("results"))
    parser.add_argument("--wall", type=float, help="wall time of the run (s)")
    parser.add_argument("--cores", type=int, default=2)
    args = parser.parse_args()
    jobs = job_records(args.results)
    if jobs.empty:
        raise SystemExit(f"{args.results}/logs: no job log records its start-up (run the workflow first)")
    per_rule = jobs.groupby("rule").agg(
        jobs=("start_up", "size"),
        start_up_s=("start_up", "sum"),
        mean_start_up_s=("start_up", "mean"),
        work_s=("work", "sum"),
    )
    per_rule["start_up_share"] = per_rule["start_up_s"] / (per_rule["start_up_s"] + per_rule["work_s"])
    print(per_rule.round(3).to_string())
    start_up, work = jobs["start_up"].sum(), jobs["work"].sum()
    print(
        f"\n{len(jobs)} jobs: start-up {start_up:.0f} s ({start_up / len(jobs):.2f} s per job), work {work:.0f} s; "
        f"start-up is {100 * start_up / (start_up + work):.1f} % of the jobs' time"
    )
    if args.wall:
        capacity = args.wall * args.cores
        gap = max(capacity - benchmark_seconds(args.results), 0.0)
        print(
            f"run: {args.wall:.0f} s x {args.cores} cores = {capacity:.0f} core-s; outside jobs {gap:.0f} core-s; "
            f"overhead (start-up + outside) {100 * (start_up + gap) / capacity:.1f} %"
        )


if __name__ == "__main__":
    main()
