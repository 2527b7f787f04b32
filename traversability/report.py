"""The self-contained HTML report: every table and figure, images embedded as base64."""

from __future__ import annotations

import base64
import datetime as _dt
import html
from pathlib import Path

import numpy as np
import pandas as pd

from . import planning, plots, repeatability
from .config import tuple_of_file
from .io import atomic_path, load_heightmap, read_json, read_parquet
from .raster import load_georeference
from .robots import label_threshold
from .terrain import REACHED_HOLE

STYLE = """
body{font-family:system-ui,-apple-system,Segoe UI,Roboto,sans-serif;max-width:1150px;margin:2em auto;padding:0 1em;color:#222}
h1{border-bottom:3px solid #2a7;padding-bottom:.3em} h2{margin-top:2em;border-bottom:1px solid #ccc}
table{border-collapse:collapse;margin:1em 0;font-size:.92em} th,td{border:1px solid #ccc;padding:.3em .6em;text-align:right}
.card{display:flex;gap:1.5em;align-items:flex-start} .card img{width:320px}
th{background:#f3f3f3} td:first-child,th:first-child{text-align:left}
img{max-width:100%;margin:.5em 0} .summary{background:#f6fbf8;border-left:4px solid #2a7;padding:.6em 1.2em}
.note{color:#555;font-size:.9em}
"""


# The page checks its own figures once loaded: a broken image is logged as a console error
# and counted on <body>, so a browser test can tell a report that renders from one that does not.
SELF_CHECK = """<script>
window.addEventListener("load", function () {
  var images = document.images, broken = 0;
  for (var i = 0; i < images.length; i++) {
    if (!images[i].complete || images[i].naturalWidth === 0) {
      broken++;
      console.error("image does not decode: " + images[i].alt);
    }
  }
  document.body.setAttribute("data-images", images.length);
  document.body.setAttribute("data-broken-images", broken);
});
</script>"""


def _img(png: bytes, alt: str) -> str:
    return f'<img alt="{html.escape(alt)}" src="data:image/png;base64,{base64.b64encode(png).decode()}">'


def _table(frame: pd.DataFrame, floatfmt: str = "{:.3f}") -> str:
    def cell(v):
        if isinstance(v, (float, np.floating)):
            if np.isnan(v):
                return "–"
            # counts that pandas turned into floats (a NaN in the column) print as integers
            return f"{int(v):,}" if float(v).is_integer() and abs(v) >= 1000 else floatfmt.format(v)
        if isinstance(v, (int, np.integer)) and abs(v) >= 1000:
            return f"{int(v):,}"
        return html.escape(str(v))

    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in frame.columns)
    rows = "".join(
        "<tr>" + "".join(f"<td>{cell(v)}</td>" for v in row) + "</tr>" for row in frame.itertuples(index=False)
    )
    return f"<table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table>"


def _as_list(value) -> list[str]:
    return [value] if isinstance(value, str) else list(value)


def _named(files, model: str, suffix: str) -> str:
    """The file of ``files`` named ``model + suffix``."""
    for f in files:
        if Path(f).as_posix().endswith(model + suffix):
            return f
    raise KeyError(f"no {model}{suffix} among the inputs")


def selection_tables(metric_files, baseline_files) -> dict[str, pd.DataFrame]:
    """The thesis's Tables 5.1, 5.3 and 5.4 from every model's metrics and the baselines."""
    from .selection import model_table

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


def regression_figure(metric_files, prediction_files, threshold: float):
    """Thesis Figure 5.1 for the regressor with the lowest validation MSE
    (:func:`plots.regression_figure`); None without a regressor or its predictions."""
    from .selection import model_table

    table = model_table(metric_files)
    regressors = table[table["task"] == "regression"].sort_values(["val_mse", "model"])
    if not len(regressors):
        return None
    model = regressors.iloc[0]["model"]
    try:
        predictions = read_parquet(_named(prediction_files, model, ".predictions.parquet"))
    except KeyError:
        return None
    return plots.regression_figure(predictions, threshold, model, SPLIT_NAMES)


