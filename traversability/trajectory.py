"""Parse raw trajectories and compute the advancement (the quantity the label thresholds).

Advancement at time t: displacement of the pose sensor from X(t) to X(t + dt), projected on
the heading at t, in metres. Computed on time stamps (linear interpolation of the future
position), never on row counts, so dropped rows cannot shift the window.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from . import frames
from .errors import InputError

PARSED_COLUMNS = ["run", "t", "x", "y", "z", "roll", "pitch", "yaw", "sin_yaw", "cos_yaw", "row", "col", "advancement"]
FLIP_LIMIT = 2.0  # rad: abs(roll) or abs(pitch) above it is a flipped pose


def advancement(t: np.ndarray, x: np.ndarray, y: np.ndarray, yaw: np.ndarray, dt: float) -> np.ndarray:
    """Advancement over ``dt`` seconds for one run (arrays sorted by time); NaN where t + dt
    lies past the end of the run."""
    t, x, y, yaw = (np.asarray(v, dtype=float) for v in (t, x, y, yaw))
    future = t + dt
    fx = np.interp(future, t, x)
    fy = np.interp(future, t, y)
    result = (fx - x) * np.cos(yaw) + (fy - y) * np.sin(yaw)
    result[future > t[-1] + 1e-9] = np.nan
    return result


def footprint_corners(x, y, yaw, behind: float, ahead: float, half_width: float):
    """World coordinates (4, N) x and y of the robot's rectangular footprint corners."""
    along = np.array([-behind, -behind, ahead, ahead])[:, None]
    across = np.array([-half_width, half_width, -half_width, half_width])[:, None]
    c, s = np.cos(yaw)[None, :], np.sin(yaw)[None, :]
    return x[None, :] + along * c - across * s, y[None, :] + along * s + across * c


def parse_trajectories(
    poses: pd.DataFrame,
    runs: pd.DataFrame,
    shape,
    resolution: float,
    dt: float,
    drop_first: float = 1.0,
    border: float = 0.44,
    footprint_behind: float = 0.71,
    footprint_ahead: float = 0.14,
    half_width: float = 0.25,
    source: str = "trajectory",
):
    """Clean the raw poses of one simulation job and add euler angles, pixel coordinates and
    advancement. Only runs whose status is ``ok`` are kept.

    Per run: drop the first ``drop_first`` seconds (spawn lag); drop flipped poses; cut the
    rest of the run from the first pose whose footprint comes within ``border`` metres of the
    map edge; then compute the advancement and drop the poses without a full window.
    """
    missing = {"run", "t", "x", "y", "qx", "qy", "qz", "qw"} - set(poses.columns)
    if missing:
        raise InputError(f"{source}: missing columns {sorted(missing)}")
    if len(poses) == 0:
        raise InputError(f"{source}: empty trajectory (no poses at all; the simulation writes every run's poses)")
    ok_runs = set(runs.loc[runs["status"] == "ok", "run"])
    poses = poses[poses["run"].isin(ok_runs)].sort_values(["run", "t"], kind="stable")
    roll, pitch, yaw = frames.quaternion_to_euler(poses["qx"], poses["qy"], poses["qz"], poses["qw"])
    data = poses[["run", "t", "x", "y", "z"]].copy()
    data["roll"], data["pitch"], data["yaw"] = roll, pitch, yaw
    data = data[
        (data["t"] >= drop_first) & (np.abs(data["roll"]) <= FLIP_LIMIT) & (np.abs(data["pitch"]) <= FLIP_LIMIT)
    ]

    rows, cols = shape
    half_w, half_h = cols * resolution / 2 - border, rows * resolution / 2 - border
    cx, cy = footprint_corners(
        data["x"].to_numpy(),
        data["y"].to_numpy(),
        data["yaw"].to_numpy(),
        footprint_behind,
        footprint_ahead,
        half_width,
    )
    inside = ((np.abs(cx) <= half_w) & (np.abs(cy) <= half_h)).all(axis=0)
    # cut each run at its first pose outside: cumulative "has left" flag per run
    left = pd.Series(~inside, index=data.index).groupby(data["run"]).cummax()
    data = data[~left.to_numpy()]

    pieces = []
    for _run, group in data.groupby("run", sort=True):
        if len(group) < 2:
            continue
        adv = advancement(
            group["t"].to_numpy(), group["x"].to_numpy(), group["y"].to_numpy(), group["yaw"].to_numpy(), dt
        )
        pieces.append(group.assign(advancement=adv))
    if not pieces:
        return pd.DataFrame({c: pd.Series(dtype="float64") for c in PARSED_COLUMNS}).astype({"run": "int32"})
    data = pd.concat(pieces)
    data = data[np.isfinite(data["advancement"])].copy()
    data["sin_yaw"], data["cos_yaw"] = np.sin(data["yaw"]), np.cos(data["yaw"])
    data["row"], data["col"] = frames.world_to_pixel(data["x"], data["y"], shape, resolution)
    data["run"] = data["run"].astype("int32")
    return data[PARSED_COLUMNS].reset_index(drop=True)
