"""Sections on the models: training, model selection and the best model's metrics."""

from __future__ import annotations

import html

import pandas as pd

from .. import plots
from ..io import read_parquet
from .html import SPLIT_NAMES, _img, _named, _table
from .tables import selection_tables


def regression_figure(metric_files, prediction_files, threshold: float):
    """Thesis Figure 5.1 for the regressor with the lowest validation MSE
    (:func:`plots.regression_figure`); None without a regressor or its predictions."""
    from ..selection import model_table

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
    selection: dict | None = None,
) -> list[str]:
    """Every model of the selection matrix and the baselines (thesis Tables 5.1, 5.3, 5.4 and
    Figure 5.1); ``checkpoint``: where the select rule copied the best model, as shown;
    ``budgets``: see :func:`budget_sentence`; ``selection``: the select rule's best.json (its
    criterion and ranking; absent: ranked by validation ROC AUC)."""
    tables = selection_tables(metric_files, baseline_files)
    selection = selection or {}
    criterion = html.escape(selection.get("criterion", "validation ROC AUC"))
    ranking = ""
    if selection.get("validation_maps"):
        scores = ", ".join(
            f"{html.escape(r['model'])} {r['selection_score']:.3f}"
            for r in selection.get("ranking", [])
            if r.get("selection_score") is not None and r["selection_score"] == r["selection_score"]
        )
        ranking = (
            f" Ranked by it: {scores}. The table's validation columns pool every validation patch; the maps "
            "kept for validation rank models as real terrain does, the generated maps' validation runs did not "
            "(README, Real terrain for selection)."
        )
    out = [
        "<h2>Model selection</h2>",
        "<p>The final model, its average over seeds and mirror (where configured) and every "
        "architecture of the selection matrix, trained with the same settings; the baselines "
        f"on the same splits. The classifier with the best <b>{criterion}</b> is kept as "
        f"<code>{html.escape(str(checkpoint))}</code>: <b>{html.escape(best)}</b>. (Thesis Table 5.1.)"
        f"{ranking}{budget_sentence(budgets)}</p>",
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
