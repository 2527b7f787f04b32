"""Model selection: the classifier with the best validation score becomes results/models/best.pt.

Selection uses validation only: the test and evaluation maps stay unseen by every choice. An
ensemble of the final models (rule ensemble) is a candidate like any classifier; it has no
weights to fit, so it sees no split at all before it is ranked.

The validation score (:func:`selection_score` from a metrics file, :func:`validation_score`
from a val table) is the ROC AUC of the whole val split, or, given the maps of role ``validation`` (real
terrain kept for selection), the mean of each one's ROC AUC: the generated maps' validation
runs do not rank models and data as real terrain does (issue 22: edge spawns scored +0.016 on
them and -0.018 on the real test map, and -0.018 on two other crops of the real DEM).
"""

from __future__ import annotations

import logging
import math
import shutil
from pathlib import Path

import pandas as pd

from .errors import InputError
from .io import atomic_path, read_json, write_json
from .metrics import finite_roc_auc, per_map_scores

log = logging.getLogger(__name__)


def selection_score(val_metrics: dict, validation_maps=()) -> float:
    """The score selection ranks by, from a model's metrics on the val split (``evaluate_splits``'
    ``val``: ``roc_auc`` and per map ``maps``): without ``validation_maps`` its ROC AUC, with
    them the mean of their ROC AUCs over those that have one (a map of a single label has none,
    for every model alike: it cannot rank them); NaN when none has. A named map missing from
    the metrics is an InputError."""
    if not validation_maps:
        return float(val_metrics.get("roc_auc", math.nan))
    per_map = val_metrics.get("maps", {})
    missing = [m for m in validation_maps if m not in per_map]
    if missing:
        raise InputError(f"validation maps {', '.join(missing)}: not among the val split's maps")
    scores = [per_map[m]["roc_auc"] for m in validation_maps]
    scores = [s for s in scores if s is not None and s == s]
    return float(sum(scores) / len(scores)) if scores else math.nan


def validation_score(val, scores, validation_maps=()) -> float:
    """:func:`selection_score` of ``scores`` (one per row of the val table ``val``, with map and
    label), as benchmarks/score_models.py scores saved models on maps of a later run."""
    return selection_score(
        {"roc_auc": finite_roc_auc(val["label"], scores), "maps": per_map_scores(val, scores)}, validation_maps
    )


def model_table(metric_files, validation_maps=()) -> pd.DataFrame:
    """One row per trained model: architecture, task, seed, parameters, scores per split and
    its ``selection_score`` (:func:`selection_score` with ``validation_maps``)."""
    rows = []
    for f in metric_files:
        metrics = read_json(f)
        name = Path(f).name.removesuffix(".json")
        arch, task, seed = name.rsplit("-", 2)
        stage = Path(f).parent.name
        row = {
            "model": f"{stage}/{name}",
            "stage": stage,
            "architecture": arch,
            "task": task,
            "seed": int(seed),
            "parameters": metrics["model"].get("parameters"),
            "epoch": metrics["model"].get("epoch"),
        }
        for split in ("val", "test", "evaluation"):
            for key in ("accuracy", "roc_auc", "mse"):
                row[f"{split}_{key}"] = metrics.get(split, {}).get(key, math.nan)
        try:
            row["selection_score"] = selection_score(metrics.get("val", {}), validation_maps)
        except InputError as error:
            raise InputError(f"{f}: {error}") from None
        rows.append(row)
    return pd.DataFrame(rows)


def select_best(metric_files, model_files, model_out, selection_out, validation_maps=()) -> dict:
    """Copy the model of the best :func:`selection_score` (ties: the first name) to ``model_out``
    and write the ranking to ``selection_out``."""
    validation_maps = sorted(validation_maps)
    table = model_table(metric_files, validation_maps)
    criterion = f"mean ROC AUC of the validation maps ({', '.join(validation_maps)})"
    if validation_maps and len(table) and table["selection_score"].isna().all():
        # every map holds one label for this robot (a wheeled robot may cross all of a crop):
        # they rank nothing, and the whole val split ranks the candidates instead
        log.warning(
            "validation maps %s hold one label only: the candidates are ranked by the whole val split",
            ", ".join(validation_maps),
        )
        table["selection_score"] = table["val_roc_auc"]
        criterion = f"validation ROC AUC (the validation maps {', '.join(validation_maps)} hold one label only)"
        validation_maps = []
    elif not validation_maps:
        criterion = "validation ROC AUC"
    ranked = table.assign(_auc=table["selection_score"].fillna(-1)).sort_values(
        ["_auc", "model"], ascending=[False, True]
    )
    best = ranked.iloc[0]
    source = next(f for f in model_files if Path(f).as_posix().endswith(f"{best['model']}.pt"))
    members = next(
        read_json(f)["model"].get("members")
        for f in metric_files
        if Path(f).as_posix().endswith(f"{best['model']}.json")
    )
    with atomic_path(model_out) as tmp:
        shutil.copyfile(source, tmp)
    result = {
        "best": best["model"],
        "source": str(source),
        "criterion": criterion,
        "validation_maps": validation_maps,
        "score": float(best["selection_score"]),
        "val_roc_auc": float(best["val_roc_auc"]),
        "ranking": ranked.drop(columns="_auc")[["model", "selection_score", "val_roc_auc"]].to_dict("records"),
    }
    if members:  # an ensemble: the models it averages
        result["members"] = [m["model"] for m in members]
    write_json(result, selection_out)
    return result
