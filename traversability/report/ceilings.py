"""How repeatable the labels are (the repeatability walks) and every map's score against its ceiling."""

from __future__ import annotations

import html

import numpy as np
import pandas as pd

from ..metrics import finite_roc_auc, grouped_roc_auc_interval
from .html import SPLIT_NAMES, START_NAMES, _percent, _table
from .tables import interval, repeatability_table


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


STARTS = ("under_way", "fresh")  # the order of the ceiling columns
# without the ceiling's interval (a summary from before it), a gap up to this is taken as
# within what a few walks per pose can tell apart
AT_THE_CEILING = 0.02
# a ceiling from fewer walked poses is too coarse to call a map limited by either (the default
# run walks 6 poses per train map among its validation runs: ceilings from 0.46 to 1.0)
MIN_POSES = 20
# a map's ROC AUC over fewer runs gets no interval: a bootstrap of a handful of runs is no
# measure of its spread (a train map of 3 runs spans 0.67-0.84 with its score at the top end)
MIN_RUNS = 10


def limited_by(
    ceiling: float, model: float, poses: int = MIN_POSES, low: float | None = None, model_high: float | None = None
) -> str:
    """Which of the labels (the simulator's repeatability) and the model holds a map's score
    back, from a ceiling measured on ``poses`` walked poses (fewer than ``MIN_POSES``: too few)
    with ``low`` the lower end of its 95 % interval (None: within ``AT_THE_CEILING`` of it).
    ``model_high``: the upper end of the model's own 95 % interval over the map's runs (none
    from fewer than ``MIN_RUNS``); where it reaches the ceiling's interval (or, without one,
    comes within ``AT_THE_CEILING`` of the ceiling), the map's runs are too few to tell the
    model from its ceiling, and the verdict says so before its first colon, where the
    summary's sentence cuts it."""
    if not (ceiling == ceiling and model == model):
        return "–"
    if poses < MIN_POSES:
        return f"too few walked poses to tell ({poses})"
    if low is not None and low == low:
        if model >= low:
            return "the simulator: the model is within the ceiling's 95 % interval"
    elif ceiling - model <= AT_THE_CEILING:
        return "the simulator: the model is at the ceiling"
    reach = low if low is not None and low == low else ceiling - AT_THE_CEILING
    untold = model_high is not None and model_high == model_high and model_high >= reach
    if ceiling < 0.9:
        if untold:
            return (
                "both, within what the map's runs can tell: low ceiling, and the model below it, "
                "its interval over the runs reaching the ceiling's"
            )
        return "both: low ceiling, and the model below it"
    if untold:
        return "the model, within what the map's runs can tell: its interval over them reaches the ceiling's"
    return "the model"


def run_keys(group: pd.DataFrame) -> np.ndarray | None:
    """One key per patch of ``group`` naming its run (spawn and run), the unit that
    :func:`~traversability.metrics.grouped_roc_auc_interval` resamples; None without a
    ``run`` column."""
    if "run" not in group:
        return None
    spawn = group["spawn"].astype(str) if "spawn" in group else ""
    return (spawn + "/" + group["run"].astype(str)).to_numpy()


def ceilings_table(predictions: pd.DataFrame | None, summary: dict | None) -> pd.DataFrame:
    """Per held-out map (validation, test, evaluation; and texture): the best model's ROC AUC
    on every patch of it (``predictions``) beside the map's repeatability ceiling
    (``summary``: :func:`~traversability.report.tables.repeat_summary`'s ``maps`` records, per
    start: walked poses, walks' agreement, ceiling ROC AUC, and under way the exact-state ROC
    AUC), the gap from the model to the ceiling (under way where walked, else fresh) and which
    of the two holds the map back; beside the model's ROC AUC its bootstrap 95 % interval
    over the map's runs, whose poses are not independent samples (:func:`run_keys`)."""
    if predictions is None or not len(predictions):
        return pd.DataFrame()
    walked = {(r.get("start", "fresh"), r["split"], r["map"], r["texture"]): r for r in (summary or {}).get("maps", [])}
    starts = [s for s in STARTS if any(key[0] == s for key in walked)]
    rows = []
    order = {"val": 0, "test": 1, "evaluation": 2}
    groups = predictions.groupby(["split", "map", "texture"], sort=False)
    for (split, name, texture), group in sorted(groups, key=lambda item: (order.get(item[0][0], 3), item[0][1:])):
        model = finite_roc_auc(group["label"], group["probability"])
        runs = run_keys(group)
        n_runs = len(np.unique(runs)) if runs is not None else 0
        spread = (
            grouped_roc_auc_interval(group["label"], group["probability"], runs)
            if n_runs >= MIN_RUNS
            else (float("nan"), float("nan"))
        )
        row = {
            "set": SPLIT_NAMES.get(split, split),
            "map": name,
            "texture": texture,
            "patches": len(group),
            "runs": n_runs,
            "model ROC AUC": model,
            "model, 95 % interval over runs": interval(*spread),
        }
        ceiling, poses, low = float("nan"), 0, None
        for start in starts:
            r = walked.get((start, split, name, texture), {})
            label = START_NAMES.get(start, start)
            row[f"walked poses ({label})"] = r.get("poses", 0)
            row[f"walks agree (%, {label})"] = _percent(r.get("agreement", float("nan")))
            row[f"ceiling ROC AUC ({label})"] = r.get("ceiling_auc", float("nan"))
            row[f"ceiling, 95 % interval ({label})"] = interval(r.get("ceiling_auc_low"), r.get("ceiling_auc_high"))
            if start == "under_way":
                row["exact-state ROC AUC (under way)"] = r.get("label_auc", float("nan"))
            if ceiling != ceiling:
                ceiling, poses, low = r.get("ceiling_auc", float("nan")), r.get("poses", 0), r.get("ceiling_auc_low")
        row["gap to the ceiling"] = ceiling - model
        row["limited by"] = limited_by(ceiling, model, poses, low, spread[1])
        rows.append(row)
    return pd.DataFrame(rows)


