"""What the run cost: throughput of the stages, time and memory per rule."""

from __future__ import annotations

import pandas as pd

from .html import _table
from .tables import benchmark_table, throughput_table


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
    ]
