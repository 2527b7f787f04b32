"""Where is the estimator wrong? Terrain descriptors of each patch against the model's errors.

For the held-out maps that matter most (every test map; the evaluation maps read from a file
or a DEM), each patch gets four descriptors of its ground, computed from the oriented patch
(:mod:`traversability.patches`: heights in metres relative to the ground under the pose
sensor, the heading pointing to +column, row 0 the robot's left, the sensor ``behind`` metres
from the left edge):

* ``slope_deg``: the slope of the least-squares plane through the patch (degrees);
* ``roughness_m``: the RMS residual of the heights from that plane (m);
* ``step_m``: the largest height difference along the heading across ``step_px`` pixels
  (2 px = 4 cm at 2 cm/px, about one foot), anywhere in the patch (m);
* ``heading_deg``: the angle between the robot's heading and the plane's uphill direction
  (degrees: 0 straight uphill, 90 across the slope, 180 straight downhill); NaN where the
  plane is flatter than ``FLAT_SLOPE_DEG``, whose uphill direction is noise.

Region: the whole patch (``region="patch"``, the default): the robot's body stands on the
part behind the sensor and walks onto the part ahead within Δt, its advancement depends on
both, and the model sees both. ``region="ahead"`` keeps the columns from the pose sensor on,
the ground the robot has yet to walk onto.

The model's errors (at probability threshold 0.5) are then binned by each descriptor
(:func:`error_table`), the misclassified patches' descriptors set against the correct ones'
(:func:`error_distributions`, :func:`error_concentration`), and, where the repeatability
walks visited the map, the model's probability is held against the walks' mean label
(:func:`walks_against_model`): on poses whose walks agree the label is not noise, so a wrong
model there is the model's error. numpy, pandas and scikit-learn only: no torch, no pybullet.
"""

from __future__ import annotations

import logging
import time
from collections.abc import Mapping
from pathlib import Path

import numpy as np
import pandas as pd

from .io import read_json, read_parquet
from .metrics import finite_roc_auc
from .repeatability import KEYS, repeat_labels, with_predictions

log = logging.getLogger(__name__)

# name -> (what it is, unit), in the order of the tables and panels
DESCRIPTORS = {
    "slope_deg": ("slope of the patch's plane", "°"),
    "roughness_m": ("roughness: RMS residual from the plane", "m"),
    "step_m": ("largest step along the heading", "m"),
    "heading_deg": ("heading against the uphill direction", "°"),
}
# bin edges of each descriptor: physical values, so that maps and runs compare; fine where
# real terrain lies (the quarry DEM's patches: slopes 0-13°, roughness 1-7 cm, steps 1-3 cm)
BINS = {
    "slope_deg": [0, 2, 4, 6, 8, 10, 12.5, 15, 20, 25, 30, 90],
    "roughness_m": [0, 0.005, 0.01, 0.02, 0.03, 0.04, 0.05, 0.06, 0.08, 0.12, np.inf],
    "step_m": [0, 0.01, 0.02, 0.025, 0.03, 0.04, 0.05, 0.075, 0.10, 0.15, 0.20, 0.30, np.inf],
    "heading_deg": [0, 30, 60, 90, 120, 150, 180],
}
FLAT_SLOPE_DEG = 1.0  # below this the plane's uphill direction is not defined by the ground
THRESHOLD = 0.5  # probability above which the model says "traversable"
CHUNK = 2048  # patches read and described at a time
OUTCOMES = ("correct", "false positive", "false negative")
# training patches described for the reference columns of the bins (a random sample: 10,000
# give a bin of 5 % of them 500 patches, its traversable share within about 2 points)
REFERENCE_SAMPLE = 10_000
REFERENCE_COLUMNS = ["descriptor", "bin", "train_share", "train_traversable"]
# the two descriptors crossed (:func:`cross_table`), in coarse bins: a combination that no
# single descriptor shows (the real test map's errors lie across 4-10° slopes, at headings of
# 60-120° against uphill, where the training's eroded relief is traversable)
CROSS = ("slope_deg", "heading_deg")
CROSS_BINS = {"slope_deg": [0, 4, 10, 20, 90], "heading_deg": [0, 60, 120, 180]}
CROSS_COLUMNS = ["slope_bin", "heading_bin", "patches", "traversable", "error_rate"]