def figures_section(path, heading: str, intro: str) -> list[str]:
    out = [f"<h2>{html.escape(heading)}</h2>", f"<p>{intro}</p>"]
    for item in read_json(path):
        out.append(f"<h3>{html.escape(item['title'])}</h3>")
        out.append(f'<img alt="{html.escape(item["title"])}" src="data:image/png;base64,{item["png"]}">')
    return out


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


def _benchmarks_by_rule(files, rules) -> dict[str, list[str]]:
    """{rule: its benchmark files}, rules in name order: ``files`` (the report's benchmark
    inputs) and ``rules`` (the rule of each, a parallel list) from the rule."""
    grouped: dict[str, list[str]] = {}
    for f, rule in zip(files, rules):
        grouped.setdefault(rule, []).append(f)
    return dict(sorted(grouped.items()))


def benchmark_table(files, rules) -> pd.DataFrame:
    """Per rule: jobs, total and longest wall time, largest peak memory (from the benchmark
    files ``files`` of the rules ``rules``, parallel lists)."""
    rows = []
    for rule, paths in _benchmarks_by_rule(files, rules).items():
        frames_ = []
        for f in paths:
            try:
                frames_.append(pd.read_csv(f, sep="\t"))
            except (pd.errors.ParserError, pd.errors.EmptyDataError):
                continue
        if not frames_:
            continue
        data = pd.concat(frames_)
        rss = pd.to_numeric(data.get("max_rss"), errors="coerce")
        rows.append(
            {
                "rule": rule,
                "jobs": len(frames_),
                "total wall time (s)": float(data["s"].sum()),
                "longest job (s)": float(data["s"].max()),
                "largest peak memory (MB)": float(rss.max()),
            }
        )
    return pd.DataFrame(rows)


def _benchmark_seconds(files, rules, rule: str) -> dict[str, float]:
    out = {}
    for f in _benchmarks_by_rule(files, rules).get(rule, []):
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


def dataset_section(inputs: dict, all_labels: pd.DataFrame, patch: dict, threshold: float) -> list[str]:
    """The thesis's dataset figures: a run with its patches (3.3), spawns (4.12), a patch in
    2-D and 3-D (4.14), forty patches ordered by advancement (4.17)."""
    from .dataset import PatchStore
    from .patches import PatchGeometry

    if not inputs.get("example_parsed"):
        return []
    geometry = PatchGeometry.from_dict(patch)
    heights, resolution = load_heightmap(inputs["example_map"])
    parsed = read_parquet(inputs["example_parsed"])
    labels = read_parquet(inputs["example_labels"])
    name = Path(inputs["example_parsed"]).stem
    map_name, _, spawn = tuple_of_file(inputs["example_parsed"])
    out = ["<h2>What the dataset looks like</h2>"]
    if len(parsed):
        table = parsed.assign(label=labels["label"].to_numpy())
        # the run with the most mixed labels shows both outcomes
        run = table.groupby("run")["label"].agg(lambda v: min(v.mean(), 1 - v.mean()) * len(v)).idxmax()
        out.append(
            _img(
                plots.figure_bytes(
                    plots.trajectory_figure(
                        heights,
                        resolution,
                        table[table["run"] == run],
                        geometry,
                        title=f"{name}, run {run}: patches every 0.5 s, green traversable, red not",
                    )
                ),
                "trajectory",
            )
        )
    spawns = read_parquet(inputs["example_spawns"])
    out.append(
        _img(
            plots.figure_bytes(
                plots.spawns_figure(heights, resolution, spawns, f"Spawn poses on {map_name} ({spawn} strategy)")
            ),
            "spawns",
        )
    )
    if len(all_labels):
        store = PatchStore(_as_list(inputs["patches"]))
        quantiles = np.linspace(0, 1, 40)
        ordered = all_labels.sort_values("advancement").reset_index(drop=True)
        chosen = ordered.iloc[np.unique((quantiles * (len(ordered) - 1)).round().astype(int))]
        patches = store.gather(chosen["patch_file"].to_numpy(), chosen["patch_index"].to_numpy())
        middle = len(chosen) // 3
        out.append(
            _img(
                plots.figure_bytes(
                    plots.patch_2d_3d(patches[middle], geometry, float(chosen["advancement"].iloc[middle]))
                ),
                "patch",
            )
        )
        out.append(
            _img(
                plots.figure_bytes(plots.patches_by_advancement(patches, chosen["advancement"].to_numpy(), threshold)),
                "patches by advancement",
            )
        )
    return out


