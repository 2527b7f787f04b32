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


def _ceiling_counts(labels) -> tuple[np.ndarray, np.ndarray]:
    """Per pose (row of ``labels``, as in :func:`repeat_agreement`), the count of its
    traversable and of its blocked repeats at each leave-one-out score (the columns: the
    distinct scores, ascending), for :func:`repeat_ceiling_auc`. A pose of n finished repeats,
    k of them traversable, gives each traversable repeat the score (k - 1) / (n - 1) and each
    blocked one k / (n - 1); a pose with fewer than two gives none."""
    labels = np.asarray(labels, dtype=float)
    labels = labels.reshape(len(labels), -1) if labels.size else np.zeros((0, 1))
    done = np.isfinite(labels)
    n = done.sum(axis=1)
    ones = np.where(done, labels, 0.0).sum(axis=1)
    used = n >= 2
    scale = np.maximum(n - 1, 1)
    positive_score, negative_score = (ones - 1) / scale, ones / scale
    values = np.unique(np.concatenate([positive_score[used & (ones > 0)], negative_score[used & (ones < n)]]))
    positives = np.zeros((len(labels), len(values)))
    negatives = np.zeros((len(labels), len(values)))
    rows = np.flatnonzero(used)
    positives[rows, np.searchsorted(values, positive_score[rows]).clip(0, max(len(values) - 1, 0))] = ones[rows]
    negatives[rows, np.searchsorted(values, negative_score[rows]).clip(0, max(len(values) - 1, 0))] = (n - ones)[rows]
    return positives, negatives


def _auc_of_counts(positives: np.ndarray, negatives: np.ndarray) -> np.ndarray:
    """ROC AUC (ties counting one half) of each row's counts of positives and negatives per
    ascending score: the probability that a positive outscores a negative. NaN for a row
    with one class only."""
    below = np.cumsum(negatives, axis=-1) - negatives  # negatives scored lower than each column
    pairs = positives.sum(axis=-1) * negatives.sum(axis=-1)
    wins = (positives * (below + 0.5 * negatives)).sum(axis=-1)
    with np.errstate(invalid="ignore", divide="ignore"):
        return np.where(pairs > 0, wins / np.where(pairs > 0, pairs, 1), np.nan)


def repeat_ceiling_auc(labels) -> float:
    """ROC AUC of predicting each repeat's label by the mean label of the same pose's other
    repeats (``labels`` as in :func:`repeat_agreement`): what a predictor that knows the
    terrain exactly reaches when the outcome itself varies from walk to walk. NaN when one
    class is missing. Computed from the counts of each class per score (the scores take a
    few values), equal to scikit-learn's ``roc_auc_score`` of the repeats to rounding."""
    positives, negatives = _ceiling_counts(labels)
    return float(_auc_of_counts(positives.sum(axis=0), negatives.sum(axis=0)))


def repeat_ceiling_interval(labels, level: float = 0.95, resamples: int = 200, seed: int = 0) -> tuple[float, float]:
    """The ``level`` percentile interval of :func:`repeat_ceiling_auc` over ``resamples``
    bootstrap draws of the poses (rows of ``labels``, with replacement; seeded, so the same
    walks give the same interval). A ceiling from 30 poses of the real test map spans
    0.89-0.99 this way, from 150 poses 0.93-0.97 (issue 22): a map's score is at its ceiling
    when it is within this interval, not within a fixed margin of the point estimate.

    A draw is the poses' counts per score weighted by how often it drew each pose, so that
    all draws are one matrix product: scikit-learn's ``roc_auc_score`` checks its input on
    every call, and 200 draws of each of a report's 29 maps and groups cost 16 s with it."""
    labels = np.asarray(labels, dtype=float)
    if len(labels) < 2:
        return float("nan"), float("nan")
    weights = _draw_weights(len(labels), resamples, seed)
    positives, negatives = _ceiling_counts(labels)
    return _percentile_interval(_auc_of_counts(weights @ positives, weights @ negatives), resamples, level)