def patch_descriptors(
    patches: np.ndarray, behind: float, resolution: float, region: str = "patch", step_px: int = 2
) -> pd.DataFrame:
    """The four descriptors (see the module's text) of each of ``patches`` (N, size, size),
    heights in metres relative to the robot's ground, heading to +column, the pose sensor
    ``behind`` metres from the left edge at ``resolution`` m/px. A patch holding NaN gets NaN."""
    patches = np.asarray(patches, dtype=np.float64)
    if patches.ndim == 2:
        patches = patches[None]
    n, rows, cols = patches.shape
    first = 0
    if region == "ahead":
        first = int(np.clip(np.ceil(behind / resolution - 0.5), 0, cols - 1))
    elif region != "patch":
        raise ValueError(f"region must be 'patch' or 'ahead', got {region!r}")
    ground = patches[:, :, first:]
    # pixel centres: u forward from the sensor, v to the robot's left (patches.patch_to_world)
    u = (np.arange(first, cols) + 0.5) * resolution - behind
    v = (rows / 2 - np.arange(rows) - 0.5) * resolution
    uu, vv = np.meshgrid(u, v)
    design = np.column_stack([uu.ravel(), vv.ravel(), np.ones(uu.size)])
    heights = ground.reshape(n, -1)
    coefficients = heights @ np.linalg.pinv(design).T  # (N, 3): dz/du, dz/dv, offset
    residual = heights - coefficients @ design.T
    forward, left = coefficients[:, 0], coefficients[:, 1]
    gradient = np.hypot(forward, left)
    slope = np.degrees(np.arctan(gradient))
    heading = np.degrees(np.arctan2(np.abs(left), forward))
    steps = np.abs(ground[:, :, step_px:] - ground[:, :, :-step_px]) if ground.shape[2] > step_px else None
    with np.errstate(invalid="ignore"):
        return pd.DataFrame(
            {
                "slope_deg": slope,
                "roughness_m": np.sqrt(np.mean(residual**2, axis=1)),
                "step_m": steps.reshape(n, -1).max(axis=1) if steps is not None else np.full(n, np.nan),
                "heading_deg": np.where(slope >= FLAT_SLOPE_DEG, heading, np.nan),
            }
        )


def selected_predictions(selection: Mapping, prediction_files) -> str:
    """The file of ``prediction_files`` (the evaluate rule's ``.predictions.parquet``) of the
    model that ``selection`` (the select rule's best.json) chose."""
    suffix = f"{selection['best']}.predictions.parquet"
    for path in prediction_files:
        if Path(path).as_posix().endswith(suffix):
            return str(path)
    raise KeyError(f"no {suffix} among the predictions")


def rows_to_describe(predictions: pd.DataFrame, splits: Mapping[str, pd.DataFrame], maps: Mapping[str, str]):
    """The rows of ``predictions`` (a model's, per patch: split, KEYS, label, probability,
    patch_index) on ``maps`` ({map: split}), with the ``patch_file`` and ``patch_index`` of
    each from the split tables ``splits`` ({split: its merge table}): the predictions leave
    out the file."""
    chosen = predictions[[maps.get(m) == s for m, s in zip(predictions["map"], predictions["split"])]]
    columns = KEYS + ["patch_file", "patch_index"]
    tables = [t.assign(split=s)[columns] for s, t in splits.items() if s in set(maps.values()) and len(t)]
    chosen = chosen.drop(columns=["patch_file", "patch_index"], errors="ignore")
    if not tables:
        return chosen.head(0).assign(patch_file=pd.Series(dtype=object), patch_index=pd.Series(dtype="int64"))
    files = pd.concat(tables, ignore_index=True)
    return chosen.merge(files.drop_duplicates(KEYS), on=KEYS, how="inner").reset_index(drop=True)


