"""Where the estimator is wrong: the error analysis (rule error_analysis) of each analysed map."""

from __future__ import annotations

import html

import pandas as pd

from ..io import read_json
from .html import SPLIT_NAMES, _figure_img, _percent, _table

_DESCRIPTOR_NAMES = {
    "slope_deg": "slope (°)",
    "roughness_m": "roughness (cm)",
    "step_m": "largest step (cm)",
    "heading_deg": "heading against uphill (°)",
}
_IN_CM = {"roughness_m", "step_m"}


def _value(descriptor: str, value) -> str:
    if value is None or value != value:
        return "–"
    return f"{100 * value:.1f}" if descriptor in _IN_CM else f"{value:.0f}"


def concentration_table(records: list[dict]) -> pd.DataFrame:
    """Per descriptor: how the misclassified patches differ from the correct ones."""
    return pd.DataFrame(
        [
            {
                "descriptor": _DESCRIPTOR_NAMES.get(r["descriptor"], r["descriptor"]),
                "errors told by it, ROC AUC": r["error_auc"] if r["error_auc"] is not None else float("nan"),
                "median, correct": _value(r["descriptor"], r["median_correct"]),
                "median, misclassified": _value(r["descriptor"], r["median_wrong"]),
                "median, false positives": _value(r["descriptor"], r.get("median_false_positive")),
                "median, false negatives": _value(r["descriptor"], r.get("median_false_negative")),
                "worst bin": r["worst_bin"] or "–",
                "its error rate (%)": _percent(r["worst_bin_error_rate"]),
                "its patches": r["worst_bin_patches"],
            }
            for r in records
        ]
    )


def bins_table(records: list[dict]) -> pd.DataFrame:
    return pd.DataFrame(
        [
            {
                "descriptor": _DESCRIPTOR_NAMES.get(r["descriptor"], r["descriptor"]),
                "bin": r["bin"],
                "patches": r["patches"],
                "traversable (%)": _percent(r["traversable"]),
                "misclassified (%)": _percent(r["error_rate"]),
                "false positives (%)": _percent(r["false_positive"]),
                "false negatives (%)": _percent(r["false_negative"]),
                "share of the map's errors (%)": _percent(r["share_of_errors"]),
                "ROC AUC": r["roc_auc"] if r["roc_auc"] is not None else float("nan"),
                **(
                    {
                        "training patches in the bin (%)": _percent(r.get("train_share")),
                        "training traversable (%)": _percent(r.get("train_traversable")),
                    }
                    if "train_share" in r
                    else {}
                ),
            }
            for r in records
        ]
    )


_HEADING_SIDES = {"0–60 °": "uphill", "60–120 °": "across", "120–180 °": "downhill"}


def cross_table(records: list[dict]) -> pd.DataFrame:
    """The slope by heading cells of one map (:func:`traversability.error_analysis.cross_table`)
    as a grid: a row per slope bin, a column per heading bin, each cell the map's traversable
    share, the training's beside it where known, the share misclassified and the patches."""
    if not records:
        return pd.DataFrame()
    cells = {}
    for r in records:
        text = f"{_percent(r['traversable'])} %"
        if r.get("train_traversable") is not None:
            text += f" (training {_percent(r['train_traversable'])} %)"
        if r.get("error_rate") is not None:
            text += f", {_percent(r['error_rate'])} % wrong"
        cells[(r["slope_bin"], r["heading_bin"])] = f"{text}; {r['patches']:,} patches"
    slopes = list(dict.fromkeys(r["slope_bin"] for r in records))
    headings = list(dict.fromkeys(r["heading_bin"] for r in records))
    order = list(_HEADING_SIDES)
    headings.sort(key=lambda h: order.index(h) if h in order else len(order))
    return pd.DataFrame(
        {
            f"heading {h} ({_HEADING_SIDES[h]})" if h in _HEADING_SIDES else f"heading {h}": [
                cells.get((slope, h), "–") for slope in slopes
            ]
            for h in headings
        },
        index=pd.Index([f"slope {slope}" for slope in slopes], name="patch plane"),
    ).reset_index()


def walks_table(records: list[dict]) -> pd.DataFrame:
    return pd.DataFrame(
        [
            {
                "walks": r["start"].replace("_", " "),
                "poses": r["group"],
                "count": r["poses"],
                "dataset label traversable (%)": _percent(r["traversable"]),
                "model's mean probability": r["mean_probability"],
                "model wrong, against the dataset label (%)": _percent(r["model_wrong"]),
                "model wrong, against the walks (%)": _percent(r["model_wrong_against_walks"]),
                "dataset label against the walks (%)": _percent(r["label_against_walks"]),
            }
            for r in records
        ]
    )