# how the report names the dataset's splits
SPLIT_NAMES = {"val": "validation", "test": "real test", "evaluation": "synthetic evaluation"}


def _percent(value) -> str:
    """A share (or metres) as a whole number of percent (centimetres); a dash for NaN."""
    return "–" if value is None or value != value else f"{100 * value:.0f}"


START_NAMES = {"under_way": "under way", "fresh": "fresh"}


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
                "dataset labels by the walks, ROC AUC": r.get("label_auc", float("nan")),
                "model ROC AUC, same poses": r.get("model_auc", float("nan")),
                "model ROC AUC, every patch": r.get("model_auc_all", float("nan")),
                "spread (cm)": _percent(r["spread_m"]),
            }
        )
        rows.append(row)
    return pd.DataFrame(rows)


def repeatability_section(summary: dict) -> list[str]:
    """How repeatable the labels are: walks again from the same poses, against each other and
    against the dataset's labels."""
    splits_present = list(dict.fromkeys(r["split"] for r in summary["splits"]))
    present = [{"val": "validation"}.get(s, s) for s in splits_present] or ["held-out"]
    which = " and ".join(filter(None, [", ".join(present[:-1]), present[-1]]))
    starts = {r.get("start", "fresh") for r in summary["splits"]}
    splits = repeatability_table(summary["splits"], ["start", "split"])
    maps = repeatability_table(summary["maps"], ["start", "split", "map", "texture"])
    jitter = f"{100 * summary.get('jitter', 0.01):g} cm and {summary.get('yaw_jitter', 0.02):g} rad"
    how = []
    errors = [r["replay_error_max_m"] for r in summary["splits"] if np.isfinite(r.get("replay_error_max_m", np.nan))]
    replayed = " exactly" if errors and max(errors) == 0 else f" within {max(errors) * 1e6:.2g} µm" if errors else ""
    if "under_way" in starts:
        how.append(
            "<b>Under way</b>: the pose's own run was replayed in the simulator up to the pose, which it "
            f"reaches{replayed}, and from there the robot walked on after a nudge of its body of up to "
            f"{jitter}, its joints, speed and gait phase kept. These walks share all the dataset's walk had at "
            "the pose but a centimetre, so their mean label estimates what a predictor that knew the robot's "
            "exact state and the terrain would say: a model that sees only the patch knows less, and its ROC "
            "AUC against the dataset's labels has that column, <b>dataset labels by the walks</b>, above it "
            "(up to the few walks' coarse mean: an estimate, not a bound)."
        )
    if "fresh" in starts:
        how.append(
            f"<b>Fresh</b>: the robot was spawned anew behind the pose, with up to {jitter} of spawn noise, so "
            "that its flat-ground walk reaches the pose; it arrives with another speed and gait phase than "
            "the dataset's walk, so these walks show how repeatable a label is for a robot starting there, "
            "and a model can beat their ceiling where a running start matters (steps, slopes)."
        )
    return [
        "<h2 id='repeatability'>How repeatable are the labels?</h2>",
        "<p>A label comes from one walk. Here the robot walked again, "
        f"{summary.get('repeats', 'several')} times, from sampled poses of the {which} "
        "runs, and each walk was labelled by the same threshold. <b>Walks agree</b>: the share of "
        "pairs of walks from one pose with the same label. "
        "<b>Ceiling ROC AUC</b>: that of predicting one walk's label by the others' mean. Where both are low, "
        "the simulator itself does not repeat. "
        + " ".join(how)
        + " The model's columns score it against the dataset's labels on the same "
        "few poses (a small sample, for comparison only) and on every patch of the split or map: the "
        "distance from the last column to the ceiling and to the exact-state estimate is how much better a model "
        "could do on these labels.</p>",
        _table(splits, "{:.3f}"),
        "<details><summary>Per map</summary>" + _table(maps, "{:.3f}") + "</details>",
    ]


def _fmt(d: dict, key: str, pattern: str = "{:.3f}") -> str:
    return pattern.format(d[key]) if key in d and d[key] == d[key] else "–"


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