def describe(rows: pd.DataFrame, store, behind: float, resolution: float, region: str = "patch") -> pd.DataFrame:
    """``rows`` (with ``patch_file`` and ``patch_index``) with the descriptors of their
    patches, read ``CHUNK`` at a time through ``store`` (a :class:`~traversability.dataset.PatchStore`)."""
    parts = []
    for first in range(0, len(rows), CHUNK):
        block = rows.iloc[first : first + CHUNK]
        patches = store.gather(block["patch_file"].to_numpy(), block["patch_index"].to_numpy())
        parts.append(patch_descriptors(patches, behind, resolution, region))
    described = pd.concat(parts, ignore_index=True) if parts else pd.DataFrame(columns=list(DESCRIPTORS))
    return pd.concat([rows.reset_index(drop=True), described], axis=1)


def training_sample(
    train: pd.DataFrame,
    store,
    behind: float,
    resolution: float,
    region: str = "patch",
    sample: int = REFERENCE_SAMPLE,
    seed: int = 0,
) -> pd.DataFrame:
    """A random ``sample`` of the ``train`` split's rows (seeded), described (:func:`describe`)."""
    if len(train) == 0:
        return describe(train.head(0), store, behind, resolution, region)
    rows = train.sample(n=min(sample, len(train)), random_state=seed).reset_index(drop=True)
    return describe(rows, store, behind, resolution, region)


def reference_bins(described: pd.DataFrame) -> pd.DataFrame:
    """Per bin (:data:`BINS`) of each descriptor, the share of the ``described`` training
    patches (:func:`training_sample`) that falls in it (``train_share``, of the patches where
    the descriptor is defined: a heading only on patches steeper than ``FLAT_SLOPE_DEG``) and
    their traversable share (``train_traversable``). Beside a map's own bins it tells a
    terrain the model has hardly seen (a low share) from one where the map's robot fares
    unlike the training's on ground alike by the descriptor (another traversable share)."""
    if len(described) == 0:
        return pd.DataFrame(columns=REFERENCE_COLUMNS)
    out = []
    for descriptor in DESCRIPTORS:
        known = int(described[descriptor].notna().sum())
        for name, _, _, inside in _binned(described[descriptor], descriptor):
            count = int(inside.sum())
            out.append(
                {
                    "descriptor": descriptor,
                    "bin": name,
                    "train_share": count / known if known else float("nan"),
                    "train_traversable": float(described["label"][inside].mean()) if count else float("nan"),
                }
            )
    return pd.DataFrame(out, columns=REFERENCE_COLUMNS)


def disagreement(bins: pd.DataFrame, least: int = 100, least_share: float = 0.01) -> dict | None:
    """The bin of ``bins`` (a map's :func:`error_table` with the :func:`reference_bins`
    columns) of at least ``least`` patches, and at least ``least_share`` of the training
    sample (100 of its 10,000 patches: a share of a few patches is noise), whose traversable
    share differs most from the training's in the same bin: where the map's robot fares
    unlike the training data say."""
    if "train_traversable" not in bins:
        return None
    # a bin of the training sample's (share >= least_share > 0) has a traversable share
    usable = bins[(bins["patches"] >= least) & (bins["train_share"] >= least_share)]
    if usable.empty:
        return None
    gap = (usable["traversable"] - usable["train_traversable"]).abs()
    row = usable.loc[gap.idxmax()]
    return {
        "descriptor": row["descriptor"],
        "bin": row["bin"],
        "patches": int(row["patches"]),
        "traversable": float(row["traversable"]),
        "train_traversable": float(row["train_traversable"]),
        "train_share": float(row["train_share"]),
        "error_rate": float(row["error_rate"]),
    }


def outcomes(table: pd.DataFrame, threshold: float = THRESHOLD) -> pd.Series:
    """Per row: correct, false positive (said traversable, is not) or false negative."""
    said = table["probability"].to_numpy() > threshold
    label = table["label"].to_numpy().astype(bool)
    return pd.Series(
        np.where(said == label, "correct", np.where(said, "false positive", "false negative")), index=table.index
    )


