"""Interpreting the estimator (chapter 6 of the thesis): its feature space and Grad-CAM.

Feature space: the 128-d pooled features (``model.embed``) of a class-balanced sample of
patches, projected to 2-D by a PCA fitted on the training sample (Figures 6.2-6.5), and
K-Means (k = 50) on the training features, whose clusters are shown by the patch nearest
each centre, drawn at its PCA coordinates (Figures 6.6-6.7).

Grad-CAM (Selvaraju et al. 2017) on the last convolutional maps (``model.features``): each
map channel is weighted by the mean gradient of the class logit over it; the ReLU of the
weighted sum, upsampled to the patch, marks the ground that raised the logit. Shown on 3-D
renders of the best, worst, false-positive and false-negative test predictions (6.9-6.12).

Patches are (N, size, size) float32 heights in metres relative to the pose sensor, the
robot's heading towards +column, row 0 its left (see :mod:`traversability.patches`).
The figures are drawn by :mod:`traversability.plots.interpret`; this module computes what
they show and :func:`interpretation_figures`, the interpret rule's entry point, puts them
together.
"""

from __future__ import annotations

from collections import OrderedDict
from dataclasses import dataclass

import numpy as np
import pandas as pd
import torch
import torch.nn.functional as F
from sklearn.cluster import KMeans
from sklearn.decomposition import PCA

from .inference import as_batch, embed_table, eval_mode, interpretable, model_device, predict_table
from .plots.interpret import exemplar_figure, feature_density, feature_scatter, grad_cam_figure

# the patch rows that identify a row of a split table (patch_index counts within one
# (map, texture, spawn) patch file)
ROW_KEY = ["map", "texture", "spawn", "patch_index"]


# ---------------------------------------------------------------------------------------
# feature space (the features themselves: traversability.inference.embed_features)


@dataclass
class FeatureSpace:
    """PCA projection and K-Means exemplars of a train and a test sample of features.

    ``train_xy`` (N, 2) and ``test_xy`` (M, 2): coordinates on the first two principal
    components of the train features (unitless, like the features); ``explained_variance_ratio``
    (2,): the share of the train features' variance each component holds, decreasing;
    ``train_clusters`` (N,) / ``test_clusters`` (M,): the K-Means cluster of each patch;
    ``train_exemplars`` (k,): per cluster, the index (into the train sample) of the member
    nearest its centre in feature space; ``test_exemplars``: the same for the test sample,
    for the clusters that hold test patches (so possibly fewer than k), with
    ``test_exemplar_clusters`` naming their clusters. Indices are unique.
    """

    train_xy: np.ndarray
    test_xy: np.ndarray
    explained_variance_ratio: np.ndarray
    train_labels: np.ndarray
    test_labels: np.ndarray
    train_clusters: np.ndarray
    test_clusters: np.ndarray
    train_exemplars: np.ndarray
    test_exemplars: np.ndarray
    test_exemplar_clusters: np.ndarray
    pca: PCA
    kmeans: KMeans


def _nearest_members(features: np.ndarray, clusters: np.ndarray, centres: np.ndarray):
    """(cluster ids, index of the member nearest each centre) for the non-empty clusters.
    Picking among members (clusters are disjoint) makes the indices unique."""
    ids, picks = [], []
    for c, centre in enumerate(centres):
        members = np.flatnonzero(clusters == c)
        if len(members) == 0:
            continue
        distance = np.sum((features[members] - centre) ** 2, axis=1)
        ids.append(c)
        picks.append(members[np.argmin(distance)])
    return np.asarray(ids, dtype=np.int64), np.asarray(picks, dtype=np.int64)


