"""The self-contained HTML report: every table and figure, images embedded as base64."""

from __future__ import annotations

import base64
import datetime as _dt
import html
from pathlib import Path

import numpy as np
import pandas as pd

from . import plots
from .io import atomic_path, load_heightmap, read_json, read_parquet

STYLE = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:1150px;margin:2em auto;padding:0 1em;color:#222}
h1{border-bottom:3px solid #2a7;padding-bottom:.3em} h2{margin-top:2em;border-bottom:1px solid #ccc}
table{border-collapse:collapse;margin:1em 0;font-size:.92em} th,td{border:1px solid #ccc;padding:.3em .6em;text-align:right}
th{background:#f3f3f3} td:first-child,th:first-child{text-align:left}
img{max-width:100%;margin:.5em 0} .summary{background:#f6fbf8;border-left:4px solid #2a7;padding:.6em 1.2em}
.note{color:#555;font-size:.9em}
"""


def _img(png: bytes, alt: str) -> str:
    return f'<img alt="{html.escape(alt)}" src="data:image/png;base64,{base64.b64encode(png).decode()}">'


def _table(frame: pd.DataFrame, floatfmt: str = "{:.3f}") -> str:
    def cell(v):
        if isinstance(v, (float, np.floating)):
            return "–" if np.isnan(v) else floatfmt.format(v)
        return html.escape(str(v))

    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in frame.columns)
    rows = "".join("<tr>" + "".join(f"<td>{cell(v)}</td>" for v in row) + "</tr>" for row in frame.itertuples(index=False))
    return f"<table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table>"


def _tuple_parts(path: str) -> tuple[str, str, str]:
    name = Path(path).name.split(".")[0]
    map_name, texture, spawn = name.split("-")
    return map_name, texture, spawn


def per_map_table(run_files, label_files, roles: dict | None = None) -> pd.DataFrame:
    """Runs, failed runs (with reasons), patches, traversable share, mean advancement per
    (map, texture, spawn) row."""
    rows = []
    labels = {(_tuple_parts(f)): read_parquet(f) for f in label_files}
    for f in run_files:
        key = _tuple_parts(f)
        runs = read_parquet(f)
        table = labels.get(key, pd.DataFrame({"label": [], "advancement": []}))
        failed = runs[runs["status"] != "ok"]
        reasons = ", ".join(f"{n}× {r}" for r, n in failed["reason"].value_counts().items())
        rows.append({"map": key[0], "texture": key[1], "spawn": key[2],
                     "role": (roles or {}).get(key[0], ""), "runs": len(runs), "failed runs": len(failed),
                     "failure reasons": reasons or "–", "patches": len(table),
                     "traversable (%)": 100 * float(table["label"].mean()) if len(table) else float("nan"),
                     "mean advancement (cm)": 100 * float(table["advancement"].mean()) if len(table) else float("nan")})
    return pd.DataFrame(rows)


def benchmark_table(folder) -> pd.DataFrame:
    """Per rule: jobs, total and longest wall time, largest peak memory (from benchmark: files)."""
    rows = []
    for rule_dir in sorted(Path(folder).glob("*")):
        frames_ = []
        for f in rule_dir.glob("*.tsv"):
            try:
                frames_.append(pd.read_csv(f, sep="\t"))
            except (pd.errors.ParserError, pd.errors.EmptyDataError):
                continue
        if not frames_:
            continue
        data = pd.concat(frames_)
        rss = pd.to_numeric(data.get("max_rss"), errors="coerce")
        rows.append({"rule": rule_dir.name, "jobs": len(frames_), "total wall time (s)": float(data["s"].sum()),
                     "longest job (s)": float(data["s"].max()), "largest peak memory (MB)": float(rss.max())})
    return pd.DataFrame(rows)


def build_report(inputs: dict, params: dict, output) -> None:
    threshold = params["threshold"]
    calibration = read_json(inputs["calibration"])
    summary = read_json(inputs["summary"])
    metrics = read_json(inputs["metrics"])
    history = pd.read_csv(inputs["history"])
    maps = {Path(f).stem: load_heightmap(f) for f in inputs["maps"]}
    roles = params.get("roles")
    per_map = per_map_table(inputs["runs"], inputs["labels"], roles)
    all_labels = pd.concat([read_parquet(f) for f in inputs["labels"]], ignore_index=True)
    bench = benchmark_table(params["benchmarks"])
    patch = calibration["patch"]

    parts = [f"<!DOCTYPE html><html lang='en'><head><meta charset='utf-8'><title>Traversability report</title>"
             f"<style>{STYLE}</style></head><body>",
             "<h1>Traversability estimator: report</h1>"]
    val, test = metrics.get("val", {}), metrics.get("test", {})

    def fmt(d, key, pattern="{:.3f}"):
        return pattern.format(d[key]) if key in d and d[key] == d[key] else "–"

    total_runs, failed = int(per_map["runs"].sum()), int(per_map["failed runs"].sum())
    parts.append(
        "<div class='summary'><p><b>Summary.</b> "
        f"A Krock-like robot walked {total_runs} runs on {len(maps)} terrains in pybullet "
        f"({failed} failed and were left out); {len(all_labels):,} patches of "
        f"{patch['size']}×{patch['size']} px were labelled traversable when the robot advanced more than "
        f"{threshold * 100:.0f} cm in {params['dt']:g} s. "
        f"The {html.escape(metrics['model'].get('architecture', '?'))} estimator reaches "
        f"ROC AUC <b>{fmt(val, 'roc_auc')}</b> on validation runs and <b>{fmt(test, 'roc_auc')}</b> on the held-out "
        f"test terrain (accuracy {fmt(val, 'accuracy')} / {fmt(test, 'accuracy')}).</p></div>")

    parts.append("<h2>Terrains</h2>")
    parts.append(_img(plots.figure_bytes(plots.map_gallery(maps)), "map gallery"))
    parts.append("<h2>Simulation and dataset per map</h2>")
    parts.append("<p>One row per (map, texture, spawn strategy) simulation job. Failed runs are kept out of the "
                 "dataset and counted here with their reasons.</p>")
    parts.append(_table(per_map, "{:.1f}"))
    split_rows = pd.DataFrame([{"split": k, "patches": v["patches"], "runs": v["runs"],
                                "traversable (%)": 100 * v["traversable_share"] if v["traversable_share"] is not None else float("nan"),
                                "maps": ", ".join(v["maps"])} for k, v in summary.items()])
    parts.append(_table(split_rows, "{:.1f}"))
    parts.append(_img(plots.figure_bytes(plots.advancement_per_map(all_labels, threshold)), "advancement per map"))

    parts.append("<h2>Robot calibration and patch geometry</h2>")
    parts.append(_table(pd.DataFrame([
        {"quantity": "flat-ground speed", "value": f"{calibration['speed']:.3f} m/s"},
        {"quantity": f"mean advancement in Δt = {calibration['dt']:g} s", "value": f"{calibration['advancement_mean'] * 100:.1f} cm (σ {calibration['advancement_std'] * 100:.1f} cm)"},
        {"quantity": "advancement / threshold", "value": f"{calibration['advancement_mean'] / threshold:.2f}"},
        {"quantity": "patch: behind the pose sensor", "value": f"{patch['behind'] * 100:.1f} cm"},
        {"quantity": "patch: ahead of the pose sensor", "value": f"{patch['ahead'] * 100:.1f} cm"},
        {"quantity": "patch size", "value": f"{patch['size']} × {patch['size']} px at {patch['resolution'] * 100:g} cm/px"},
    ])))

    parts.append("<h2>Training</h2>")
    parts.append(_img(plots.figure_bytes(plots.training_curves(history)), "training curves"))
    parts.append(_table(history.round(4), "{:.4f}"))

    parts.append("<h2>Metrics</h2>")
    rows = [{"set": name, "samples": m.get("samples", 0), "traversable (%)": 100 * m.get("traversable_share", float("nan")),
             "accuracy": m.get("accuracy", float("nan")), "ROC AUC": m.get("roc_auc", float("nan"))}
            for name, m in metrics.items() if name != "model"]
    parts.append(_table(pd.DataFrame(rows)))
    if inputs.get("predictions"):
        from sklearn.metrics import roc_curve

        predictions = read_parquet(inputs["predictions"])
        curves = {}
        for name, group in predictions.groupby("split"):
            if group["label"].nunique() == 2:
                fpr, tpr, _ = roc_curve(group["label"], group["probability"])
                curves[name] = (fpr, tpr, metrics[name]["roc_auc"])
        if curves:
            parts.append(_img(plots.figure_bytes(plots.roc_curves(curves)), "ROC curves"))

    parts.append("<h2>Traversability maps</h2>")
    parts.append("<p>Probability that the robot advances more than the threshold from each position, facing "
                 "each heading; the minimum over headings is the orientation-free map.</p>")
    for f in inputs["travmaps"]:
        name = Path(f).stem
        with np.load(f) as data:
            result = {k: data[k] for k in data.files}
        heights, resolution = maps[name]
        parts.append(f"<h3>{html.escape(name)}</h3>")
        parts.append(_img(plots.figure_bytes(plots.travmap_figure(heights, resolution, result, name)), f"travmap {name}"))

    parts.append("<h2>Time and memory per rule</h2>")
    parts.append("<p class='note'>From the <code>benchmark:</code> files of this run's jobs.</p>")
    parts.append(_table(bench, "{:.1f}") if len(bench) else "<p>No benchmark files found.</p>")
    parts.append(f"<p class='note'>Generated {_dt.datetime.now(_dt.timezone.utc):%Y-%m-%d %H:%M} UTC.</p></body></html>")
    with atomic_path(output) as tmp, open(tmp, "w") as stream:
        stream.write("\n".join(parts))
