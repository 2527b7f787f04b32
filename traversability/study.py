"""The crafted-terrain study's settings (see :mod:`traversability.robustness`): its sweeps,
their default values and how a config overrides them; and the score of a sweep's table
(:func:`accuracy`). Light on purpose (no torch, no pybullet, no matplotlib, no pandas): the
Snakefile reads it to pass the rule the whole study, so that a change of the defaults here
reruns the study as a change of the config does, and the study's figures
(:mod:`traversability.plots.robustness`) score the tables without the simulation.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

if TYPE_CHECKING:
    import pandas as pd

# sweep -> the terrain parameters that vary along it (the columns of its table); not the map
# kinds (terrain.KINDS)
SWEEPS = {
    "wall_distance": ("distance",),
    "wall_height": ("height",),
    "grid": ("height", "distance"),
    "corridor": ("width",),
    "ramp": ("max_height",),
}

# A default study affordable on two cores (a run of 3 s simulated costs 0.15 to 0.4 s):
# 9 + 10 + 36 + 9 + 7 terrains x 5 runs. Values in metres; see robustness's crafted_* terrains.
DEFAULT_STUDY = {
    "runs": 5,
    "seed": 0,
    "drop_first": 1.0,
    "jitter": {"position": 0.02, "yaw": 0.05},
    "wall_distance": {"values": [0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.5, 0.6, 0.7], "height": 0.25, "thickness": 0.1},
    "wall_height": {
        "values": [0.02, 0.04, 0.06, 0.08, 0.1, 0.12, 0.15, 0.2, 0.25, 0.3],
        "distance": 0.25,
        "thickness": 0.1,
    },
    "grid": {
        "heights": [0.04, 0.08, 0.12, 0.16, 0.20, 0.25],
        "distances": [0.15, 0.25, 0.35, 0.45, 0.55, 0.65],
        "thickness": 0.1,
    },
    "corridor": {
        "values": [1.0, 0.8, 0.7, 0.6, 0.55, 0.5, 0.45, 0.4, 0.3],
        "height": 0.3,
        "thickness": 0.1,
        "entrance": 0.2,
    },
    "ramp": {"values": [0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4], "start": 0.2, "length": 0.5},
}


def study_config(config: dict | None = None) -> dict:
    """``DEFAULT_STUDY`` updated by ``config`` (one level deep per sweep; a sweep set to None
    is left out)."""
    merged = {key: (dict(value) if isinstance(value, dict) else value) for key, value in DEFAULT_STUDY.items()}
    for key, value in (config or {}).items():
        if isinstance(value, dict) and isinstance(merged.get(key), dict):
            merged[key].update(value)
        else:
            merged[key] = value
    return merged


# standard errors between the simulator's mean advancement on a terrain and the threshold for
# the simulator to decide the terrain's label (:func:`decided`)
DECIDED_Z = 2.0


def decided(mean, std, completed, threshold: float, z: float = DECIDED_Z):
    """Whether the simulator decides each terrain's label: the mean advancement of its runs
    lies more than ``z`` standard errors (``std`` / sqrt(n - 1), n the ``completed`` runs, std
    over them without Bessel's correction) from ``threshold``; never with fewer than two
    completed runs. Elsewhere the label is a coin the runs toss: near the robot's limits its
    five runs end on both sides of the threshold, and any model agrees with their mean half
    the time. Arrays (or scalars) in, a bool array out."""
    import numpy as np

    mean, std, completed = (np.asarray(v, dtype=float) for v in (mean, std, completed))
    with np.errstate(divide="ignore", invalid="ignore"):
        error = std / np.sqrt(completed - 1)
        far = np.abs(mean - threshold) > z * error
    return np.asarray(far & (completed >= 2) & np.isfinite(mean), dtype=bool)


def accuracy(table: pd.DataFrame, decided_only: bool = False) -> float:
    """Share of rows whose predicted label equals the simulator's label, over the rows that
    have a label (NaN when none has); with ``decided_only``, over the rows whose label the
    simulator decides (the table's ``decided`` column, :func:`decided`)."""
    known = table["label"].notna().to_numpy()
    if decided_only:
        known = known & table["decided"].to_numpy(dtype=bool)
    if not known.any():
        return float("nan")
    labels = table["label"].to_numpy()[known].astype(int)
    predicted = table["predicted_label"].to_numpy()[known].astype(int)
    return float((labels == predicted).mean())


def undecided(table: pd.DataFrame) -> int:
    """How many labelled rows of a scored sweep table the simulator leaves undecided (its
    ``decided`` column, :func:`decided`)."""
    return int((table["label"].notna().to_numpy() & ~table["decided"].to_numpy(dtype=bool)).sum())