def feature_space(train_features, train_labels, test_features, test_labels, k: int = 50, seed: int = 0) -> FeatureSpace:
    """Fit a 2-D PCA and K-Means with ``k`` clusters (fewer when the train sample is smaller)
    on the train features (N, D), and project / assign the test features (M, D) with them:
    the test set is seen through the train set's axes and clusters, as in the thesis."""
    train_features = np.asarray(train_features, dtype=np.float64)
    test_features = np.asarray(test_features, dtype=np.float64).reshape(-1, train_features.shape[1])
    if len(train_features) < 2:
        raise ValueError(f"feature space needs at least 2 train patches, got {len(train_features)}")
    pca = PCA(n_components=2, random_state=seed).fit(train_features)
    k = int(min(k, len(train_features)))
    # several initialisations: one k-means++ start can leave a poor local minimum
    kmeans = KMeans(n_clusters=k, n_init=4, random_state=seed).fit(train_features)
    train_clusters = kmeans.labels_.astype(np.int64)
    test_clusters = kmeans.predict(test_features).astype(np.int64) if len(test_features) else np.empty(0, np.int64)
    _, train_exemplars = _nearest_members(train_features, train_clusters, kmeans.cluster_centers_)
    test_ids, test_exemplars = _nearest_members(test_features, test_clusters, kmeans.cluster_centers_)
    return FeatureSpace(
        train_xy=pca.transform(train_features),
        test_xy=pca.transform(test_features) if len(test_features) else np.empty((0, 2)),
        explained_variance_ratio=pca.explained_variance_ratio_.copy(),
        train_labels=np.asarray(train_labels).astype(int),
        test_labels=np.asarray(test_labels).astype(int),
        train_clusters=train_clusters,
        test_clusters=test_clusters,
        train_exemplars=train_exemplars,
        test_exemplars=test_exemplars,
        test_exemplar_clusters=test_ids,
        pca=pca,
        kmeans=kmeans,
    )


# ---------------------------------------------------------------------------------------
# Grad-CAM


def logits_from_features(model, maps: torch.Tensor) -> torch.Tensor:
    """The model's logits from its ``features`` maps: the rest of its forward pass.

    MicroResNet-like models (``act``, ``pool``, ``fc``): fc(flatten(pool(act(maps)))); the
    original CNN (``head``, ``fc``): fc(head(maps)). The activation runs on a copy because
    MicroResNet's is in place and would overwrite the maps Grad-CAM differentiates by.
    """
    if hasattr(model, "pool"):
        act = getattr(model, "act", None)
        pooled = model.pool(act(maps.clone()) if act is not None else maps)
        return model.fc(torch.flatten(pooled, 1))
    if hasattr(model, "head"):
        return model.fc(model.head(maps))
    raise TypeError(f"{type(model).__name__}: Grad-CAM needs features() with pool and fc, or head and fc")


def grad_cam(model, patches: np.ndarray, target_class: int = 1, batch_size: int = 64) -> np.ndarray:
    """Grad-CAM maps (N, H, W) float32 in [0, 1] for patches (N, H, W) in metres.

    For the logit of ``target_class`` (1: traversable; a one-output regression model uses its
    only output, the predicted advancement, which rises with traversability too). Per patch:
    channel weights = the spatial mean of d logit / d maps over ``model.features`` (N, C, h, w),
    map = ReLU(sum of weighted channels), upsampled bilinearly to H x W and scaled to [0, 1]
    by its minimum and maximum; a map with nothing raising the logit is all zeros. The model
    runs in eval mode (restored afterwards); gradients are taken only with respect to the
    maps, so the parameters' ``.grad`` stay untouched.
    """
    patches = np.asarray(patches, dtype=np.float32)
    dev = model_device(model)
    out = np.empty(patches.shape, dtype=np.float32)
    with eval_mode(model):
        for start in range(0, len(patches), batch_size):
            x = as_batch(patches[start : start + batch_size], dev)
            with torch.no_grad():  # the convolutions need no graph: we differentiate from the maps on
                maps = model.features(x)
            maps = maps.detach().float().requires_grad_(True)
            with torch.enable_grad():
                logits = logits_from_features(model, maps)
                column = target_class if logits.shape[1] > 1 else 0
                # samples are independent in eval mode, so the gradient of the sum gives each its own
                (gradient,) = torch.autograd.grad(logits[:, column].sum(), maps)
            weights = gradient.mean(dim=(2, 3), keepdim=True)
            cam = F.relu((weights * maps.detach()).sum(dim=1, keepdim=True))
            cam = F.interpolate(cam, size=patches.shape[1:], mode="bilinear", align_corners=False)[:, 0]
            lo = cam.amin(dim=(1, 2), keepdim=True)
            span = cam.amax(dim=(1, 2), keepdim=True) - lo
            cam = torch.where(span > 1e-12, (cam - lo) / span.clamp_min(1e-12), torch.zeros_like(cam))
            out[start : start + len(x)] = cam.clamp(0, 1).cpu().numpy()
    return out