def _ceiling_sentence(summary: dict | None) -> str:
    """The summary's sentence on how repeatable the validation labels are ("" without walks)."""
    if summary is None:
        return ""
    rows = {(r.get("start", "fresh"), r["split"]): r for r in summary["splits"]}
    under, fresh = rows.get(("under_way", "val")), rows.get(("fresh", "val"))
    link = "(see <a href='#repeatability'>How repeatable are the labels?</a>)."
    if under and under["label_auc"] == under["label_auc"]:
        model = (
            f"; the model reaches {under['model_auc']:.2f} on those poses"
            if under.get("model_auc", float("nan")) == under.get("model_auc", float("nan"))
            else ""
        )
        return (
            f" Replayed to sampled validation poses and walked on after a centimetre's nudge, the robot "
            f"repeats its label {100 * under['agreement']:.0f} % of the time; a predictor that knew its "
            f"exact state would score about ROC AUC {under['label_auc']:.2f} against the dataset's labels "
            f"(estimated from {summary.get('repeats', 'a few')} walks per pose)"
            f"{model} {link}"
        )
    if fresh and fresh["ceiling_auc"] == fresh["ceiling_auc"]:
        return (
            f" Walked again from the same validation poses, the robot repeats its label "
            f"{100 * fresh['agreement']:.0f} % of the time: a predictor that knows the terrain "
            f"exactly scores ROC AUC {fresh['ceiling_auc']:.2f} against such walks {link}"
        )
    return ""


def summary_section(
    per_map: pd.DataFrame,
    maps: int,
    patches: int,
    patch: dict,
    threshold: float,
    dt: float,
    metrics: dict,
    ceiling: str,
) -> list[str]:
    """The opening summary: runs, maps, patches and the selected model's scores."""
    val, test = metrics.get("val", {}), metrics.get("test", {})
    total_runs, failed = int(per_map["runs"].sum()), int(per_map["failed runs"].sum())
    return [
        "<div class='summary'><p><b>Summary.</b> "
        f"A Krock-like robot walked {total_runs} runs on {maps} terrains in pybullet "
        f"({failed} failed and were left out); {patches:,} patches of "
        f"{patch['size']}×{patch['size']} px were labelled traversable when the robot advanced more than "
        f"{threshold * 100:.0f} cm in {dt:g} s. "
        f"The selected {html.escape(metrics['model'].get('architecture', '?'))} estimator reaches "
        f"ROC AUC <b>{_fmt(val, 'roc_auc')}</b> on validation runs and <b>{_fmt(test, 'roc_auc')}</b> on the held-out "
        f"test terrain (accuracy {_fmt(val, 'accuracy')} / {_fmt(test, 'accuracy')}).{ceiling}</p></div>"
    ]


def terrains_section(maps: dict) -> list[str]:
    return [
        "<h2>Terrains</h2>",
        _img(plots.figure_bytes(plots.map_gallery(maps)), "map gallery"),
        _img(plots.figure_bytes(plots.map_gallery_3d(maps)), "map gallery in 3-D"),
    ]


def per_map_section(per_map: pd.DataFrame, summary: dict, all_labels: pd.DataFrame, threshold: float) -> list[str]:
    """The simulation jobs' table, the splits' table (``summary``: the merge rule's) and the
    advancement per map."""
    split_rows = pd.DataFrame(
        [
            {
                "split": k,
                "patches": v["patches"],
                "runs": v["runs"],
                "traversable (%)": 100 * v["traversable_share"] if v["traversable_share"] is not None else float("nan"),
                "maps": ", ".join(v["maps"]),
            }
            for k, v in summary.items()
        ]
    )
    return [
        "<h2>Simulation and dataset per map</h2>",
        "<p>One row per (map, texture, spawn strategy) simulation job. Failed runs are kept out of the "
        "dataset and counted here with their reasons.</p>",
        _table(per_map, "{:.1f}"),
        _table(split_rows, "{:.1f}"),
        _img(plots.figure_bytes(plots.advancement_per_map(all_labels, threshold)), "advancement per map"),
    ]


