"""Model selection: the classifier with the best validation ROC AUC becomes results/models/best.pt.

Selection uses validation only: the test and evaluation maps stay unseen by every choice. An
ensemble of the final models (rule ensemble) is a candidate like any classifier; it has no
weights to fit, so it sees no split at all before it is ranked.
"""

from __future__ import annotations

import math
import shutil
from pathlib import Path

import pandas as pd

from .io import atomic_path, read_json, write_json


def model_table(metric_files) -> pd.DataFrame:
    """One row per trained model: architecture, task, seed, parameters and scores per split."""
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
        rows.append(row)
    return pd.DataFrame(rows)


def select_best(metric_files, model_files, model_out, selection_out) -> dict:
    table = model_table(metric_files)
    ranked = table.assign(_auc=table["val_roc_auc"].fillna(-1)).sort_values(["_auc", "model"], ascending=[False, True])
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
        "criterion": "validation ROC AUC",
        "val_roc_auc": float(best["val_roc_auc"]),
        "ranking": ranked.drop(columns="_auc")[["model", "val_roc_auc"]].to_dict("records"),
    }
    if members:  # an ensemble: the models it averages
        result["members"] = [m["model"] for m in members]
    write_json(result, selection_out)
    return result
