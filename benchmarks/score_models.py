"""Saved models scored on label tables, per map: how maps not in a model's run rank it.

Run in a workflow folder whose label tables point at their patches (``patch_file``):

    python benchmarks/score_models.py --tables results/krock/labels/ridges_ne-none-random.parquet \
        results/krock/labels/ridges_se-none-random.parquet --models /tmp/quality*/*.pt

Prints, per model, the ROC AUC on each map of the tables, their mean (what
``selection.criterion: validation_maps`` ranks by: ``traversability.selection``) and the ROC AUC
of all their patches pooled. It is how a finished comparison's models (``quality.py --out``)
are scored again on maps that joined the run later, without training them again.
"""

from __future__ import annotations

import argparse

import pandas as pd
import torch

from traversability.dataset import PatchStore
from traversability.inference import load_checkpoint, predict_table
from traversability.io import read_parquet
from traversability.metrics import finite_roc_auc, per_map_scores
from traversability.selection import selection_score


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--tables", nargs="+", required=True, help="label or split tables (parquet)")
    parser.add_argument("--models", nargs="+", required=True, help="checkpoints (.pt)")
    parser.add_argument("--threads", type=int, default=1)
    args = parser.parse_args()
    torch.set_num_threads(args.threads)
    table = pd.concat([read_parquet(path) for path in args.tables], ignore_index=True)
    maps = sorted(table["map"].unique())
    store = PatchStore()
    print("model", *maps, "mean", "pooled", sep="\t")
    for path in args.models:
        model, _ = load_checkpoint(path, device="cpu")
        scores = predict_table(model, table, store)
        val = {"roc_auc": finite_roc_auc(table["label"], scores), "maps": per_map_scores(table, scores)}
        per_map = [val["maps"][m]["roc_auc"] for m in maps]
        values = [*per_map, selection_score(val, maps), val["roc_auc"]]
        print(path, *("–" if v is None else f"{v:.3f}" for v in values), sep="\t", flush=True)


if __name__ == "__main__":
    main()