def lead_sentence(entry: dict) -> str:
    """What a reader should take from one map's analysis: its scores and the descriptor along
    which its errors gather most."""
    text = (
        f"{entry['patches']:,} patches, {_percent(entry['traversable'])} % traversable; at probability "
        f"0.5 the model misclassifies {_percent(entry['error_rate'])} % of them "
        f"({_percent(entry['false_positive'])} % false positives, {_percent(entry['false_negative'])} % false "
        f"negatives)"
    )
    if entry.get("roc_auc") is not None:
        text += f", ROC AUC {entry['roc_auc']:.3f}"
    told = [c for c in entry["concentration"] if c["error_auc"] is not None]
    if told:
        top = max(told, key=lambda c: abs(c["error_auc"] - 0.5))
        side = "high" if top["error_auc"] > 0.5 else "low"
        text += (
            f". The errors gather most along <b>{html.escape(_DESCRIPTOR_NAMES[top['descriptor']])}</b>, at "
            f"{side} values (ROC AUC {top['error_auc']:.2f} at telling misclassified from correct patches; "
            f"median {_value(top['descriptor'], top['median_wrong'])} against "
            f"{_value(top['descriptor'], top['median_correct'])})"
        )
        if top["worst_bin"]:
            text += (
                f"; the worst bin, {html.escape(top['worst_bin'])}, is {_percent(top['worst_bin_error_rate'])} % wrong"
            )
    text += "."
    gap = entry.get("disagreement")
    if gap:
        name = _DESCRIPTOR_NAMES.get(gap["descriptor"], gap["descriptor"]).split(" (")[0]  # the bin has the unit
        text += (
            f" The robot fares here most unlike the training data say at <b>{html.escape(name)} "
            f"{html.escape(gap['bin'])}</b>: {_percent(gap['traversable'])} % traversable on "
            f"{gap['patches']:,} patches against {_percent(gap['train_traversable'])} % in training "
            f"({_percent(gap['train_share'])} % of its patches), and the model misclassifies "
            f"{_percent(gap['error_rate'])} % there."
        )
    return text


def errors_section(summary_path, figures_path) -> list[str]:
    """The error analysis's summary (``summary_path``) and figures (``figures_path``) per
    analysed map; nothing without them."""
    if not summary_path:
        return []
    summary = read_json(summary_path)
    figures = read_json(figures_path) if figures_path else []
    region = "the whole patch" if summary.get("region", "patch") == "patch" else "the ground ahead of the pose sensor"
    out = [
        "<h2 id='errors'>Where the estimator is wrong</h2>",
        "<p>Every patch of each test map and of each held-out map of real terrain (a file or a DEM) "
        f"is described by its ground, over {region}: the <b>slope</b> of the least-squares plane through its "
        "heights, the <b>roughness</b> (RMS residual from that plane), the <b>largest step</b> along the heading "
        "(height difference across 2 px, about one foot) and the <b>heading against the uphill direction</b> of "
        "the plane (0° straight uphill, 180° straight downhill; none for patches flatter than 1°). The best "
        "model's errors at probability 0.5 are binned by each; <b>errors told by it</b> is the ROC AUC of the "
        "descriptor at telling the misclassified patches from the correct ones (0.5: the errors do not gather "
        "along it). Where the repeatability walks visited the map, the model is held against them: on poses "
        "whose walks agree the label is not noise, so a model wrong there is the model's error; a dataset label "
        "that differs from agreeing walks is label noise. Beside each bin stand a random sample of the training "
        "patches' share in it and their traversable share: a bin the training hardly holds is terrain the model "
        "has not seen, one whose traversable share differs is ground alike by the descriptor on which the robot "
        "fares otherwise than on the training maps.</p>",
    ]
    if not summary["maps"]:
        out.append("<p>No map to analyse: the config has no test map and no held-out map of real terrain.</p>")
    for entry in summary["maps"]:
        name = entry["map"]
        split = SPLIT_NAMES.get(entry["split"], entry["split"])
        out.append(f"<h3>{html.escape(name)} ({html.escape(split)}, kind {html.escape(entry['kind'])})</h3>")
        out.append(f"<p>{lead_sentence(entry)}</p>")
        out.append(_table(concentration_table(entry["concentration"]), "{:.2f}"))
        for item in figures:
            if item["title"].startswith(f"{name}: "):
                out.append(_figure_img(item))
        out.append(
            "<details><summary>Errors per bin of each descriptor</summary>"
            + _table(bins_table(entry["bins"]), "{:.3f}")
            + "</details>"
        )
        if entry.get("cross"):
            out.append(
                "<p>Slope and heading together: per cell of the patch plane's slope and the heading against its "
                "uphill direction, the share of this map's patches that is traversable, the training sample's in the "
                "same cell, the share the model misclassifies and the map's patches there (patches flatter than 1° "
                "have no heading and are left out). A cell whose share differs from the training's is ground "
                "where the robot fares otherwise than on the training maps.</p>"
            )
            out.append(_table(cross_table(entry["cross"]), "{}"))
        if entry["walks"]:
            out.append(
                "<p>The model against the repeatability walks from poses of this map: per group of poses, how "
                "often the model is wrong against the dataset's label and against the walks' common label, and how "
                "often the dataset's label itself differs from it.</p>"
            )
            out.append(_table(walks_table(entry["walks"]), "{:.2f}"))
    return out