# columns that name one run of the robot: consecutive poses of a run look alike
RUN_KEY = ("map", "texture", "spawn", "run")


def select_examples(table: pd.DataFrame, n: int = 20, threshold: float = 0.5) -> dict[str, np.ndarray]:
    """Positional indices (into ``table``, columns label and probability) of up to ``n`` rows each:

    best: correct predictions, most confident first; worst: wrong ones, most confident first;
    false_positives: not traversable (label 0) predicted traversable (probability > threshold),
    highest probability first; false_negatives: traversable predicted not, lowest first.
    Confidence is the distance of the probability from ``threshold`` (the predicted class is
    probability > threshold, as in :mod:`traversability.metrics`). Ties keep table order.

    Where ``table`` names runs (the :data:`RUN_KEY` columns it has), each run gives its best
    row before any run gives a second: the poses of one run are a few centimetres apart, and
    twenty of them would show one terrain twenty times.
    """
    labels = table["label"].to_numpy().astype(int)
    probability = table["probability"].to_numpy(dtype=float)
    predicted = (probability > threshold).astype(int)
    confidence = np.abs(probability - threshold)
    correct = predicted == labels
    run_columns = [c for c in RUN_KEY if c in table.columns]
    runs = (
        table.groupby(run_columns, sort=False, dropna=False).ngroup().to_numpy()
        if run_columns
        else np.arange(len(table))
    )

    def top(mask, key):
        rows = np.flatnonzero(mask)
        rows = rows[np.argsort(key[rows], kind="stable")]
        # rank of each row within its run, in that order; then rank first, key second
        rank = pd.Series(runs[rows]).groupby(runs[rows], sort=False).cumcount().to_numpy()
        return rows[np.argsort(rank, kind="stable")][:n].astype(np.int64)

    return {
        "best": top(correct, -confidence),
        "worst": top(~correct, -confidence),
        "false_positives": top((labels == 0) & (predicted == 1), -probability),
        "false_negatives": top((labels == 1) & (predicted == 0), probability),
    }


# ---------------------------------------------------------------------------------------
# the report's entry point