def threshold_section(figures, result, threshold: float) -> list[str]:
    """The threshold rule's figures (``figures``) and bounds (``result``); nothing without them."""
    if not figures:
        return []
    t = read_json(result)
    verdict = (
        f"a threshold between them, e.g. {t['suggested_threshold'] * 100:.0f} cm, separates the two"
        if t["separated"]
        else "the two overlap: no threshold separates them on these maps"
    )
    return figures_section(
        figures,
        "Choosing the label threshold",
        f"After §4.5 of the thesis: against the highest bump the robot's advancement stays below "
        f"{t['obstacle']['bound'] * 100:.0f} cm ({int(t['obstacle']['quantile'] * 100)}th percentile); up the "
        f"steepest slope ({t['slope']['steepest_degrees']:.0f}°) it stays above {t['slope']['bound'] * 100:.0f} cm "
        f"({int(t['slope']['quantile'] * 100)}th percentile); {verdict}. The labels use "
        f"<code>dataset.threshold</code> = {threshold * 100:.0f} cm.",
    )


def calibration_section(calibration: dict, threshold: float) -> list[str]:
    patch = calibration["patch"]
    mean, std = calibration["advancement_mean"], calibration["advancement_std"]
    return [
        "<h2>Robot calibration and patch geometry</h2>",
        _table(
            pd.DataFrame(
                [
                    {"quantity": "flat-ground speed", "value": f"{calibration['speed']:.3f} m/s"},
                    {
                        "quantity": f"mean advancement in Δt = {calibration['dt']:g} s",
                        "value": f"{mean * 100:.1f} cm (σ {std * 100:.1f} cm)",
                    },
                    {"quantity": "advancement / threshold", "value": f"{mean / threshold:.2f}"},
                    {"quantity": "patch: behind the pose sensor", "value": f"{patch['behind'] * 100:.1f} cm"},
                    {"quantity": "patch: ahead of the pose sensor", "value": f"{patch['ahead'] * 100:.1f} cm"},
                    {
                        "quantity": "patch size",
                        "value": f"{patch['size']} × {patch['size']} px at {patch['resolution'] * 100:g} cm/px",
                    },
                ]
            )
        ),
    ]


def training_section(best: str, history: pd.DataFrame, members: list[str] | None = None) -> list[str]:
    """The training curves and per-epoch table of ``best``; ``members``: the models of the
    ensemble that was selected, of which ``best`` is the first."""
    title = f"Training of the best model ({html.escape(best)})"
    if members and len(members) > 1:
        title = (
            f"Training of the best model's first member ({html.escape(best)}, one of the "
            f"{len(members)} seeds the selected ensemble averages)"
        )
    elif members:
        title = f"Training of the best model's network ({html.escape(best)}, which the selected model averages)"
    return [
        f"<h2>{title}</h2>",
        _img(plots.figure_bytes(plots.training_curves(history)), "training curves"),
        _table(history.round(4), "{:.4f}"),
    ]


def budget_sentence(budgets: dict | None) -> str:
    """Which training budget the rows of the selection tables came from: ``budgets`` maps a
    stage (``final``, ``selection``) to its ``epochs`` and ``samples_per_epoch`` (None: every
    training patch each epoch); "" without them."""
    if not budgets:
        return ""

    def budget(stage):
        b = budgets[stage]
        per_epoch = (
            "every training patch" if b.get("samples_per_epoch") is None else f"{b['samples_per_epoch']:,} patches"
        )
        return f"{b['epochs']} epoch{'s' if b['epochs'] != 1 else ''} of {per_epoch}"

    text = []
    if "final" in budgets:
        text.append(f"the <code>final/</code> model trained for {budget('final')}")
    if "selection" in budgets:
        text.append(f"the <code>selection/</code> models on the matrix's sample budget of {budget('selection')}")
    return " Budgets: " + "; ".join(text) + " (a ranking at a smaller budget need not hold at a larger one)."


