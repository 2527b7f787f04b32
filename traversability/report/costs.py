"""What the run cost: throughput of the stages, time and memory per rule."""

from __future__ import annotations

import pandas as pd

from .. import plots
from .html import _img, _table
from .tables import benchmark_table, job_timeline, throughput_table


def throughput_section(benchmarks, rules, logs, run_files, label_files, history: pd.DataFrame) -> list[str]:
    """Throughput of the stages, and time and memory per rule, from the jobs' benchmark files
    and logs (``logs``: each benchmark's job log, a parallel list, or None)."""
    bench = benchmark_table(benchmarks, rules, logs)
    return [
        "<h2>Throughput</h2>",
        _table(throughput_table(benchmarks, rules, run_files, label_files, history), "{:.1f}"),
        "<h2>Time and memory per rule</h2>",
        "<p class='note'>Times from the <code>benchmark:</code> files of this run's jobs. The peak "
        "memory is the kernel's count of each job (its log's last line), which a job that does not "
        "log it gets from the benchmark's <code>max_rss</code>; Snakemake samples that every second "
        "for a job's first 30 s and every 30 s after, so it misses peaks between samples (the "
        "sampled column).</p>",
        _table(bench, "{:.1f}") if len(bench) else "<p>No benchmark files found.</p>",
        *timeline_section(logs, rules),
    ]


def timeline_section(logs, rules) -> list[str]:
    """The jobs in time, from their logs' start and end (none where no log records them)."""
    timeline = job_timeline(logs, rules) if logs else None
    if timeline is None or not len(timeline):
        return []
    earlier = timeline.attrs.get("earlier_jobs", 0)
    left_out = (
        f" The {earlier} jobs of an earlier run, which this one did not run again, are left out." if earlier else ""
    )
    return [
        "<h3>The jobs in time</h3>",
        "<p class='note'>Each job from its process's start to the end of its work (from its log's "
        "first and last lines), in the lowest slot free when it began: as many slots as jobs ran at "
        "once, and a gap in a slot is time it ran nothing. A job of two threads holds one slot here "
        f"and two of Snakemake's <code>-j</code> cores.{left_out}</p>",
        _img(plots.figure_bytes(plots.timeline_figure(timeline)), "jobs in time"),
    ]