def _bin_name(low: float, high: float, unit: str) -> str:
    scale, unit = (100, "cm") if unit == "m" else (1, unit)
    text = lambda v: f"{v * scale:g}"  # noqa: E731
    return f"≥ {text(low)} {unit}" if not np.isfinite(high) else f"{text(low)}–{text(high)} {unit}"


def _binned(values: pd.Series, descriptor: str, edges=None):
    """(name, low, high, mask of ``values`` inside) of each bin of ``descriptor`` (edges
    ``BINS[descriptor]`` unless given; the first bin includes its low edge, every bin its
    high one); NaN falls in none."""
    edges = list(BINS[descriptor] if edges is None else edges)
    unit = DESCRIPTORS.get(descriptor, ("", ""))[1]
    bins = pd.cut(values, edges, include_lowest=True, labels=False).to_numpy()
    for k in range(len(edges) - 1):
        yield _bin_name(edges[k], edges[k + 1], unit), float(edges[k]), float(edges[k + 1]), bins == k


def error_table(table: pd.DataFrame, descriptor: str, edges=None, threshold: float = THRESHOLD) -> pd.DataFrame:
    """The model's errors binned by ``descriptor`` (a column of ``table``, which also holds
    ``label`` and ``probability``): per non-empty bin (edges ``BINS[descriptor]`` unless
    given; the first bin includes its low edge) its patches, traversable share, error rate
    at ``threshold``, false positive and false negative shares (of the bin's patches), share
    of all the table's errors, and ROC AUC within the bin (NaN unless both labels occur).
    Rows whose descriptor is NaN fall in no bin."""
    outcome = outcomes(table, threshold)
    wrong = outcome != "correct"
    total_errors = int(wrong.sum())
    rows = []
    for name, low, high, inside in _binned(table[descriptor], descriptor, edges):
        count = int(inside.sum())
        if not count:
            continue
        group = table[inside]
        rows.append(
            {
                "descriptor": descriptor,
                "bin": name,
                "low": low,
                "high": high,
                "patches": count,
                "traversable": float(group["label"].mean()),
                "error_rate": float(wrong[inside].mean()),
                "false_positive": float((outcome[inside] == "false positive").mean()),
                "false_negative": float((outcome[inside] == "false negative").mean()),
                "share_of_errors": float(wrong[inside].sum() / total_errors) if total_errors else float("nan"),
                "roc_auc": finite_roc_auc(group["label"], group["probability"]),
            }
        )
    return pd.DataFrame(
        rows,
        columns=[
            "descriptor",
            "bin",
            "low",
            "high",
            "patches",
            "traversable",
            "error_rate",
            "false_positive",
            "false_negative",
            "share_of_errors",
            "roc_auc",
        ],
    )


def cross_table(table: pd.DataFrame, threshold: float = THRESHOLD, reference: pd.DataFrame | None = None):
    """The patches of ``table`` in the coarse bins of slope by heading against uphill
    (:data:`CROSS_BINS`): per non-empty cell its patches, traversable share and, where
    ``table`` has a ``probability``, the error rate at ``threshold``; with a ``reference``
    (:func:`training_sample`'s table) the training's ``train_share`` (of its patches whose
    heading is defined) and ``train_traversable`` in the same cell. Patches flatter than
    ``FLAT_SLOPE_DEG`` have no heading and fall in no cell."""
    rows_name, cols_name = CROSS

    def cells(frame):
        wrong = (outcomes(frame, threshold) != "correct").to_numpy() if "probability" in frame else None
        for row, _, _, in_row in _binned(frame[rows_name], rows_name, CROSS_BINS[rows_name]):
            for col, _, _, in_col in _binned(frame[cols_name], cols_name, CROSS_BINS[cols_name]):
                inside = in_row & in_col
                yield row, col, inside, wrong

    out = []
    for row, col, inside, wrong in cells(table):
        count = int(inside.sum())
        if count:
            out.append(
                {
                    "slope_bin": row,
                    "heading_bin": col,
                    "patches": count,
                    "traversable": float(table["label"].to_numpy()[inside].mean()),
                    "error_rate": float(wrong[inside].mean()) if wrong is not None else float("nan"),
                }
            )
    frame = pd.DataFrame(out, columns=CROSS_COLUMNS)
    if reference is not None:
        known = max(int(reference[cols_name].notna().sum()), 1)
        train = {
            (row, col): (
                int(inside.sum()) / known,
                float(reference["label"].to_numpy()[inside].mean()) if inside.any() else float("nan"),
            )
            for row, col, inside, _ in cells(reference)
        }
        keys = list(zip(frame["slope_bin"], frame["heading_bin"]))
        frame["train_share"] = [train[key][0] for key in keys]
        frame["train_traversable"] = [train[key][1] for key in keys]
    return frame


