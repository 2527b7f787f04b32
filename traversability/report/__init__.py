"""The self-contained HTML report: every table and figure, images embedded as base64.

Built section by section: :mod:`.html` holds the page's pieces (style, images, tables,
formatting), :mod:`.tables` the tables as DataFrames, and one module per part of the study
the sections (:mod:`.summary`, :mod:`.dataset`, :mod:`.models`, :mod:`.maps`, :mod:`.robots`,
:mod:`.studies`, :mod:`.ceilings`, :mod:`.error_analysis`, :mod:`.costs`);
:func:`build_report` assembles them in the order of the study.
"""

from __future__ import annotations

import datetime as _dt
from pathlib import Path

import pandas as pd

from ..io import atomic_path, load_heightmaps, read_json, read_parquet
from ..raster import load_georeference
from ..robots import label_threshold
from .ceilings import ceilings_section, ceilings_table, gap_sentence, repeatability_section
from .costs import throughput_section
from .dataset import calibration_section, dataset_section, per_map_section, terrains_section, threshold_section
from .error_analysis import errors_section
from .fits import fits_section
from .html import SELF_CHECK, SPLIT_NAMES, START_NAMES, STYLE, _as_list, _named, figures_section
from .maps import travmaps_section
from .models import budget_sentence, metrics_section, regression_figure, selection_section, training_section
from .robots import robot_cards_section, robots_comparison_section
from .studies import interpret_section, robustness_section
from .summary import _ceiling_sentence, summary_section
from .tables import (
    benchmark_table,
    per_map_table,
    repeat_summary,
    repeatability_table,
    selection_tables,
    throughput_table,
)

__all__ = [
    "SPLIT_NAMES",
    "START_NAMES",
    "benchmark_table",
    "budget_sentence",
    "build_report",
    "calibration_section",
    "ceilings_section",
    "ceilings_table",
    "dataset_section",
    "errors_section",
    "figures_section",
    "gap_sentence",
    "interpret_section",
    "metrics_section",
    "per_map_section",
    "per_map_table",
    "regression_figure",
    "repeat_summary",
    "repeatability_section",
    "repeatability_table",
    "fits_section",
    "robot_cards_section",
    "robots_comparison_section",
    "robustness_section",
    "selection_section",
    "selection_tables",
    "summary_section",
    "terrains_section",
    "threshold_section",
    "throughput_section",
    "throughput_table",
    "training_section",
    "travmaps_section",
]


def build_report(inputs: dict, params: dict, output) -> None:
    """The report of the rule's ``inputs`` and ``params`` (see rules/report.smk), written to
    ``output``: its sections in the order of the study."""
    calibration = read_json(inputs["calibration"])
    # the first robot's label threshold: given, or made of its calibration (robots.label_threshold)
    threshold = params["threshold"]
    if isinstance(threshold, dict):
        threshold = label_threshold(threshold, calibration)
    selection = read_json(inputs["selection"])
    best = selection["best"]
    # an ensemble has no training history of its own: its first member's is shown
    trained = selection.get("members", [best])[0]
    # the select rule writes the best model beside its selection file, under the same stem
    checkpoint = Path(inputs["selection"]).with_suffix(".pt")
    metric_files, prediction_files = _as_list(inputs["metrics"]), _as_list(inputs.get("predictions", []))
    metrics = read_json(_named(metric_files, best, ".json"))
    history = pd.read_csv(_named(_as_list(inputs["histories"]), trained, ".history.csv"))
    # the best model's per-patch predictions: its ROC curves and its scores on the repeated poses
    predictions = read_parquet(_named(prediction_files, best, ".predictions.parquet")) if prediction_files else None
    maps = load_heightmaps(inputs["maps"])
    georeferences = {Path(f).stem: load_georeference(f) for f in inputs["maps"]}
    per_map = per_map_table(inputs["runs"], inputs["labels"], params.get("roles"))
    all_labels = pd.concat([read_parquet(f) for f in inputs["labels"]], ignore_index=True)
    repeats = repeat_summary(inputs.get("repeatability"), predictions, threshold)
    ceilings = ceilings_table(predictions, repeats)
    job_logs = _as_list(inputs.get("job_logs", [])) or None  # each benchmark's job log, a parallel list
    benchmarks = (_as_list(inputs.get("benchmarks", [])), _as_list(params.get("benchmark_rules", [])), job_logs)

    parts = [
        f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>Traversability report</title>"
        f"<style>{STYLE}</style></head><body>",
        "<h1>Traversability estimator: report</h1>",
        *summary_section(
            per_map,
            len(maps),
            len(all_labels),
            calibration["patch"],
            threshold,
            params["dt"],
            metrics,
            _ceiling_sentence(repeats) + gap_sentence(ceilings),
            params.get("roles"),
        ),
        *terrains_section(inputs["gallery"]),
        *per_map_section(per_map, read_json(inputs["summary"]), all_labels, threshold),
        *dataset_section(inputs, all_labels, calibration["patch"], threshold),
        *threshold_section(inputs.get("threshold"), inputs.get("threshold_result"), threshold),
        *calibration_section(calibration, threshold),
        *robot_cards_section(inputs.get("cards", [])),
        *robots_comparison_section(inputs, params, maps),
        *fits_section(inputs.get("fits", [])),
        *training_section(trained, history, selection.get("members")),
        *selection_section(
            metric_files,
            _as_list(inputs.get("baselines", [])),
            prediction_files,
            best,
            threshold,
            checkpoint,
            params.get("budgets"),
            selection,
        ),
        *metrics_section(metrics, predictions),
        *ceilings_section(ceilings),
        *travmaps_section(inputs["travmaps"], maps, params.get("paths"), georeferences),
        *interpret_section(inputs.get("interpret")),
        *robustness_section(inputs.get("robustness"), inputs.get("robustness_summary")),
        *(repeatability_section(repeats) if repeats is not None else []),
        *errors_section(inputs.get("errors"), inputs.get("error_figures")),
        *throughput_section(*benchmarks, inputs["runs"], inputs["labels"], history),
        f"<p class='note'>Generated {_dt.datetime.now(_dt.UTC):%Y-%m-%d %H:%M} UTC.</p>",
        SELF_CHECK,
        "</body></html>",
    ]
    with atomic_path(output) as tmp, open(tmp, "w") as stream:
        stream.write("\n".join(parts))
