"""Snakemake's own process with and without the Snakefile's one re-planning timer, side by side.

Run: python benchmarks/snakemake_scheduler.py [--jobs 60] [--seconds 1.5] [--cores 2]

Writes two Snakefiles into a temporary folder, the same rules in both: ``--jobs`` shell jobs
of ``sleep --seconds`` each, in two chained rules (a job of the second rule becomes ready as
one of the first ends, as a simulation's parse does), the first Snakefile with the project's
patch (``traversability.snakemake_scheduler.install``, as the project's Snakefile calls it),
the other without. Runs each with ``snakemake --cores N`` and prints, per variant, the wall
time, the CPU time of the Snakemake process itself (its jobs' processes not counted: psutil,
sampled every 0.2 s) and the most threads it held, then the ratios patched / unpatched. The
jobs only sleep, so the CPU is the scheduler's. See ``traversability/snakemake_scheduler.py``
for what the patch changes.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import psutil

RULES = """
rule all:
    input: expand("out/b{{i}}.txt", i=range({jobs}))

rule a:
    output: "out/a{{i}}.txt"
    shell: "sleep {seconds}; touch {{output}}"

rule b:
    input: "out/a{{i}}.txt"
    output: "out/b{{i}}.txt"
    shell: "sleep {seconds}; touch {{output}}"
"""
PATCH = "from traversability.snakemake_scheduler import install\n\ninstall()\n"


def run(folder: Path, cores: int) -> dict:
    """Run the Snakefile in ``folder``; its wall time, the Snakemake process's CPU and threads."""
    snakemake = Path(sys.executable).with_name("snakemake")
    start = time.monotonic()
    process = subprocess.Popen(
        [str(snakemake), "--cores", str(cores), "--quiet", "all"],
        cwd=folder,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        env=dict(os.environ, PATH=f"{snakemake.parent}{os.pathsep}{os.environ['PATH']}"),
    )
    watched, cpu, threads = psutil.Process(process.pid), 0.0, 0
    while process.poll() is None:
        try:
            times = watched.cpu_times()
            cpu, threads = times.user + times.system, max(threads, watched.num_threads())
        except psutil.Error:  # ended between poll and sample
            break
        time.sleep(0.2)
    if process.wait() != 0:
        raise SystemExit(f"snakemake failed in {folder}: {process.stderr.read().decode()[-2000:]}")
    return {"wall_s": time.monotonic() - start, "cpu_s": cpu, "threads": threads}


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--jobs", type=int, default=60, help="jobs per rule (default 60)")
    parser.add_argument("--seconds", type=float, default=1.5, help="each job's sleep (default 1.5)")
    parser.add_argument("--cores", type=int, default=2, help="snakemake --cores (default 2)")
    args = parser.parse_args()
    rules = RULES.format(jobs=args.jobs, seconds=args.seconds)
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, head in (("patched", PATCH), ("unpatched", "")):
            folder = Path(tmp) / name
            folder.mkdir()
            (folder / "Snakefile").write_text(head + rules)
            results[name] = run(folder, args.cores)
            r = results[name]
            print(f"{name:>9}: wall {r['wall_s']:6.1f} s, Snakemake's CPU {r['cpu_s']:5.1f} s, {r['threads']} threads")
    p, u = results["patched"], results["unpatched"]
    print(
        f"patched / unpatched: wall {p['wall_s'] / u['wall_s']:.2f}, CPU {p['cpu_s'] / u['cpu_s']:.2f}, "
        f"threads {p['threads'] / u['threads']:.2f} ({2 * args.jobs} jobs of {args.seconds} s on {args.cores} cores)"
    )


if __name__ == "__main__":
    main()