def selection_section(
    metric_files,
    baseline_files,
    prediction_files,
    best: str,
    threshold: float,
    checkpoint="best.pt",
    budgets: dict | None = None,
) -> list[str]:
    """Every model of the selection matrix and the baselines (thesis Tables 5.1, 5.3, 5.4 and
    Figure 5.1); ``checkpoint``: where the select rule copied the best model, as shown;
    ``budgets``: see :func:`budget_sentence`."""
    tables = selection_tables(metric_files, baseline_files)
    out = [
        "<h2>Model selection</h2>",
        "<p>The final model, its average over seeds and mirror (where configured) and every "
        "architecture of the selection matrix, trained with the same settings; the baselines "
        "on the same splits. The classifier with the best <b>validation</b> ROC AUC is kept as "
        f"<code>{html.escape(str(checkpoint))}</code>: <b>{html.escape(best)}</b>. (Thesis Table 5.1.)"
        f"{budget_sentence(budgets)}</p>",
        _table(tables["5.1"]),
    ]
    if len(tables["5.3"]):
        out += [
            "<p>Regression of the advancement: mean squared error (thesis Table 5.3).</p>",
            _table(tables["5.3"], "{:.1f}"),
            "<p>Regression thresholded at the label threshold against the classifier of the same "
            "architecture (thesis Table 5.4).</p>",
            _table(tables["5.4"]),
        ]
        figure = regression_figure(metric_files, prediction_files, threshold)
        if figure is not None:
            out.append(_img(plots.figure_bytes(figure), "regression scatter"))
    return out


def metrics_section(metrics: dict, predictions: pd.DataFrame | None) -> list[str]:
    """The best model's scores per split (thesis Table 5.2), its ROC curves (from its
    per-patch ``predictions``) and reliability diagram."""
    rows = [
        {
            "set": SPLIT_NAMES.get(name, name),
            "samples": m.get("samples", 0),
            "traversable (%)": 100 * m.get("traversable_share", float("nan")),
            "accuracy": m.get("accuracy", float("nan")),
            "ROC AUC": m.get("roc_auc", float("nan")),
            "ECE": m.get("reliability", {}).get("ece", float("nan")),
        }
        for name, m in metrics.items()
        if name != "model"
    ]
    out = ["<h2>Metrics of the best model</h2>", "<p>(Thesis Table 5.2.)</p>" + _table(pd.DataFrame(rows))]
    reliabilities = {
        SPLIT_NAMES.get(k, k): m["reliability"]
        for k, m in metrics.items()
        if k != "model" and m.get("reliability") and m.get("samples")
    }
    if predictions is not None:
        from sklearn.metrics import roc_curve

        curves = {}
        for name, group in predictions.groupby("split"):
            if group["label"].nunique() == 2:
                fpr, tpr, _ = roc_curve(group["label"], group["probability"])
                curves[name] = (fpr, tpr, metrics[name]["roc_auc"])
        if curves:
            out.append(_img(plots.figure_bytes(plots.roc_curves(curves)), "ROC curves"))
    if reliabilities:
        out.append(_img(plots.figure_bytes(plots.reliability_diagram(reliabilities)), "reliability diagram"))
    return out


def travmaps_section(travmap_files, maps: dict, paths: dict | None, georeferences: dict | None = None) -> list[str]:
    """Each travmap in 2-D and 3-D and a least-risk path over it (between the configured
    ``paths`` of its map, else :func:`planning.default_endpoints`). ``georeferences``: map ->
    :class:`~traversability.raster.Georeference` of a map read from a GeoTIFF, whose figures
    then carry its CRS coordinates on their axes."""
    from .gis import figure_crs

    out = [
        "<h2>Traversability maps</h2>",
        "<p>Probability that the robot advances more than the threshold from each position, facing "
        "each heading; the minimum over headings is the orientation-free map.</p>",
    ]
    for f in travmap_files:
        name = Path(f).stem
        with np.load(f) as data:
            result = {k: data[k] for k in data.files}
        heights, resolution = maps[name]
        crs = figure_crs((georeferences or {}).get(name), heights.shape)
        out.append(f"<h3>{html.escape(name)}</h3>")
        figure = plots.travmap_figure(heights, resolution, result, name, crs)
        out.append(_img(plots.figure_bytes(figure), f"travmap {name}"))
        out.append(
            _img(plots.figure_bytes(plots.travmap_render_3d(heights, resolution, result, name)), f"travmap 3-D {name}")
        )
        # past the thesis: the map's point is planning; a least-risk path between two far points
        chosen = (paths or {}).get(name)
        ends = (
            (tuple(chosen["start"]), tuple(chosen["goal"]))
            if chosen
            else planning.default_endpoints(result, shape=heights.shape)
        )
        if ends:
            plan = planning.plan_path(result, *ends, shape=heights.shape)
            out.append(
                _img(
                    plots.figure_bytes(plots.path_figure(heights, resolution, result, plan, name, crs)), f"path {name}"
                )
            )
            out.append(f"<p class='note'>{html.escape(plan['message'])}</p>")
    return out


