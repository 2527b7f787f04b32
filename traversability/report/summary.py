"""The opening summary of the report."""

from __future__ import annotations

import html

import pandas as pd

from .html import _fmt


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
    roles: dict | None = None,
) -> list[str]:
    """The opening summary: runs, maps, patches and the selected model's scores (``roles``:
    {map: role}, to name the real terrains kept for validation)."""
    val, test = metrics.get("val", {}), metrics.get("test", {})
    kept = [
        f"{_fmt(scores, 'roc_auc')} on {html.escape(name)}"
        for name, scores in val.get("maps", {}).items()
        if (roles or {}).get(name) == "validation"
    ]
    kept = f" ({', '.join(kept)}: the terrains kept for validation only)" if kept else ""
    total_runs, failed = int(per_map["runs"].sum()), int(per_map["failed runs"].sum())
    return [
        "<div class='summary'><p><b>Summary.</b> "
        f"A Krock-like robot walked {total_runs} runs on {maps} terrains in pybullet "
        f"({failed} failed and were left out); {patches:,} patches of "
        f"{patch['size']}×{patch['size']} px were labelled traversable when the robot advanced more than "
        f"{threshold * 100:.0f} cm in {dt:g} s. "
        f"The selected {html.escape(metrics['model'].get('architecture', '?'))} estimator reaches "
        f"ROC AUC <b>{_fmt(val, 'roc_auc')}</b> on validation runs{kept} and <b>{_fmt(test, 'roc_auc')}</b> on the held-out "
        f"test terrain (accuracy {_fmt(val, 'accuracy')} / {_fmt(test, 'accuracy')}).{ceiling}</p></div>"
    ]
