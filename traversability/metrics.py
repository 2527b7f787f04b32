"""Classification metrics on probabilities (never on hard labels for the ROC AUC)."""

from __future__ import annotations

import numpy as np


def roc_auc_score(labels, scores) -> float:
    """scikit-learn's ROC AUC, imported when first needed: importing sklearn takes 1.3 s, which
    ``trav predict`` and ``trav export`` (which load this module through inference) never need."""
    from sklearn.metrics import roc_auc_score as score

    return score(labels, scores)


def classification_metrics(labels, probability, threshold: float = 0.5) -> dict:
    """Accuracy at ``threshold``, ROC AUC (NaN when one class is missing), counts."""
    labels = np.asarray(labels).astype(int)
    probability = np.asarray(probability, dtype=float)
    both = len(np.unique(labels)) == 2
    return {
        "samples": int(len(labels)),
        "traversable_share": float(labels.mean()) if len(labels) else float("nan"),
        "accuracy": float(((probability > threshold) == labels).mean()) if len(labels) else float("nan"),
        # roc_auc_score(y_true, y_score): the thesis's code swapped the two
        "roc_auc": float(roc_auc_score(labels, probability)) if both else float("nan"),
    }


def finite_roc_auc(labels, scores) -> float:
    """ROC AUC of ``scores`` against 0/1 ``labels`` over the pairs where both are finite (a
    pose without a score, a walk that failed); NaN when those hold one class only."""
    labels, scores = np.asarray(labels, dtype=float), np.asarray(scores, dtype=float)
    fine = np.isfinite(labels) & np.isfinite(scores)
    if len(np.unique(labels[fine])) < 2:
        return float("nan")
    return float(roc_auc_score(labels[fine], scores[fine]))


def per_map_scores(table, scores) -> dict[str, dict]:
    """{map: {"roc_auc" (None where the map has one label), "samples"}} of ``scores`` (one per
    row of ``table``, a DataFrame with ``map`` and ``label``, ranked against its ``label``): a split pools maps as unlike as generated
    recipes and real DEMs, and a user looks up the ones like theirs."""
    if "map" not in table:
        return {}
    scores = np.asarray(scores, dtype=float)
    out = {}
    for name, index in table.groupby("map", sort=True).indices.items():
        auc = finite_roc_auc(table["label"].to_numpy()[index], scores[index])
        out[str(name)] = {"roc_auc": auc if np.isfinite(auc) else None, "samples": int(len(index))}
    return out


def reliability(labels, probability, bins: int = 10) -> dict:
    """Reliability diagram data and the expected calibration error (ECE): per equal-width
    probability bin, the mean predicted probability, the observed traversable share and the
    count; ECE = sum over bins of count share x |observed - predicted|."""
    labels = np.asarray(labels, dtype=float)
    probability = np.asarray(probability, dtype=float)
    edges = np.linspace(0, 1, bins + 1)
    which = np.clip(np.digitize(probability, edges[1:-1]), 0, bins - 1)
    count = np.bincount(which, minlength=bins)
    predicted = np.bincount(which, probability, minlength=bins) / np.maximum(count, 1)
    observed = np.bincount(which, labels, minlength=bins) / np.maximum(count, 1)
    ece = float(np.sum(count / max(len(labels), 1) * np.abs(observed - predicted)))
    return {
        "edges": edges.tolist(),
        "predicted": predicted.tolist(),
        "observed": observed.tolist(),
        "count": count.tolist(),
        "ece": ece,
    }


def repeat_agreement(labels) -> float:
    """Share of pairs of repeats of one pose with the same label: ``labels`` is (poses,
    repeats) of 0/1, NaN for a repeat that did not finish. NaN when no pose has two."""
    same = pairs = 0
    for row in np.asarray(labels, dtype=float):
        done = row[np.isfinite(row)]
        n, ones = len(done), int(done.sum())
        pairs += n * (n - 1) // 2
        same += ones * (ones - 1) // 2 + (n - ones) * (n - ones - 1) // 2
    return same / pairs if pairs else float("nan")


def repeat_ceiling_auc(labels) -> float:
    """ROC AUC of predicting each repeat's label by the mean label of the same pose's other
    repeats (``labels`` as in :func:`repeat_agreement`): what a predictor that knows the
    terrain exactly reaches when the outcome itself varies from walk to walk. NaN when one
    class is missing."""
    targets, scores = [], []
    for row in np.asarray(labels, dtype=float):
        done = row[np.isfinite(row)]
        if len(done) < 2:
            continue
        targets.extend(done)
        scores.extend((done.sum() - done) / (len(done) - 1))
    return float(roc_auc_score(targets, scores)) if len(np.unique(targets)) == 2 else float("nan")


def repeat_ceiling_interval(labels, level: float = 0.95, resamples: int = 200, seed: int = 0) -> tuple[float, float]:
    """The ``level`` percentile interval of :func:`repeat_ceiling_auc` over ``resamples``
    bootstrap draws of the poses (rows of ``labels``, with replacement; seeded, so the same
    walks give the same interval). A ceiling from 30 poses of the real test map spans
    0.89-0.99 this way, from 150 poses 0.93-0.97 (issue 22): a map's score is at its ceiling
    when it is within this interval, not within a fixed margin of the point estimate."""
    labels = np.asarray(labels, dtype=float)
    if len(labels) < 2:
        return float("nan"), float("nan")
    rng = np.random.default_rng(seed)
    draws = np.array([repeat_ceiling_auc(labels[rng.integers(0, len(labels), len(labels))]) for _ in range(resamples)])
    draws = draws[np.isfinite(draws)]
    if len(draws) < resamples / 2:  # most draws hold one class: no interval to speak of
        return float("nan"), float("nan")
    tail = 100 * (1 - level) / 2
    return float(np.percentile(draws, tail)), float(np.percentile(draws, 100 - tail))


def regression_metrics(labels, advancement, predicted, threshold: float) -> dict:
    """MSE of the predicted advancement (m^2), and the classification scores of thresholding
    it at ``threshold`` metres (ROC AUC with the prediction as the score)."""
    advancement = np.asarray(advancement, dtype=float)
    predicted = np.asarray(predicted, dtype=float)
    scores = classification_metrics(labels, predicted, threshold)
    scores["mse"] = float(np.mean((predicted - advancement) ** 2)) if len(predicted) else float("nan")
    return scores