def _metres(value) -> str:
    return "none of the sweep" if value is None or value != value else f"{100 * value:.0f} cm"


def robot_cards_section(card_files) -> list[str]:
    """One card per robot (rule card): its picture standing on a flat patch, its flat-ground
    speed and advancement, the highest step it climbs and the lowest wall that stops it, its
    footprint, patch and real-time factor."""
    cards = [read_json(f) for f in _as_list(card_files)]
    if not cards:
        return []
    out = [
        "<h2 id='robots'>Robots</h2>",
        "<p>Each robot of the config, pictured by pybullet's own renderer standing on a flat patch. "
        "Speed and advancement come from its flat-ground calibration; the climbing sweep drives it at "
        "heightfield steps and 0.2 m thick walls of rising height, from 0.3 m before them, for twice the "
        "time its flat speed needs (higher ones are not tried once one fails); the real-time factor is "
        "simulated seconds per CPU second of that sweep, on one core.</p>",
    ]
    for card in cards:
        rows = pd.DataFrame(
            [
                {"quantity": "kind", "value": card["kind"]},
                {"quantity": "flat-ground speed", "value": f"{card['speed']:.3f} m/s"},
                {"quantity": f"mean advancement in Δt = {card['dt']:g} s", "value": f"{card['advancement']:.3f} m"},
                {"quantity": "label threshold", "value": f"{card['threshold']:.3f} m"},
                {"quantity": "highest step climbed", "value": _metres(card["highest_step"])},
                {"quantity": "lowest wall that stops it", "value": _metres(card["lowest_wall"])},
                {
                    "quantity": "footprint (behind / ahead of the sensor, width)",
                    "value": "{behind:.2f} / {ahead:.2f} / {width:.2f} m".format(**card["footprint"]),
                },
                {
                    "quantity": "patch",
                    "value": f"{card['patch']['size']} px = {card['patch']['size'] * card['patch']['resolution']:.2f} m",
                },
                {"quantity": "real-time factor (one core)", "value": f"{card['real_time_factor']:.1f}"},
            ]
        )
        picture = _img(base64.b64decode(card["image"]), f"robot {card['name']}")
        out.append(f"<h3>{html.escape(card['name'])}</h3><div class='card'>{picture}{_table(rows)}</div>")
    return out


def robots_comparison_section(inputs: dict, params: dict, maps: dict) -> list[str]:
    """With more than one robot: per robot its patches, share traversable, the final model's
    validation and test ROC AUC and how repeatable its labels are (rule repeatability), and the
    same map's orientation-free traversability for each robot side by side, on one colour scale."""
    names = list(params.get("robots") or [])
    if len(names) < 2:
        return []
    by_name = lambda files: dict(zip(names, _as_list(files)))  # noqa: E731 - the inputs are in robot order
    cards = {n: read_json(f) for n, f in by_name(inputs["cards"]).items()}
    rows = []
    for name, summary_file in by_name(inputs["robot_summaries"]).items():
        summary, metrics = read_json(summary_file), read_json(by_name(inputs["robot_metrics"])[name])
        repeats = repeat_summary(by_name(inputs["robot_repeats"])[name], None, cards[name]["threshold"])
        val = next((r for r in (repeats or {}).get("splits", []) if r["split"] == "val"), {})
        patches = sum(summary[split]["patches"] for split in ("train", "val", "test", "evaluation"))
        shares = [summary[s]["traversable_share"] for s in ("train", "val") if summary[s]["patches"]]
        rows.append(
            {
                "robot": name,
                "threshold (m)": cards[name]["threshold"],
                "patches": patches,
                "% traversable (train + val)": _percent(np.mean(shares)) if shares else "—",
                "val ROC AUC": metrics["val"].get("roc_auc", float("nan")),
                "test ROC AUC": metrics["test"].get("roc_auc", float("nan")),
                "label repeated (val)": _percent(val.get("agreement", float("nan"))),
                "exact-state ROC AUC (val)": val.get("label_auc", float("nan")),
            }
        )
    out = [
        "<h2 id='robots-compared'>Robots compared</h2>",
        "<p>Every robot on the same maps and spawns, each with its own patch size and threshold; "
        "the final model of each (ROC AUC of its validation runs and of the test map) and how often "
        "a validation label repeats when the robot is walked again from the pose "
        "(<a href='#repeatability'>repeatability</a> walks).</p>",
        _table(pd.DataFrame(rows)),
    ]
    compare = params.get("compare_map")
    files = by_name(inputs.get("robot_travmaps", []))
    if compare and compare in maps and len(files) == len(names):
        results = {}
        for name, f in files.items():
            with np.load(f) as data:
                results[name] = {k: data[k] for k in data.files}
        heights, resolution = maps[compare]
        figure = plots.robots_travmap_figure(heights, resolution, results, compare)
        out.append(_img(plots.figure_bytes(figure), f"traversability of {compare} per robot"))
    return out


