"""What the run cost: throughput of the stages, time and memory per rule."""

from __future__ import annotations

import pandas as pd

from .html import _table
from .tables import benchmark_table, throughput_table


def throughput_section(benchmarks, rules, run_files, label_files, history: pd.DataFrame) -> list[str]:
    """Throughput of the stages, and time and memory per rule, from the jobs' benchmark files."""
    bench = benchmark_table(benchmarks, rules)
    return [
        "<h2>Throughput</h2>",
        _table(throughput_table(benchmarks, rules, run_files, label_files, history), "{:.1f}"),
        "<h2>Time and memory per rule</h2>",
        "<p class='note'>From the <code>benchmark:</code> files of this run's jobs.</p>",
        _table(bench, "{:.1f}") if len(bench) else "<p>No benchmark files found.</p>",
    ]