def error_distributions(table: pd.DataFrame, threshold: float = THRESHOLD) -> pd.DataFrame:
    """Each descriptor's distribution over the correct, the false positive and the false
    negative patches of ``table``: patches, mean, quartiles."""
    outcome = outcomes(table, threshold)
    rows = []
    for descriptor in DESCRIPTORS:
        for name in OUTCOMES:
            values = table.loc[outcome == name, descriptor].dropna().to_numpy(dtype=float)
            quartiles = np.quantile(values, [0.25, 0.5, 0.75]) if len(values) else [np.nan] * 3
            rows.append(
                {
                    "descriptor": descriptor,
                    "outcome": name,
                    "patches": len(values),
                    "mean": float(values.mean()) if len(values) else float("nan"),
                    "q25": float(quartiles[0]),
                    "median": float(quartiles[1]),
                    "q75": float(quartiles[2]),
                }
            )
    return pd.DataFrame(rows)


def _median(values: np.ndarray) -> float:
    return float(np.median(values)) if len(values) else float("nan")


def error_concentration(table: pd.DataFrame, bins: pd.DataFrame, threshold: float = THRESHOLD, least: int = 20):
    """Per descriptor, how strongly the errors gather along it: ``error_auc``, the ROC AUC of
    the descriptor at telling the misclassified patches from the correct ones (0.5: spread
    evenly; above: errors at high values; below: at low values), the medians of both groups
    and of the false positives and false negatives apart,
    and the bin of ``bins`` (:func:`error_table`'s rows) with the highest error rate among
    those with at least ``least`` patches."""
    outcome = outcomes(table, threshold).to_numpy()
    wrong = outcome != "correct"
    rows = []
    for descriptor in DESCRIPTORS:
        values = table[descriptor].to_numpy(dtype=float)
        fine = np.isfinite(values)
        candidates = bins[(bins["descriptor"] == descriptor) & (bins["patches"] >= least)]
        worst = candidates.loc[candidates["error_rate"].idxmax()] if len(candidates) else None
        rows.append(
            {
                "descriptor": descriptor,
                "error_auc": finite_roc_auc(wrong, values),
                "median_correct": _median(values[fine & ~wrong]),
                "median_wrong": _median(values[fine & wrong]),
                # the two kinds of error may lie on opposite sides of the correct patches
                "median_false_positive": _median(values[fine & (outcome == "false positive")]),
                "median_false_negative": _median(values[fine & (outcome == "false negative")]),
                "worst_bin": worst["bin"] if worst is not None else "",
                "worst_bin_error_rate": float(worst["error_rate"]) if worst is not None else float("nan"),
                "worst_bin_patches": int(worst["patches"]) if worst is not None else 0,
            }
        )
    return pd.DataFrame(rows)


WALK_GROUPS = ("walks agree: traversable", "walks agree: not traversable", "walks disagree", "fewer than 2 walks")
POSE_COLUMNS = ["start", *KEYS, "label", "probability", "walks_mean", "walks", "group"]