def ceilings_section(table: pd.DataFrame) -> list[str]:
    """Every held-out map's score against its ceiling (``table``: :func:`ceilings_table`)."""
    if not len(table):
        return []
    return [
        "<h3 id='ceilings'>Every held-out map against its ceiling</h3>",
        "<p>The best model's ROC AUC on every patch of each held-out map beside the ceiling that the "
        "simulator's own spread puts on it (<a href='#repeatability'>repeatability</a> walks from a few of the "
        "map's poses: the ROC AUC of predicting one walk's label by the other walks' mean). The <b>gap</b> is "
        "the ceiling (of the walks under way where there are some, else fresh) less the model's score: a map "
        "within the ceiling's 95 % interval (a bootstrap over the walked poses) is limited by the simulator, "
        "one below it by the model (see <a href='#errors'>where the estimator is wrong</a>). A ceiling from few "
        "poses is coarse, and its interval says how coarse: it narrows as the square root of the walked "
        f"poses (repeatability.held_out_poses); with fewer than {MIN_POSES} the table does not tell. The model's "
        "own score is coarse too: a map's patches come from a few dozen runs, each a stretch of poses that share "
        "its fate, so its <b>interval over runs</b> (a bootstrap of the map's runs) is far wider than the patch "
        "count suggests, and where it reaches the ceiling's, the map cannot tell the model from its ceiling: "
        f"more runs of the map (its <code>runs</code>) would. A map of fewer than {MIN_RUNS} runs gets no "
        "interval.</p>",
        _table(table, "{:.3f}"),
    ]


def gap_sentence(table: pd.DataFrame) -> str:
    """The summary's sentence on the test maps against their ceilings (:func:`ceilings_table`'s
    rows of the real test set that have a ceiling); "" without any."""
    rows = table[(table["set"] == SPLIT_NAMES["test"]) & table["gap to the ceiling"].notna()] if len(table) else table
    if not len(rows):
        return ""

    def spread(row) -> str:
        """The interval of the ceiling the gap is to: the first start with a ceiling, as
        :func:`ceilings_table` takes it."""
        for start in STARTS:
            label = START_NAMES.get(start, start)
            ceiling = row.get(f"ceiling ROC AUC ({label})", float("nan"))
            if ceiling == ceiling:
                text = row.get(f"ceiling, 95 % interval ({label})", "–")
                return f" (95 % interval {text})" if isinstance(text, str) and text != "–" else ""
        return ""

    def model_spread(row) -> str:
        text = row.get("model, 95 % interval over runs", "–")
        return f" (over its runs {text})" if isinstance(text, str) and text != "–" else ""

    parts = [
        f"{html.escape(r['map'])}{'' if r['texture'] == 'none' else ' (' + html.escape(r['texture']) + ')'}: "
        f"ROC AUC {r['model ROC AUC']:.2f}{model_spread(r)} against a ceiling of "
        f"{r['model ROC AUC'] + r['gap to the ceiling']:.2f}"
        f"{spread(r)}, limited by {r['limited by'].split(':')[0].removeprefix('the ')}"
        for _, r in rows.iterrows()
    ]
    return (
        " On the test terrain, each map against what its labels allow — "
        + "; ".join(parts)
        + " (see <a href='#ceilings'>every held-out map against its ceiling</a> and "
        "<a href='#errors'>where the estimator is wrong</a>)."
    )