def _draw_weights(count: int, resamples: int, seed: int) -> np.ndarray:
    """(resamples, count): how often each of ``count`` items is drawn, with replacement, in
    each of ``resamples`` bootstrap draws of ``count`` items (seeded)."""
    rng = np.random.default_rng(seed)
    return np.stack([np.bincount(rng.integers(0, count, count), minlength=count) for _ in range(resamples)]).astype(
        float
    )


def _percentile_interval(draws: np.ndarray, resamples: int, level: float) -> tuple[float, float]:
    """The ``level`` percentile interval of the finite ``draws``; (NaN, NaN) where most of the
    ``resamples`` draws hold one class (NaN): no interval to speak of."""
    draws = draws[np.isfinite(draws)]
    if len(draws) < resamples / 2:
        return float("nan"), float("nan")
    tail = 100 * (1 - level) / 2
    return float(np.percentile(draws, tail)), float(np.percentile(draws, 100 - tail))


def grouped_roc_auc_interval(
    labels, scores, groups, level: float = 0.95, resamples: int = 200, seed: int = 0
) -> tuple[float, float]:
    """The ``level`` percentile interval of the ROC AUC of ``scores`` against the 0/1
    ``labels`` over ``resamples`` bootstrap draws of the ``groups`` (one key per sample, e.g.
    its run), with replacement; seeded, so the same inputs give the same interval. The poses
    of one run lie centimetres apart and share its fate, so a held-out map's sample is its
    runs, not its patches: the real test map's 9,920 patches are 34 runs, and a model's 0.926
    on them spans 0.874-0.960 this way (issue 22). (NaN, NaN) with fewer than two groups, or
    where most draws hold one class. Samples with a NaN score or label are left out; a label
    other than 0 or 1 is an error.

    A draw weights each group's counts of positives and negatives per distinct score by how
    often it drew the group, so that a batch of draws is one sparse matrix product (the
    counts have one entry per sample), as :func:`repeat_ceiling_interval` does, rather than
    a scikit-learn call each; the draws go in batches so that memory stays a few batches'
    worth of distinct scores whatever the map's size."""
    import pandas as pd
    from scipy import sparse

    labels, scores = np.asarray(labels, dtype=float), np.asarray(scores, dtype=float)
    keep = np.isfinite(labels) & np.isfinite(scores)
    labels, scores = labels[keep], scores[keep]
    if not np.isin(labels, (0.0, 1.0)).all():
        raise ValueError("grouped_roc_auc_interval: labels must be 0 or 1")
    group, names = pd.factorize(pd.Series(np.asarray(groups, dtype=object)[keep]))
    if len(names) < 2:
        return float("nan"), float("nan")
    values, column = np.unique(scores, return_inverse=True)
    shape = (len(names), len(values))
    positives = sparse.csr_matrix((labels, (group, column)), shape=shape)
    negatives = sparse.csr_matrix((1.0 - labels, (group, column)), shape=shape)
    weights = _draw_weights(len(names), resamples, seed)
    batch = max(1, 2_000_000 // max(len(values), 1))
    draws = np.concatenate(
        [
            _auc_of_counts(np.asarray((positives.T @ w.T).T), np.asarray((negatives.T @ w.T).T))
            for w in (weights[k : k + batch] for k in range(0, resamples, batch))
        ]
    )
    return _percentile_interval(draws, resamples, level)


def regression_metrics(labels, advancement, predicted, threshold: float) -> dict:
    """MSE of the predicted advancement (m^2), and the classification scores of thresholding
    it at ``threshold`` metres (ROC AUC with the prediction as the score)."""
    advancement = np.asarray(advancement, dtype=float)
    predicted = np.asarray(predicted, dtype=float)
    scores = classification_metrics(labels, predicted, threshold)
    scores["mse"] = float(np.mean((predicted - advancement) ** 2)) if len(predicted) else float("nan")
    return scores