def walk_poses(walked: pd.DataFrame, predictions: pd.DataFrame, label_threshold: float) -> pd.DataFrame:
    """One row per walked pose of ``walked`` (the repeatability rule's table) that the
    model's ``predictions`` score: its start, split, map, texture, dataset ``label``, the
    model's ``probability``, the walks' ``walks_mean`` label (each walk labelled by
    ``label_threshold`` m), ``walks`` finished and its ``group`` (:data:`WALK_GROUPS`)."""
    if not len(walked):
        return pd.DataFrame(columns=POSE_COLUMNS)
    table = with_predictions(walked, predictions)
    if "start" not in table:
        table = table.assign(start="fresh")
    _, labels = repeat_labels(table["repeats"], label_threshold)
    finished = np.isfinite(labels).sum(axis=1)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.where(finished > 0, np.nansum(labels, axis=1) / np.maximum(finished, 1), np.nan)
    group = np.select(
        [finished < 2, mean == 1, mean == 0], [WALK_GROUPS[3], WALK_GROUPS[0], WALK_GROUPS[1]], WALK_GROUPS[2]
    )
    out = table[["start", *KEYS, "label", "probability"]].assign(walks_mean=mean, walks=finished, group=group)
    return out[np.isfinite(out["probability"].to_numpy(dtype=float))].reset_index(drop=True)


def walks_against_model(poses: pd.DataFrame, threshold: float = THRESHOLD) -> pd.DataFrame:
    """Model error against label noise, per (start, map, group of :func:`walk_poses`): poses,
    the dataset labels' traversable share, the model's mean probability, how often the model
    is wrong against the dataset's label, how often against the walks' common label (where
    they agree), and how often the dataset's label itself differs from the walks' common label
    (label noise)."""
    rows = []
    for (start, split, name), group_rows in poses.groupby(["start", "split", "map"], sort=False):
        for group in WALK_GROUPS:
            g = group_rows[group_rows["group"] == group]
            if not len(g):
                continue
            said = (g["probability"] > threshold).to_numpy()
            label = g["label"].to_numpy().astype(bool)
            agreed = group in WALK_GROUPS[:2]
            common = g["walks_mean"].to_numpy() == 1
            rows.append(
                {
                    "start": start,
                    "split": split,
                    "map": name,
                    "group": group,
                    "poses": len(g),
                    "traversable": float(label.mean()),
                    "mean_probability": float(g["probability"].mean()),
                    "model_wrong": float((said != label).mean()),
                    "model_wrong_against_walks": float((said != common).mean()) if agreed else float("nan"),
                    "label_against_walks": float((label != common).mean()) if agreed else float("nan"),
                }
            )
    return pd.DataFrame(
        rows,
        columns=[
            "start",
            "split",
            "map",
            "group",
            "poses",
            "traversable",
            "mean_probability",
            "model_wrong",
            "model_wrong_against_walks",
            "label_against_walks",
        ],
    )


def _records(frame: pd.DataFrame) -> list[dict]:
    """JSON-ready records: NaN as None."""
    return [
        {k: (None if isinstance(v, float) and v != v else v) for k, v in r.items()} for r in frame.to_dict("records")
    ]


