"""The report's tables as DataFrames: model selection (thesis Tables 5.1, 5.3, 5.4), the
simulation jobs per map, benchmarks and throughput, repeatability summaries."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from .. import repeatability
from ..config import tuple_of_file
from ..io import read_json, read_parquet
from ..terrain import REACHED_HOLE
from ..workflow import logged_peak_memory_mb, read_job_log
from .html import SPLIT_NAMES, START_NAMES, _percent


def selection_tables(metric_files, baseline_files) -> dict[str, pd.DataFrame]:
    """The thesis's Tables 5.1, 5.3 and 5.4 from every model's metrics and the baselines."""
    from ..selection import model_table

    table = model_table(metric_files)
    models = table[table["stage"] == "selection"]
    classifiers = models[models["task"] == "classification"]

    def row(name, group):
        return {
            "model": name,
            "parameters": int(group["parameters"].iloc[0]),
            "seeds": len(group),
            "val ROC AUC (mean)": group["val_roc_auc"].mean(),
            "test ROC AUC (mean)": group["test_roc_auc"].mean(),
            "test ROC AUC (low)": group["test_roc_auc"].min(),
            "test ROC AUC (top)": group["test_roc_auc"].max(),
            "test accuracy (mean)": group["test_accuracy"].mean(),
        }

    rows = []
    finals = table[table["stage"] == "final"]
    for arch, group in finals.groupby("architecture", sort=False):
        if arch == "ensemble":
            rows.append({**row("final: averaged over its seeds and mirror (mean probability)", group), "seeds": 1})
        else:
            seeds = "one seed" if len(group) == 1 else f"{len(group)} seeds"
            rows.append(row(f"final: {arch} (full training budget, {seeds})", group))
    for arch, group in classifiers.groupby("architecture", sort=False):
        rows.append(row(arch, group))
    for f in baseline_files:
        b = read_json(f)
        rows.append(
            {
                "model": f"baseline: {b['model']['architecture']}",
                "parameters": float("nan"),
                "seeds": 1,
                "val ROC AUC (mean)": b.get("val", {}).get("roc_auc", float("nan")),
                "test ROC AUC (mean)": b.get("test", {}).get("roc_auc", float("nan")),
                "test ROC AUC (low)": b.get("test", {}).get("roc_auc", float("nan")),
                "test ROC AUC (top)": b.get("test", {}).get("roc_auc", float("nan")),
                "test accuracy (mean)": b.get("test", {}).get("accuracy", float("nan")),
            }
        )
    table_51 = pd.DataFrame(rows)
    regressors = models[models["task"] == "regression"]
    table_53 = pd.DataFrame(
        [
            {
                "model": arch,
                "val MSE (cm²)": 1e4 * g["val_mse"].mean(),
                "test MSE (cm²)": 1e4 * g["test_mse"].mean(),
                "evaluation MSE (cm²)": 1e4 * g["evaluation_mse"].mean(),
            }
            for arch, g in regressors.groupby("architecture", sort=False)
        ]
    )
    rows = []
    for arch, g in regressors.groupby("architecture", sort=False):
        c = classifiers[classifiers["architecture"] == arch]
        for split in ("val", "test", "evaluation"):
            rows.append(
                {
                    "model": arch,
                    "set": split,
                    "regression thresholded accuracy": g[f"{split}_accuracy"].mean(),
                    "regression ROC AUC": g[f"{split}_roc_auc"].mean(),
                    "classifier accuracy": c[f"{split}_accuracy"].mean() if len(c) else float("nan"),
                    "classifier ROC AUC": c[f"{split}_roc_auc"].mean() if len(c) else float("nan"),
                }
            )
    return {"5.1": table_51, "5.3": table_53, "5.4": pd.DataFrame(rows)}


def per_map_table(run_files, label_files, roles: dict | None = None) -> pd.DataFrame:
    """Runs, failed runs (with reasons), patches, traversable share, mean advancement per
    (map, texture, spawn) row."""
    rows = []
    labels = {tuple_of_file(f): read_parquet(f) for f in label_files}
    for f in run_files:
        key = tuple_of_file(f)
        runs = read_parquet(f)
        table = labels.get(key, pd.DataFrame({"label": [], "advancement": []}))
        failed = runs[runs["status"] != "ok"]
        reasons = ", ".join(f"{n}× {r}" for r, n in failed["reason"].value_counts().items())
        rows.append(
            {
                "map": key[0],
                "texture": key[1],
                "spawn": key[2],
                "role": (roles or {}).get(key[0], ""),
                "runs": len(runs),
                "failed runs": len(failed),
                "retried runs": int((runs["attempts"] > 1).sum()) if "attempts" in runs else 0,
                "failure reasons": reasons or "–",
                # file maps of DEMs with holes (nodata): runs end where they reach one
                "runs ended at a hole": int((runs["reason"] == REACHED_HOLE).sum()),
                "patches": len(table),
                "traversable (%)": 100 * float(table["label"].mean()) if len(table) else float("nan"),
                "mean advancement (cm)": 100 * float(table["advancement"].mean()) if len(table) else float("nan"),
            }
        )
    return pd.DataFrame(rows)


def _benchmarks_by_rule(files, rules, logs=None) -> dict[str, list[tuple[str, str | None]]]:
    """{rule: its (benchmark file, job log) pairs}, rules in name order: ``files`` (the
    report's benchmark inputs), ``rules`` (the rule of each, a parallel list) and ``logs``
    (each job's log, a parallel list; None: no logs) from the rule."""
    grouped: dict[str, list[tuple[str, str | None]]] = {}
    for f, rule, log in zip(files, rules, logs if logs is not None else [None] * len(files)):
        grouped.setdefault(rule, []).append((f, log))
    return dict(sorted(grouped.items()))


def _largest(values) -> float:
    """The largest of ``values`` that is a number, NaN where none is."""
    values = np.asarray(values, dtype=float)
    return float(np.nanmax(values)) if np.isfinite(values).any() else float("nan")


def benchmark_table(files, rules, logs=None) -> pd.DataFrame:
    """Per rule: jobs, total and longest wall time, and the largest peak memory, from the
    benchmark files ``files`` of the rules ``rules`` and the job logs ``logs`` (parallel lists).

    The peak memory is the kernel's (each job's log, :func:`~traversability.workflow.logged_peak_memory_mb`)
    where the log records it, else the benchmark's ``max_rss``, which Snakemake samples every
    second for a job's first 30 s and every 30 s after, and so misses peaks between samples:
    the sampled figure is given beside it."""
    rows = []
    for rule, jobs in _benchmarks_by_rule(files, rules, logs).items():
        frames_, peaks, sampled = [], [], []
        for f, log in jobs:
            try:
                frame = pd.read_csv(f, sep="\t")
            except (pd.errors.ParserError, pd.errors.EmptyDataError):
                continue
            frames_.append(frame)
            sampled.append(pd.to_numeric(frame.get("max_rss"), errors="coerce").max())
            kernel = logged_peak_memory_mb(log) if log else None
            peaks.append(kernel if kernel is not None else sampled[-1])
        if not frames_:
            continue
        data = pd.concat(frames_)
        rows.append(
            {
                "rule": rule,
                "jobs": len(frames_),
                "total wall time (s)": float(data["s"].sum()),
                "longest job (s)": float(data["s"].max()),
                "largest peak memory (MB)": _largest(peaks),
                "largest sampled max_rss (MB)": _largest(sampled),
            }
        )
    return pd.DataFrame(rows)


def job_timeline(logs, rules, overlap: float = 5.0, pause: float = 10.0) -> pd.DataFrame:
    """When each job of the last run ran, from its log (``logs``, the rule of each in
    ``rules``: parallel lists): ``rule``, ``start`` and ``end`` in minutes since that run's
    first job began, and ``slot``, the lowest of the slots (0, 1, ...) free when it began, so
    that jobs that ran at once sit in different slots and a slot's gaps are time it ran
    nothing.

    The logs of jobs that an incremental rerun did not run again are those of an earlier run:
    the last run begins after the last ``pause`` minutes in which no job ran, and the jobs
    before it are left out (counted in ``attrs["earlier_jobs"]``). A job's log ends with its
    work, before its process exits and Snakemake starts the next: a slot counts as free for a
    job that began up to ``overlap`` seconds before its last job's log ended. Jobs whose log
    has no start-up or work line (failed, or of code that did not log them) are left out."""
    rows = []
    for log, rule in zip(logs, rules):
        record = read_job_log(log)
        if record["started"] is not None and record["ended"] is not None:
            rows.append({"rule": rule, "start": record["started"], "end": record["ended"]})
    if not rows:
        frame = pd.DataFrame(columns=["rule", "start", "end", "slot"])
        frame.attrs["earlier_jobs"] = 0
        return frame
    frame = pd.DataFrame(rows).sort_values(["start", "end"], kind="stable", ignore_index=True)
    # the last run: from the last job that began after pause minutes with nothing running
    ended_before = frame["end"].cummax().shift(1)
    first = int(np.flatnonzero((frame["start"] > ended_before + pause * 60.0).to_numpy()).max(initial=0))
    frame = frame.iloc[first:].reset_index(drop=True)
    frame[["start", "end"]] = (frame[["start", "end"]] - frame["start"].min()) / 60.0
    # interval partitioning, greedy by start: the fewest slots that hold every job
    free_at, slots = [], []
    for start, end in zip(frame["start"], frame["end"]):
        slot = next((k for k, free in enumerate(free_at) if free <= start + overlap / 60.0), len(free_at))
        if slot == len(free_at):
            free_at.append(end)
        free_at[slot] = end
        slots.append(slot)
    frame["slot"] = slots
    frame.attrs["earlier_jobs"] = first  # the jobs before the last run's first
    return frame


def _benchmark_seconds(files, rules, rule: str) -> dict[str, float]:
    out = {}
    for f, _ in _benchmarks_by_rule(files, rules).get(rule, []):
        try:
            out[Path(f).stem] = float(pd.read_csv(f, sep="\t")["s"].iloc[0])
        except (pd.errors.ParserError, pd.errors.EmptyDataError, KeyError, IndexError):
            continue
    return out


def throughput_table(benchmarks, rules, run_files, label_files, history: pd.DataFrame) -> pd.DataFrame:
    """Simulation real-time factor per core, crop and training throughput of this run
    (``benchmarks``, ``rules``: as :func:`benchmark_table`)."""
    simulated = sum(float(read_parquet(f)["duration"].sum()) for f in run_files)
    sim_wall = sum(_benchmark_seconds(benchmarks, rules, "simulate").values())
    patches = sum(len(read_parquet(f)) for f in label_files)
    crop_wall = sum(_benchmark_seconds(benchmarks, rules, "crop").values())
    rows = []
    if sim_wall:
        rows.append(
            {
                "stage": "simulate",
                "work": f"{simulated:,.0f} simulated s",
                "wall time (s)": sim_wall,
                "rate": f"real-time factor {simulated / sim_wall:.1f} per core",
            }
        )
    if crop_wall:
        rows.append(
            {
                "stage": "crop",
                "work": f"{patches:,} patches",
                "wall time (s)": crop_wall,
                "rate": f"{patches / crop_wall:,.0f} patches/s per core (with job start-up and I/O)",
            }
        )
    if "samples_per_second" in history:
        rows.append(
            {
                "stage": "train",
                "work": f"{len(history)} epochs",
                "wall time (s)": float("nan"),
                "rate": f"{history['samples_per_second'].mean():,.0f} samples/s",
            }
        )
    return pd.DataFrame(rows)


def interval(low, high) -> str:
    """A bootstrap interval as the report writes it ("–" where there is none)."""
    if low is None or high is None or not (low == low and high == high):
        return "–"
    return f"{low:.3f}–{high:.3f}"


def repeatability_table(records: list[dict], keys: list[str]) -> pd.DataFrame:
    """The rows of a repeatability summary (traversability.repeatability.summarize) as the
    report shows them."""
    rows = []
    names = {"split": SPLIT_NAMES, "start": START_NAMES}
    for r in records:
        row = {
            ("walks" if k == "start" else k): names.get(k, {}).get(r.get(k, "fresh"), r.get(k, "fresh")) for k in keys
        }
        row.update(
            {
                "poses": r["poses"],
                "traversable (%)": _percent(r["traversable"]),
                "walks agree (%)": _percent(r["agreement"]),
                "ceiling ROC AUC": r["ceiling_auc"],
                "ceiling, 95 % interval": interval(r.get("ceiling_auc_low"), r.get("ceiling_auc_high")),
                "dataset labels by the walks, ROC AUC": r.get("label_auc", float("nan")),
                "model ROC AUC, same poses": r.get("model_auc", float("nan")),
                "model ROC AUC, every patch": r.get("model_auc_all", float("nan")),
                "spread (cm)": _percent(r["spread_m"]),
            }
        )
        rows.append(row)
    return pd.DataFrame(rows)


def repeat_summary(path, predictions: pd.DataFrame | None, threshold: float) -> dict | None:
    """:func:`repeatability.summarize` of the repeatability rule's walks, with the best
    model's probabilities on the same poses where its ``predictions`` are given; None without
    the walks."""
    if not path:
        return None
    walked = read_parquet(path)
    if predictions is None:
        return repeatability.summarize(walked, threshold)
    summary = repeatability.summarize(repeatability.with_predictions(walked, predictions), threshold)
    return repeatability.with_model_scores(summary, predictions)