def balanced_sample(labels, n: int, seed: int = 0) -> np.ndarray:
    """Sorted positional indices of up to ``n`` rows, half of each class (all of a class that
    has fewer, the rest not filled from the other: the sample stays balanced)."""
    labels = np.asarray(labels).astype(int)
    rng = np.random.default_rng(seed)
    picks = []
    for value in (0, 1):
        rows = np.flatnonzero(labels == value)
        picks.append(rng.choice(rows, size=min(len(rows), n // 2), replace=False))
    return np.sort(np.concatenate(picks)).astype(np.int64)


def _gather(table: pd.DataFrame, store, rows=None) -> np.ndarray:
    rows = np.arange(len(table)) if rows is None else np.asarray(rows)
    if len(rows) == 0:
        return np.empty((0, 1, 1), dtype=np.float32)
    return store.gather(table["patch_file"].to_numpy()[rows], table["patch_index"].to_numpy()[rows])


def with_probability(test_table: pd.DataFrame, predictions) -> pd.DataFrame:
    """``test_table`` with a probability column, from ``predictions``: an array parallel to it,
    or a table with probability and the row key (map, texture, spawn, patch_index), such as
    the evaluate rule's predictions (its rows of split 'test' are used when it has a split
    column). Raises ValueError when a test row has no prediction."""
    if not isinstance(predictions, pd.DataFrame):
        probability = np.asarray(predictions, dtype=float)
        if probability.shape != (len(test_table),):
            raise ValueError(
                f"{probability.shape[0] if probability.ndim else 0} predictions for {len(test_table)} test rows"
            )
        return test_table.assign(probability=probability)
    if "split" in predictions:
        predictions = predictions[predictions["split"] == "test"]
    merged = test_table.drop(columns=["probability"], errors="ignore").merge(
        predictions[ROW_KEY + ["probability"]], on=ROW_KEY, how="left", validate="one_to_one"
    )
    missing = int(merged["probability"].isna().sum())
    if missing:
        raise ValueError(f"{missing} of {len(test_table)} test rows have no prediction")
    return merged


GROUP_TITLES = {
    "best": "Most confident correct predictions: where Grad-CAM (bright) puts the evidence for traversable",
    "worst": "Most confident wrong predictions: the ground that misled the model (bright)",
    "false_positives": "False positives (not traversable, predicted traversable): what looked passable",
    "false_negatives": "False negatives (traversable, predicted not): bright ground did not raise the logit enough",
}


def interpretation_figures(
    model,
    meta: dict,
    train_table: pd.DataFrame,
    test_table: pd.DataFrame,
    predictions,
    store,
    sample: int = 2000,
    seed: int = 0,
    k: int = 50,
    n_examples: int = 20,
    batch_size: int = 256,
) -> OrderedDict:
    """The chapter-6 figures, in reading order: {title: matplotlib Figure}.

    ``model``/``meta`` from :func:`traversability.inference.load_checkpoint` (meta["patch"] gives
    resolution and behind); ``train_table``/``test_table``: split tables; ``predictions``: the
    test set's probabilities (see :func:`with_probability`; None: computed here); ``store``: a
    PatchStore. A class-balanced sample of up to ``sample`` patches per split (seeded by
    ``seed``) gives the feature space; the Grad-CAM groups (up to ``n_examples`` each) come
    from the whole test set. Groups without patches are left out. The caller closes the
    figures (``plots.figure_bytes`` does).
    """
    patch = meta["patch"]
    threshold = 0.5 if meta.get("task", "classification") == "classification" else float(patch.get("threshold", 0.2))
    if predictions is None:
        predictions = predict_table(model, test_table, store, batch_size=batch_size)
    tested = with_probability(test_table, predictions)
    # the groups come from the model's own predictions; the features and Grad-CAM from the
    # network it is (an ensemble's first member)
    model = interpretable(model)

    figures = OrderedDict()
    train_rows = balanced_sample(train_table["label"], sample, seed)
    test_rows = balanced_sample(test_table["label"], sample, seed + 1)
    train_sample = train_table.iloc[train_rows].reset_index(drop=True)
    test_sample = test_table.iloc[test_rows].reset_index(drop=True)
    if len(train_sample) >= 2:
        space = feature_space(
            embed_table(model, train_sample, store, batch_size),
            train_sample["label"],
            embed_table(model, test_sample, store, batch_size),
            test_sample["label"],
            k,
            seed,
        )
        explained = space.explained_variance_ratio
        splits = [("train", space.train_xy, space.train_labels, space.train_exemplars, train_sample)]
        if len(test_sample):
            splits.append(("test", space.test_xy, space.test_labels, space.test_exemplars, test_sample))
        for name, xy, labels, _, _ in splits:
            figures[f"Feature space of the {name} patches by class (PCA)"] = feature_scatter(
                xy, labels, explained, name
            )
        for name, xy, labels, _, _ in splits:
            figures[f"Feature density of the {name} patches per class"] = feature_density(xy, labels, explained, name)
        for name, xy, labels, exemplars, table in splits:
            figures[f"K-Means exemplars of the {name} patches"] = exemplar_figure(
                xy, labels, exemplars, _gather(table, store, exemplars), explained, name
            )

    groups = select_examples(tested, n_examples, threshold)
    drawn = {}  # the rows of each group drawn so far -> its figure's key
    for name, rows in groups.items():
        if len(rows) == 0:
            continue
        key = f"Grad-CAM: {name.replace('_', ' ')}"
        same = drawn.get(frozenset(rows.tolist()))
        if same is not None:
            # e.g. the most confident wrong predictions all false positives: one figure for both
            figures[f"{same} = {name.replace('_', ' ')}"] = figures.pop(same)
            continue
        drawn[frozenset(rows.tolist())] = key
        patches = _gather(tested, store, rows)
        cams = grad_cam(model, patches, target_class=1, batch_size=batch_size)
        figures[key] = grad_cam_figure(
            patches,
            cams,
            float(patch["resolution"]),
            float(patch["behind"]),
            labels=tested["label"].to_numpy()[rows],
            probabilities=tested["probability"].to_numpy()[rows],
            title=GROUP_TITLES[name],
        )
    return figures