def interpret_section(figures) -> list[str]:
    if not figures:
        return []
    return figures_section(
        figures,
        "Inside the estimator: feature space and Grad-CAM",
        "The 128-d features of the last convolutional layer, reduced to 2-D by a PCA fitted on a "
        "class-balanced training sample; the patches nearest the K-Means cluster centres drawn where "
        "they lie; and Grad-CAM maps (bright = the ground that raised the traversable logit) on the "
        "best, worst, false-positive and false-negative test predictions.",
    )


def robustness_section(figures, summary) -> list[str]:
    """The robustness rule's figures (``figures``) and accuracies (``summary``)."""
    if not figures:
        return []
    accuracy = ", ".join(f"{k.replace('_', ' ')} {100 * v:.0f} %" for k, v in read_json(summary)["accuracy"].items())
    return figures_section(
        figures,
        "Robustness against the simulator",
        "Crafted terrains (a wall at increasing distance, of increasing height, their grid, corridors "
        "of decreasing width, ramps) seen by the model as one patch and walked by the robot in pybullet "
        f"from the same pose (several runs, mean and spread). Accuracy of the model against the "
        f"simulator: {html.escape(accuracy)} (the thesis: 91 % on the grid, 40 % on corridors).",
    )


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
    maps = {Path(f).stem: load_heightmap(f) for f in inputs["maps"]}
    georeferences = {Path(f).stem: load_georeference(f) for f in inputs["maps"]}
    per_map = per_map_table(inputs["runs"], inputs["labels"], params.get("roles"))
    all_labels = pd.concat([read_parquet(f) for f in inputs["labels"]], ignore_index=True)
    repeats = repeat_summary(inputs.get("repeatability"), predictions, threshold)
    benchmarks = (_as_list(inputs.get("benchmarks", [])), _as_list(params.get("benchmark_rules", [])))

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
            _ceiling_sentence(repeats),
        ),
        *terrains_section(maps),
        *per_map_section(per_map, read_json(inputs["summary"]), all_labels, threshold),
        *dataset_section(inputs, all_labels, calibration["patch"], threshold),
        *threshold_section(inputs.get("threshold"), inputs.get("threshold_result"), threshold),
        *calibration_section(calibration, threshold),
        *robot_cards_section(inputs.get("cards", [])),
        *robots_comparison_section(inputs, params, maps),
        *training_section(trained, history, selection.get("members")),
        *selection_section(
            metric_files,
            _as_list(inputs.get("baselines", [])),
            prediction_files,
            best,
            threshold,
            checkpoint,
            params.get("budgets"),
        ),
        *metrics_section(metrics, predictions),
        *travmaps_section(inputs["travmaps"], maps, params.get("paths"), georeferences),
        *interpret_section(inputs.get("interpret")),
        *robustness_section(inputs.get("robustness"), inputs.get("robustness_summary")),
        *(repeatability_section(repeats) if repeats is not None else []),
        *throughput_section(*benchmarks, inputs["runs"], inputs["labels"], history),
        f"<p class='note'>Generated {_dt.datetime.now(_dt.UTC):%Y-%m-%d %H:%M} UTC.</p>",
        SELF_CHECK,
        "</body></html>",
    ]
    with atomic_path(output) as tmp, open(tmp, "w") as stream:
        stream.write("\n".join(parts))