def analyse(
    described: pd.DataFrame,
    kinds: Mapping[str, str],
    walked: pd.DataFrame | None = None,
    predictions: pd.DataFrame | None = None,
    label_threshold: float = 0.2,
    region: str = "patch",
    threshold: float = THRESHOLD,
    training: pd.DataFrame | None = None,
) -> dict:
    """The error analysis of ``described`` (:func:`describe`'s table) per map: ``summary``
    (a JSON-ready dict, per map its scores, concentration, bins with the training's columns
    where a described ``training`` sample is given (:func:`training_sample`,
    :func:`reference_bins`), the bin of most :func:`disagreement` with them, the slope by
    heading cells (:func:`cross_table`), distributions and the walks' table),
    ``bins`` (:func:`error_table` of every descriptor, with map and split columns) and
    ``poses`` (:func:`walk_poses` on the analysed maps). ``kinds``: map -> its kind;
    ``walked`` and ``predictions``: the repeatability walks and the model's predictions
    (every split), ``label_threshold`` (m) labels the walks."""
    maps, bins = [], []
    poses = pd.DataFrame(columns=POSE_COLUMNS)
    if walked is not None and predictions is not None and len(described):
        pairs = set(zip(described["split"], described["map"]))
        poses = walk_poses(walked, predictions, label_threshold)
        poses = poses[[pair in pairs for pair in zip(poses["split"], poses["map"])]].reset_index(drop=True)
    walks = walks_against_model(poses, threshold)
    reference = reference_bins(training) if training is not None else None
    for (split, name), table in described.groupby(["split", "map"], sort=False):
        table = table.reset_index(drop=True)
        binned = pd.concat([error_table(table, d, threshold=threshold) for d in DESCRIPTORS], ignore_index=True)
        if reference is not None:
            binned = binned.merge(reference, on=["descriptor", "bin"], how="left")
        outcome = outcomes(table, threshold)
        maps.append(
            {
                "map": name,
                "split": split,
                "kind": kinds.get(name, ""),
                "patches": len(table),
                "traversable": float(table["label"].mean()),
                "error_rate": float((outcome != "correct").mean()),
                "false_positive": float((outcome == "false positive").mean()),
                "false_negative": float((outcome == "false negative").mean()),
                "roc_auc": finite_roc_auc(table["label"], table["probability"]),
                "concentration": _records(error_concentration(table, binned, threshold)),
                "bins": _records(binned),
                "disagreement": disagreement(binned),
                "cross": _records(cross_table(table, threshold, training)),
                "distributions": _records(error_distributions(table, threshold)),
                "walks": _records(walks[(walks["split"] == split) & (walks["map"] == name)]),
            }
        )
        bins.append(binned.assign(map=name, split=split))
    summary = {
        "threshold": threshold,
        "region": region,
        "descriptors": {k: {"name": v[0], "unit": v[1]} for k, v in DESCRIPTORS.items()},
        "maps": maps,
    }
    bins = pd.concat(bins, ignore_index=True) if bins else error_table(described.head(0), "slope_deg")
    return {"summary": summary, "bins": bins, "poses": poses}


def analyse_files(
    selection_file,
    prediction_files,
    split_files: Mapping[str, str],
    store,
    behind: float,
    resolution: float,
    maps: Mapping[str, Mapping],
    repeats_file=None,
    label_threshold: float = 0.2,
    region: str = "patch",
    train_file=None,
) -> dict:
    """:func:`analyse` of the model that the select rule chose (``selection_file``, its
    best.json) from its predictions among ``prediction_files``, on ``maps`` ({map: {split,
    kind}}: :func:`traversability.config.analysed_maps`), the patches found through the split
    tables ``split_files`` ({split: path}) and read through ``store``, and the repeatability
    walks of ``repeats_file`` (None: no walks), and beside each bin the training split's
    (``train_file``: :func:`training_sample`, :func:`reference_bins`, :func:`cross_table`;
    None: no reference)."""
    predictions = read_parquet(selected_predictions(read_json(selection_file), prediction_files))
    splits = {name: read_parquet(path) for name, path in split_files.items()}
    rows = rows_to_describe(predictions, splits, {name: spec["split"] for name, spec in maps.items()})
    start = time.perf_counter()
    described = describe(rows, store, behind, resolution, region)
    log.info(
        "described %d patches of %s in %.1f s", len(rows), ", ".join(maps) or "no map", time.perf_counter() - start
    )
    walked = read_parquet(repeats_file) if repeats_file else None
    kinds = {name: spec["kind"] for name, spec in maps.items()}
    training = None
    if train_file:
        start = time.perf_counter()
        training = training_sample(read_parquet(train_file), store, behind, resolution, region)
        log.info(
            "described %d training patches for the reference in %.1f s", len(training), time.perf_counter() - start
        )
    result = analyse(described, kinds, walked, predictions, label_threshold, region, training=training)
    columns = [*KEYS, "label", "probability", *DESCRIPTORS]
    return {**result, "patches": described[columns].assign(outcome=outcomes(described).to_numpy())}
